"""The ``offsetik`` command line (``offsetik.cli.main``, ``python -m offsetik``, the script)."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import offsetik
from conftest import HSR_LOWER_DEG, HSR_UPPER_DEG, ODD_FRAMES_URDF
from offsetik.cli import main


def _run(*args, cwd=None):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run(
        [*args], capture_output=True, text=True, timeout=120, cwd=cwd, env=env
    )


def test_info_table(capsys):
    assert main(["info", "hsr_br606"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert "hsr_br606" in out
    assert "base_link -> tool0" in out
    lines = {line.split()[0]: line for line in out.splitlines() if line.startswith("joint")}
    for i in range(6):
        name = f"joint{i + 1}"
        assert name in lines, out
        assert f"{HSR_LOWER_DEG[i]:.2f}" in lines[name]
        assert f"{HSR_UPPER_DEG[i]:.2f}" in lines[name]
        assert "revolute" in lines[name]
    # and the radians column
    assert f"{math.radians(HSR_LOWER_DEG[2]):.4f}" in lines["joint3"]


def test_info_json(capsys, hsr):
    assert main(["info", "hsr_br606", "--json"]) == 0
    out, _ = capsys.readouterr()
    info = json.loads(out)
    assert info["name"] == "hsr_br606"
    assert info["base"] == "base_link" and info["tip"] == "tool0"
    assert len(info["joints"]) == 6
    for j, ref in zip(info["joints"], hsr.joints, strict=True):
        assert j["name"] == ref.name
        assert j["kind"] == "revolute"
        np.testing.assert_allclose(j["axis"], ref.axis, atol=1e-12)
        np.testing.assert_allclose(j["point"], ref.point, atol=1e-12)
    np.testing.assert_allclose([j["lower"] for j in info["joints"]], np.radians(HSR_LOWER_DEG), atol=1e-12)
    np.testing.assert_allclose([j["upper"] for j in info["joints"]], np.radians(HSR_UPPER_DEG), atol=1e-12)
    assert Path(info["urdf"]).name == "hsr_br606.urdf"


def test_info_json_axes_independent_of_offsetik(capsys):
    """The JSON axes of the HSR at q = 0, worked out from Table I by hand."""
    assert main(["info", "hsr_br606", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    expected = [(0, 0, 1), (0, -1, 0), (0, -1, 0), (0, 0, -1), (0, -1, 0), (0, 0, -1)]
    np.testing.assert_allclose([j["axis"] for j in info["joints"]], expected, atol=1e-12)


def test_info_urdf_path_with_locked_joints(capsys):
    assert main(["info", str(ODD_FRAMES_URDF)]) == 0
    out = capsys.readouterr().out
    assert "odd_frames" in out
    assert "locked" in out and "finger_left_joint" in out and "finger_right_joint" in out
    for name in ("j1", "j2", "j3", "j4", "j5", "j6"):
        assert name in out


def test_info_tip_and_base_options(capsys):
    assert main(["info", str(ODD_FRAMES_URDF), "--base", "base_link", "--tip", "link6", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["base"] == "base_link" and info["tip"] == "link6"


def test_info_unknown_robot(capsys):
    assert main(["info", "no_such_robot"]) == 1
    out, err = capsys.readouterr()
    assert out == ""
    assert "no_such_robot" in err and "error" in err
    for name in offsetik.bundled_robots():
        assert name in err
    assert "Traceback" not in err


def test_info_bad_tip(capsys):
    assert main(["info", "hsr_br606", "--tip", "flange"]) == 1
    err = capsys.readouterr().err
    assert "flange" in err and "tool0" in err


def test_no_command_is_a_usage_error_naming_the_commands(capsys):
    assert main([]) == 1
    assert "give a command: info, solve" in capsys.readouterr().err


def test_version_option(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"offsetik {offsetik.__version__}"


def test_usage_error_is_one_line_and_exits_1(capsys):
    assert main(["info"]) == 1  # missing ROBOT (the README: every error exits 1)
    err = capsys.readouterr().err
    assert "ROBOT" in err and len(err.strip().splitlines()) == 1


def test_python_dash_m(tmp_path):
    proc = _run(sys.executable, "-m", "offsetik", "--version", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"offsetik {offsetik.__version__}"


def test_python_dash_m_error_exit_code(tmp_path):
    proc = _run(sys.executable, "-m", "offsetik", "info", "no_such_robot", cwd=tmp_path)
    assert proc.returncode == 1
    assert "no_such_robot" in proc.stderr


def test_console_script_installed(tmp_path):
    script = Path(sys.executable).parent / "offsetik"
    if not script.exists():  # e.g. a venv whose bin/ is not next to the interpreter link
        script = Path(shutil.which("offsetik") or script)
    assert script.exists(), f"console script 'offsetik' not found next to {sys.executable}"
    proc = _run(str(script), "--version", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"offsetik {offsetik.__version__}"
    proc = _run(str(script), "info", "ur5", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert [j["name"] for j in json.loads(proc.stdout)["joints"]][0] == "shoulder_pan_joint"


# ----------------------------------------------------------------------------- bad calls
def _bad_call_files(tmp_path, hsr):
    poses = tmp_path / "p.npy"
    np.save(poses, hsr.fk_batch(hsr.random_q(4, np.random.default_rng(0))))
    (tmp_path / "deep.json").write_text("[" * 50000 + "]" * 50000)
    (tmp_path / "garbage.npz").write_bytes(bytes(range(256)) * 2)
    (tmp_path / "x.txt").write_text("not an output")
    saved = hsr.track(hsr.fk_batch(hsr.random_q(3, np.random.default_rng(1)))).save(tmp_path / "t.npz")
    (tmp_path / "trunc.npz").write_bytes(saved.read_bytes()[:300])
    return poses


BAD_CALLS = {
    "rpy-inf": (["solve", "hsr_br606", "--xyz", "0.9", "0", "0.9", "--rpy", "inf", "0", "0"], "finite"),
    "xyz-nan": (["solve", "hsr_br606", "--xyz", "nan", "0", "0.9"], "finite"),
    "xyz-huge": (["solve", "hsr_br606", "--xyz", "1e308", "1e308", "1e308", "--rpy", "0", "0", "0"], "metres"),
    "deep-json": (["track", "hsr_br606", "--poses", "{tmp}/deep.json"], "nested too deeply"),
    "points-huge": (["track", "hsr_br606", "--path", "line", "--points", "1000000000000"], "--points"),
    "max-iter-huge": (["track", "hsr_br606", "--path", "line", "--max-iter", "100000000000"], "--max-iter must be"),
    "track-out-missing-dir": (["track", "hsr_br606", "--path", "line", "--points", "3", "--out",
                               "{tmp}/no/o.npz"], "does not exist"),
    "batch-out-missing-dir": (["batch", "hsr_br606", "{tmp}/p.npy", "--out", "{tmp}/no/o.npz"], "does not exist"),
    "batch-out-on-a-file": (["batch", "hsr_br606", "{tmp}/p.npy", "--out", "{tmp}/x.txt"], "a file of that name"),
    "batch-out-is-input": (["batch", "hsr_br606", "{tmp}/p.npy", "--out", "{tmp}/p.npy"], "input file"),
    "reach-out-missing-dir": (["reach", "hsr_br606", "--grid", "2", "--out", "{tmp}/no/o.npz"], "does not exist"),
    "reach-grid-huge": (["reach", "hsr_br606", "--grid", "100000"], "--grid"),
    "view-truncated": (["view", "hsr_br606", "--trajectory", "{tmp}/trunc.npz", "--once"], "trunc.npz"),
    "view-garbage": (["view", "hsr_br606", "--trajectory", "{tmp}/garbage.npz", "--once"], "not an .npz"),
    "view-poses-npy": (["view", "hsr_br606", "--trajectory", "{tmp}/p.npy", "--once"], "not a solved trajectory"),
    "view-other-robot": (["view", "ur5", "--trajectory", "{tmp}/t.npz", "--once"], "hsr_br606"),
    "view-port-negative": (["view", "hsr_br606", "--port", "-1", "--once"], "--port"),
    "view-port-huge": (["view", "hsr_br606", "--port", "99999", "--once"], "--port"),
    "view-fps-nan": (["view", "hsr_br606", "--fps", "nan", "--once"], "--fps"),
    "view-pose-inf": (["view", "hsr_br606", "--pose", "inf", "0", "0", "0", "0", "0", "--once"], "finite"),
    # a collision margin without a scene checks nothing: refused, whatever its value
    "solve-margin-negative-no-scene": (["solve", "hsr_br606", "--xyz", "0.9", "0", "0.9", "--margin", "-1"],
                                       "--margin needs --scene FILE: -1 m is a collision margin"),
    "solve-margin-no-scene": (["solve", "hsr_br606", "--xyz", "0.9", "0", "0.9", "--margin", "0.01"],
                              "needs --scene"),
    "track-margin-no-scene": (["track", "hsr_br606", "--path", "line", "--points", "3", "--margin", "0.02"],
                              "needs --scene"),
    "batch-margin-no-scene": (["batch", "hsr_br606", "{tmp}/p.npy", "--out", "{tmp}/o.npz", "--margin", "-1"],
                              "needs --scene"),
    "view-margin-no-scene": (["view", "hsr_br606", "--margin", "0.1", "--once"], "needs --scene"),
    "reach-margin-no-scene": (["reach", "hsr_br606", "--grid", "2", "--collision-margin", "-1"],
                              "--margin needs --scene FILE: -1 m"),
    "solve-margin-negative": (["solve", "hsr_br606", "--xyz", "0.9", "0", "0.9", "--margin", "-1",
                               "--scene", str(Path(__file__).resolve().parents[1] / "robots" / "scenes"
                                              / "hsr_br606_demo.yaml")], "--margin must be a distance >= 0"),
    # an empty --tip is no link (it once fell back to the default tip)
    "info-tip-empty": (["info", "hsr_br606", "--tip", ""], "tip link '' is not in the URDF"),
    "solve-tip-empty": (["solve", "ur5", "--tip", "", "--xyz", "0.4", "0.1", "0.4", "--rpy", "0", "0", "0"],
                        "tip link ''"),
    # an address that is not this machine's: one line at once, not 1,000 ports and a traceback
    "view-host-foreign": (["view", "hsr_br606", "--host", "203.0.113.7", "--once"],
                          "--host 203.0.113.7: not an address of this machine"),
    "view-host-unknown": (["view", "hsr_br606", "--host", "no-such-host.invalid", "--once"],
                          "not an address or a name this machine resolves"),
}


@pytest.mark.parametrize("name", list(BAD_CALLS))
def test_bad_calls_give_one_line_and_exit_1(tmp_path, capsys, hsr, name):
    _bad_call_files(tmp_path, hsr)
    argv, words = BAD_CALLS[name]
    code = main([a.replace("{tmp}", str(tmp_path)) for a in argv])
    out, err = capsys.readouterr()
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert words in lines[0]
    assert "http" not in out  # refused before a server starts and a URL is printed


def test_unexpected_errors_are_one_line_too(monkeypatch, capsys):
    from offsetik.commands import info

    def boom(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(info, "run", boom)
    assert main(["info", "hsr_br606"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "internal error: ZeroDivisionError: a bug" in err


def test_view_and_solve_take_the_same_pose_flags():
    """``view --xyz X Y Z --rpy R P Y`` is the pose ``solve`` takes, and ``--pose`` its
    six-number shorthand; checked against a rotation built here."""
    from offsetik.cli import build_parser
    from offsetik.commands.view import _target

    parser = build_parser()
    flags = ["--xyz", "0.5", "-0.2", "0.7", "--rpy", "30", "-20", "10", "--deg"]
    a = parser.parse_args(["view", "hsr_br606", *flags])
    b = parser.parse_args(["view", "hsr_br606", "--pose", "0.5", "-0.2", "0.7", "30", "-20", "10", "--deg"])
    s = parser.parse_args(["solve", "hsr_br606", *flags])
    r, p, y = np.radians([30, -20, 10])
    Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    Rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    from offsetik.commands import pose_from_args

    for T in (_target(a), _target(b), pose_from_args(s, degrees=True)):
        np.testing.assert_allclose(T[:3, :3], Rz @ Ry @ Rx, atol=1e-15)
        np.testing.assert_allclose(T[:3, 3], [0.5, -0.2, 0.7])


# ----------------------------------------------------------------------------- solver flags
_SOLVING = {"solve": ["solve", "hsr_br606", "--xyz", "0.9", "-0.2", "0.9"],
            "track": ["track", "hsr_br606", "--path", "line", "--points", "3"],
            "batch": ["batch", "hsr_br606", "p.npy", "--out", "o.npz"],
            "reach": ["reach", "hsr_br606", "--grid", "2"],
            "demo": ["demo", "--points", "3"]}


@pytest.mark.parametrize("command", sorted(_SOLVING))
def test_every_solving_command_takes_the_solver_flags_with_the_api_defaults(command):
    """--tol, --max-iter (and --seed where the solve takes one) come from one helper, with
    Arm.ik's defaults (read from its signature here, independently of the helper)."""
    import inspect

    from offsetik.cli import build_parser

    params = inspect.signature(offsetik.Arm.ik).parameters
    args = build_parser().parse_args(_SOLVING[command])
    assert args.tol == params["tol"].default == 1e-10
    assert args.max_iter == params["max_iter"].default == 30
    if command != "reach":  # a capability map has no seed option
        assert args.seed == params["seed"].default == "exact"
    given = build_parser().parse_args(_SOLVING[command] + ["--tol", "1e-9", "--max-iter", "12"])
    assert (given.tol, given.max_iter) == (1e-9, 12)


@pytest.mark.parametrize("command", sorted(_SOLVING))
@pytest.mark.parametrize("flag, value, words", [("--tol", "0", "--tol must be a positive number"),
                                                ("--tol", "nan", "--tol must be a positive number"),
                                                ("--max-iter", "-1", "--max-iter must be a whole number")])
def test_a_bad_solver_flag_is_refused_before_any_work(command, flag, value, words, capsys, tmp_path,
                                                      monkeypatch):
    monkeypatch.chdir(tmp_path)
    np.save(tmp_path / "p.npy", np.eye(4)[None])
    assert main(_SOLVING[command] + [flag, value]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err
    assert not (tmp_path / "o.npz").exists()
