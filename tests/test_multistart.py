"""offsetik.multistart and the solver class: arms outside the analytic class.

Panda chains from example-robot-data have axes 2 and 3 perpendicular: the analytic seed does
not apply.  At load time the arm says "numeric only" and why; ik, ik_all, the batches and
track still work through the kernel's Newton from many starts, flagged ``complete=False``.
Every answer is checked by Pinocchio's FK of the whole file (an independent model), and
within the limits.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import offsetik
from offsetik.bundled import example_robot_data_dir
from offsetik.cli import main
from offsetik.results import Reason

PANDA = example_robot_data_dir() / "robots/panda_description/urdf/panda.urdf"
LOCK = 0.3  # panda_joint7 locked here: the 6-joint chain panda_link0 -> panda_hand_tcp


@pytest.fixture(scope="module")
def panda():
    return offsetik.Arm.from_urdf(PANDA, locked={"panda_joint7": LOCK})


@pytest.fixture(scope="module")
def pin_fk():
    """FK of panda_hand_tcp in panda_link0 from Pinocchio's model of the whole file."""
    import pinocchio as pin

    m = pin.buildModelFromUrdf(str(PANDA))
    d = m.createData()
    tip = m.getFrameId("panda_hand_tcp", pin.BODY)
    names = [f"panda_joint{i}" for i in (1, 2, 3, 4, 5, 6)]

    def fk(q):
        x = pin.neutral(m)
        for name, v in zip(names, q):
            x[m.joints[m.getJointId(name)].idx_q] = v
        x[m.joints[m.getJointId("panda_joint7")].idx_q] = LOCK
        pin.framesForwardKinematics(m, d, x)
        return d.oMf[tip].homogeneous.copy()

    return fk


def _poses(arm, n, seed):
    Q = np.random.default_rng(seed).uniform(arm.lower, arm.upper, size=(n, 6))
    return Q, np.array([arm.fk(q) for q in Q])


def test_solver_class_is_said_at_load_time(panda, hsr, ur5):
    """Before: `info` said only "wrist general"; the first ik_all raised UnsupportedGeometryError."""
    sc = panda.solver_class
    assert (sc.kind, sc.complete, sc.label) == ("numeric", False, "numeric only")
    assert "axes 2 and 3" in sc.reason
    assert "numeric only" in repr(panda)
    for arm in (hsr, ur5):
        assert arm.solver_class.kind == "analytic" and arm.solver_class.complete
    z1 = offsetik.Arm.from_urdf(example_robot_data_dir() / "robots/z1_description/urdf/z1.urdf")
    assert z1.solver_class.label == "analytic seed + Newton" and not z1.solver_class.complete


def test_info_says_which_solver(capsys):
    assert main(["info", str(PANDA), "--base", "panda_link1"]) == 0
    out = capsys.readouterr().out
    assert "solver numeric only: the analytic seed needs axes 2 and 3 parallel" in out
    assert main(["info", "hsr_br606", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["solver"]["label"] == "analytic + complete" and info["solver"]["complete"]
    args = ["solve", str(PANDA), "--lock", "panda_joint7=0.3", "--xyz", "0.4", "0.1", "0.5",
            "--rpy", "180", "0", "0", "--deg", "--all"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "solution(s) for panda" in out and "numeric only: not proven complete" in out


def test_ik_reaches_the_pose_by_pinocchio(panda, pin_fk):
    Q, T = _poses(panda, 25, 1)
    for q, t in zip(Q, T):
        np.testing.assert_allclose(pin_fk(q), t, atol=1e-12)  # the arm is Pinocchio's panda
        r = panda.ik(t)
        assert r.success and not r.complete and r.reason == Reason.CONVERGED
        assert np.abs(pin_fk(r.q) - t).max() < 1e-9
        assert panda.within_limits(r.q)


def test_ik_all_distinct_solutions_by_pinocchio(panda, pin_fk):
    Q, T = _poses(panda, 10, 2)
    for q, t in zip(Q, T):
        sols = panda.ik_all(t)
        assert sols and all(s.success and not s.complete for s in sols)
        for s in sols:
            assert np.abs(pin_fk(s.q) - t).max() < 1e-9 and panda.within_limits(s.q)
        A = np.array([s.q for s in sols])
        d = np.linalg.norm(A[:, None] - A[None], axis=2) + np.eye(len(A))
        assert d.min() > 1e-6  # distinct
        # the configuration the pose came from is among them
        assert np.linalg.norm(A - q, axis=1).min() < 1e-6


def test_ik_with_q_ref_is_the_nearest_found(panda):
    Q, T = _poses(panda, 10, 3)
    for q, t in zip(Q, T):
        ref = np.clip(q + 0.8, panda.lower, panda.upper)
        r = panda.ik(t, q_ref=ref)
        sols = panda.ik_all(t, q_ref=ref)
        assert r.success
        assert np.linalg.norm(r.q - ref) <= np.linalg.norm(sols[0].q - ref) + 1e-9
        # ik_all with q_ref is sorted by distance to it
        dist = [np.linalg.norm(s.q - ref) for s in sols]
        assert dist == sorted(dist)


def test_limits_handling_as_on_the_analytic_path(panda, tmp_path):
    """Joint 1 narrowed to [0.9, 0.95]: a pose whose solutions all have q1 outside fails with
    OUTSIDE_LIMITS naming the joint (never NaN); one inside still succeeds."""
    import re

    text = PANDA.read_text()
    start = text.index('<joint name="panda_joint1"')
    block = text[start:text.index("</joint>", start)]
    narrowed = re.sub(r'lower="[^"]*" upper="[^"]*"', 'lower="0.9" upper="0.95"', block)
    path = tmp_path / "panda_narrow.urdf"
    path.write_text(text.replace(block, narrowed))
    narrow = offsetik.Arm.from_urdf(path, locked={"panda_joint7": LOCK})
    assert narrow.lower[0] == 0.9 and narrow.upper[0] == 0.95
    q = np.array([0.3, 0.3, 0.2, -1.5, 0.1, 1.2])
    t = panda.fk(q)
    assert all(not 0.9 <= s.q[0] <= 0.95 for s in panda.ik_all(t))
    r = narrow.ik(t)
    assert not r.success and r.reason == Reason.OUTSIDE_LIMITS and not r.complete
    assert "q1 (panda_joint1)" in r.detail and np.isfinite(r.q).all()
    q[0] = 0.92
    r = narrow.ik(panda.fk(q))
    assert r.success and 0.9 <= r.q[0] <= 0.95


def test_unreachable_pose_is_a_finite_failure(panda):
    t = np.eye(4)
    t[0, 3] = 5.0
    r = panda.ik(t)
    assert not r.success and r.reason == Reason.NO_SOLUTION and "numeric-only" in r.detail
    assert np.isfinite(r.q).all() and np.isfinite(r.position_error)
    b = panda.ik(t, best_effort=True)
    assert b.reason == Reason.BEST_EFFORT and b.position_error <= r.position_error + 1e-12
    assert panda.within_limits(b.q)
    assert panda.ik_all(t) == []


def test_batches_match_per_pose(panda):
    _, T = _poses(panda, 8, 4)
    b = panda.ik_batch(T)
    a = panda.ik_all_batch(T)
    for i in range(len(T)):
        r = panda.ik(T[i])
        assert np.array_equal(b.q[i], r.q) and b.success[i] and not b.complete[i]
        assert [s.q.tolist() for s in panda.ik_all(T[i])] == a.solutions_for(i).tolist()
    assert not a.complete.any()


def test_track_follows_a_short_line(panda, pin_fk):
    q0 = np.array([0.2, 0.1, 0.0, -1.8, 0.2, 1.5])
    T0 = panda.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += (0.05, -0.03, 0.02)
    traj = panda.track(offsetik.paths.line(T0, T1, 20), q_start=q0)
    assert traj.success.all() and traj.max_joint_step < 0.1
    for q, t in zip(traj.q, offsetik.paths.line(T0, T1, 20)):
        assert np.abs(pin_fk(q) - t).max() < 1e-9


def test_general_wrist_arm_gets_the_multistart_backup():
    """z1 (analytic seed + Newton): reachable poses that the seeds alone missed are solved."""
    z1 = offsetik.Arm.from_urdf(example_robot_data_dir() / "robots/z1_description/urdf/z1.urdf")
    Q, T = _poses(z1, 30, 5)
    for q, t in zip(Q, T):
        r = z1.ik(t)
        assert r.success and np.abs(z1.fk(r.q) - t).max() < 1e-9
        sols = z1.ik_all(t)
        assert np.linalg.norm(np.array([s.q for s in sols]) - q, axis=1).min() < 1e-6
