"""The compiled kernel (offsetik._core) against Pinocchio: FK and geometric Jacobian.

``arm.fk`` and ``arm.jacobian`` are Pinocchio's; the kernel computes the same quantities by
its own product of exponentials from the screw axes.  10,000 random configurations per
arm, compared in one vectorised step per arm.
"""

from __future__ import annotations

import numpy as np
import pytest

import offsetik
import offsetik._core as core
from conftest import ODD_FRAMES_URDF

N = 10_000
WRIST_KIND = {"spherical": 0, "offset": 1, "general": 2}


def kernel_of(arm: offsetik.Arm):
    """The arm's compiled kernel (to become ``arm._kernel``)."""
    w = arm.wrist
    return core.Kernel(
        np.ascontiguousarray(arm.screw_axes, dtype=float),
        np.ascontiguousarray(arm.fk(np.zeros(6))),
        np.ascontiguousarray(arm.lower, dtype=float),
        np.ascontiguousarray(arm.upper, dtype=float),
        WRIST_KIND[w.kind],
        np.ascontiguousarray(w.center, dtype=float),
        np.array([np.zeros(3), -w.offset, -w.offset], dtype=float),
        3.0,
    )


def _load(name: str) -> offsetik.Arm:
    if name == "odd_frames":
        return offsetik.Arm.from_urdf(ODD_FRAMES_URDF)  # as tests/test_model.py: root base, tip tool0
    return offsetik.load(name)


_ODD = pytest.param(
    "odd_frames",
    marks=pytest.mark.xfail(
        raises=offsetik.UnsupportedGeometryError,
        strict=True,
        reason="the kernel's ArmConstants rejects arms whose axes 2 and 3 are not parallel (the analytic "
        "seed's precondition), so it cannot be built for odd_frames.urdf even to compute its FK",
    ),
)
ARMS = [*offsetik.bundled_robots(), _ODD]


def _random_q(arm, rng, n):
    # within the limits, and beyond them (FK is defined everywhere), and exactly 0
    q = arm.random_q(n, rng)
    q[: n // 4] = rng.uniform(-2 * np.pi, 2 * np.pi, (n // 4, 6))
    q[0] = 0.0
    return q


@pytest.fixture(scope="module", params=ARMS)
def case(request):
    arm = _load(request.param)
    k = kernel_of(arm)
    rng = np.random.default_rng(20240606)
    Q = _random_q(arm, rng, N)
    T_ref = np.array([arm.fk(q) for q in Q])
    J_ref = np.array([arm.jacobian(q) for q in Q])
    return request.param, arm, k, Q, T_ref, J_ref


def _worst(a, b):
    d = np.abs(a - b).reshape(len(a), -1).max(axis=1)
    i = int(np.argmax(d))
    return d[i], i


def test_kernel_fk_equals_pinocchio(case):
    name, _, k, Q, T_ref, _ = case
    T, J = core.fk_many(k, np.ascontiguousarray(Q), False)
    assert T.shape == (N, 4, 4)
    assert J.size == 0
    worst, i = _worst(T, T_ref)
    assert worst < 1e-12, f"{name}: kernel FK differs from Pinocchio's by {worst:.3g} at q = {Q[i].tolist()}"
    np.testing.assert_array_equal(T[:, 3], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (N, 4)))


def test_kernel_jacobian_equals_pinocchio(case):
    name, _, k, Q, T_ref, J_ref = case
    T, J = core.fk_many(k, np.ascontiguousarray(Q), True)
    assert J.shape == (N, 6, 6)
    worst, i = _worst(J, J_ref)
    assert worst < 1e-12, f"{name}: kernel Jacobian differs from Pinocchio's by {worst:.3g} at q = {Q[i].tolist()}"
    # the pose computed with the Jacobian is the same pose
    worst, i = _worst(T, T_ref)
    assert worst < 1e-12, f"{name}: FK with jacobian=True differs by {worst:.3g} at q = {Q[i].tolist()}"


def test_kernel_fk_many_rejects_wrong_shapes():
    k = kernel_of(offsetik.load("ur5"))
    with pytest.raises(offsetik.OffsetIKError, match="wrong shape"):
        core.fk_many(k, np.zeros((3, 5)), False)
    T, J = core.fk_many(k, np.zeros((0, 6)), True)
    assert T.shape == (0, 4, 4) and J.shape == (0, 6, 6)
