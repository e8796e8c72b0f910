"""``offsetik solve``: IK of one pose from the command line.

Poses are built here from configurations by the test's own FK (:mod:`_oracle`) and given
to the command as xyz + rpy (URDF convention, R = Rz(Y) Ry(P) Rx(R)) or as a quaternion;
the printed solutions are checked by the same FK.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import _oracle as O
import numpy as np

from offsetik.cli import main

HSR_CHAIN = O.Chain.from_mdh(O.HSR_ROWS, O.HSR_LOWER, O.HSR_UPPER)
Q0 = np.radians([10, 60, -30, 20, 30, 10])


def pose_args(T, deg=False):
    rpy = np.array(O.rpy_of(T[:3, :3]))
    if deg:
        rpy = np.degrees(rpy)
    args = ["--xyz", *[repr(float(x)) for x in T[:3, 3]], "--rpy", *[repr(float(x)) for x in rpy]]
    return args + (["--deg"] if deg else [])


def quat_of(R):
    """(w, x, y, z) of a rotation matrix (Shepperd's method)."""
    t = np.trace(R)
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        return (0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s)
    i = int(np.argmax(np.diag(R)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
    v = [0.0, 0.0, 0.0]
    v[i] = 0.25 * s
    v[j] = (R[j, i] + R[i, j]) / s
    v[k] = (R[k, i] + R[i, k]) / s
    return ((R[k, j] - R[j, k]) / s, *v)


def run_json(capsys, argv):
    code = main(argv + ["--json"])
    out, err = capsys.readouterr()
    return code, json.loads(out), err


def test_json_solution_verifies(capsys):
    T = HSR_CHAIN.fk(Q0)
    code, data, _ = run_json(capsys, ["solve", "hsr_br606", *pose_args(T)])
    assert code == 0 and data["solved"] is True
    assert data["robot"] == "hsr_br606"
    assert data["joint_names"] == [f"joint{i}" for i in range(1, 7)]
    np.testing.assert_allclose(data["target"], T, atol=1e-12)
    assert len(data["solutions"]) == 1
    s = data["solutions"][0]
    q = np.array(s["q_rad"])
    np.testing.assert_allclose(np.radians(s["q_deg"]), q, atol=1e-12)
    pe, oe = HSR_CHAIN.errors(q, T)
    assert pe < 1e-10 and oe < 1e-10
    assert s["success"] is True and s["reason"] == "converged"
    assert O.in_limits(q, HSR_CHAIN.lower, HSR_CHAIN.upper)


def test_all_solutions_and_ref(capsys, hsr):
    T = HSR_CHAIN.fk(Q0)
    ref = [repr(float(x)) for x in Q0 + 0.02]
    code, data, _ = run_json(capsys, ["solve", "hsr_br606", *pose_args(T), "--all", "--ref", *ref])
    assert code == 0
    sols = [np.array(s["q_rad"]) for s in data["solutions"]]
    assert len(sols) == len(hsr.ik_all(T))
    for q in sols:
        pe, oe = HSR_CHAIN.errors(q, T)
        assert pe < 1e-10 and oe < 1e-10
    # nearest to --ref first: that is Q0
    assert np.max(np.abs(sols[0] - Q0)) < 1e-9
    d = [np.linalg.norm(q - (Q0 + 0.02)) for q in sols]
    assert d == sorted(d)


def test_degrees(capsys):
    T = HSR_CHAIN.fk(Q0)
    ref = [repr(float(x)) for x in np.degrees(Q0) + 1.0]
    code, data, _ = run_json(capsys, ["solve", "hsr_br606", *pose_args(T, deg=True), "--ref", *ref])
    assert code == 0
    q = np.array(data["solutions"][0]["q_rad"])
    assert np.max(np.abs(q - Q0)) < 1e-9


def test_quaternion(capsys):
    T = HSR_CHAIN.fk(Q0)
    w, x, y, z = quat_of(T[:3, :3])
    np.testing.assert_allclose(O.quat_matrix(w, x, y, z), T[:3, :3], atol=1e-12)
    argv = ["solve", "hsr_br606", "--xyz", *[repr(float(v)) for v in T[:3, 3]],
            "--quat", *[repr(float(v)) for v in (w, x, y, z)], "--ref", *[repr(float(v)) for v in Q0]]
    code, data, _ = run_json(capsys, argv)
    assert code == 0
    q = np.array(data["solutions"][0]["q_rad"])
    pe, oe = HSR_CHAIN.errors(q, T)
    assert pe < 1e-10 and oe < 1e-10


def test_non_unit_quaternion_is_an_error(capsys):
    code = main(["solve", "hsr_br606", "--xyz", "1", "0", "0", "--quat", "1", "1", "0", "0"])
    _, err = capsys.readouterr()
    assert code == 1
    assert "unit quaternion" in err


def test_text_output_matches_json(capsys):
    T = HSR_CHAIN.fk(Q0)
    argv = ["solve", "hsr_br606", *pose_args(T), "--all"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    _, data, _ = run_json(capsys, argv)
    n = len(data["solutions"])
    assert f"{n} solution(s) for hsr_br606" in text
    rad_lines = [ln for ln in text.splitlines() if ln.lstrip().startswith("[") and " rad " in ln]
    assert len(rad_lines) == n
    for ln, s in zip(rad_lines, data["solutions"]):
        vals = [float(v) for v in ln.split("rad")[1].split()]
        np.testing.assert_allclose(vals, s["q_rad"], atol=1e-5)


def test_unreachable_pose_exits_1(capsys):
    code = main(["solve", "hsr_br606", "--xyz", "3", "0", "0", "--rpy", "0", "0", "0"])
    out, _ = capsys.readouterr()
    assert code == 1
    assert "no solution" in out and "short by" in out
    code, data, _ = run_json(capsys, ["solve", "hsr_br606", "--xyz", "3", "0", "0", "--rpy", "0", "0", "0"])
    assert code == 1 and data["solved"] is False
    assert data["solutions"][0]["reason"] == "pose out of reach"
    assert all(math.isfinite(v) for v in data["solutions"][0]["q_rad"])


def test_outside_limits_pose_names_the_joint(capsys):
    T = HSR_CHAIN.fk(np.radians([10, 60, 45, 20, 30, 10]))  # q3 beyond 38.5 deg
    code = main(["solve", "hsr_br606", *pose_args(T)])
    out, _ = capsys.readouterr()
    assert code == 1
    assert "joint3 (q[2])" in out


def test_urdf_path_and_ur5(capsys, ur5, tmp_path):
    text, chain = O.odd_hsr_urdf()
    path = tmp_path / "odd_hsr.urdf"
    path.write_text(text)
    T = chain.fk(Q0)
    code, data, _ = run_json(capsys, ["solve", str(path), *pose_args(T), "--all"])
    assert code == 0
    assert any(np.max(np.abs(np.array(s["q_rad"]) - Q0)) < 1e-9 for s in data["solutions"])
    for s in data["solutions"]:
        pe, oe = chain.errors(np.array(s["q_rad"]), T)
        assert pe < 1e-10 and oe < 1e-10
    u5 = O.Chain.from_urdf(ur5.urdf_path)
    q = np.array([0.3, -1.1, 1.4, -0.8, 0.9, 0.6])
    T = u5.fk(q)
    code, data, _ = run_json(capsys, ["solve", "ur5", *pose_args(T), "--all"])
    assert code == 0 and 1 <= len(data["solutions"]) <= 8
    for s in data["solutions"]:
        pe, oe = u5.errors(np.array(s["q_rad"]), T)
        assert pe < 1e-10 and oe < 1e-10


def test_usage_errors(capsys):
    assert main(["solve", "hsr_br606"]) == 1  # --xyz is required
    assert main(["solve", "hsr_br606", "--xyz", "1", "0", "0", "--rpy", "0", "0", "0",
                 "--quat", "1", "0", "0", "0"]) == 1
    capsys.readouterr()


def test_python_dash_m(tmp_path):
    """The module entry point works in a fresh interpreter."""
    T = HSR_CHAIN.fk(Q0)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([sys.executable, "-m", "offsetik", "solve", "hsr_br606", *pose_args(T),
                           "--json"], capture_output=True, text=True, timeout=120, env=env, check=False)
    assert proc.returncode == 0, proc.stderr
    q = np.array(json.loads(proc.stdout)["solutions"][0]["q_rad"])
    pe, oe = HSR_CHAIN.errors(q, T)
    assert pe < 1e-10 and oe < 1e-10


# ----------------------------------------------------------------------------- --scene
DEMO_SCENE = os.path.join(os.path.dirname(__file__), "..", "robots", "scenes", "hsr_br606_demo.yaml")


def test_scene_picks_the_collision_free_solution(capsys, hsr):
    import offsetik

    scene = offsetik.Scene.load(DEMO_SCENE)
    T = HSR_CHAIN.fk(np.array([1.96, 2.87, 0.38, 0.28, 0.01, -2.91]))
    ref = ["--ref", "0", "90", "-90", "0", "0", "0"]
    _, plain, _ = run_json(capsys, ["solve", "hsr_br606", *pose_args(T, deg=True), *ref])
    code, free, _ = run_json(capsys, ["solve", "hsr_br606", *pose_args(T, deg=True), *ref,
                                      "--scene", DEMO_SCENE])
    assert code == 0 and free["solved"]
    q_plain = np.array(plain["solutions"][0]["q_rad"])
    q_free = np.array(free["solutions"][0]["q_rad"])
    assert hsr.collisions(q_plain, scene) and not hsr.collisions(q_free, scene)
    np.testing.assert_allclose(HSR_CHAIN.fk(q_free), T, atol=1e-9)
    # --all --scene lists only collision-free solutions
    _, every, _ = run_json(capsys, ["solve", "hsr_br606", *pose_args(T, deg=True), "--all",
                                    "--scene", DEMO_SCENE])
    assert every["solutions"] and all(not hsr.collides(np.array(s["q_rad"]), scene)
                                      for s in every["solutions"])


def test_bad_scene_file_is_a_clean_error(capsys, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("obstacles:\n  - {name: x, cone: [1, 2]}\n")
    code = main(["solve", "hsr_br606", "--xyz", "0.5", "0", "0.5", "--rpy", "0", "0", "0", "--scene", str(bad)])
    _, err = capsys.readouterr()
    assert code == 1
    assert "cone" in err and str(bad) in err
