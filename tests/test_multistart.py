"""The kernel's multi-start Newton (all.cpp) and the solver class: an arm no complete method takes.

Every legitimate 6R chain has a complete method (spherical and offset wrists, Pieper's
three meeting axes, the general 6R elimination: tests/test_general.py).  What is left is a
kinematically deficient chain: tests/models/srs7.urdf with its elbow (joint 4) locked has
axes 1, 2, 3 meeting and axes 4, 5, 6 meeting a fixed distance apart, so it reaches only a
5-dimensional set of poses, each on a one-parameter family of solutions, and no
arrangement of the elimination passes its self-test.  The arm says "numeric only" and why;
ik, ik_all, the batches and track still work through the kernel's Newton from many starts,
flagged ``complete=False``.  Every answer is checked by the test oracle's FK (numpy, read
from the URDF) and within the limits.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import _oracle as O
import offsetik
from offsetik.bundled import example_robot_data_dir
from offsetik.cli import main
from offsetik.results import Reason

SRS7 = Path(__file__).resolve().parent / "models" / "srs7.urdf"
PANDA = example_robot_data_dir() / "robots/panda_description/urdf/panda.urdf"
LOCK = -1.0  # joint4, the elbow, locked here


@pytest.fixture(scope="module")
def deficient():
    return offsetik.Arm.from_urdf(SRS7, locked={"joint4": LOCK})


@pytest.fixture(scope="module")
def oracle_fk():
    chain = O.Chain.from_urdf(SRS7, tip="tool0").locked(3, LOCK)
    return chain.fk


def _poses(arm, n, seed):
    Q = np.random.default_rng(seed).uniform(arm.lower, arm.upper, size=(n, 6))
    return Q, np.array([arm.fk(q) for q in Q])


def test_solver_class_is_said_at_load_time(deficient, hsr, ur5):
    sc = deficient.solver_class
    assert (sc.kind, sc.complete, sc.label) == ("numeric", False, "numeric only")
    assert "self-test" in sc.reason
    assert "numeric only" in repr(deficient)
    for arm in (hsr, ur5):
        assert arm.solver_class.kind == "analytic" and arm.solver_class.complete
    panda = offsetik.Arm.from_urdf(PANDA, locked={"panda_joint7": 0.3})
    assert panda.solver_class.label == "analytic + complete" and panda.solver_class.method == "pieper"
    z1 = offsetik.Arm.from_urdf(example_robot_data_dir() / "robots/z1_description/urdf/z1.urdf")
    assert z1.solver_class.label == "general 6R + complete" and z1.solver_class.complete


def test_info_says_which_solver(capsys):
    assert main(["info", str(SRS7), "--lock", f"joint4={LOCK}"]) == 0
    out = capsys.readouterr().out
    assert "solver numeric only: no arrangement of the general 6R elimination" in out
    assert main(["info", "hsr_br606", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["solver"]["label"] == "analytic + complete" and info["solver"]["complete"]
    q = np.array([0.3, -0.4, 0.5, 0.6, 0.2, -0.1])
    T = offsetik.Arm.from_urdf(SRS7, locked={"joint4": LOCK}).fk(q)
    args = ["solve", str(SRS7), "--lock", f"joint4={LOCK}", "--xyz", *map(str, T[:3, 3]),
            "--quat", *map(str, _quat(T[:3, :3])), "--all"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "solution(s) for srs7" in out and "numeric only: not proven complete" in out


def _quat(R):
    w = 0.5 * np.sqrt(max(1e-12, 1.0 + R[0, 0] + R[1, 1] + R[2, 2]))
    return (w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w))


def test_ik_reaches_the_pose_by_the_oracle(deficient, oracle_fk):
    Q, T = _poses(deficient, 25, 1)
    for q, t in zip(Q, T):
        np.testing.assert_allclose(oracle_fk(q), t, atol=1e-12)  # the arm is the URDF's
        r = deficient.ik(t)
        assert r.success and not r.complete and r.reason == Reason.CONVERGED
        assert np.abs(oracle_fk(r.q) - t).max() < 1e-9
        assert deficient.within_limits(r.q)


def test_ik_all_distinct_solutions_by_the_oracle(deficient, oracle_fk):
    Q, T = _poses(deficient, 10, 2)
    for q, t in zip(Q, T):
        sols = deficient.ik_all(t)
        assert sols and all(s.success and not s.complete for s in sols)
        for s in sols:
            assert np.abs(oracle_fk(s.q) - t).max() < 1e-9 and deficient.within_limits(s.q)
        A = np.array([s.q for s in sols])
        d = np.linalg.norm(A[:, None] - A[None], axis=2) + np.eye(len(A))
        assert d.min() > 1e-6  # distinct


def test_ik_with_q_ref_is_the_nearest_found(deficient):
    Q, T = _poses(deficient, 10, 3)
    for q, t in zip(Q, T):
        ref = np.clip(q + 0.8, deficient.lower, deficient.upper)
        r = deficient.ik(t, q_ref=ref)
        sols = deficient.ik_all(t, q_ref=ref)
        assert r.success
        assert np.linalg.norm(r.q - ref) <= np.linalg.norm(sols[0].q - ref) + 1e-9
        # ik_all with q_ref is sorted by distance to it
        dist = [np.linalg.norm(s.q - ref) for s in sols]
        assert dist == sorted(dist)


def test_limits_handling_as_on_the_analytic_path(deficient, tmp_path):
    """Joint 1 narrowed to [0.9, 0.95]: a pose whose solutions found all have q1 outside
    fails with OUTSIDE_LIMITS naming the joint (never NaN); one inside still succeeds."""
    import re

    text = SRS7.read_text()
    start = text.index('<joint name="joint1"')
    block = text[start:text.index("</joint>", start)]
    narrowed = re.sub(r'lower="[^"]*" upper="[^"]*"', 'lower="0.9" upper="0.95"', block)
    path = tmp_path / "srs7_narrow.urdf"
    path.write_text(text.replace(block, narrowed))
    narrow = offsetik.Arm.from_urdf(path, locked={"joint4": LOCK})
    assert narrow.lower[0] == 0.9 and narrow.upper[0] == 0.95
    q = np.array([-1.2, -0.3, -2.8, -2.2, 0.7, 0.9])  # its family keeps q1 outside [0.9, 0.95]
    t = deficient.fk(q)
    assert all(not 0.9 <= s.q[0] <= 0.95 for s in deficient.ik_all(t))
    r = narrow.ik(t)
    assert not r.success and r.reason == Reason.OUTSIDE_LIMITS and not r.complete
    assert "joint1 (q[0])" in r.detail and np.isfinite(r.q).all()
    q[0] = 0.92
    r = narrow.ik(deficient.fk(q))
    assert r.success and 0.9 <= r.q[0] <= 0.95


def test_unreachable_pose_is_a_finite_failure(deficient):
    t = np.eye(4)
    t[0, 3] = 5.0
    r = deficient.ik(t)
    assert not r.success and r.reason == Reason.NO_SOLUTION and "numeric-only" in r.detail
    assert np.isfinite(r.q).all() and np.isfinite(r.position_error)
    b = deficient.ik(t, best_effort=True)
    assert b.reason == Reason.BEST_EFFORT and b.position_error <= r.position_error + 1e-12
    assert deficient.within_limits(b.q)
    assert deficient.ik_all(t) == []


def test_batches_match_per_pose(deficient):
    _, T = _poses(deficient, 8, 4)
    b = deficient.ik_batch(T)
    a = deficient.ik_all_batch(T)
    for i in range(len(T)):
        r = deficient.ik(T[i])
        assert np.array_equal(b.q[i], r.q) and b.success[i] and not b.complete[i]
        assert [s.q.tolist() for s in deficient.ik_all(T[i])] == a.solutions_for(i).tolist()
    assert not a.complete.any()


def test_track_follows_a_short_path(deficient, oracle_fk):
    """A path the arm can follow (poses of a short joint-space motion: the deficient arm
    reaches only a 5-dimensional set of poses)."""
    qa = np.array([0.2, 0.1, 0.0, 0.6, 0.2, 1.5])
    qb = qa + np.array([0.05, -0.04, 0.03, 0.02, -0.05, 0.04])
    poses = np.array([oracle_fk(q) for q in O.quintic(qa, qb, 20)])
    traj = deficient.track(poses, q_start=qa)
    assert traj.success.all() and traj.max_joint_step < 0.1
    for q, t in zip(traj.q, poses):
        assert np.abs(oracle_fk(q) - t).max() < 1e-9
