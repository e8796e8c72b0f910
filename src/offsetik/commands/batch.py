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
Written incrementally: each solved chunk goes to ``OUT.parts/`` with its checksums
(:mod:`offsetik.parts`); at the end the fields are streamed into ``OUT`` (an uncompressed
``.npz``, readable by ``np.load``), or, when ``OUT`` does not end in ``.npz``, into a
directory ``OUT/`` holding one ``FIELD.npy`` per field.  ``OUT`` is written atomically:
under a temporary name in its folder, then renamed, so a previous ``OUT`` stays complete
until the new one is, and a run that stops never leaves a broken ``OUT``; a Ctrl-C that
lands after the rename no longer stops the run (its output is complete): it finishes.  A run
stopped by an error in the input (the message names the pose), Ctrl-C or a kill keeps its
solved chunks, and the same command with ``--resume`` continues from there: it refuses
parts of a run with other options, verifies every chunk kept (its data against its
checksums, its input poses against the file) and recomputes, with a line on stderr, each
one that fails (deleted, truncated or edited, or its poses changed).  Fields:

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

import json
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError, PoseFileError
from ..files import check_output
from ..paths import quaternion_to_matrix
from ..trajectory import ProgressBar
from ..parts import PartsWriter
from . import (add_progress_arguments, add_robot_argument, add_scene_argument, add_solver_arguments,
               check_solver_arguments, load_robot, load_scene)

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
    add_solver_arguments(parser)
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


# ------------------------------------------------------------------------- solving
def _reader(path, layout: str, loaded):
    """reader(a, b): poses a:b as float (k, 4, 4), from the .npy (mapped per read) or the
    poses already loaded from a text / JSON file."""
    if loaded is not None:
        return lambda a, b: np.array(loaded[a:b], dtype=float)
    return lambda a, b: read_chunk(path, a, b, layout)


def _plan(writer, n: int, size: int) -> list:
    """(a, b, kept) for every chunk of ``0..n``: the verified chunks kept by ``writer``
    where they tile the file from the start, new chunks of ``size`` poses between them."""
    plan, p = [], 0
    starts = sorted(writer.chunks)
    for a in starts:  # a kept chunk that overlaps another one (another --chunk) is redone
        stop = int(writer.chunks[a]["stop"])
        if a < p or stop > n:
            writer.discard(a, "it overlaps another chunk")
            continue
        while p < a:
            b = min(a, p + size)
            plan.append((p, b, False))
            p = b
        plan.append((a, stop, True))
        p = stop
    while p < n:
        b = min(n, p + size)
        plan.append((p, b, False))
        p = b
    return plan


def _solve_chunks(arm, path, n, read, args, writer, bar, scene=None):
    from .. import batch as B
    from ..parts import input_digest

    kind = "all" if args.all else "ik"
    for a in sorted(writer.chunks):  # a resumed run: the kept chunks' poses are unchanged
        stop = int(writer.chunks[a]["stop"])
        if stop <= n and writer.chunks[a]["input_sha256"] != input_digest(read(a, stop)):
            writer.discard(a, "its poses changed in the input since it was solved")
    plan = _plan(writer, n, args.chunk)
    for line in writer.repairs:
        print(f"offsetik batch: --resume: {line}", file=sys.stderr)
    if bar is not None and writer.done:
        bar(writer.done, n)
    done = writer.done
    for a, b, kept in plan:
        if kept:
            continue
        raw = read(a, b)
        try:
            T, _ = B.validate_poses(raw, offset=a)
        except InvalidInputError as exc:
            kept_text = (f"; the {writer.done} poses before are solved and kept in "
                         f"{writer.parts}: fix the file and run the same command with --resume"
                         ) if writer.done else ""
            raise PoseFileError(f"{path}: {exc}{kept_text}") from exc
        if kind == "ik":  # T is checked: the batch's own check names nothing new
            res = arm.ik_batch(T, tol=args.tol, max_iter=args.max_iter, seed=args.seed,
                               workers=args.workers, scene=scene, margin=args.margin)
            stats = {"solved": int(res.success.sum()), "per_pose": int(res.per_pose.sum()),
                     "reasons": res.summary()["reasons"]}
            arrays = {f: getattr(res, f) for f in IK_FIELDS}
        else:
            res = arm.ik_all_batch(T, tol=args.tol, max_iter=args.max_iter, seed=args.seed,
                                   workers=args.workers, scene=scene, margin=args.margin)
            stats = {"solved": int((res.counts > 0).sum()), "solutions": int(res.total)}
            arrays = {f: getattr(res, f) for f in ALL_FIELDS if f != "offsets"}
        writer.write(a, b, arrays, input_digest(raw), stats)
        done += b - a
        if bar is not None:
            bar(done, n)
    total = {"solved": 0, "failed": 0, "per_pose": 0, "solutions": 0, "reasons": {}}
    for man in writer.chunks.values():
        st = man["stats"]
        for k in ("solved", "per_pose", "solutions"):
            total[k] += int(st.get(k, 0))
        for k, v in st.get("reasons", {}).items():
            total["reasons"][k] = total["reasons"].get(k, 0) + int(v)
    total["failed"] = n - total["solved"]
    return total


def _check_args(args) -> None:
    from ..config import MAX_WORKERS

    if not 1 <= args.chunk <= 10_000_000:
        raise InvalidInputError(f"--chunk must be in [1, 10000000], got {args.chunk}")
    if not 1 <= args.workers <= MAX_WORKERS:
        raise InvalidInputError(f"--workers must be in [1, {MAX_WORKERS}], got {args.workers}")
    check_solver_arguments(args)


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
    writer = PartsWriter(out, fields, signature, resume=args.resume)
    bar = ProgressBar(f"batch {arm.name}", interval=0.2) if want_progress(args, n) else None
    t0 = time.perf_counter()
    try:
        try:
            stats = _solve_chunks(arm, args.poses, n, _reader(args.poses, layout, loaded), args,
                                  writer, bar, scene)
            writer.add("reasons", np.array([r.value for r in B.REASONS]))
            writer.add("reason_names", np.array([r.name for r in B.REASONS]))
            writer.add("branches", np.array(B.BRANCHES))
            writer.add("joint_names", np.array(arm.joint_names))
            writer.add("robot", np.array(arm.name))
            writer.add("tol", np.array(args.tol))
            out = writer.close()
        except BaseException as exc:
            if not (writer.renamed and isinstance(exc, KeyboardInterrupt)):
                if writer.abort() and isinstance(exc, KeyboardInterrupt):
                    print(f"offsetik batch: {writer.done} of {n} poses solved and kept in "
                          f"{writer.parts}; run the same command with --resume to continue",
                          file=sys.stderr)
                raise
            # a Ctrl-C after OUT was renamed: the output is complete, the run finishes
            writer.remove()
        return _report(args, arm, n, layout, stats, time.perf_counter() - t0, out, scene,
                       writer.repairs)
    finally:
        writer.release_interrupt()


def _report(args, arm, n, layout, stats, elapsed, out, scene, repairs) -> int:
    """Print the summary (or ``--json``)."""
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
        "repairs": list(repairs),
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
