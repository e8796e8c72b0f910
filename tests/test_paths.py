"""Path builders and pose files (offsetik.paths), each against its definition."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from offsetik import paths
from offsetik.errors import InvalidInputError, OffsetIKError, PoseFileError


# ----------------------------------------------------------------------------- helpers
def rot(axis, angle) -> np.ndarray:
    """Rodrigues' formula, written out here independently of offsetik."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def pose(p, R=None) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.eye(3) if R is None else R
    T[:3, 3] = p
    return T


def angle_between(R1, R2) -> float:
    """Angle of R1ᵀR2 by atan2 (accurate near 0 and π)."""
    R = R1.T @ R2
    s = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return math.atan2(s, 0.5 * (np.trace(R) - 1))


R_TOOL_DOWN = np.diag([1.0, -1.0, -1.0])
T_START = pose([0.6, -0.3, 0.6], R_TOOL_DOWN @ rot([0, 0, 1], 0.3))


def random_rotation(rng) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return paths.quaternion_to_matrix(q)


# ----------------------------------------------------------------------------- line
def test_line_points_evenly_spaced_on_the_segment_with_both_ends():
    T1 = pose([0.9, 0.1, 0.3], rot([1, 2, 3], 1.1))
    L = paths.line(T_START, T1, 11)
    assert L.shape == (11, 4, 4) and L.dtype == float
    np.testing.assert_allclose(L[0], T_START, atol=1e-15)
    np.testing.assert_allclose(L[-1], T1, atol=1e-15)
    d = np.diff(L[:, :3, 3], axis=0)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), np.linalg.norm(T1[:3, 3] - T_START[:3, 3]) / 10)
    # all steps are the same vector: the points are collinear and evenly spaced
    np.testing.assert_allclose(d, np.broadcast_to(d[0], d.shape), atol=1e-15)
    np.testing.assert_array_equal(L[:, 3], np.broadcast_to([0, 0, 0, 1.0], (11, 4)))


def test_line_slerp_turns_at_constant_speed_and_hold_keeps_the_start():
    T1 = pose([0.9, 0.1, 0.3], T_START[:3, :3] @ rot([0, 1, 1], 1.2))
    L = paths.line(T_START, T1, 7)
    steps = [angle_between(L[k, :3, :3], L[k + 1, :3, :3]) for k in range(6)]
    np.testing.assert_allclose(steps, 1.2 / 6, rtol=1e-10)
    H = paths.line(T_START, T1, 7, orientation="hold")
    for T in H:
        np.testing.assert_array_equal(T[:3, :3], T_START[:3, :3])
    np.testing.assert_allclose(H[-1, :3, 3], T1[:3, 3])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n": 1}, "n must be an integer >= 2"),
        ({"n": 2.5}, "n must be an integer"),
        ({"n": True}, "n must be an integer"),
        ({"n": 5, "orientation": "turn"}, "orientation must be 'slerp' or 'hold'"),
        ({"n": 5, "end": np.eye(3)}, r"end must be a \(4, 4\) homogeneous pose"),
        ({"n": 5, "end": np.full((4, 4), np.nan)}, "end contains NaN"),
        ({"n": 5, "end": np.diag([1.0, 1.0, -1.0, 1.0])}, "not a rotation matrix"),
        ({"n": 5, "end": 2 * np.eye(4)}, r"last row must be \[0, 0, 0, 1\]"),
    ],
)
def test_line_rejects_bad_arguments(kwargs, match):
    args = {"start": T_START, "end": np.eye(4)} | kwargs
    with pytest.raises(InvalidInputError, match=match):
        paths.line(**args)


# ----------------------------------------------------------------------------- rectangle
def corners_of(P, pps):
    return P[[0, pps - 1, 2 * pps - 1, 3 * pps - 1, 4 * pps - 1], :3, 3]


def test_rectangle_paper_convention_counts_corners_sides_and_orientation():
    P = paths.rectangle(T_START, 0.5, 0.3, 20)
    assert P.shape == (80, 4, 4)
    c = corners_of(P, 20)
    p0 = T_START[:3, 3]
    # clockwise about +z starting along +x: +x by width, then -y by height, then back
    np.testing.assert_allclose(c, [p0, p0 + [0.5, 0, 0], p0 + [0.5, -0.3, 0], p0 + [0, -0.3, 0], p0], atol=1e-15)
    # every corner appears twice (points 20/21, 40/41, 60/61 in the paper's 1-based count)
    for k in (19, 39, 59):
        np.testing.assert_array_equal(P[k], P[k + 1])
    # side lengths and even spacing within each side
    for s, length in zip(range(4), (0.5, 0.3, 0.5, 0.3)):
        side = P[20 * s : 20 * s + 20, :3, 3]
        np.testing.assert_allclose(np.linalg.norm(side[-1] - side[0]), length, rtol=1e-14)
        np.testing.assert_allclose(np.linalg.norm(np.diff(side, axis=0), axis=1), length / 19, rtol=1e-12)
    # orientation held, plane kept
    for T in P:
        np.testing.assert_array_equal(T[:3, :3], T_START[:3, :3])
    np.testing.assert_allclose(P[:, 2, 3], p0[2], atol=1e-15)


def signed_area(P, normal):
    """Twice the signed area swept about ``normal`` (positive = counter-clockwise)."""
    pts = P[:, :3, 3] - P[:, :3, 3].mean(axis=0)
    total = np.zeros(3)
    for a, b in zip(pts[:-1], pts[1:]):
        total += np.cross(a, b)
    return float(total @ normal)


@pytest.mark.parametrize(
    ("plane", "normal"),
    [("xy", (0, 0, 1)), ("yz", (1, 0, 0)), ("zx", (0, 1, 0)), ("-xy", (0, 0, -1)), ("y-x", (0, 0, 1))],
)
def test_rectangle_direction_about_the_normal_u_cross_v(plane, normal):
    cw = paths.rectangle(T_START, 0.4, 0.2, 5, plane=plane, clockwise=True)
    ccw = paths.rectangle(T_START, 0.4, 0.2, 5, plane=plane, clockwise=False)
    n = np.asarray(normal, float)
    assert signed_area(cw, n) < 0 < signed_area(ccw, n)
    # area magnitude = width * height (x2 for the cross-product sum)
    np.testing.assert_allclose(abs(signed_area(cw, n)), 2 * 0.4 * 0.2, rtol=1e-12)
    # the plane's normal component stays constant
    np.testing.assert_allclose(cw[:, :3, 3] @ n, T_START[:3, 3] @ n, atol=1e-15)


def test_rectangle_without_repeated_corners_is_evenly_spaced_and_closed():
    P = paths.rectangle(T_START, 0.4, 0.2, 4, repeat_corners=False)
    assert P.shape == (17, 4, 4)
    np.testing.assert_array_equal(P[0], P[-1])
    steps = np.linalg.norm(np.diff(P[:, :3, 3], axis=0), axis=1)
    np.testing.assert_allclose(steps[:4], 0.1)
    np.testing.assert_allclose(steps[4:8], 0.05)
    # no two consecutive poses coincide
    assert steps.min() > 0.04


def test_rectangle_tool_frame_and_centre_anchor():
    P = paths.rectangle(T_START, 0.4, 0.2, 10, plane="xy", frame="tool", clockwise=False)
    R = T_START[:3, :3]
    np.testing.assert_allclose(P[9, :3, 3] - P[0, :3, 3], 0.4 * R[:, 0], atol=1e-15)
    np.testing.assert_allclose(P[19, :3, 3] - P[10, :3, 3], 0.2 * R[:, 1], atol=1e-15)
    C = paths.rectangle(T_START, 0.4, 0.2, 10, anchor="center")
    corners = corners_of(C, 10)[:4]
    np.testing.assert_allclose(corners.mean(axis=0), T_START[:3, 3], atol=1e-15)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"width": 0.0}, "width must be a positive"),
        ({"height": -1.0}, "height must be a positive"),
        ({"width": float("nan")}, "width must be a positive finite"),
        ({"points_per_side": 1}, "points_per_side must be an integer >= 2"),
        ({"plane": "xx"}, "plane must name two different axes"),
        ({"plane": "xyz"}, "plane must name two different axes"),
        ({"plane": 3}, "plane must be a string"),
        ({"frame": "world"}, "frame must be 'base' or 'tool'"),
        ({"anchor": "middle"}, "anchor must be 'corner' or 'center'"),
    ],
)
def test_rectangle_rejects_bad_arguments(kwargs, match):
    args = {"width": 0.5, "height": 0.5, "points_per_side": 20} | kwargs
    with pytest.raises(InvalidInputError, match=match):
        paths.rectangle(T_START, **args)


# ----------------------------------------------------------------------------- arc / circle
def test_arc_radius_centre_plane_angles_and_orientation():
    centre = np.array([0.5, 0.2, 0.4])
    normal = np.array([0.0, 1.0, 1.0]) / math.sqrt(2)
    A = paths.arc(centre, 0.15, normal, 9, start_angle=0.5, sweep=-math.pi, orientation=R_TOOL_DOWN)
    assert A.shape == (9, 4, 4)
    r = A[:, :3, 3] - centre
    np.testing.assert_allclose(np.linalg.norm(r, axis=1), 0.15, rtol=1e-14)
    np.testing.assert_allclose(r @ normal, 0.0, atol=1e-15)
    # equal angular steps of sweep/(n-1), clockwise about the normal for a negative sweep
    for a, b in zip(r[:-1], r[1:]):
        ang = math.atan2(np.cross(a, b) @ normal, a @ b)
        np.testing.assert_allclose(ang, -math.pi / 8, rtol=1e-12)
    # angle 0 is the base x axis projected onto the plane
    e1 = np.array([1.0, 0, 0])
    np.testing.assert_allclose(math.atan2(np.cross(e1, r[0]) @ normal, e1 @ r[0]), 0.5, rtol=1e-12)
    for T in A:
        np.testing.assert_array_equal(T[:3, :3], R_TOOL_DOWN)


def test_circle_full_turn_open_or_closed_and_pose_centre():
    C = paths.circle(T_START, 0.1, [0, 0, 1], 12)
    assert C.shape == (12, 4, 4)
    r = C[:, :3, 3] - T_START[:3, 3]
    np.testing.assert_allclose(np.linalg.norm(r, axis=1), 0.1, rtol=1e-14)
    chords = np.linalg.norm(np.diff(np.vstack([r, r[:1]]), axis=0), axis=1)
    np.testing.assert_allclose(chords, 2 * 0.1 * math.sin(math.pi / 12), rtol=1e-12)
    assert np.cross(r[0], r[1])[2] > 0  # counter-clockwise about +z by default
    for T in C:
        np.testing.assert_array_equal(T[:3, :3], T_START[:3, :3])
    Cc = paths.circle(T_START, 0.1, [0, 0, 1], 12, clockwise=True, closed=True)
    assert Cc.shape == (13, 4, 4)
    np.testing.assert_array_equal(Cc[0], Cc[-1])
    rc = Cc[:, :3, 3] - T_START[:3, 3]
    assert np.cross(rc[0], rc[1])[2] < 0


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: paths.arc([0, 0, 0], 0.1, [0, 0, 1], 5), "give the tool orientation"),
        (lambda: paths.arc(T_START, 0.0, [0, 0, 1], 5), "radius must be a positive"),
        (lambda: paths.arc(T_START, 0.1, [0, 0, 0], 5), "normal must be a non-zero direction"),
        (lambda: paths.arc(T_START, 0.1, [0, 0, 1], 5, sweep=0.0), "sweep must be non-zero"),
        (lambda: paths.arc(T_START, 0.1, [0, 0, 1], 1), "n must be an integer >= 2"),
        (lambda: paths.arc(T_START, 0.1, [0, 0, 1], 5, x_axis=[0, 0, 2]), "x_axis is parallel to normal"),
        (lambda: paths.circle(T_START, 0.1, [0, 0, 1], 2), "n must be an integer >= 3"),
        (lambda: paths.circle([0, 0], 0.1, [0, 0, 1], 5, orientation=np.eye(3)), r"center must have shape \(3,\)"),
        (lambda: paths.circle([0, 0, 0], 0.1, [0, 0, 1], 5, orientation=2 * np.eye(3)), "not a rotation matrix"),
    ],
)
def test_arc_and_circle_reject_bad_arguments(call, match):
    with pytest.raises(InvalidInputError, match=match):
        call()


# ----------------------------------------------------------------------------- quintic
def test_quintic_boundary_conditions_by_finite_differences():
    a = np.array([0.3, 1.5, 0.5, 0.2, -1.5, 0.0])
    b = np.array([-1.4, 0.9, 0.3, -1.4, 0.0, 0.2])
    n = 2001
    Q = paths.quintic(a, b, n)
    assert Q.shape == (n, 6)
    np.testing.assert_array_equal(Q[0], a)
    np.testing.assert_array_equal(Q[-1], b)
    h = 1.0 / (n - 1)  # normalised time step
    v = np.gradient(Q, h, axis=0)
    acc = np.diff(Q, 2, axis=0) / h**2
    span = np.abs(b - a)
    # peak velocity 15/8·|Δq| at τ = 1/2, peak acceleration 10/√3·|Δq|
    np.testing.assert_allclose(np.abs(v).max(axis=0), 15 / 8 * span, rtol=1e-5)
    np.testing.assert_allclose(np.abs(acc).max(axis=0), 10 / math.sqrt(3) * span, rtol=1e-2)
    # zero velocity and acceleration at both ends: one step in, the velocity is O(h²)
    # (10·Δq·h²) and the acceleration O(h) (60·Δq·h), against peaks of order Δq
    for end in (0, -1):
        assert np.all(np.abs(v[end]) <= 11 * span * h**2)
        assert np.all(np.abs(acc[end]) <= 61 * span * h)
        assert np.all(np.abs(acc[end]) <= 0.01 * np.abs(acc).max(axis=0))
    # the polynomial itself at a few interior points
    t = np.array([0.1, 0.5, 0.77])
    s = 10 * t**3 - 15 * t**4 + 6 * t**5
    np.testing.assert_allclose(Q[np.round(t * (n - 1)).astype(int)], a + s[:, None] * (b - a), atol=1e-15)


@settings(max_examples=40, deadline=None, derandomize=True, database=None)
@given(
    st.lists(st.floats(-3, 3), min_size=1, max_size=7),
    st.integers(2, 50),
    st.floats(-3, 3),
)
def test_quintic_is_monotone_between_its_ends(a_list, n, shift):
    a = np.array(a_list)
    b = a + shift
    Q = paths.quintic(a, b, n)
    assert Q.shape == (n, len(a))
    d = np.diff(Q, axis=0) * np.sign(shift)
    assert np.all(d >= -1e-12)


def test_quintic_rejects_bad_arguments():
    with pytest.raises(InvalidInputError, match="same length"):
        paths.quintic(np.zeros(6), np.zeros(5), 10)
    with pytest.raises(InvalidInputError, match="NaN"):
        paths.quintic(np.full(6, np.nan), np.zeros(6), 10)
    with pytest.raises(InvalidInputError, match="n must be an integer >= 2"):
        paths.quintic(np.zeros(6), np.ones(6), 1)


# ----------------------------------------------------------------------------- slerp
def test_slerp_endpoints_geodesic_and_constant_angular_speed(rng):
    for _ in range(20):
        R0, R1 = random_rotation(rng), random_rotation(rng)
        s = np.linspace(0, 1, 9)
        Rs = paths.slerp(R0, R1, s)
        assert Rs.shape == (9, 3, 3)
        np.testing.assert_allclose(Rs[0], R0, atol=1e-15)
        np.testing.assert_allclose(Rs[-1], R1, atol=1e-15)
        total = angle_between(R0, R1)
        steps = [angle_between(Rs[k], Rs[k + 1]) for k in range(8)]
        np.testing.assert_allclose(steps, total / 8, rtol=1e-7, atol=1e-12)
        # on the geodesic: the angle from R0 grows linearly with s
        np.testing.assert_allclose([angle_between(R0, R) for R in Rs], s * total, rtol=1e-7, atol=1e-12)
        for R in Rs:
            np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)


def test_slerp_scalar_small_and_half_turn_cases():
    R0 = rot([0, 0, 1], 0.2)
    np.testing.assert_allclose(paths.slerp(R0, R0 @ rot([1, 0, 0], 1e-9), 0.5), R0 @ rot([1, 0, 0], 5e-10), atol=1e-15)
    half = paths.slerp(np.eye(3), rot([0, 1, 0], math.pi), 0.5)
    assert half.shape == (3, 3)
    np.testing.assert_allclose(angle_between(np.eye(3), half), math.pi / 2, rtol=1e-7)
    with pytest.raises(InvalidInputError, match=r"s must lie in \[0, 1\]"):
        paths.slerp(np.eye(3), R0, 1.5)
    with pytest.raises(InvalidInputError, match="R1 is not a rotation matrix"):
        paths.slerp(np.eye(3), np.ones((3, 3)), 0.5)


def test_quaternion_matrix_round_trip(rng):
    for _ in range(50):
        R = random_rotation(rng)
        q = paths.matrix_to_quaternion(R)
        assert q[0] >= 0
        np.testing.assert_allclose(np.linalg.norm(q), 1.0)
        np.testing.assert_allclose(paths.quaternion_to_matrix(q), R, atol=1e-14)
    # the four branches of the matrix -> quaternion conversion
    for axis in ([1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0]):
        R = rot(axis, math.pi - 1e-3)
        np.testing.assert_allclose(paths.quaternion_to_matrix(paths.matrix_to_quaternion(R)), R, atol=1e-14)


# ----------------------------------------------------------------------------- pose files
@pytest.fixture
def some_poses(rng):
    P = np.zeros((5, 4, 4))
    for i in range(5):
        P[i] = pose(rng.uniform(-1, 1, 3), random_rotation(rng))
    return P


@pytest.mark.parametrize("suffix", [".csv", ".txt", ".tsv", ".npy", ".json"])
def test_save_and_load_round_trip(tmp_path, some_poses, suffix):
    path = paths.save_poses(tmp_path / f"poses{suffix}", some_poses)
    back = paths.load_poses(path)
    assert back.shape == (5, 4, 4)
    np.testing.assert_allclose(back, some_poses, atol=1e-15)


def test_csv_header_order_whitespace_comments_and_extra_columns(tmp_path, some_poses):
    rows = paths.poses_to_xyzq(some_poses)
    lines = ["# a comment", "", "t qz qy qx qw z y x"]
    for i, r in enumerate(rows):
        lines.append(" ".join(str(v) for v in [i * 0.1, r[6], r[5], r[4], r[3], r[2], r[1], r[0]]))
    f = tmp_path / "p.txt"
    f.write_text("\n".join(lines) + "\n")
    np.testing.assert_allclose(paths.load_poses(f), some_poses, atol=1e-15)


def test_npy_rows_and_single_pose(tmp_path, some_poses):
    np.save(tmp_path / "rows.npy", paths.poses_to_xyzq(some_poses))
    np.testing.assert_allclose(paths.load_poses(tmp_path / "rows.npy"), some_poses, atol=1e-15)
    np.save(tmp_path / "one.npy", some_poses[0])
    assert paths.load_poses(tmp_path / "one.npy").shape == (1, 4, 4)


def test_json_matrices_and_wrapped_objects(tmp_path, some_poses):
    (tmp_path / "m.json").write_text(json.dumps(some_poses.tolist()))
    np.testing.assert_allclose(paths.load_poses(tmp_path / "m.json"), some_poses, atol=1e-15)
    objs = [dict(zip(paths.COLUMNS, r.tolist())) for r in paths.poses_to_xyzq(some_poses)]
    (tmp_path / "o.json").write_text(json.dumps({"poses": objs}))
    np.testing.assert_allclose(paths.load_poses(tmp_path / "o.json"), some_poses, atol=1e-15)


def test_slightly_non_unit_quaternion_is_normalised_with_a_warning(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("x,y,z,qw,qx,qy,qz\n0.1,0.2,0.3,0.7072,0,0.7071,0\n")
    with pytest.warns(paths.PoseNormalizationWarning, match=r"1 quaternion\(s\) normalised.*line 2"):
        P = paths.load_poses(f)
    np.testing.assert_allclose(P[0, :3, :3].T @ P[0, :3, :3], np.eye(3), atol=1e-14)
    np.testing.assert_allclose(P[0, :3, 3], [0.1, 0.2, 0.3])


def test_rounding_level_deviation_is_normalised_silently(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("x,y,z,qw,qx,qy,qz\n0,0,0,1.0000000000001,0,0,0\n")
    np.testing.assert_array_equal(paths.load_poses(f)[0], np.eye(4))  # no warning (errors are on)


def test_slightly_non_orthonormal_matrix_is_repaired_with_a_warning(tmp_path):
    T = np.eye(4)
    T[0, 1] = 1e-5
    np.save(tmp_path / "m.npy", T[None])
    with pytest.warns(paths.PoseNormalizationWarning, match="re-orthonormalised"):
        P = paths.load_poses(tmp_path / "m.npy")
    np.testing.assert_allclose(P[0, :3, :3].T @ P[0, :3, :3], np.eye(3), atol=1e-14)


BAD_TEXT = [
    ("missing.csv", "x,y,z,qw,qx,qy\n0,0,0,1,0,0\n", "line 1: missing column\\(s\\) qz"),
    ("noheader.csv", "0,0,0,1,0,0,0\n", "holds numbers, not a header"),
    ("empty.csv", "", "the file is empty"),
    ("comments.csv", "# only a comment\n\n", "the file is empty"),
    ("headeronly.csv", "x,y,z,qw,qx,qy,qz\n", "has a header but no poses"),
    ("short.csv", "x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n0,0,0,1,0\n", "line 3: 5 values, but the header names 7"),
    ("word.csv", "x,y,z,qw,qx,qy,qz\n0,0,zero,1,0,0,0\n", "line 2: not a number"),
    ("nan.csv", "x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n0,nan,0,1,0,0,0\n", "line 3: contains NaN or inf"),
    ("norm.csv", "x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0.1\n", r"line 2: quaternion .* has norm 1\.00499, not 1 within 0\.001"),
    ("zero.csv", "x y z qw qx qy qz\n0 0 0 0 0 0 0\n", "line 2: quaternion .* has norm 0"),
    ("dup.csv", "x,y,z,qw,qx,qy,qz,x\n0,0,0,1,0,0,0,0\n", "column\\(s\\) x appear more than once"),
    ("bad.json", "[{\"x\": 0,", "invalid JSON at line 1"),
    ("key.json", "[{\"x\": 0, \"y\": 0, \"z\": 0, \"qw\": 1, \"qx\": 0, \"qy\": 0}]", "entry 0: missing key\\(s\\) qz"),
    ("mixed.json", "[[1]], {\"x\": 1}]".replace("]], {", "], {"), "the list mixes them"),
    ("emptylist.json", "[]", "the list of poses is empty"),
    ("obj.json", "{\"points\": []}", "under the key 'poses'"),
    ("shape.json", "[[[1, 0, 0], [0, 1, 0], [0, 0, 1]]]", "must be 4x4 nested lists; got shape \\(1, 3, 3\\)"),
    ("notrot.json", json.dumps([(2 * np.eye(4)).tolist()]), r"entry 0: its last row must be \[0, 0, 0, 1\]"),
    ("scaled.json", json.dumps([np.diag([2.0, 1, 1, 1]).tolist()]), "entry 0: its rotation is not a rotation matrix"),
]


@pytest.mark.parametrize(("name", "text", "match"), BAD_TEXT, ids=[b[0] for b in BAD_TEXT])
def test_bad_text_and_json_files_raise_pose_file_error(tmp_path, name, text, match):
    f = tmp_path / name
    f.write_text(text)
    with pytest.raises(PoseFileError, match=match) as info:
        paths.load_poses(f)
    assert isinstance(info.value, OffsetIKError) and isinstance(info.value, ValueError)
    assert str(f) in str(info.value)


@pytest.mark.parametrize(
    ("array", "match"),
    [
        (np.zeros((3, 3)), r"shape \(3, 3\); expected \(N, 4, 4\)"),
        (np.zeros((0, 4, 4)), "the array is empty"),
        (np.zeros((2, 6)), r"shape \(2, 6\)"),
        (np.full((1, 7), np.nan), "pose 0: contains NaN"),
        (np.array(["a", "b"]), "expected a numeric array"),
    ],
)
def test_bad_npy_files_raise_pose_file_error(tmp_path, array, match):
    f = tmp_path / "bad.npy"
    np.save(f, array)
    with pytest.raises(PoseFileError, match=match):
        paths.load_poses(f)


def test_npy_object_array_missing_file_and_unknown_extension(tmp_path):
    f = tmp_path / "obj.npy"
    np.save(f, np.array([{"x": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(PoseFileError, match="not a plain numeric .npy array"):
        paths.load_poses(f)
    with pytest.raises(PoseFileError, match="pose file not found"):
        paths.load_poses(tmp_path / "nothing.csv")
    with pytest.raises(PoseFileError, match=r"unknown pose file type '.yaml'; use one of .csv"):
        paths.load_poses(tmp_path / "poses.yaml")
    with pytest.raises(PoseFileError, match="unknown pose file type"):
        paths.save_poses(tmp_path / "poses.xls", np.eye(4))


def test_as_poses_validates_stacks():
    assert paths.as_poses(np.eye(4)).shape == (1, 4, 4)
    with pytest.raises(InvalidInputError, match=r"shape \(N, 4, 4\)"):
        paths.as_poses(np.zeros((2, 3, 3)))
    with pytest.raises(InvalidInputError, match="empty"):
        paths.as_poses(np.zeros((0, 4, 4)))
    bad = np.stack([np.eye(4), np.eye(4)])
    bad[1, 0, 0] = np.inf
    with pytest.raises(InvalidInputError, match="pose index 1"):
        paths.as_poses(bad)
