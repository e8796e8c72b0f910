"""The one type check of every array (and number) the public API takes.

Joint angles, poses, rotations, quaternions, positions, sizes: every entry point turns its
array arguments into float64 through :func:`real_array`, which takes real numbers only —
NumPy's floating kinds and integers (``[0, 0, 0, 0, 0, 0]`` is six angles), and nothing
that merely converts: complex (its imaginary part would be dropped), strings and bytes
(``"1.5"`` would be parsed), booleans, objects, datetimes and timedeltas, structured records.
Each is refused with the same :class:`~offsetik.errors.InvalidInputError`, naming the
argument and what it must be.  Shapes and values (finite, in range) are each entry point's
own checks, made after this one.

Rotations and poses then have one check, :func:`check_rotations` / :func:`check_poses`
(right-handed, orthonormal, the last row of a pose), whose :class:`RepairPolicy` says how
far from orthonormal a rotation is taken as it is, re-orthonormalised (the nearest rotation,
by the polar decomposition), reported by a warning, or refused.  Each kind of input has its
policy, named where it is used: a path builder's argument (:data:`offsetik.poses.BUILDER`),
a pose file (:data:`offsetik.posefiles.FILE`), a scene obstacle's pose
(:data:`offsetik.scene.SCENE`), a capability map's orientations
(:data:`offsetik.reach.ORIENTATIONS`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import InvalidInputError

__all__ = ["LAST_ROW_TOL", "REAL_KINDS", "RepairPolicy", "check_poses", "check_rotations", "orthonormality", "real_array",
           "real_scalar"]

#: Largest |entry − (0, 0, 0, 1)| of a pose's last row.
LAST_ROW_TOL = 1e-9

#: NumPy dtype kinds accepted as real numbers: floating, signed and unsigned integers.
REAL_KINDS = "fiu"


def real_array(x, name: str, what: str) -> np.ndarray:
    """``x`` as a float64 array (no copy when it already is one).

    Parameters
    ----------
    x : array_like
    name : str
        The argument's name, for the message (``"q"``, ``"poses"``).
    what : str
        What it must be (``"6 joint angles (radians)"``), for the message.

    Raises
    ------
    InvalidInputError
        ``x`` is not an array of real numbers (complex, str, bytes, bool, object, datetime,
        timedelta, a structured dtype) or cannot be made an array (ragged nesting).
    """
    if type(x) is np.ndarray and x.dtype == np.float64:
        return x
    try:
        a = np.asarray(x)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be {what}, got {type(x).__name__}") from exc
    if a.dtype.kind not in REAL_KINDS or a.dtype.fields is not None:
        raise InvalidInputError(f"{name} must be {what} as real numbers, got dtype {a.dtype}")
    return a.astype(np.float64, copy=False)


def real_scalar(x, name: str, what: str) -> float:
    """``x`` as a float: a Python or NumPy real number (not a bool, string or complex).

    Raises
    ------
    InvalidInputError
        ``x`` is not one real number.
    """
    a = real_array(x, name, what)
    if a.ndim != 0:
        raise InvalidInputError(f"{name} must be {what} (one number), got shape {a.shape}")
    return float(a)


@dataclass(frozen=True)
class RepairPolicy:
    """How :func:`check_rotations` treats a rotation that is not exactly orthonormal.

    ``dev`` is max |RᵀR − I| of the matrix.  Up to ``exact`` it is taken as it is; up to
    ``repair`` it is replaced by the nearest rotation (polar decomposition) and, above
    ``quiet``, reported once per call by a ``warning``; beyond ``repair``, or with
    det R ≤ 0, it is refused.

    Attributes
    ----------
    exact, repair : float
        Deviations (dimensionless).
    quiet : float
        Repairs up to this deviation are silent (``inf``: all are).
    warning : type or None
        The warning class of the louder repairs.
    """

    exact: float
    repair: float
    quiet: float = math.inf
    warning: type | None = None


def _name(subject, i: int) -> str:
    return subject(i) if callable(subject) else str(subject)


def orthonormality(R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """max |RᵀR − I| and det R of each matrix of a (N, 3, 3) stack, the measure of every
    rotation check.  Computed in pieces of ``CHECK_CHUNK`` matrices: one NumPy call on a
    million of them holds the interpreter for seconds (Ctrl-C would wait for it)."""
    from .config import CHECK_CHUNK

    n = R.shape[0]
    dev = np.empty(n)
    det = np.empty(n)
    for a in range(0, n, CHECK_CHUNK):
        Ra = R[a:a + CHECK_CHUNK]
        dev[a:a + CHECK_CHUNK] = np.abs(np.einsum("nki,nkj->nij", Ra, Ra) - np.eye(3)).max(axis=(1, 2))
        det[a:a + CHECK_CHUNK] = np.linalg.det(Ra)
    return dev, det


def check_rotations(R: np.ndarray, policy: RepairPolicy, subject, *,
                    error=InvalidInputError) -> np.ndarray:
    """The rotations ``R``, checked and repaired by ``policy``.

    Parameters
    ----------
    R : ndarray, shape (N, 3, 3)
        Finite real matrices (the caller checked type, shape and finiteness).
    policy : RepairPolicy
    subject : str or callable(int) -> str
        What matrix ``i`` is, for the messages (``"R1"``, ``lambda i: f"poses[{i}]"``).
    error : callable(str) -> Exception
        Makes the exception raised (an :class:`~offsetik.errors.OffsetIKError` subclass,
        or a function that makes one with more fields).

    Returns
    -------
    ndarray, shape (N, 3, 3)
        ``R`` itself when no matrix needed repair, else a repaired copy.

    Raises
    ------
    error
        A matrix further than ``policy.repair`` from orthonormal, or with det R ≤ 0.
    """
    dev, det = orthonormality(R)
    bad = (dev > policy.repair) | ~(det > 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise error(f"{_name(subject, i)} is not a rotation matrix (max |RᵀR − I| = {dev[i]:.3g}, "
                    f"det = {det[i]:.3g}; accepted up to {policy.repair:g}): give an orthonormal "
                    "matrix with determinant +1")
    fix = dev > policy.exact
    if not fix.any():
        return R
    R = np.array(R, dtype=float)
    U, _, Vt = np.linalg.svd(R[fix])
    R[fix] = U @ Vt
    loud = dev > policy.quiet
    if policy.warning is not None and loud.any():
        from .caller import warn

        i = int(np.argmax(dev))
        warn(f"{int(loud.sum())} rotation(s) re-orthonormalised (largest max |RᵀR − I| "
             f"{dev[i]:.3g}, {_name(subject, i)}; accepted up to {policy.repair:g})", policy.warning)
    return R


def check_poses(T: np.ndarray, policy: RepairPolicy, subject, *, error=InvalidInputError,
                max_translation: float | None = None, unit: str = "metres") -> np.ndarray:
    """The homogeneous poses ``T``, checked: the last row (0, 0, 0, 1) within
    :data:`LAST_ROW_TOL`, the translation within ``max_translation``, the rotation by
    :func:`check_rotations` with ``policy``.

    Parameters
    ----------
    T : ndarray, shape (N, 4, 4)
        Finite real matrices (the caller checked type, shape and finiteness).
    policy : RepairPolicy
    subject : str or callable(int) -> str
        What pose ``i`` is, for the messages.
    error : callable(str) -> Exception
        As for :func:`check_rotations`.
    max_translation : float, optional
        Largest |x|, |y|, |z| accepted (metres).
    unit : str
        What the translation is in, for that message.

    Returns
    -------
    ndarray, shape (N, 4, 4)
        A new array: the rotations repaired as ``policy`` says, the last row exactly (0, 0, 0, 1).

    Raises
    ------
    error
        The first bad pose, named by ``subject``.
    """
    last = np.abs(T[:, 3] - (0.0, 0.0, 0.0, 1.0)).max(axis=1)
    if (last > LAST_ROW_TOL).any():
        i = int(np.argmax(last > LAST_ROW_TOL))
        raise error(f"{_name(subject, i)}: its last row must be [0, 0, 0, 1], got {T[i, 3].tolist()}")
    if max_translation is not None:
        far = np.abs(T[:, :3, 3]).max(axis=1) > max_translation
        if far.any():
            i = int(np.argmax(far))
            raise error(f"{_name(subject, i)}: its translation {T[i, :3, 3].tolist()} is beyond "
                        f"{max_translation:g} m: poses are in {unit}")
    out = np.array(T, dtype=float)
    out[:, :3, :3] = check_rotations(out[:, :3, :3], policy,
                                     lambda i: f"{_name(subject, i)}: its rotation", error=error)
    out[:, 3] = (0.0, 0.0, 0.0, 1.0)
    return out
