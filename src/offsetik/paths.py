"""Path builders and pose files: the targets that :func:`offsetik.trajectory.track` follows.

Every Cartesian builder returns a float array of shape ``(N, 4, 4)`` (homogeneous poses of
the tip in the base frame, metres); joint-space builders return ``(N, D)`` (radians).
Arguments are validated and a bad one raises :class:`~offsetik.errors.InvalidInputError`
with a message that names it.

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

Pose files
----------
:func:`load_poses` and :func:`save_poses` read and write

* **CSV / text** (``.csv``, ``.txt``, ``.tsv``): a header line naming the columns
  ``x y z qw qx qy qz`` (any order, extra columns ignored), separated by commas or by
  whitespace; one pose a line; positions in metres, unit quaternion with the scalar part
  ``qw`` first.  Blank lines and lines starting with ``#`` are skipped.
* **NumPy** (``.npy``): an array of shape ``(N, 4, 4)`` (homogeneous matrices) or ``(N, 7)``
  (rows ``x y z qw qx qy qz``); a single ``(4, 4)`` or ``(7,)`` is one pose.
* **JSON** (``.json``): a list of objects with keys ``x, y, z, qw, qx, qy, qz``, or a list of
  4×4 nested lists; either list may also sit under the key ``"poses"`` of a top-level object.

A quaternion whose norm differs from 1 by at most :data:`NORMALIZE_TOL` (and a rotation
matrix whose ``RᵀR`` differs from the identity by at most that much in any entry) is
normalised; above ``1e-9`` a :class:`PoseNormalizationWarning` says so.  Beyond the tolerance,
and for a missing column, a wrong shape, NaN/inf or an empty file, a
:class:`~offsetik.errors.PoseFileError` says what is wrong and where.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from .caller import keyword_options, warn
from .checks import real_array, real_scalar
from .errors import InvalidInputError, PoseFileError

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

#: The columns of a CSV/text pose file (and of an ``(N, 7)`` array): metres, then a unit
#: quaternion with the scalar part first.
COLUMNS = ("x", "y", "z", "qw", "qx", "qy", "qz")

#: Largest accepted deviation from unit norm of a quaternion (|‖q‖ − 1|), or from
#: orthonormality of a rotation matrix (max |RᵀR − I|), in a pose file or pose argument.
#: Within it the value is normalised (with a warning above :data:`_SILENT_TOL`).
NORMALIZE_TOL = 1e-3

#: Deviation below which normalisation happens without a warning (float rounding).
_SILENT_TOL = 1e-9

_TEXT_SUFFIXES = (".csv", ".txt", ".tsv")
_SUFFIXES = _TEXT_SUFFIXES + (".npy", ".json")


class PoseNormalizationWarning(UserWarning):
    """A pose read from a file or argument was not exactly a rotation and was normalised."""


# ---------------------------------------------------------------------------- validation
def _count(n, name: str, minimum: int) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        if isinstance(n, (float, np.floating)) and float(n).is_integer():
            n = int(n)
        else:
            raise InvalidInputError(f"{name} must be an integer >= {minimum}, got {n!r}")
    from .config import MAX_POINTS

    n = int(n)
    if not minimum <= n <= MAX_POINTS:
        raise InvalidInputError(f"{name} must be an integer >= {minimum} and <= {MAX_POINTS}, got {n}")
    return n


def _positive(x, name: str, unit: str = "m") -> float:
    v = real_scalar(x, name, f"a positive number ({unit})")
    if not math.isfinite(v) or v <= 0.0:
        raise InvalidInputError(f"{name} must be a positive finite number ({unit}), got {x!r}")
    return v


def _finite(x, name: str, unit: str = "rad") -> float:
    v = real_scalar(x, name, f"a number ({unit})")
    if not math.isfinite(v):
        raise InvalidInputError(f"{name} must be finite ({unit}), got {x!r}")
    return v


def _vector(v, name: str, size: int = 3, unit: bool = False) -> np.ndarray:
    arr = real_array(v, name, f"{size} numbers")
    if arr.shape != (size,):
        raise InvalidInputError(f"{name} must have shape ({size},), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError(f"{name} contains NaN or inf: {arr.tolist()}")
    if unit:
        norm = float(np.linalg.norm(arr))
        if norm < 1e-12:
            raise InvalidInputError(f"{name} must be a non-zero direction, got {arr.tolist()}")
        arr = arr / norm
    return arr


def _orthonormal_deviation(R: np.ndarray) -> np.ndarray:
    """Return max |RᵀR − I| for each matrix of a (..., 3, 3) stack."""
    RtR = np.swapaxes(R, -1, -2) @ R
    return np.abs(RtR - np.eye(3)).max(axis=(-1, -2))


def _project_rotations(R: np.ndarray) -> np.ndarray:
    """Nearest rotation matrices (polar decomposition by SVD) of a (M, 3, 3) stack."""
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt


def _rotation(R, name: str) -> np.ndarray:
    arr = np.array(real_array(R, name, "a 3x3 rotation matrix"))
    if arr.shape != (3, 3):
        raise InvalidInputError(f"{name} must be a 3x3 rotation matrix, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError(f"{name} contains NaN or inf")
    dev = float(_orthonormal_deviation(arr))
    if dev > NORMALIZE_TOL or np.linalg.det(arr) <= 0:
        raise InvalidInputError(
            f"{name} is not a rotation matrix (max |RᵀR − I| = {dev:.3g}, det = "
            f"{np.linalg.det(arr):.3g}); give an orthonormal matrix with determinant +1"
        )
    if dev > 1e-12:
        arr = _project_rotations(arr[None])[0]
    return arr


def _pose(T, name: str) -> np.ndarray:
    arr = np.array(real_array(T, name, "a (4, 4) homogeneous pose"))
    if arr.shape != (4, 4):
        raise InvalidInputError(f"{name} must be a (4, 4) homogeneous pose, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError(f"{name} contains NaN or inf")
    if np.abs(arr[3] - (0.0, 0.0, 0.0, 1.0)).max() > 1e-9:
        raise InvalidInputError(f"{name}'s last row must be [0, 0, 0, 1], got {arr[3].tolist()}")
    arr[:3, :3] = _rotation(arr[:3, :3], f"{name}'s rotation")
    arr[3] = (0.0, 0.0, 0.0, 1.0)
    return arr


def as_poses(poses, name: str = "poses") -> np.ndarray:
    """Check and return a stack of homogeneous poses as a float ``(N, 4, 4)`` array.

    Parameters
    ----------
    poses : array_like, shape (N, 4, 4) or (4, 4)
        Poses of the tip in the base frame (metres).  A single ``(4, 4)`` is one pose.
    name : str
        The argument's name, used in error messages.

    Returns
    -------
    ndarray, shape (N, 4, 4)
        A new array; rotations that were off by rounding (≤ :data:`NORMALIZE_TOL`) are
        re-orthonormalised.

    Raises
    ------
    InvalidInputError
        Wrong shape, no poses, NaN/inf, a last row other than ``[0, 0, 0, 1]`` or a rotation
        part that is not a rotation.
    """
    arr = np.array(real_array(poses, name, "an (N, 4, 4) array of poses"))
    if arr.shape == (4, 4):
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[1:] != (4, 4):
        raise InvalidInputError(f"{name} must have shape (N, 4, 4), got shape {arr.shape}")
    if arr.shape[0] == 0:
        raise InvalidInputError(f"{name} is empty: give at least one pose")
    bad = ~np.isfinite(arr).all(axis=(1, 2))
    if bad.any():
        raise InvalidInputError(
            f"{name} contains NaN or inf at pose index {int(np.flatnonzero(bad)[0])}"
        )
    last = np.abs(arr[:, 3] - (0.0, 0.0, 0.0, 1.0)).max(axis=1)
    if (last > 1e-9).any():
        i = int(np.flatnonzero(last > 1e-9)[0])
        raise InvalidInputError(
            f"{name}[{i}]'s last row must be [0, 0, 0, 1], got {arr[i, 3].tolist()}"
        )
    R = arr[:, :3, :3]
    dev = _orthonormal_deviation(R)
    det = np.linalg.det(R)
    badr = (dev > NORMALIZE_TOL) | (det <= 0)
    if badr.any():
        i = int(np.flatnonzero(badr)[0])
        raise InvalidInputError(
            f"{name}[{i}]'s rotation part is not a rotation matrix (max |RᵀR − I| = "
            f"{dev[i]:.3g}, det = {det[i]:.3g})"
        )
    fix = dev > 1e-12
    if fix.any():
        arr[fix, :3, :3] = _project_rotations(R[fix])
    arr[:, 3] = (0.0, 0.0, 0.0, 1.0)
    return arr


# ---------------------------------------------------------------------------- rotations
def _hat(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _exp_so3(w: np.ndarray) -> np.ndarray:
    """Rodrigues' formula for a (M, 3) stack of rotation vectors -> (M, 3, 3)."""
    theta = np.linalg.norm(w, axis=1)
    out = np.empty((len(w), 3, 3))
    for i, (v, t) in enumerate(zip(w, theta)):
        K = _hat(v)
        if t < 1e-8:
            out[i] = np.eye(3) + K + 0.5 * K @ K
        else:
            out[i] = np.eye(3) + (math.sin(t) / t) * K + ((1.0 - math.cos(t)) / (t * t)) * K @ K
    return out


def _log_so3(R: np.ndarray) -> np.ndarray:
    """Rotation vector (axis × angle, angle in [0, π]) of one rotation matrix."""
    cos = max(-1.0, min(1.0, 0.5 * (np.trace(R) - 1.0)))
    theta = math.acos(cos)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if theta < 1e-6:
        return 0.5 * v  # first order: R ≈ I + [w]
    if math.pi - theta > 1e-6:
        return theta / (2.0 * math.sin(theta)) * v
    # near π: axis from the symmetric part, R + I ≈ 2 k kᵀ
    B = 0.5 * (R + np.eye(3))
    k = np.sqrt(np.clip(np.diag(B), 0.0, None))
    j = int(np.argmax(k))
    k = B[j] / k[j]
    k /= np.linalg.norm(k)
    # orient the axis consistently with the (small) antisymmetric part
    if np.dot(k, v) < 0:
        k = -k
    return theta * k


def slerp(R0, R1, s):
    """Spherical linear interpolation between two rotation matrices.

    ``R(s) = R0 · exp(s · log(R0ᵀ R1))``: the geodesic from ``R0`` (s = 0) to ``R1``
    (s = 1), turned at constant angular speed about one fixed axis.  When the two rotations
    are exactly π apart the geodesic is not unique and one of the two is returned.

    Parameters
    ----------
    R0, R1 : array_like, shape (3, 3)
        Rotation matrices.
    s : float or array_like, shape (M,)
        Interpolation parameter(s) in [0, 1].

    Returns
    -------
    ndarray, shape (3, 3) or (M, 3, 3)
        One rotation for a scalar ``s``, a stack for an array.

    Raises
    ------
    InvalidInputError
        A matrix is not a rotation, or ``s`` is outside [0, 1] or not finite.
    """
    R0 = _rotation(R0, "R0")
    R1 = _rotation(R1, "R1")
    scalar = np.ndim(s) == 0
    sv = np.atleast_1d(real_array(s, "s", "a number or an array of numbers in [0, 1]"))
    if sv.ndim != 1:
        raise InvalidInputError(f"s must be a scalar or a 1-D array, got shape {sv.shape}")
    if not np.isfinite(sv).all() or (sv < 0).any() or (sv > 1).any():
        raise InvalidInputError("s must lie in [0, 1] (0 gives R0, 1 gives R1)")
    out = _slerp(R0, R1, sv)
    return out[0] if scalar else out


def _slerp(R0: np.ndarray, R1: np.ndarray, s: np.ndarray) -> np.ndarray:
    w = _log_so3(R0.T @ R1)
    out = R0 @ _exp_so3(s[:, None] * w[None, :])
    out[s == 0.0] = R0
    out[s == 1.0] = R1
    return out


def quaternion_to_matrix(q) -> np.ndarray:
    """Rotation matrices of unit quaternions ``(qw, qx, qy, qz)`` (scalar part first).

    Parameters
    ----------
    q : array_like, shape (4,) or (M, 4)
        Quaternions; they are normalised first (a zero quaternion is an error).

    Returns
    -------
    ndarray, shape (3, 3) or (M, 3, 3)

    Raises
    ------
    InvalidInputError
        Wrong shape, NaN/inf or a zero quaternion.
    """
    arr = real_array(q, "quaternions", "(4,) or (M, 4) quaternions (qw, qx, qy, qz)")
    single = arr.ndim == 1
    arr = np.atleast_2d(arr)
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise InvalidInputError(f"quaternions must have shape (4,) or (M, 4), got {np.shape(q)}")
    if not np.isfinite(arr).all():
        raise InvalidInputError("quaternions contain NaN or inf")
    norm = np.linalg.norm(arr, axis=1)
    if (norm < 1e-12).any():
        raise InvalidInputError("a quaternion is zero: it does not describe a rotation")
    w, x, y, z = (arr / norm[:, None]).T
    R = np.empty((len(arr), 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - z * w)
    R[:, 0, 2] = 2 * (x * z + y * w)
    R[:, 1, 0] = 2 * (x * y + z * w)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - x * w)
    R[:, 2, 0] = 2 * (x * z - y * w)
    R[:, 2, 1] = 2 * (y * z + x * w)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R[0] if single else R


def matrix_to_quaternion(R) -> np.ndarray:
    """Unit quaternions ``(qw, qx, qy, qz)`` of rotation matrices, with ``qw >= 0``.

    Parameters
    ----------
    R : array_like, shape (3, 3) or (M, 3, 3)
        Rotation matrices.

    Returns
    -------
    ndarray, shape (4,) or (M, 4)

    Raises
    ------
    InvalidInputError
        Not real numbers, a wrong shape, NaN or inf.
    """
    arr = real_array(R, "R", "(3, 3) or (M, 3, 3) rotation matrices")
    if arr.shape[-2:] != (3, 3) or arr.ndim not in (2, 3):
        raise InvalidInputError(f"R must have shape (3, 3) or (M, 3, 3), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError("R contains NaN or inf")
    single = arr.ndim == 2
    arr = arr.reshape(-1, 3, 3)
    q = np.empty((len(arr), 4))
    for i, m in enumerate(arr):
        tr = m[0, 0] + m[1, 1] + m[2, 2]
        if tr > 0:
            s = 2.0 * math.sqrt(tr + 1.0)
            q[i] = (0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s)
        elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
            s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
            q[i] = ((m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s)
        elif m[1, 1] > m[2, 2]:
            s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
            q[i] = ((m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s)
        else:
            s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
            q[i] = ((m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s)
    q /= np.linalg.norm(q, axis=1)[:, None]
    q[q[:, 0] < 0] *= -1.0
    return q[0] if single else q


def poses_from_xyzq(rows) -> np.ndarray:
    """Homogeneous poses from rows ``x y z qw qx qy qz`` (metres, unit quaternion).

    Parameters
    ----------
    rows : array_like, shape (N, 7) or (7,)

    Returns
    -------
    ndarray, shape (N, 4, 4)
    """
    arr = np.atleast_2d(real_array(rows, "rows", "(N, 7) rows x y z qw qx qy qz"))
    if arr.ndim != 2 or arr.shape[1] != 7:
        raise InvalidInputError(f"rows must have shape (N, 7) (x y z qw qx qy qz), got {np.shape(rows)}")
    T = np.zeros((len(arr), 4, 4))
    T[:, :3, :3] = quaternion_to_matrix(arr[:, 3:])
    T[:, :3, 3] = arr[:, :3]
    T[:, 3, 3] = 1.0
    return T


def poses_to_xyzq(poses) -> np.ndarray:
    """Rows ``x y z qw qx qy qz`` (metres, unit quaternion with ``qw >= 0``) of poses.

    Parameters
    ----------
    poses : array_like, shape (N, 4, 4) or (4, 4)

    Returns
    -------
    ndarray, shape (N, 7)
    """
    T = as_poses(poses)
    return np.hstack([T[:, :3, 3], matrix_to_quaternion(T[:, :3, :3])])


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
    T0 = _pose(start, "start")
    T1 = _pose(end, "end")
    n = _count(n, "n", 2)
    if orientation not in ("slerp", "hold"):
        raise InvalidInputError(f"orientation must be 'slerp' or 'hold', got {orientation!r}")
    s = np.linspace(0.0, 1.0, n)
    out = np.zeros((n, 4, 4))
    out[:, :3, 3] = T0[:3, 3] + s[:, None] * (T1[:3, 3] - T0[:3, 3])
    out[:, 3, 3] = 1.0
    if orientation == "slerp":
        out[:, :3, :3] = _slerp(T0[:3, :3], T1[:3, :3], s)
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
    T0 = _pose(start, "start")
    w = _positive(width, "width")
    h = _positive(height, "height")
    if frame not in ("base", "tool"):
        raise InvalidInputError(f"frame must be 'base' or 'tool', got {frame!r}")
    if anchor not in ("corner", "center"):
        raise InvalidInputError(f"anchor must be 'corner' or 'center', got {anchor!r}")
    pps = _count(points_per_side, "points_per_side", 2 if repeat_corners else 1)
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
        ref = _vector(x_axis, "x_axis", unit=True)
        e1 = ref - normal * np.dot(ref, normal)
        if np.linalg.norm(e1) < 1e-6:
            raise InvalidInputError("x_axis is parallel to normal: give a direction in the arc's plane")
    e1 = e1 / np.linalg.norm(e1)
    return e1, np.cross(normal, e1)


def _centre_and_rotation(center, orientation) -> tuple[np.ndarray, np.ndarray]:
    arr = real_array(center, "center", "a point (3,) or a (4, 4) pose")
    if arr.shape == (4, 4):
        T = _pose(arr, "center")
        R = T[:3, :3] if orientation is None else _rotation(orientation, "orientation")
        return T[:3, 3], R
    c = _vector(center, "center")
    if orientation is None:
        raise InvalidInputError(
            "give the tool orientation to hold along the arc: orientation=<3x3 rotation>, "
            "or pass center as a (4, 4) pose whose rotation is held"
        )
    return c, _rotation(orientation, "orientation")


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
    r = _positive(radius, "radius")
    nrm = _vector(normal, "normal", unit=True)
    n = _count(n, "n", 2)
    a0 = _finite(start_angle, "start_angle")
    sw = _finite(sweep, "sweep")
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
) -> np.ndarray:
    """Poses evenly spaced on a full circle, orientation held.

    ``n`` poses at ``θ_k = start_angle ± 2π·k/n`` (``k = 0 … n−1``; ``+`` is
    counter-clockwise about ``normal``), so consecutive poses are ``2π r/n`` apart and the
    start is not repeated; ``closed=True`` appends the start pose again (``n + 1`` poses).
    The angle convention is that of :func:`arc`.

    Parameters
    ----------
    center : array_like, shape (3,) or (4, 4)
        Centre (metres), or a pose whose rotation is held.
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

    Returns
    -------
    ndarray, shape (n, 4, 4) or (n + 1, 4, 4)
    """
    c, R = _centre_and_rotation(center, orientation)
    r = _positive(radius, "radius")
    nrm = _vector(normal, "normal", unit=True)
    n = _count(n, "n", 3)
    a0 = _finite(start_angle, "start_angle")
    e1, e2 = _circle_basis(nrm, x_axis)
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
    n = _count(n, "n", 2)
    t = np.linspace(0.0, 1.0, n)
    s = t**3 * (10.0 - 15.0 * t + 6.0 * t * t)
    out = a + s[:, None] * (b - a)
    out[-1] = b
    return out


# ---------------------------------------------------------------------------- pose files
def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in _SUFFIXES:
        raise PoseFileError(
            f"{path}: unknown pose file type {suffix or '(no extension)'!r}; use one of "
            f"{', '.join(_SUFFIXES)}"
        )
    return suffix


def _normalise_quaternions(path: Path, q: np.ndarray, where: list[str]) -> np.ndarray:
    norm = np.linalg.norm(q, axis=1)
    dev = np.abs(norm - 1.0)
    bad = dev > NORMALIZE_TOL
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise PoseFileError(
            f"{path}: {where[i]}: quaternion (qw, qx, qy, qz) = {q[i].tolist()} has norm "
            f"{norm[i]:.6g}, not 1 within {NORMALIZE_TOL:g}; check the column order "
            f"(x y z qw qx qy qz, scalar first) and the values"
        )
    loud = dev > _SILENT_TOL
    if loud.any():
        i = int(np.argmax(dev))
        warn(
            f"{path}: {int(loud.sum())} quaternion(s) normalised to unit length (largest "
            f"deviation {dev[i]:.3g} at {where[i]}; accepted up to {NORMALIZE_TOL:g})",
            PoseNormalizationWarning,
        )
    return q / norm[:, None]


def _from_matrices(path: Path, T: np.ndarray, where: list[str]) -> np.ndarray:
    T = np.array(T, dtype=float)
    last = np.abs(T[:, 3] - (0.0, 0.0, 0.0, 1.0)).max(axis=1)
    if (last > 1e-9).any():
        i = int(np.flatnonzero(last > 1e-9)[0])
        raise PoseFileError(
            f"{path}: {where[i]}: the last row of a 4x4 pose must be [0, 0, 0, 1], got "
            f"{T[i, 3].tolist()}"
        )
    R = T[:, :3, :3]
    dev = _orthonormal_deviation(R)
    det = np.linalg.det(R)
    bad = (dev > NORMALIZE_TOL) | (det <= 0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise PoseFileError(
            f"{path}: {where[i]}: the 3x3 rotation part is not a rotation matrix (max "
            f"|RᵀR − I| = {dev[i]:.3g}, accepted up to {NORMALIZE_TOL:g}; det = {det[i]:.3g})"
        )
    loud = dev > _SILENT_TOL
    if loud.any():
        i = int(np.argmax(dev))
        warn(
            f"{path}: {int(loud.sum())} rotation matri(x/ces) re-orthonormalised (largest "
            f"max |RᵀR − I| {dev[i]:.3g} at {where[i]}; accepted up to {NORMALIZE_TOL:g})",
            PoseNormalizationWarning,
        )
    fix = dev > 1e-12
    if fix.any():
        T[fix, :3, :3] = _project_rotations(R[fix])
    T[:, 3] = (0.0, 0.0, 0.0, 1.0)
    return T


def _from_rows(path: Path, rows: np.ndarray, where: list[str]) -> np.ndarray:
    q = _normalise_quaternions(path, rows[:, 3:7], where)
    T = np.zeros((len(rows), 4, 4))
    T[:, :3, :3] = quaternion_to_matrix(q)
    T[:, :3, 3] = rows[:, :3]
    T[:, 3, 3] = 1.0
    return T


def _check_finite(path: Path, arr: np.ndarray, where: list[str]) -> None:
    bad = ~np.isfinite(arr.reshape(len(arr), -1)).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise PoseFileError(f"{path}: {where[i]}: contains NaN or inf; every value must be a finite number")


def _split(line_text: str, comma: bool) -> list[str]:
    if comma:
        return [t.strip() for t in line_text.split(",")]
    return line_text.split()


def _load_text(path: Path) -> np.ndarray:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise PoseFileError(f"{path}: not a text file ({exc}); CSV pose files are UTF-8 text") from exc
    lines = [
        (i + 1, ln.strip())
        for i, ln in enumerate(text.splitlines())
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if not lines:
        raise PoseFileError(
            f"{path}: the file is empty; expected a header line 'x y z qw qx qy qz' and one pose a line"
        )
    header_no, header = lines[0]
    comma = "," in header
    names = [t.lower() for t in _split(header, comma)]
    try:
        [float(t) for t in names]
        numeric = True
    except ValueError:
        numeric = False
    if numeric:
        raise PoseFileError(
            f"{path}: line {header_no} holds numbers, not a header; the first line must name the "
            f"columns, e.g. 'x,y,z,qw,qx,qy,qz' (quaternion order matters, so it is never guessed)"
        )
    dup = sorted({c for c in names if names.count(c) > 1 and c in COLUMNS})
    if dup:
        raise PoseFileError(f"{path}: line {header_no}: column(s) {', '.join(dup)} appear more than once")
    missing = [c for c in COLUMNS if c not in names]
    if missing:
        raise PoseFileError(
            f"{path}: line {header_no}: missing column(s) {', '.join(missing)}; the header must "
            f"name x y z qw qx qy qz (metres, unit quaternion scalar first), found: "
            f"{' '.join(names)}"
        )
    idx = [names.index(c) for c in COLUMNS]
    data = lines[1:]
    if not data:
        raise PoseFileError(f"{path}: the file has a header but no poses")
    rows = np.empty((len(data), 7))
    where = []
    for r, (no, ln) in enumerate(data):
        fields = _split(ln, comma)
        if len(fields) != len(names):
            raise PoseFileError(
                f"{path}: line {no}: {len(fields)} values, but the header names {len(names)} columns"
            )
        try:
            rows[r] = [float(fields[j]) for j in idx]
        except ValueError as exc:
            raise PoseFileError(f"{path}: line {no}: not a number: {exc}") from exc
        where.append(f"line {no}")
    _check_finite(path, rows, where)
    return _from_rows(path, rows, where)


def _load_npy(path: Path) -> np.ndarray:
    try:
        arr = np.load(path, allow_pickle=False)
    except ValueError as exc:
        raise PoseFileError(f"{path}: not a plain numeric .npy array ({exc})") from exc
    except (OSError, EOFError) as exc:
        raise PoseFileError(f"{path}: cannot read as .npy: {exc}") from exc
    if not isinstance(arr, np.ndarray) or arr.dtype.kind not in "fiu":
        raise PoseFileError(f"{path}: expected a numeric array, got dtype {getattr(arr, 'dtype', type(arr))}")
    arr = arr.astype(float)
    if arr.shape == (4, 4) or arr.shape == (7,):
        arr = arr[None]
    if arr.size == 0:
        raise PoseFileError(f"{path}: the array is empty (shape {arr.shape}); it holds no poses")
    where = [f"pose {i}" for i in range(len(arr))]
    if arr.ndim == 3 and arr.shape[1:] == (4, 4):
        _check_finite(path, arr, where)
        return _from_matrices(path, arr, where)
    if arr.ndim == 2 and arr.shape[1] == 7:
        _check_finite(path, arr, where)
        return _from_rows(path, arr, where)
    raise PoseFileError(
        f"{path}: array of shape {arr.shape}; expected (N, 4, 4) homogeneous poses or (N, 7) "
        f"rows x y z qw qx qy qz"
    )


def _load_json(path: Path) -> np.ndarray:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise PoseFileError(f"{path}: invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from exc
    except UnicodeDecodeError as exc:
        raise PoseFileError(f"{path}: not a UTF-8 JSON file ({exc})") from exc
    except RecursionError as exc:
        raise PoseFileError(f"{path}: JSON nested too deeply: a pose file is a list of poses") from exc
    if isinstance(doc, dict):
        if "poses" not in doc:
            raise PoseFileError(
                f"{path}: a top-level JSON object must hold the list under the key 'poses'; "
                f"found keys {sorted(doc)}"
            )
        doc = doc["poses"]
    if not isinstance(doc, list):
        raise PoseFileError(f"{path}: expected a JSON list of poses, got {type(doc).__name__}")
    if not doc:
        raise PoseFileError(f"{path}: the list of poses is empty")
    where = [f"entry {i}" for i in range(len(doc))]
    if all(isinstance(e, dict) for e in doc):
        rows = np.empty((len(doc), 7))
        for i, e in enumerate(doc):
            missing = [c for c in COLUMNS if c not in e]
            if missing:
                raise PoseFileError(
                    f"{path}: entry {i}: missing key(s) {', '.join(missing)}; every pose needs "
                    f"x, y, z (metres) and qw, qx, qy, qz (unit quaternion)"
                )
            try:
                rows[i] = [float(e[c]) for c in COLUMNS]
            except (TypeError, ValueError) as exc:
                raise PoseFileError(f"{path}: entry {i}: values must be numbers ({exc})") from exc
        _check_finite(path, rows, where)
        return _from_rows(path, rows, where)
    if all(isinstance(e, list) for e in doc):
        try:
            arr = np.array(doc, dtype=float)
        except (TypeError, ValueError) as exc:
            raise PoseFileError(
                f"{path}: poses given as lists must all be 4x4 nested lists of numbers ({exc})"
            ) from exc
        if arr.ndim != 3 or arr.shape[1:] != (4, 4):
            raise PoseFileError(
                f"{path}: poses given as lists must be 4x4 nested lists; got shape {arr.shape}"
            )
        _check_finite(path, arr, where)
        return _from_matrices(path, arr, where)
    raise PoseFileError(
        f"{path}: every entry must be an object with x, y, z, qw, qx, qy, qz, or every entry a "
        f"4x4 nested list; the list mixes them or holds something else"
    )


def load_poses(path) -> np.ndarray:
    """Read a pose file (CSV/text, ``.npy`` or JSON; see the module docstring).

    Parameters
    ----------
    path : str or Path
        The file; its extension selects the format (``.csv``, ``.txt``, ``.tsv``, ``.npy``,
        ``.json``).

    Returns
    -------
    ndarray, shape (N, 4, 4)
        Poses in metres; N >= 1.

    Raises
    ------
    PoseFileError
        The file is missing, has an unknown extension, is empty, lacks a column, has the
        wrong shape, holds NaN/inf or a quaternion/rotation further than
        :data:`NORMALIZE_TOL` from unit/orthonormal.  The message names the line or entry.

    Warns
    -----
    PoseNormalizationWarning
        When quaternions or rotations were normalised by more than rounding.
    """
    p = Path(path)
    suffix = _suffix(p)
    if not p.is_file():
        raise PoseFileError(f"pose file not found: {p}")
    if suffix == ".npy":
        return _load_npy(p)
    if suffix == ".json":
        return _load_json(p)
    return _load_text(p)


def save_poses(path, poses) -> Path:
    """Write poses to a file that :func:`load_poses` reads back exactly.

    ``.csv`` writes comma-separated rows ``x,y,z,qw,qx,qy,qz`` under that header, ``.txt``
    and ``.tsv`` the same separated by spaces or tabs, ``.npy`` the ``(N, 4, 4)`` array and
    ``.json`` a list of objects ``{"x": …, "qw": …}``.  Text formats keep 17 significant
    digits, so values round-trip to the last bit of the quaternion.

    Parameters
    ----------
    path : str or Path
        Destination; its extension selects the format.
    poses : array_like, shape (N, 4, 4) or (4, 4)
        Poses in metres.

    Returns
    -------
    Path
        The file written.
    """
    p = Path(path)
    suffix = _suffix(p)
    from .files import atomic_file

    T = as_poses(poses)
    if suffix == ".npy":
        with atomic_file(p) as fh:
            np.save(fh, T)
        return p
    rows = poses_to_xyzq(T)
    if suffix == ".json":
        doc = [{c: float(v) for c, v in zip(COLUMNS, row)} for row in rows]
        with atomic_file(p, "w") as fh:
            fh.write(json.dumps(doc, indent=1) + "\n")
        return p
    sep = {".csv": ",", ".txt": " ", ".tsv": "\t"}[suffix]
    lines = [sep.join(COLUMNS)]
    lines += [sep.join(repr(float(v)) for v in row) for row in rows]
    with atomic_file(p, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    return p
