#!/usr/bin/env python
"""Benchmark offsetik against other IK libraries on the HSR-BR606 (issue "Speed and scale").

Usage::

    python scripts/bench.py --out docs/benchmarks.md --json docs/benchmarks.json   # full run
    python scripts/bench.py --quick                 # < 1 minute: 50 poses, offsetik + 2 peers
    python scripts/bench.py --peers rtb_lm,ssik --poses 200 --repeat 1

Peers are optional (``pip install -e ".[bench]"``); one that is not installed or does not run
is listed with the reason, never a crash.  The Markdown report goes to stdout (and ``--out``),
every number of it to ``--json``; progress goes to stderr.

How it measures
---------------
* Every solver gets the same poses.  The loop is **interleaved**: for each pose, each solver
  (in an order rotated from pose to pose) is called in turn; the whole pose loop is repeated
  ``--repeat`` times.  Each solver is warmed up on a few poses first.
* Only the library call is timed (``time.perf_counter_ns``); building its arguments
  (quaternions, SE3 objects, random starts) and reading its answer are not.  A call that took
  less than 20 µs in the warm-up is timed as a batch of repeated calls, divided.  The garbage
  collector is off during the timed loop (collected between poses).
* Success is judged by an independent numpy forward kinematics of the MDH table (not by any
  library, not by the library's own flag): position error < 1e-6 m and orientation error
  < 1e-6 rad.  "in limits" additionally requires every joint within its limit (± 1e-9 rad),
  "on truth" that the answer is the configuration that generated the pose (every joint
  within 1e-4 rad, modulo 2π).
* Workloads: ``random`` (uniform in-limit configurations), ``ab`` (the paper's Pose A → Pose B,
  a joint-space quintic), ``rect`` (the 0.5 m square, horizontal, clockwise).  Modes: ``cold``
  (no guess), ``warm`` (random: the truth plus uniform ±0.05 rad noise, the same for every
  solver; trajectories: the solver's own previous answer that passed the FK check, the start
  configuration for point 0), ``all`` (every solution), ``path`` (a whole trajectory in one
  call: offsetik's ``track``).
"""

from __future__ import annotations

import argparse
import datetime
import gc
import importlib.metadata as md
import json
import math
import os
import platform
import shlex
import subprocess
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import _peers as P  # noqa: E402  (after the sys.path line)

# ----------------------------------------------------------------------------- the workloads
POSE_A_DEG = (20.0, 90.0, 30.0, 10.0, -90.0, 0.0)
POSE_B_DEG = (-80.0, 50.0, 15.0, -80.0, 0.0, 10.0)
N_AB = 1000
#: Section 3.2 of the paper: the rectangle starts at this configuration (as the issue reads
#: the paper's five values); 0.5 m sides, 20 points a side (corners repeated), clockwise seen
#: from above in the horizontal plane through the start, orientation held.  The first side
#: runs along −y (then −x, +y, +x): of the four clockwise horizontal squares with this corner
#: it is the one the arm can (almost) follow — see the report.
RECT_START_DEG = (0.0, 90.0, 0.0, -90.0, 0.0, 0.0)
RECT_SIDE = 0.5
RECT_PER_SIDE = 20
RECT_FIRST_SIDE = np.array([0.0, -1.0, 0.0])
RECT_SECOND_SIDE = np.array([-1.0, 0.0, 0.0])

POS_TOL = 1e-6
ORI_TOL = 1e-6
LIMIT_TOL = 1e-9
TRUTH_TOL = 1e-4
SAME_TOL = 1e-5
WARM_NOISE = 0.05
SHORT_CALL_NS = 20_000
MAX_REPS = 64

#: The paper's figures (docs/errata.md item 9): MATLAB 2019b on an Intel i5-7400.
PAPER = {
    "single_ik_ms_at_1e-6": 0.346,
    "ab_trajectory_s_at_1e-6": 0.149,
    "rect_ms": 14.43,
    "rect_ijt_s": 2.09,
}

#: Issue 11's targets: (number, workload, our row, the peer's row or None, needed, kind,
#: text).  kind "ratio": peer median ÷ ours ≥ needed; "max_ms": our median ≤ needed ms;
#: "min_rate": 1 / our median per pose ≥ needed poses/s.  Rows are "solver:mode".
TARGETS = (
    ("1", "random", "offsetik:cold", "rtb_lm:cold", 10.0, "ratio",
     "`ik` cold vs RTB `ik_LM` cold: ≥ 10× faster, with our success within limits 100 %"),
    ("2", "random", "offsetik:warm", "rtb_lm:warm", 1.5, "ratio",
     "`ik` warm vs RTB `ik_LM` warm: ≥ 1.5× faster; ours proves its answer is the nearest "
     "solution"),
    ("2b", "random", "offsetik_fast:warm", "rtb_lm:warm", 3.0, "ratio",
     "the same with `ik(T, q_ref, nearest=False)`: Newton from the guess, like `ik_LM` "
     "(no proof of nearest): ≥ 3×"),
    ("3", "random", "offsetik_all:all", "ssik:all", 30.0, "ratio",
     "`ik_all` vs ssik: ≥ 30× faster while finding every solution"),
    ("3b", "random", "offsetik_all:all", "rtb_lm:cold", 1.0, "ratio",
     "`ik_all` (every solution) faster than one RTB `ik_LM` cold solve"),
    ("4", "random", "offsetik_batch:cold", None, 300_000, "min_rate",
     "`ik_batch` cold: ≥ 300,000 poses/s (one core)"),
    ("4b", "random", "offsetik_batch:all", None, 30_000, "min_rate",
     "`ik_all_batch`: ≥ 30,000 poses/s (one core)"),
    ("5", "ab", "offsetik_track:path", None, 15.0, "max_ms",
     "`track` of the paper's 1000-point A→B trajectory: ≤ 15 ms (the paper: 149 ms in MATLAB)"),
)



def quintic(qa, qb, n: int) -> np.ndarray:
    """Joint-space quintic (zero velocity and acceleration at both ends), (n, 6)."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    h = 10 * s**3 - 15 * s**4 + 6 * s**5
    return qa + (qb - qa) * h


def rectangle(T0: np.ndarray) -> np.ndarray:
    """The 80-pose square of Section 3.2 starting (and ending) at ``T0``."""
    c0 = T0[:3, 3]
    u, v = RECT_SIDE * RECT_FIRST_SIDE, RECT_SIDE * RECT_SECOND_SIDE
    corners = [c0, c0 + u, c0 + u + v, c0 + v, c0]
    s = np.linspace(0.0, 1.0, RECT_PER_SIDE)[:, None]
    pts = np.vstack([a + s * (b - a) for a, b in zip(corners[:-1], corners[1:])])
    out = np.broadcast_to(T0, (len(pts), 4, 4)).copy()
    out[:, :3, 3] = pts
    return out


@dataclass
class Workload:
    name: str
    title: str
    poses: np.ndarray                 # (N, 4, 4)
    truth: np.ndarray | None          # (N, 6) generating configurations
    guesses: np.ndarray | None        # (N, 6) warm guesses (random workload)
    q_start: np.ndarray | None        # trajectories: the configuration of the start
    trajectory: bool


def make_workloads(args) -> list[Workload]:
    rng = np.random.default_rng(args.seed)
    out = []
    if "random" in args.workloads:
        Q = rng.uniform(P.LOWER, P.UPPER, size=(args.poses, 6))
        G = Q + rng.uniform(-WARM_NOISE, WARM_NOISE, size=Q.shape)
        out.append(Workload("random", f"{args.poses} random in-limit poses", P.mdh_fk_batch(Q),
                            Q, G, None, False))
    if "ab" in args.workloads:
        qa, qb = np.radians(POSE_A_DEG), np.radians(POSE_B_DEG)
        Q = quintic(qa, qb, args.ab_points)
        out.append(Workload("ab", f"A→B joint-space quintic, {args.ab_points} points",
                            P.mdh_fk_batch(Q), Q, None, qa, True))
    if "rect" in args.workloads:
        q0 = np.radians(RECT_START_DEG)
        poses = rectangle(P.mdh_fk(q0))
        truth = np.full((len(poses), 6), np.nan)
        truth[0] = truth[-1] = q0
        out.append(Workload("rect", f"rectangle, {len(poses)} points", poses, truth, None, q0,
                            True))
    return out


# ----------------------------------------------------------------------------- machine
def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def version_of(dist: str) -> str:
    try:
        return md.version(dist)
    except md.PackageNotFoundError:
        return "not installed"


def git_revision() -> str:
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, text=True,
                             capture_output=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=ROOT, text=True, capture_output=True, timeout=10).stdout
        return rev + (" (with uncommitted changes)" if dirty.strip() else "") if rev else "?"
    except (OSError, subprocess.SubprocessError):
        return "?"


def machine_info(argv) -> dict:
    try:
        affinity = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        affinity = os.cpu_count()
    dists = ["offsetik", "numpy", "scipy", "pin", "roboticstoolbox-python", "spatialmath-python",
             "pytracik", "ikpy", "ssik", "crx-kinematics"]
    return {
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "platform": platform.platform(),
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "cores_usable": affinity,
        "python": platform.python_version(),
        "implementation": platform.python_implementation(),
        "packages": {d: version_of(d) for d in dists},
        "git": git_revision(),
        "command": "python " + shlex.join(argv),
        "openblas_env": {k: os.environ[k] for k in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")
                         if k in os.environ},
    }


# ----------------------------------------------------------------------------- context
class Context:
    """What the adapters need to build themselves."""

    def __init__(self, arm):
        self.arm = arm
        self.urdf_path = Path(arm.urdf_path)
        self.urdf_text = self.urdf_path.read_text()
        self.probe_q = np.radians([10.0, 80.0, -20.0, 15.0, 30.0, -40.0])
        self.probe = P.mdh_fk(self.probe_q)


@dataclass
class Job:
    """One (entry, mode) on one workload and everything recorded for it."""

    entry: P.Entry
    mode: str
    include: np.ndarray               # which pose indices it runs on
    reps: int = 1
    times: list = field(default_factory=list)      # ns per call, one per sample
    idx: list = field(default_factory=list)        # pose index of each sample
    q: list = field(default_factory=list)          # (6,) or None, or list of (6,) for "all"
    claimed: list = field(default_factory=list)
    errors: list = field(default_factory=list)     # (pose, exception text)
    notes: dict = field(default_factory=dict)      # pose -> the library's failure message
    branches: dict = field(default_factory=dict)   # offsetik: where its answers came from
    prev: np.ndarray | None = None                 # trajectories, warm: last good answer

    @property
    def key(self) -> str:
        return self.entry.key


def fk_ok(q, T) -> bool:
    if q is None or not np.all(np.isfinite(q)):
        return False
    pe, oe = P.pose_errors(T, P.mdh_fk(q))
    return bool(pe < POS_TOL and oe < ORI_TOL)


def evenly(n: int, cap: int | None) -> np.ndarray:
    mask = np.zeros(n, dtype=bool)
    if cap is None or cap >= n:
        mask[:] = True
    else:
        mask[np.unique(np.linspace(0, n - 1, cap).round().astype(int))] = True
    return mask


def call_timed(fn, args, reps: int):
    if reps == 1:
        t0 = time.perf_counter_ns()
        raw = fn(*args)
        t1 = time.perf_counter_ns()
        return raw, t1 - t0
    t0 = time.perf_counter_ns()
    for _ in range(reps):
        raw = fn(*args)
    t1 = time.perf_counter_ns()
    return raw, (t1 - t0) / reps


def guess_for(job: Job, wl: Workload, i: int):
    if job.mode != "warm":
        return None
    if wl.trajectory:
        return job.prev if job.prev is not None else wl.q_start
    return wl.guesses[i]


def record(job: Job, wl: Workload, i: int, raw, ns: float):
    entry = job.entry
    got, claimed = entry.extract_mode(job.mode, raw)
    job.times.append(ns)
    job.idx.append(i)
    job.q.append(got)
    job.claimed.append(None if claimed is None else bool(claimed))
    if entry.ours and job.mode != "all" and hasattr(raw, "branch"):
        if not claimed:
            job.notes.setdefault(i, raw.message())
        b = str(raw.branch).split(":")[0] or "?"
        job.branches[b] = job.branches.get(b, 0) + 1
    if job.mode == "warm" and wl.trajectory and fk_ok(got, wl.poses[i]):
        job.prev = np.asarray(got, dtype=float)


def run_pointwise(wl: Workload, jobs: list[Job], args, log):
    """The interleaved loop over the poses of one workload (kinds "one" and "all")."""
    n = len(wl.poses)
    rng = np.random.default_rng(args.seed + 17)
    # warm-up (not recorded) and the batch size of short calls
    for job in jobs:
        idx = np.flatnonzero(job.include)[: args.warmup]
        ts = []
        for i in idx:
            guess = guess_for(job, wl, i)  # trajectories: the start configuration
            fn, a = job.entry.bind(job.mode, wl.poses[i], guess, rng)
            try:
                _, ns = call_timed(fn, a, 1)
                ts.append(ns)
            except Exception:  # noqa: BLE001  (reported in the timed loop)
                pass
        est = float(np.median(ts)) if ts else SHORT_CALL_NS
        job.reps = 1 if est >= SHORT_CALL_NS else min(MAX_REPS, math.ceil(SHORT_CALL_NS / est))
    t_start = time.perf_counter()
    gc_was = gc.isenabled()
    gc.disable()
    try:
        for r in range(args.repeat):
            for job in jobs:
                job.prev = None
            for i in range(n):
                T = wl.poses[i]
                k = (i + r) % len(jobs) if jobs else 0
                for job in jobs[k:] + jobs[:k]:
                    if not job.include[i]:
                        continue
                    fn, a = job.entry.bind(job.mode, T, guess_for(job, wl, i), rng)
                    try:
                        raw, ns = call_timed(fn, a, job.reps)
                    except Exception as exc:  # noqa: BLE001  (a peer's crash is a result)
                        job.errors.append((i, f"{type(exc).__name__}: {exc}"))
                        job.times.append(float("nan"))
                        job.idx.append(i)
                        job.q.append(None if job.mode != "all" else [])
                        job.claimed.append(False)
                        continue
                    record(job, wl, i, raw, ns)
                if i % 25 == 24:
                    gc.collect()
                if i % 100 == 99:
                    log(f"  {wl.name}: round {r + 1}/{args.repeat}, pose {i + 1}/{n}, "
                        f"{time.perf_counter() - t_start:.0f} s")
    finally:
        if gc_was:
            gc.enable()


def timed_repeats(fn, a, repeat: int):
    """``repeat`` single timed calls of ``fn(*a)``, each after a collection and with the
    collector off; yields (result, nanoseconds)."""
    for _ in range(repeat):
        gc.collect()
        gc.disable()
        try:
            raw, ns = call_timed(fn, a, 1)
        finally:
            gc.enable()
        yield raw, ns


def run_path(wl: Workload, job: Job, args):
    """offsetik's ``track`` on a whole trajectory, ``--repeat`` times (after a warm-up)."""
    fn, a = job.entry.bind("path", wl.poses, wl.q_start, None)
    fn(*a)
    for raw, ns in timed_repeats(fn, a, args.repeat):
        Q, ok = job.entry.extract(raw)
        job.times.append(ns)
        job.q.append(Q)
        job.claimed.append(ok)
        if not job.notes:
            for k in np.flatnonzero(~ok)[:5]:
                job.notes[int(k)] = raw.reasons[k]


def run_batch(wl: Workload, job: Job, args):
    """offsetik's batch API on all poses of a workload in one call, ``--repeat`` times."""
    poses = wl.poses
    guesses = wl.guesses
    fn, a = job.entry.bind(job.mode, poses, guesses, None)
    fn(*(x[: max(1, args.warmup)] for x in a))  # warm-up on the first poses
    for raw, ns in timed_repeats(fn, a, args.repeat):
        per = job.entry.extract_batch(raw, len(poses), job.mode)
        for i, (got, claimed) in enumerate(per):
            job.times.append(ns / len(poses))
            job.idx.append(i)
            job.q.append(got)
            job.claimed.append(bool(claimed))


# ----------------------------------------------------------------------------- statistics
def wrap(x):
    return (np.asarray(x) + math.pi) % (2 * math.pi) - math.pi


def same_config(a, b, tol=SAME_TOL) -> bool:
    return bool(np.max(np.abs(wrap(np.asarray(a) - np.asarray(b)))) < tol)


def in_limits(Q: np.ndarray) -> np.ndarray:
    return np.all(Q >= P.LOWER - LIMIT_TOL, axis=-1) & np.all(Q <= P.UPPER + LIMIT_TOL, axis=-1)


def consecutive_step(Q: np.ndarray, good: np.ndarray):
    """Largest joint change (rad) between consecutive points that are both good."""
    both = good[1:] & good[:-1]
    if not both.any():
        return None
    return float(np.max(np.abs(np.diff(Q, axis=0))[both]))


def time_stats(times_ns) -> dict:
    t = np.asarray([x for x in times_ns if np.isfinite(x)], dtype=float) / 1e3
    if not len(t):
        return {"median_us": float("nan"), "p99_us": float("nan"), "max_us": float("nan"),
                "mean_us": float("nan")}
    return {"median_us": float(np.median(t)), "p99_us": float(np.percentile(t, 99)),
            "max_us": float(t.max()), "mean_us": float(t.mean())}


def one_stats(job: Job, wl: Workload) -> dict:
    idx = np.asarray(job.idx, dtype=int)
    Q = np.array([q if q is not None and np.shape(q) == (6,) else np.full(6, np.nan)
                  for q in job.q], dtype=float).reshape(-1, 6)
    finite = np.all(np.isfinite(Q), axis=1)
    pe = np.full(len(Q), np.inf)
    oe = np.full(len(Q), np.inf)
    if finite.any():
        pe[finite], oe[finite] = P.pose_errors(wl.poses[idx[finite]], P.mdh_fk_batch(Q[finite]))
    ok = (pe < POS_TOL) & (oe < ORI_TOL)
    lim = ok & in_limits(np.nan_to_num(Q, nan=1e9))
    has_flag = np.array([c is not None for c in job.claimed], dtype=bool)
    claimed = np.array([bool(c) for c in job.claimed], dtype=bool)
    truth = wl.truth[idx] if wl.truth is not None else np.full((len(idx), 6), np.nan)
    has_truth = np.all(np.isfinite(truth), axis=1)
    on = ok & has_truth & (np.max(np.abs(wrap(np.nan_to_num(Q) - np.nan_to_num(truth))),
                                  axis=1) < TRUTH_TOL)
    st = time_stats(job.times)
    fail_idx = sorted(set(int(i) for i in idx[~lim]))
    false_claims = sorted(set(int(i) for i in idx[has_flag & claimed & ~ok]))
    st.update({
        "n_poses": int(len(set(idx.tolist()))),
        "samples": int(len(idx)),
        "reps": job.reps,
        "fk_ok": float(ok.mean()) if len(ok) else float("nan"),
        "in_limits": float(lim.mean()) if len(lim) else float("nan"),
        "on_truth": float(on[has_truth].mean()) if has_truth.any() else None,
        "claimed": float(claimed[has_flag].mean()) if has_flag.any() else None,
        "false_claims": false_claims,
        "failed_poses": fail_idx,
        "max_position_error": float(np.max(pe[ok])) if ok.any() else None,
        "max_orientation_error": float(np.max(oe[ok])) if ok.any() else None,
        "errors": job.errors[:5],
        "n_errors": len(job.errors),
        "notes": {str(k): v for k, v in list(job.notes.items())[:10]},
        "branches": dict(job.branches),
    })
    if wl.trajectory and job.mode == "warm":
        steps = []
        for r0 in range(0, len(Q), len(wl.poses)):
            step = consecutive_step(Q[r0:r0 + len(wl.poses)], lim[r0:r0 + len(wl.poses)])
            if step is not None:
                steps.append(step)
        st["max_joint_step"] = max(steps) if steps else None
    order = np.argsort(np.nan_to_num(np.asarray(job.times, float), nan=-1))[::-1][:3]
    st["slowest"] = [(int(idx[k]), float(job.times[k]) / 1e3) for k in order if len(idx)]
    return st


def valid_distinct(qs, T) -> tuple[list, int]:
    """The distinct returned solutions that pass the FK check within limits, and the number
    of returned solutions that do not."""
    good, bad = [], 0
    for q in qs:
        q = np.asarray(q, dtype=float)
        if q.shape != (6,) or not fk_ok(q, T) or not in_limits(q[None])[0]:
            bad += 1
            continue
        if not any(same_config(q, g) for g in good):
            good.append(q)
    return good, bad


def all_stats(jobs: list[Job], wl: Workload) -> dict[str, dict]:
    """Statistics of the every-solution entries, with completeness against the union of
    what all of them found (every solution verified by our FK, within limits)."""
    n = len(wl.poses)
    union: list[list] = [[] for _ in range(n)]
    per_job = {}
    for job in jobs:
        rows = []
        for i, qs in zip(job.idx, job.q):
            good, bad = valid_distinct(qs or [], wl.poses[i])
            rows.append((i, len(qs or []), good, bad))
            for g in good:
                if not any(same_config(g, u) for u in union[i]):
                    union[i].append(g)
        per_job[job.key] = rows
    out = {}
    for job in jobs:
        rows = per_job[job.key]
        complete = []
        counts = []
        bad_total = 0
        truth_found = []
        missing = []
        for i, nret, good, bad in rows:
            found = sum(1 for u in union[i] if any(same_config(u, g) for g in good))
            complete.append(found == len(union[i]))
            if found < len(union[i]):
                missing.append(i)
            counts.append(len(good))
            bad_total += bad
            if wl.truth is not None and np.all(np.isfinite(wl.truth[i])):
                truth_found.append(any(same_config(wl.truth[i], g, TRUTH_TOL) for g in good))
        st = time_stats(job.times)
        st.update({
            "n_poses": len(set(i for i, *_ in rows)),
            "samples": len(rows),
            "reps": job.reps,
            "mean_solutions": float(np.mean(counts)) if counts else float("nan"),
            "total_solutions": int(np.sum(counts)),
            "max_solutions": int(np.max(counts)) if counts else 0,
            "bad_solutions": int(bad_total),
            "complete": float(np.mean(complete)) if complete else float("nan"),
            "incomplete_poses": sorted(set(missing))[:50],
            "n_incomplete_poses": len(set(missing)),
            "truth_found": float(np.mean(truth_found)) if truth_found else None,
            "empty": len(set(i for (i, *_), c in zip(rows, counts) if c == 0)),
            "errors": job.errors[:5],
            "n_errors": len(job.errors),
        })
        out[job.key] = st
    union_sizes = [len(u) for u in union]
    out["_union"] = {"mean": float(np.mean(union_sizes)), "max": int(np.max(union_sizes)),
                     "empty": int(sum(1 for u in union_sizes if u == 0)),
                     "hist": {str(k): int(v) for k, v in
                              zip(*np.unique(union_sizes, return_counts=True))}}
    return out


def path_stats(job: Job, wl: Workload) -> dict:
    st = time_stats(job.times)
    Qs = job.q
    ok_all, lim_all, on_all, steps = [], [], [], []
    for Q in Qs:
        pe, oe = P.pose_errors(wl.poses, P.mdh_fk_batch(Q))
        ok = (pe < POS_TOL) & (oe < ORI_TOL)
        lim = ok & in_limits(Q)
        ok_all.append(ok.mean())
        lim_all.append(lim.mean())
        if wl.truth is not None:
            has = np.all(np.isfinite(wl.truth), axis=1)
            on = ok & has & (np.max(np.abs(wrap(Q - np.nan_to_num(wl.truth))), axis=1) < TRUTH_TOL)
            on_all.append(on[has].mean())
        step = consecutive_step(Q, lim)
        if step is not None:
            steps.append(step)
    npts = len(wl.poses)
    st.update({
        "points": npts,
        "samples": len(Qs),
        "per_point_us": st["median_us"] / npts,
        "fk_ok": float(np.mean(ok_all)),
        "in_limits": float(np.mean(lim_all)),
        "on_truth": float(np.mean(on_all)) if on_all else None,
        "claimed": float(np.mean([np.mean(c) for c in job.claimed])),
        "max_joint_step": max(steps) if steps else None,
        "failed_points": [int(k) for k in np.flatnonzero(~np.asarray(job.claimed[0]))][:20]
        if job.claimed else [],
        "notes": {str(k): v for k, v in job.notes.items()},
    })
    return st


# ----------------------------------------------------------------------------- running
def build_entries(args, ctx, log):
    """Instantiate and set up every entry; returns (ready entries, status rows)."""
    status = []
    ready = []
    wanted = set(args.peer_list)
    for cls in P.OURS + P.PEERS:
        if not cls.ours and cls.key not in wanted:
            continue
        e = cls()
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                e.setup(ctx)
        except P.Unavailable as exc:
            status.append({"key": e.key, "label": e.label, "library": e.library,
                           "version": e.version(), "ok": False, "reason": str(exc),
                           "note": e.note})
            log(f"  {e.label}: unavailable: {exc}")
            continue
        except Exception as exc:  # noqa: BLE001  (a peer that does not run is a result)
            status.append({"key": e.key, "label": e.label, "library": e.library,
                           "version": e.version(), "ok": False,
                           "reason": f"setup failed: {type(exc).__name__}: {exc}",
                           "note": e.note})
            log(f"  {e.label}: setup failed: {type(exc).__name__}: {exc}")
            continue
        dt = time.perf_counter() - t0
        status.append({"key": e.key, "label": e.label, "library": e.library,
                       "version": e.version(), "ok": True, "setup_s": dt, "note": e.note,
                       "mode_labels": dict(e.mode_labels),
                       "solver": getattr(e, "solver_name", "")})
        log(f"  {e.label}: ready ({dt:.1f} s)")
        ready.append(e)
    return ready, status


def run_all(args, ctx, entries, log):
    results = {}
    for wl in make_workloads(args):
        log(f"workload {wl.name}: {wl.title}")
        n = len(wl.poses)
        jobs = []
        for e in entries:
            if e.kind in ("one", "all"):
                for mode in e.modes:
                    if wl.name == "rect" and e.key == "ssik_urdf":
                        continue
                    jobs.append(Job(e, mode, evenly(n, e.max_n)))
        run_pointwise(wl, jobs, args, log)
        res = {"title": wl.title, "points": n, "rows": {}}
        for job in jobs:
            if job.mode != "all":
                res["rows"][f"{job.key}:{job.mode}"] = one_stats(job, wl)
        alls = [j for j in jobs if j.mode == "all"]
        for e in entries:
            if e.kind == "path" and wl.trajectory:
                job = Job(e, "path", np.ones(n, bool))
                try:
                    run_path(wl, job, args)
                    res["rows"][f"{e.key}:path"] = path_stats(job, wl)
                except Exception as exc:  # noqa: BLE001
                    res["rows"][f"{e.key}:path"] = {"error": f"{type(exc).__name__}: {exc}"}
            if e.kind == "batch":
                for mode in e.modes:
                    if wl.trajectory and mode == "warm":
                        continue
                    job = Job(e, mode, np.ones(n, bool))
                    try:
                        run_batch(wl, job, args)
                        if mode == "all":
                            alls.append(job)  # judged with the others, below
                        else:
                            res["rows"][f"{e.key}:{mode}"] = one_stats(job, wl)
                    except Exception as exc:  # noqa: BLE001
                        res["rows"][f"{e.key}:{mode}"] = {"error": f"{type(exc).__name__}: {exc}"}
        if alls:
            # completeness of every all-solutions entry against the union of all of them
            for k, st in all_stats(alls, wl).items():
                res["rows"][f"{k}:all" if not k.startswith("_") else k] = st
        results[wl.name] = res
    return results


def run_crx(args, log) -> dict:
    """crx_kinematics on its own FANUC CRX-10iA, against offsetik on the same arm."""
    try:
        crx = P.CRX("crx10ia")
    except P.Unavailable as exc:
        return {"ok": False, "reason": str(exc)}
    import offsetik

    rng = np.random.default_rng(args.seed + 5)
    worst = crx.check(rng)
    if worst > 1e-9:
        return {"ok": False, "reason": f"could not rebuild its kinematics (FK differs by "
                                       f"{worst:.3g} m)"}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "crx10ia.urdf"
        path.write_text(crx.urdf())
        arm = offsetik.Arm.from_urdf(path, tip="tool0")
    # geometric angles away from the ±π limits of the URDF, so that the guess is near the
    # truth in both libraries' coordinates
    Qt = rng.uniform(-math.pi + 0.1, math.pi - 0.1, size=(args.crx_poses, 6))
    Gt = Qt + rng.uniform(-WARM_NOISE, WARM_NOISE, size=Qt.shape)
    poses = np.array([crx.fk(q) for q in Qt])
    poses_mm = poses.copy()
    poses_mm[:, :3, 3] *= 1e3
    urdf_gap = max(float(np.abs(arm.fk(q) - crx.fk(q)).max()) for q in Qt[:20])
    calls = {
        ("offsetik ik_all", "all"): lambda i: (arm.ik_all, (poses[i],)),
        ("crx ik", "all"): lambda i: (crx.robot.ik, (poses_mm[i],)),
        ("offsetik ik", "warm"): lambda i: (arm.ik, (poses[i], Gt[i])),
        ("crx ik_closest", "warm"): lambda i: (crx.robot.ik_closest,
                                               (poses_mm[i], crx.to_controller(Gt[i]))),
    }

    def to_q(name, raw):
        if name == "offsetik ik_all":
            return [np.asarray(r.q) for r in raw]
        if name == "crx ik":
            return [crx.to_geometric(J) for J in np.asarray(raw).reshape(-1, 6)]
        if name == "offsetik ik":
            return [np.asarray(raw.q)] if raw.success else []
        return [] if raw is None else [crx.to_geometric(raw.joints)]

    for name, mk in calls.items():  # warm-up
        for i in range(min(5, len(poses))):
            fn, a = mk(i)
            fn(*a)
    rec = {k: {"t": [], "sols": []} for k in calls}
    keys = list(calls)
    gc.disable()
    try:
        for r in range(args.repeat):
            for i in range(len(poses)):
                k0 = (i + r) % len(keys)
                for key in keys[k0:] + keys[:k0]:
                    fn, a = calls[key](i)
                    raw, ns = call_timed(fn, a, 1)
                    rec[key]["t"].append(ns)
                    rec[key]["sols"].append((i, to_q(key[0], raw)))
                if i % 25 == 24:
                    gc.collect()
    finally:
        gc.enable()

    def ok(q, i):
        if not np.all(np.isfinite(q)):
            return False
        pe, oe = P.pose_errors(poses[i], crx.fk(q))
        return bool(pe < POS_TOL and oe < ORI_TOL)

    union = [[] for _ in poses]
    good = {}
    for key, d in rec.items():
        rows = []
        for i, qs in d["sols"]:
            g = []
            bad = 0
            for q in qs:
                if not ok(q, i):
                    bad += 1
                elif not any(same_config(q, x) for x in g):
                    g.append(q)
            rows.append((i, g, bad))
            if key[1] == "all":
                for q in g:
                    if not any(same_config(q, u) for u in union[i]):
                        union[i].append(q)
        good[key] = rows
    rows_out = {}
    for key, d in rec.items():
        st = time_stats(d["t"])
        rows = good[key]
        st["fk_ok"] = float(np.mean([len(g) > 0 and b == 0 for _, g, b in rows]))
        st["bad_solutions"] = int(sum(b for _, _, b in rows))
        if key[1] == "all":
            st["mean_solutions"] = float(np.mean([len(g) for _, g, _ in rows]))
            st["complete"] = float(np.mean([
                all(any(same_config(u, q) for q in g) for u in union[i]) for i, g, _ in rows]))
        else:
            st["on_truth"] = float(np.mean([any(same_config(q, Qt[i], TRUTH_TOL) for q in g)
                                            for i, g, _ in rows]))
        rows_out[f"{key[0]}:{key[1]}"] = st
    return {"ok": True, "model": "FANUC CRX-10iA", "poses": len(poses),
            "fk_check_m": worst, "urdf_vs_crx_m": urdf_gap,
            "version": version_of("crx-kinematics"), "rows": rows_out,
            "union_mean": float(np.mean([len(u) for u in union]))}


# ----------------------------------------------------------------------------- report
def fmt_us(x) -> str:
    if x is None or not np.isfinite(x):
        return "—"
    if x >= 100:
        return f"{x:,.0f}"
    if x >= 10:
        return f"{x:.1f}"
    return f"{x:.2f}"


def fmt_pct(x) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "—"
    return f"{100 * x:.1f} %"


def fmt_ratio(x) -> str:
    if x is None or not np.isfinite(x):
        return "—"
    return f"{x:.2f}×"


BRANCH_TEXT = {
    "q_ref": "the warm fast path (Newton from q_ref, certified nearest)",
    "scan": "the all-solutions θ6 scan",
    "virtual": "a virtual-wrist seed + Newton",
}

MODE_REF = {"cold": "offsetik:cold", "warm": "offsetik:warm", "all": "offsetik_all:all"}


def label_of(status, key, mode=None):
    for s in status:
        if s["key"] == key:
            return s.get("mode_labels", {}).get(mode, s["label"])
    return key


def ratio(rows, key, mode):
    ref = rows.get(MODE_REF.get(mode, ""))
    row = rows.get(f"{key}:{mode}")
    if not ref or not row or "median_us" not in ref or "median_us" not in row:
        return None
    return row["median_us"] / ref["median_us"]


def render(info, args, status, results, crx) -> str:
    L = []
    a = L.append
    a("# offsetik benchmark: HSR-BR606 inverse kinematics")
    a("")
    a(f"Generated by `{info['command']}` on {info['date']} (offsetik at git {info['git']}). "
      "Regenerate with `python scripts/bench.py --out docs/benchmarks.md --json "
      "docs/benchmarks.json` (peers: `pip install -e \".[bench]\"`).")
    a("")
    a(f"* **Machine**: {info['platform']}; CPU {info['cpu']}; {info['cores']} cores "
      f"({info['cores_usable']} usable); shared and noisy, so read medians, not single numbers.")
    a(f"* **Python** {info['python']} ({info['implementation']}); packages: "
      + ", ".join(f"{k} {v}" for k, v in info["packages"].items()) + ".")
    if info["openblas_env"]:
        a(f"* Environment: {', '.join(f'{k}={v}' for k, v in info['openblas_env'].items())} "
          "(left as set).")
    a(f"* **Settings**: seed {args.seed}, {args.repeat} round(s) over every workload, "
      f"warm-up {args.warmup} poses per solver and mode; calls under "
      f"{SHORT_CALL_NS / 1e3:.0f} µs timed in batches of repeated calls.")
    a(f"* **Success** is judged by an independent numpy FK of the MDH table (checked against "
      f"the URDF/Pinocchio FK: max difference {info['fk_gap']:.1e}): position error < "
      f"{POS_TOL:g} m and orientation error < {ORI_TOL:g} rad. *in limits*: also every joint "
      f"within its limit (± {LIMIT_TOL:g} rad). *on truth*: the answer is the configuration "
      f"that generated the pose (every joint within {TRUTH_TOL:g} rad mod 2π). *lib ok*: the "
      "library's own success flag (ikpy has none); *false ok*: poses where the library "
      "claimed success but our FK disagrees.")
    a("* **Timing**: only the library call, `time.perf_counter_ns`; interleaved (for each "
      "pose every solver in turn, order rotated per pose); median and 99th percentile over "
      "all calls (poses × rounds). **ratio** = that solver's median ÷ offsetik's median for "
      "the same workload and mode (`ik` cold, `ik` warm, `ik_all`): above 1 means offsetik "
      "is faster.")
    a("* **Modes**: *cold* = no initial guess; *warm* = random poses: the generating "
      f"configuration plus uniform ±{WARM_NOISE} rad noise (the same for every solver), "
      "trajectories: the solver's own previous answer that passed the FK check (the start "
      "configuration for point 0); *all* = every solution; *path* = a whole trajectory in "
      "one call.")
    a("")

    # ------------------------------------------------------------------ targets
    a("## The target ratios (random poses)")
    a("")
    a("| # | target | offsetik median | peer median | measured | needed | verdict |")
    a("|---|---|---|---|---|---|---|")
    target_out = []
    for num, wl, ours, peer, need, kind, text in TARGETS:
        rows = results.get(wl, {}).get("rows", {})
        o = rows.get(ours)
        p = rows.get(peer) if peer else None
        if not o or "median_us" not in o or (peer and (not p or "median_us" not in p)):
            a(f"| {num} | {text} | {fmt_us(o['median_us']) + ' µs' if o and 'median_us' in o else '—'} | "
              f"{'peer not run' if peer else '—'} | — | — | not measured |")
            target_out.append({"target": num, "verdict": "not measured"})
            continue
        extra = ""
        if kind == "ratio":
            r = p["median_us"] / o["median_us"]
            met, shown, needed = r >= need, fmt_ratio(r), f"≥ {need:g}×"
        elif kind == "min_rate":
            r = 1e6 / o["median_us"]
            met, shown, needed = r >= need, f"{r:,.0f} poses/s", f"≥ {need:,.0f} poses/s"
        else:
            r = o["median_us"] / 1e3
            met, shown, needed = r <= need, f"{r:.2f} ms", f"≤ {need:g} ms"
        if num == "1":
            lim = o["in_limits"]
            met = met and lim == 1.0
            extra = f"; our success within limits {fmt_pct(lim)}"
        if num == "3":
            comp = o["complete"]
            met = met and comp == 1.0
            extra = (f"; solutions found (all rounds): offsetik {o['total_solutions']}, ssik "
                     f"{p['total_solutions']} (union of all solvers "
                     f"{rows['_union']['mean']:.2f} per pose); offsetik complete on "
                     f"{fmt_pct(comp)} of poses, ssik on {fmt_pct(p['complete'])}")
        verdict = "**met**" if met else "**not met**"
        a(f"| {num} | {text} | {fmt_us(o['median_us'])} µs | "
          f"{fmt_us(p['median_us']) + ' µs' if p else '—'} | {shown} | {needed} | {verdict}{extra} |")
        target_out.append({"target": num, "measured": r, "needed": need, "kind": kind, "met": bool(met)})
    a("")
    info["targets"] = target_out

    # ------------------------------------------------------------------ main tables
    for wname, res in results.items():
        rows = res["rows"]
        a(f"## Workload `{wname}`: {res['title']}")
        a("")
        a("| mode | solver | poses | median µs | p99 µs | ratio | FK ok | in limits | on truth "
          "| lib ok | false ok |")
        a("|---|---|---|---|---|---|---|---|---|---|---|")
        for mode in ("cold", "warm"):
            for key, st in rows.items():
                k, _, m = key.partition(":")
                if m != mode:
                    continue
                lab = label_of(status, k)
                if "error" in st:
                    a(f"| {mode} | {lab} | — | — | — | — | error: {st['error']} | | | | |")
                    continue
                fc = len(st["false_claims"]) if st["claimed"] is not None else "—"
                lab = label_of(status, k, mode)
                a(f"| {mode} | {lab} | {st['n_poses']} | {fmt_us(st['median_us'])} | "
                  f"{fmt_us(st['p99_us'])} | {fmt_ratio(ratio(rows, k, mode))} | "
                  f"{fmt_pct(st['fk_ok'])} | {fmt_pct(st['in_limits'])} | "
                  f"{fmt_pct(st['on_truth'])} | {fmt_pct(st['claimed'])} | "
                  f"{fc if fc else '0'} |")
        for s in status:
            if s["key"] == "offsetik_batch" and not s["ok"]:
                a(f"| cold/warm/all | {s['label']} | — | — | — | — | {s['reason']} | | | | |")
        a("")
        alls = {k: v for k, v in rows.items() if k.endswith(":all")}
        if alls:
            u = rows.get("_union", {})
            a(f"Every solution (union of all verified in-limit solutions found by any solver: "
              f"{u.get('mean', float('nan')):.2f} per pose on average, at most {u.get('max')}, "
              f"{u.get('empty')} poses with none; histogram {u.get('hist')}):")
            a("")
            a("| solver | poses | median µs | p99 µs | ratio | solutions/pose | total | "
              "wrong/out-of-limit returned | complete | truth among them |")
            a("|---|---|---|---|---|---|---|---|---|---|")
            for key, st in alls.items():
                k = key.split(":")[0]
                if "error" in st:
                    a(f"| {label_of(status, k, 'all')} | error: {st['error']} | | | | | | | | |")
                    continue
                a(f"| {label_of(status, k, 'all')} | {st['n_poses']} | {fmt_us(st['median_us'])} | "
                  f"{fmt_us(st['p99_us'])} | {fmt_ratio(ratio(rows, k, 'all'))} | "
                  f"{st['mean_solutions']:.2f} | {st['total_solutions']} | "
                  f"{st['bad_solutions']} | {fmt_pct(st['complete'])} | "
                  f"{fmt_pct(st['truth_found'])} |")
            a("")
        paths = {k: v for k, v in rows.items() if k.endswith(":path")}
        for key, st in paths.items():
            if "error" in st:
                a(f"`track`: error: {st['error']}")
                a("")
                continue
            paper = ""
            if wname == "ab":
                paper = (f" (the paper: {PAPER['ab_trajectory_s_at_1e-6'] * 1e3:.0f} ms for its "
                         "1000 points in MATLAB, tolerance 1e-6)")
            if wname == "rect":
                paper = (f" (the paper: {PAPER['rect_ms']} ms in MATLAB, IJT "
                         f"{PAPER['rect_ijt_s']} s)")
            step = "—" if st["max_joint_step"] is None else f"{st['max_joint_step']:.4f}"
            a(f"`track` (whole path in one call, {st['samples']} runs): median "
              f"{st['median_us'] / 1e3:,.2f} ms per trajectory{paper}, "
              f"{fmt_us(st['per_point_us'])} µs per point; FK ok {fmt_pct(st['fk_ok'])}, in "
              f"limits {fmt_pct(st['in_limits'])}, on truth {fmt_pct(st['on_truth'])}, "
              f"largest joint step between consecutive solved points {step} rad"
              + (f"; failed points {st['failed_points']}" if st["failed_points"] else "") + ".")
            a("")
        warm = [(k, v) for k, v in rows.items() if k.endswith(":warm") and "max_joint_step" in v]
        if warm:
            steps = []
            for k, v in warm:
                step = v["max_joint_step"]
                steps.append(f"{label_of(status, k.split(':')[0], 'warm')} "
                             + ("—" if step is None else f"{step:.3f}"))
            a("Largest joint step (rad) between consecutive points both solved within limits, warm: "
              + ", ".join(steps) + ".")
            a("")

    # ------------------------------------------------------------------ CRX
    a("## crx_kinematics (FANUC CRX-10iA, not the HSR)")
    a("")
    if not crx:
        a("Not run (not asked for).")
    elif not crx["ok"]:
        a(f"Not run: {crx['reason']}.")
    else:
        a("crx_kinematics solves only the FANUC CRX family (four link dimensions, controller "
          "degrees with the J2/J3 coupling), so it cannot solve the HSR-BR606. It is "
          f"benchmarked on its own {crx['model']} instead, against offsetik loading the same "
          "arm from a URDF generated from crx's dimensions (joint limits ±π; checked: that "
          f"chain's numpy FK equals crx's `fk` to {crx['fk_check_m']:.1e} m, offsetik's FK to "
          f"{crx['urdf_vs_crx_m']:.1e} m). {crx['poses']} random configurations, "
          f"interleaved; union of verified solutions {crx['union_mean']:.2f} per pose.")
        a("")
        a("| call | mode | median µs | p99 µs | ratio | FK ok | solutions/pose | complete / "
          "on truth |")
        a("|---|---|---|---|---|---|---|---|")
        rr = crx["rows"]
        for key, st in rr.items():
            name, mode = key.split(":")
            ref = rr.get(f"offsetik {'ik_all' if mode == 'all' else 'ik'}:{mode}")
            rat = st["median_us"] / ref["median_us"] if ref else None
            extra = (f"{fmt_pct(st['complete'])} complete" if mode == "all"
                     else f"{fmt_pct(st['on_truth'])} on truth")
            sols = f"{st['mean_solutions']:.2f}" if "mean_solutions" in st else "—"
            a(f"| {name} | {mode} | {fmt_us(st['median_us'])} | {fmt_us(st['p99_us'])} | "
              f"{fmt_ratio(rat)} | {fmt_pct(st['fk_ok'])} | {sols} | {extra} |")
    a("")

    # ------------------------------------------------------------------ peers
    a("## Peers")
    a("")
    a("| solver | package | status | how it is called |")
    a("|---|---|---|---|")
    for s in status:
        st = (f"ran (set-up {s['setup_s']:.1f} s{', solver ' + s['solver'] if s.get('solver') else ''})"
              if s["ok"] else f"**not run**: {s['reason']}")
        a(f"| {s['label']} | {s['library']} {s['version']} | {st} | {s['note']} |")
    for key in sorted(set(P.PEER_KEYS) - set(args.peer_list) - {"crx"}):
        a(f"| {key} | | not asked for (`--peers`) | |")
    a("")
    a("ssik note: `ssik.Manipulator.from_urdf` on robots/hsr_br606.urdf returns angles that "
      "miss the pose by 5–7 cm by our FK while reporting `fk_residual` ≈ 1e-15 (row *ssik "
      "`from_urdf`* above, when run). Cause: its POE→DH conversion "
      "(`ssik/kinematics/poe_to_dh.py`, `_line_line_perpendicular`, parallel branch) projects "
      "onto the next parallel axis with the wrong sign, so when the joint origins of two "
      "consecutive parallel joints (2 and 3, offset d3 = 0.1265 m along them) are not already "
      "at the foot of their common perpendicular it solves a different arm (a2 0.800 m, "
      "d 0.349 m). The benchmark therefore rearranges the input: the arm goes to "
      "`Manipulator.from_transforms` with frames aligned with the base at q = 0 and the "
      "joint-3 origin slid along its axis to that foot (the same axis lines, so the same "
      "robot; its FK equals the MDH FK to 1e-16). With that, every answer checks by our FK.")
    a("")

    # ------------------------------------------------------------------ observations
    a("## Observations on offsetik's results (generated)")
    a("")
    for wname, res in results.items():
        for key, st in res["rows"].items():
            k, _, mode = key.partition(":")
            if not k.startswith("offsetik") or "error" in st:
                continue
            bits = []
            if mode in ("cold", "warm"):
                if st["failed_poses"]:
                    bits.append(f"{len(st['failed_poses'])} pose(s) not solved within limits "
                                f"(first: {st['failed_poses'][:8]})")
                if st["false_claims"]:
                    bits.append(f"claimed success but wrong by our FK on {st['false_claims'][:8]}")
                if st["notes"]:
                    first = list(st["notes"].items())[:3]
                    bits.append("its reasons: " + "; ".join(f"pose {i}: {m}" for i, m in first))
                if st.get("on_truth") is not None and mode == "warm" and st["on_truth"] < 1:
                    bits.append(f"warm answer is the generating configuration on "
                                f"{fmt_pct(st['on_truth'])}")
                if st.get("branches"):
                    tot = sum(st["branches"].values())
                    bits.append("answers came from " + ", ".join(
                        f"{BRANCH_TEXT.get(b, b)} {100 * c / tot:.1f} %" for b, c in
                        sorted(st["branches"].items(), key=lambda t: -t[1])))
                if st["n_errors"]:
                    bits.append(f"{st['n_errors']} call(s) raised: {st['errors'][:2]}")
                if np.isfinite(st["median_us"]) and k != "offsetik_batch":
                    bits.append(f"slowest calls {[(i, round(t)) for i, t in st['slowest']]} "
                                "(pose, µs)")
            elif mode == "all":
                if st["n_incomplete_poses"]:
                    bits.append(f"missed solutions another solver found on "
                                f"{st['n_incomplete_poses']} pose(s) (first: "
                                f"{st['incomplete_poses'][:8]})")
                if st["bad_solutions"]:
                    bits.append(f"returned {st['bad_solutions']} solution(s) failing our FK or "
                                "limits")
                if st["empty"]:
                    bits.append(f"{st['empty']} pose(s) with no solution returned (the "
                                "union of all solvers has none there either)"
                                if st["empty"] == res["rows"].get("_union", {}).get("empty")
                                else f"{st['empty']} pose(s) with no solution returned")
            elif mode == "path":
                if st["failed_points"]:
                    bits.append(f"failed points {st['failed_points']}: "
                                + "; ".join(f"{i}: {m}" for i, m in list(st["notes"].items())[:2]))
            if bits:
                a(f"* `{wname}` / {label_of(status, k)} / {mode}: " + "; ".join(bits) + ".")
    a("")
    return "\n".join(L) + "\n"


# ----------------------------------------------------------------------------- main
def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--poses", type=int, default=None,
                    help="random in-limit poses (default 1000, --quick 50)")
    ap.add_argument("--ab-points", type=int, default=None,
                    help=f"points of the A→B trajectory (default {N_AB}, --quick 100)")
    ap.add_argument("--repeat", type=int, default=None,
                    help="rounds over every workload (default 3, --quick 1)")
    ap.add_argument("--warmup", type=int, default=None, help="warm-up poses per solver/mode")
    ap.add_argument("--peers", default=None,
                    help="comma-separated peer keys, 'all' or 'none' (default all; --quick: "
                         f"rtb_lm,pinocchio); keys: {', '.join(P.PEER_KEYS)}")
    ap.add_argument("--workloads", default="random,ab,rect",
                    help="comma-separated: random, ab, rect")
    ap.add_argument("--crx-poses", type=int, default=200,
                    help="random configurations for the crx_kinematics section")
    ap.add_argument("--seed", type=int, default=20240606)
    ap.add_argument("--quick", action="store_true",
                    help="a run of under a minute: 50 poses, 100-point A→B, 1 round, 2 peers")
    ap.add_argument("--out", type=Path, help="write the Markdown report here")
    ap.add_argument("--json", type=Path, help="write every number here")
    ap.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    args = ap.parse_args(argv)
    q = args.quick
    args.poses = args.poses if args.poses is not None else (50 if q else 1000)
    args.ab_points = args.ab_points if args.ab_points is not None else (100 if q else N_AB)
    args.repeat = args.repeat if args.repeat is not None else (1 if q else 3)
    args.warmup = args.warmup if args.warmup is not None else (3 if q else 10)
    peers = args.peers if args.peers is not None else ("rtb_lm,pinocchio" if q else "all")
    if peers == "all":
        args.peer_list = list(P.PEER_KEYS)
    elif peers in ("", "none"):
        args.peer_list = []
    else:
        args.peer_list = [p.strip() for p in peers.split(",") if p.strip()]
        unknown = sorted(set(args.peer_list) - set(P.PEER_KEYS))
        if unknown:
            ap.error(f"unknown peer(s) {unknown}; known: {', '.join(P.PEER_KEYS)}")
    args.workloads = [w.strip() for w in args.workloads.split(",") if w.strip()]
    bad = sorted(set(args.workloads) - {"random", "ab", "rect"})
    if bad:
        ap.error(f"unknown workload(s) {bad}")
    for name in ("poses", "ab_points", "repeat", "crx_poses"):
        if getattr(args, name) < 1:
            ap.error(f"--{name.replace('_', '-')} must be at least 1")
    return args


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parse_args(argv)

    def log(msg):
        if not args.quiet:
            print(msg, file=sys.stderr, flush=True)

    import offsetik

    # ikpy warns on every call whose initial position it clips into the bounds
    warnings.filterwarnings("ignore", category=UserWarning, module=r"ikpy(\.|$)")
    t0 = time.perf_counter()
    arm = offsetik.load("hsr_br606")
    info = machine_info([os.path.relpath(__file__, Path.cwd())] + argv)
    rng = np.random.default_rng(args.seed + 1)
    info["fk_gap"] = max(float(np.abs(arm.fk(q) - P.mdh_fk(q)).max())
                         for q in rng.uniform(P.LOWER, P.UPPER, (50, 6)))
    if info["fk_gap"] > 1e-12:
        log(f"warning: the MDH FK and the URDF FK differ by {info['fk_gap']:.3g}")
    ctx = Context(arm)
    log("setting up solvers")
    entries, status = build_entries(args, ctx, log)
    results = run_all(args, ctx, entries, log)
    crx = None
    if "crx" in args.peer_list:
        try:
            crx = run_crx(args, log)
        except Exception as exc:  # noqa: BLE001  (a peer that does not run is a result)
            crx = {"ok": False, "reason": f"failed: {type(exc).__name__}: {exc}"}
    if crx is not None:
        log(f"crx_kinematics: {'done' if crx['ok'] else crx['reason']}")
    info["elapsed_s"] = time.perf_counter() - t0
    text = render(info, args, status, results, crx)
    text = text.rstrip("\n") + f"\n\nTotal run time {info['elapsed_s']:.0f} s.\n"
    sys.stdout.write(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        payload = {"info": info, "settings": {k: (str(v) if isinstance(v, Path) else v)
                                              for k, v in vars(args).items()},
                   "tolerances": {"position_m": POS_TOL, "orientation_rad": ORI_TOL,
                                  "limits_rad": LIMIT_TOL, "truth_rad": TRUTH_TOL},
                   "paper": PAPER, "peers": status, "results": results, "crx": crx}
        args.json.write_text(json.dumps(payload, indent=1, default=_json_default) + "\n")
    return 0


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (set, tuple)):
        return list(o)
    return str(o)


if __name__ == "__main__":
    sys.exit(main())
