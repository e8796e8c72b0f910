#!/usr/bin/env python
"""Before/after timing of offsetik's single-pose paths against another git revision.

A change to the solver is judged by a ratio against the code before it, measured on the
same machine at the same time.  Two versions of one package cannot share a process, so
this script checks the other revision out into a temporary ``git worktree``, builds a wheel
of each tree (the compiled kernel included; the build tools must be installed, as the
``test`` extra has them) into a folder of its own, and times both versions in child
processes that alternate (old, new, old, new, ...), each timing every pose
several times and keeping the fastest call (the machine is shared and noisy: the minimum
per pose, then the median over poses and over rounds)::

    python scripts/bench_ab.py --rev HEAD~3                  # HSR-BR606, 200 poses
    python scripts/bench_ab.py --rev main --robot ur5 --modes warm,all --rounds 5

Modes: ``cold`` (``arm.ik(T)``), ``warm`` (``arm.ik(T, q_true ± 0.05)``), ``fast``
(the same with ``nearest=False``; skipped for a revision without it) and ``all``
(``arm.ik_all(T)``).  Prints a Markdown table: the median µs of each version and the
ratio old ÷ new (above 1: the working tree is faster).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MODES = ("cold", "warm", "fast", "all")


def child(src: str, robot: str, n: int, reps: int, modes: list[str]) -> None:
    """Time the offsetik installed under ``src`` and print one JSON line."""
    # an editable install's import hook would take precedence over sys.path: drop it
    sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in type(f).__module__]
    sys.path.insert(0, src)
    import numpy as np

    import offsetik

    if not Path(offsetik.__file__).resolve().is_relative_to(Path(src).resolve()):
        raise SystemExit(f"imported {offsetik.__file__}, not the tree under {src}")
    arm = offsetik.load(robot)
    Q = arm.random_q(n, 7)
    Ts = [arm.fk(q) for q in Q]
    Qn = Q + np.random.default_rng(1).uniform(-0.05, 0.05, Q.shape)
    calls = {
        "cold": lambda i: arm.ik(Ts[i]),
        "warm": lambda i: arm.ik(Ts[i], Qn[i]),
        "fast": lambda i: arm.ik(Ts[i], Qn[i], nearest=False),
        "all": lambda i: arm.ik_all(Ts[i]),
    }
    out = {}
    for mode in modes:
        call = calls[mode]
        try:
            call(0)  # warm-up (and: does this revision have the option?)
        except TypeError:
            continue
        best = []
        for i in range(n):
            b = float("inf")
            for _ in range(reps):
                t = time.perf_counter()
                call(i)
                b = min(b, time.perf_counter() - t)
            best.append(b)
        out[mode] = statistics.median(best) * 1e6
    print(json.dumps(out))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rev", required=True, help="the git revision to compare against")
    ap.add_argument("--robot", default="hsr_br606")
    ap.add_argument("--poses", type=int, default=200)
    ap.add_argument("--reps", type=int, default=3, help="calls per pose (fastest kept)")
    ap.add_argument("--rounds", type=int, default=3, help="old/new alternations")
    ap.add_argument("--modes", default="cold,warm,fast,all")
    ap.add_argument("--child", nargs=1, metavar="SRC", help=argparse.SUPPRESS)
    args = ap.parse_args()
    modes = [m for m in args.modes.split(",") if m]
    bad = [m for m in modes if m not in MODES]
    if bad:
        ap.error(f"unknown mode(s) {bad}; choose from {', '.join(MODES)}")
    if args.child:
        child(args.child[0], args.robot, args.poses, args.reps, modes)
        return
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    with tempfile.TemporaryDirectory(prefix="offsetik-ab-") as tmp:
        wt = Path(tmp) / "old"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", str(wt),
                        args.rev], check=True)
        try:
            # both sides built the same way (a wheel of each tree, with its compiled kernel),
            # each installed into a folder of its own
            sites = {}
            for label, tree in (("old", wt), ("new", ROOT)):
                sites[label] = Path(tmp) / f"site-{label}"
                print(f"building {label} ({tree}) ...", file=sys.stderr)
                subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-build-isolation",
                                "--no-deps", "--target", str(sites[label]), str(tree)], check=True,
                               env=env)
            runs = {"old": [], "new": []}
            for r in range(args.rounds):
                for label in ("old", "new"):
                    cmd = [sys.executable, __file__, "--rev", args.rev, "--robot", args.robot,
                           "--poses", str(args.poses), "--reps", str(args.reps),
                           "--modes", ",".join(modes), "--child", str(sites[label])]
                    res = subprocess.run(cmd, check=True, capture_output=True, text=True,
                                         env=env)
                    runs[label].append(json.loads(res.stdout.strip().splitlines()[-1]))
                    print(f"round {r + 1}/{args.rounds} {label}: {runs[label][-1]}",
                          file=sys.stderr)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(wt)],
                           check=False)
    print(f"# offsetik A/B: working tree vs `{args.rev}` ({args.robot}, {args.poses} poses, "
          f"fastest of {args.reps} calls per pose, {args.rounds} alternating rounds)\n")
    print("| mode | old µs | new µs | old ÷ new |")
    print("|---|---|---|---|")
    for m in modes:
        old = [x[m] for x in runs["old"] if m in x]
        new = [x[m] for x in runs["new"] if m in x]
        if not new:
            continue
        o = statistics.median(old) if old else None
        n = statistics.median(new)
        ratio = f"{o / n:.2f}×" if o else "—"
        print(f"| {m} | {o:.0f} | {n:.0f} | {ratio} |" if o else f"| {m} | — | {n:.0f} | — |")


if __name__ == "__main__":
    main()
