"""Benchmark capability maps on Dask: solves per second with 1 and 2 workers.

The same map (a box in the arm's workspace, ``--orientations`` per voxel) is computed on a
``LocalCluster`` of 1 and then 2 single-threaded worker processes (each run into a fresh
store; the first, untimed run loads the arm on the workers), ``--repeat`` times each; the
median wall time gives the throughput in solves (``ik_all`` poses) per second.  As a baseline
in the same process, ``arm.ik_all_batch`` solves the same poses in this process on one core.
It prints the per-core rate, the 2-worker scaling, the time a 100-core cluster would take
for the 1.6e9-solve map of the issue (a 1 cm grid of a 2 m cube, 200 orientations), the peak
memory (max RSS) of each worker, and the store's size per million voxels::

    python scripts/bench_reach.py                       # HSR-BR606, ~34 000 poses per run
    python scripts/bench_reach.py --robot ur5 --voxel 0.1 --orientations 50 --json

Needs the ``scale`` extra.  The machine is shared: run it on an idle one for figures.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import json
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import offsetik
from offsetik import reach

#: The map of the issue: a 1 cm grid of a 2 m cube, 200 orientations per voxel.
ISSUE_SOLVES = 200 ** 3 * 200
CLUSTER_CORES = 100


def store_bytes(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def max_rss_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: KiB


def cpu_seconds() -> float:
    import resource

    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def run_on(workers: int, arm, box, args, tmp: Path) -> dict:
    from distributed import Client

    cluster = reach.local_cluster(workers)
    client = Client(cluster)
    try:
        # warm-up: loads the arm on every worker (the plugin), not timed
        reach.capability_map(arm, box, args.voxel * 4, args.orientations, out=tmp / f"warm{workers}.zarr",
                             client=client, chunk=1)
        times, cpu = [], []
        for r in range(args.repeat):
            out = tmp / f"w{workers}_{r}.zarr"
            c0 = sum(client.run(cpu_seconds).values())
            t = time.perf_counter()
            m = reach.capability_map(arm, box, args.voxel, args.orientations, out=out, client=client,
                                     chunk=args.chunk)
            times.append(time.perf_counter() - t)
            cpu.append(sum(client.run(cpu_seconds).values()) - c0)
            size = store_bytes(out)
            shutil.rmtree(out)
        rss = client.run(max_rss_mb)
        return {"workers": workers, "seconds": times, "median_s": statistics.median(times),
                "worker_cpu_s": cpu, "median_worker_cpu_s": statistics.median(cpu),
                "solves": m.grid.size * m.orientations.shape[0], "voxels": m.grid.size,
                "chunks": int(m.done.size), "store_bytes": size,
                "worker_peak_rss_mb": sorted(rss.values())}
    finally:
        client.close()
        cluster.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", default="hsr_br606")
    ap.add_argument("--voxel", type=float, default=0.1, help="voxel edge, metres (default 0.1)")
    ap.add_argument("--orientations", type=int, default=20, help="per voxel (default 20)")
    ap.add_argument("--chunk", type=int, default=None,
                    help="voxels per chunk (default: capability_map's own choice, at least "
                         "MIN_POSES_PER_CHUNK poses per chunk)")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per worker count (default 3)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    load = os.getloadavg()
    arm = offsetik.load(args.robot)
    # a box inside the workspace: the central part of the tip's bounding box
    full = reach.workspace_box(arm, margin=0.0)
    c, h = full.mean(axis=0), 0.5 * (full[1] - full[0])
    box = np.stack([c - 0.45 * h, c + 0.45 * h])
    grid = reach.VoxelGrid.from_box(box, args.voxel)
    R = reach.so3_orientations(args.orientations)

    # baseline: the batch kernel in this process, one core, on the same poses
    P = grid.centres()
    T = np.zeros((grid.size, R.shape[0], 4, 4))
    T[:, :, :3, :3] = R[None]
    T[:, :, :3, 3] = P[:, None]
    T[:, :, 3, 3] = 1.0
    T = T.reshape(-1, 4, 4)
    base = []
    for _ in range(args.repeat):
        t = time.perf_counter()
        res = arm.ik_all_batch(T)
        base.append(time.perf_counter() - t)
    in_process = T.shape[0] / statistics.median(base)

    with tempfile.TemporaryDirectory(prefix="bench_reach_") as tmp:
        runs = [run_on(w, arm, box, args, Path(tmp)) for w in (1, 2)]
    rate = {r["workers"]: r["solves"] / r["median_s"] for r in runs}
    # solves per CPU-second of the workers: what one core does, whatever else the machine runs
    cpu_rate = {r["workers"]: r["solves"] / r["median_worker_cpu_s"] for r in runs}
    scaling = rate[2] / rate[1]
    per_core = cpu_rate[2]
    # a cluster of 100 such cores, at the 2-worker CPU rate (scheduling and writes included)
    hours_100 = ISSUE_SOLVES / (per_core * CLUSTER_CORES) / 3600
    out = {
        "robot": arm.name, "voxels": grid.size, "orientations": R.shape[0],
        "solves_per_run": runs[0]["solves"], "chunks": runs[0]["chunks"],
        "reachable_fraction": float((res.counts > 0).mean()),
        "in_process_batch_solves_per_s": in_process,
        "solves_per_s": {str(k): v for k, v in rate.items()},
        "scaling_2_over_1": scaling, "per_core_solves_per_s": per_core,
        "solves_per_worker_cpu_s": {str(k): v for k, v in cpu_rate.items()},
        "cpu_efficiency_2_over_1": cpu_rate[2] / cpu_rate[1],
        "load_average_at_start": load,
        "dask_overhead_1_worker": in_process / rate[1],
        "issue_map_solves": ISSUE_SOLVES,
        "issue_map_hours_on_100_cores": hours_100,
        "worker_peak_rss_mb": {str(r["workers"]): r["worker_peak_rss_mb"] for r in runs},
        "store_mb_per_million_voxels": runs[0]["store_bytes"] / grid.size,  # bytes/voxel = MB/1e6
        "runs": runs,
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"robot {arm.name}: {grid.size} voxels x {R.shape[0]} orientations = {runs[0]['solves']} solves "
          f"per run, {runs[0]['chunks']} chunks, {100 * out['reachable_fraction']:.0f} % of poses reachable")
    print(f"in-process ik_all_batch (1 core)   {in_process:10.0f} solves/s")
    for r in runs:
        print(f"Dask, {r['workers']} worker(s)                 {rate[r['workers']]:10.0f} solves/s  "
              f"(median of {len(r['seconds'])}: {', '.join(f'{s:.2f}' for s in r['seconds'])} s)")
    print(f"scaling 2 / 1 workers (wall)       {scaling:10.2f} x   (load average at start: "
          f"{', '.join(f'{v:.1f}' for v in load)})")
    print(f"per worker CPU-second              {cpu_rate[1]:10.0f} (1 worker)  {cpu_rate[2]:.0f} (2 workers)")
    print(f"per core                           {per_core:10.0f} solves/s")
    print(f"1.6e9-solve map on {CLUSTER_CORES} cores        {hours_100:10.2f} h  (at this per-core rate)")
    print(f"worker peak RSS                    {out['worker_peak_rss_mb']} MB")
    print(f"store size                         {out['store_mb_per_million_voxels']:10.1f} MB per million voxels")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
