"""Benchmark: time-parameterising the paper's 1000-point Pose A -> Pose B path (issue 21).

The path of ``offsetik demo`` (a joint-space quintic on the HSR-BR606, 1000 points) is
tracked once, then ``TrajectoryResult.timed(arm)`` (dt 8 ms, URDF velocity limits, default
accelerations) is timed against ``arm.track`` of the same path, interleaved, medians over
``--repeat`` runs (after a warm-up: the first call imports toppra).  Also timed: the same
with a jerk limit, and with a tool speed limit.

Usage::

    python scripts/bench_timing.py [--repeat 30] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import offsetik
from offsetik.commands.demo import POSE_A_DEG, POSE_B_DEG, quintic_joint_path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    arm = offsetik.load("hsr_br606")
    qs = quintic_joint_path(np.radians(POSE_A_DEG), np.radians(POSE_B_DEG), 1000)
    poses = arm.fk_batch(qs)
    res = arm.track(poses, qs[0])
    assert res.all_solved
    cases = {
        "track (baseline)": lambda: arm.track(poses, qs[0]),
        "timed": lambda: res.timed(arm),
        "timed, jerk 50 rad/s^3": lambda: res.timed(arm, jerk=50.0),
        "timed, tool speed 0.5 m/s": lambda: res.timed(arm, tool_speed=0.5),
    }
    for fn in cases.values():  # warm-up (imports toppra)
        fn()
    times = {k: [] for k in cases}
    for _ in range(args.repeat):
        for k, fn in cases.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    med = {k: float(np.median(v)) for k, v in times.items()}
    base = med["track (baseline)"]
    tt = res.timed(arm)
    out = {"points": len(res), "duration_s": tt.duration, "samples": len(tt),
           "median_s": med, "ratio_to_track": {k: v / base for k, v in med.items()}}
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"paper A->B path, {len(res)} points, timed to {tt.duration:.3f} s "
              f"({len(tt)} samples at 8 ms); medians over {args.repeat} runs:")
        for k, v in med.items():
            print(f"  {k:<28} {v * 1e3:8.2f} ms   {v / base:6.2f} x track")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
