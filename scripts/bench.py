#!/usr/bin/env python
"""Benchmark offsetik against other IK libraries on the HSR-BR606, the UR5 and a FANUC
CRX-10iA, and report each target of issue 19 with its ratio and verdict.

Usage::

    python scripts/bench.py --out docs/benchmarks.md --json docs/benchmarks.json   # full run
    python scripts/bench.py --quick                 # smoke run, about a minute
    python scripts/bench.py --arms ur5 --peers eaik,ikgeo --workloads "" --completeness 0

Peers are optional (``pip install -e ".[bench]"``); one that is not installed, does not run
or gives no verified answer on an arm is listed with the reason, never a crash.  The Markdown
report goes to stdout (and ``--out``), every number of it to ``--json``; progress goes to
stderr.

How it measures
---------------
* **Target runs**, one per arm (``--arms``): ``--arm-poses`` configurations uniform within
  the limits, their poses by the arm's own FK.  Every solver of the targets (offsetik's
  ``ik``, ``ik(T, q_ref)``, ``nearest=False``, ``ik_all``; RTB ``ik_LM``, EAIK, ik-geo,
  py-ikgeo-kinematics, ikdh, crx_kinematics where they apply) is timed in **alternating
  blocks** of ``--block`` poses: for each block, each solver makes its calls on the block's
  poses in a row (its caches warm, as in an application; see docs/benchmarks_cache.md), the
  order rotated per block, ``--repeat`` rounds; then the same calls **interleaved** (every
  solver in turn on each pose) for reference.  Batch APIs (offsetik's ``ik_batch`` and
  ``ik_all_batch``, EAIK's ``IK_batched`` on one thread) make one call over all poses, in
  turn, ``--batch-reps`` calls per round; time ÷ N.  The targets table takes the
  alternating-block medians, ratio = baseline ÷ offsetik, both from this process.
* **Correctness** of every answer, offsetik's and the peers': the pose is reproduced by the
  arm's FK independent of every library (the HSR-BR606: its MDH table; the UR5 and the CRX:
  their URDF read by ``tests/_oracle.py``, the CRX's also checked against crx_kinematics' own
  FK): position error < 1e-6 m and orientation error < 1e-6 rad.  Every-solution answers
  are compared with the union of all solvers' verified in-limit solutions (*complete*); a
  peer is a baseline only when complete on 99 % of the poses with a wrong solution on at
  most 1 % (a one-solution peer: solved within limits on 99 %), so a fast wrong peer is
  never the reference.  One-pose and batch answers of offsetik are compared bit for bit,
  and ``scripts/check_completeness.py`` runs on the HSR-BR606 and the UR5
  (``--completeness`` poses each).
* **HSR-BR606 workloads** (``--workloads``), interleaved with every peer including the slow
  ones (TRAC-IK, a Pinocchio loop, ikpy, ssik): ``random`` (uniform in-limit
  configurations), ``ab`` (the paper's Pose A → Pose B, a joint-space quintic), ``rect``
  (the 0.5 m square, horizontal, clockwise).  A call under 20 µs in the warm-up is timed as
  a batch of repeated calls, divided.
* Only the library call is timed (``time.perf_counter_ns``); building its arguments (unit
  and frame conversions, quaternions, SE3 objects, random starts) and reading its answer are
  not.  The garbage collector is off during the timed loops (collected between blocks).
* Modes: ``cold`` (no guess), ``warm`` (random: the truth plus uniform ±0.05 rad noise, the
  same for every solver; trajectories: the solver's own previous answer that passed the FK
  check, the start configuration for point 0), ``fast`` (``nearest=False`` batch), ``all``
  (every solution), ``path`` (a whole trajectory in one call: offsetik's ``track``).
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
sys.path.insert(1, str(ROOT / "tests"))  # tests/_oracle.py: the FK of a URDF, standard library

import _oracle as O  # noqa: E402  (after the sys.path lines)
import _peers as P  # noqa: E402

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

#: Issue 19's targets: (number, text, kind, our (arm, row), peer (arm, candidate rows), needed).
#: kind "ratio": the fastest candidate that qualifies as a baseline (its answers verified,
#: see :func:`qualifies`), median ÷ ours ≥ needed; "faster": the peer's median ÷ ours > needed;
#: "completeness" and "bitwise": checks, not timings.  needed None: a reference row, no
#: verdict.  Rows are "solver:mode" in that arm's target run (alternating blocks).
TARGETS = (
    ("1", "UR5 `ik_all` ≥ 2× faster than the fastest of EAIK / ik-geo / py-ikgeo-kinematics, "
     "per call", "ratio", ("ur5", "offsetik_all:all"),
     ("ur5", ("eaik:all", "ikgeo:all", "pyikgeo:all")), 2.0),
    ("2", "UR5 `ik_all_batch` ≥ 2× EAIK's `IK_batched` rate on one thread", "ratio",
     ("ur5", "offsetik_batch:all"), ("ur5", ("eaik_batch:all",)), 2.0),
    ("3", "FANUC CRX-10iA `ik_all` ≥ 1.5× faster than crx_kinematics", "ratio",
     ("crx", "offsetik_all:all"), ("crx", ("crx:all",)), 1.5),
    ("4", "HSR-BR606 `ik_all` ≥ 2.5× faster than one RTB `ik_LM` cold solve", "ratio",
     ("hsr", "offsetik_all:all"), ("hsr", ("rtb_lm:cold",)), 2.5),
    ("5", "HSR `ik_all_batch` per pose ≥ 5× faster than one `ik_LM` cold solve", "ratio",
     ("hsr", "offsetik_batch:all"), ("hsr", ("rtb_lm:cold",)), 5.0),
    ("6", "HSR `ik_batch` (no q_ref) per pose ≥ 50× faster than one `ik_LM` cold solve",
     "ratio", ("hsr", "offsetik_batch:cold"), ("hsr", ("rtb_lm:cold",)), 50.0),
    ("7", "HSR `ik` cold ≥ 10× faster than `ik_LM` cold", "ratio", ("hsr", "offsetik:cold"),
     ("hsr", ("rtb_lm:cold",)), 10.0),
    ("8", "HSR `ik(T, q_ref)` (nearest proven) ≥ 1.5× faster than `ik_LM` warm", "ratio",
     ("hsr", "offsetik:warm"), ("hsr", ("rtb_lm:warm",)), 1.5),
    ("9", "HSR `ik(T, q_ref, nearest=False)` ≥ 3× faster than `ik_LM` warm", "ratio",
     ("hsr", "offsetik_fast:warm"), ("hsr", ("rtb_lm:warm",)), 3.0),
    ("9r", "(reference) HSR `ik(T, q_ref, nearest=False)` vs ikdh `solve_from_seed`", "ratio",
     ("hsr", "offsetik_fast:warm"), ("hsr", ("ikdh_seed:warm",)), None),
    ("10", "UR-class `ik_batch` (no q_ref) faster per pose than the HSR's", "faster",
     ("ur5", "offsetik_batch:cold"), ("hsr", ("offsetik_batch:cold",)), 1.0),
    ("11", "completeness unchanged (`scripts/check_completeness.py`)", "completeness", None,
     None, None),
    ("12", "answers bitwise equal between one-pose and batch calls", "bitwise", None, None,
     None),
)

#: A complete (every-solution) peer is a baseline when it finds every solution of the union
#: on at least this fraction of the poses ...
BASELINE_COMPLETE = 0.99
#: ... and returns a solution that fails the FK check on at most this fraction of them; a
#: one-solution peer when its answer passes the FK check within limits on this fraction.
BASELINE_WRONG = 0.01
BASELINE_SOLVED = 0.99
#: Poses per block in the target runs, and rounds of blocks.
BLOCK = 50
#: Whole-workload calls of each batch API per round (alternating with the other batch APIs).
BATCH_REPS = 5
#: The peers of ``--quick`` (the fast ones).
QUICK_PEERS = ("rtb_lm", "pinocchio", "eaik", "ikgeo", "pyikgeo", "ikdh", "crx")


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
    kin: "Context"                    # the arm: its independent FK and its limits


def make_workloads(args, ctx) -> list[Workload]:
    """The HSR-BR606's interleaved workloads (``--workloads``)."""
    rng = np.random.default_rng(args.seed)
    out = []
    if "random" in args.workloads:
        Q = rng.uniform(P.LOWER, P.UPPER, size=(args.poses, 6))
        G = Q + rng.uniform(-WARM_NOISE, WARM_NOISE, size=Q.shape)
        out.append(Workload("random", f"{args.poses} random in-limit poses", P.mdh_fk_batch(Q),
                            Q, G, None, False, ctx))
    if "ab" in args.workloads:
        qa, qb = np.radians(POSE_A_DEG), np.radians(POSE_B_DEG)
        Q = quintic(qa, qb, args.ab_points)
        out.append(Workload("ab", f"A→B joint-space quintic, {args.ab_points} points",
                            P.mdh_fk_batch(Q), Q, None, qa, True, ctx))
    if "rect" in args.workloads:
        q0 = np.radians(RECT_START_DEG)
        poses = rectangle(P.mdh_fk(q0))
        truth = np.full((len(poses), 6), np.nan)
        truth[0] = truth[-1] = q0
        out.append(Workload("rect", f"rectangle, {len(poses)} points", poses, truth, None, q0,
                            True, ctx))
    return out


def arm_workload(ctx, n: int, seed: int) -> Workload:
    """An arm's target-run workload: ``n`` configurations uniform within its limits (the CRX:
    0.1 rad inside its ±π, so that a warm guess stays near the truth in crx_kinematics'
    controller angles too), their poses by the arm's independent FK, and warm guesses."""
    rng = np.random.default_rng(seed)
    lo, hi = ctx.lower, ctx.upper
    if ctx.key == "crx":
        lo, hi = lo + 0.1, hi - 0.1
    Q = rng.uniform(lo, hi, size=(n, 6))
    G = Q + rng.uniform(-WARM_NOISE, WARM_NOISE, size=Q.shape)
    return Workload(ctx.key, f"{n} random in-limit poses of the {ctx.title}", ctx.fk_batch(Q),
                    Q, G, None, False, ctx)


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
             "pytracik", "ikpy", "ssik", "crx-kinematics", "eaik", "ik-geo",
             "py-ikgeo-kinematics", "ikdh"]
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
#: Configurations drawn (uniform in the middle 80 % of each joint's range) for the peers'
#: set-up checks, and their seed.
N_PROBES = 5
PROBE_SEED = 4242


class Context:
    """One arm, and what the adapters need to build themselves for it.

    ``fk_batch`` is the arm's forward kinematics independent of offsetik (the HSR-BR606: its
    MDH table; the UR5 and the CRX: their URDF read with the standard library by
    ``tests/_oracle.py``); it judges every answer of every solver.  ``axes``, ``points``
    and ``M`` are the joint lines and the tool pose at q = 0 by the same FK (the peers that
    take a product-of-exponentials or a DH model are built from them).
    """

    def __init__(self, key: str, title: str, arm, fk_batch, lines, lower, upper, *,
                 probe_q=None, crx=None, info=None, keep=None):
        self.key, self.title, self.arm = key, title, arm
        self.urdf_path = Path(arm.urdf_path)
        self.urdf_text = self.urdf_path.read_text()
        self.fk_batch = fk_batch
        self.axes, self.points, self.M = (np.asarray(x, dtype=float) for x in lines)
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.crx = crx
        self.info = dict(info or {})
        self._keep = keep  # e.g. the temporary folder of a generated URDF
        rng = np.random.default_rng(PROBE_SEED)
        mid, half = 0.5 * (self.lower + self.upper), 0.4 * (self.upper - self.lower)
        self.probe_qs = list(rng.uniform(mid - half, mid + half, size=(N_PROBES, 6)))
        self.probe_q = self.probe_qs[0] if probe_q is None else np.asarray(probe_q, dtype=float)
        self.probe = self.fk(self.probe_q)
        self.probes = [self.fk(q) for q in self.probe_qs]

    def fk(self, q) -> np.ndarray:
        """The independent FK of one configuration (4, 4)."""
        return self.fk_batch(np.asarray(q, dtype=float).reshape(1, 6))[0]

    def fk_ok(self, q, T) -> bool:
        """Whether ``q`` reproduces the pose ``T`` (position and orientation tolerances)."""
        if q is None or np.shape(q) != (6,) or not np.all(np.isfinite(q)):
            return False
        pe, oe = P.pose_errors(T, self.fk(q))
        return bool(pe < POS_TOL and oe < ORI_TOL)

    def in_limits(self, Q: np.ndarray) -> np.ndarray:
        return (np.all(Q >= self.lower - LIMIT_TOL, axis=-1)
                & np.all(Q <= self.upper + LIMIT_TOL, axis=-1))

    def to_limits(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each joint of each row moved by whole turns to the lowest value ≥ its lower limit;
        returns the rows and whether each is then within the limits."""
        Q = np.asarray(Q, dtype=float).reshape(-1, 6)
        k = np.ceil((self.lower - LIMIT_TOL - Q) / (2 * math.pi))
        Q2 = Q + 2 * math.pi * k
        return Q2, np.all(Q2 <= self.upper + LIMIT_TOL, axis=1) & np.all(np.isfinite(Q2), axis=1)


def chain_lines(chain):
    """Joint axes (6, 3), a point on each (6, 3) and the tool pose (4, 4) at q = 0 of a
    ``tests/_oracle.py`` chain, in its base frame."""
    F, T = chain.frames(np.zeros(6))
    axes = np.array([F[i][0, :3, :3] @ chain.axes[i] for i in range(6)])
    points = np.array([F[i][0, :3, 3] for i in range(6)])
    return axes, points, T[0]


def make_contexts(args, log) -> tuple[dict, dict]:
    """The arms: {key: Context} for those that could be built, {key: reason} for the others.
    The HSR-BR606 is always built (its interleaved workloads need it)."""
    import offsetik

    out, skipped = {}, {}
    arm = offsetik.load("hsr_br606")
    rng = np.random.default_rng(args.seed + 1)
    gap = max(float(np.abs(arm.fk(q) - P.mdh_fk(q)).max())
              for q in rng.uniform(P.LOWER, P.UPPER, (50, 6)))
    out["hsr"] = Context("hsr", "HSR-BR606", arm, P.mdh_fk_batch, P.zero_axes(), P.LOWER,
                         P.UPPER, probe_q=np.radians([10.0, 80.0, -20.0, 15.0, 30.0, -40.0]),
                         info={"fk": "the MDH table of the paper (numpy)", "fk_gap": gap})
    if "ur5" in args.arms:
        arm = offsetik.load("ur5")
        chain = O.Chain.from_urdf(arm.urdf_path, tip=arm.tip)
        Q = rng.uniform(chain.lower, chain.upper, (50, 6))
        gap = float(np.abs(arm.fk_batch(Q) - chain.fk(Q)).max())
        out["ur5"] = Context("ur5", "UR5", arm, chain.fk, chain_lines(chain), chain.lower,
                             chain.upper, info={"fk": "its URDF (example-robot-data's "
                                                "ur5_robot.urdf) read by tests/_oracle.py",
                                                "fk_gap": gap})
    if "crx" in args.arms:
        try:
            crx = P.CRX("crx10ia")
        except P.Unavailable as exc:
            skipped["crx"] = str(exc)
            return out, skipped
        worst = crx.check(np.random.default_rng(args.seed + 5))
        if worst > 1e-9:
            skipped["crx"] = f"could not rebuild crx_kinematics' arm (FK differs by {worst:.3g} m)"
            return out, skipped
        tmp = tempfile.TemporaryDirectory(prefix="offsetik-bench-")
        path = Path(tmp.name) / "crx10ia.urdf"
        path.write_text(crx.urdf())
        arm = offsetik.Arm.from_urdf(path, tip="tool0")
        chain = O.Chain.from_urdf(path, tip="tool0")
        Q = rng.uniform(-math.pi, math.pi, (50, 6))
        gap = max(float(np.abs(chain.fk(q) - crx.fk(q)).max()) for q in Q)
        gap_ours = float(np.abs(arm.fk_batch(Q) - chain.fk(Q)).max())
        out["crx"] = Context("crx", "FANUC CRX-10iA", arm, chain.fk, chain_lines(chain),
                             chain.lower, chain.upper, crx=crx, keep=tmp,
                             info={"fk": "its generated URDF read by tests/_oracle.py, checked "
                                   "against crx_kinematics' own fk", "fk_check_m": worst,
                                   "urdf_vs_crx_m": gap, "fk_gap": gap_ours,
                                   "version": version_of("crx-kinematics")})
    return out, skipped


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
    times_inter: list = field(default_factory=list)  # target runs: the interleaved timings
    first: dict = field(default_factory=dict)      # offsetik, target runs: round-0 raw answers
    raw_batch: object = None                       # batch jobs: the first call's raw answer

    @property
    def key(self) -> str:
        return self.entry.key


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
    if job.mode == "warm" and wl.trajectory and wl.kin.fk_ok(got, wl.poses[i]):
        job.prev = np.asarray(got, dtype=float)


def record_error(job: Job, i: int, exc: BaseException) -> None:
    """A call that raised: a failed answer with the exception's text."""
    job.errors.append((i, f"{type(exc).__name__}: {exc}"))
    job.times.append(float("nan"))
    job.idx.append(i)
    job.q.append(None if job.mode != "all" else [])
    job.claimed.append(False)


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
                        record_error(job, i, exc)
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


def call_collected(fn, a):
    """One timed call of ``fn(*a)`` after a collection, with the collector off:
    (result, nanoseconds)."""
    gc.collect()
    gc.disable()
    try:
        return call_timed(fn, a, 1)
    finally:
        gc.enable()


def timed_repeats(fn, a, repeat: int):
    """``repeat`` calls of :func:`call_collected`; yields (result, nanoseconds)."""
    for _ in range(repeat):
        yield call_collected(fn, a)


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


def _fatal(exc: BaseException) -> bool:
    return isinstance(exc, (KeyboardInterrupt, SystemExit, GeneratorExit))


def run_batches(wl: Workload, jobs: list[Job], args, log=None):
    """Every batch job on all poses of ``wl``: one call each in turn (the order rotated per
    turn), ``args.batch_reps`` turns per round, ``args.repeat`` rounds, after one warm-up call
    each; each call after a collection and with the collector off.  A sample is the call's
    time ÷ N (per pose); the answers of each job's first timed call are recorded."""
    n = len(wl.poses)
    calls = {}
    for job in jobs:
        try:
            fn, a = job.entry.bind(job.mode, wl.poses, wl.guesses, None)
            fn(*a)  # warm-up
            calls[id(job)] = (fn, a)
        except BaseException as exc:  # noqa: BLE001  (a peer's crash is a result)
            if _fatal(exc):
                raise
            job.errors.append((-1, f"{type(exc).__name__}: {exc}"))
    live = [job for job in jobs if id(job) in calls]
    turn = 0
    for _ in range(args.repeat):
        for _ in range(args.batch_reps):
            k = turn % len(live) if live else 0
            turn += 1
            for job in live[k:] + live[:k]:
                raw, ns = call_collected(*calls[id(job)])
                job.times.append(ns / n)
                if job.raw_batch is None:
                    job.raw_batch = raw
                    for i, (got, claimed) in enumerate(job.entry.extract_batch(raw, n, job.mode)):
                        job.idx.append(i)
                        job.q.append(got)
                        job.claimed.append(bool(claimed))
    if log:
        log(f"  {wl.name}: {len(live)} batch API(s), {turn} turn(s) of one call each")


# ----------------------------------------------------------------------------- statistics
def wrap(x):
    return (np.asarray(x) + math.pi) % (2 * math.pi) - math.pi


def same_config(a, b, tol=SAME_TOL) -> bool:
    return bool(np.max(np.abs(wrap(np.asarray(a) - np.asarray(b)))) < tol)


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
        pe[finite], oe[finite] = P.pose_errors(wl.poses[idx[finite]],
                                               wl.kin.fk_batch(Q[finite]))
    ok = (pe < POS_TOL) & (oe < ORI_TOL)
    lim = ok & wl.kin.in_limits(np.nan_to_num(Q, nan=1e9))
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
    st["slowest"] = []
    if len(job.times) == len(idx):  # (a batch job times whole calls, not poses)
        order = np.argsort(np.nan_to_num(np.asarray(job.times, float), nan=-1))[::-1][:3]
        st["slowest"] = [(int(idx[k]), float(job.times[k]) / 1e3) for k in order if len(idx)]
    return st


def judge_solutions(job: Job, wl: Workload) -> list:
    """Per answer of an every-solution job: (pose, returned, distinct good solutions, wrong,
    outside).  *good*: reproduces the pose by the arm's independent FK and is within the
    limits (for a peer that does not apply them, after whole-turn shifts into them);
    *wrong*: fails the FK check; *outside*: reproduces the pose but has no in-limit
    equivalent.  Every FK of a job is one batched call."""
    kin = wl.kin
    flat, owner = [], []
    for k, qs in enumerate(job.q):
        for q in qs or []:
            q = np.asarray(q, dtype=float)
            if q.shape == (6,):
                flat.append(q)
                owner.append(k)
    Q = np.array(flat, dtype=float).reshape(-1, 6)
    owner = np.asarray(owner, dtype=int)
    ok = np.zeros(len(Q), dtype=bool)
    finite = np.all(np.isfinite(Q), axis=1)
    if finite.any():
        idx = np.asarray(job.idx, dtype=int)[owner[finite]]
        pe, oe = P.pose_errors(wl.poses[idx], kin.fk_batch(Q[finite]))
        ok[finite] = (pe < POS_TOL) & (oe < ORI_TOL)
    if job.entry.applies_limits:
        Qs, inside = Q, kin.in_limits(Q)
    else:
        Qs, inside = kin.to_limits(Q)
    rows = []
    cursor = 0
    per = np.bincount(owner, minlength=len(job.q))
    for k, (i, qs) in enumerate(zip(job.idx, job.q)):
        nret = len(qs or [])
        m = int(per[k])
        sl = slice(cursor, cursor + m)
        cursor += m
        good, wrong, outside = [], int(nret - m), 0  # malformed answers count as wrong
        for q, g, lim in zip(Qs[sl], ok[sl], inside[sl]):
            if not g:
                wrong += 1
            elif not lim:
                outside += 1
            elif not any(same_config(q, x) for x in good):
                good.append(q)
        rows.append((i, nret, good, wrong, outside))
    return rows


def all_stats(jobs: list[Job], wl: Workload) -> dict[str, dict]:
    """Statistics of the every-solution entries, with completeness against the union of
    what all of them found (every solution verified by the arm's FK, within limits)."""
    n = len(wl.poses)
    union: list[list] = [[] for _ in range(n)]
    per_job = {}
    for job in jobs:
        rows = judge_solutions(job, wl)
        for i, _, good, _, _ in rows:
            for g in good:
                if not any(same_config(g, u) for u in union[i]):
                    union[i].append(g)
        per_job[job.key] = rows
    out = {}
    for job in jobs:
        rows = per_job[job.key]
        complete = []
        counts = []
        wrong_total = outside_total = 0
        wrong_poses = set()
        truth_found = []
        missing = []
        for i, nret, good, wrong, outside in rows:
            found = sum(1 for u in union[i] if any(same_config(u, g) for g in good))
            complete.append(found == len(union[i]))
            if found < len(union[i]):
                missing.append(i)
            counts.append(len(good))
            wrong_total += wrong
            outside_total += outside
            if wrong:
                wrong_poses.add(i)
            if wl.truth is not None and np.all(np.isfinite(wl.truth[i])):
                truth_found.append(any(same_config(wl.truth[i], g, TRUTH_TOL) for g in good))
        st = time_stats(job.times)
        n_poses = len(set(i for i, *_ in rows))
        st.update({
            "n_poses": n_poses,
            "samples": len(job.times),
            "reps": job.reps,
            "mean_solutions": float(np.mean(counts)) if counts else float("nan"),
            "total_solutions": int(np.sum(counts)),
            "max_solutions": int(np.max(counts)) if counts else 0,
            "bad_solutions": int(wrong_total + outside_total),
            "wrong_solutions": int(wrong_total),
            "outside_solutions": int(outside_total),
            "wrong_poses": len(wrong_poses),
            "wrong_fraction": len(wrong_poses) / n_poses if n_poses else float("nan"),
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
                     "total": int(np.sum(union_sizes)),
                     "hist": {str(k): int(v) for k, v in
                              zip(*np.unique(union_sizes, return_counts=True))}}
    return out


def path_stats(job: Job, wl: Workload) -> dict:
    st = time_stats(job.times)
    Qs = job.q
    ok_all, lim_all, on_all, steps = [], [], [], []
    for Q in Qs:
        pe, oe = P.pose_errors(wl.poses, wl.kin.fk_batch(Q))
        ok = (pe < POS_TOL) & (oe < ORI_TOL)
        lim = ok & wl.kin.in_limits(Q)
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
        if not cls.ours and (cls.group or cls.key) not in wanted:
            continue
        if ctx.key not in cls.arms:
            continue
        e = cls()
        t0 = time.perf_counter()
        base = {"key": e.key, "label": e.label, "library": e.library, "version": e.version(),
                "note": e.note, "arm": ctx.key}
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                e.setup(ctx)
        except P.Unavailable as exc:
            status.append({**base, "ok": False, "reason": str(exc),
                           "solver": getattr(e, "solver_name", "")})
            log(f"  {ctx.key}: {e.label}: unavailable: {exc}")
            continue
        except (KeyboardInterrupt, SystemExit):
            raise
        except BaseException as exc:  # noqa: BLE001  (a peer that does not run is a result;
            # a Rust panic is a BaseException)
            status.append({**base, "ok": False,
                           "reason": f"setup failed: {type(exc).__name__}: {exc}"})
            log(f"  {ctx.key}: {e.label}: setup failed: {type(exc).__name__}: {exc}")
            continue
        dt = time.perf_counter() - t0
        status.append({**base, "ok": True, "setup_s": dt, "mode_labels": dict(e.mode_labels),
                       "solver": getattr(e, "solver_name", "")})
        log(f"  {ctx.key}: {e.label}: ready ({dt:.1f} s)")
        ready.append(e)
    return ready, status


def run_all(args, ctx, entries, log):
    """The HSR-BR606's interleaved workloads with every solver that runs on it."""
    results = {}
    for wl in make_workloads(args, ctx):
        log(f"workload {wl.name}: {wl.title}")
        n = len(wl.poses)
        jobs = []
        for e in entries:
            if e.kind in ("one", "all"):
                for mode in e.modes:
                    if wl.name == "rect" and e.key == "ssik_urdf":
                        continue
                    jobs.append(Job(e, mode, evenly(n, slow_cap(e, args))))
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
                    if (wl.trajectory and mode == "warm") or mode == "fast" or not e.ours:
                        continue  # the other batch rows are in the target runs
                    job = Job(e, mode, np.ones(n, bool))
                    run_batches(wl, [job], args)
                    if job.errors:
                        res["rows"][f"{e.key}:{mode}"] = {"error": job.errors[0][1]}
                    elif mode == "all":
                        alls.append(job)  # judged with the others, below
                    else:
                        res["rows"][f"{e.key}:{mode}"] = one_stats(job, wl)
        if alls:
            # completeness of every all-solutions entry against the union of all of them
            for k, st in all_stats(alls, wl).items():
                res["rows"][f"{k}:all" if not k.startswith("_") else k] = st
        results[wl.name] = res
    return results


# ----------------------------------------------------------------------------- target runs
#: Seed offsets of the arms' target workloads.
ARM_SEEDS = {"hsr": 101, "ur5": 102, "crx": 103}


def slow_cap(e, args) -> int | None:
    """Poses at most for a slow peer (its own cap and ``--max-slow``), None for the others."""
    return None if e.max_n is None else min(e.max_n, args.max_slow)


def target_jobs(entries, wl: Workload, args) -> tuple[list[Job], list[Job]]:
    """The jobs of an arm's target run: (per-pose calls, batch calls)."""
    n = len(wl.poses)
    one, batch = [], []
    for e in entries:
        if not e.in_targets:
            continue
        for mode in e.modes:
            if e.kind in ("one", "all"):
                one.append(Job(e, mode, evenly(n, slow_cap(e, args))))
            elif e.kind == "batch":
                batch.append(Job(e, mode, np.ones(n, bool)))
    return one, batch


def run_timed(wl: Workload, jobs: list[Job], args, block: int, keep: bool, log, what: str):
    """Time every job on the poses of ``wl`` in alternating blocks of ``block`` poses.

    For each block, each job in turn (the order rotated per block and per round) makes its
    calls on the block's poses in a row, so its code and data are in the caches as in an
    application that calls one solver many times (docs/benchmarks_cache.md); ``args.repeat``
    rounds.  ``block`` = 1 is the interleaved loop (every solver in turn on each pose).  The
    calls' arguments are built before the timing; only the library call is timed, once per
    sample.  With ``keep`` the answers are recorded (:func:`record`; round 0's raw answers
    of offsetik in ``job.first``) and the times go to ``job.times``; without, the times go
    to ``job.times_inter`` only.
    """
    n = len(wl.poses)
    rng = np.random.default_rng(args.seed + 17)
    bound = [{int(i): job.entry.bind(job.mode, wl.poses[i], guess_for(job, wl, i), rng)
              for i in np.flatnonzero(job.include)} for job in jobs]
    for b in bound:  # warm-up, not recorded
        for i in list(b)[: args.warmup]:
            fn, a = b[i]
            try:
                fn(*a)
            except BaseException as exc:  # noqa: BLE001  (reported in the timed loop)
                if _fatal(exc):
                    raise
    t_start = time.perf_counter()
    nblocks = math.ceil(n / block)
    gc_was = gc.isenabled()
    gc.disable()
    try:
        for r in range(args.repeat):
            for bi in range(nblocks):
                poses = range(bi * block, min(n, (bi + 1) * block))
                k = (bi + r) % len(jobs) if jobs else 0
                for j in list(range(k, len(jobs))) + list(range(k)):
                    job, b = jobs[j], bound[j]
                    for i in poses:
                        call = b.get(i)
                        if call is None:
                            continue
                        fn, a = call
                        try:
                            t0 = time.perf_counter_ns()
                            raw = fn(*a)
                            ns = time.perf_counter_ns() - t0
                        except BaseException as exc:  # noqa: BLE001  (a crash is a result)
                            if _fatal(exc):
                                raise
                            if keep:
                                record_error(job, i, exc)
                            continue
                        if not keep:
                            job.times_inter.append(ns)
                            continue
                        record(job, wl, i, raw, ns)
                        if r == 0 and job.entry.ours:
                            job.first[i] = raw
                if block > 1 or bi % 25 == 24:
                    gc.collect()
                done = (bi + 1) * block
                if done // 500 != (done - block) // 500 or bi == nblocks - 1:
                    log(f"  {wl.name} ({what}): round {r + 1}/{args.repeat}, pose "
                        f"{min(n, done)}/{n}, {time.perf_counter() - t_start:.0f} s")
    finally:
        if gc_was:
            gc.enable()


def qualifies(st: dict, mode: str) -> dict:
    """Whether a peer's row can be a baseline: its answers verified (see BASELINE_*)."""
    if "median_us" not in st or not np.isfinite(st["median_us"]):
        return {"ok": False, "why": "no timing"}
    if mode == "all":
        ok = st["complete"] >= BASELINE_COMPLETE and st["wrong_fraction"] <= BASELINE_WRONG
        why = (f"complete on {fmt_pct(st['complete'])} of poses, a wrong solution on "
               f"{fmt_pct(st['wrong_fraction'])}")
    else:
        ok = st["in_limits"] >= BASELINE_SOLVED
        why = f"solved within limits {fmt_pct(st['in_limits'])}"
    return {"ok": bool(ok), "why": why}


#: The one-pose calls and the batch calls whose answers must be bitwise equal.
EQUAL_PAIRS = (
    ("`ik(T)` / `ik_batch(P)`", "offsetik:cold", "offsetik_batch:cold"),
    ("`ik(T, q_ref)` / `ik_batch(P, Q_ref)`", "offsetik:warm", "offsetik_batch:warm"),
    ("`nearest=False`", "offsetik_fast:warm", "offsetik_batch:fast"),
    ("`ik_all(T)` / `ik_all_batch(P)`", "offsetik_all:all", "offsetik_batch:all"),
)


def _bits(a) -> bytes:
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).tobytes()


def bitwise_equality(wl: Workload, jobs: list[Job]) -> dict:
    """Per pair of EQUAL_PAIRS: on how many poses the one-pose call's answer (round 0 of the
    target run) and the batch call's differ in any bit of q (or of any solution, or in their
    number) or in the success flag."""
    by = {f"{j.key}:{j.mode}": j for j in jobs}
    out = {}
    for name, one_key, batch_key in EQUAL_PAIRS:
        one, bat = by.get(one_key), by.get(batch_key)
        if one is None or bat is None or bat.raw_batch is None or not one.first:
            out[name] = {"ok": False, "reason": "not run"}
            continue
        raw = bat.raw_batch
        bad = []
        for i, r in sorted(one.first.items()):
            if one.mode == "all":
                same = _bits([x.q for x in r]) == _bits(raw.solutions_for(i))
            else:
                same = (_bits(r.q) == _bits(raw.q[i])) and bool(r.success) == bool(raw.success[i])
            if not same:
                bad.append(int(i))
        out[name] = {"ok": True, "poses": len(one.first), "mismatches": len(bad),
                     "first": bad[:10]}
    return out


def run_arm(args, ctx, entries, log) -> dict:
    """An arm's target run: every target solver in alternating blocks (the figures of the
    targets), the same calls interleaved (reference), the batch APIs, then correctness."""
    wl = arm_workload(ctx, args.arm_poses, args.seed + ARM_SEEDS[ctx.key])
    one, batch = target_jobs(entries, wl, args)
    log(f"arm {ctx.key}: {wl.title}; {len(one)} per-pose and {len(batch)} batch job(s)")
    run_timed(wl, one, args, args.block, True, log, f"blocks of {args.block}")
    run_timed(wl, one, args, 1, False, log, "interleaved")
    run_batches(wl, batch, args, log)
    rows = {}
    for job in one + batch:
        key = f"{job.key}:{job.mode}"
        if job.errors and job.entry.kind == "batch" and job.raw_batch is None:
            rows[key] = {"error": job.errors[0][1]}
        elif job.mode != "all":
            rows[key] = one_stats(job, wl)
    alls = [j for j in one + batch if j.mode == "all" and not (j.entry.kind == "batch"
                                                               and j.raw_batch is None)]
    if alls:
        for k, st in all_stats(alls, wl).items():
            rows[f"{k}:all" if not k.startswith("_") else k] = st
    for job in one + batch:
        st = rows.get(f"{job.key}:{job.mode}")
        if st is None or "error" in st:
            continue
        st["interleaved_us"] = (time_stats(job.times_inter)["median_us"] if job.times_inter
                                else None)
        st["batch"] = job.entry.kind == "batch"
        st["baseline"] = qualifies(st, job.mode)
    return {"ok": True, "title": ctx.title, "poses": len(wl.poses), "block": args.block,
            "rounds": args.repeat, "info": ctx.info, "rows": rows,
            "equality": bitwise_equality(wl, one + batch)}


def run_completeness(args, log) -> dict:
    """``scripts/check_completeness.py`` on the HSR-BR606 and the UR5 (``--completeness``
    poses each)."""
    if args.completeness <= 0:
        return {"ok": False, "reason": "not run (`--completeness 0`)"}
    import check_completeness as C

    out = {"ok": True, "n": args.completeness, "robots": {}}
    with tempfile.TemporaryDirectory() as d:
        for name in ("hsr", "ur5"):
            t0 = time.perf_counter()
            log(f"completeness: {name}, {args.completeness} poses")
            res = C.check(name, args.completeness, args.seed, Path(d))
            odd_more = sum(1 for _, a, b in res["odd"] if b > a)
            out["robots"][name] = {
                "n": res["n"], "missed": len(res["missed"]), "bad": len(res["bad"]),
                "ik_fail": len(res["ik_fail"]), "inconsistent": len(res["inconsistent"]),
                "odd": len(res["odd"]), "odd_oracle_more": odd_more, "worst": res["worst"],
                "wall_s": time.perf_counter() - t0,
                "passed": not (res["missed"] or res["bad"] or res["ik_fail"]
                               or res["inconsistent"] or odd_more),
                "markdown": res["markdown"]}
    return out


def evaluate_targets(arms: dict, completeness: dict) -> list[dict]:
    """Each row of TARGETS: the figures, the ratio in blocks and interleaved, and the verdict."""
    out = []
    for num, text, kind, ours, peer, need in TARGETS:
        d = {"target": num, "text": text, "kind": kind, "needed": need}
        if kind == "completeness":
            if not completeness.get("ok"):
                d.update(verdict="not measured", note=completeness.get("reason", ""))
            else:
                robots = completeness["robots"]
                met = all(r["passed"] for r in robots.values())
                d.update(met=met, verdict="met" if met else "missed", note="; ".join(
                    f"{k}: {r['n']} poses, generating configuration missed {r['missed']}, "
                    f"wrong/out-of-limit results {r['bad']}, `ik` failed {r['ik_fail']}, "
                    f"unlimited-copy inconsistencies {r['inconsistent']}, odd counts "
                    f"{r['odd']} (oracle finds more on {r['odd_oracle_more']})"
                    for k, r in robots.items()))
            out.append(d)
            continue
        if kind == "bitwise":
            parts, met, measured = [], True, False
            for key, a in arms.items():
                for name, e in a.get("equality", {}).items():
                    if not e.get("ok"):
                        continue
                    measured = True
                    met &= e["mismatches"] == 0
                    parts.append(f"{key} {name}: {e['mismatches']}/{e['poses']} differ")
            d.update(met=met if measured else None,
                     verdict=("met" if met else "missed") if measured else "not measured",
                     note="; ".join(parts))
            out.append(d)
            continue
        (arm_o, row_o), (arm_p, rows_p) = ours, peer
        A, B = arms.get(arm_o, {}), arms.get(arm_p, {})
        o = A.get("rows", {}).get(row_o) if A.get("ok") else None
        if not o or "median_us" not in o:
            d.update(verdict="not measured", note=f"{arm_o} {row_o} not run")
            out.append(d)
            continue
        cands = [(r, B["rows"][r]) for r in rows_p
                 if B.get("ok") and r in B["rows"] and "median_us" in B["rows"][r]]
        if kind == "faster":
            good = cands
        else:
            good = [(r, st) for r, st in cands if st["baseline"]["ok"]]
        excluded = [f"{r} ({st['baseline']['why']})" for r, st in cands if (r, st) not in good]
        missing = [r for r in rows_p if r not in dict(cands)]
        if not good:
            d.update(verdict="not measured", ours_us=o["median_us"], note="no baseline: "
                     + "; ".join(excluded + [f"{arm_p} {r} not run" for r in missing]))
            out.append(d)
            continue
        best_row, p = min(good, key=lambda t: t[1]["median_us"])
        r_blocks = p["median_us"] / o["median_us"]
        o_inter = o.get("interleaved_us") or o["median_us"]  # a batch call has no interleaving
        r_inter = (p["interleaved_us"] or p["median_us"]) / o_inter
        if row_o.endswith(":all"):
            ours_ok, ours_why = o["complete"] == 1.0 and o["wrong_solutions"] == 0, \
                f"offsetik complete on {fmt_pct(o['complete'])}, {o['wrong_solutions']} wrong"
        else:
            ours_ok, ours_why = o["in_limits"] == 1.0, \
                f"offsetik solved within limits {fmt_pct(o['in_limits'])}"
        notes = [ours_why]
        for who, st in (("offsetik", o), (best_row.split(":")[0], p)):
            if st.get("batch"):
                notes.append(f"{who} {1e6 / st['median_us']:,.0f} poses/s")
        if row_o.endswith(":all") and best_row.endswith(":all"):
            notes.append(f"solutions found: offsetik {o['total_solutions']}, "
                         f"{best_row.split(':')[0]} {p['total_solutions']} (union "
                         f"{B['rows']['_union']['total']})")
        if excluded:
            notes.append("not a baseline: " + "; ".join(excluded))
        if missing:
            notes.append(f"not run on the {arm_p}: " + ", ".join(missing))
        if need is None:
            met, verdict = None, "reference"
        else:
            met = (r_blocks > need if kind == "faster" else r_blocks >= need) and ours_ok
            verdict = "met" if met else "missed"
        d.update(arm=arm_o, ours_row=row_o, ours_us=o["median_us"], ours_inter_us=o_inter,
                 peer_arm=arm_p, peer_row=best_row, peer_us=p["median_us"],
                 peer_inter_us=p["interleaved_us"] or p["median_us"], measured=r_blocks,
                 ratio_interleaved=r_inter, met=met, verdict=verdict, ours_ok=ours_ok,
                 note="; ".join(notes))
        out.append(d)
    return out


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


def ref_row(key: str, mode: str, batch: bool) -> str:
    """The offsetik row a row's ratio is taken against."""
    return f"offsetik_batch:{mode}" if batch else MODE_REF.get(mode, "")


def answers_text(st: dict, mode: str, union: dict) -> str:
    if mode == "all":
        return (f"{st['mean_solutions']:.2f}/pose ({st['total_solutions']} of the union's "
                f"{union.get('total', '—')}), complete {fmt_pct(st['complete'])}, wrong "
                f"{st['wrong_solutions']}, outside limits {st['outside_solutions']}")
    return (f"FK ok {fmt_pct(st['fk_ok'])}, in limits {fmt_pct(st['in_limits'])}, on truth "
            f"{fmt_pct(st['on_truth'])}")


def render_targets(a, targets, status) -> None:
    a("## Issue 19's targets (one run; alternating blocks)")
    a("")
    a("Each row's **ratio** = the baseline's median ÷ offsetik's median per call (batch APIs: "
      "per pose), both timed in alternating blocks in the same process; above 1 means "
      "offsetik is faster. *interleaved*: the same ratio from the interleaved pass (for a "
      "batch API its one-call figure). The baseline of a row with several candidates is the "
      "fastest whose answers were verified (see *not a baseline* in the notes).")
    a("")
    a("| # | target | offsetik | baseline | ratio | ratio, interleaved | needed | verdict | "
      "notes |")
    a("|---|---|---|---|---|---|---|---|---|")
    for t in targets:
        need = t["needed"]
        needed = ("—" if need is None else
                  (f"> {need:g}×" if t["kind"] == "faster" else f"≥ {need:g}×"))
        verdict = {"met": "**met**", "missed": "**missed**"}.get(t["verdict"], t["verdict"])
        if "measured" not in t:
            ours = f"{fmt_us(t['ours_us'])} µs" if t.get("ours_us") else "—"
            a(f"| {t['target']} | {t['text']} | {ours} | — | — | — | {needed} | {verdict} | "
              f"{t.get('note', '')} |")
            continue
        k, _, m = t["peer_row"].partition(":")
        peer = f"{label_of(status, k, m)} ({t['peer_arm']}) {fmt_us(t['peer_us'])} µs"
        a(f"| {t['target']} | {t['text']} | {fmt_us(t['ours_us'])} µs | {peer} | "
          f"{fmt_ratio(t['measured'])} | {fmt_ratio(t['ratio_interleaved'])} | {needed} | "
          f"{verdict} | {t['note']} |")
    a("")


def render_arm(a, key: str, A: dict, status) -> None:
    a(f"## Arm `{key}`: {A['title']}, {A['poses']} random in-limit poses")
    a("")
    info = A["info"]
    if key == "crx":
        a("crx_kinematics solves only the FANUC CRX family (four link dimensions, controller "
          "degrees with the J2/J3 coupling). offsetik and the other peers load the same arm "
          "from a URDF generated from crx's dimensions (joint limits ±π); that chain's FK "
          f"equals crx's `fk` to {info['urdf_vs_crx_m']:.1e} m (the numpy rebuild to "
          f"{info['fk_check_m']:.1e} m) and offsetik's to {info['fk_gap']:.1e} m. Poses are "
          "drawn 0.1 rad inside ±π so that a warm guess is near the truth in both libraries' "
          "angles.")
    else:
        a(f"Answers are judged by {info['fk']} (offsetik's FK differs from it by at most "
          f"{info['fk_gap']:.1e}).")
    a("")
    a(f"Alternating blocks of {A['block']} poses × {A['rounds']} round(s); medians over all "
      "calls. *interleaved*: the same calls, every solver in turn on each pose. Batch APIs: "
      "one call over all poses, alternating, time ÷ N. *ratio*: median ÷ offsetik's for the "
      "same mode (batch rows: ÷ offsetik's batch API).")
    a("")
    rows = A["rows"]
    u = rows.get("_union", {})
    if u:
        a(f"Union of every verified in-limit solution found by any solver: {u['mean']:.2f} per "
          f"pose, at most {u['max']}, {u['empty']} poses with none; histogram {u['hist']}.")
        a("")
    a("| solver | mode | poses | median µs | p99 µs | median µs, interleaved | ratio | answers "
      "| baseline |")
    a("|---|---|---|---|---|---|---|---|---|")
    for rk, st in rows.items():
        if rk.startswith("_"):
            continue
        k, _, m = rk.partition(":")
        lab = label_of(status, k, m)
        if "error" in st:
            a(f"| {lab} | {m} | — | — | — | — | — | error: {st['error']} | |")
            continue
        ref = rows.get(ref_row(k, m, st.get("batch")))
        rat = st["median_us"] / ref["median_us"] if ref and "median_us" in ref else None
        base = "—" if k.startswith("offsetik") else (
            "yes" if st["baseline"]["ok"] else f"no: {st['baseline']['why']}")
        a(f"| {lab} | {m} | {st['n_poses']} | {fmt_us(st['median_us'])} | "
          f"{fmt_us(st['p99_us'])} | {fmt_us(st.get('interleaved_us'))} | {fmt_ratio(rat)} | "
          f"{answers_text(st, m, u)} | {base} |")
    a("")
    eq = A.get("equality", {})
    if eq:
        a("One-pose calls (round 0 above) against the batch call on the same poses, "
          "bitwise (every bit of every q, the number of solutions, the success flag):")
        a("")
        a("| calls | poses | poses that differ |")
        a("|---|---|---|")
        for name, e in eq.items():
            if not e.get("ok"):
                a(f"| {name} | — | {e.get('reason', 'not run')} |")
            else:
                first = f" (first: {e['first']})" if e["mismatches"] else ""
                a(f"| {name} | {e['poses']} | {e['mismatches']}{first} |")
        a("")


def render_completeness(a, comp: dict) -> None:
    a("## Completeness (`scripts/check_completeness.py`)")
    a("")
    if not comp.get("ok"):
        a(comp.get("reason", "not run") + ".")
        a("")
        return
    for name, r in comp["robots"].items():
        a(r["markdown"].replace("\n## ", "\n### ").replace("## ", "### ", 1).rstrip())
        a("")
        a(f"(wall time {r['wall_s']:.1f} s; {'passed' if r['passed'] else '**failed**'})")
        a("")


def render(info, args, status, results, arms, skipped, completeness, targets) -> str:
    L = []
    a = L.append
    a("# offsetik benchmark: HSR-BR606, UR5 and FANUC CRX-10iA inverse kinematics")
    a("")
    a(f"Generated by `{info['command']}` on {info['date']} (offsetik at git {info['git']}). "
      "Regenerate with `python scripts/bench.py --out docs/benchmarks.md --json "
      "docs/benchmarks.json` (peers: `pip install -e \".[bench]\"`); `--quick` for a smoke run.")
    a("")
    a(f"* **Machine**: {info['platform']}; CPU {info['cpu']}; {info['cores']} cores "
      f"({info['cores_usable']} usable); shared and noisy, so read medians, not single numbers.")
    a(f"* **Python** {info['python']} ({info['implementation']}); packages: "
      + ", ".join(f"{k} {v}" for k, v in info["packages"].items()) + ".")
    if info["openblas_env"]:
        a(f"* Environment: {', '.join(f'{k}={v}' for k, v in info['openblas_env'].items())} "
          "(left as set).")
    a(f"* **Settings**: seed {args.seed}, {args.repeat} round(s); target runs: "
      f"{args.arm_poses} poses per arm ({', '.join(arms) or 'none'}), blocks of {args.block} "
      f"poses, batch APIs {args.batch_reps} call(s) per round, slow peers on at most "
      f"{args.max_slow} poses; HSR-BR606 workloads ({', '.join(args.workloads)}): "
      f"{args.poses} random poses, warm-up {args.warmup} poses per solver and mode, calls "
      f"under {SHORT_CALL_NS / 1e3:.0f} µs timed in batches of repeated calls."
      + (" Arms not run: " + "; ".join(f"{k} ({v})" for k, v in skipped.items()) + "."
         if skipped else ""))
    a(f"* **Success** is judged by each arm's own FK, independent of offsetik and of every "
      f"peer (the HSR-BR606: the paper's MDH table, max difference from the URDF/Pinocchio "
      f"FK {info['fk_gap']:.1e}; the UR5 and the CRX: their URDF read with the standard "
      f"library by `tests/_oracle.py`): position error < {POS_TOL:g} m and orientation "
      f"error < {ORI_TOL:g} rad. *in limits*: also every joint within its limit (± "
      f"{LIMIT_TOL:g} rad; the every-solution answers of a peer that ignores the limits are "
      f"first moved by whole turns into them). *on truth*: the answer is the configuration "
      f"that generated the pose (every joint within {TRUTH_TOL:g} rad mod 2π). *complete*: "
      "every solution of the union of all solvers' verified solutions was found. *lib ok*: "
      "the library's own success flag (ikpy has none); *false ok*: poses where the library "
      "claimed success but the FK disagrees.")
    a(f"* **Timing**: only the library call, `time.perf_counter_ns`; arguments (unit and "
      f"frame conversions, quaternions) are built outside it. The targets are timed in "
      f"**alternating blocks** of {args.block} poses: each solver makes its calls on a block "
      "in a row (caches warm for each, as in an application; docs/benchmarks_cache.md shows "
      "that interleaving one call of each solver makes every call pay a cache refill of tens "
      "of µs), the order of the solvers rotated per block and round; the **interleaved** "
      "figure (every solver in turn on each pose) is given beside it for reference. The "
      "HSR-BR606 workloads below are interleaved with every peer (calls under "
      f"{SHORT_CALL_NS / 1e3:.0f} µs repeated and divided). Medians and 99th percentiles "
      "over all calls (poses × rounds). **ratio** = that solver's median ÷ offsetik's for "
      "the same mode: above 1 means offsetik is faster.")
    a("* **Modes**: *cold* = no initial guess; *warm* = random poses: the generating "
      f"configuration plus uniform ±{WARM_NOISE} rad noise (the same for every solver), "
      "trajectories: the solver's own previous answer that passed the FK check (the start "
      "configuration for point 0); *fast* = `nearest=False` with that guess; *all* = every "
      "solution; *path* = a whole trajectory in one call.")
    a("")
    render_targets(a, targets, status)
    for key, A in arms.items():
        render_arm(a, key, A, status)
    render_completeness(a, completeness)

    # ------------------------------------------------------------------ main tables
    for wname, res in results.items():
        rows = res["rows"]
        a(f"## HSR-BR606, interleaved with every peer: workload `{wname}`: {res['title']}")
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
            if s["key"] == "offsetik_batch" and s["arm"] == "hsr" and not s["ok"]:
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

    # ------------------------------------------------------------------ peers
    a("## Peers")
    a("")
    a("| arm | solver | package | status | how it is called |")
    a("|---|---|---|---|---|")
    for s in status:
        solver = f", {s['solver']}" if s.get("solver") else ""
        st = (f"ran (set-up {s['setup_s']:.1f} s{solver})" if s["ok"]
              else f"**not run**: {s['reason']}")
        a(f"| {s['arm']} | {s['label']} | {s['library']} {s['version']} | {st} | {s['note']} |")
    for key in sorted(set(P.PEER_KEYS) - set(args.peer_list)):
        a(f"| | {key} | | not asked for (`--peers`) | |")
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
                    help="random in-limit poses of the HSR-BR606's interleaved workload "
                         "(default 1000, --quick 50)")
    ap.add_argument("--ab-points", type=int, default=None,
                    help=f"points of the A→B trajectory (default {N_AB}, --quick 100)")
    ap.add_argument("--repeat", type=int, default=None,
                    help="rounds over every workload (default 3, --quick 1)")
    ap.add_argument("--warmup", type=int, default=None, help="warm-up poses per solver/mode")
    ap.add_argument("--peers", default=None,
                    help="comma-separated peer keys, 'all' or 'none' (default all; --quick: "
                         f"{','.join(QUICK_PEERS)}); keys: {', '.join(P.PEER_KEYS)}")
    ap.add_argument("--workloads", default=None,
                    help="comma-separated HSR-BR606 interleaved workloads: random, ab, rect "
                         "(default all; --quick: random,ab)")
    ap.add_argument("--arms", default=",".join(P.ALL_ARMS),
                    help="comma-separated arms of the target runs: hsr, ur5, crx (default all)")
    ap.add_argument("--arm-poses", type=int, default=None,
                    help="random in-limit poses per arm in the target runs (default 2000, "
                         "--quick 100)")
    ap.add_argument("--block", type=int, default=None,
                    help=f"poses per block in the target runs (default {BLOCK}, --quick 25)")
    ap.add_argument("--batch-reps", type=int, default=None,
                    help=f"calls of each batch API per round (default {BATCH_REPS}, --quick 2)")
    ap.add_argument("--max-slow", type=int, default=None,
                    help="poses at most per workload for the slow peers (ikdh `solve`, ikpy, "
                         "RTB `ikine_LM`), below their own caps (default 200; --quick 20)")
    ap.add_argument("--completeness", type=int, default=None,
                    help="poses per robot for scripts/check_completeness.py (HSR-BR606, UR5; "
                         "default 10000, --quick 200; 0 skips it)")
    ap.add_argument("--seed", type=int, default=20240606)
    ap.add_argument("--quick", action="store_true",
                    help="a smoke run of about a minute: few poses, 1 round, the fast peers")
    ap.add_argument("--out", type=Path, help="write the Markdown report here")
    ap.add_argument("--json", type=Path, help="write every number here")
    ap.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    args = ap.parse_args(argv)
    q = args.quick

    def pick(name, full, quick):
        if getattr(args, name) is None:
            setattr(args, name, quick if q else full)

    pick("poses", 1000, 50)
    pick("ab_points", N_AB, 100)
    pick("repeat", 3, 1)
    pick("warmup", 10, 3)
    pick("arm_poses", 2000, 100)
    pick("block", BLOCK, 25)
    pick("batch_reps", BATCH_REPS, 2)
    pick("max_slow", 200, 20)
    pick("completeness", 10_000, 200)
    pick("workloads", "random,ab,rect", "random,ab")
    peers = args.peers if args.peers is not None else (",".join(QUICK_PEERS) if q else "all")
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
    args.arms = [w.strip() for w in args.arms.split(",") if w.strip()]
    bad = sorted(set(args.arms) - set(P.ALL_ARMS))
    if bad:
        ap.error(f"unknown arm(s) {bad}; known: {', '.join(P.ALL_ARMS)}")
    for name in ("poses", "ab_points", "repeat", "arm_poses", "block", "batch_reps", "max_slow"):
        if getattr(args, name) < 1:
            ap.error(f"--{name.replace('_', '-')} must be at least 1")
    if args.completeness < 0:
        ap.error("--completeness must be 0 (skip) or more")
    return args


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parse_args(argv)

    def log(msg):
        if not args.quiet:
            print(msg, file=sys.stderr, flush=True)

    # ikpy warns on every call whose initial position it clips into the bounds
    warnings.filterwarnings("ignore", category=UserWarning, module=r"ikpy(\.|$)")
    t0 = time.perf_counter()
    info = machine_info([os.path.relpath(__file__, Path.cwd())] + argv)
    contexts, skipped = make_contexts(args, log)
    hsr = contexts["hsr"]
    info["fk_gap"] = hsr.info["fk_gap"]
    if info["fk_gap"] > 1e-12:
        log(f"warning: the MDH FK and the URDF FK differ by {info['fk_gap']:.3g}")
    log("setting up solvers")
    entries, status = {}, []
    for key, ctx in contexts.items():
        entries[key], st = build_entries(args, ctx, log)
        status += st
    results = run_all(args, hsr, entries["hsr"], log) if args.workloads else {}
    arms = {}
    for key in args.arms:
        if key in contexts:
            arms[key] = run_arm(args, contexts[key], entries[key], log)
    completeness = run_completeness(args, log)
    targets = evaluate_targets(arms, completeness)
    info["targets"] = targets
    info["elapsed_s"] = time.perf_counter() - t0
    text = render(info, args, status, results, arms, skipped, completeness, targets)
    text = text.rstrip("\n") + f"\n\nTotal run time {info['elapsed_s']:.0f} s.\n"
    sys.stdout.write(text)
    crx = None
    if "crx" in arms:
        A = arms["crx"]
        crx = {"ok": True, "model": A["title"], "poses": A["poses"], **A["info"],
               "rows": A["rows"], "union_mean": A["rows"].get("_union", {}).get("mean")}
    elif "crx" in skipped:
        crx = {"ok": False, "reason": skipped["crx"]}
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        payload = {"info": info, "settings": {k: (str(v) if isinstance(v, Path) else v)
                                              for k, v in vars(args).items()},
                   "tolerances": {"position_m": POS_TOL, "orientation_rad": ORI_TOL,
                                  "limits_rad": LIMIT_TOL, "truth_rad": TRUTH_TOL},
                   "paper": PAPER, "peers": status, "results": results, "crx": crx,
                   "arms": arms, "completeness": completeness, "targets": targets,
                   "skipped_arms": skipped}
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
