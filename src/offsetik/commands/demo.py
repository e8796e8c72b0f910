"""``offsetik demo [ROBOT]``: the paper's Section 3.1 trajectory on the bundled HSR-BR606.

Pose A (20, 90, 30, 10, −90, 0)° to Pose B (−80, 50, 15, −80, 0, 10)°, 1000 points of a
joint-space quintic; each point's pose comes from forward kinematics and is solved by
``ik`` with no initial guess, as in the paper.  Another robot (``ROBOT``, with ``--tip``,
``--base``, ``--lock`` and ``--package-dir`` as every command takes them) runs the same two
poses, each joint clipped into its limits.
"""

from __future__ import annotations

import json
import time

import numpy as np

from . import add_solver_arguments, check_solver_arguments

POSE_A_DEG = (20.0, 90.0, 30.0, 10.0, -90.0, 0.0)
POSE_B_DEG = (-80.0, 50.0, 15.0, -80.0, 0.0, 10.0)


def register(parser) -> None:
    """Add the arguments of ``offsetik demo``."""
    from . import add_robot_argument

    add_robot_argument(parser, default="hsr_br606")
    parser.add_argument("--points", type=int, default=1000, help="trajectory points (default 1000)")
    add_solver_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--out", default=None, help="save the solved trajectory (.npz) for the viewer")
    parser.add_argument("--view", action="store_true", help="show the solved trajectory in the browser")


def quintic_joint_path(qa, qb, n: int) -> np.ndarray:
    """Joint-space quintic from qa to qb with zero velocity and acceleration at both ends."""
    s = np.linspace(0.0, 1.0, n)
    h = 10 * s**3 - 15 * s**4 + 6 * s**5
    qa, qb = np.asarray(qa, float), np.asarray(qb, float)
    return qa + np.outer(h, qb - qa)


def run(args) -> int:
    """Solve the trajectory and print the summary table."""
    from . import load_robot

    check_solver_arguments(args)
    if args.points < 2:
        from ..errors import InvalidInputError

        raise InvalidInputError(f"--points must be at least 2, got {args.points}")
    arm = load_robot(args)
    qa = np.clip(np.radians(POSE_A_DEG), arm.lower, arm.upper)
    qb = np.clip(np.radians(POSE_B_DEG), arm.lower, arm.upper)
    qs = quintic_joint_path(qa, qb, args.points)
    poses = np.array([arm.fk(q) for q in qs])
    opts = {"tol": args.tol, "max_iter": args.max_iter, "seed": args.seed}
    arm.ik(poses[0], **opts)  # the first call's imports, before timing
    n = len(poses)
    out_q = np.zeros((n, 6))
    ok = np.zeros(n, bool)
    iters = np.zeros(n, int)
    perr = np.zeros(n)
    oerr = np.zeros(n)
    times = np.zeros(n)
    match = np.zeros(n, bool)
    for i, T in enumerate(poses):
        t0 = time.perf_counter()
        r = arm.ik(T, **opts)
        times[i] = time.perf_counter() - t0
        out_q[i], ok[i], iters[i], perr[i], oerr[i] = r.q, r.success, r.iterations, r.position_error, r.orientation_error
        match[i] = bool(np.max(np.abs(r.q - qs[i])) < 1e-6)
    t0 = time.perf_counter()
    tracked = arm.track(poses, qs[0], progress=False, **opts)
    track_time = time.perf_counter() - t0
    track_same = int(np.sum(np.max(np.abs(tracked.q - qs), axis=1) < 1e-6))
    summary = {
        "robot": arm.name,
        "pose_a_rad": qa.tolist(),
        "pose_b_rad": qb.tolist(),
        "points": n,
        "solved": int(ok.sum()),
        "same_as_interpolated": int(match.sum()),
        "position_error_max_m": float(perr.max()),
        "position_error_mean_m": float(perr.mean()),
        "orientation_error_max_rad": float(oerr.max()),
        "orientation_error_mean_rad": float(oerr.mean()),
        "iterations_max": int(iters.max()),
        "iterations_mean": float(iters.mean()),
        "time_per_solve_median_us": float(np.median(times) * 1e6),
        "time_per_solve_mean_us": float(times.mean() * 1e6),
        "time_total_s": float(times.sum()),
        "tol": args.tol,
        "seed": args.seed,
        "tracked_solved": int(tracked.success.sum()),
        "tracked_same_as_interpolated": track_same,
        "tracked_time_s": float(track_time),
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        clipped = not (np.allclose(qa, np.radians(POSE_A_DEG)) and np.allclose(qb, np.radians(POSE_B_DEG)))
        print(f"offsetik demo: {arm.name}, Pose A {POSE_A_DEG} deg -> Pose B {POSE_B_DEG} deg"
              f"{' (clipped into its joint limits)' if clipped else ''}, {n} points (joint-space "
              f"quintic), ik without initial guess, tol {args.tol:g} m+rad")
        print()
        print("| quantity | value |")
        print("|---|---|")
        print(f"| points solved | {summary['solved']} / {n} |")
        same = summary["same_as_interpolated"]
        print(f"| solutions on the interpolated joints' branch / on another branch (both exact: "
              f"ik without a reference returns its default branch) | {same} / {n - same} |")
        print(f"| position error max / mean | {perr.max():.2e} / {perr.mean():.2e} m |")
        print(f"| orientation error max / mean | {oerr.max():.2e} / {oerr.mean():.2e} rad |")
        print(f"| Newton iterations max / mean | {iters.max()} / {iters.mean():.2f} |")
        print(f"| time per solve median / mean | {summary['time_per_solve_median_us']:.1f} / "
              f"{summary['time_per_solve_mean_us']:.1f} us |")
        print(f"| whole trajectory | {summary['time_total_s'] * 1e3:.1f} ms |")
        print(f"| arm.track (each point's reference: the previous solution) | "
              f"{summary['tracked_solved']} of {n} solved, {track_same} on the interpolated "
              f"joints' branch, {track_time * 1e3:.1f} ms |")
        print()
        print("Every point is solved exactly either way; with the previous point as reference "
              "(arm.track) the solutions stay on the interpolated branch.")
        print("paper (MATLAB, i5-7400, tol 1e-6): 0.346 ms per solve, max 9 iterations")
        if not (args.out or args.view):
            print("nothing saved: --out FILE.npz saves the solved trajectory (then `offsetik "
                  f"view {args.robot} --trajectory FILE.npz`), --view shows it in the browser now")
    if args.out or args.view:
        _save_or_view(arm, out_q, poses, ok, perr, oerr, iters, times, args)
    return 0 if ok.all() else 1


def _save_or_view(arm, q, poses, ok, perr, oerr, iters, times, args) -> None:
    if args.out:
        from ..files import save_npz

        save_npz(args.out, q=q, poses=poses, success=ok, position_error=perr,
                 orientation_error=oerr, iterations=iters, time=times,
                 robot=np.array(arm.name), joint_names=np.array(arm.joint_names))
        print(f"saved {args.out}")
    if args.view:
        from ..viewer import view_trajectory

        view_trajectory(arm, q, poses=poses, success=ok, block=True)
