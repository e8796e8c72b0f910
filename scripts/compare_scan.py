"""Compare the C++ θ6 scan (offsetik._core.scan_*) with exhaustive.py's OffsetScan.

For each arm: random poses (fk of random joints), poses moved off the solution set, and
singular poses; the full-turn call, the windowed call (window, known, ref), refine and
joint_angles.  Prints the mismatch counts and the largest differences, and the speed of
one full-turn candidates() call (median over poses).

    python scripts/compare_scan.py [--n 20000] [--arms hsr_br606 ur5 ur10] [--jobs 3]
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import time

import numpy as np

import offsetik
import offsetik._core as core
from offsetik.exhaustive import OffsetScan

TOL_T6 = 1e-9
TOL_EXC = 1e-12


def build(name):
    arm = offsetik.load(name)
    w = arm.wrist
    home = arm.fk(np.zeros(6))
    k = core.Kernel(np.ascontiguousarray(arm.screw_axes), home, np.asarray(arm.lower, float),
                    np.asarray(arm.upper, float), 1, np.asarray(w.center, float),
                    np.array([np.zeros(3), -w.offset, -w.offset]), 3.0)
    py = OffsetScan(arm.screw_axes, home, w.center)
    return arm, k, py


def rot(axis, ang):
    axis = axis / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(ang) * K + (1 - math.cos(ang)) * K @ K


def poses(arm, n, seed):
    """(label, T, q or None) tuples."""
    rng = np.random.default_rng(seed)
    Q = arm.random_q(n, seed)
    out = [("random", arm.fk(q), q) for q in Q]
    m = max(n // 10, 10)
    # off the solution set: the pose moved by a small/large rotation and translation
    for q in arm.random_q(m, seed + 1):
        T = arm.fk(q).copy()
        s = 10.0 ** rng.uniform(-6, -0.5)
        T[:3, :3] = rot(rng.normal(size=3), s) @ T[:3, :3]
        T[:3, 3] += s * rng.normal(size=3)
        out.append(("perturbed", T, None))
    # out of reach: position pushed outwards
    for q in arm.random_q(m // 2, seed + 2):
        T = arm.fk(q).copy()
        T[:3, 3] *= rng.uniform(1.2, 3.0)
        out.append(("far", T, None))
    # singular: q5 = 0 (axes 4, 6 aligned), q3 = 0 (elbow stretched), both
    for label, cols in (("q5=0", (4,)), ("q3=0", (2,)), ("q3=q5=0", (2, 4))):
        for q in arm.random_q(m // 2, seed + 3 + len(cols) + cols[0]):
            q = q.copy()
            q[list(cols)] = 0.0
            out.append((label, arm.fk(q), q))
    return out


def same_list(a, b_list, bracket_of):
    """(structure equal, max |Δθ6|) of Python's list a vs the C++ list."""
    if a is None or b_list is None:
        return (a is None) == (b_list is None), 0.0
    if len(a) != len(b_list):
        return False, math.inf
    dmax = 0.0
    for i, (x, y) in enumerate(zip(a, b_list)):
        if x[1] != y[1] or bool(x[2]) != bool(y[2]) or bracket_of.get(i, -1) != y[3]:
            return False, math.inf
        dmax = max(dmax, abs(x[0] - y[0]))
    return True, dmax


def run(args):
    name, n, seed = args
    arm, k, py = build(name)
    stats = dict(name=name, poses=0, struct=0, t6=0, exc=0, fam=0, unr=0, d_t6=0.0, d_exc=0.0,
                 w_calls=0, w_none_mismatch=0, w_struct=0, w_t6=0, w_known=0, w_exc=0, w_d_t6=0.0,
                 r_calls=0, r_bad=0, r_d=0.0, j_calls=0, j_bad=0, j_dq=0.0, j_dexc=0.0,
                 labels={}, examples=[], n_cand=0, n_family=0, n_unbracketed=0, n_merge_tail=0,
                 w_none=0, w_known_found=0, n_unreachable=0, n_families_pose=0)
    rng = np.random.default_rng(seed + 100)

    def note(kind, label, T, extra=None):
        stats["labels"][kind + ":" + label] = stats["labels"].get(kind + ":" + label, 0) + 1
        if len(stats["examples"]) < 12:
            stats["examples"].append((kind, label, T.tolist(), extra))

    for label, T, q in poses(arm, n, seed):
        R, p = T[:3, :3], T[:3, 3]
        stats["poses"] += 1
        # ---------------- full turn
        a = py.candidates(R, p)
        res = core.scan_candidates(k, T)
        b_list, mexc, fams, unr, _ = res
        stats["n_cand"] += len(b_list)
        stats["n_family"] += sum(1 for y in b_list if y[2])
        stats["n_unbracketed"] += sum(1 for y in b_list if not y[2] and y[3] < 0)
        last = max([i for i, y in enumerate(b_list) if y[3] >= 0], default=-1)
        stats["n_merge_tail"] += sum(1 for i, y in enumerate(b_list) if i > last and not y[2] and y[3] < 0)
        stats["n_unreachable"] += bool(unr)
        stats["n_families_pose"] += fams > 0
        ok, d = same_list(a, b_list, py.bracket_of)
        if not ok:
            stats["struct"] += 1
            note("full", label, T, ([tuple(map(float, x[:2])) + (bool(x[2]),) for x in a],
                                    [tuple(y) for y in b_list]))
        else:
            stats["d_t6"] = max(stats["d_t6"], d)
            if d > TOL_T6:
                stats["t6"] += 1
                note("full-t6", label, T, d)
        de = abs(py.min_excess - mexc)
        stats["d_exc"] = max(stats["d_exc"], de)
        if de > TOL_EXC:
            stats["exc"] += 1
        if py.families != fams:
            stats["fam"] += 1
            note("families", label, T)
        if bool(py.unreachable) != bool(unr):
            stats["unr"] += 1
            note("unreachable", label, T)
        # ---------------- refine (every bracketed candidate) and joint angles
        if ok and py.bracket_of:
            idx = np.array(sorted(py.bracket_of), np.int32)
            tp = py.refine(idx)
            _, tc = core.scan_candidates_refined(k, T, indices=idx)
            stats["r_calls"] += 1
            dr = float(np.max(np.abs(tp - tc)))
            stats["r_d"] = max(stats["r_d"], dr)
            if dr > TOL_T6:
                stats["r_bad"] += 1
                note("refine", label, T, dr)
        if a:
            t6 = np.array([x[0] for x in a], float)
            br = np.array([x[1] for x in a], np.int32)
            qp, ep = py.joint_angles(R, p, t6, br)
            qc, ec = core.scan_joint_angles(k, T, t6, br)
            stats["j_calls"] += 1
            dq = float(np.max(np.abs((qp - qc + math.pi) % (2 * math.pi) - math.pi)))
            dx = float(np.max(np.abs(ep - ec)))
            stats["j_dq"] = max(stats["j_dq"], dq)
            stats["j_dexc"] = max(stats["j_dexc"], dx)
            if dq > TOL_T6 or dx > TOL_EXC:
                stats["j_bad"] += 1
                note("joint_angles", label, T, (dq, dx))
        # ---------------- windowed (warm) search around a nearby reference
        if q is not None:
            q_ref = q + rng.normal(scale=0.05, size=6)
            half = float(rng.uniform(0.05, 1.0))
            window = (float(q_ref[5]), half)
            a = py.candidates(R, p, None, window, q, q_ref)
            res = core.scan_candidates(k, T, None, np.array(window), q, q_ref)
            stats["w_calls"] += 1
            if (a is None) != (res is None):
                stats["w_none_mismatch"] += 1
                note("window-none", label, T)
                continue
            if a is None:
                stats["w_none"] += 1
                continue
            b_list, mexc, fams, unr, kf = res
            stats["w_known_found"] += bool(kf)
            ok, d = same_list(a, b_list, py.bracket_of)
            if not ok:
                stats["w_struct"] += 1
                note("window", label, T, (window, q.tolist(), q_ref.tolist()))
                continue
            stats["w_d_t6"] = max(stats["w_d_t6"], d)
            if d > TOL_T6:
                stats["w_t6"] += 1
            if bool(py.known_found) != bool(kf):
                stats["w_known"] += 1
                note("window-known", label, T)
            if abs(py.min_excess - mexc) > TOL_EXC:
                stats["w_exc"] += 1
    return stats


def speed(name, m=1000, seed=7):
    arm, k, py = build(name)
    Ts = np.array([arm.fk(q) for q in arm.random_q(m, seed)])
    tp = []
    for T in Ts:
        R, p = T[:3, :3], T[:3, 3]
        py.candidates(R, p)
        t0 = time.perf_counter()
        py.candidates(R, p)
        tp.append(time.perf_counter() - t0)
    tb = []
    for T in Ts:
        core.scan_candidates(k, T)
        t0 = time.perf_counter()
        core.scan_candidates(k, T)
        tb.append(time.perf_counter() - t0)
    tc = core.scan_time(k, np.ascontiguousarray(Ts), 5)
    return float(np.median(tp)), float(np.median(tb)), tc


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=20000)
    ap.add_argument("--arms", nargs="+", default=["hsr_br606", "ur5", "ur10"])
    ap.add_argument("--jobs", type=int, default=3)
    ap.add_argument("--chunks", type=int, default=1, help="pose sets per arm (seeds seed + 1000 c)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--no-speed", action="store_true")
    args = ap.parse_args()
    chunks = max(1, args.chunks)
    tasks = [(a, args.n // chunks, args.seed + 1000 * c) for a in args.arms for c in range(chunks)]
    with mp.Pool(min(args.jobs, len(tasks))) as pool:
        parts = pool.map(run, tasks)
    results = []
    for a in args.arms:
        mine = [r for r in parts if r["name"] == a]
        tot = dict(mine[0])
        tot["labels"] = dict(tot["labels"])
        tot["examples"] = list(tot["examples"])
        for r in mine[1:]:
            for key, v in r.items():
                if key in ("name",):
                    continue
                if key == "labels":
                    for lk, lv in v.items():
                        tot["labels"][lk] = tot["labels"].get(lk, 0) + lv
                elif key == "examples":
                    tot["examples"] += v
                elif key.startswith(("d_", "w_d_", "r_d", "j_d")):
                    tot[key] = max(tot[key], v)
                else:
                    tot[key] += v
        results.append(tot)
    for s in results:
        print(f"== {s['name']}: {s['poses']} poses")
        print(f"  full turn: structure mismatches {s['struct']}, θ6 > {TOL_T6:g}: {s['t6']} "
              f"(max |Δθ6| {s['d_t6']:.3g}), min_excess > {TOL_EXC:g}: {s['exc']} (max {s['d_exc']:.3g}), "
              f"families {s['fam']}, unreachable {s['unr']}")
        print(f"  window: {s['w_calls']} calls, None mismatches {s['w_none_mismatch']}, structure "
              f"{s['w_struct']}, θ6 {s['w_t6']} (max {s['w_d_t6']:.3g}), known_found {s['w_known']}, "
              f"min_excess {s['w_exc']}")
        print(f"  refine: {s['r_calls']} calls, > tol {s['r_bad']} (max {s['r_d']:.3g}); joint_angles: "
              f"{s['j_calls']} calls, > tol {s['j_bad']} (max |Δq| {s['j_dq']:.3g}, |Δexcess| {s['j_dexc']:.3g})")
        print(f"  coverage: candidates {s['n_cand']}, family reps {s['n_family']}, not bracketed "
              f"{s['n_unbracketed']} (of which merge-arc/touching after the brackets {s['n_merge_tail']}), "
              f"poses with families {s['n_families_pose']}, unreachable {s['n_unreachable']}; window None "
              f"{s['w_none']}, known_found {s['w_known_found']}")
        if s["labels"]:
            print("  mismatches by kind:label:", s["labels"])
        for ex in s["examples"][:4]:
            print("   example:", ex[0], ex[1], "T =", np.array(ex[2]).round(17).tolist(), "extra =", ex[3])
    if not args.no_speed:
        for name in args.arms:
            tp, tb, tc = speed(name)
            print(f"speed {name}: Python {tp * 1e6:.0f} µs, C++ via binding {tb * 1e6:.1f} µs "
                  f"(ratio {tp / tb:.1f}), C++ loop {tc * 1e6:.1f} µs (ratio {tp / tc:.1f})")


if __name__ == "__main__":
    main()
