"""Pose files: the targets of ``offsetik track --poses`` and ``offsetik batch``, read and written.

:func:`load_poses` and :func:`save_poses` read and write

* **CSV / text** (``.csv``, ``.txt``, ``.tsv``): a header line naming the columns
  ``x y z qw qx qy qz`` (any order, extra columns ignored), separated by commas or by
  whitespace; one pose a line; positions in metres, unit quaternion with the scalar part
  ``qw`` first.  Blank lines and lines starting with ``#`` are skipped.
* **NumPy** (``.npy``): an array of shape ``(N, 4, 4)`` (homogeneous matrices) or ``(N, 7)``
  (rows ``x y z qw qx qy qz``); a single ``(4, 4)`` or ``(7,)`` is one pose.
* **JSON** (``.json``): a list of objects with keys ``x, y, z, qw, qx, qy, qz``, or a list of
  4×4 nested lists; either list may also sit under the key ``"poses"`` of a top-level object.

A quaternion whose norm differs from 1 by at most :data:`~offsetik.config.NORMALIZE_TOL`
(and a rotation matrix whose ``RᵀR`` differs from the identity by at most that much in any
entry: the policy :data:`FILE` of :func:`offsetik.checks.check_rotations`) is normalised;
above ``1e-9`` a :class:`~offsetik.poses.PoseNormalizationWarning` says so.  Beyond the
tolerance, and for a missing column, a wrong shape, NaN/inf or an empty file, a
:class:`~offsetik.errors.PoseFileError` says what is wrong and where.

Both are importable from :mod:`offsetik.paths` too.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .caller import warn
from .checks import RepairPolicy, check_poses
from .config import NORMALIZE_TOL
from .errors import PoseFileError
from .poses import PoseNormalizationWarning, as_poses, poses_to_xyzq, quaternion_to_matrix

__all__ = ["COLUMNS", "FILE", "load_poses", "save_poses"]

#: The columns of a CSV/text pose file (and of an ``(N, 7)`` array): metres, then a unit
#: quaternion with the scalar part first.
COLUMNS = ("x", "y", "z", "qw", "qx", "qy", "qz")

#: A pose file's rotations (and quaternions): up to NORMALIZE_TOL from orthonormal (unit),
#: normalised; above 1e-9 (more than float rounding: a file written with few digits) with a
#: PoseNormalizationWarning.
FILE = RepairPolicy(exact=1e-12, repair=NORMALIZE_TOL, quiet=1e-9, warning=PoseNormalizationWarning)

_TEXT_SUFFIXES = (".csv", ".txt", ".tsv")
_SUFFIXES = _TEXT_SUFFIXES + (".npy", ".json")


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
    loud = dev > FILE.quiet
    if loud.any():
        i = int(np.argmax(dev))
        warn(
            f"{path}: {int(loud.sum())} quaternion(s) normalised to unit length (largest "
            f"deviation {dev[i]:.3g} at {where[i]}; accepted up to {NORMALIZE_TOL:g})",
            PoseNormalizationWarning,
        )
    return q / norm[:, None]


def _from_matrices(path: Path, T: np.ndarray, where: list[str]) -> np.ndarray:
    return check_poses(np.array(T, dtype=float), FILE, lambda i: f"{path}: {where[i]}",
                       error=PoseFileError)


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
