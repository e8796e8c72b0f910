"""``offsetik track ROBOT``: solve a Cartesian path point by point.

The path is either built here (``--path rectangle|line|circle``, starting at the pose of
``--q-start``) or read from a pose file (``--poses FILE``, see
:func:`offsetik.paths.load_poses`).  Prints a summary table (or ``--json``), optionally saves
the :class:`~offsetik.trajectory.TrajectoryResult` to ``--out result.npz`` for
``offsetik view``.  Exit code 0 when every point was solved, 1 when some failed.

Without ``--q-start`` the start is the best-conditioned configuration (largest smallest
singular value of the Jacobian, linear rows divided by the arm's reach, times the distance
from the joint limits up to 0.5 rad) of a small deterministic candidate set whose path
solves every point: for ``--path``, the middle of the joint ranges and
:data:`START_CANDIDATES` configurations drawn within the limits; for ``--poses``, the
solutions of the first pose (``arm.ik_all``).  It is printed.

``--timed`` times the solved path (:meth:`~offsetik.trajectory.TrajectoryResult.timed`, the
``timing`` extra): ``--out`` then writes the timed trajectory (``.csv``, ``.json`` in the ROS
JointTrajectory layout, or ``.npz``), ``--plot FILE.png`` draws q, qd, qdd against time.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np

from ..errors import InvalidInputError
from . import (add_progress_arguments, add_robot_argument, add_scene_argument, add_solver_arguments,
               check_solver_arguments, load_robot, load_scene)

#: default points: per side for a rectangle, in total for a line or circle
_DEFAULT_POINTS = {"rectangle": 20, "line": 100, "circle": 100}
#: --path without --q-start: configurations drawn within the limits (fixed seed) besides the
#: middle of the ranges, and how many of the best-conditioned are tracked before giving up
START_CANDIDATES = 32
START_TRIES = 12
#: the distance from a joint limit (rad) beyond which it no longer lowers a start's score
START_MARGIN = 0.5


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
    geo.add_argument("--size", nargs="+", type=float, metavar="M", default=None,
                     help="rectangle: WIDTH [HEIGHT] (default 0.2, square)")
    geo.add_argument("--plane", default=None,
                     help="rectangle: two signed axes, first side along the first (default xy)")
    geo.add_argument("--frame", choices=("base", "tool"), default=None,
                     help="rectangle: whose axes --plane names (default base)")
    geo.add_argument("--ccw", action="store_true",
                     help="rectangle/circle: counter-clockwise about the plane's normal "
                          "(default: rectangle clockwise, circle counter-clockwise unless --cw)")
    geo.add_argument("--cw", action="store_true", help="circle: clockwise about --normal")
    geo.add_argument("--delta", nargs=3, type=float, metavar=("DX", "DY", "DZ"),
                     default=None, help="line: end minus start (default 0.2 0 0)")
    geo.add_argument("--radius", type=float, default=None, help="circle: radius (default 0.1)")
    geo.add_argument("--normal", nargs=3, type=float, metavar=("NX", "NY", "NZ"),
                     default=None, help="circle: plane normal (default 0 0 1)")
    sol = parser.add_argument_group("solver")
    add_solver_arguments(sol)
    sol.add_argument("--max-step", type=float, default=None,
                     help="largest joint change between consecutive points, radians (default 0.5)")
    add_scene_argument(sol)
    tim = parser.add_argument_group("timed trajectory (--timed; the timing extra)")
    tim.add_argument("--timed", action="store_true",
                     help="time the path within the joint limits (toppra); --out then writes it")
    tim.add_argument("--dt", type=float, default=None, help="control period, s (default 0.008)")
    tim.add_argument("--vel-scale", type=float, default=None,
                     help="factor on the URDF's velocity limits (default 1)")
    tim.add_argument("--acc", nargs="+", type=float, default=None, metavar="A",
                     help="acceleration limit, rad/s^2: one for all joints or 6 "
                          "(default: the velocity limit reached in 0.5 s)")
    tim.add_argument("--jerk", nargs="+", type=float, default=None, metavar="J",
                     help="jerk limit, rad/s^3: one or 6 (default none)")
    tim.add_argument("--tool-speed", type=float, default=None, help="tool speed limit, m/s")
    tim.add_argument("--tool-angular-speed", type=float, default=None,
                     help="tool angular speed limit, rad/s")
    tim.add_argument("--joint-limits", metavar="YAML", default=None,
                     help="MoveIt-style joint_limits.yaml (max_velocity, max_acceleration, max_jerk)")
    tim.add_argument("--plot", metavar="FILE.png", default=None,
                     help="plot q, qd, qdd against time with the limits (the plots extra)")
    out = parser.add_argument_group("output")
    out.add_argument("--out", metavar="FILE", default=None,
                     help="save the result (.npz, read by `offsetik view --trajectory`); with "
                          "--timed the timed trajectory (.csv, .json or .npz; `offsetik view --traj`)")
    out.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_progress_arguments(out)


#: track's path options: option -> (dest, default, the --path kinds it applies to)
_PATH_OPTIONS = {
    "--points": ("points", None, ("rectangle", "line", "circle")),
    "--size": ("size", [0.2], ("rectangle",)),
    "--plane": ("plane", "xy", ("rectangle",)),
    "--frame": ("frame", "base", ("rectangle",)),
    "--ccw": ("ccw", False, ("rectangle", "circle")),
    "--cw": ("cw", False, ("circle",)),
    "--delta": ("delta", [0.2, 0.0, 0.0], ("line",)),
    "--radius": ("radius", 0.1, ("circle",)),
    "--normal": ("normal", [0.0, 0.0, 1.0], ("circle",)),
}
#: options of --timed: option -> (dest, default)
_TIMING_OPTIONS = {"--dt": ("dt", None), "--vel-scale": ("vel_scale", 1.0), "--acc": ("acc", None),
                   "--jerk": ("jerk", None), "--tool-speed": ("tool_speed", None),
                   "--tool-angular-speed": ("tool_angular_speed", None),
                   "--joint-limits": ("joint_limits", None)}


def _refuse_unused(args) -> None:
    """Refuse the path options the chosen path does not use and the timing options without
    --timed (they would do nothing); fill in the defaults of the others."""
    from . import refuse_unused

    kind = args.path
    refuse_unused(args, {"--deg": args.deg and args.q_start is None}, "to --q-start Q1 .. Q6")
    for flag, (dest, default, kinds) in _PATH_OPTIONS.items():
        value = getattr(args, dest)
        if value not in (None, False) and kind not in kinds:
            where = (f"to --path {' or '.join(kinds)}" if kind is not None else
                     f"to a path built here (--path {' or '.join(kinds)}), not to --poses")
            refuse_unused(args, {flag: True}, where)
        if value is None:
            setattr(args, dest, default)
    if not args.timed:
        refuse_unused(args, {flag: getattr(args, dest) is not None
                             for flag, (dest, _) in _TIMING_OPTIONS.items()},
                      "with --timed (timing the solved path)")
    for flag, (dest, default) in _TIMING_OPTIONS.items():
        if getattr(args, dest) is None:
            setattr(args, dest, default)


def _q_start(arm, args):
    if args.q_start is None:
        return None
    q = np.array(args.q_start, dtype=float)
    if np.isfinite(q).all():
        from . import check_radians

        check_radians(q, "--q-start", args.deg, arm)
    if args.deg:
        q = np.radians(q)
    return arm.check_q(q, "--q-start")


def _score(arm, q, reach: float) -> float:
    """σ_min of the Jacobian (linear rows / reach), times the distance from the limits up to
    START_MARGIN (as a fraction of it)."""
    J = arm.jacobian(q)
    sigma = float(np.linalg.svd(np.vstack([J[:3] / reach, J[3:]]), compute_uv=False)[-1])
    margin = float(np.min(np.minimum(q - arm.lower, arm.upper - q)))
    return sigma * min(1.0, max(margin, 0.0) / START_MARGIN)


def _default_start(arm, args):
    """The start without --q-start: (q, description), q None when no candidate solves the
    whole path (the library's default start is used)."""
    if args.poses is not None:
        from ..paths import load_poses

        poses = load_poses(args.poses)
        cands = [s.q for s in arm.ik_all(poses[0])]
        what = "solutions of the first pose"
        build = lambda q: poses  # noqa: E731
    else:
        mid = 0.5 * (np.asarray(arm.lower) + np.asarray(arm.upper))
        drawn = arm.random_q(START_CANDIDATES, rng=np.random.default_rng(0))
        wrapped = (drawn + np.pi) % (2 * np.pi) - np.pi  # the same poses, nearer the middle
        inside = (wrapped >= arm.lower) & (wrapped <= arm.upper)
        cands = [mid, *np.where(inside, wrapped, drawn)]
        what = "candidate configurations (the middle of the ranges and random ones)"
        build = lambda q: _build_path(arm, args, q)[0]  # noqa: E731
    if not cands:
        return None, ""
    reach = max(float(np.linalg.norm(arm.fk(q)[:3, 3])) for q in cands) or 1.0
    scored = sorted(((_score(arm, q, reach), i) for i, q in enumerate(cands)), reverse=True)
    for score, i in scored[:START_TRIES]:
        q = cands[i]
        if arm.track(build(q), q).all_solved:
            deg = ", ".join(f"{x:.1f}" for x in np.degrees(q))
            return q, (f"({deg})° = q_start {' '.join(f'{x:.6g}' for x in q)}: the best-conditioned "
                       f"(score {score:.3f}) of {len(cands)} {what} that solves the whole path")
    return None, ""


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
        radius, normal = args.radius, np.asarray(args.normal, dtype=float)
        # the circle passes through the start pose (angle 0)
        poses = paths.circle(T0, radius, normal, n, clockwise=args.cw, closed=True, anchor="start")
        normal = normal / np.linalg.norm(normal)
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

    check_solver_arguments(args)
    if args.out:  # refuse an unwritable --out before solving
        from ..files import check_output

        if args.timed:
            if not args.out.lower().endswith((".csv", ".json", ".npz")):
                raise InvalidInputError(f"--out {args.out}: a timed trajectory is written as "
                                        ".csv, .json or .npz")
            check_output(args.out)
        else:
            check_output(args.out if args.out.endswith(".npz") else args.out + ".npz")
    if args.plot and not args.timed:
        raise InvalidInputError("--plot draws the timed trajectory: add --timed")
    _refuse_unused(args)
    arm = load_robot(args)
    q_start = _q_start(arm, args)
    chosen = ""
    if q_start is None and args.scene is None:
        q_start, chosen = _default_start(arm, args)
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
    options = {"tol": args.tol, "max_iter": args.max_iter, "seed": args.seed}
    if args.scene is not None:
        options.update(scene=load_scene(args), margin=args.margin)
    result = arm.track(poses, q_ref, max_step=args.max_step, progress=progress, **options)
    timed, timing_error = None, None
    if args.timed:
        from ..errors import TimingError

        try:
            timed = result.timed(arm, dt=args.dt, velocity_scale=args.vel_scale,
                                 acceleration=_limit(args.acc, "--acc"),
                                 jerk=_limit(args.jerk, "--jerk"), tool_speed=args.tool_speed,
                                 tool_angular_speed=args.tool_angular_speed,
                                 joint_limits=args.joint_limits)
        except TimingError as exc:
            timing_error = exc
    if timed is not None:
        saved = str(timed.save(args.out)) if args.out else None
        if args.plot:
            timed.plot(args.plot)
    else:
        saved = str(result.save(args.out)) if args.out and not args.timed else None
    ok = result.all_solved and timing_error is None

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
        if chosen:
            doc["start"] = chosen
        if args.timed:
            doc["timed"] = timed.summary() if timed is not None else {"error": str(timing_error)}
        print(json.dumps(doc, indent=2, default=float))
        return 0 if ok else 1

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
    elif chosen:
        rows.insert(2, ("start", chosen))
    if timed is not None:
        sm = timed.summary()
        rows.append(("timed", f"{sm['duration']:.3f} s (time-optimal {sm['optimal_duration']:.3f} s), "
                              f"{sm['samples']} samples at dt {1e3 * sm['dt']:g} ms; peak |qd|/v_max "
                              f"{sm['peak_velocity_ratio']:.3f}, |qdd|/a_max {sm['peak_acceleration_ratio']:.3f}"))
        if args.plot:
            rows.append(("plot", str(args.plot)))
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
    if timing_error is not None:
        print(f"offsetik track: error: not timed: {timing_error}", file=sys.stderr)
    return 0 if ok else 1


def _limit(values, name):
    """One value for all joints or six, from --acc/--jerk."""
    if values is None:
        return None
    if len(values) not in (1, 6):
        raise InvalidInputError(f"{name} takes one value for all joints or 6, got {len(values)}")
    return values[0] if len(values) == 1 else values
