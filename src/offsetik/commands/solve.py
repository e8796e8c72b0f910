"""``offsetik solve ROBOT --xyz X Y Z (--rpy R P Y | --quat W X Y Z)``: IK of one pose."""

from __future__ import annotations

import json
import math

import numpy as np

from ..errors import InvalidInputError
from . import (add_pose_arguments, add_robot_argument, add_scene_argument, add_solver_arguments,
               check_radians, check_solver_arguments, load_robot, load_scene, pose_from_args)
from . import quat_matrix, rpy_matrix  # noqa: F401  (commands.solve.rpy_matrix, as before)


def register(parser) -> None:
    """Add the arguments of ``offsetik solve``."""
    add_robot_argument(parser)
    add_pose_arguments(parser)
    parser.add_argument("--deg", action="store_true", help="--rpy and --ref are in degrees")
    parser.add_argument("--all", action="store_true", help="print every solution (ik_all)")
    parser.add_argument("--ref", nargs=6, type=float, metavar="Q",
                        help="reference configuration: the solution nearest to it comes first")
    add_solver_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print JSON")
    add_scene_argument(parser)


def _row(r) -> dict:
    return {
        "q_rad": [float(x) for x in r.q],
        "q_deg": [math.degrees(float(x)) for x in r.q],
        "success": bool(r.success),
        "iterations": int(r.iterations),
        "position_error_m": float(r.position_error),
        "orientation_error_rad": float(r.orientation_error),
        "branch": r.branch,
        "singular": bool(r.singular),
        "reason": r.reason.value,
        "detail": r.detail,
        "collision": [{"pair": [c.first, c.second], "distance_m": c.distance} for c in r.collision],
    }


def run(args) -> int:
    """Solve and print; exit 1 when the pose has no solution."""
    check_solver_arguments(args)
    T = pose_from_args(args, degrees=args.deg)
    if args.ref is not None and not np.isfinite(args.ref).all():
        raise InvalidInputError(f"--ref values must be finite numbers, got {args.ref}")
    arm = load_robot(args)
    ref = None
    if args.ref is not None:
        check_radians(args.ref, "--ref", args.deg, arm)
        ref = np.radians(args.ref) if args.deg else np.array(args.ref)
    opts = {"tol": args.tol, "max_iter": args.max_iter, "seed": args.seed}
    if args.scene is not None:
        opts.update(scene=load_scene(args), margin=args.margin)
    if args.all:
        results = arm.ik_all(T, ref, **opts)
        ok = bool(results)
        if not results:
            results = [arm.ik(T, ref, **opts)]
    else:
        results = [arm.ik(T, ref, **opts)]
        ok = results[0].success
    if args.json:
        print(json.dumps({"robot": arm.name, "joint_names": list(arm.joint_names),
                          "target": T.tolist(), "solved": ok,
                          "solutions": [_row(r) for r in results]}, indent=2))
        return 0 if ok else 1
    if not ok:
        r = results[0]
        print(f"no solution: {r.message()}")
        print("best attempt (rad): " + " ".join(f"{x:+.6f}" for x in r.q))
        return 1
    print(f"{len(results)} solution(s) for {arm.name}; joints: {', '.join(arm.joint_names)}")
    if not all(r.complete for r in results):
        what = ("not proven complete, others may exist" if args.all else
                "not proven the nearest (or the only) solution: --all lists those found")
        print(f"  (found by {arm.solver_class.label}: {what})")
    for k, r in enumerate(results, start=1):
        flag = "  (singular: one of a family)" if r.singular else ""
        print(f"[{k}] rad  " + " ".join(f"{x:+9.5f}" for x in r.q))
        print("    deg  " + " ".join(f"{math.degrees(x):+9.3f}" for x in r.q))
        print(f"    error {r.position_error:.2e} m, {r.orientation_error:.2e} rad; "
              f"{r.iterations} Newton iterations; from {r.branch}{flag}")
    return 0
