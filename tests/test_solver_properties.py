"""Property tests (hypothesis) of ``Arm.ik`` / ``Arm.ik_all``.

Examples are derandomised; Hypothesis also mixes in literal constants it finds in the
loaded (non-test) modules, so every offsetik module is imported first to make the examples
the same whichever tests ran before.  The checks use the test's own forward kinematics
(:mod:`_oracle`).
"""

from __future__ import annotations

import math

import _oracle as O
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import offsetik
from offsetik.results import Reason


def _import_all_offsetik_modules():
    """Hypothesis mixes literal constants found in the loaded non-test modules into the
    examples it draws.  Loading every offsetik module up front makes the examples
    independent of which other test modules ran first (they still change when the
    package's source does)."""
    import importlib
    import pkgutil

    for info in pkgutil.walk_packages(offsetik.__path__, "offsetik."):
        if info.name.endswith("__main__"):
            continue  # runs the command line
        try:
            importlib.import_module(info.name)
        except Exception:  # an optional dependency missing: its constants stay out
            pass


_import_all_offsetik_modules()

HSR_CHAIN = O.Chain.from_mdh(O.HSR_ROWS, O.HSR_LOWER, O.HSR_UPPER)
SETTINGS = settings(max_examples=50, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])

_ARMS: dict = {}


def arm_and_chain(name):
    if name not in _ARMS:
        if name == "hsr":
            _ARMS[name] = (offsetik.load("hsr_br606"), HSR_CHAIN)
        else:
            arm = offsetik.load("ur5")
            _ARMS[name] = (arm, O.Chain.from_urdf(arm.urdf_path))
    return _ARMS[name]


def q_strategy(lower, upper):
    return st.tuples(*[st.floats(float(lo), float(hi), allow_nan=False, allow_infinity=False)
                       for lo, hi in zip(lower, upper)]).map(np.array)


def smallest_singular_value(chain, q) -> float:
    J, _ = chain.jacobian(np.asarray(q)[None])
    return float(np.linalg.svd(J[0], compute_uv=False)[-1])


def check_contains(name, q):
    arm, chain = arm_and_chain(name)
    T = chain.fk(q)
    res = arm.ik_all(T)
    for r in res:
        pe, oe = chain.errors(r.q, T)
        assert pe < 1e-10 and oe < 1e-10
        assert O.in_limits(r.q, chain.lower, chain.upper)
        assert np.all(np.isfinite(r.q))
    assert res, f"no solution for the pose of q = {q.tolist()}"
    sigma = smallest_singular_value(chain, q)
    if sigma > 1e-6:
        assert any(O.same_mod_2pi(r.q, q, 1e-6) for r in res), (
            f"q = {q.tolist()} (sigma_min {sigma:.2e}) not among {[r.q.tolist() for r in res]}")
    else:
        # singular q: a double root (pose error quadratic in the joint error, so ~1e-5 rad
        # of slack at tol 1e-10) or a family (UR5, theta5 = 0: any member will do, flagged)
        near = any(O.same_mod_2pi(r.q, q, 1e-4) for r in res)
        assert near or any(r.singular for r in res), (q.tolist(), [r.q.tolist() for r in res])


@SETTINGS
@given(q=q_strategy(O.HSR_LOWER, O.HSR_UPPER))
def test_hsr_ik_all_contains_q(q):
    check_contains("hsr", q)


def _ur5_known_bad(q) -> bool:
    """Configurations in the two regions where the solver is known to miss solutions,
    each pinned by an xfail regression test in test_scan.py:

    * the elbow within 1 mrad of stretched or folded (sin theta3 ~ 0): the elbow-up and
      elbow-down solutions, ~2 theta3 apart, come back as one (test_known_missed_poses,
      e.g. q = (0, 0, -6.1e-5, 0, 1, 0) found by this property);
    * that together with the wrist singularity (sin theta5 = 0): no solution at all
      (test_ur5_stretched_elbow_and_wrist_singular).

    Hypothesis draws such exact values often (zeros, tiny floats), so they are kept out of
    the property to let it guard everything else."""
    return abs(math.sin(q[2])) < 1e-3


@SETTINGS
@given(q=q_strategy(np.full(6, -2 * math.pi), np.full(6, 2 * math.pi)).filter(
    lambda q: abs(q[2]) <= math.pi and not _ur5_known_bad(q)))
def test_ur5_ik_all_contains_q(q):
    check_contains("ur5", q)


# ----------------------------------------------------------------------------- random poses
quaternions = st.tuples(*[st.floats(-1.0, 1.0) for _ in range(4)]).filter(
    lambda v: sum(x * x for x in v) > 0.01)
directions = st.tuples(*[st.floats(-1.0, 1.0) for _ in range(3)]).filter(
    lambda v: sum(x * x for x in v) > 0.01)
radii = st.floats(0.0, 3.0)


def pose_from(quat, direction, radius):
    d = np.array(direction) / np.linalg.norm(direction)
    return O.homog(O.quat_matrix(*quat), radius * d)


def check_random_pose(name, T):
    arm, chain = arm_and_chain(name)
    res = arm.ik_all(T)
    for r in res:
        assert np.all(np.isfinite(r.q))
        pe, oe = chain.errors(r.q, T)
        assert pe < 1e-10 and oe < 1e-10, (r.q, pe, oe)
        assert O.in_limits(r.q, chain.lower, chain.upper)
        assert r.success
    r = arm.ik(T)
    assert np.all(np.isfinite(r.q))
    assert math.isfinite(r.position_error) and math.isfinite(r.orientation_error)
    if r.success:
        pe, oe = chain.errors(r.q, T)
        assert pe < 1e-10 and oe < 1e-10
        assert O.in_limits(r.q, chain.lower, chain.upper)
    else:
        assert r.reason in (Reason.OUT_OF_REACH, Reason.OUTSIDE_LIMITS, Reason.NO_SOLUTION,
                            Reason.MAX_ITER), r
        assert r.message()
    # ik and ik_all agree on whether the pose can be reached within the limits
    assert r.success == bool(res), (r, len(res))
    if not r.success and r.reason is not Reason.OUTSIDE_LIMITS:
        b = arm.ik(T, best_effort=True)
        assert b.reason is Reason.BEST_EFFORT and not b.success
        assert np.all(np.isfinite(b.q))
        assert O.in_limits(b.q, chain.lower, chain.upper)
        # its reported residual is the true one
        pe, oe = chain.errors(b.q, T)
        assert b.position_error == pytest.approx(pe, abs=1e-9)
    elif r.reason is Reason.OUTSIDE_LIMITS:
        # a genuine solution, only outside the limits
        pe, oe = chain.errors(r.q, T)
        assert pe < 1e-10 and oe < 1e-10
        assert not O.in_limits(r.q, chain.lower, chain.upper)


@SETTINGS
@given(quat=quaternions, direction=directions, radius=radii)
def test_hsr_random_poses_never_break(quat, direction, radius):
    check_random_pose("hsr", pose_from(quat, direction, radius))


@SETTINGS
@given(quat=quaternions, direction=directions, radius=radii)
def test_ur5_random_poses_never_break(quat, direction, radius):
    check_random_pose("ur5", pose_from(quat, direction, radius))


@SETTINGS
@given(quat=quaternions, direction=directions, radius=st.floats(0.0, 1.3))
def test_hsr_poses_inside_the_workspace_shell(quat, direction, radius):
    """Positions within 1.3 m of the base (inside the reach sphere of 1.37 m + tool), where
    most poses are reachable: same checks, more solutions exercised."""
    check_random_pose("hsr", pose_from(quat, direction, radius))
