"""Path builders: the targets that :func:`offsetik.trajectory.track` follows.

Every Cartesian builder returns a float array of shape ``(N, 4, 4)`` (homogeneous poses of
the tip in the base frame, metres); joint-space builders return ``(N, D)`` (radians).
Arguments are validated (:mod:`offsetik.poses`) and a bad one raises
:class:`~offsetik.errors.InvalidInputError` with a message that names it.

Builders
--------
:func:`line`
    Straight segment between two poses, orientation interpolated by SLERP or held.
:func:`rectangle`
    A rectangle in a plane of the base (or tool) frame, starting at a corner, orientation held.
:func:`arc`, :func:`circle`
    Circular arcs about a centre and a normal, orientation held.
:func:`quintic`
    Joint-space quintic with zero velocity and acceleration at both ends.
:func:`slerp`
    Geodesic interpolation between two rotation matrices (constant angular speed).

This module also gives the names of its two neighbours, as before they were split off:
the pose checks and conversions of :mod:`offsetik.poses` (:func:`as_poses`,
:func:`quaternion_to_matrix`, :func:`matrix_to_quaternion`, :func:`poses_from_xyzq`,
:func:`poses_to_xyzq`, :func:`slerp`, :data:`NORMALIZE_TOL`,
:class:`PoseNormalizationWarning`) and the pose files of :mod:`offsetik.posefiles`
(:func:`load_poses`, :func:`save_poses`, :data:`COLUMNS`; CSV with a header
``x y z qw qx qy qz``, ``.npy``, JSON).
"""

from __future__ import annotations

import math
import re

import numpy as np

from .caller import keyword_options
from .checks import real_array
from .errors import InvalidInputError
from .posefiles import COLUMNS, load_poses, save_poses
from .poses import (
    NORMALIZE_TOL,
    PoseNormalizationWarning,
    as_poses,
    count,
    finite,
    geodesic,
    matrix_to_quaternion,
    pose,
    poses_from_xyzq,
    poses_to_xyzq,
    positive,
    quaternion_to_matrix,
    rotation,
    slerp,
    vector,
)

__all__ = [
    "COLUMNS",
    "NORMALIZE_TOL",
    "PoseNormalizationWarning",
    "arc",
    "as_poses",
    "circle",
    "line",
    "load_poses",
    "matrix_to_quaternion",
    "poses_from_xyzq",
    "poses_to_xyzq",
    "quaternion_to_matrix",
    "quintic",
    "rectangle",
    "save_poses",
    "slerp",
]


# ---------------------------------------------------------------------------- builders
@keyword_options
def line(start, end, n: int, *, orientation: str = "slerp") -> np.ndarray:
    """Poses evenly spaced on the straight segment from ``start`` to ``end``.

    Point ``k`` (``k = 0 … n−1``, ``s = k/(n−1)``) sits at ``p0 + s·(p1 − p0)``; both ends
    are included.

    Parameters
    ----------
    start, end : array_like, shape (4, 4)
        First and last pose (metres).
    n : int
        Number of poses, at least 2.
    orientation : {"slerp", "hold"}
        ``"slerp"`` turns the orientation from ``start``'s to ``end``'s at constant angular
        speed (:func:`slerp`); ``"hold"`` keeps ``start``'s orientation throughout (``end``'s
        rotation is then ignored).

    Returns
    -------
    ndarray, shape (n, 4, 4)
    """
    T0 = pose(start, "start")
    T1 = pose(end, "end")
    n = count(n, "n", 2)
    if orientation not in ("slerp", "hold"):
        raise InvalidInputError(f"orientation must be 'slerp' or 'hold', got {orientation!r}")
    s = np.linspace(0.0, 1.0, n)
    out = np.zeros((n, 4, 4))
    out[:, :3, 3] = T0[:3, 3] + s[:, None] * (T1[:3, 3] - T0[:3, 3])
    out[:, 3, 3] = 1.0
    if orientation == "slerp":
        out[:, :3, :3] = geodesic(T0[:3, :3], T1[:3, :3], s)
    else:
        out[:, :3, :3] = T0[:3, :3]
    out[-1, :3, 3] = T1[:3, 3]
    return out


_AXES = {"x": 0, "y": 1, "z": 2}


def _plane_axes(plane: str, frame_R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(plane, str):
        raise InvalidInputError(f"plane must be a string such as 'xy', '-xz' or 'y-x', got {plane!r}")
    m = re.fullmatch(r"\s*([+-]?)([xyz])\s*([+-]?)([xyz])\s*", plane.lower())
    if m is None or m.group(2) == m.group(4):
        raise InvalidInputError(
            f"plane must name two different axes, each optionally signed, such as 'xy', "
            f"'-xz' or 'y-x'; got {plane!r}"
        )
    u = frame_R[:, _AXES[m.group(2)]] * (-1.0 if m.group(1) == "-" else 1.0)
    v = frame_R[:, _AXES[m.group(4)]] * (-1.0 if m.group(3) == "-" else 1.0)
    return u, v


@keyword_options
def rectangle(
    start,
    width: float,
    height: float,
    points_per_side: int = 20,
    *,
    plane: str = "xy",
    frame: str = "base",
    clockwise: bool = True,
    anchor: str = "corner",
    repeat_corners: bool = True,
) -> np.ndarray:
    """A rectangular path with the orientation of ``start`` held throughout.

    ``plane`` names two axes ``u`` (the first side's direction) and ``v`` of ``frame``; the
    rectangle lies in the plane they span, and its normal is ``n = u × v``.  With
    ``anchor="corner"`` the path starts at ``start``'s position ``c0`` and visits the corners

    * clockwise about ``n``: ``c0 → c0 + w·u → c0 + w·u − h·v → c0 − h·v → c0``
    * counter-clockwise about ``n``: ``c0 → c0 + w·u → c0 + w·u + h·v → c0 + h·v → c0``

    (``w = width``, ``h = height``).  "Clockwise about n" is a negative turn about ``n`` by
    the right-hand rule: clockwise as seen from the side of the plane that ``n`` points to,
    looking back at it.  For the default ``plane="xy"`` of the base frame that is clockwise
    seen from above; for ``plane="yz"`` (normal +x) clockwise seen from +x, i.e. +y, then
    −z, then −y, then +z.  With ``anchor="center"``
    the rectangle is centred on ``start``'s position and the path starts at the corner
    ``c0 = centre − (w·u ∓ h·v)/2``.

    With ``repeat_corners=True`` (the paper's Section 3.2 convention) each side holds
    ``points_per_side`` poses from its first corner to its last, both included, so every
    corner appears twice (points 20 and 21, 40 and 41, 60 and 61 of an 80-point path
    coincide) and the last pose equals the first: ``4·points_per_side`` poses.  With
    ``repeat_corners=False`` the poses are evenly spaced ``w/points_per_side`` (or
    ``h/points_per_side``) apart, each corner appears once and a final pose closes the
    loop at ``c0``: ``4·points_per_side + 1`` poses.

    Parameters
    ----------
    start : array_like, shape (4, 4)
        The start (``anchor="corner"``) or centre (``anchor="center"``) pose, metres.
    width, height : float
        Side lengths in metres along ``u`` and ``v``, positive.
    points_per_side : int
        Poses per side (at least 2 with ``repeat_corners``, else at least 1).
    plane : str
        Two axis letters, each optionally signed: ``"xy"`` (default), ``"yx"``, ``"-xz"``,
        ``"y-x"`` …
    frame : {"base", "tool"}
        Whether ``plane``'s axes are those of the base frame or the columns of ``start``'s
        rotation (the tool frame).
    clockwise : bool
        Direction of travel about the normal ``u × v``.
    anchor : {"corner", "center"}
        What ``start``'s position is.
    repeat_corners : bool
        See above.

    Returns
    -------
    ndarray, shape (4·points_per_side, 4, 4) or (4·points_per_side + 1, 4, 4)
    """
    T0 = pose(start, "start")
    w = positive(width, "width")
    h = positive(height, "height")
    if frame not in ("base", "tool"):
        raise InvalidInputError(f"frame must be 'base' or 'tool', got {frame!r}")
    if anchor not in ("corner", "center"):
        raise InvalidInputError(f"anchor must be 'corner' or 'center', got {anchor!r}")
    pps = count(points_per_side, "points_per_side", 2 if repeat_corners else 1)
    u, v = _plane_axes(plane, np.eye(3) if frame == "base" else T0[:3, :3])
    sv = -1.0 if clockwise else 1.0
    p = T0[:3, 3]
    c0 = p if anchor == "corner" else p - 0.5 * (w * u + sv * h * v)
    corners = [c0, c0 + w * u, c0 + w * u + sv * h * v, c0 + sv * h * v, c0]
    pts = []
    for a, b in zip(corners[:-1], corners[1:]):
        if repeat_corners:
            s = np.linspace(0.0, 1.0, pps)
        else:
            s = np.arange(pps) / pps
        pts.append(a + s[:, None] * (b - a))
    if not repeat_corners:
        pts.append(c0[None])
    P = np.vstack(pts)
    out = np.broadcast_to(T0, (len(P), 4, 4)).copy()
    out[:, :3, 3] = P
    return out


def _circle_basis(normal: np.ndarray, x_axis) -> tuple[np.ndarray, np.ndarray]:
    if x_axis is None:
        ref = np.array([1.0, 0.0, 0.0])
        e1 = ref - normal * np.dot(ref, normal)
        if np.linalg.norm(e1) < 1e-6:
            ref = np.array([0.0, 1.0, 0.0])
            e1 = ref - normal * np.dot(ref, normal)
    else:
        ref = vector(x_axis, "x_axis", unit=True)
        e1 = ref - normal * np.dot(ref, normal)
        if np.linalg.norm(e1) < 1e-6:
            raise InvalidInputError("x_axis is parallel to normal: give a direction in the arc's plane")
    e1 = e1 / np.linalg.norm(e1)
    return e1, np.cross(normal, e1)


def _centre_and_rotation(center, orientation) -> tuple[np.ndarray, np.ndarray]:
    arr = real_array(center, "center", "a point (3,) or a (4, 4) pose")
    if arr.shape == (4, 4):
        T = pose(arr, "center")
        R = T[:3, :3] if orientation is None else rotation(orientation, "orientation")
        return T[:3, 3], R
    c = vector(center, "center")
    if orientation is None:
        raise InvalidInputError(
            "give the tool orientation to hold along the arc: orientation=<3x3 rotation>, "
            "or pass center as a (4, 4) pose whose rotation is held"
        )
    return c, rotation(orientation, "orientation")


@keyword_options
def arc(
    center,
    radius: float,
    normal,
    n: int,
    start_angle: float = 0.0,
    sweep: float = 2.0 * math.pi,
    *,
    orientation=None,
    x_axis=None,
) -> np.ndarray:
    """Poses evenly spaced on a circular arc, orientation held.

    Point ``k`` (``k = 0 … n−1``) is at ``c + r·(cos θ_k · e1 + sin θ_k · e2)`` with
    ``θ_k = start_angle + sweep·k/(n−1)``: both ends are included.  ``e1`` is ``x_axis``
    (default: the base x axis, or y when x is along the normal) projected onto the plane
    normal to ``normal``, and ``e2 = normal × e1``; a positive ``sweep`` therefore turns
    counter-clockwise about ``normal`` (right-hand rule), a negative one clockwise.

    Parameters
    ----------
    center : array_like, shape (3,) or (4, 4)
        Centre in metres, or a pose whose position is the centre and whose rotation is
        held along the arc (unless ``orientation`` is given).
    radius : float
        Metres, positive.
    normal : array_like, shape (3,)
        Normal of the arc's plane (base frame; normalised here).
    n : int
        Number of poses, at least 2.
    start_angle, sweep : float
        Radians.  ``sweep`` must be non-zero; ``2π`` gives a closed circle whose last pose
        repeats the first.
    orientation : array_like, shape (3, 3), optional
        Tool rotation held along the arc.  Required when ``center`` is a point.
    x_axis : array_like, shape (3,), optional
        Direction of angle 0.

    Returns
    -------
    ndarray, shape (n, 4, 4)
    """
    c, R = _centre_and_rotation(center, orientation)
    r = positive(radius, "radius")
    nrm = vector(normal, "normal", unit=True)
    n = count(n, "n", 2)
    a0 = finite(start_angle, "start_angle")
    sw = finite(sweep, "sweep")
    if sw == 0.0:
        raise InvalidInputError("sweep must be non-zero (radians; positive = counter-clockwise about normal)")
    e1, e2 = _circle_basis(nrm, x_axis)
    theta = a0 + sw * np.linspace(0.0, 1.0, n)
    return _ring(c, r, e1, e2, theta, R)


@keyword_options
def circle(
    center,
    radius: float,
    normal,
    n: int,
    start_angle: float = 0.0,
    *,
    clockwise: bool = False,
    closed: bool = False,
    orientation=None,
    x_axis=None,
    anchor: str = "center",
) -> np.ndarray:
    """Poses evenly spaced on a full circle, orientation held.

    ``n`` poses at ``θ_k = start_angle ± 2π·k/n`` (``k = 0 … n−1``; ``+`` is
    counter-clockwise about ``normal``), so consecutive poses are ``2π r/n`` apart and the
    start is not repeated; ``closed=True`` appends the start pose again (``n + 1`` poses).
    The angle convention is that of :func:`arc`.

    Parameters
    ----------
    center : array_like, shape (3,) or (4, 4)
        Centre (metres), or a pose whose rotation is held; with ``anchor="start"``, the
        circle's first point instead.
    radius : float
        Metres, positive.
    normal : array_like, shape (3,)
        Normal of the circle's plane (base frame).
    n : int
        Number of distinct poses, at least 3.
    start_angle : float
        Radians.
    clockwise : bool
        Travel clockwise about ``normal``.
    closed : bool
        Append the first pose at the end.
    orientation, x_axis
        As for :func:`arc`.
    anchor : {"center", "start"}
        What ``center``'s position is: the circle's centre, or its first point (the pose at
        ``start_angle``: a circle through a given pose, such as the tool's present one).

    Returns
    -------
    ndarray, shape (n, 4, 4) or (n + 1, 4, 4)
    """
    c, R = _centre_and_rotation(center, orientation)
    r = positive(radius, "radius")
    nrm = vector(normal, "normal", unit=True)
    n = count(n, "n", 3)
    a0 = finite(start_angle, "start_angle")
    if anchor not in ("center", "start"):
        raise InvalidInputError(f"anchor must be 'center' or 'start', got {anchor!r}")
    e1, e2 = _circle_basis(nrm, x_axis)
    if anchor == "start":
        c = c - r * (math.cos(a0) * e1 + math.sin(a0) * e2)
    k = np.arange(n + 1 if closed else n)
    theta = a0 + (-1.0 if clockwise else 1.0) * 2.0 * math.pi * k / n
    out = _ring(c, r, e1, e2, theta, R)
    if closed:
        out[-1] = out[0]
    return out


def _ring(c, r, e1, e2, theta, R) -> np.ndarray:
    out = np.zeros((len(theta), 4, 4))
    out[:, :3, :3] = R
    out[:, :3, 3] = c + r * (np.cos(theta)[:, None] * e1 + np.sin(theta)[:, None] * e2)
    out[:, 3, 3] = 1.0
    return out


def quintic(q_start, q_end, n: int) -> np.ndarray:
    """Joint-space quintic from ``q_start`` to ``q_end`` with zero velocity and acceleration at both ends.

    ``q(τ) = q_start + (q_end − q_start)·(10τ³ − 15τ⁴ + 6τ⁵)``, sampled at
    ``τ_k = k/(n−1)``, ``k = 0 … n−1`` (both ends included).  This is the 5th-order
    interpolation of the paper's Section 3.1 (Pose A → Pose B, 1000 points).

    Parameters
    ----------
    q_start, q_end : array_like, shape (D,)
        Joint vectors in radians (D = 6 for an arm).
    n : int
        Number of samples, at least 2.

    Returns
    -------
    ndarray, shape (n, D)
    """
    a = real_array(q_start, "q_start", "a joint vector (radians)")
    b = real_array(q_end, "q_end", "a joint vector (radians)")
    if a.ndim != 1 or a.size == 0 or a.shape != b.shape:
        raise InvalidInputError(
            f"q_start and q_end must be 1-D joint vectors of the same length, got shapes "
            f"{a.shape} and {b.shape}"
        )
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise InvalidInputError("q_start or q_end contains NaN or inf")
    n = count(n, "n", 2)
    t = np.linspace(0.0, 1.0, n)
    s = t**3 * (10.0 - 15.0 * t + 6.0 * t * t)
    out = a + s[:, None] * (b - a)
    out[-1] = b
    return out
