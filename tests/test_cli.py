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
    assert f"{math.radians(-218.5):.4f}" in lines["joint3"]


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


def test_no_command_prints_help(capsys):
    assert main([]) == 2
    assert "info" in capsys.readouterr().out


def test_version_option(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"offsetik {offsetik.__version__}"


def test_usage_error_exits_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["info"])  # missing ROBOT
    assert info.value.code == 2
    assert "ROBOT" in capsys.readouterr().err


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
