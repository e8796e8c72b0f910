"""Benchmark ``offsetik.batch.ik_batch`` against a per-pose ``arm.ik`` loop.

Random in-limit configurations of the robot give the target poses (forward kinematics),
the batch is solved cold (no q_ref) on one core, and the same run times ``arm.ik`` pose by
pose on a subset, checks that both agree, and prints poses/s and the ratio::

    python scripts/bench_batch.py                    # HSR-BR606, 200 000 poses
    python scripts/bench_batch.py --n 50000 --robot ur5 --profile

The process is pinned to one CPU (``--cpu``, default the first allowed one) and BLAS
threads are limited to one.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import cProfile
import io
import json
import pstats
import time

import numpy as np

import offsetik
from offsetik import batch as _batch  # noqa: F401
from offsetik.batch import ik_batch


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="hsr_br606")
    ap.add_argument("--n", type=int, default=200_000, help="poses in the batch (default 200 000)")
    ap.add_argument("--per-pose", type=int, default=2000,
                    help="poses timed with the per-pose arm.ik loop (default 2000)")
    ap.add_argument("--repeat", type=int, default=3, help="batch runs; the best is reported")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cpu", type=int, default=None, help="CPU to pin to (default: first allowed)")
    ap.add_argument("--profile", action="store_true", help="cProfile one batch run, print the top")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    if hasattr(os, "sched_setaffinity"):
        cpus = sorted(os.sched_getaffinity(0))
        cpu = cpus[0] if args.cpu is None else args.cpu
        os.sched_setaffinity(0, {cpu})
    else:  # pragma: no cover
        cpu = None

    arm = offsetik.load(args.robot)
    rng = np.random.default_rng(args.seed)
    Q = arm.random_q(args.n, rng)
    T = arm.fk_batch(Q)
    ik_batch(arm, T[:2000])  # warm-up: builds the solver and compiles the kinematics

    times = []
    res = None
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        res = ik_batch(arm, T)
        times.append(time.perf_counter() - t0)
    best = min(times)
    batch_rate = args.n / best

    m = min(args.per_pose, args.n)
    arm.ik(T[0])
    t0 = time.perf_counter()
    ref = [arm.ik(T[i]) for i in range(m)]
    loop = time.perf_counter() - t0
    loop_rate = m / loop

    mismatch = 0
    for i, r in enumerate(ref):
        b = res.result(i)
        same = (np.abs(b.q - r.q).max() < 1e-10 and b.success == r.success and b.reason == r.reason
                and b.branch == r.branch and b.iterations == r.iterations)
        mismatch += not same

    report = {
        "robot": arm.name,
        "cpu": cpu,
        "poses": args.n,
        "batch_seconds": times,
        "batch_poses_per_s": batch_rate,
        "per_pose_poses": m,
        "per_pose_seconds": loop,
        "per_pose_poses_per_s": loop_rate,
        "ratio": batch_rate / loop_rate,
        "solved": int(res.success.sum()),
        "per_pose_fallback": int(res.per_pose.sum()),
        "per_pose_fallback_fraction": float(res.per_pose.mean()),
        "mismatches_in_checked_subset": mismatch,
        "target_poses_per_s": 100_000,
    }

    if args.profile:
        pr = cProfile.Profile()
        pr.enable()
        ik_batch(arm, T)
        pr.disable()
        s = io.StringIO()
        pstats.Stats(pr, stream=s).sort_stats("tottime").print_stats(18)
        report["profile"] = s.getvalue()

    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"robot                 {arm.name} (pinned to CPU {cpu})")
        print(f"ik_batch              {args.n} poses in {best:.3f} s  ->  {batch_rate:,.0f} poses/s"
              f"   (runs: {', '.join(f'{t:.3f}' for t in times)} s)")
        print(f"  per-pose fallback   {report['per_pose_fallback']} poses "
              f"({100 * report['per_pose_fallback_fraction']:.2f} %) solved by arm.ik")
        print(f"arm.ik loop           {m} poses in {loop:.3f} s  ->  {loop_rate:,.0f} poses/s")
        print(f"ratio                 {report['ratio']:.1f} x")
        print(f"agreement             {m - mismatch} / {m} identical to arm.ik")
        print(f"target                100,000 poses/s: {'met' if batch_rate >= 1e5 else 'missed'}")
        if args.profile:
            print()
            print(report["profile"])
    return 0 if mismatch == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
