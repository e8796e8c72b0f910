"""What a user types (issue 22): one error style (one line on stderr, exit code 1, a "did you
mean" for options, commands, robots and links), angles that can only be degrees refused
without ``--deg``, options that would do nothing refused, ``--package-dir`` for ``package://``
meshes, and the messages a user reads.

The console script itself is run (a subprocess) where what matters is what the terminal
shows: the exit code and every line of stderr.
"""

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
from offsetik.cli import main

from conftest import MODELS, ROBOTS, serial_urdf

SCENE = ROBOTS / "scenes" / "hsr_br606_demo.yaml"


def _script() -> list[str]:
    exe = Path(sys.executable).with_name("offsetik")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "offsetik"]


def run(*args, env=None, timeout=300) -> subprocess.CompletedProcess:
    """The ``offsetik`` console script with ``args``; its exit code, stdout and stderr."""
    full = {**os.environ, **(env or {})}
    return subprocess.run([*_script(), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=full)


def one_error_line(proc, prog: str) -> str:
    """The single stderr line of a failed command (exit 1), without its prefix."""
    assert proc.returncode == 1, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"{prog}: error: "), lines[0]
    return lines[0][len(f"{prog}: error: "):]


# ----------------------------------------------------------------------------- error style
def test_a_misspelt_option_is_one_line_exit_1_with_the_nearest_option():
    msg = one_error_line(run("solve", "hsr_br606", "--xyz", "0.9", "-0.2", "0.9", "--rpy", "0",
                             "90", "0", "--degs"), "offsetik solve")
    assert "--degs" in msg and "did you mean --deg?" in msg and "offsetik solve --help" in msg


def test_a_misspelt_command_and_missing_arguments_are_one_line_exit_1():
    msg = one_error_line(run("solv", "hsr_br606"), "offsetik")
    assert "did you mean 'solve'?" in msg
    assert "ROBOT" in one_error_line(run("info"), "offsetik info")
    assert "give a command" in one_error_line(run(), "offsetik")


def test_a_misspelt_link_and_robot_get_the_nearest_name(capsys):
    assert main(["info", "hsr_br606", "--tip", "tool1"]) == 1
    err = capsys.readouterr().err
    assert "did you mean 'tool0'?" in err and "link6" in err  # the list of links stays
    assert main(["info", "ur55"]) == 1
    assert "did you mean 'ur5'?" in capsys.readouterr().err
    assert main(["info", "ur5", "--lock", "shoulder_pan=0"]) == 1  # a joint too
    err = capsys.readouterr().err
    assert "did you mean 'shoulder_pan_joint'?" in err and "wrist_3_joint" in err
    with pytest.raises(offsetik.LinkNotFoundError, match="did you mean 'tool0'"):
        offsetik.load("ur5", tip="tool_0")


def test_warnings_are_one_line_without_the_source_line(tmp_path):
    """A warning on the command line (here: a URDF without collision geometry given a scene)
    is one line ``offsetik CMD: warning: ...``: no ``sys.exit(main())`` source line."""
    urdf = tmp_path / "bare.urdf"
    urdf.write_text(serial_urdf(["revolute"] * 6))
    arm = offsetik.Arm.from_urdf(urdf)
    q = arm.random_q(rng=2)
    T = arm.fk(q)
    rpy = [math.atan2(T[2, 1], T[2, 2]), -math.asin(T[2, 0]), math.atan2(T[1, 0], T[0, 0])]
    proc = run("solve", urdf, "--xyz", *T[:3, 3], "--rpy", *rpy, "--scene", SCENE)
    lines = proc.stderr.strip().splitlines()
    warned = [ln for ln in lines if "warning:" in ln]
    assert warned and all(ln.startswith("offsetik solve: warning: ") for ln in warned), proc.stderr
    assert "collision" in warned[0]
    assert not any("sys.exit" in ln or ln.startswith(" ") for ln in lines), proc.stderr


def test_a_missing_mesh_warning_is_one_line_and_names_the_option(tmp_path):
    """``offsetik view`` of a URDF whose ``package://`` mesh is nowhere: the MeshNotFoundWarning
    is one ``offsetik view: warning:`` line (no source line), naming --package-dir."""
    text = serial_urdf(["revolute"] * 6, name="ghost").replace(
        '<link name="link2"/>',
        '<link name="link2"><visual><geometry>'
        '<mesh filename="package://ghost_pkg/meshes/link2.stl"/></geometry></visual></link>')
    urdf = tmp_path / "ghost.urdf"
    urdf.write_text(text)
    proc = run("view", urdf, "--once")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    warned = [ln for ln in lines if "warning:" in ln]
    assert len(warned) == 1 and warned[0].startswith("offsetik view: warning: "), proc.stderr
    assert "package://ghost_pkg/meshes/link2.stl" in warned[0] and "--package-dir" in warned[0]
    assert not any("sys.exit" in ln or ln.startswith(" ") for ln in lines), proc.stderr


# ----------------------------------------------------------------------------- angles
def test_rpy_in_degrees_without_deg_is_refused_not_taken_as_radians(capsys):
    assert main(["solve", "hsr_br606", "--xyz", "0.9", "-0.2", "0.9", "--rpy", "180", "0", "0"]) == 1
    err = capsys.readouterr().err
    assert "--rpy 180 0 0" in err and "add --deg" in err and "28.6 turns" in err
    assert main(["solve", "hsr_br606", "--xyz", "0.9", "-0.2", "0.9", "--rpy", "180", "0", "0",
                 "--deg", "--json"]) in (0, 1)  # in degrees it is a pose like any other
    doc = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(np.array(doc["target"])[:3, :3], np.diag([1.0, -1.0, -1.0]), atol=1e-12)


def test_joint_angles_more_than_a_turn_outside_the_limits_need_deg(capsys):
    """--ref 0 90 -90 0 0 0 (degrees, typed without --deg): the command says to add --deg
    instead of a warning that suggests numpy.radians on the command line."""
    base = ["solve", "hsr_br606", "--xyz", "0.9", "-0.2", "0.9", "--rpy"]
    assert main([*base, "0", str(math.pi / 2), "0", "--ref", "0", "90", "-90", "0", "0", "0"]) == 1
    err = capsys.readouterr().err
    assert "--ref" in err and "add --deg" in err and "numpy" not in err
    assert main([*base, "0", "90", "0", "--deg", "--ref", "0", "90", "-90", "0", "0", "0"]) == 0
    capsys.readouterr()
    assert main(["track", "hsr_br606", "--path", "line", "--q-start", "0", "90", "0", "0", "-90", "0"]) == 1
    assert "--q-start" in capsys.readouterr().err


def test_solve_needs_an_orientation(capsys):
    assert main(["solve", "hsr_br606", "--xyz", "0.9", "-0.2", "0.9"]) == 1
    err = capsys.readouterr().err
    assert "--rpy R P Y" in err and "--quat W X Y Z" in err and "--rpy 0 0 0" in err


# ----------------------------------------------------------------------------- options that do nothing
@pytest.mark.parametrize("argv, flag", [
    (["track", "hsr_br606", "--path", "line", "--radius", "0.2"], "--radius"),
    (["track", "hsr_br606", "--path", "line", "--cw"], "--cw"),
    (["track", "hsr_br606", "--path", "circle", "--size", "0.1"], "--size"),
    (["track", "hsr_br606", "--poses", "p.csv", "--size", "0.1"], "--size"),
    (["track", "hsr_br606", "--path", "line", "--dt", "0.01"], "--dt"),
    (["track", "hsr_br606", "--path", "line", "--deg"], "--deg"),
    (["reach", "hsr_br606", "--grid", "3", "--orientations", "4"], "--orientations"),
    (["reach", "hsr_br606", "--grid", "3", "--slice-z", "0.3"], "--slice-z"),
    (["view", "hsr_br606", "--once", "--fps", "10"], "--fps"),
    (["view", "hsr_br606", "--once", "--rate", "2"], "--rate"),
    (["solve", "hsr_br606", "--xyz", "0.9", "-0.2", "0.9", "--rpy", "0", "1", "0", "--margin", "0.1"], "--margin"),
])
def test_an_option_that_would_do_nothing_is_refused(argv, flag, capsys):
    assert main(argv) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and flag in err, err


def test_reach_margin_is_the_collision_margin_and_box_margin_grows_the_box(capsys):
    """--margin means one thing in every command (a collision margin, refused without a
    scene); reach's box growth is --box-margin."""
    assert main(["reach", "hsr_br606", "--grid", "2", "--margin", "0.1"]) == 1
    assert "needs --scene" in capsys.readouterr().err
    boxes = []
    for grow in ("0", "0.5"):
        assert main(["reach", "hsr_br606", "--grid", "2", "--box-margin", grow, "--json"]) == 0
        doc = json.loads(capsys.readouterr().out)
        boxes.append(np.array([doc["box_min"], doc["box_max"]]))
    size0 = boxes[0][1] - boxes[0][0]
    np.testing.assert_allclose(boxes[1][1] - boxes[1][0], 2.0 * size0, rtol=1e-9)  # 0.5 each side
    assert main(["reach", "hsr_br606", "--grid", "2", "--scene", str(SCENE), "--margin", "0.02",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["collision_margin"] == 0.02


def test_view_scene_help_says_what_view_does_with_it(capsys):
    with pytest.raises(SystemExit):
        main(["view", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "colliding ones in red" in text and "keep to solutions" not in text


# ----------------------------------------------------------------------------- files
def test_an_output_folder_that_takes_no_file_is_refused_before_solving(tmp_path, capsys):
    poses = tmp_path / "p.npy"
    arm = offsetik.load("ur5")
    np.save(poses, np.array([arm.fk(arm.random_q(rng=k)) for k in range(3)]))
    assert main(["batch", "ur5", str(poses), "--out", "/proc/x.npz"]) == 1
    err = capsys.readouterr().err
    assert "/proc/x.npz" in err and "no file can be created in folder /proc" in err
    assert ".parts" not in err


def test_the_capability_map_says_which_extra_it_needs_before_computing(tmp_path, monkeypatch, capsys):
    import importlib.util

    real = importlib.util.find_spec

    def without(*names):
        monkeypatch.setattr(importlib.util, "find_spec",
                            lambda name, *a: None if name in names else real(name, *a))

    without("distributed")
    assert main(["reach", "hsr_br606", "--voxel", "0.3", "--out", str(tmp_path / "m.zarr")]) == 1
    err = capsys.readouterr().err
    assert "offsetik[scale]" in err and "internal error" not in err
    without("matplotlib")
    assert main(["reach", "hsr_br606", "--voxel", "0.3", "--out", str(tmp_path / "m.zarr"),
                 "--slice", str(tmp_path / "s.png")]) == 1
    err = capsys.readouterr().err
    assert "--slice" in err and "matplotlib" in err
    assert not (tmp_path / "m.zarr").exists()  # refused before any computing


def test_a_slice_that_fails_after_the_map_is_computed_says_the_map_is_saved(tmp_path, monkeypatch,
                                                                           capsys):
    """The picture is the last step: when only it fails (here a plotting error), the command
    says the map is saved (and where), and the store is complete."""
    from offsetik import reach

    def broken(*args, **kwargs):
        raise offsetik.InvalidInputError("the plot broke")

    monkeypatch.setattr(reach, "plot_slice", broken)
    out = tmp_path / "m.zarr"
    assert main(["reach", "hsr_br606", "--voxel", "0.25", "--orientations", "4", "--box", "-0.5",
                 "-0.3", "0.0", "0.5", "0.2", "0.5", "--scheduler", "serial", "--no-progress",
                 "--out", str(out), "--slice", str(tmp_path / "s.png")]) == 1
    err = capsys.readouterr().err
    assert f"the map is saved in {out}" in err and "the plot broke" in err, err
    assert reach.load_map(out).complete


# ----------------------------------------------------------------------------- package folders
@pytest.fixture(scope="module")
def copied_ur5(tmp_path_factory):
    """The UR5's URDF copied away from example-robot-data: its package:// meshes are not
    beside it; and the folder that holds the package."""
    from offsetik.bundled import resolve_robot

    path, _, pkg = resolve_robot("ur5")
    copy = tmp_path_factory.mktemp("copied") / "ur5.urdf"
    shutil.copy(path, copy)
    assert "package://example-robot-data/" in copy.read_text()
    return copy, pkg[0]


def _reachable_ur5_pose():
    arm = offsetik.load("ur5")
    T = arm.fk(np.array([0.3, -1.2, 1.4, -0.6, 1.2, 0.0]))
    rpy = [math.atan2(T[2, 1], T[2, 2]), -math.asin(T[2, 0]), math.atan2(T[1, 0], T[0, 0])]
    return [*T[:3, 3], "--rpy", *rpy]


def test_a_missing_package_mesh_says_which_option_finds_it(copied_ur5, tmp_path):
    urdf, share = copied_ur5
    pose = _reachable_ur5_pose()
    far = tmp_path / "far.yaml"
    far.write_text("obstacles:\n  - name: post\n    sphere: 0.05\n    pose: {xyz: [3, 3, 3]}\n")
    msg = one_error_line(run("solve", urdf, "--tip", "tool0", "--xyz", *pose, "--scene", far),
                         "offsetik solve")
    assert "package://example-robot-data/" in msg
    assert "--package-dir DIR" in msg and "ROS_PACKAGE_PATH" in msg and "package_dirs=" in msg
    for extra, env in ((["--package-dir", share], None), ([], {"ROS_PACKAGE_PATH": share})):
        proc = run("solve", urdf, "--tip", "tool0", "--xyz", *pose, "--scene", far, *extra, env=env)
        assert proc.returncode == 0, proc.stderr
        assert "1 solution(s)" in proc.stdout or "solution(s)" in proc.stdout


def test_package_dirs_in_the_python_api(copied_ur5):
    urdf, share = copied_ur5
    scene = offsetik.Scene()
    q = np.array([0.3, -1.2, 1.4, -0.6, 1.2, 0.0])
    with pytest.raises(offsetik.URDFParseError, match="package_dirs="):
        offsetik.Arm.from_urdf(urdf, tip="tool0").collides(q, scene)
    for arm in (offsetik.Arm.from_urdf(urdf, tip="tool0", package_dirs=[share]),
                offsetik.load(str(urdf), tip="tool0", package_dirs=[share])):
        from offsetik.bundled import resolve_robot

        path, _, pkg = resolve_robot("ur5")  # the same file where it is, without the SRDF
        bundled = offsetik.Arm.from_urdf(path, tip="tool0", package_dirs=pkg)
        assert arm.collides(q, scene) == bundled.collides(q, scene)
        assert arm.clearance(q, scene)[0] == pytest.approx(bundled.clearance(q, scene)[0], abs=1e-12)


def test_every_command_that_loads_a_urdf_takes_package_dir():
    from offsetik.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        flags = {s for a in p._actions for s in a.option_strings}
        assert {"--package-dir", "--tip", "--base", "--lock"} <= flags, name


# ----------------------------------------------------------------------------- messages
def test_demo_takes_a_robot_tip_and_lock(capsys):
    assert main(["demo", "ur5", "--points", "20", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["robot"] == "ur5" and doc["points"] == 20 and doc["solved"] == 20
    arm = offsetik.load("ur5")
    np.testing.assert_allclose(doc["pose_a_rad"], np.radians([20, 90, 30, 10, -90, 0]))
    assert main(["demo", "ur5", "--points", "5", "--tip", "wrist_3_link", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["solved"] == 5
    assert arm.tip == "tool0"
    srs7 = str(MODELS / "srs7.urdf")  # seven joints: the demo runs once one is locked
    assert main(["demo", srs7, "--points", "5", "--json"]) == 1
    assert "--lock NAME=VALUE" in capsys.readouterr().err
    assert main(["demo", srs7, "--lock", "joint3=0", "--points", "5", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    locked = offsetik.Arm.from_urdf(MODELS / "srs7.urdf", locked={"joint3": 0.0})
    qa = np.clip(np.radians([20, 90, 30, 10, -90, 0]), locked.lower, locked.upper)
    np.testing.assert_allclose(doc["pose_a_rad"], qa)
    assert doc["solved"] == 5


def test_solve_says_when_its_answer_is_not_proven(capsys):
    """A numeric-only arm (srs7 with its elbow locked): the answer without --all is not
    proven the nearest; an analytic arm says nothing of the kind."""
    arm = offsetik.Arm.from_urdf(MODELS / "srs7.urdf", locked={"joint4": -1.0})
    q = arm.random_q(rng=np.random.default_rng(1))
    T = arm.fk(q)
    rpy = [math.atan2(T[2, 1], T[2, 2]), -math.asin(T[2, 0]), math.atan2(T[1, 0], T[0, 0])]
    argv = ["solve", str(MODELS / "srs7.urdf"), "--lock", "joint4=-1", "--xyz",
            *map(str, T[:3, 3]), "--rpy", *map(str, rpy)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "not proven the nearest" in out and "numeric" in out
    assert main(["solve", "ur5", "--xyz", "0.4", "0.1", "0.4", "--rpy", "0", "0", "0"]) == 0
    assert "not proven" not in capsys.readouterr().out


def test_unreachable_circle_points_are_said_out_of_reach(capsys):
    """A UR10 circle that leaves the workspace: the points no configuration reaches are
    "pose out of reach", not "no solution found from any seed" (the UR10's solver is
    complete: ik_all finds nothing there)."""
    assert main(["track", "ur10", "--path", "circle", "--radius", "1.2", "--normal", "1", "0", "0",
                 "--json"]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert doc["failed"], "the circle was meant to leave the workspace"
    for f in doc["failed"]:
        assert f["reason"].startswith("pose out of reach"), f
        assert "from any seed" not in f["reason"]


def test_print_of_a_trajectory_is_one_line():
    arm = offsetik.load("ur5")
    q0 = np.array([0.3, -1.2, 1.4, -0.6, 1.2, 0.0])
    T = arm.fk(q0)
    T2 = T.copy()
    T2[:3, 3] += [0.0, 0.1, 0.0]
    traj = arm.track(offsetik.paths.line(T, T2, 200), q_start=q0)
    text = repr(traj)
    assert "\n" not in text and len(text) < 200, text
    assert "'ur5'" in text and "200 of 200 points solved" in text
    assert str(traj) == text
    timed = traj.timed(arm, dt=0.004)
    text = repr(timed)
    assert "\n" not in text and len(text) < 200, text
    assert f"{len(timed.t)} samples every 4 ms" in text and f"{timed.t[-1]:.4g} s" in text
    assert str(timed) == text


def test_a_limit_violation_names_the_joint_and_its_place_in_q(capsys):
    """With a joint locked the chain's 4th joint is the URDF's joint5: the message names the
    joint and its index in the q the user holds (``joint5 (q[3])``), not ``q4 (joint5)``, and
    that entry of the reported configuration is outside that joint's limits by the amount said."""
    import re

    arm = offsetik.Arm.from_urdf(MODELS / "srs7.urdf", locked={"joint3": 0.0})
    assert arm.joint_names == ("joint1", "joint2", "joint4", "joint5", "joint6", "joint7")
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(400):
        r = arm.ik(arm.fk(rng.uniform(-3.5, 3.5, 6)))
        if r.reason is not offsetik.Reason.OUTSIDE_LIMITS:
            continue
        m = re.fullmatch(r"the nearest violates (\w+) \(q\[(\d)\]\) by ([0-9.e+-]+) rad", r.detail)
        assert m, r.detail
        name, k, by = m.group(1), int(m.group(2)), float(m.group(3))
        assert arm.joint_names[k] == name
        outside = max(float(arm.lower[k]) - r.q[k], r.q[k] - float(arm.upper[k]))
        assert outside == pytest.approx(by, rel=1e-5)
        seen.add(k)
    assert seen - {0, 1}, "no violation past the locked joint was met"
    T = arm.fk(np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.0]))  # joint4 beyond its 2.09 rad limit
    rpy = [math.atan2(T[2, 1], T[2, 2]), -math.asin(T[2, 0]), math.atan2(T[1, 0], T[0, 0])]
    assert main(["solve", str(MODELS / "srs7.urdf"), "--lock", "joint3=0", "--xyz",
                 *map(str, T[:3, 3]), "--rpy", *map(str, rpy)]) == 1
    text = "".join(capsys.readouterr())
    assert "joint4 (q[2])" in text and "q3 (" not in text, text
