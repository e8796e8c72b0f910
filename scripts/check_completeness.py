"""Completeness check of ``ik_all`` over many random configurations (prints Markdown).

For each robot, N configurations are drawn uniformly within the joint limits; the pose of
each is computed by an FK that does not use offsetik (``tests/_oracle.py``: Table I of the
paper for the HSR-BR606, the URDF read with the standard library for the UR5), then

* ``ik_all`` must return the generating configuration (modulo 2 pi, 1e-6 rad), and every
  solution it returns must reproduce the pose to 1e-10 m / 1e-10 rad and lie within limits;
* ``ik`` (no q_ref) must succeed;
* for the HSR, an unlimited copy of the arm (continuous joints) gives *all* solutions; those
  with an in-limit equivalent must be exactly the limited arm's ``ik_all`` results.

Usage::

    python scripts/check_completeness.py                 # 10 000 poses per robot
    python scripts/check_completeness.py --n 500 --robots hsr
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

import _oracle as O

import offsetik


def _hist(counter: Counter) -> str:
    return ", ".join(f"{k}: {v}" for k, v in sorted(counter.items()))


def _ms(values) -> str:
    a = np.asarray(values) * 1e3
    return f"{np.median(a):.2f} ms median, {np.percentile(a, 99):.2f} ms p99, {a.max():.1f} ms max"


def check(name: str, n: int, seed: int, tmp: Path, max_listed: int = 10) -> dict:
    if name == "hsr":
        arm = offsetik.load("hsr_br606")
        chain = O.Chain.from_mdh(O.HSR_ROWS, O.HSR_LOWER, O.HSR_UPPER)
        free_chain = O.Chain.from_mdh(O.HSR_ROWS)
        path = tmp / "hsr_unlimited.urdf"
        path.write_text(O.chain_urdf(free_chain, "hsr_unlimited", continuous=True))
        free = offsetik.Arm.from_urdf(path)
    elif name == "ur5":
        arm = offsetik.load("ur5")
        chain = O.Chain.from_urdf(arm.urdf_path)
        free = None  # +-2 pi (elbow +-pi): every configuration has an in-limit equivalent
    else:
        raise SystemExit(f"unknown robot {name!r} (hsr, ur5)")
    rng = np.random.default_rng(seed)
    Q = arm.random_q(n, rng)
    Ts = chain.fk(Q)
    t_all, t_ik = [], []
    in_limit, every = Counter(), Counter()
    missed, bad, ik_fail, inconsistent, odd = [], [], [], [], []
    worst = 0.0
    for q, T in zip(Q, Ts):
        t0 = time.perf_counter()
        res = arm.ik_all(T)
        t1 = time.perf_counter()
        r = arm.ik(T)
        t2 = time.perf_counter()
        t_all.append(t1 - t0)
        t_ik.append(t2 - t1)
        in_limit[len(res)] += 1
        if not any(O.same_mod_2pi(x.q, q, 1e-6) for x in res):
            missed.append((q, len(res)))
        for x in res:
            pe, oe = O.pose_errors(chain.fk(x.q), T)
            worst = max(worst, pe, oe)
            if pe >= 1e-10 or oe >= 1e-10 or not O.in_limits(x.q, chain.lower, chain.upper):
                bad.append((q, x.q, pe, oe))
        if not r.success:
            ik_fail.append((q, r.reason.name))
        if free is not None:
            allres = free.ik_all(T)
            every[len(allres)] += 1
            if len(allres) % 2:
                # real solutions of a generic pose come in an even number (roots of a real
                # polynomial of even degree, docs/errata.md item 4): an odd count hides a miss, so
                # ask the oracle (damped Newton from random starts, ~0.2 s)
                ora = O.all_solutions(free_chain, T, 1000, rng=len(odd))
                odd.append((q, len(allres), len(O.dedup(ora, 1e-4))))
            rep = [x.q for x in allres if O.representable(x.q, chain.lower, chain.upper)]
            a = sorted(tuple(np.round(O.wrap(v), 5)) for v in rep)
            b = sorted(tuple(np.round(O.wrap(x.q), 5)) for x in res)
            if len(rep) != len(res) or a != b and any(not any(O.same_mod_2pi(v, x.q) for x in res) for v in rep):
                inconsistent.append((q, len(res), len(rep), len(allres)))
    out = dict(name=name, n=n, seed=seed, t_all=t_all, t_ik=t_ik, in_limit=in_limit,
               every=every, missed=missed, bad=bad, ik_fail=ik_fail,
               inconsistent=inconsistent, worst=worst, odd=odd)
    lines = [
        f"## {arm.name}: {n} configurations uniform within the limits (seed {seed})",
        "",
        "| check | result |",
        "|---|---|",
        f"| generating configuration among `ik_all` | {n - len(missed)} / {n} "
        f"({(n - len(missed)) / n:.3%}) |",
        f"| `ik_all` results failing FK verification (1e-10) or limits | {len(bad)} |",
        f"| largest FK error of any `ik_all` result | {worst:.2e} |",
        f"| `ik` (no q_ref) failed | {len(ik_fail)} |",
        f"| `ik_all` time | {_ms(t_all)} |",
        f"| `ik` time | {_ms(t_ik)} |",
        "",
        f"In-limit solutions per pose: {_hist(in_limit)}",
        "",
    ]
    if every:
        lines += [f"All solutions per pose (unlimited copy, continuous joints): {_hist(every)}",
                  "",
                  f"Poses where the unlimited copy's in-limit solutions differ from `ik_all`: "
                  f"{len(inconsistent)}", "",
                  f"Poses with an odd number of solutions (unlimited copy): {len(odd)}; "
                  f"the oracle finds more there in "
                  f"{sum(1 for _, a, b in odd if b > a)}", ""]
        for q, a, b in odd[:max_listed]:
            lines.append(f"- q = {np.array2string(q, precision=8, separator=', ', max_line_width=200)}: "
                         f"ik_all (unlimited) {a}, oracle {b}")
        if odd:
            lines.append("")
    if missed:
        lines.append(f"First missed generating configurations (of {len(missed)}):")
        lines.append("")
        for q, k in missed[:max_listed]:
            lines.append(f"- q = {np.array2string(q, precision=8, separator=', ', max_line_width=200)} "
                         f"({k} results)")
        lines.append("")
    if ik_fail:
        lines.append(f"First `ik` failures: {[(np.round(q, 6).tolist(), why) for q, why in ik_fail[:3]]}")
        lines.append("")
    if inconsistent:
        lines.append("First inconsistencies (q, ik_all, representable of unlimited, unlimited):")
        lines.append("")
        for q, a, b, c in inconsistent[:max_listed]:
            lines.append(f"- q = {np.array2string(q, precision=8, separator=', ', max_line_width=200)}: "
                         f"{a} vs {b} (of {c})")
        lines.append("")
    out["markdown"] = "\n".join(lines)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000, help="poses per robot (default 10000)")
    parser.add_argument("--robots", nargs="+", default=["hsr", "ur5"], help="hsr and/or ur5")
    parser.add_argument("--seed", type=int, default=20240606)
    args = parser.parse_args(argv)
    print("# offsetik completeness check\n")
    print(f"offsetik {offsetik.__version__}, numpy {np.__version__}\n")
    ok = True
    with tempfile.TemporaryDirectory() as d:
        for name in args.robots:
            t = time.perf_counter()
            res = check(name, args.n, args.seed, Path(d))
            print(res["markdown"])
            print(f"(wall time {time.perf_counter() - t:.1f} s)\n", flush=True)
            ok &= not (res["missed"] or res["bad"] or res["ik_fail"] or res["inconsistent"]
                       or any(b > a for _, a, b in res["odd"]))
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
