"""Answers that must not mislead: a reference far outside the limits, a result's truth value,
best effort against the plain answer, and the one-sentence failure message.

The checks are against independent references: the paper's MDH forward kinematics written
in conftest (``mdh_fk``) and a brute-force minimum over every solution ``ik_all`` returns,
expanded by whole turns.
"""

from __future__ import annotations

import contextlib
import math

import numpy as np
import pytest

import offsetik
from conftest import HSR_MDH_M, mdh_fk, rotation_angle

POSE_A_DEG = np.array([20.0, 90.0, 30.0, 10.0, -90.0, 0.0])


def _turn_variants(arm, q):
    """Every in-limit angle vector equal to ``q`` up to whole turns per joint."""
    options = []
    for i, x in enumerate(q):
        k0 = math.floor((arm.lower[i] - x) / (2 * math.pi))
        options.append([x + k * 2 * math.pi for k in range(k0, k0 + 4)
                        if arm.lower[i] - 1e-9 <= x + k * 2 * math.pi <= arm.upper[i] + 1e-9])
    grids = np.meshgrid(*options, indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1)


def _nearest_distance(arm, T, q_ref):
    """Brute force: the smallest joint-space distance from q_ref to an in-limit solution."""
    best = math.inf
    for s in arm.ik_all(T):
        V = _turn_variants(arm, s.q)
        best = min(best, float(np.min(np.linalg.norm(V - q_ref, axis=1))))
    return best


def test_degrees_as_q_ref_solve_the_pose_and_warn(hsr):
    """Item 1: Pose A's angles passed in degrees by mistake."""
    q_a = np.radians(POSE_A_DEG)
    T = hsr.fk(q_a)
    with pytest.warns(offsetik.ReferenceWarning, match=r"q_ref\[0\] \(joint1\) = 20 rad.*degrees\?"):
        r = hsr.ik(T, q_ref=POSE_A_DEG)
    assert r.success, r.message()
    assert hsr.within_limits(r.q)
    Tq = mdh_fk(HSR_MDH_M, r.q)
    assert np.linalg.norm(Tq[:3, 3] - T[:3, 3]) < 1e-9
    assert rotation_angle(Tq[:3, :3], T[:3, :3]) < 1e-9
    assert np.linalg.norm(r.q - POSE_A_DEG) == pytest.approx(_nearest_distance(hsr, T, POSE_A_DEG),
                                                            abs=1e-7)


def _warns_if_far(arm, q_ref):
    """pytest.warns(ReferenceWarning) when q_ref is more than a turn outside a limit, else
    nothing (and any warning fails the test, filterwarnings = error)."""
    far = np.any(q_ref < arm.lower - 2 * math.pi) or np.any(q_ref > arm.upper + 2 * math.pi)
    return pytest.warns(offsetik.ReferenceWarning) if far else contextlib.nullcontext()


@pytest.mark.parametrize("shift", [9.0, 10.0, 25.0, -40.0])
def test_a_reference_turns_outside_the_limits_still_gets_the_nearest_solution(hsr, shift):
    """q_ref = a solution + ``shift`` rad on one joint: +9 rad worked before, +10 did not."""
    rng = np.random.default_rng(int(abs(shift)))
    for _ in range(3):
        q = hsr.random_q(rng=rng)
        T = hsr.fk(q)
        q_ref = q.copy()
        q_ref[rng.integers(6)] += shift
        with _warns_if_far(hsr, q_ref):
            r = hsr.ik(T, q_ref)
        assert r.success, r.message()
        assert hsr.within_limits(r.q)
        assert np.linalg.norm(r.q - q_ref) == pytest.approx(_nearest_distance(hsr, T, q_ref), abs=1e-7)
        # batch: the same answer, pose by pose
        with _warns_if_far(hsr, q_ref):
            b = hsr.ik_batch(T[None], q_ref[None])
        np.testing.assert_array_equal(b.q[0], r.q)


def test_a_reference_within_a_turn_of_the_limits_does_not_warn(hsr):
    q = np.radians(POSE_A_DEG)
    q_ref = q.copy()
    q_ref[0] = hsr.upper[0] + 6.0  # outside, but less than a turn: a wrapped angle, not degrees
    r = hsr.ik(hsr.fk(q), q_ref)  # filterwarnings = error: a warning fails this test
    assert r.success


def test_track_warns_once_for_a_start_in_degrees(hsr):
    q_a = np.radians(POSE_A_DEG)
    T0 = hsr.fk(q_a)
    T1 = T0.copy()
    T1[:3, 3] += (0.0, 0.03, 0.0)
    with pytest.warns(offsetik.ReferenceWarning, match=r"q_start\[0\]") as record:
        res = hsr.track(offsetik.paths.line(T0, T1, 4), q_start=POSE_A_DEG)
    assert len(record) == 1
    assert res.success[1:].all()  # point 0 jumps from the bogus start; the rest follow


def test_truth_of_a_result_is_its_success(hsr):
    """Item 3."""
    T = hsr.fk(np.radians(POSE_A_DEG))
    far = T.copy()
    far[:3, 3] += (3.0, 0.0, 0.0)
    ok, bad = hsr.ik(T), hsr.ik(far)
    assert ok.success and bool(ok) is True
    assert not bad.success and bool(bad) is False
    if bad:
        pytest.fail("`if arm.ik(T):` passed on a failed solve")
    good_path = hsr.track(np.array([T, T]), np.radians(POSE_A_DEG))
    mixed = hsr.track(np.array([T, far]), np.radians(POSE_A_DEG))
    assert bool(good_path) is True and bool(mixed) is False and len(mixed) == 2


def _residual2(q, T):
    Tq = mdh_fk(HSR_MDH_M, q)
    return float(np.sum((Tq[:3, 3] - T[:3, 3]) ** 2) + rotation_angle(Tq[:3, :3], T[:3, :3]) ** 2)


def test_best_effort_is_never_further_than_the_plain_answer(hsr):
    """Item 4: on unreachable poses best effort (least squares on [dP; dAng]) is within the
    limits and never further from the pose than the plain answer, measured by the MDH FK."""
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(12):
        T = hsr.fk(hsr.random_q(rng=rng))
        d = rng.normal(size=3)
        T[:3, 3] += d / np.linalg.norm(d) * rng.uniform(0.3, 4.5)
        plain = hsr.ik(T)
        if plain.success:
            continue
        best = hsr.ik(T, best_effort=True)
        checked += 1
        assert best.reason is offsetik.Reason.BEST_EFFORT and not best.success
        assert hsr.within_limits(plain.q) and hsr.within_limits(best.q)
        e_plain, e_best = _residual2(plain.q, T), _residual2(best.q, T)
        assert e_best <= e_plain + 1e-12, (e_best, e_plain)
        # the reported errors are the configuration's
        assert best.position_error ** 2 + best.orientation_error ** 2 == pytest.approx(e_best, rel=1e-9)
        assert plain.position_error ** 2 + plain.orientation_error ** 2 == pytest.approx(e_plain, rel=1e-9)
    assert checked >= 8


def test_the_limits_message_states_each_fact_once(hsr):
    """Item 7: one sentence, no "violate the joint limits: outside joint limits"."""
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # --rpy 180 0 0: the README's former pose
    T[:3, 3] = (0.9, -0.2, 0.9)
    r = hsr.ik(T)
    assert r.reason is offsetik.Reason.OUTSIDE_LIMITS
    msg = r.message()
    assert msg.startswith("solutions exist but violate the joint limits: the nearest violates joint3 (q[2]) by")
    assert msg.count("limits") == 1 and msg.count("violate") == 2 and "outside joint limits" not in msg
    far = T.copy()
    far[:3, 3] = (3.0, 0.0, 0.5)
    out = hsr.ik(far).message()
    assert out.startswith("pose out of reach: short by ") and out.count("reach") == 1
