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


def kernel_of(arm: offsetik.Arm):
    """The arm's compiled kernel (built once per arm at load time)."""
    return arm.kernel


def _load(name: str) -> offsetik.Arm:
    if name == "odd_frames":
        return offsetik.Arm.from_urdf(ODD_FRAMES_URDF)  # as tests/test_model.py: root base, tip tool0
    return offsetik.load(name)


# odd_frames: rpy origins, a tool offset, axes 2 and 3 not parallel (FK only: the
# analytic seed does not apply to it, the kernel still computes its FK and Jacobian)
ARMS = [*offsetik.bundled_robots(), "odd_frames"]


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
    d = core.fk_many(k, np.ascontiguousarray(Q), False)
    T, J = d["poses"], d["jacobians"]
    assert T.shape == (N, 4, 4)
    assert J.size == 0
    worst, i = _worst(T, T_ref)
    assert worst < 1e-12, f"{name}: kernel FK differs from Pinocchio's by {worst:.3g} at q = {Q[i].tolist()}"
    np.testing.assert_array_equal(T[:, 3], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (N, 4)))


def test_kernel_jacobian_equals_pinocchio(case):
    name, _, k, Q, T_ref, J_ref = case
    d = core.fk_many(k, np.ascontiguousarray(Q), True)
    T, J = d["poses"], d["jacobians"]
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
    d = core.fk_many(k, np.zeros((0, 6)), True)
    T, J = d["poses"], d["jacobians"]
    assert T.shape == (0, 4, 4) and J.shape == (0, 6, 6)


def test_kernel_exp3_equals_pinocchio_and_inverts_log3():
    """The kernel's SO(3) exponential (paths' SLERP) against Pinocchio's exp3, from angles of
    1e-12 rad (its Taylor series) to nearly π, and log3(exp3(v)) = v."""
    import pinocchio as pin

    rng = np.random.default_rng(11)
    axes = rng.normal(size=(400, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    V = axes * np.logspace(-12, np.log10(3.1), 400)[:, None]
    R = core.exp3_many(V)
    ref = np.array([pin.exp3(v) for v in V])
    assert np.abs(R - ref).max() < 1e-15 * 10
    assert np.abs(core.log3_many(R) - V).max() < 1e-12
    with pytest.raises(Exception, match="rotation vectors"):
        core.exp3_many(np.zeros((3, 4)))
