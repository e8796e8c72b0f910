"""``offsetik reach ROBOT``: sample the workspace and count the IK solutions at each point.

Positions are taken on a regular grid (``--grid N``: N per axis, N³ points) or uniformly at
random (``--random N``) in a box around the arm: the bounding box of the tip positions of
random in-limit configurations, grown by ``--box-margin`` (a fraction of its size).  Every
position gets one orientation: ``--orientation down`` (the tool's z axis pointing along the
base's −z, the same rotation everywhere) or ``any`` (a uniformly random rotation per
point).  The in-limit solutions of each pose are counted with
:func:`offsetik.batch.ik_all_batch`, and a histogram (how many points have 0, 1, 2, ...
solutions) is printed.  With ``--scene FILE`` (a scene file, see :mod:`offsetik.collision`)
only the solutions that collide neither with the arm itself nor with the scene's obstacles
count, ``--margin M`` metres counting as a collision (as in every command;
``--collision-margin`` is another name for it, ``--box-margin`` is the box's growth).

``--out reach.npz`` saves ``points`` (M, 3) metres and ``counts`` (M,) int32 — a point
cloud to colour by count — together with ``rotations`` (M, 3, 3), ``box`` (2, 3),
``orientation``, ``robot`` and ``histogram`` (index = number of solutions).

Capability map (``--voxel M``): voxels of M metres over the box (or ``--box``), each with
``--orientations K`` tool orientations (uniform over SO(3), or within a cone with ``--cone``),
computed by :func:`offsetik.reach.capability_map` on Dask — a local cluster of ``--workers``
processes (default: one per core) or the scheduler at ``--scheduler tcp://HOST:PORT`` — into
the Zarr store ``--out map.zarr``; ``--resume`` completes an interrupted map, ``--slice
FILE.png`` plots a slice of the reachability index (matplotlib); ``--scene`` makes it a map
of collision-free solutions (the store records the scene's hash: ``--resume`` refuses another
scene).  Needs the ``scale`` extra.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from ..errors import InvalidInputError
from ..paths import quaternion_to_matrix
from ..reach import workspace_box
from . import (add_progress_arguments, add_robot_argument, add_scene_argument, add_solver_arguments,
               check_solver_arguments, load_robot, load_scene, solver_defaults)

#: The "tool pointing down" rotation: tool z along base −z (a half turn about x).
DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def register(parser) -> None:
    """Add the arguments of ``offsetik reach``."""
    add_robot_argument(parser)
    how = parser.add_mutually_exclusive_group()
    how.add_argument("--grid", type=int, metavar="N", default=None,
                     help="N positions per axis on a regular grid (N³ points; default 10)")
    how.add_argument("--random", type=int, metavar="N", default=None,
                     help="N positions drawn uniformly in the box")
    how.add_argument("--voxel", type=float, metavar="M", default=None,
                     help="capability map: voxels of M metres, written to --out MAP.zarr (Dask, Zarr)")
    parser.add_argument("--orientation", choices=("down", "any"), default=None,
                        help="tool pointing down (default) or a random rotation per point")
    parser.add_argument("--box-margin", type=float, default=0.05,
                        help="grow the box by this fraction of its size on each side (default 0.05)")
    parser.add_argument("--rng", type=int, default=0, help="random seed (default 0)")
    add_solver_arguments(parser, seed=False)
    parser.add_argument("--workers", type=int, default=None,
                        help="threads (default 1); with --voxel: local Dask worker processes "
                             "(default: one per core)")
    parser.add_argument("--out", metavar="FILE.npz|MAP.zarr", default=None,
                        help="save points, counts and rotations (.npz); with --voxel: the map's Zarr store")
    cap = parser.add_argument_group("capability map (with --voxel)")
    cap.add_argument("--orientations", type=int, metavar="K", default=None,
                     help="tool orientations per voxel (super-Fibonacci over SO(3); default 50)")
    cap.add_argument("--cone", nargs=4, type=float, metavar=("AX", "AY", "AZ", "DEG"), default=None,
                     help="orientations with the tool z axis within DEG degrees of (AX, AY, AZ)")
    cap.add_argument("--box", nargs=6, type=float, metavar=("X0", "Y0", "Z0", "X1", "Y1", "Z1"),
                     default=None, help="the region, metres (default: the arm's workspace box)")
    cap.add_argument("--manipulability", action="store_true",
                     help="also store the best |det J| per voxel")
    cap.add_argument("--chunk", type=int, metavar="N", default=None,
                     help="voxels per Dask task (default: about 40000 poses per task)")
    cap.add_argument("--scheduler", metavar="ADDR", default=None,
                     help="run on the Dask scheduler at ADDR (tcp://HOST:PORT), or 'serial' "
                          "(this process); default: a local cluster")
    cap.add_argument("--resume", action="store_true",
                     help="complete the map already in --out (only missing chunks are computed)")
    cap.add_argument("--overwrite", action="store_true", help="replace an existing --out store")
    cap.add_argument("--slice", metavar="FILE.png", default=None,
                     help="plot the reachability index on the horizontal slice through --slice-z")
    cap.add_argument("--slice-z", type=float, metavar="Z", default=None,
                     help="height of the slice, metres (default: the arm's base height, 0)")
    add_scene_argument(parser, aliases=("--collision-margin",))
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_progress_arguments(parser)


def _refuse_unused(args) -> None:
    """Options of the other mode (grid/random sampling or --voxel maps) do nothing: refuse
    them; fill in the defaults of those left out; check the map's optional dependencies before
    a minute of computing."""
    from . import refuse_unused

    voxel = args.voxel is not None
    refuse_unused(args, {"--orientation": args.orientation is not None and voxel},
                  "to --grid/--random sampling (a map has --orientations K per voxel)")
    refuse_unused(args, {f"--{name.replace('_', '-')}": bool(getattr(args, name)) and not voxel
                         for name in ("orientations", "cone", "box", "manipulability", "chunk",
                                      "scheduler", "resume", "overwrite", "slice")},
                  "to a capability map (--voxel M)")
    refuse_unused(args, {"--slice-z": args.slice_z is not None and not args.slice},
                  "with --slice FILE.png (the height of the plotted slice)")
    args.orientation = "down" if args.orientation is None else args.orientation
    args.orientations = 50 if args.orientations is None else args.orientations
    if voxel:
        import importlib.util

        from ..errors import MissingDependencyError

        missing = [m for m in ("dask", "distributed", "zarr") if importlib.util.find_spec(m) is None]
        if missing:
            raise MissingDependencyError(
                f"a capability map (--voxel) needs {', '.join(missing)}, not installed: "
                "pip install 'offsetik[scale]' (dask.distributed and zarr)")
        if args.slice and importlib.util.find_spec("matplotlib") is None:
            raise MissingDependencyError(
                "--slice plots with matplotlib, not installed: pip install 'offsetik[plots]' "
                "(or leave out --slice; `offsetik view ROBOT --map STORE` shows the map)")


def sample_points(box: np.ndarray, grid: int | None = None, random: int | None = None,
                  rng=0) -> np.ndarray:
    """Positions (M, 3) in ``box``: an N×N×N grid (x varying slowest) or N random points."""
    from ..config import MAX_POINTS

    if grid is not None:
        if not 1 <= grid <= round(MAX_POINTS ** (1 / 3)):
            raise InvalidInputError(f"--grid must be in [1, {round(MAX_POINTS ** (1 / 3))}] "
                                    f"(N³ points, at most {MAX_POINTS}), got {grid}")
        axes = [np.linspace(box[0, k], box[1, k], grid) if grid > 1
                else np.array([0.5 * (box[0, k] + box[1, k])]) for k in range(3)]
        X, Y, Z = np.meshgrid(*axes, indexing="ij")
        return np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    if random is None or not 1 <= random <= MAX_POINTS:
        raise InvalidInputError(f"--random must be in [1, {MAX_POINTS}], got {random}")
    g = np.random.default_rng(rng)
    return g.uniform(box[0], box[1], size=(int(random), 3))


def random_rotations(n: int, rng=0) -> np.ndarray:
    """n uniformly distributed rotations (normalised Gaussian quaternions)."""
    g = np.random.default_rng(rng)
    q = g.standard_normal((n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    return quaternion_to_matrix(q)


def reach_poses(arm, grid=None, random=None, orientation="down", margin=0.05, rng=0):
    """The sampled poses (M, 4, 4), their positions (M, 3) and the box (2, 3)."""
    if orientation not in ("down", "any"):
        raise InvalidInputError(f"orientation must be 'down' or 'any', got {orientation!r}")
    if not (0 <= margin <= 10):
        raise InvalidInputError(f"--box-margin must be in [0, 10] (a fraction of the box), got {margin}")
    if grid is None and random is None:
        grid = 10
    box = workspace_box(arm, margin=margin, rng=rng)
    pts = sample_points(box, grid, random, rng=rng + 1)
    m = pts.shape[0]
    T = np.zeros((m, 4, 4))
    T[:, :3, :3] = DOWN if orientation == "down" else random_rotations(m, rng=rng + 2)
    T[:, :3, 3] = pts
    T[:, 3, 3] = 1.0
    return T, pts, box


def run(args) -> int:
    """Sample, count, print the histogram, optionally save."""
    from ..trajectory import ProgressBar
    from ..files import check_output, save_npz
    from .batch import want_progress

    check_solver_arguments(args)
    if args.workers is not None and args.workers < 1:
        raise InvalidInputError(f"--workers must be >= 1, got {args.workers}")
    _refuse_unused(args)
    if args.voxel is not None:
        return run_map(args)
    if args.workers is None:
        args.workers = 1
    if args.out:
        args.out = str(check_output(args.out if args.out.endswith(".npz") else args.out + ".npz"))
    scene = load_scene(args)
    arm = load_robot(args)
    T, pts, box = reach_poses(arm, args.grid, args.random, args.orientation, args.box_margin, args.rng)
    m = T.shape[0]
    bar = ProgressBar(f"reach {arm.name}", interval=0.2) if want_progress(args, m) else None
    res = arm.ik_all_batch(T, tol=args.tol, max_iter=args.max_iter,
                           workers=args.workers if args.workers > 1 else None,
                           progress=bar, scene=scene, margin=args.margin)
    counts = res.counts.astype(np.int32)
    hist = np.bincount(counts, minlength=1)
    reachable = int((counts > 0).sum())
    if args.out:
        save_npz(args.out, points=pts, counts=counts, rotations=T[:, :3, :3], box=box,
                 orientation=np.array(args.orientation), robot=np.array(arm.name),
                 histogram=hist, scene=np.array(args.scene or ""),
                 scene_sha256=np.array("" if scene is None else scene.sha256()),
                 collision_margin=np.array(args.margin))
    summary = {
        "robot": arm.name,
        "points": m,
        "sampling": f"grid {args.grid or 10}^3" if args.random is None else f"random {args.random}",
        "orientation": args.orientation,
        "box_min": box[0].tolist(),
        "box_max": box[1].tolist(),
        "reachable": reachable,
        "histogram": {int(k): int(v) for k, v in enumerate(hist) if v},
        "max_solutions": int(counts.max()) if m else 0,
        "scene": args.scene,
        "collision_margin": args.margin,
        "out": args.out,
    }
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    lo, hi = box
    print(f"robot        {arm.name}")
    print(f"sampling     {summary['sampling']} points in the box "
          f"[{lo[0]:.3f}, {hi[0]:.3f}] x [{lo[1]:.3f}, {hi[1]:.3f}] x [{lo[2]:.3f}, {hi[2]:.3f}] m")
    print(f"orientation  {'tool pointing down (z along -z of the base)' if args.orientation == 'down' else 'random per point'}")
    if scene is not None:
        print(_scene_line(args, scene))
    print(f"reachable    {reachable} / {m}  ({100.0 * reachable / max(m, 1):.1f} %)")
    print()
    print("solutions   points")
    width = 40
    top = max(int(hist.max()), 1)
    for k, v in enumerate(hist):
        if v == 0:
            continue
        bar_txt = "#" * max(1, round(width * v / top))
        print(f"{k:>9}   {v:>6}  {100.0 * v / max(m, 1):5.1f} %  {bar_txt}")
    if args.out:
        print()
        print(f"saved        {args.out}  (points (M, 3), counts (M,))")
    sys.stdout.flush()
    return 0


def _scene_line(args, scene) -> str:
    margin = f", {args.margin:g} m margin" if args.margin else ""
    return f"scene        {args.scene} ({len(scene)} obstacles): collision-free solutions only{margin}"


def _quiet_dask() -> None:
    """Dask's loggers say INFO about the cluster's life; show it only with -v (the root
    logger's level, set by the command line)."""
    import logging

    import distributed  # noqa: F401  (sets up its loggers)

    level = max(logging.getLogger().getEffectiveLevel(), logging.INFO)
    for name in list(logging.Logger.manager.loggerDict):
        if name == "distributed" or name.startswith("distributed."):
            logging.getLogger(name).setLevel(level)


def _map_command(args) -> str:
    """The command line that defines this map, without ``--out`` (recorded in the store; its
    errors add ``--out STORE --resume``)."""
    import shlex

    cmd = ["offsetik", "reach", args.robot]
    for flag in ("tip", "base"):
        if getattr(args, flag):
            cmd += [f"--{flag}", getattr(args, flag)]
    for name, value in args.lock or ():
        cmd += ["--lock", f"{name}={value!r}"]
    for folder in getattr(args, "package_dirs", None) or ():
        cmd += ["--package-dir", folder]
    cmd += ["--voxel", repr(args.voxel), "--orientations", str(args.orientations)]
    if args.cone is not None:
        cmd += ["--cone", *map(repr, args.cone)]
    if args.box is not None:
        cmd += ["--box", *map(repr, args.box)]
    else:
        cmd += ["--box-margin", repr(args.box_margin), "--rng", str(args.rng)]
    if args.chunk is not None:
        cmd += ["--chunk", str(args.chunk)]
    if args.manipulability:
        cmd.append("--manipulability")
    defaults = solver_defaults()
    if args.tol != defaults["tol"]:
        cmd += ["--tol", repr(args.tol)]
    if args.max_iter != defaults["max_iter"]:
        cmd += ["--max-iter", str(args.max_iter)]
    if args.scene is not None:
        cmd += ["--scene", args.scene, "--margin", repr(args.margin)]
    return shlex.join(cmd)


def run_map(args) -> int:
    """``--voxel``: compute (or resume) a capability map into a Zarr store, print a summary."""
    import math
    import time

    from .. import reach
    from ..trajectory import ProgressBar

    if not args.out:
        raise InvalidInputError("--voxel needs --out MAP.zarr, the store the map is written to")
    if args.scheduler is not None and args.workers is not None:
        raise InvalidInputError("--workers sizes the local cluster; it cannot be used with --scheduler")
    scene = load_scene(args)
    arm = load_robot(args)
    region = None if args.box is None else np.reshape(args.box, (2, 3))
    if region is None:
        region = reach.workspace_box(arm, margin=args.box_margin, rng=args.rng)
    cone = None
    if args.cone is not None:
        cone = (args.cone[:3], math.radians(args.cone[3]))
    _quiet_dask()
    bar = None
    if args.progress or (args.progress is None and sys.stderr.isatty()):
        bar = ProgressBar(f"map {arm.name} (chunks)", interval=0.2)
    t0 = time.perf_counter()
    try:
        m = reach.capability_map(arm, region, args.voxel, args.orientations, out=args.out, cone=cone,
                                 manipulability=args.manipulability, client=args.scheduler,
                                 workers=args.workers, chunk=args.chunk, resume=args.resume,
                                 overwrite=args.overwrite, scene=scene,
                                 margin=args.margin, tol=args.tol,
                                 max_iter=args.max_iter, progress=bar,
                                 command=_map_command(args))
    except KeyboardInterrupt:
        print(f"\ninterrupted: the chunks written so far are kept in {args.out}; "
              "run the same command with --resume to finish the map", file=sys.stderr)
        return 130
    elapsed = time.perf_counter() - t0
    for line in m.repairs:  # what --resume found failing its checks in the store
        print(f"offsetik reach: {args.out}: {line}", file=sys.stderr)
    index = m.column("index")
    K = m.orientations.shape[0]
    solved = len(m.computed_chunks) * m.chunk * K
    summary = {
        "robot": arm.name, "voxels": m.grid.size, "grid": list(m.grid.shape), "voxel": m.grid.voxel,
        "orientations": K, "chunks": int(m.done.size), "computed_chunks": len(m.computed_chunks),
        "complete": m.complete, "reachable_voxels": int((index > 0).sum()),
        "mean_index_reachable": float(index[index > 0].mean()) if (index > 0).any() else 0.0,
        "max_index": float(index.max()), "seconds": elapsed,
        "solves_per_second": solved / elapsed if elapsed > 0 else 0.0,
        "scene": args.scene, "scene_sha256": m.attrs.get("scene_sha256"),
        "collision_margin": args.margin, "out": args.out, "repairs": list(m.repairs),
    }
    if args.slice:
        z = 0.0 if args.slice_z is None else args.slice_z
        try:
            summary["slice"] = str(reach.plot_slice(m, args.slice, z=z))
        except Exception:  # the map is saved whatever happens to the picture
            print(f"offsetik reach: the map is saved in {args.out}; only its slice failed:",
                  file=sys.stderr)
            raise
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"robot        {arm.name}")
    print(f"grid         {m.grid.shape[0]} x {m.grid.shape[1]} x {m.grid.shape[2]} voxels of "
          f"{m.grid.voxel:g} m, {K} orientations each ({m.grid.size * K} poses)")
    if scene is not None:
        print(_scene_line(args, scene))
    print(f"computed     {len(m.computed_chunks)} of {m.done.size} chunks in {elapsed:.1f} s"
          + ("" if m.complete else "  (incomplete: run again with --resume)"))
    print(f"reachable    {summary['reachable_voxels']} / {m.grid.size} voxels; "
          f"mean index {summary['mean_index_reachable']:.3f} where reachable, max {summary['max_index']:.3f}")
    print(f"saved        {args.out}")
    if args.slice:
        print(f"slice        {summary['slice']}")
    sys.stdout.flush()
    return 0
