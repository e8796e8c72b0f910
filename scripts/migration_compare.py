#!/usr/bin/env python
"""Record what ``ik_all``, cold ``ik`` and warm ``ik`` return on many random poses, and
compare two such records (the migration check of the compiled kernel against the former
Python solver: run ``--dump`` under each version, then ``--compare``).

Only the public API is used, so the same script runs against any offsetik version.

Usage::

    python scripts/migration_compare.py --dump old.npz --robot hsr_br606 --n 100000
    python scripts/migration_compare.py --compare old.npz new.npz

``--robot other`` is the tests' second offset geometry (``tests/_oracle.OTHER_ROWS``).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
MAXS = 16  # solutions stored per pose


def _arm(name: str):
    import offsetik

    if name != "other":
        return offsetik.load(name)
    sys.path.insert(0, str(REPO / "tests"))
    import _oracle as O

    chain = O.Chain.from_mdh(O.OTHER_ROWS, O.HSR_LOWER, O.HSR_UPPER)
    path = Path(tempfile.mkdtemp()) / "other.urdf"
    path.write_text(O.chain_urdf(chain, "other_offset"))
    return offsetik.Arm.from_urdf(path)


def dump(out: str, robot: str, n: int, seed: int) -> None:
    arm = _arm(robot)
    rng = np.random.default_rng(seed)
    Q = arm.random_q(n, rng)
    noise = rng.uniform(-0.05, 0.05, Q.shape)
    sols = np.full((n, MAXS, 6), np.nan)
    count = np.zeros(n, np.int32)
    singular = np.zeros((n, MAXS), bool)
    cold = np.zeros((n, 6))
    cold_ok = np.zeros(n, bool)
    warm = np.zeros((n, 6))
    warm_ok = np.zeros(n, bool)
    t0 = time.perf_counter()
    for i, q in enumerate(Q):
        T = arm.fk(q)
        res = arm.ik_all(T)
        count[i] = len(res)
        for k, r in enumerate(res[:MAXS]):
            sols[i, k] = r.q
            singular[i, k] = r.singular
        r = arm.ik(T)
        cold[i], cold_ok[i] = r.q, r.success
        r = arm.ik(T, q_ref=q + noise[i])
        warm[i], warm_ok[i] = r.q, r.success
        if (i + 1) % 10000 == 0:
            print(f"{robot}: {i + 1}/{n} ({time.perf_counter() - t0:.0f} s)", flush=True)
    np.savez_compressed(out, Q=Q, qref=Q + noise, sols=sols, count=count, singular=singular, cold=cold,
                        cold_ok=cold_ok, warm=warm, warm_ok=warm_ok, robot=robot)


def _angdiff(a, b):
    d = np.abs(a - b) % (2 * math.pi)
    return np.minimum(d, 2 * math.pi - d)


def compare(a_path: str, b_path: str, tol: float = 1e-9) -> int:
    with np.load(a_path) as fa, np.load(b_path) as fb:  # (each access of an npz key decompresses it)
        A, B = dict(fa), dict(fb)
    assert np.array_equal(A["Q"], B["Q"]), "the records are of different poses"
    n = len(A["Q"])
    same_count = A["count"] == B["count"]
    same_set = np.zeros(n, bool)
    worst = 0.0
    for i in range(n):
        if not same_count[i]:
            continue
        ka = int(A["count"][i])
        sa, sb = A["sols"][i, :ka], B["sols"][i, :ka]
        # the same set: every solution of A has one in B within tol (mod 2π), and back
        D = _angdiff(sa[:, None, :], sb[None, :, :]).max(axis=2) if ka else np.zeros((0, 0))
        ok = ka == 0 or (D.min(axis=1) < tol).all() and (D.min(axis=0) < tol).all()
        same_set[i] = ok
        if ka:
            worst = max(worst, float(D.min(axis=1).max()))
    cold = _angdiff(A["cold"], B["cold"]).max(axis=1)
    warm = _angdiff(A["warm"], B["warm"]).max(axis=1)
    print(f"robot {str(A['robot'])}: {n} poses")
    print(f"  ik_all: same count {same_count.sum()}, same solution set (1e-9 rad) {same_set.sum()}, "
          f"largest matched difference {worst:.2e} rad")
    print(f"  ik cold: same answer {np.sum(cold < tol)}, success {A['cold_ok'].sum()} -> {B['cold_ok'].sum()}")
    print(f"  ik warm: same answer {np.sum(warm < tol)}, success {A['warm_ok'].sum()} -> {B['warm_ok'].sum()}")
    for name, bad in (("ik_all", ~same_set), ("cold", cold >= tol), ("warm", warm >= tol)):
        idx = np.nonzero(bad)[0]
        for i in idx[:10]:
            print(f"  {name} differs at pose {i}: counts {A['count'][i]} / {B['count'][i]}, "
                  f"q = {np.round(A['Q'][i], 6).tolist()}")
    return int((~same_set).sum() + (cold >= tol).sum() + (warm >= tol).sum())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dump", metavar="OUT.npz")
    ap.add_argument("--compare", nargs=2, metavar=("A.npz", "B.npz"))
    ap.add_argument("--robot", default="hsr_br606")
    ap.add_argument("--n", type=int, default=100000)
    ap.add_argument("--seed", type=int, default=2026)
    args = ap.parse_args(argv)
    if args.dump:
        dump(args.dump, args.robot, args.n, args.seed)
        return 0
    if args.compare:
        compare(*args.compare)
        return 0
    ap.error("give --dump or --compare")
    return 2


if __name__ == "__main__":
    sys.exit(main())
