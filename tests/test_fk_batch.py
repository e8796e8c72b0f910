"""The kernel's product-of-exponentials FK (Arm.fk_batch), Jacobian and SO(3) log against
Pinocchio, on arms whose base frame is not Pinocchio's world."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import ODD_FRAMES_URDF, offset_hsr_urdf

import offsetik
from offsetik import _core
from offsetik.errors import InvalidInputError


ARMS = ("hsr", "ur5", "hsr_world_root", "hsr_base_link", "odd_root", "odd_base_link")


@pytest.fixture(scope="module", params=ARMS)
def arm(request, tmp_path_factory):
    name = request.param
    if name == "hsr":
        return offsetik.load("hsr_br606")
    if name == "ur5":
        return offsetik.load("ur5")
    if name.startswith("hsr_"):
        path = offset_hsr_urdf(tmp_path_factory.mktemp("urdf"))
        # root "world" with an offset fixed joint, or base_link (not the root) as the base
        arm = offsetik.Arm.from_urdf(path, base=None if name == "hsr_world_root" else "base_link")
        assert arm._world_is_base == (name == "hsr_world_root")
        return arm
    # odd_frames: a "world" root whose fixed joint to base_link is offset and rotated
    return offsetik.Arm.from_urdf(ODD_FRAMES_URDF, base=None if name == "odd_root" else "base_link")


def _samples(arm, n=300):
    rng = np.random.default_rng(11)
    Q = arm.random_q(n, rng)
    # beyond the limits and several turns too: the kernel must not care
    Q[: n // 3] *= 2.5
    Q[0] = 0.0
    return Q


def test_fk_equals_pinocchio(arm):
    Q = _samples(arm)
    T = arm.fk_batch(Q)
    assert T.shape == (len(Q), 4, 4)
    ref = np.array([arm.fk(q) for q in Q])
    np.testing.assert_allclose(T, ref, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(T[:, 3], np.tile([0.0, 0.0, 0.0, 1.0], (len(Q), 1)))


def test_jacobian_equals_pinocchio(arm):
    Q = _samples(arm)
    J = _core.fk_many(arm.kernel, Q, True)["jacobians"]
    assert J.shape == (len(Q), 6, 6)
    ref = np.array([arm.jacobian(q) for q in Q])
    np.testing.assert_allclose(J, ref, rtol=0, atol=1e-12)


def test_fk_jacobian_together(arm):
    Q = _samples(arm, 20)
    d = _core.fk_many(arm.kernel, Q, True)
    T, J = d["poses"], d["jacobians"]
    np.testing.assert_array_equal(T, arm.fk_batch(Q))
    assert J.shape == (20, 6, 6)


def test_empty_and_bad_input():
    arm = offsetik.load("hsr_br606")
    assert arm.fk_batch(np.zeros((0, 6))).shape == (0, 4, 4)
    for bad in (np.zeros((3, 5)), np.zeros((2, 6, 1)), [[np.nan] * 6], "q"):
        with pytest.raises(InvalidInputError):
            arm.fk_batch(bad)


def _log3(Rs):
    return _core.log3_many(np.ascontiguousarray(Rs))


def test_log3_matches_pinocchio():
    rng = np.random.default_rng(3)
    Rs = np.array([pin.exp3(rng.standard_normal(3) * s)
                   for s in (1e-9, 1e-4, 0.5, 2.0, 2.9) for _ in range(40)])
    # slightly off orthonormal: Pinocchio re-orthonormalises first, so must log3
    Rs = np.concatenate([Rs, Rs + 1e-10 * rng.standard_normal(Rs.shape)])
    np.testing.assert_allclose(_log3(Rs), np.array([pin.log3(R) for R in Rs]), atol=1e-13, rtol=0)


def test_log3_near_pi_matches_pinocchio():
    # near π the log is ill-conditioned (error ~ eps / (π − θ)²) and the two
    # implementations round differently; at π they take the same axis branch
    rng = np.random.default_rng(4)
    axes = rng.standard_normal((60, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    for d, tol in ((0.05, 1e-12), (1e-3, 1e-12), (1e-7, 1e-12), (0.0, 1e-12)):
        Rs = np.array([pin.exp3(a * (np.pi - d)) for a in axes])
        got = _log3(Rs)
        ref = np.array([pin.log3(R) for R in Rs])
        if d == 0.0:  # ±axis·π are both logs of a half turn: compare up to sign
            flip = np.sum(got * ref, axis=1) < 0
            got[flip] *= -1
        np.testing.assert_allclose(got, ref, atol=tol, rtol=0, err_msg=f"pi - {d}")
