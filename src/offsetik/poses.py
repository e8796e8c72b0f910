"""Poses and rotations: the checks of the path builders' arguments, and the conversions.

:func:`as_poses` checks a stack of homogeneous poses (shape, finite, rigid) and returns
it as a float ``(N, 4, 4)`` array; the builders of :mod:`offsetik.paths` check each of their
arguments the same way.  A rotation within :data:`NORMALIZE_TOL` of orthonormal (max
|RᵀR − I|) is re-orthonormalised, silently (rounding: the policy :data:`BUILDER` of
:func:`offsetik.checks.check_rotations`); beyond, or with det R ≤ 0, it is an
:class:`~offsetik.errors.InvalidInputError` that names the argument.

Conversions: :func:`quaternion_to_matrix`, :func:`matrix_to_quaternion` (unit quaternions
``(qw, qx, qy, qz)``, scalar first), :func:`poses_from_xyzq`, :func:`poses_to_xyzq` (rows
``x y z qw qx qy qz``) and :func:`slerp`, the geodesic between two rotations (its logarithm
is the compiled kernel's, ``offsetik._core.log3_many``).

Everything here is importable from :mod:`offsetik.paths` too.
"""

from __future__ import annotations

import math

import numpy as np

from .checks import RepairPolicy, check_poses, check_rotations, real_array, real_scalar
from .config import NORMALIZE_TOL
from .errors import InvalidInputError

__all__ = [
    "BUILDER",
    "NORMALIZE_TOL",
    "PoseNormalizationWarning",
    "as_poses",
    "matrix_to_quaternion",
    "poses_from_xyzq",
    "poses_to_xyzq",
    "quaternion_to_matrix",
    "slerp",
]

#: The path builders' arguments: up to NORMALIZE_TOL from orthonormal, re-orthonormalised
#: silently (above 1e-12: the repair of rounding changes nothing at 1e-12).
BUILDER = RepairPolicy(exact=1e-12, repair=NORMALIZE_TOL)


class PoseNormalizationWarning(UserWarning):
    """A pose read from a file or argument was not exactly a rotation and was normalised."""


# ---------------------------------------------------------------------------- arguments
def count(n, name: str, minimum: int) -> int:
    """``n`` as an int in [``minimum``, ``offsetik.config.MAX_POINTS``] (a whole float counts).

    Raises
    ------
    InvalidInputError
        Not a whole number, or out of that range.
    """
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


def positive(x, name: str, unit: str = "m") -> float:
    """``x`` as a positive finite float; :class:`InvalidInputError` naming ``name`` otherwise."""
    v = real_scalar(x, name, f"a positive number ({unit})")
    if not math.isfinite(v) or v <= 0.0:
        raise InvalidInputError(f"{name} must be a positive finite number ({unit}), got {x!r}")
    return v


def finite(x, name: str, unit: str = "rad") -> float:
    """``x`` as a finite float; :class:`InvalidInputError` naming ``name`` otherwise."""
    v = real_scalar(x, name, f"a number ({unit})")
    if not math.isfinite(v):
        raise InvalidInputError(f"{name} must be finite ({unit}), got {x!r}")
    return v


def vector(v, name: str, size: int = 3, unit: bool = False) -> np.ndarray:
    """``v`` as ``size`` finite floats (normalised to length 1 with ``unit``).

    Raises
    ------
    InvalidInputError
        Another shape, NaN or inf, or (with ``unit``) a zero vector.
    """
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


def rotation(R, name: str) -> np.ndarray:
    """``R`` as a (3, 3) rotation, checked and repaired by :data:`BUILDER`."""
    arr = np.array(real_array(R, name, "a 3x3 rotation matrix"))
    if arr.shape != (3, 3):
        raise InvalidInputError(f"{name} must be a 3x3 rotation matrix, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError(f"{name} contains NaN or inf")
    return check_rotations(arr[None], BUILDER, name)[0]


def pose(T, name: str) -> np.ndarray:
    """``T`` as a (4, 4) homogeneous pose, checked and repaired by :data:`BUILDER`."""
    arr = np.array(real_array(T, name, "a (4, 4) homogeneous pose"))
    if arr.shape != (4, 4):
        raise InvalidInputError(f"{name} must be a (4, 4) homogeneous pose, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidInputError(f"{name} contains NaN or inf")
    return check_poses(arr[None], BUILDER, name)[0]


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
    return check_poses(arr, BUILDER, lambda i: f"{name}[{i}]")


# ---------------------------------------------------------------------------- rotations
def _exp_so3(w: np.ndarray) -> np.ndarray:
    """The rotations exp(ŵ) of a (M, 3) stack of rotation vectors -> (M, 3, 3) (the kernel's
    Rodrigues formula)."""
    from . import _core

    return _core.exp3_many(np.ascontiguousarray(w, dtype=float))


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
    R0 = rotation(R0, "R0")
    R1 = rotation(R1, "R1")
    scalar = np.ndim(s) == 0
    sv = np.atleast_1d(real_array(s, "s", "a number or an array of numbers in [0, 1]"))
    if sv.ndim != 1:
        raise InvalidInputError(f"s must be a scalar or a 1-D array, got shape {sv.shape}")
    if not np.isfinite(sv).all() or (sv < 0).any() or (sv > 1).any():
        raise InvalidInputError("s must lie in [0, 1] (0 gives R0, 1 gives R1)")
    out = geodesic(R0, R1, sv)
    return out[0] if scalar else out


def geodesic(R0: np.ndarray, R1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """:func:`slerp` of checked rotations ``R0``, ``R1`` at the (M,) parameters ``s``."""
    from . import _core

    w = _core.log3_many(np.ascontiguousarray((R0.T @ R1)[None]))[0]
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
