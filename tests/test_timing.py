"""Timed trajectories (offsetik.timing): limits at every sample, the Cartesian path kept,
rest at both ends, the optimum, refusals, files, plots, playback and the CLI.

Every check is made here against an independent computation: the FK of tests/_oracle.py
(numpy, the URDF read with the standard library) of the samples against the analytic path,
finite differences of the samples, toppra called directly on a fine grid
(scripts/check_timing.py, run as a subprocess), the limits read from the URDF with yourdfpy's
parse, the CSV read back by numpy, the Jacobian's smallest singular value by the oracle for the
default start, and a seven-segment decoder for the viewer's readout.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from dataclasses import replace

import _oracle as O
import numpy as np
import pytest
from conftest import REPO

import offsetik
from offsetik import paths
from offsetik.cli import main
from offsetik.errors import InvalidInputError, MissingDependencyError, TimingError
from offsetik.timing import TimedTrajectory

pytest.importorskip("toppra", reason="the timing extra (toppra) is part of the test extra")

SLACK = 1e-6
#: a UR5 configuration 0.02 rad from the wrist singularity (q5 = 0)
Q_NEAR_SINGULAR = np.array([0.3, -1.2, 1.5, -1.0, 0.02, 0.4])


def assert_within_limits(tt, jerk=False):
    assert np.all(np.abs(tt.qd) <= tt.velocity_limit * (1 + SLACK))
    assert np.all(np.abs(tt.qdd) <= tt.acceleration_limit * (1 + SLACK))
    if jerk:
        assert np.all(np.abs(np.diff(tt.qdd, axis=0)) / tt.dt <= tt.jerk_limit * (1 + SLACK))


@pytest.fixture(scope="module")
def ur5_line(ur5):
    """A 0.2 m line of 101 points with the orientation held."""
    q0 = np.array([0.2, -1.3, 1.6, -1.6, -1.4, 0.3])
    T0 = ur5.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.05, 0.15, -0.1]
    res = ur5.track(paths.line(T0, T1, 101, orientation="hold"), q0)
    assert res.all_solved
    return T0, T1, res


@pytest.fixture(scope="module")
def singular_line(ur5):
    """A line along base y through a pose 0.02 rad from the UR5's wrist singularity."""
    Tm = ur5.fk(Q_NEAR_SINGULAR)
    T0, T1 = Tm.copy(), Tm.copy()
    T0[1, 3] -= 0.1
    T1[1, 3] += 0.1
    res = ur5.track(paths.line(T0, T1, 201, orientation="hold"), ur5.ik(T0, q_ref=Q_NEAR_SINGULAR).q)
    assert res.all_solved and not res.restarted.any()
    return Tm, res


@pytest.fixture(scope="module")
def chain(ur5):
    """The UR5's FK by the oracle (tests/_oracle.py), not by offsetik."""
    c = O.Chain.from_urdf(ur5.urdf_path, tip=ur5.tip, base=ur5.base)
    q = ur5.random_q(5, rng=np.random.default_rng(3))
    assert np.abs(c.fk(q) - np.stack([ur5.fk(x) for x in q])).max() < 1e-9  # the same chain
    return c


def line_error(chain, q, T0, T1):
    p = chain.fk(q)[:, :3, 3]
    a, b = T0[:3, 3], T1[:3, 3]
    lam = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
    return np.linalg.norm(p - (a + lam[:, None] * (b - a)), axis=1)


# ----------------------------------------------------------------------------- the targets
def test_random_paths_meet_the_targets_on_every_bundled_arm():
    """scripts/check_timing.py (200 paths per arm by default; 4 here for CI time): limits at
    every sample and, by finite differences of q, between them; qd and qdd integrate to q and
    qd; the oracle's FK of every sample on the analytic line or arc; at rest at both ends; the
    duration within 2 % of toppra's optimum on a fine grid."""
    out = subprocess.run([sys.executable, str(REPO / "scripts" / "check_timing.py"), "--paths", "4",
                          "--seed", "7", "--json"], capture_output=True, text=True, timeout=900)
    assert out.returncode in (0, 1), out.stderr
    report = json.loads(out.stdout)
    assert set(report) == set(offsetik.bundled_robots())
    for name, r in report.items():
        assert r["violations"] == [], name
        assert r["paths"] == 4 and r["samples"] > 4 * 20, name
        assert r["velocity_excess"] <= SLACK and r["acceleration_excess"] <= SLACK, name
        assert r["fd_velocity_excess"] <= SLACK and r["fd_acceleration_excess"] <= SLACK, name
        assert r["trapezoid_ratio"] <= 1 + SLACK, name
        assert r["q_from_qd_rad"] <= 1e-4 and r["qd_from_qdd"] <= 1e-2, name
        assert r["position_error_m"] <= 1e-6 and r["backtrack"] <= 1e-9, name
        assert r["end_velocity"] == 0.0 and r["end_position_rad"] <= 1e-12, name
        assert 0.995 <= r["duration_ratio_min"] and r["duration_ratio_max"] <= 1.02, name
    assert out.returncode == 0


def test_check_timing_reports_a_violation():
    """The check can fail: a trajectory whose samples are 1 % too fast is caught by the
    velocity checks (at the samples and by finite differences) and by the optimum's."""
    sys.path.insert(0, str(REPO / "scripts"))
    import check_timing

    arm = offsetik.load("ur5")
    chain = check_timing.oracle_chain(arm)
    spec, tr, _ = check_timing.random_path(arm, chain, np.random.default_rng(11))
    tt = tr.timed(arm, dt=check_timing.DT)
    good = check_timing.check_path(chain, spec, tr, tt)
    assert good["velocity_excess"] <= SLACK and good["position_error_m"] <= 1e-6
    k = 0.95  # the same samples 5 % sooner: velocities x1.053, accelerations x1.108
    fast = replace(tt, t=tt.t * k, dt=tt.dt * k, qd=tt.qd / k, qdd=tt.qdd / k**2)
    bad = check_timing.check_path(chain, spec, tr, fast)
    assert bad["acceleration_excess"] > 0.05 and bad["fd_acceleration_excess"] > 0.05
    if good["velocity_excess"] > -0.04:  # the path reaches a velocity limit
        assert bad["velocity_excess"] > 0 and bad["fd_velocity_excess"] > 0
    assert bad["position_error_m"] == good["position_error_m"]  # the same positions
    off = replace(tt, q=tt.q + np.r_[0, 0, 0, 0, 0, 1e-5])  # wrist 3 turned by 10 µrad: on the path
    assert check_timing.check_path(chain, spec, tr, off)["end_position_rad"] > 1e-6
    bent = replace(tt, q=tt.q + np.r_[0, 0, 1e-5, 0, 0, 0])  # the elbow: off the path
    assert check_timing.check_path(chain, spec, tr, bent)["position_error_m"] > 1e-6


def test_line_samples_are_on_the_line_at_rest_at_both_ends(ur5, chain, ur5_line):
    T0, T1, res = ur5_line
    tt = res.timed(ur5, dt=0.002)
    assert_within_limits(tt)
    assert line_error(chain, tt.q, T0, T1).max() <= 1e-6
    R = chain.fk(tt.q)[:, :3, :3]
    cos = (np.einsum("ij,nij->n", T0[:3, :3], R) - 1) / 2
    assert np.arccos(np.clip(cos, -1, 1)).max() <= 1e-6
    assert np.all(tt.qd[0] == 0) and np.all(tt.qd[-1] == 0)
    np.testing.assert_allclose(tt.q[0], res.q[0], atol=1e-12)
    np.testing.assert_allclose(tt.q[-1], res.q[-1], atol=1e-12)
    # the velocities are the derivative of the positions (central differences, O(dt²))
    fd = (tt.q[2:] - tt.q[:-2]) / (2 * tt.dt)
    assert np.abs(fd - tt.qd[1:-1]).max() < 2e-2 * np.abs(tt.qd).max()
    # uniform samples, a whole number of periods
    np.testing.assert_allclose(np.diff(tt.t), 0.002, rtol=0, atol=1e-12)
    assert tt.t[0] == 0.0 and tt.duration >= tt.optimal_duration


def test_velocity_limits_are_the_urdfs_scaled(ur5, ur5_line):
    from conftest import load_yourdfpy

    urdf = load_yourdfpy(ur5.urdf_path)
    v_urdf = np.array([urdf.joint_map[n].limit.velocity for n in ur5.joint_names])
    _, _, res = ur5_line
    full = res.timed(ur5)
    half = res.timed(ur5, velocity_scale=0.5)
    np.testing.assert_array_equal(full.velocity_limit, v_urdf)
    np.testing.assert_array_equal(half.velocity_limit, 0.5 * v_urdf)
    np.testing.assert_array_equal(full.acceleration_limit, v_urdf / offsetik.config.TIMING_ACCELERATION_TIME)
    assert np.abs(half.qd).max() <= 0.5 * v_urdf.max() * (1 + SLACK)
    assert half.duration > 1.3 * full.duration  # v and a (v / 0.5 s) halved: at least √2


def test_acceleration_given_per_joint_and_from_a_joint_limits_yaml(ur5, ur5_line, tmp_path):
    _, _, res = ur5_line
    acc = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    tt = res.timed(ur5, acceleration=acc)
    np.testing.assert_array_equal(tt.acceleration_limit, acc)
    assert_within_limits(tt)
    yaml = tmp_path / "joint_limits.yaml"
    yaml.write_text("joint_limits:\n" + "".join(
        f"  {n}:\n    has_velocity_limits: true\n    max_velocity: {1.0 + j / 10}\n"
        f"    has_acceleration_limits: true\n    max_acceleration: {2.0 + j}\n"
        for j, n in enumerate(ur5.joint_names)))
    tf = res.timed(ur5, joint_limits=yaml)
    np.testing.assert_allclose(tf.velocity_limit, [1.0 + j / 10 for j in range(6)])
    np.testing.assert_allclose(tf.acceleration_limit, [2.0 + j for j in range(6)])
    assert_within_limits(tf)
    with pytest.raises(InvalidInputError, match="max_acceleration"):
        bad = tmp_path / "bad.yaml"
        bad.write_text(f"joint_limits:\n  {ur5.joint_names[0]}:\n    max_acceleration: 3\n")
        res.timed(ur5, joint_limits=bad)


def test_duration_is_within_two_percent_of_toppras_optimum_on_a_fine_grid(ur5, ur5_line):
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as tc

    _, _, res = ur5_line
    tt = res.timed(ur5, dt=0.002)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(res.q, axis=0), axis=1))])
    grid = np.linspace(0, s[-1], 4000)
    inst = algo.TOPPRA([tc.JointVelocityConstraint(tt.velocity_limit),
                        tc.JointAccelerationConstraint(tt.acceleration_limit)],
                       toppra.SplineInterpolator(s, res.q), gridpoints=grid)
    _, sd, _ = inst.compute_parameterization(0.0, 0.0)
    optimum = float(np.sum(2 * np.diff(grid) / (sd[1:] + sd[:-1])))
    assert optimum * 0.995 <= tt.duration <= 1.02 * optimum


def test_a_line_near_a_wrist_singularity_slows_down_there(ur5, chain, singular_line):
    """Issue 21's second target: the line is solved, timed within every limit, stays on the
    line, and the tool slows near the singularity; at a constant tool speed, even the average
    one of the timed trajectory, the joints would have to exceed their velocity limits."""
    Tm, res = singular_line
    tt = res.timed(ur5, dt=0.002)
    assert_within_limits(tt)
    p = chain.fk(tt.q)[:, :3, 3]
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / tt.dt  # tool speed by the oracle's FK
    k = int(np.argmin(np.abs(tt.q[:, 4])))
    assert abs(tt.q[k, 4]) < 0.02
    assert np.linalg.norm(p[k] - Tm[:3, 3]) < 0.02  # the nearest point is where it was put
    assert speed[min(k, len(speed) - 1)] < 0.1 * speed.max()
    ends = [Tm + np.r_[0, d, 0, 0][:, None] * np.eye(4)[3] for d in (-0.1, 0.1)]
    assert line_error(chain, tt.q, *ends).max() < 1e-6
    # joint rates per metre of tool motion along the solved path (finite differences of its
    # configurations over the oracle's tool positions), times the average tool speed
    P = chain.fk(res.q)[:, :3, 3]
    dq_ds = np.abs(np.diff(res.q, axis=0)) / np.linalg.norm(np.diff(P, axis=0), axis=1)[:, None]
    average = 0.2 / tt.duration  # m/s
    need = dq_ds * average / tt.velocity_limit
    assert need.max() > 1.5  # a constant speed would break a velocity limit by half ...
    worst = int(np.argmax(need.max(axis=1)))
    assert np.abs(P[worst] - Tm[:3, 3]).max() < 0.02  # ... at the singularity
    assert (np.abs(tt.qd) / tt.velocity_limit).max() > 0.99  # the timed one runs at the limit


def test_the_readme_plot_is_the_demo_scripts(chain, tmp_path):
    """docs/timing.png is drawn by scripts/timing_demo.py; the README's caption gives the tool
    speeds it prints, checked here by the oracle's FK of the trajectory it saves."""
    pytest.importorskip("matplotlib")
    png, csv = tmp_path / "t.png", tmp_path / "t.csv"
    out = subprocess.run([sys.executable, str(REPO / "scripts" / "timing_demo.py"), "--out", str(png),
                          "--csv", str(csv)], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    m = re.search(r"!\[A UR5 line passing 0\.02 rad from the wrist singularity: the tool slows from "
                  r"([\d.]+) to ([\d.]+) m/s there, wrist 3 at its velocity limit\]\(docs/timing\.png\)", readme)
    assert m, "the README's timing picture and its caption"
    assert (REPO / "docs" / "timing.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    tt = TimedTrajectory.load(csv)
    p = chain.fk(tt.q)[:, :3, 3]
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / tt.dt
    k = min(int(np.argmin(np.abs(tt.q[:, 4]))), len(speed) - 1)
    assert f"{speed.max():.2f}" == m.group(1) and f"{speed[k]:.3f}" == m.group(2)
    assert np.abs(tt.qd[:, 5]).max() >= 0.99 * tt.velocity_limit[5]  # wrist 3 at its limit (1 %)
    assert f"{speed.max():.3f} m/s at most, {speed[k]:.3f} m/s" in out.stdout


def test_corners_are_stops_and_are_not_rounded(ur5, chain):
    q0 = np.radians([-137.0, 43.5, -76.2, -62.7, -131.0, 91.1])
    T0 = ur5.fk(q0)
    res = ur5.track(paths.rectangle(T0, 0.1, 0.1, 50), q0)
    assert res.all_solved
    tt = res.timed(ur5, dt=0.002)
    assert_within_limits(tt)
    p = chain.fk(tt.q)[:, :3, 3]
    corners = res.poses[[0, 49, 99, 149], :3, 3]
    for c in corners:
        k = int(np.argmin(np.linalg.norm(p - c, axis=1)))
        assert np.linalg.norm(p[k] - c) < 1e-7  # the arm reaches the corner ...
        assert np.abs(tt.qd[k]).max() <= tt.acceleration_limit.max() * tt.dt  # ... and stops there
    # every sample lies on one of the four sides (distance to the nearest side)
    sides = [(corners[i], corners[(i + 1) % 4]) for i in range(4)]
    d = np.min([np.linalg.norm(p - (a + np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)[:, None]
                                    * (b - a)), axis=1) for a, b in sides], axis=0)
    assert d.max() < 1e-6


def test_jerk_limits_hold_on_the_sampled_accelerations(ur5, ur5_line):
    _, _, res = ur5_line
    tt = res.timed(ur5, jerk=40.0, dt=0.004)
    np.testing.assert_array_equal(tt.jerk_limit, np.full(6, 40.0))
    assert_within_limits(tt, jerk=True)
    assert np.abs(tt.qdd[[0, -1]]).max() < 1e-9  # the acceleration ramps from and to 0
    plain = res.timed(ur5, dt=0.004)
    assert np.abs(np.diff(plain.qdd, axis=0)).max() / plain.dt > 40.0  # the limit did something


def test_tool_speed_limits_hold_by_fk(ur5, chain, ur5_line):
    _, _, res = ur5_line
    tt = res.timed(ur5, tool_speed=0.05, tool_angular_speed=0.3, dt=0.004)
    T = chain.fk(tt.q)
    v = np.linalg.norm(np.diff(T[:, :3, 3], axis=0), axis=1) / tt.dt
    assert v.max() <= 0.05 * (1 + SLACK)
    assert v.max() > 0.045  # and it is used: the line runs at the tool limit
    length = np.linalg.norm(res.poses[-1, :3, 3] - res.poses[0, :3, 3])
    assert tt.duration > length / 0.05


def test_unsolved_points_and_branch_changes_are_refused_naming_the_point(ur5, ur5_line):
    _, _, res = ur5_line
    failed = replace(res, success=np.where(np.arange(len(res)) == 37, False, True))
    with pytest.raises(TimingError, match="point 37") as exc:
        failed.timed(ur5)
    assert exc.value.point == 37
    restarted = replace(res, restarted=np.arange(len(res)) == 12)
    with pytest.raises(TimingError, match="branch at point 12") as exc:
        restarted.timed(ur5)
    assert exc.value.point == 12
    far = ur5.fk(np.zeros(6))
    far2 = far.copy()
    far2[:3, 3] += [3.0, 0, 0]  # out of reach
    out = ur5.track(paths.line(far, far2, 20), np.zeros(6))
    with pytest.raises(TimingError) as exc:
        out.timed(ur5)
    assert exc.value.point == int(out.failed[0])


#: a UR5 configuration 6e-4 from the shoulder singularity (smallest singular value of J)
Q_FOLD = np.array([-1.15620487025602, -0.9272208988728359, -1.0861538727578952, 3.263300115028766,
                   0.3665870734448742, -6.141283269831349])


def test_a_path_whose_solutions_fold_at_a_singularity_is_refused_naming_the_point(ur5, chain):
    """A line starting at a near-singular configuration: the tracker's first step turns the
    joints by 0.37 rad for 2.3 mm of tool motion (not a restart), and no smooth joint motion
    between the solved points follows the line there; it is refused, naming point 0, rather
    than timed off the path.  The same line from 2 cm further on is timed on the path."""
    J, _ = chain.jacobian(Q_FOLD[None])
    assert np.linalg.svd(J[0], compute_uv=False)[-1] < 1e-3  # near a singularity (the oracle)
    T0 = ur5.fk(Q_FOLD)
    T1 = T0.copy()
    T1[:3, 3] += [-0.0385, 0.1693, -0.0970]
    res = ur5.track(paths.line(T0, T1, 77, orientation="hold"), Q_FOLD)
    assert res.all_solved and not res.restarted.any()
    with pytest.raises(TimingError, match="near point 0") as exc:
        res.timed(ur5, dt=0.002)
    assert exc.value.point == 0 and "singularity" in str(exc.value)
    later = ur5.track(res.poses[8:], res.q[8])  # 2 cm along the line
    assert later.all_solved and not later.restarted.any()
    tt = later.timed(ur5, dt=0.002)
    assert_within_limits(tt)
    assert line_error(chain, tt.q, res.poses[8], T1).max() <= 1e-6


def test_bad_options_are_named(ur5, ur5_line):
    _, _, res = ur5_line
    with pytest.raises(InvalidInputError, match="dt"):
        res.timed(ur5, dt=-1)
    with pytest.raises(InvalidInputError, match="nanoseconds"):
        res.timed(ur5, dt=1e-10)
    with pytest.raises(InvalidInputError, match="acceleration"):
        res.timed(ur5, acceleration=[1, 2, 3])
    with pytest.raises(InvalidInputError, match="velocity_scale"):
        res.timed(ur5, velocity_scale=0)
    with pytest.raises(offsetik.UnknownOptionError):
        offsetik.timing.time_parameterize(res, ur5, accel=3)


def test_missing_toppra_says_what_to_install(ur5, ur5_line, monkeypatch):
    _, _, res = ur5_line
    monkeypatch.setitem(sys.modules, "toppra", None)
    with pytest.raises(MissingDependencyError, match=r"offsetik\[timing\]"):
        res.timed(ur5)


# ----------------------------------------------------------------------------- files
@pytest.mark.parametrize("suffix", [".csv", ".json", ".npz"])
def test_files_read_back_bit_for_bit(ur5, ur5_line, tmp_path, suffix):
    _, _, res = ur5_line
    tt = res.timed(ur5, jerk=50.0, tool_speed=0.5)
    back = TimedTrajectory.load(tt.save(tmp_path / f"traj{suffix}"))
    for name in ("t", "q", "qd", "qdd", "velocity_limit", "acceleration_limit", "jerk_limit",
                 "lower", "upper"):
        np.testing.assert_array_equal(getattr(back, name), getattr(tt, name), err_msg=name)
    for name in ("joint_names", "dt", "tool_speed_limit", "tool_angular_speed_limit",
                 "optimal_duration", "robot"):
        assert getattr(back, name) == getattr(tt, name), name


def test_json_is_a_ros_joint_trajectory(ur5, ur5_line, tmp_path):
    _, _, res = ur5_line
    tt = res.timed(ur5, dt=0.008)
    doc = json.loads(tt.save(tmp_path / "t.json").read_text())
    assert doc["joint_names"] == list(ur5.joint_names)
    assert len(doc["points"]) == len(tt)
    for k in (0, 7, len(tt) - 1):
        pt = doc["points"][k]
        assert pt["positions"] == tt.q[k].tolist() and pt["velocities"] == tt.qd[k].tolist()
        assert pt["accelerations"] == tt.qdd[k].tolist()
        assert pt["time_from_start"] == {"sec": (k * 8_000_000) // 10**9,
                                         "nanosec": (k * 8_000_000) % 10**9}
    # a plain JointTrajectory without offsetik's metadata still loads
    del doc["offsetik"]
    plain = TimedTrajectory.from_ros(doc)
    np.testing.assert_array_equal(plain.q, tt.q)
    np.testing.assert_array_equal(plain.t, tt.t)
    assert plain.dt == 0.008


def test_csv_header_names_joints_and_units(ur5, ur5_line, tmp_path):
    _, _, res = ur5_line
    text = res.timed(ur5).save(tmp_path / "t.csv").read_text().splitlines()
    header = next(line for line in text if not line.startswith("#")).split(",")
    names = ur5.joint_names
    assert header == ["t [s]", *[f"q.{n} [rad]" for n in names], *[f"qd.{n} [rad/s]" for n in names],
                      *[f"qdd.{n} [rad/s^2]" for n in names]]
    assert any(line.startswith("# velocity_limit [rad/s]:") for line in text)


def test_csv_values_are_the_samples_read_by_numpy(ur5, ur5_line, tmp_path):
    """The CSV's numbers, read by numpy (not TimedTrajectory.load), are the samples exactly."""
    _, _, res = ur5_line
    tt = res.timed(ur5, dt=0.004, jerk=60.0)
    data = np.loadtxt(tt.save(tmp_path / "t.csv"), delimiter=",", comments="#", skiprows=1 + sum(
        1 for line in (tmp_path / "t.csv").read_text().splitlines() if line.startswith("#")))
    np.testing.assert_array_equal(data, np.column_stack([tt.t, tt.q, tt.qd, tt.qdd]))
    np.testing.assert_allclose(data[:, 0], np.arange(len(tt)) * 0.004, rtol=0, atol=1e-14)


def test_bad_files_are_named(tmp_path):
    from offsetik.errors import PoseFileError

    with pytest.raises(PoseFileError, match="not found"):
        TimedTrajectory.load(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_text('{"joint_names": ["a"], "points": []}')
    with pytest.raises(PoseFileError, match="no points"):
        TimedTrajectory.load(bad)
    csvf = tmp_path / "bad.csv"
    csvf.write_text("t,x\n0,1\n")
    with pytest.raises(PoseFileError, match="19 columns"):
        TimedTrajectory.load(csvf)
    with pytest.raises(InvalidInputError, match=".csv, .json or .npz"):
        TimedTrajectory(t=np.zeros(1), q=np.zeros((1, 6)), qd=np.zeros((1, 6)), qdd=np.zeros((1, 6)),
                        joint_names=tuple("abcdef"), dt=0.008, velocity_limit=np.ones(6),
                        acceleration_limit=np.ones(6)).save(tmp_path / "x.txt")


def test_garbage_values_in_a_ros_message_or_the_constructor_are_named_errors():
    """Strings, bools and objects are not numbers: from_ros refused them with a bare
    ValueError/TypeError or read "0.1" as 0.1; the constructor took any dtype."""
    import copy

    from offsetik.errors import PoseFileError

    pt = {"positions": [0.0] * 6, "velocities": [0.0] * 6, "accelerations": [0.0] * 6,
          "time_from_start": {"sec": 0, "nanosec": 0}}
    good = {"joint_names": list("abcdef"),
            "points": [pt, dict(copy.deepcopy(pt), time_from_start={"sec": 0, "nanosec": 8_000_000})]}
    tt = TimedTrajectory.from_ros(good)
    np.testing.assert_array_equal(tt.t, [0.0, 0.008])
    for path, value in [(("positions", 2), "0.1"), (("velocities", 0), True), (("accelerations", 1), None),
                        (("positions", 3), [0.1]), (("time_from_start", "nanosec"), "5"),
                        (("time_from_start", "sec"), 0.5), (("time_from_start", "sec"), True)]:
        doc = copy.deepcopy(good)
        doc["points"][1][path[0]][path[1]] = value
        with pytest.raises(PoseFileError) as err:
            TimedTrajectory.from_ros(doc)
        assert "\n" not in str(err.value) and len(str(err.value)) < 300, str(err.value)
    doc = copy.deepcopy(good)
    del doc["points"][1]["velocities"]
    with pytest.raises(PoseFileError, match="lacks or misshapes"):
        TimedTrajectory.from_ros(doc)
    z = np.zeros((1, 6))
    for bad in (z + 0j, z.astype(str), z.astype(bool), z.astype(object)):
        with pytest.raises(InvalidInputError, match="real numbers"):
            TimedTrajectory(t=np.zeros(1), q=bad, qd=z, qdd=z, joint_names=tuple("abcdef"), dt=0.008,
                            velocity_limit=np.ones(6), acceleration_limit=np.ones(6))


# ----------------------------------------------------------------------------- plots
def test_plot_draws_q_qd_qdd_with_the_limits(ur5, ur5_line, tmp_path):
    pytest.importorskip("matplotlib")
    _, _, res = ur5_line
    tt = res.timed(ur5)
    png = tmp_path / "traj.png"
    fig = tt.plot(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    axes = fig.get_axes()
    assert len(axes) == 3
    for ax, lo, hi in zip(axes, (tt.lower, -tt.velocity_limit, -tt.acceleration_limit),
                          (tt.upper, tt.velocity_limit, tt.acceleration_limit)):
        flat = {round(float(line.get_ydata()[0]), 9) for line in ax.get_lines()
                if len(set(np.asarray(line.get_ydata(), float))) == 1 and len(line.get_ydata()) == 2}
        assert {round(float(x), 9) for x in (*lo, *hi)} <= flat
    curves = [line for line in axes[1].get_lines() if len(line.get_xdata()) == len(tt)]
    np.testing.assert_array_equal(curves[0].get_ydata(), tt.qd[:, 0])
    assert len(res.timed(ur5, jerk=40.0).plot().get_axes()) == 4


# ----------------------------------------------------------------------------- playback
def _decode_clock(anim, time):
    """The number the seven-segment readout shows at ``time`` (s), from its visible tracks."""
    from offsetik.viewer import SEVEN_SEGMENTS

    state = {}
    for item in anim["animations"]:
        path = item["path"]
        if "/clock/" not in path:
            continue
        track = item["clip"]["tracks"][0]
        assert track["name"] == ".visible"
        keys = [k for k in track["keys"] if k["time"] <= time + 1e-9]  # trajectory seconds
        digit, letter = path.split("/")[-2:]
        state.setdefault(digit, set())
        if keys[-1]["value"]:
            state[digit].add(letter)
    masks = {frozenset(m): d for d, m in enumerate(SEVEN_SEGMENTS)}
    ints = sorted((k for k in state if k.startswith("i")), key=lambda k: -int(k[1:]))
    text = "".join(str(masks[frozenset(state[k])]) for k in ints if state[k])
    text += "." + "".join(str(masks[frozenset(state[k])]) for k in ("f0", "f1"))
    return float(text)


def test_viewer_plays_at_real_speed_with_a_time_readout(ur5, ur5_line, server):
    from test_viewer import animation_of

    _, _, res = ur5_line
    tt = res.timed(ur5, dt=0.002)
    v = offsetik.Viewer(ur5, server=server)
    try:
        v.play(tt, rate=0.5)
        anim = animation_of(v.scene())
    finally:
        v.close()
    robot = [a for a in anim["animations"] if "/robot/" in a["path"]]
    assert robot
    clip = robot[0]["clip"]
    assert clip["fps"] == 0.5  # key times are seconds of the trajectory, played at half speed
    times = np.array([k["time"] for k in clip["tracks"][0]["keys"]])
    assert times[0] == 0.0 and times[-1] == pytest.approx(tt.duration)
    assert np.all(np.diff(times) <= 0.01 + 1e-12)  # keyframes every 10 ms at most
    for t in (0.0, 0.123, 0.37 * tt.duration, 0.77 * tt.duration, tt.duration):
        shown = _decode_clock(anim, t)
        assert shown == pytest.approx(np.floor(t * 100 + 1e-9) / 100), t


# ----------------------------------------------------------------------------- CLI
def test_track_timed_writes_plots_and_views(tmp_path, capsys, monkeypatch):
    out, png = tmp_path / "traj.json", tmp_path / "traj.png"
    rc = main(["track", "ur5", "--path", "line", "--timed", "--dt", "0.004", "--vel-scale", "0.5",
               "--acc", "3", "--out", str(out), "--plot", str(png), "--json"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    doc = json.loads(cap.out)
    tt = TimedTrajectory.load(out)
    assert doc["timed"]["samples"] == len(tt) and doc["timed"]["duration"] == tt.duration
    assert tt.dt == 0.004 and np.all(tt.acceleration_limit == 3.0)
    assert_within_limits(tt)
    assert png.stat().st_size > 1000
    assert "best-conditioned" in doc["start"]
    monkeypatch.setenv("OFFSETIK_VIEW_ONCE", "1")
    assert main(["view", "ur5", "--traj", str(out), "--rate", "2"]) == 0
    assert "timed trajectory" in capsys.readouterr().err
    assert main(["view", "hsr_br606", "--traj", str(out)]) == 1
    assert "not hsr_br606's" in capsys.readouterr().err


def test_track_timed_refuses_an_unsolved_path_naming_the_point(tmp_path, capsys):
    rc = main(["track", "ur5", "--path", "line", "--delta", "3", "0", "0", "--timed",
               "--q-start", "0", "-1.5", "1.5", "-1.5", "-1.5", "0", "--out", str(tmp_path / "t.csv")])
    cap = capsys.readouterr()
    assert rc == 1
    assert "not timed: point" in cap.err and "was not solved" in cap.err
    assert not (tmp_path / "t.csv").exists()
    assert main(["track", "ur5", "--path", "line", "--plot", "x.png"]) == 1
    assert "add --timed" in capsys.readouterr().err
    assert main(["track", "ur5", "--path", "line", "--timed", "--out", str(tmp_path / "t.txt")]) == 1


def _sigma_min(chain, q, reach):
    """The smallest singular value of the oracle's Jacobian, linear rows divided by ``reach``."""
    J, _ = chain.jacobian(np.atleast_2d(q))
    return np.linalg.svd(np.concatenate([J[:, :3] / reach, J[:, 3:]], axis=1), compute_uv=False)[:, -1]


@pytest.mark.parametrize("robot", ["ur3", "ur5", "ur10", "hsr_br606"])
def test_default_start_solves_the_readme_paths(robot, capsys):
    """Without --q-start: every point of the README's paths solved, from a printed start that
    is not the singular middle of the ranges but better conditioned (by the oracle's
    Jacobian) than 80 % of random in-limit configurations."""
    arm = offsetik.load(robot)
    chain = O.Chain.from_urdf(arm.urdf_path, tip=arm.tip, base=arm.base)
    reach = float(np.linalg.norm(chain.fk(np.zeros(6))[:3, 3]))
    middle = 0.5 * (np.asarray(arm.lower) + np.asarray(arm.upper))
    assert _sigma_min(chain, middle, reach)[0] < 1e-9  # why the middle is a bad default
    random = _sigma_min(chain, arm.random_q(300, rng=np.random.default_rng(5)), reach)
    for extra in (["--path", "rectangle"], ["--path", "rectangle", "--size", "0.3", "0.2", "--plane", "yz"],
                  ["--path", "line"], ["--path", "circle"]):
        rc = main(["track", robot, *extra, "--json"])
        doc = json.loads(capsys.readouterr().out)
        assert rc == 0 and doc["summary"]["failed"] == 0, (robot, extra)
        assert "best-conditioned" in doc["start"]
        q = np.array(re.search(r"q_start ((?:\S+ ){5}\S+):", doc["start"]).group(1).split(), float)
        assert np.all(q >= arm.lower) and np.all(q <= arm.upper)
        sigma = _sigma_min(chain, q, reach)[0]
        assert sigma > 1e-2 and np.mean(random < sigma) >= 0.8, (robot, extra, sigma)
