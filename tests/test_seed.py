"""The kernel's analytic seeds (``src/kernel/seed.cpp``): the virtual arm's closed form
(``offsetik._core.virtual_solve``), the IK with the offset removed.

Checked on the HSR-BR606 with d5 = 0 (a Pieper arm whose FK the test writes from Table I):
the closed form must return the 8 branches, one of them the generating configuration,
and every branch must reproduce the pose by the test's own forward kinematics.
"""

from __future__ import annotations

import math

import _oracle as O
import numpy as np
import pytest

import offsetik
from offsetik import _core
from offsetik.solver import AnalyticSolution

SPH = O.Chain.from_mdh(O.HSR_SPHERICAL_ROWS, O.HSR_LOWER, O.HSR_UPPER)
D2, A2, D3, D4, D6 = O.HSR_D2, O.HSR_A2, O.HSR_D3, O.HSR_D4, O.HSR_D6


@pytest.fixture(scope="module")
def spherical_arm(tmp_path_factory):
    path = tmp_path_factory.mktemp("analytic") / "hsr_spherical.urdf"
    path.write_text(O.chain_urdf(SPH, "hsr_spherical"))
    return offsetik.Arm.from_urdf(path)


class VirtualArm:
    """The kernel's virtual arm of ``arm`` seen as the former Python class."""

    def __init__(self, arm):
        self._k = arm.kernel

    @staticmethod
    def _pose(Rt, pt):
        T = np.eye(4)
        T[:3, :3] = np.reshape(Rt, (3, 3))
        T[:3, 3] = pt
        return T

    def _sols(self, out):
        q, exc, sing, br = out["q"], out["excess"], out["singular"], out["branch"]
        return [AnalyticSolution(tuple(q[k].tolist()), int(br[k]), float(exc[k]), bool(sing[k]))
                for k in range(len(br))]

    def solve(self, Rt, pt, hint=None):
        h = None if hint is None else np.asarray(hint, float)
        return self._sols(_core.virtual_solve(self._k, self._pose(Rt, pt), -1, h))

    def solve_branch(self, Rt, pt, branch, hint=None):
        h = None if hint is None else np.asarray(hint, float)
        return self._sols(_core.virtual_solve(self._k, self._pose(Rt, pt), branch, h))[0]


def virtual_of(arm) -> VirtualArm:
    """The virtual arm of ``arm``; its wrist centre (axis 4 ∩ 5) is checked against the one
    the test computes from the URDF's frames."""
    chain = O.Chain.from_urdf(arm.urdf_path)
    frames, _ = chain.frames(np.zeros((1, 6)))
    # MDH-generated URDFs: frame i's origin lies on axis i; O4 = origin of frame 4
    o4 = frames[3][0, :3, 3]
    np.testing.assert_allclose(arm.wrist.center, o4, atol=1e-12)
    return VirtualArm(arm)


def tup(T):
    return tuple(T[:3, :3].ravel().tolist()), tuple(T[:3, 3].tolist())


def test_eight_branches_contain_q_and_verify(spherical_arm):
    va = virtual_of(spherical_arm)
    rng = np.random.default_rng(101)
    for q in spherical_arm.random_q(200, rng):
        T = SPH.fk(q)
        sols = va.solve(*tup(T))
        assert len(sols) == 8
        assert sorted(s.branch for s in sols) == list(range(8))
        hits = [s for s in sols if O.same_mod_2pi(s.q, q, 1e-9)]
        assert len(hits) == 1, f"q={q.tolist()}: generating configuration among {len(hits)} branches"
        for s in sols:
            assert s.excess == 0.0
            assert not s.singular
            assert all(-math.pi < x <= math.pi for x in s.q)
            pe, oe = SPH.errors(s.q, T)
            assert pe < 1e-12 and oe < 1e-12, (q.tolist(), s.branch, pe, oe)
        # 8 distinct configurations (generic pose)
        assert len(O.dedup([s.q for s in sols], 1e-6)) == 8


def test_solve_branch_equals_solve(spherical_arm):
    va = virtual_of(spherical_arm)
    rng = np.random.default_rng(102)
    for q in spherical_arm.random_q(20, rng):
        Rt, pt = tup(SPH.fk(q))
        full = va.solve(Rt, pt)
        for b in range(8):
            one = va.solve_branch(Rt, pt, b)
            assert one.branch == b
            np.testing.assert_allclose(one.q, full[b].q, atol=1e-12)


def test_virtual_arm_of_the_real_hsr_is_the_d5_zero_arm(hsr):
    """Removing the offset from the real HSR (axes 5, 6 and the tool moved by O4 - O5) gives
    exactly the Table I arm with d5 = 0: its branches verify on that arm's FK."""
    chain = O.Chain.from_mdh(O.HSR_ROWS)
    frames, _ = chain.frames(np.zeros((1, 6)))
    o4 = frames[3][0, :3, 3]
    o5 = frames[4][0, :3, 3]
    off = o5 - o4
    assert np.linalg.norm(off) == pytest.approx(0.091, abs=1e-12)
    np.testing.assert_allclose(hsr.wrist.center, o4, atol=1e-12)
    np.testing.assert_allclose(hsr.wrist.offset, off, atol=1e-12)
    va = VirtualArm(hsr)  # the kernel moves axes 5, 6 and the tool by O4 - O5
    rng = np.random.default_rng(103)
    for q in hsr.random_q(50, rng):
        T = SPH.fk(q)
        sols = va.solve(*tup(T))
        assert any(O.same_mod_2pi(s.q, q, 1e-9) for s in sols)
        for s in sols:
            pe, oe = SPH.errors(s.q, T)
            assert pe < 1e-12 and oe < 1e-12


def test_out_of_reach_excess_is_the_distance_to_the_shell(spherical_arm):
    """For the HSR geometry, joints 1-3 place the wrist centre c anywhere with
    rho = sqrt(|c|^2 - (d2+d3)^2) <= a2 + d4 (axis 2 passes through the base origin, the
    arm plane is offset by d2 + d3 along it).  The excess reported is rho - (a2 + d4)."""
    va = virtual_of(spherical_arm)
    rng = np.random.default_rng(104)
    checked = near_axis = 0
    while checked < 20:
        R = O.random_rotation(rng)
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        p = rng.uniform(1.6, 3.0) * u
        c = p - D6 * R[:, 2]  # wrist centre of the spherical arm
        rho = math.sqrt(float(c @ c) - (D2 + D3) ** 2)
        expected = rho - (A2 + D4)
        assert expected > 0
        sols = va.solve(tuple(R.ravel().tolist()), tuple(p.tolist()))
        assert len(sols) == 8
        for s in sols:
            assert all(math.isfinite(x) for x in s.q)
        if math.hypot(c[0], c[1]) < (D2 + D3):
            # closer to axis 1 than the shoulder offset: theta1 has no exact solution and
            # the reported excess adds both shortfalls; it is at least the shell distance
            near_axis += 1
            for s in sols:
                assert s.excess >= expected - 1e-9
            continue
        checked += 1
        for s in sols:
            assert s.excess == pytest.approx(expected, abs=1e-9)


def test_inner_hole_excess(spherical_arm):
    """Too close to the shoulder: the 2R elbow (a2 = 0.726, d4 = 0.6305) cannot fold below
    rho = a2 - d4 = 0.0955 m; the excess is (a2 - d4) - rho."""
    va = virtual_of(spherical_arm)
    R = np.eye(3)
    # wrist centre at rho = 0.05 in the arm plane: in-plane offset u, height z, and the
    # distance from axis 1 is sqrt((d2+d3)^2 + u^2) so the theta1 subproblem is solvable
    u, z = 0.03, 0.04
    rho = math.hypot(u, z)
    c = np.array([math.hypot(D2 + D3, u), 0.0, z])
    p = c + D6 * R[:, 2]
    sols = va.solve(tuple(R.ravel().tolist()), tuple(p.tolist()))
    for s in sols:
        assert s.excess == pytest.approx((A2 - D4) - rho, abs=1e-9)


def test_wrist_singular_branch_uses_the_hint(spherical_arm):
    """theta5 = 0 aligns axes 4 and 6: theta4 + theta6 alone is determined.  The branches
    on the singular side are flagged, take theta4 from the hint, and still verify."""
    va = virtual_of(spherical_arm)
    rng = np.random.default_rng(105)
    for q in spherical_arm.random_q(10, rng):
        q = q.copy()
        q[4] = 0.0
        T = SPH.fk(q)
        sols = va.solve(*tup(T), hint=tuple(q.tolist()))
        flagged = [s for s in sols if s.singular]
        assert flagged, "no branch flagged singular at theta5 = 0"
        for s in sols:
            pe, oe = SPH.errors(s.q, T)
            # theta5 comes from an arccos at its branch point (cos = 1): about sqrt(eps)
            # = 1.5e-8 rad of it is lost there, hence the looser bound
            assert pe < 1e-7 and oe < 1e-7
        # with the hint's theta4 the generating configuration comes back exactly
        assert any(O.same_mod_2pi(s.q, q, 1e-6) for s in flagged)
