"""The Zarr store of a capability map (:mod:`offsetik.reach`): layout, checksums, verification.

Every chunk of the map carries a checksum written after its data, so that a store can be
trusted: a chunk is *done* only when its statistics, its checksum and its done flag agree.

Layout (a Zarr group)
---------------------
``stats`` (V, S) float32, chunks (C, S)
    one row per voxel, one column per statistic;
``checksums`` (number of chunks, 32) uint8
    per chunk the SHA-256 of: the map's *inputs* (the attributes that decide its values:
    the arm, its locked joints, the grid, the orientation set and its hash, the scene, the
    tolerance, the chunk size and the columns), the chunk's number and its statistics as
    little-endian float32; all zero while the chunk is not written;
``done`` (number of chunks,) uint8
    1 once the chunk's statistics and checksum are written (written last);
``orientations`` (K, 3, 3) float64
    the tool rotations; their SHA-256 is the attribute ``orientations_sha256``.

The group's attributes carry ``attrs_sha256``, the SHA-256 of all the others: an edited
attribute is detected.  A chunk is written in the order statistics → checksum → done flag;
Zarr writes each of its chunk files atomically.

Reading a store (:func:`read`) checks everything: the attributes' hash, the arrays' shapes,
types and chunking, the orientations' hash, and every chunk marked done against its
checksum; any failure raises :class:`~offsetik.errors.MapStoreError` naming the chunk (and
its voxel range) or the array, and the command that recomputes it.  Resuming a store
(:func:`reopen`) runs the same checks and repairs what it can: chunks that fail are cleared
and recomputed, lost done flags of verified chunks are restored, edited attributes and
orientations are rewritten from the call's own; each repair is reported.  A store whose
layout itself is damaged (a group or array whose metadata cannot be read, an array of
another shape) is refused with ``--overwrite`` as the way out.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from .errors import InvalidInputError, MapMismatchError, MapStoreError

#: The ``format`` attribute of a map store (bumped when the layout changes).
FORMAT = "offsetik.capability_map/2"
#: Formats of older offsetik versions (no checksums: they cannot be verified).
OLD_FORMATS = ("offsetik.capability_map/1",)
#: Chunk flags (and checksums) per Zarr chunk of the ``done`` and ``checksums`` arrays.
DONE_BLOCK = 4096
#: Bytes of a chunk's checksum (SHA-256).
SUM_BYTES = 32
#: The attributes that decide a map's values (what ``resume`` must match, and what every
#: chunk's checksum covers).
DEFINING = ("format", "urdf_sha256", "tip", "base", "grid", "orientation_set", "orientations_sha256",
            "tol", "max_iter", "chunk", "columns", "scene_sha256", "collision_margin", "locked")
#: How many failing chunks a message lists before "and N more".
LISTED = 5

# chunk states found by a survey
_PENDING, _GOOD, _UNFLAGGED, _BAD = 0, 1, 2, 3


# ============================================================================ hashes
def _canonical(obj) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":")).encode()


def attrs_digest(attrs: dict) -> str:
    """SHA-256 (hex) of a store's attributes, ``attrs_sha256`` itself left out."""
    body = {k: v for k, v in attrs.items() if k != "attrs_sha256"}
    return hashlib.sha256(b"offsetik.map-attrs/1\0" + _canonical(body)).hexdigest()


def inputs_digest(attrs: dict) -> bytes:
    """SHA-256 of the attributes that decide the map's values (:data:`DEFINING`)."""
    return hashlib.sha256(b"offsetik.map-inputs/1\0"
                          + _canonical({k: attrs.get(k) for k in DEFINING})).digest()


def chunk_sum(inputs: bytes, c: int, block: np.ndarray) -> np.ndarray:
    """The checksum (32,) uint8 of chunk ``c`` holding ``block`` (its statistics)."""
    block = np.ascontiguousarray(block, dtype="<f4")
    h = hashlib.sha256(inputs)
    h.update(np.array([c, *block.shape], dtype="<i8").tobytes())
    h.update(block.tobytes())
    return np.frombuffer(h.digest(), dtype=np.uint8)


def sealed(attrs: dict) -> dict:
    """``attrs`` (as JSON stores them) with their own hash ``attrs_sha256``."""
    out = json.loads(json.dumps(attrs))
    out["attrs_sha256"] = attrs_digest(out)
    return out


# ============================================================================ messages
def _hint(attrs: dict, path: Path, overwrite: bool = False) -> str:
    """What to run: the command recorded in the store (``command``: the map's definition,
    without ``--out``), or the generic one."""
    import shlex

    cmd = attrs.get("command") if isinstance(attrs, dict) else None
    flag = "--overwrite" if overwrite else "--resume"
    if isinstance(cmd, str) and cmd:
        return f"{cmd} --out {shlex.quote(str(path))} {flag}"
    kw = "overwrite=True" if overwrite else "resume=True"
    return (f"offsetik reach ROBOT ... --out {path} {flag} (the command that made the map), "
            f"or capability_map(..., out={str(path)!r}, {kw})")


def _chunk_text(c: int, chunk: int, nvox: int, last: int | None = None) -> str:
    """``chunk c (voxels a..b)``, or ``chunks c..last (voxels a..b)``."""
    last = c if last is None else last
    a, b = c * chunk, min(nvox, (last + 1) * chunk) - 1
    return f"chunk {c} (voxels {a}..{b})" if last == c else f"chunks {c}..{last} (voxels {a}..{b})"


def _runs(bad: dict) -> list:
    """(first, last, why) of the runs of consecutive chunks failing for the same reason."""
    out = []
    for c, why in sorted(bad.items()):
        if out and out[-1][1] == c - 1 and out[-1][2] == why:
            out[-1][1] = c
        else:
            out.append([c, c, why])
    return out


def _list_bad(bad: dict, chunk: int, nvox: int) -> str:
    runs = _runs(bad)
    text = "; ".join(f"{_chunk_text(a, chunk, nvox, b)}: {why}" for a, b, why in runs[:LISTED])
    if len(runs) > LISTED:
        text += f"; and {sum(b - a + 1 for a, b, _ in runs[LISTED:])} more chunk(s)"
    return text


def _short(exc: BaseException, n: int = 120) -> str:
    text = " ".join(f"{type(exc).__name__}: {exc}".split())
    return text if len(text) <= n else text[: n - 3] + "..."


# ============================================================================ layout
def _expected(nvox: int, chunk: int, ncol: int, K: int) -> dict:
    nchunks = -(-nvox // chunk)
    block = min(nchunks, DONE_BLOCK)
    return {
        "stats": ((nvox, ncol), np.dtype("float32"), (chunk, ncol)),
        "done": ((nchunks,), np.dtype("uint8"), (block,)),
        "checksums": ((nchunks, SUM_BYTES), np.dtype("uint8"), (block, SUM_BYTES)),
        "orientations": ((K, 3, 3), np.dtype("float64"), (K, 3, 3)),
    }


def create(zarr, path: Path, attrs: dict, nvox: int, R: np.ndarray, chunk: int, ncol: int):
    """A new store at ``path`` (replacing any), nothing computed yet."""
    root = zarr.open_group(str(path), mode="w")
    make = getattr(root, "create_array", None) or root.create_dataset
    for name, (shape, dtype, chunks) in _expected(nvox, chunk, ncol, R.shape[0]).items():
        make(name, shape=shape, chunks=chunks, dtype=dtype.str, fill_value=0)
    root["orientations"][...] = R
    root.attrs.update(sealed(attrs))
    return root


def write_chunk(root, c: int, a: int, block: np.ndarray, inputs: bytes) -> None:
    """Write chunk ``c`` (its first voxel ``a``): statistics, then checksum, then done flag."""
    root["stats"][a:a + block.shape[0]] = block
    root["checksums"][c:c + 1] = chunk_sum(inputs, c, block)[None]
    root["done"][c:c + 1] = np.ones(1, np.uint8)


def _arrays(root, path: Path, attrs: dict, nvox: int, chunk: int, ncol: int, K: int) -> dict:
    """The store's arrays, each with the shape, type and chunking the map needs."""
    out = {}
    for name, (shape, dtype, chunks) in _expected(nvox, chunk, ncol, K).items():
        try:
            arr = root[name]
            got = (tuple(arr.shape), np.dtype(arr.dtype), tuple(arr.chunks))
        except Exception as exc:  # noqa: BLE001 - any reader failure is a damaged store
            raise MapStoreError(
                f"{path}: the array {name!r} cannot be opened ({_short(exc)}): the store's layout "
                f"is damaged; recompute the map: {_hint(attrs, path, overwrite=True)}",
                path=path, command=_hint(attrs, path, overwrite=True)) from None
        if got != (shape, dtype, chunks):
            raise MapStoreError(
                f"{path}: the array {name!r} has shape {got[0]}, dtype {got[1]}, chunks {got[2]}; "
                f"the map needs {shape}, {dtype}, {chunks} (its metadata was edited): recompute "
                f"the map: {_hint(attrs, path, overwrite=True)}",
                path=path, command=_hint(attrs, path, overwrite=True))
        out[name] = arr
    return out


def _read_blocks(arr, n: int, width: tuple) -> tuple[np.ndarray, np.ndarray]:
    """(values, readable) of a per-chunk array, read Zarr chunk by Zarr chunk."""
    values = np.zeros((n, *width), dtype=np.uint8)
    readable = np.ones(n, dtype=bool)
    for s in range(0, n, DONE_BLOCK):
        e = min(n, s + DONE_BLOCK)
        try:
            values[s:e] = np.asarray(arr[s:e], dtype=np.uint8)
        except Exception:  # noqa: BLE001 - a damaged chunk file: these chunks are unknown
            readable[s:e] = False
    return values, readable


def _survey(arrays: dict, nvox: int, chunk: int, ncol: int, inputs: bytes):
    """Each chunk's state (pending, good, unflagged, bad), the reasons of the bad ones, the
    statistics of the verified ones (zero elsewhere) and the stored checksums."""
    n = -(-nvox // chunk)
    done, done_ok = _read_blocks(arrays["done"], n, ())
    sums, sums_ok = _read_blocks(arrays["checksums"], n, (SUM_BYTES,))
    stats = np.zeros((nvox, ncol), dtype=np.float32)
    state = np.full(n, _PENDING, dtype=np.int8)
    why: dict = {}
    S = arrays["stats"]
    for c in range(n):
        a, b = c * chunk, min(nvox, (c + 1) * chunk)
        if not done_ok[c] or not sums_ok[c]:
            state[c] = _BAD
            what = "done flags" if not done_ok[c] else "checksums"
            why[c] = f"its block of {what} is unreadable (a damaged chunk file)"
            continue
        flag, s = int(done[c]), sums[c]
        if flag not in (0, 1):
            state[c], why[c] = _BAD, f"its done flag is {flag}, not 0 or 1 (edited)"
            continue
        if flag == 0 and not s.any():
            continue  # not computed yet
        if not s.any():
            state[c] = _BAD
            why[c] = "marked done but without a checksum (the checksums were deleted or edited)"
            continue
        try:
            block = np.asarray(S[a:b])
        except Exception as exc:  # noqa: BLE001 - a truncated or edited chunk file
            state[c], why[c] = _BAD, f"its statistics cannot be read ({_short(exc, 80)})"
            continue
        if not np.array_equal(chunk_sum(inputs, c, block), s):
            state[c] = _BAD
            why[c] = ("its statistics do not match their checksum (deleted, truncated or edited)"
                      if flag else "its checksum does not match its statistics")
            continue
        state[c] = _GOOD if flag else _UNFLAGGED
        stats[a:b] = block
    return state, why, stats, sums


def _orientations_ok(arr, attrs: dict):
    """(rotations or None, whether their hash is the recorded one)."""
    try:
        R = np.ascontiguousarray(np.asarray(arr[...], dtype=np.float64))
    except Exception:  # noqa: BLE001 - a damaged chunk file
        return None, False
    return R, hashlib.sha256(R.tobytes()).hexdigest() == attrs.get("orientations_sha256")


def _open(zarr, path: Path, mode: str):
    try:
        root = zarr.open_group(str(path), mode=mode)
        attrs = dict(root.attrs)
    except Exception as exc:  # noqa: BLE001 - a damaged or foreign store
        if any((path / n).exists() for n in ("zarr.json", ".zgroup", ".zattrs", "stats", "done")):
            raise MapStoreError(
                f"{path}: the store's group metadata cannot be read ({_short(exc)}): its "
                "attributes are lost; recompute the map with --overwrite (overwrite=True)",
                path=path, command=_hint({}, path, overwrite=True)) from None
        raise InvalidInputError(f"{path} is not a Zarr store: {exc}") from exc
    return root, attrs


# ============================================================================ reading
def read(zarr, path: Path):
    """Open and verify a finished or partial store.

    Returns
    -------
    attrs : dict
    R : ndarray (K, 3, 3)
    stats : ndarray (V, S) float32
        The verified chunks' statistics, 0 for chunks not computed.
    done : ndarray (number of chunks,) bool
        The chunks verified.

    Raises
    ------
    InvalidInputError
        ``path`` is not a Zarr store, or not a capability map.
    MapStoreError
        Anything fails its check (see the module's description).
    """
    root, attrs = _open(zarr, path, "r")
    sealed_ok = attrs.get("attrs_sha256") == attrs_digest(attrs)
    fmt = attrs.get("format")
    if "attrs_sha256" in attrs and not sealed_ok or fmt == FORMAT and not sealed_ok:
        raise MapStoreError(
            f"{path}: the store's attributes were edited (they do not match attrs_sha256): its "
            f"grid, orientations or options cannot be trusted; recompute what fails: "
            f"{_hint(attrs, path)}", path=path, command=_hint(attrs, path))
    if fmt in OLD_FORMATS:
        raise MapStoreError(
            f"{path} was written by an older offsetik (format {fmt!r}) without checksums, so it "
            f"cannot be verified: recompute it with --overwrite (overwrite=True)",
            path=path, command=_hint(attrs, path, overwrite=True))
    if fmt != FORMAT:
        raise InvalidInputError(f"{path} is not an offsetik capability map (format {fmt!r}, "
                                f"expected {FORMAT!r})")
    nvox, chunk, ncol = int(attrs["voxels"]), int(attrs["chunk"]), len(attrs["columns"])
    K = int(attrs["orientation_set"]["n"])
    arrays = _arrays(root, path, attrs, nvox, chunk, ncol, K)
    R, ok = _orientations_ok(arrays["orientations"], attrs)
    if not ok:
        raise MapStoreError(
            f"{path}: the orientations array was edited or damaged (it does not match "
            f"orientations_sha256): recompute what fails: {_hint(attrs, path)}",
            path=path, command=_hint(attrs, path))
    state, why, stats, _ = _survey(arrays, nvox, chunk, ncol, inputs_digest(attrs))
    if (state == _UNFLAGGED).sum() > 1:  # one is a run stopped between its last two writes
        for c in np.flatnonzero(state == _UNFLAGGED):
            why[int(c)] = "written and verified but not marked done (the done flags were edited)"
            state[c] = _BAD
    bad = {c: w for c, w in why.items() if state[c] == _BAD}
    if bad:
        raise MapStoreError(
            f"{path} is corrupt: {_list_bad(bad, chunk, nvox)}; recompute them: "
            f"{_hint(attrs, path)}", path=path, chunks=sorted(bad), command=_hint(attrs, path))
    stats[np.repeat(state != _GOOD, chunk)[:nvox]] = 0.0
    return attrs, R, stats, state == _GOOD


# ============================================================================ resuming
def reopen(zarr, path: Path, attrs: dict, nvox: int, R: np.ndarray, chunk: int, ncol: int,
           same_map) -> tuple:
    """Open a store to resume the map ``attrs``, verify it and repair what fails.

    Returns
    -------
    root : zarr.Group
    done : ndarray (number of chunks,) bool
        The chunks verified (the others are to compute).
    repairs : list of str
        What failed and what was done about it, one line each.

    Raises
    ------
    MapMismatchError
        The store holds another map (``same_map(old, new)`` lists the attributes).
    MapStoreError
        The store's layout is damaged (see :func:`read`).
    """
    root, old = _open(zarr, path, "r+")
    new = sealed(attrs)
    repairs = []
    ours = old.get("format") == FORMAT or "attrs_sha256" in old
    if not ours or old.get("attrs_sha256") == attrs_digest(old):
        diff = same_map(old, new)
        if diff:
            raise MapMismatchError(f"{path} holds a different map (differs in {', '.join(diff)}); "
                                   "resume with the same robot, grid, orientations, scene and "
                                   "options, or write to a new store", differs=diff)
    else:
        repairs.append("the store's attributes were edited (they did not match attrs_sha256): "
                       "rewritten; every chunk is checked against this call's inputs")
    arrays = _arrays(root, path, new, nvox, chunk, ncol, R.shape[0])
    _, ok = _orientations_ok(arrays["orientations"], new)
    if not ok:
        arrays["orientations"][...] = R
        repairs.append("the orientations array was edited or damaged: rewritten")
    if repairs and repairs[0].startswith("the store's attributes"):
        keep = {k: old[k] for k in ("command",) if k in old and k not in new}
        root.attrs.put(sealed({**attrs, **keep}))
    state, why, _, sums = _survey(arrays, nvox, chunk, ncol, inputs_digest(new))
    n = state.size
    flags = {int(c): "written and verified but not marked done: flag restored"
             for c in np.flatnonzero(state == _UNFLAGGED)}
    redo = {int(c): f"{why[int(c)]}: recomputed" for c in np.flatnonzero(state == _BAD)}
    for a, b, text in _runs(flags) + _runs(redo):
        repairs.append(f"{_chunk_text(a, chunk, nvox, b)}: {text}")
    keep = (state == _GOOD) | (state == _UNFLAGGED)
    if (state == _UNFLAGGED).any() or (state == _BAD).any():
        sums = np.where(keep[:, None], sums, 0).astype(np.uint8)
        # whole arrays: a damaged block is replaced, never read back
        arrays["checksums"][0:n] = sums
        arrays["done"][0:n] = keep.astype(np.uint8)
    return root, keep, repairs
