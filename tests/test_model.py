"""offsetik.model: loading URDFs into Pinocchio, forward kinematics and Jacobians.

References are independent: a numpy MDH FK typed from Table I of the paper, yourdfpy's
URDF FK, and central finite differences.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import offsetik
import _oracle as O
from _oracle import UR5_SDH
from conftest import (
    HSR_LOWER_DEG,
    HSR_MDH_M,
    HSR_MDH_MM,
    HSR_UPPER_DEG,
    ODD_FRAMES_URDF,
    assert_transforms_close,
    fd_jacobian,
    load_yourdfpy,
    mdh_fk,
    mdh_frames,
    sdh_fk,
    serial_urdf,
    so3_log,
)

N_RANDOM = 200


def _hsr_random(rng, n=N_RANDOM):
    lo = np.radians(HSR_LOWER_DEG)
    hi = np.radians(HSR_UPPER_DEG)
    return rng.uniform(lo, hi, size=(n, 6))


# ----------------------------------------------------------------------------- HSR FK
def test_hsr_fk_matches_numpy_mdh_table(hsr, rng):
    for q in _hsr_random(rng):
        assert_transforms_close(hsr.fk(q), mdh_fk(HSR_MDH_M, q), 1e-12, 1e-12, what=f"q={q.tolist()}")


def test_hsr_fk_matches_yourdfpy(hsr, rng):
    robot = load_yourdfpy(hsr.urdf_path)
    assert tuple(robot.actuated_joint_names) == hsr.joint_names
    for q in _hsr_random(rng):
        robot.update_cfg(dict(zip(hsr.joint_names, q)))
        E = robot.get_transform("tool0", "base_link")
        assert_transforms_close(hsr.fk(q), E, 1e-12, 1e-12, what=f"q={q.tolist()}")


def test_hsr_fk_known_value_by_hand(hsr):
    """q = (0, 90, 0, 0, 0, 0) deg, multiplied out by hand from Table I (mm):
    O4 = (d4, -(d2 + d3), a2), O5 = O4 + d5 (0, -1, 0), O6 = O5 + d6 (1, 0, 0);
    x6 = (0, 0, 1), y6 = (0, -1, 0), z6 = (1, 0, 0)."""
    T = hsr.fk(np.radians([0, 90, 0, 0, 0, 0]))
    expected = np.array(
        [
            [0.0, 0.0, 1.0, O.HSR_D4 + O.HSR_D6],
            [0.0, -1.0, 0.0, -(O.HSR_D2 + O.HSR_D3) - O.HSR_D5],
            [1.0, 0.0, 0.0, O.HSR_A2],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    assert_transforms_close(T, expected, 1e-12, 1e-12)


def test_hsr_joint_names_limits_and_axes(hsr):
    assert hsr.joint_names == tuple(f"joint{i}" for i in range(1, 7))
    np.testing.assert_allclose(hsr.lower, np.radians(HSR_LOWER_DEG), rtol=0, atol=1e-15)
    np.testing.assert_allclose(hsr.upper, np.radians(HSR_UPPER_DEG), rtol=0, atol=1e-15)
    assert hsr.base == "base_link" and hsr.tip == "tool0"
    assert hsr.locked_joints == ()
    frames = mdh_frames(HSR_MDH_M, np.zeros(6))
    for info, F in zip(hsr.joints, frames, strict=True):
        z, o = F[:3, 2], F[:3, 3]
        np.testing.assert_allclose(info.axis, z, atol=1e-12)
        closest = o - (o @ z) * z
        np.testing.assert_allclose(info.point, closest, atol=1e-12)
        assert info.kind == "revolute"


def test_limits_are_read_only(hsr):
    with pytest.raises(ValueError):
        hsr.lower[0] = 0.0


def test_fk_accepts_lists_and_returns_new_arrays(hsr):
    q = [0.1, 0.5, -0.3, 0.2, 0.4, -0.6]
    T1 = hsr.fk(q)
    T2 = hsr.fk(tuple(q))
    np.testing.assert_array_equal(T1, T2)
    T1[0, 0] = 123.0
    assert hsr.fk(q)[0, 0] != 123.0  # fk must not hand out a view of internal data


# ----------------------------------------------------------------------------- wrist centre
def test_wrist_centre_relation_offset_wrist(hsr, rng):
    """O4 = p - d6 a - d5 Z5 for the real (offset-wrist) HSR-BR606 (docs/errata.md item 3)."""
    d5, d6 = 0.091, 0.122
    for q in _hsr_random(rng, 100):
        frames = mdh_frames(HSR_MDH_M, q)
        O4 = frames[3][:3, 3]
        Z5 = frames[4][:3, 2]
        T = hsr.fk(q)
        p, a = T[:3, 3], T[:3, 2]
        np.testing.assert_allclose(p - d6 * a - d5 * Z5, O4, rtol=0, atol=1e-12)
        # Z5 written in frame 6 is (sin th6, cos th6, 0), so the exact shift uses n and o
        n, o = T[:3, 0], T[:3, 1]
        Z5_from_tip = math.sin(q[5]) * n + math.cos(q[5]) * o
        np.testing.assert_allclose(Z5_from_tip, Z5, rtol=0, atol=1e-12)
        # and the paper's seed shift along o (Y6) is exact only at th6 = 0
        if abs(math.sin(q[5])) > 0.1:
            assert np.linalg.norm((p - d6 * a - d5 * o) - O4) > 1e-3


def _eq6(q, a2, d2, d3, d4, y_sign):
    c1, s1 = math.cos(q[0]), math.sin(q[0])
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    s23, c23 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
    r = d4 * s23 + a2 * c2
    return np.array([r * c1 + (d2 + d3) * s1, r * s1 + y_sign * (d2 + d3) * c1, a2 * s2 - d4 * c23])


def test_eq6_wrist_centre_of_simplified_structure(hsr, rng):
    """Eq. (6) with the corrected Y row, for the virtual wrist (d5 = 0), docs/errata.md item 1."""
    rows = list(HSR_MDH_MM)
    rows[4] = (0.0, -math.pi / 2, 0.0)  # d5 = 0: axes 4, 5, 6 meet at one point
    a2, d2, d3, d4, d6 = (1000.0 * x for x in (O.HSR_A2, O.HSR_D2, O.HSR_D3, O.HSR_D4, O.HSR_D6))
    for q in _hsr_random(rng, 100):
        T = mdh_fk(rows, q)
        p, a = T[:3, 3], T[:3, 2]
        lhs = p - d6 * a
        np.testing.assert_allclose(lhs, _eq6(q, a2, d2, d3, d4, -1.0), rtol=0, atol=1e-9)
        # the wrist centre is O4 = O5 = origin of frame 4 in the simplified structure
        np.testing.assert_allclose(lhs, mdh_frames(rows, q)[3][:3, 3], rtol=0, atol=1e-9)

    # the check value of docs/errata.md item 1 (mm)
    q = np.radians([20, 90, 30, 10, -90, 0])
    O4_true = mdh_frames(HSR_MDH_MM, q)[3][:3, 3]
    np.testing.assert_allclose(O4_true, [589.199, -22.329, 1041.25], atol=1e-3)
    np.testing.assert_allclose(_eq6(q, a2, d2, d3, d4, -1.0), O4_true, atol=1e-9)
    # the form the paper prints (+ in the Y row) does not hold
    wrong = _eq6(q, a2, d2, d3, d4, +1.0)
    assert abs(wrong[1] - O4_true[1]) > 100.0
    # and the real arm's O4 (from offsetik's FK, in metres) agrees with the check value
    T = hsr.fk(q)
    frames = mdh_frames(HSR_MDH_M, q)
    O4_arm = T[:3, 3] - 0.122 * T[:3, 2] - 0.091 * frames[4][:3, 2]
    np.testing.assert_allclose(O4_arm * 1000.0, [589.199, -22.329, 1041.25], atol=1e-3)


# ----------------------------------------------------------------------------- Jacobians
def _check_jacobian(arm, qs, tol=1e-6):
    for q in qs:
        J = arm.jacobian(q)
        assert J.shape == (6, 6)
        Jfd = fd_jacobian(arm.fk, q)
        err = np.abs(J - Jfd).max()
        assert err < tol, f"{arm.name}: |J - J_fd| = {err:.2e} at q={np.asarray(q).tolist()}"


def test_jacobian_hsr_matches_finite_differences(hsr, rng):
    _check_jacobian(hsr, hsr.random_q(30, rng))


def test_jacobian_ur5_matches_finite_differences(ur5, rng):
    _check_jacobian(ur5, ur5.random_q(30, rng))


def test_jacobian_odd_frames_matches_finite_differences(odd_arm, rng):
    _check_jacobian(odd_arm, odd_arm.random_q(30, rng))


def test_jacobian_with_non_root_base_matches_finite_differences(rng):
    arm = offsetik.Arm.from_urdf(ODD_FRAMES_URDF, base="base_link")
    _check_jacobian(arm, arm.random_q(20, rng))


def test_jacobian_with_continuous_joint_matches_finite_differences(write_urdf, rng):
    arm = offsetik.Arm.from_urdf(write_urdf(serial_urdf(["revolute"] * 3 + ["continuous"] + ["revolute"] * 2)))
    _check_jacobian(arm, arm.random_q(20, rng))


def test_jacobian_is_not_body_frame(odd_arm):
    """The angular part is in the base frame: a rotation about joint 1 (base z-axis of
    the odd arm's base_link) shows up as that fixed direction, whatever the other joints."""
    q = np.array([0.3, -0.7, 1.1, 0.4, -0.9, 0.6])
    J = odd_arm.jacobian(q)
    np.testing.assert_allclose(J[3:, 0], odd_arm.joints[0].axis, atol=1e-12)


def test_screw_axes_reproduce_fk(odd_arm, hsr, ur5, rng):
    """Product of exponentials with ``screw_axes`` equals ``fk`` (se(3) exp written here)."""

    def hat(w):
        return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])

    def exp6(S, th):
        v, w = S[:3], S[3:]
        W = hat(w)
        R = np.eye(3) + math.sin(th) * W + (1 - math.cos(th)) * W @ W
        G = np.eye(3) * th + (1 - math.cos(th)) * W + (th - math.sin(th)) * W @ W
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = G @ v
        return T

    for arm in (odd_arm, hsr, ur5):
        S = arm.screw_axes
        M = arm.fk(np.zeros(6))
        for q in arm.random_q(10, rng):
            T = np.eye(4)
            for i in range(6):
                T = T @ exp6(S[:, i], q[i])
            assert_transforms_close(T @ M, arm.fk(q), 1e-9, 1e-9, what=arm.name)


# ----------------------------------------------------------------------------- other URDFs
def _check_fk_vs_yourdfpy(arm, urdf_path, base, rng, n=N_RANDOM, extra_cfg=None):
    robot = load_yourdfpy(urdf_path)
    for q in arm.random_q(n, rng):
        cfg = dict(zip(arm.joint_names, q))
        cfg.update(extra_cfg or {})
        robot.update_cfg(cfg)
        E = robot.get_transform(arm.tip, base)
        assert_transforms_close(arm.fk(q), E, 1e-12, 1e-12, what=f"{arm.name} q={q.tolist()}")


def test_ur5_fk_matches_yourdfpy(ur5, rng):
    assert ur5.joint_names == (
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    )
    assert ur5.tip == "tool0"
    _check_fk_vs_yourdfpy(ur5, ur5.urdf_path, ur5.base, rng)


def test_ur5_fk_matches_standard_dh(ur5, rng):
    """The UR5's published standard-DH table reaches the same tool point (the URDF's
    tool0 and the DH frame 6 share their origin; their axes differ by a fixed rotation)."""
    rows = UR5_SDH
    # the URDF's base is rotated by pi about z with respect to the DH base frame
    Rz = np.diag([-1.0, -1.0, 1.0, 1.0])
    fixed = None
    for q in ur5.random_q(20, rng):
        T_dh = Rz @ sdh_fk(rows, q)
        T = ur5.fk(q)
        np.testing.assert_allclose(T[:3, 3], T_dh[:3, 3], atol=1e-9)
        F = T_dh[:3, :3].T @ T[:3, :3]
        if fixed is None:
            fixed = F
        np.testing.assert_allclose(F, fixed, atol=1e-9)


def test_odd_frames_fk_matches_yourdfpy(odd_arm, rng):
    assert odd_arm.base == "world"
    _check_fk_vs_yourdfpy(odd_arm, ODD_FRAMES_URDF, "world", rng)


def test_odd_frames_fingers_are_locked_and_not_counted(odd_arm):
    assert odd_arm.joint_names == ("j1", "j2", "j3", "j4", "j5", "j6")
    assert set(odd_arm.locked_joints) == {"finger_left_joint", "finger_right_joint"}
    assert odd_arm.model.nq == 6 and odd_arm.model.nv == 6
    assert len(odd_arm.joints) == 6
    assert [j.kind for j in odd_arm.joints] == ["revolute"] * 6
    np.testing.assert_array_equal(odd_arm.lower, [-2.9, -2.0, -2.5, -3.0, -2.0, -3.1])
    np.testing.assert_array_equal(odd_arm.upper, [2.9, 2.0, 2.5, 3.0, 2.0, 3.1])


def test_odd_frames_fk_ignores_finger_positions(odd_arm, rng):
    """yourdfpy with the fingers moved: tool0 (not below the fingers) does not move."""
    _check_fk_vs_yourdfpy(
        odd_arm, ODD_FRAMES_URDF, "world", rng, n=20, extra_cfg={"finger_left_joint": 0.03}
    )


def test_odd_frames_joint_axes_in_base_frame(odd_arm):
    robot = load_yourdfpy(ODD_FRAMES_URDF)
    robot.update_cfg({n: 0.0 for n in odd_arm.joint_names})
    axes_local = {"j1": [0, 0, 1], "j2": [0, -1, 0], "j3": [1, 0, 0], "j4": [0, 0.6, 0.8],
                  "j5": [0, 0, -1], "j6": [0, 1, 0]}
    for info in odd_arm.joints:
        child = robot.joint_map[info.name].child
        T = robot.get_transform(child, "world")
        np.testing.assert_allclose(info.axis, T[:3, :3] @ axes_local[info.name], atol=1e-12)
        # the joint's origin lies on its axis line; point is the line's closest point to 0
        o = T[:3, 3]
        np.testing.assert_allclose(np.cross(info.point - o, info.axis), 0.0, atol=1e-12)
        assert abs(info.point @ info.axis) < 1e-12


def test_non_root_base(rng):
    arm = offsetik.Arm.from_urdf(ODD_FRAMES_URDF, base="base_link")
    assert arm.base == "base_link"
    _check_fk_vs_yourdfpy(arm, ODD_FRAMES_URDF, "base_link", rng, n=50)
    # and it really differs from the root-based pose (the base offset is not identity)
    root = offsetik.Arm.from_urdf(ODD_FRAMES_URDF)
    q = np.full(6, 0.2)
    assert np.abs(arm.fk(q) - root.fk(q)).max() > 0.1
    # joint 1's axis is z of base_link: expressed in base_link it is (0, 0, 1)
    np.testing.assert_allclose(arm.joints[0].axis, [0, 0, 1], atol=1e-12)


def test_base_in_the_middle_of_the_arm_is_rejected():
    """A base link below which fewer than 6 joints remain is a chain error."""
    with pytest.raises(offsetik.ChainError, match="3 moving joints"):
        offsetik.Arm.from_urdf(ODD_FRAMES_URDF, base="link3")


def test_tip_other_than_tool0(rng):
    arm = offsetik.Arm.from_urdf(ODD_FRAMES_URDF, tip="link6")
    assert arm.tip == "link6"
    _check_fk_vs_yourdfpy(arm, ODD_FRAMES_URDF, "world", rng, n=50)


def test_continuous_joint_in_chain(write_urdf, rng):
    kinds = ["revolute", "continuous", "revolute", "revolute", "continuous", "revolute"]
    path = write_urdf(serial_urdf(kinds, name="with_continuous"))
    arm = offsetik.Arm.from_urdf(path)
    assert [j.kind for j in arm.joints] == kinds
    assert arm.lower[1] == -math.pi and arm.upper[1] == math.pi
    assert arm.lower[4] == -math.pi and arm.upper[4] == math.pi
    assert arm.lower[0] == -2.5 and arm.upper[0] == 2.5
    robot = load_yourdfpy(path)
    # angles outside (-pi, pi] too: a continuous joint turns without end
    qs = arm.random_q(N_RANDOM, rng)
    qs[:, 1] *= 3.0
    for q in qs:
        robot.update_cfg(dict(zip(arm.joint_names, q)))
        E = robot.get_transform("tool0", "base_link")
        assert_transforms_close(arm.fk(q), E, 1e-12, 1e-12, what=f"q={q.tolist()}")


def test_random_q_and_within_limits(hsr):
    qs = hsr.random_q(500, rng=1)
    assert qs.shape == (500, 6)
    assert np.all(qs >= hsr.lower) and np.all(qs <= hsr.upper)
    assert all(hsr.within_limits(q) for q in qs)
    np.testing.assert_array_equal(hsr.random_q(3, rng=7), hsr.random_q(3, rng=7))
    assert hsr.random_q(rng=2).shape == (6,)
    q = np.zeros(6)  # joint 2's lower limit is +2 deg
    assert not hsr.within_limits(q)
    q[1] = math.radians(2.0)
    assert hsr.within_limits(q)
    q[5] = math.pi + 1e-6
    assert not hsr.within_limits(q)
    assert hsr.random_q(0).shape == (0, 6) and hsr.random_q(np.int64(2)).shape == (2, 6)


@pytest.mark.parametrize("n", [-1, 2.7, "3", True, None])
def test_random_q_refuses_a_count_that_is_not_one(hsr, n):
    if n is None:  # None is "one vector", not an error
        assert hsr.random_q(n).shape == (6,)
        return
    with pytest.raises(offsetik.InvalidInputError, match="n must be a whole number >= 0"):
        hsr.random_q(n)


def test_random_q_refuses_a_bad_generator(hsr):
    with pytest.raises(offsetik.InvalidInputError, match="rng must be a numpy.random.Generator"):
        hsr.random_q(3, rng="seven")


def test_so3_log_helper_is_correct():
    """Guard the reference itself: exp(log(R)) = R on random rotations."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        w = rng.normal(size=3)
        w *= rng.uniform(0, 3.0) / np.linalg.norm(w)
        th = np.linalg.norm(w)
        k = w / th
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        R = np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K
        np.testing.assert_allclose(so3_log(R), w, atol=1e-9)


# ----------------------------------------------------------------------------- default tip, locked joints
def _erd(rel: str):
    from offsetik.bundled import example_robot_data_dir

    return example_robot_data_dir() / "robots" / rel


Z1 = "z1_description/urdf/z1.urdf"
XARM7 = "xarm_description/urdf/xarm7.urdf"
PANDA = "panda_description/urdf/panda.urdf"


def _pin_fk(path, cfg: dict, tip: str, base: str | None = None):
    """Pose of ``tip`` (in ``base``, default the world) from Pinocchio's model of the whole file."""
    import pinocchio as pin

    m = pin.buildModelFromUrdf(str(path))
    d = m.createData()
    q = pin.neutral(m)
    for name, v in cfg.items():
        q[m.joints[m.getJointId(name)].idx_q] = v
    pin.framesForwardKinematics(m, d, q)
    T = d.oMf[m.getFrameId(tip, pin.BODY)].homogeneous
    if base is not None:
        T = np.linalg.inv(d.oMf[m.getFrameId(base, pin.BODY)].homogeneous) @ T
    return T


def test_default_tip_of_z1_is_the_end_of_the_arm(rng):
    """Before: "tip link 'tool0' is not in the URDF".  The gripper's own joint stays locked."""
    path = _erd(Z1)
    arm = offsetik.Arm.from_urdf(path)
    assert arm.tip == "gripperStator" and "gripperStator" in arm.tip_choice
    assert arm.joint_names == tuple(f"joint{i}" for i in range(1, 7))
    assert arm.locked_joints == ("jointGripper",)
    for q in rng.uniform(arm.lower, arm.upper, size=(10, 6)):
        cfg = dict(zip(arm.joint_names, q))
        assert_transforms_close(arm.fk(q), _pin_fk(path, cfg, "gripperStator"), 1e-12, 1e-12)


def test_default_tip_of_xarm7_and_a_locked_joint(rng):
    """xarm7 ends at link_eef; 7 joints ask for a lock; with joint3 locked at 0.4 rad the FK is
    the whole arm's (Pinocchio, full file) with joint3 = 0.4."""
    path = _erd(XARM7)
    with pytest.raises(offsetik.ChainError, match=r"'link_eef' has 7 moving joints.*lock 1 of them"):
        offsetik.Arm.from_urdf(path)
    arm = offsetik.Arm.from_urdf(path, locked={"joint3": 0.4})
    assert arm.tip == "link_eef" and "joint3" not in arm.joint_names
    assert arm.locked_values == {"joint3": 0.4} and "joint3" in arm.locked_joints
    for q in rng.uniform(arm.lower, arm.upper, size=(10, 6)):
        cfg = dict(zip(arm.joint_names, q), joint3=0.4)
        assert_transforms_close(arm.fk(q), _pin_fk(path, cfg, "link_eef"), 1e-12, 1e-12)
        J = arm.jacobian(q)
        np.testing.assert_allclose(J, fd_jacobian(arm.fk, q), atol=1e-6)
    # and it solves: every answer reproduces the pose
    q = rng.uniform(arm.lower, arm.upper)
    r = arm.ik(arm.fk(q))
    assert r.success and np.abs(_pin_fk(path, dict(zip(arm.joint_names, r.q), joint3=0.4), "link_eef")
                                - arm.fk(q)).max() < 1e-9


@pytest.mark.parametrize("locked, match", [
    ({"nope": 0.0}, "no such joint"),
    ({"joint_eef": 0.0}, "it is fixed"),
    ({"joint2": 3.0}, r"outside its limits \[-2.059, 2.0944\]"),
])
def test_bad_lock_is_named(locked, match):
    with pytest.raises(offsetik.ChainError, match=match):
        offsetik.Arm.from_urdf(_erd(XARM7), locked=locked)


@pytest.mark.parametrize("value", [math.nan, math.inf, "0.3", True])
def test_lock_value_must_be_a_number(value):
    with pytest.raises(offsetik.InvalidInputError, match="joint3"):
        offsetik.Arm.from_urdf(_erd(XARM7), locked={"joint3": value})


def test_ambiguous_tip_lists_the_candidates(write_urdf):
    """Two arms on one base: no tip can be guessed; the message lists both ends."""
    def arm(prefix):
        text = serial_urdf(["revolute"] * 6)
        body = text[text.index("<robot"):].split(">", 1)[1].replace("</robot>", "")
        return body.replace('"base_link"', f'"{prefix}base"').replace('name="link', f'name="{prefix}link') \
            .replace('link="link', f'link="{prefix}link').replace('"tool0"', f'"{prefix}tool"') \
            .replace('name="q', f'name="{prefix}q').replace('name="tool0_joint"', f'name="{prefix}tj"')
    text = ('<robot name="two"><link name="torso"/>' + arm("l_") + arm("r_")
            + '<joint name="tl" type="fixed"><parent link="torso"/><child link="l_base"/></joint>'
            + '<joint name="tr" type="fixed"><parent link="torso"/><child link="r_base"/></joint></robot>')
    with pytest.raises(offsetik.ChainError, match=r"ambiguous.*l_tool \(6 joints\), r_tool \(6 joints\)"):
        offsetik.Arm.from_urdf(write_urdf(text))
    assert offsetik.Arm.from_urdf(write_urdf(text), tip="r_tool").joint_names[0] == "r_q1"


def test_tool0_wins_a_tie_of_tool_frames():
    """example-robot-data's UR5 ends in both ee_link and tool0 on wrist_3_link."""
    from offsetik.bundled import resolve_robot

    arm = offsetik.Arm.from_urdf(resolve_robot("ur5")[0])
    assert arm.tip == "tool0" and arm.tip_choice


def test_cli_lock_and_default_tip(capsys):
    from offsetik.cli import main

    assert main(["info", str(_erd(XARM7)), "--lock", "joint3=0.4", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["tip"] == "link_eef" and info["locked_values"] == {"joint3": 0.4}
    assert [j["name"] for j in info["joints"]] == ["joint1", "joint2", "joint4", "joint5", "joint6", "joint7"]
    assert main(["info", str(_erd(Z1))]) == 0
    out = capsys.readouterr().out
    assert "world -> gripperStator" in out and "end of the serial chain" in out
    assert main(["info", str(_erd(XARM7))]) == 1
    assert "--lock NAME=VALUE" in capsys.readouterr().err
    # a usage error: one line, exit 1 (the CLI's one error style)
    assert main(["info", str(_erd(XARM7)), "--lock", "joint3"]) == 1
    err = capsys.readouterr().err
    assert "NAME=VALUE" in err and len(err.strip().splitlines()) == 1


def test_viewer_model_of_a_locked_arm_has_the_locked_value(rng):
    """The viewer rebuilds the model from the file: the locked joint must sit at its value."""
    import warnings

    import pinocchio as pin

    from offsetik.viewer import _build_visuals

    arm = offsetik.Arm.from_urdf(_erd(XARM7), locked={"joint3": 0.4})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # meshes may be missing: the kinematics is what is tested
        model, _ = _build_visuals(arm, skeleton=True)
    data = model.createData()
    q = rng.uniform(arm.lower, arm.upper)
    pin.framesForwardKinematics(model, data, q)
    T = data.oMf[model.getFrameId("link_eef", pin.BODY)].homogeneous
    assert_transforms_close(T, arm.fk(q), 1e-12, 1e-12)


def test_tool0_is_kept_when_fixed_links_hang_beyond_it(write_urdf):
    """A camera fixed below tool0: the default tip stays tool0 (as before the default became
    the end of the chain); without tool0 the camera is the end."""
    text = serial_urdf(["revolute"] * 6).replace(
        "</robot>", '<link name="camera"/><joint name="cam" type="fixed"><parent link="tool0"/>'
                    '<child link="camera"/><origin xyz="0 0 0.05"/></joint></robot>')
    assert offsetik.Arm.from_urdf(write_urdf(text)).tip == "tool0"
    renamed = text.replace('"tool0"', '"flange"')
    assert offsetik.Arm.from_urdf(write_urdf(renamed, name="r.urdf")).tip == "camera"
