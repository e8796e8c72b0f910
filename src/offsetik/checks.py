"""The one type check of every array (and number) the public API takes.

Joint angles, poses, rotations, quaternions, positions, sizes: every entry point turns its
array arguments into float64 through :func:`real_array`, which takes real numbers only —
NumPy's floating kinds and integers (``[0, 0, 0, 0, 0, 0]`` is six angles), and nothing
that merely converts: complex (its imaginary part would be dropped), strings and bytes
(``"1.5"`` would be parsed), booleans, objects, datetimes and timedeltas, structured records.
Each is refused with the same :class:`~offsetik.errors.InvalidInputError`, naming the
argument and what it must be.  Shapes and values (finite, in range) are each entry point's
own checks, made after this one.
"""

from __future__ import annotations

import numpy as np

from .errors import InvalidInputError

__all__ = ["REAL_KINDS", "real_array", "real_scalar"]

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
