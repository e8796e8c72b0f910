"""Vectorised product-of-exponentials FK and Jacobian (offsetik.poe) against Pinocchio."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import ODD_FRAMES_URDF, ROBOTS

import offsetik
from offsetik import poe
from offsetik.errors import InvalidInputError


def offset_hsr_urdf(directory) -> Path:
    """The HSR-BR606 under a new root link ``world``, joined to ``base_link`` by a fixed
    joint with an offset and a rotation."""
    text = (ROBOTS / "hsr_br606.urdf").read_text()
    head = '<robot name="hsr_br606">'
    assert head in text
    extra = (
        '\n  <link name="world"/>\n'
        '  <joint name="world_to_base" type="fixed">\n'
        '    <parent link="world"/>\n    <child link="base_link"/>\n'
        '    <origin xyz="0.4 -0.3 0.2" rpy="0.2 -0.1 0.8"/>\n  </joint>\n'
    )
    path = Path(directory) / "hsr_offset_root.urdf"
    path.write_text(text.replace(head, head + extra, 1))
    return path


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
    # beyond the limits and several turns too: POE must not care
    Q[: n // 3] *= 2.5
    Q[0] = 0.0
    return Q


def test_fk_equals_pinocchio(arm):
    Q = _samples(arm)
    T = poe.fk(arm, Q)
    assert T.shape == (len(Q), 4, 4)
    ref = np.array([arm.fk(q) for q in Q])
    np.testing.assert_allclose(T, ref, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(T[:, 3], np.tile([0.0, 0.0, 0.0, 1.0], (len(Q), 1)))


def test_jacobian_equals_pinocchio(arm):
    Q = _samples(arm)
    J = poe.jacobian(arm, Q)
    assert J.shape == (len(Q), 6, 6)
    ref = np.array([arm.jacobian(q) for q in Q])
    np.testing.assert_allclose(J, ref, rtol=0, atol=1e-12)


def test_fk_jacobian_together_and_single(arm):
    Q = _samples(arm, 20)
    T, J = poe.fk_jacobian(arm, Q)
    np.testing.assert_array_equal(T, poe.fk(arm, Q))
    np.testing.assert_array_equal(J, poe.jacobian(arm, Q))
    T1 = poe.fk(arm, Q[3])
    assert T1.shape == (4, 4)
    np.testing.assert_allclose(T1, arm.fk(Q[3]), atol=1e-12, rtol=0)
    assert poe.jacobian(arm, Q[3]).shape == (6, 6)


def test_model_from_screws_matches_arm():
    arm = offsetik.load("hsr_br606")
    model = poe.POE(arm.screw_axes, arm.fk(np.zeros(6)))
    Q = _samples(arm, 50)
    np.testing.assert_allclose(model.fk(Q), poe.fk(arm, Q), atol=1e-15, rtol=0)
    assert poe.poe_of(arm) is poe.poe_of(arm)  # cached per arm


def test_empty_and_bad_input():
    arm = offsetik.load("hsr_br606")
    assert poe.fk(arm, np.zeros((0, 6))).shape == (0, 4, 4)
    for bad in (np.zeros((3, 5)), np.zeros((2, 6, 1)), [[np.nan] * 6], "q"):
        with pytest.raises(InvalidInputError):
            poe.fk(arm, bad)


def _log3(Rs):
    return np.array(poe.log3([[Rs[:, i, j] for j in range(3)] for i in range(3)])).T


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
