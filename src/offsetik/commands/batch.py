"""``offsetik batch ROBOT poses.npy --out solutions.npz``: solve a file of poses in chunks.

Input
-----
A ``.npy`` file holding either (N, 4, 4) homogeneous poses or (N, 7) rows
``x y z qw qx qy qz`` (metres, quaternion scalar first; normalised here).  It is opened
with ``np.load(mmap_mode="r")`` and read ``--chunk`` poses at a time (re-mapped per chunk,
so the resident memory stays flat whatever the file size).  A ``.csv``/``.txt``/``.tsv``
or ``.json`` pose file is read as ``offsetik track --poses`` reads it
(:func:`offsetik.paths.load_poses`, in memory).

Output
------
Written incrementally: every field goes to a raw file under ``OUT.parts/`` chunk by chunk;
at the end the fields are streamed into ``OUT`` (an uncompressed ``.npz``, readable by
``np.load``), or, when ``OUT`` does not end in ``.npz``, into a directory ``OUT/`` holding
one ``FIELD.npy`` per field.  ``OUT`` is written atomically: under a temporary name in
its folder, then renamed, so a previous ``OUT`` stays complete until the new one is, and a
run that stops never leaves a broken ``OUT``.  After every chunk, ``OUT.parts/state.json``
records the poses done: a run stopped by an error in the input (the message names the
pose), Ctrl-C or a kill keeps them, and the same command with ``--resume`` continues from
there (it checks that the input and the options are the same).  Fields:

default (``ik``, one row per pose)
    ``q`` (N, 6) radians, ``success`` (N,) bool, ``iterations`` (N,) int32,
    ``position_error`` (N,) m, ``orientation_error`` (N,) rad, ``reason`` (N,) int8 (index
    into ``reasons``), ``branch`` (N,) int16 (index into ``branches``), ``singular`` (N,),
    ``per_pose`` (N,) bool (solved by the per-pose solver).
``--all`` (``ik_all``, every solution)
    ``solutions`` (M, 6), ``counts`` (N,) int32, ``offsets`` (N + 1,) int64 (the solutions
    of pose i are rows ``offsets[i]:offsets[i+1]``), ``iterations``, ``position_error``,
    ``orientation_error``, ``branch``, ``reason``, ``singular`` (M,).
always
    ``reasons`` and ``branches`` (the code tables, strings), ``joint_names``, ``robot``,
    ``tol``.

``--scene FILE`` (with ``--margin M``) solves collision-aware, as ``arm.ik_batch(...,
scene=)`` and ``arm.ik_all_batch(..., scene=)`` do: the default mode replaces each colliding
answer by the nearest collision-free solution (reason COLLISION when there is none), ``--all``
keeps only the collision-free solutions.  The scene's content hash and the margin are part
of what ``--resume`` checks.

Prints a summary (or ``--json``); exit code 0 once the file is processed (failed poses are
marked in ``success`` / have ``counts == 0``), 1 on an error.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import sys
import time
import zipfile
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError, OutputFileError, PoseFileError
from ..files import atomic_dir, atomic_file, check_output
from ..paths import quaternion_to_matrix
from ..trajectory import ProgressBar
from . import add_progress_arguments, add_robot_argument, add_scene_argument, load_robot, load_scene

#: Fields of the default (ik) output: name -> (dtype, trailing shape).
IK_FIELDS = {
    "q": ("<f8", (6,)),
    "success": ("|b1", ()),
    "iterations": ("<i4", ()),
    "position_error": ("<f8", ()),
    "orientation_error": ("<f8", ()),
    "reason": ("|i1", ()),
    "branch": ("<i2", ()),
    "singular": ("|b1", ()),
    "per_pose": ("|b1", ()),
}
#: Fields of the --all output.
ALL_FIELDS = {
    "solutions": ("<f8", (6,)),
    "counts": ("<i4", ()),
    "offsets": ("<i8", ()),
    "iterations": ("<i4", ()),
    "position_error": ("<f8", ()),
    "orientation_error": ("<f8", ()),
    "branch": ("<i2", ()),
    "reason": ("|i1", ()),
    "singular": ("|b1", ()),
}
DEFAULT_CHUNK = 100_000
_LAYOUT_TEXT = {"matrix": "(N, 4, 4)", "xyzq": "(N, 7) x y z qw qx qy qz", "file": "pose file"}


def register(parser) -> None:
    """Add the arguments of ``offsetik batch``."""
    add_robot_argument(parser)
    parser.add_argument("poses", metavar="POSES",
                        help=".npy of (N, 4, 4) poses or (N, 7) rows x y z qw qx qy qz (metres), "
                             "or a .csv/.txt/.tsv/.json pose file as `track --poses` reads")
    parser.add_argument("--out", required=True, metavar="OUT",
                        help="output: OUT.npz, or a directory of .npy files if OUT has no .npz suffix")
    parser.add_argument("--all", action="store_true",
                        help="every in-limit solution of each pose (ik_all) instead of one (ik)")
    parser.add_argument("--workers", type=int, default=1,
                        help="threads sharing the robot (the kernel releases the GIL; default 1)")
    parser.add_argument("--chunk", type=int, default=DEFAULT_CHUNK,
                        help=f"poses read and solved at a time (default {DEFAULT_CHUNK})")
    parser.add_argument("--tol", type=float, default=1e-10,
                        help="tolerance on |dP| + |dAng|, metres + radians (default 1e-10)")
    parser.add_argument("--max-iter", type=int, default=30, help="Newton iterations per start (default 30)")
    parser.add_argument("--seed", choices=("exact", "paper"), default="exact",
                        help="analytic seed (default exact)")
    parser.add_argument("--resume", action="store_true",
                        help="continue a run that stopped (error, Ctrl-C, kill) from the poses "
                             "it kept in OUT.parts/")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_scene_argument(parser)
    add_progress_arguments(parser)


# ------------------------------------------------------------------------- progress
def want_progress(args, n: int) -> bool:
    if args.progress is None:
        return n >= 1000 and sys.stderr.isatty()
    return bool(args.progress)


# ------------------------------------------------------------------------- input
def open_poses(path) -> tuple[int, str]:
    """Check a pose file; returns (N, layout) with layout "matrix" or "xyzq"."""
    p = Path(path)
    if not p.exists():
        raise PoseFileError(f"pose file not found: {p}")
    if p.suffix.lower() != ".npy":
        raise PoseFileError(f"{p}: offsetik batch reads .npy files ((N, 4, 4) or (N, 7))")
    try:
        arr = np.load(p, mmap_mode="r", allow_pickle=False)
    except Exception as exc:
        raise PoseFileError(f"{p}: not a readable .npy file: {exc}") from exc
    try:
        if not np.issubdtype(arr.dtype, np.number) or np.issubdtype(arr.dtype, np.complexfloating):
            raise PoseFileError(f"{p}: expected a real numeric array, got dtype {arr.dtype}")
        if arr.ndim == 3 and arr.shape[1:] == (4, 4):
            return int(arr.shape[0]), "matrix"
        if arr.ndim == 2 and arr.shape[1] == 7:
            return int(arr.shape[0]), "xyzq"
        raise PoseFileError(f"{p}: expected shape (N, 4, 4) or (N, 7) (x y z qw qx qy qz), got {arr.shape}")
    finally:
        del arr


def read_chunk(path, a: int, b: int, layout: str) -> np.ndarray:
    """Poses a:b of the file as a float64 (k, 4, 4) array.  The file is mapped for this
    read only, so its pages do not accumulate in the process."""
    arr = np.load(path, mmap_mode="r", allow_pickle=False)
    try:
        block = np.array(arr[a:b], dtype=float)
    finally:
        del arr
    if layout == "matrix":
        return block
    return xyzq_to_matrix(block, offset=a, name=str(path))


def xyzq_to_matrix(rows: np.ndarray, offset: int = 0, name: str = "poses") -> np.ndarray:
    """(k, 7) rows x y z qw qx qy qz → (k, 4, 4); quaternions are normalised."""
    if not np.isfinite(rows).all():
        i = int(np.argmin(np.isfinite(rows).all(axis=1)))
        raise PoseFileError(f"{name}: row {offset + i} contains NaN or inf")
    q = rows[:, 3:]
    n = np.sqrt((q * q).sum(axis=1))
    if (n < 1e-12).any():
        i = int(np.argmax(n < 1e-12))
        raise PoseFileError(f"{name}: row {offset + i} has a zero quaternion")
    T = np.zeros((rows.shape[0], 4, 4))
    T[:, :3, :3] = quaternion_to_matrix(q)
    T[:, :3, 3] = rows[:, :3]
    T[:, 3, 3] = 1.0
    return T


# ------------------------------------------------------------------------- output
class StreamWriter:
    """Fields appended chunk by chunk to raw files under ``OUT.parts/``, packed into an
    .npz (or a directory of .npy files) by :meth:`close`.  Memory use does not grow with
    the number of rows.

    Nothing is lost: after every chunk the raw files are flushed to disk and
    ``OUT.parts/state.json`` records how many poses are done (with a hash of their input
    rows), so a run that stops (an error in the input, Ctrl-C, a kill) keeps what it has
    solved and ``resume=True`` continues from there.  :meth:`close` writes ``OUT``
    atomically (:mod:`offsetik.files`): a previous ``OUT`` stays until the new one is
    complete.

    Parameters
    ----------
    out : path-like
    fields : dict
        name -> (dtype, trailing shape) of the streamed fields.
    signature : dict
        What the results depend on (input, mode, options): a resumed run must match it.
    resume : bool
        Continue the parts left by an earlier run (else they are discarded).
    """

    def __init__(self, out, fields: dict, signature: dict | None = None, resume: bool = False):
        self.out = Path(out)
        self.npz = self.out.suffix.lower() == ".npz"
        self.parts = self.out.with_name(self.out.name + ".parts")
        self.state_file = self.parts / "state.json"
        self.fields = dict(fields)
        self.signature = dict(signature or {})
        self.rows = {k: 0 for k in fields}
        self.done = 0
        self.digest = ""
        self.stats: dict = {}
        self.extra: dict = {}
        state = self._read_state() if resume else None
        if state is None:
            self._remove_parts()
            self.parts.mkdir(parents=True)
            mode = "wb"
        else:
            self.done = int(state["poses_done"])
            self.digest = str(state["input_sha256"])
            self.stats = dict(state.get("stats", {}))
            self.rows = {k: int(state["rows"][k]) for k in fields}
            for k, (dtype, tail) in fields.items():  # drop bytes written after the last commit
                with open(self.parts / f"{k}.raw", "r+b") as fh:
                    fh.truncate(self.rows[k] * np.dtype(dtype).itemsize * int(np.prod(tail, dtype=int)))
            mode = "ab"
        # kept open while the chunks come in, closed by close() / abort()
        self.files = {k: open(self.parts / f"{k}.raw", mode) for k in fields}  # noqa: SIM115

    def _read_state(self):
        if not self.state_file.is_file():
            return None
        try:
            state = json.loads(self.state_file.read_text(encoding="utf-8"))
            ok = state.get("signature") == self.signature and set(state["rows"]) == set(self.fields)
        except (OSError, ValueError, KeyError, TypeError):
            ok = False
        if not ok:
            raise OutputFileError(
                f"cannot --resume from {self.parts}: it was written by a run with another input "
                "or other options; run without --resume to start again")
        for k in self.fields:
            if not (self.parts / f"{k}.raw").is_file():
                raise OutputFileError(f"cannot --resume from {self.parts}: {k}.raw is missing; "
                                      "run without --resume to start again")
        return state

    def append(self, name: str, arr) -> None:
        dtype, tail = self.fields[name]
        a = np.ascontiguousarray(arr, dtype=np.dtype(dtype))
        if a.shape[1:] != tail:
            raise InvalidInputError(f"field {name}: rows of shape {tail} expected, got {a.shape[1:]}")
        self.files[name].write(a.tobytes())
        self.rows[name] += a.shape[0]

    def commit(self, done: int, digest: str, stats: dict | None = None) -> None:
        """Make the chunks appended so far durable: ``done`` poses, their input's hash and
        the running counts ``stats`` (given back as :attr:`stats` on resume)."""
        for f in self.files.values():
            f.flush()
            os.fsync(f.fileno())
        self.done, self.digest = int(done), digest
        self.stats = dict(stats or {})
        state = {"signature": self.signature, "poses_done": self.done, "input_sha256": digest,
                 "rows": self.rows, "stats": self.stats}
        with atomic_file(self.state_file, "w") as fh:
            json.dump(state, fh)

    def add(self, name: str, arr) -> None:
        """A small array written as it is at the end (tables, metadata)."""
        self.extra[name] = np.asarray(arr)

    def close(self) -> Path:
        for f in self.files.values():
            f.close()
        if self.npz:
            with atomic_file(self.out) as raw, \
                    zipfile.ZipFile(raw, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
                for name, (dtype, tail) in self.fields.items():
                    with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
                        self._write(fh, name, dtype, tail)
                for name, arr in self.extra.items():
                    with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
                        np.lib.format.write_array(fh, arr, allow_pickle=False)
        else:
            with atomic_dir(self.out) as tmp:
                for name, (dtype, tail) in self.fields.items():
                    with open(tmp / f"{name}.npy", "wb") as fh:
                        self._write(fh, name, dtype, tail)
                        fh.flush()
                        os.fsync(fh.fileno())
                for name, arr in self.extra.items():
                    with open(tmp / f"{name}.npy", "wb") as fh:
                        np.lib.format.write_array(fh, arr, allow_pickle=False)
                        fh.flush()
                        os.fsync(fh.fileno())
        self._remove_parts()
        return self.out

    def _remove_parts(self) -> None:
        """Remove ``OUT.parts/``, ``state.json`` first: a run killed during the removal
        leaves no state, so the next ``--resume`` starts again instead of finding a
        state whose raw files are half deleted."""
        self.state_file.unlink(missing_ok=True)
        shutil.rmtree(self.parts, ignore_errors=True)

    def abort(self) -> bool:
        """Close the raw files; keep the parts when some poses are done (for ``--resume``),
        else remove them.  Returns whether they were kept."""
        for f in self.files.values():
            f.close()
        if self.done > 0:
            return True
        self._remove_parts()
        return False

    def _write(self, fh, name, dtype, tail) -> None:
        header = {"descr": np.dtype(dtype).str, "fortran_order": False,
                  "shape": (self.rows[name],) + tuple(tail)}
        np.lib.format.write_array_header_2_0(fh, header)
        size = self.rows[name] * np.dtype(dtype).itemsize * int(np.prod(tail, dtype=int))
        with open(self.parts / f"{name}.raw", "rb") as src:
            left = size  # only what was committed
            while left > 0:
                buf = src.read(min(left, 1 << 22))
                if not buf:
                    raise OutputFileError(f"{self.parts / (name + '.raw')} is shorter than recorded")
                fh.write(buf)
                left -= len(buf)


# ------------------------------------------------------------------------- solving
def _reader(path, layout: str, loaded):
    """reader(a, b): poses a:b as float (k, 4, 4), from the .npy (mapped per read) or the
    poses already loaded from a text / JSON file."""
    if loaded is not None:
        return lambda a, b: np.array(loaded[a:b], dtype=float)
    return lambda a, b: read_chunk(path, a, b, layout)


def _solve_chunks(arm, path, n, read, args, writer, bar, scene=None):
    from .. import batch as B

    kind = "all" if args.all else "ik"
    stats = {"solved": 0, "failed": 0, "per_pose": 0, "solutions": 0, "reasons": {}}
    stats.update(writer.stats)
    start = writer.done
    digest = hashlib.sha256()
    for a in range(0, start, args.chunk):  # a resumed run: the poses done are unchanged
        digest.update(read(a, min(start, a + args.chunk)).tobytes())
    if start and digest.hexdigest() != writer.digest:
        raise OutputFileError(
            f"cannot --resume: poses 0..{start - 1} of {path} changed since {writer.parts} "
            "was written; run without --resume to start again")
    if kind == "all" and start == 0:
        writer.append("offsets", np.zeros(1, np.int64))

    def consume(res):
        if kind == "ik":
            for f in IK_FIELDS:
                writer.append(f, getattr(res, f))
            stats["solved"] += int(res.success.sum())
            stats["per_pose"] += int(res.per_pose.sum())
            for k, v in res.summary()["reasons"].items():
                stats["reasons"][k] = stats["reasons"].get(k, 0) + v
        else:
            for f in ALL_FIELDS:
                if f != "offsets":
                    writer.append(f, getattr(res, f))
            writer.append("offsets", res.offsets[1:] + stats["solutions"])
            stats["solved"] += int((res.counts > 0).sum())
            stats["solutions"] += res.total

    if bar is not None and start:
        bar(start, n)
    for a in range(start, n, args.chunk):
        b = min(n, a + args.chunk)
        T = read(a, b)
        try:
            T, repair = B.validate_poses(T, offset=a)
        except InvalidInputError as exc:
            kept = (f"; the {a} poses before are solved and kept in {writer.parts}: fix the "
                    "file and run the same command with --resume") if a else ""
            raise PoseFileError(f"{path}: {exc}{kept}") from exc
        digest.update(T.tobytes())
        if kind == "ik":
            res = B._solve_serial(arm, T, repair, None, args.tol, args.max_iter, args.seed,
                                  False, None, workers=args.workers)
            if scene is not None:
                from ..collision import filter_batch_ik

                res = filter_batch_ik(arm, res, T, None, scene, args.margin,
                                      {"tol": args.tol, "max_iter": args.max_iter, "seed": args.seed})
        else:
            res = B._all_serial(arm, T, None, args.tol, args.max_iter, args.seed, None,
                                workers=args.workers)
            if scene is not None:
                from ..collision import filter_batch_all

                res = filter_batch_all(arm, res, scene, args.margin)
        consume(res)
        writer.commit(b, digest.hexdigest(), stats)
        if bar is not None:
            bar(b, n)
    stats["failed"] = n - stats["solved"]
    return stats


def _check_args(args) -> None:
    from .. import solver
    from ..config import MAX_WORKERS

    if not 1 <= args.chunk <= 10_000_000:
        raise InvalidInputError(f"--chunk must be in [1, 10000000], got {args.chunk}")
    if not 1 <= args.workers <= MAX_WORKERS:
        raise InvalidInputError(f"--workers must be in [1, {MAX_WORKERS}], got {args.workers}")
    if not (args.tol > 0 and math.isfinite(args.tol)):
        raise InvalidInputError(f"--tol must be a positive number, got {args.tol}")
    try:
        solver.check_options(args.tol, args.max_iter, args.seed)
    except InvalidInputError as exc:
        raise InvalidInputError(f"--{exc}") from exc


def _remove_stale_temporaries(out: Path) -> None:
    """Temporaries of ``OUT`` left by a run killed while it packed (never a complete file:
    a complete one has been renamed onto ``OUT``)."""
    from ..files import TEMP_PREFIX

    folder = out.parent if str(out.parent) else Path(".")
    for p in folder.glob(TEMP_PREFIX + out.name + ".*"):
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)


def run(args) -> int:
    """Solve the file and write the output; prints a summary."""
    from .. import batch as B
    from ..paths import load_poses

    _check_args(args)
    out = Path(args.out)
    check_output(out, inputs=[args.poses], directory=out.suffix.lower() != ".npz")
    _remove_stale_temporaries(out)
    if Path(args.poses).suffix.lower() == ".npy":
        n, layout = open_poses(args.poses)
        loaded = None
    else:  # .csv / .txt / .tsv / .json, as `track --poses` reads them
        loaded = load_poses(args.poses)
        n, layout = len(loaded), "file"
    arm = load_robot(args)
    scene = load_scene(args)
    if scene is not None:
        from ..collision import check_margin

        args.margin = check_margin(args.margin)
    fields = ALL_FIELDS if args.all else IK_FIELDS
    src = Path(args.poses).resolve()
    signature = {"input": str(src), "poses": n, "layout": layout, "mode": "all" if args.all else "ik",
                 "tol": args.tol, "max_iter": args.max_iter, "seed": args.seed,
                 "robot": arm.name, "joints": list(arm.joint_names),
                 "scene_sha256": None if scene is None else scene.sha256(),
                 "margin": float(args.margin) if scene is not None else 0.0}
    writer = StreamWriter(out, fields, signature, resume=args.resume)
    bar = ProgressBar(f"batch {arm.name}", interval=0.2) if want_progress(args, n) else None
    t0 = time.perf_counter()
    try:
        stats = _solve_chunks(arm, args.poses, n, _reader(args.poses, layout, loaded), args, writer, bar,
                              scene)
        writer.add("reasons", np.array([r.value for r in B.REASONS]))
        writer.add("reason_names", np.array([r.name for r in B.REASONS]))
        writer.add("branches", np.array(B.BRANCHES))
        writer.add("joint_names", np.array(arm.joint_names))
        writer.add("robot", np.array(arm.name))
        writer.add("tol", np.array(args.tol))
        out = writer.close()
    except BaseException as exc:
        if writer.abort() and isinstance(exc, KeyboardInterrupt):
            print(f"offsetik batch: {writer.done} of {n} poses solved and kept in {writer.parts}; "
                  "run the same command with --resume to continue", file=sys.stderr)
        raise
    elapsed = time.perf_counter() - t0
    summary = {
        "robot": arm.name,
        "poses": n,
        "input": str(args.poses),
        "layout": layout,
        "mode": "ik_all" if args.all else "ik",
        "solved": stats["solved"],
        "failed": stats["failed"],
        "time_s": elapsed,
        "poses_per_s": n / elapsed if elapsed > 0 else float("inf"),
        "workers": args.workers,
        "scene": None if scene is None else str(args.scene),
        "out": str(out),
    }
    if args.all:
        summary["solutions"] = stats["solutions"]
    else:
        summary["per_pose"] = stats["per_pose"]
        summary["reasons"] = stats["reasons"]
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"robot      {arm.name}")
    print(f"input      {args.poses}  ({n} poses, {_LAYOUT_TEXT[layout]})")
    print(f"mode       {summary['mode']}")
    if scene is not None:
        print(f"scene      {args.scene}  ({len(scene)} obstacle(s), margin {args.margin:g} m)")
    print(f"solved     {stats['solved']} / {n}  ({stats['failed']} without solution)")
    if args.all:
        print(f"solutions  {stats['solutions']}")
    else:
        print(f"per pose   {stats['per_pose']} poses went through the per-pose solver")
        print("reasons    " + ", ".join(f"{k.lower()} {v}" for k, v in sorted(stats["reasons"].items())))
    print(f"time       {elapsed:.3f} s  ({summary['poses_per_s']:,.0f} poses/s, {args.workers} worker(s))")
    print(f"saved      {out}")
    return 0
