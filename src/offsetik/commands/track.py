"""``offsetik track ROBOT``: solve a Cartesian path point by point.

The path is either built here (``--path rectangle|line|circle``, starting at the pose of
``--q-start``) or read from a pose file (``--poses FILE``, see
:func:`offsetik.paths.load_poses`).  Prints a summary table (or ``--json``), optionally saves
the :class:`~offsetik.trajectory.TrajectoryResult` to ``--out result.npz`` for
``offsetik view``.  Exit code 0 when every point was solved, 1 when some failed.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np

from ..errors import InvalidInputError
from . import add_progress_arguments, add_robot_argument, add_scene_argument, load_robot, load_scene

#: default points: per side for a rectangle, in total for a line or circle
_DEFAULT_POINTS = {"rectangle": 20, "line": 100, "circle": 100}


def register(parser) -> None:
    """Add the arguments of ``offsetik track``."""
    add_robot_argument(parser)
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument("--path", choices=("rectangle", "line", "circle"),
                     help="build a path starting at the pose of --q-start")
    src.add_argument("--poses", metavar="FILE",
                     help="pose file: .csv/.txt (header x y z qw qx qy qz, metres), .npy or .json")
    parser.add_argument("--q-start", nargs=6, type=float, metavar="Q", default=None,
                        help="start configuration (radians, or degrees with --deg); for --path "
                             "it defines the start pose (default: the middle of every joint's range)")
    parser.add_argument("--deg", action="store_true", help="--q-start is in degrees")
    geo = parser.add_argument_group("path parameters (metres, base frame)")
    geo.add_argument("--points", type=int, default=None,
                     help="rectangle: points per side (default 20); line/circle: points (default 100)")
    geo.add_argument("--size", nargs="+", type=float, metavar="M", default=[0.2],
                     help="rectangle: WIDTH [HEIGHT] (default 0.2, square)")
    geo.add_argument("--plane", default="xy",
                     help="rectangle: two signed axes, first side along the first (default xy)")
    geo.add_argument("--frame", choices=("base", "tool"), default="base",
                     help="rectangle: whose axes --plane names (default base)")
    geo.add_argument("--ccw", action="store_true",
                     help="rectangle/circle: counter-clockwise about the plane's normal "
                          "(default: rectangle clockwise, circle counter-clockwise unless --cw)")
    geo.add_argument("--cw", action="store_true", help="circle: clockwise about --normal")
    geo.add_argument("--delta", nargs=3, type=float, metavar=("DX", "DY", "DZ"),
                     default=[0.2, 0.0, 0.0], help="line: end minus start (default 0.2 0 0)")
    geo.add_argument("--radius", type=float, default=0.1, help="circle: radius (default 0.1)")
    geo.add_argument("--normal", nargs=3, type=float, metavar=("NX", "NY", "NZ"),
                     default=[0.0, 0.0, 1.0], help="circle: plane normal (default 0 0 1)")
    sol = parser.add_argument_group("solver")
    sol.add_argument("--tol", type=float, default=1e-10,
                     help="tolerance, metres + radians (default 1e-10)")
    sol.add_argument("--max-step", type=float, default=None,
                     help="largest joint change between consecutive points, radians (default 0.5)")
    sol.add_argument("--max-iter", type=int, default=None, help="Newton iterations per solve")
    add_scene_argument(sol)
    out = parser.add_argument_group("output")
    out.add_argument("--out", metavar="FILE.npz", default=None,
                     help="save the result (.npz, read by `offsetik view`)")
    out.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_progress_arguments(out)


def _q_start(arm, args):
    if args.q_start is None:
        return None
    q = np.array(args.q_start, dtype=float)
    if args.deg:
        q = np.radians(q)
    return arm.check_q(q, "--q-start")


def _build_path(arm, args, q_start):
    from .. import paths

    if q_start is None:
        q_start = 0.5 * (np.asarray(arm.lower) + np.asarray(arm.upper))
    T0 = arm.fk(q_start)
    kind = args.path
    n = args.points if args.points is not None else _DEFAULT_POINTS[kind]
    from ..config import MAX_POINTS

    if not 2 <= n <= MAX_POINTS:
        raise InvalidInputError(f"--points must be in [2, {MAX_POINTS}], got {n}")
    if kind == "rectangle":
        if len(args.size) not in (1, 2):
            raise InvalidInputError(f"--size takes WIDTH [HEIGHT] in metres, got {len(args.size)} values")
        w = args.size[0]
        h = args.size[1] if len(args.size) == 2 else w
        poses = paths.rectangle(T0, w, h, n, plane=args.plane, frame=args.frame,
                                clockwise=not args.ccw)
        desc = (f"rectangle {w:g} x {h:g} m in plane {args.plane} ({args.frame} frame), "
                f"{'counter-clockwise' if args.ccw else 'clockwise'}, {n} points per side")
    elif kind == "line":
        T1 = T0.copy()
        T1[:3, 3] += np.asarray(args.delta, dtype=float)
        poses = paths.line(T0, T1, n, orientation="hold")
        desc = f"line by ({', '.join(f'{x:g}' for x in args.delta)}) m, orientation held, {n} points"
    else:
        if args.cw and args.ccw:
            raise InvalidInputError("give at most one of --cw and --ccw")
        normal = paths._vector(args.normal, "--normal", unit=True)
        e1, _ = paths._circle_basis(normal, None)
        radius = paths._positive(args.radius, "--radius")
        centre = T0.copy()
        centre[:3, 3] -= radius * e1  # the circle passes through the start pose (angle 0)
        poses = paths.circle(centre, radius, normal, n, clockwise=args.cw, closed=True)
        desc = (f"circle r = {radius:g} m about normal ({', '.join(f'{x:g}' for x in normal)}) "
                f"through the start pose, {'clockwise' if args.cw else 'counter-clockwise'}, "
                f"{n} points + closing point")
    return poses, desc, q_start


def _fmt_time(t: float) -> str:
    if t < 1e-3:
        return f"{t * 1e6:.1f} µs"
    if t < 1.0:
        return f"{t * 1e3:.2f} ms"
    return f"{t:.3f} s"


def run(args) -> int:
    """Solve the path and print the summary; 0 when every point was solved, else 1."""
    from ..paths import load_poses
    from ..trajectory import PROGRESS_MIN_POINTS, ProgressBar

    if args.out:  # refuse an unwritable --out before solving
        from ..files import check_output

        check_output(args.out if args.out.endswith(".npz") else args.out + ".npz")
    arm = load_robot(args)
    q_start = _q_start(arm, args)
    if args.poses is not None:
        poses = load_poses(args.poses)
        desc = f"{len(poses)} poses from {args.poses}"
        q_ref = q_start
    else:
        poses, desc, q_ref = _build_path(arm, args, q_start)

    if args.progress is None:
        show = len(poses) >= PROGRESS_MIN_POINTS and sys.stderr.isatty()
    else:
        show = args.progress
    progress = ProgressBar(label=f"track {arm.name}") if show else None
    options = {}
    if args.max_iter is not None:
        options["max_iter"] = args.max_iter
    if args.scene is not None:
        options.update(scene=load_scene(args), margin=args.margin)
    result = arm.track(poses, q_ref, tol=args.tol, max_step=args.max_step, progress=progress,
                       **options)
    saved = str(result.save(args.out)) if args.out else None

    summary = result.summary()
    if args.json:
        doc = {
            "path": desc,
            "summary": summary,
            "failed": [
                {"index": int(i), "reason": result.reasons[i]} for i in result.failed[:50]
            ],
            "out": saved,
        }
        print(json.dumps(doc, indent=2, default=float))
        return 0 if result.all_solved else 1

    s = summary
    nan = float("nan")

    def e(x):
        return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3g}"

    rows = [
        ("robot", f"{arm.name}"),
        ("path", desc),
        ("points solved", f"{s['solved']} / {s['points']}  ({s['failed']} failed, {s['restarts']} restarts)"),
        ("position error", f"max {e(s['max_position_error'])} m   mean {e(s['mean_position_error'])} m"),
        ("orientation error", f"max {e(s['max_orientation_error'])} rad   mean {e(s['mean_orientation_error'])} rad"),
        ("iterations", f"max {s['max_iterations']}   mean {e(s.get('mean_iterations', nan))}"),
        ("max joint step", f"{s['max_joint_step']:.4f} rad  (threshold {s['max_step']:g} rad)"),
        ("time", f"{_fmt_time(s['total_time'])} total, {_fmt_time(s['mean_time_per_point'])} per point"),
        ("tolerance", f"{s['tol']:g} m + rad"),
    ]
    if result.start and result.start != "q_start":
        rows.insert(2, ("start", result.start))
    if saved:
        rows.append(("saved", saved))
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"{k:<{width}}  {v}")
    failed = result.failed
    if len(failed):
        print()
        print(f"failed points ({len(failed)}; first {min(len(failed), 10)} shown):")
        for i in failed[:10]:
            print(f"  {int(i):>6}  {result.reasons[i]}")
    return 0 if result.all_solved else 1
