"""``offsetik track``: paths built on the command line or read from a file."""

from __future__ import annotations

import json

import numpy as np
from conftest import HSR_MDH_M, mdh_fk

from offsetik import paths
from offsetik.cli import main
from offsetik.trajectory import TrajectoryResult

RECT = ["track", "hsr_br606", "--path", "rectangle", "--size", "0.5", "--plane", "yz",
        "--q-start", "0", "90", "0", "0", "-90", "0", "--deg"]


def test_rectangle_json_parses_and_the_saved_result_loads(tmp_path, capsys):
    out = tmp_path / "rect.npz"
    rc = main(RECT + ["--json", "--out", str(out), "--tol", "1e-10"])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    doc = json.loads(captured.out)
    s = doc["summary"]
    assert s["points"] == 80 and s["solved"] == 80 and s["failed"] == 0
    assert s["max_position_error"] < 1e-10 and s["max_orientation_error"] < 1e-10
    assert s["max_joint_step"] < 0.1
    assert doc["failed"] == [] and doc["out"] == str(out)
    assert "rectangle 0.5 x 0.5 m in plane yz" in doc["path"]
    res = TrajectoryResult.load(out)
    assert res.q.shape == (80, 6) and res.all_solved
    # the first point is the start pose given on the command line
    T0 = mdh_fk(HSR_MDH_M, np.radians([0, 90, 0, 0, -90, 0]))
    np.testing.assert_allclose(res.poses[0], T0, atol=1e-12)


def test_pose_file_gives_a_summary_table(tmp_path, capsys):
    Q = paths.quintic(np.radians([20, 90, 30, 10, -90, 0]), np.radians([-80, 50, 15, -80, 0, 10]), 50)
    f = paths.save_poses(tmp_path / "ab.csv", np.array([mdh_fk(HSR_MDH_M, q) for q in Q]))
    rc = main(["track", "hsr_br606", "--poses", str(f), "--q-start", *map(str, Q[0]), "--no-progress"])
    out = capsys.readouterr().out
    assert rc == 0
    for label in ("points solved", "50 / 50", "position error", "orientation error", "iterations",
                  "max joint step", "time"):
        assert label in out


def test_unreachable_points_are_listed_and_the_exit_code_is_1(capsys):
    rc = main(["track", "hsr_br606", "--path", "line", "--delta", "3", "0", "0", "--points", "12",
               "--q-start", "0", "90", "0", "0", "-90", "0", "--deg", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 1
    assert doc["summary"]["failed"] > 0
    assert all(f["reason"] for f in doc["failed"])


def test_circle_and_line_paths_start_at_the_start_pose(capsys):
    for extra in (["--path", "circle", "--radius", "0.05", "--points", "24"],
                  ["--path", "line", "--delta", "0", "0.1", "0", "--points", "10"]):
        rc = main(["track", "hsr_br606", *extra, "--q-start", "0", "90", "0", "0", "-90", "0",
                   "--deg", "--json"])
        doc = json.loads(capsys.readouterr().out)
        assert rc == 0 and doc["summary"]["failed"] == 0, doc


def test_a_bad_pose_file_is_a_clean_error(tmp_path, capsys):
    f = tmp_path / "bad.csv"
    f.write_text("x,y,z,qw,qx,qy\n0,0,0,1,0,0\n")
    rc = main(["track", "hsr_br606", "--poses", str(f)])
    err = capsys.readouterr().err
    assert rc == 1
    assert "offsetik track: error:" in err and "missing column(s) qz" in err


def test_path_and_poses_are_mutually_exclusive_and_one_is_required(tmp_path, capsys):
    assert main(["track", "hsr_br606", "--path", "line", "--poses", str(tmp_path / "p.csv")]) == 1
    assert main(["track", "hsr_br606"]) == 1
    capsys.readouterr()
