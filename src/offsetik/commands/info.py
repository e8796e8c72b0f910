"""``offsetik info ROBOT``: joints, limits, axes at zero, wrist geometry."""

from __future__ import annotations

import json
import math

import numpy as np

from . import add_robot_argument, load_robot


def register(parser) -> None:
    """Add the arguments of ``offsetik info``."""
    add_robot_argument(parser)
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _describe(arm) -> dict:
    info = {
        "name": arm.name,
        "urdf": str(arm.urdf_path),
        "base": arm.base,
        "tip": arm.tip,
        "tip_choice": arm.tip_choice,
        "locked_joints": list(arm.locked_joints),
        "locked_values": dict(arm.locked_values),
        "joints": [
            {
                "name": j.name,
                "kind": j.kind,
                "lower": j.lower,
                "upper": j.upper,
                "axis": [round(float(x), 12) + 0.0 for x in j.axis],
                "point": [round(float(x), 12) + 0.0 for x in j.point],
            }
            for j in arm.joints
        ],
    }
    try:
        wrist = arm.wrist
    except ModuleNotFoundError as exc:  # the wrist analysis is not part of this build
        if exc.name != "offsetik.wrist":
            raise
        wrist = None
    if wrist is not None:
        info["wrist"] = wrist.as_dict()
        info["solver"] = arm.solver_class.as_dict()
    return info


def run(args) -> int:
    """Print the description of the robot."""
    arm = load_robot(args, announce=False)  # the tip choice is part of the description
    info = _describe(arm)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(f"robot  {info['name']}   ({info['urdf']})")
    print(f"chain  {info['base']} -> {info['tip']}")
    if info["tip_choice"]:
        print(f"       ({info['tip_choice']})")
    if info["locked_joints"]:
        at = info["locked_values"]
        print("locked " + ", ".join(f"{n} = {at[n]:g} rad" if n in at else n for n in info["locked_joints"]))
    print()
    print(f"{'joint':<22} {'kind':<10} {'lower (rad / deg)':>22} {'upper (rad / deg)':>22}   axis at q=0 (base frame)        point on axis (m)")
    for j in info["joints"]:
        lo, hi = j["lower"], j["upper"]
        ax = " ".join(f"{x:+.3f}" for x in j["axis"])
        pt = " ".join(f"{x:+.4f}" for x in j["point"])
        print(
            f"{j['name']:<22} {j['kind']:<10} {lo:>9.4f} / {math.degrees(lo):>8.2f} "
            f"{hi:>9.4f} / {math.degrees(hi):>8.2f}   [{ax}]   [{pt}]"
        )
    if "wrist" in info:
        w = info["wrist"]
        print()
        print(f"wrist  {w['kind']}: {w['summary']}")
        sc = info["solver"]
        print(f"solver {sc['label']}: {sc['reason']}")
        for line in sc["nearly"]:
            print(f"nearly {line} (solved as written: every solution of the file's own geometry)")
    _ = np
    return 0
