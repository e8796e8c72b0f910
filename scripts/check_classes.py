"""Completeness of every geometry class, and of the near-singular bands (prints Markdown).

For each arm (one or more per class: spherical, offset, Pieper, general; see ARMS) and each
of N configurations drawn uniformly within the limits, the pose is computed by the test
oracle's FK (``tests/_oracle.py``: numpy, the URDF read with the standard library, locked
joints folded in — nothing of offsetik), then

* **generating**: the configuration the pose came from is among ``ik_all``'s (modulo 2π,
  1e-6 rad).  Over many poses this samples every solution of the workspace alike, so a
  method that missed a fraction p of the solutions would fail here about p of the time;
* **verified**: every solution returned reproduces the pose by the oracle's FK (1e-10)
  and lies within the limits, says ``complete=True``, and is no duplicate of another
  (1e-6 rad mod 2π); ``ik(T, q_ref)`` with q_ref near (0.02 rad) and far (0.6 rad) from the
  generating configuration is no farther from q_ref than that configuration's nearest
  whole-turn copy in the limits (every pose: this needs no oracle);
* **oracle** (on the first ``--oracle`` poses): ``ik_all`` equals the oracle's brute-force
  in-limit set (damped Newton from 300 random starts): misses and spurious solutions
  (not a solution by the oracle's FK, or a duplicate); a verified solution the oracle's
  starts did not reach is counted apart and joins the oracle's set;
* **nearest** (same poses): ``ik(T, q_ref)`` with q_ref near a solution (0.02 rad) and far
  (0.6 rad) is the in-limit solution nearest q_ref among the oracle's (whole turns of wide
  joints included).

Bands: configurations at a distance 10^u (u uniform in [-10, -7]) from a singular one, for
the wrist (q5 → its singular value), the elbow (q3) and the shoulder (q2): each singular
value is found by minimising σ_min of the Jacobian over that joint; the generating
configuration must be found within 1e-3 rad (two solutions closer than the tolerance tells
apart are one; docs/general_6r.md), and on the first ``--band-oracle`` poses every in-limit
solution of the oracle's (the regular ones too: a singular solution can spoil the others').

Usage::

    python scripts/check_classes.py                         # 10 000 poses, oracle on 1 000
    python scripts/check_classes.py --n 500 --oracle 50 --arms xarm_like ur5
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

import _oracle as O  # noqa: E402

import offsetik  # noqa: E402
from offsetik.bundled import example_robot_data_dir  # noqa: E402

MODELS = REPO / "tests" / "models"
#: rad: two answers closer than this are one solution (ik_all's duplicate tolerance, 1e-6)
SAME_SOLUTION = 1e-6
ERD = example_robot_data_dir() / "robots"

# name: (URDF or bundled name, tip, (locked name, index in the file's chain, value))
ARMS = {
    "hsr_br606": ("hsr_br606", None, None),
    "ur5": ("ur5", None, None),
    "srs7_lock3": (MODELS / "srs7.urdf", "tool0", ("joint3", 2, 0.3)),
    "panda_lock7": (ERD / "panda_description/urdf/panda.urdf", "panda_hand_tcp", ("panda_joint7", 6, 0.3)),
    "xarm_like": (MODELS / "xarm_like.urdf", "tool0", None),
    "gofa_like": (MODELS / "gofa_like.urdf", "tool0", None),
    "hsr_rounded": (MODELS / "hsr_rounded.urdf", "tool0", None),
    "random_dh": (MODELS / "random_dh.urdf", "tool0", None),
    "panda_lock3": (ERD / "panda_description/urdf/panda.urdf", "panda_hand_tcp", ("panda_joint3", 2, 0.4)),
    "z1": (ERD / "z1_description/urdf/z1.urdf", "gripperStator", None),
}


def load(name):
    src, tip, lock = ARMS[name]
    if isinstance(src, str):
        arm = offsetik.load(src)
        chain = O.Chain.from_urdf(arm.urdf_path, tip=arm.tip)
        return arm, chain
    arm = offsetik.Arm.from_urdf(src, tip=tip, locked={lock[0]: lock[2]} if lock else {})
    chain = O.Chain.from_urdf(src, tip=tip)
    if lock:
        chain = chain.locked(lock[1], lock[2])
    return arm, chain


def _turns(q, lower, upper):
    per = []
    for x, lo, hi in zip(q, lower, upper):
        k0 = math.ceil((lo - 1e-9 - x) / (2 * math.pi))
        per.append([x + 2 * math.pi * k for k in range(k0, k0 + 4) if x + 2 * math.pi * k <= hi + 1e-9])
    return [np.array(v) for v in itertools.product(*per)]


def sigma_min(chain, q) -> float:
    J, _ = chain.jacobian(q)
    return float(np.linalg.svd(J[0], compute_uv=False)[-1])


def singular_value(chain, q, joint, rng) -> float | None:
    """The value of `joint` (others as in q) where σ_min is least (golden section about the
    best of 90 samples), or None when the least σ_min is not a singularity (> 1e-7)."""
    ts = np.linspace(-math.pi, math.pi, 90, endpoint=False)

    def s_at(t):
        x = q.copy()
        x[joint] = t
        return sigma_min(chain, x)

    vals = [s_at(t) for t in ts]
    i = int(np.argmin(vals))
    a, b = ts[i] - 2 * math.pi / 90, ts[i] + 2 * math.pi / 90
    g = (math.sqrt(5) - 1) / 2
    x1, x2 = b - g * (b - a), a + g * (b - a)
    f1, f2 = s_at(x1), s_at(x2)
    for _ in range(80):
        if f1 < f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - g * (b - a)
            f1 = s_at(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + g * (b - a)
            f2 = s_at(x2)
    t = x1 if f1 < f2 else x2
    return t if min(f1, f2) < 1e-7 else None


def check_arm(name, n, n_oracle, seed):
    arm, chain = load(name)
    rng = np.random.default_rng(seed)
    Q = arm.random_q(n, rng)
    T = chain.fk(Q)
    gen_miss, bad, incomplete, t_all = 0, 0, 0, []
    miss = spurious = nearest_bad = total_oracle = oracle_missed = 0
    twins = beyond_generating = 0  # at every pose: duplicate answers; ik(T, q_ref) farther than q
    rng_ref = np.random.default_rng(seed + 1)  # (the oracle's stream stays as it was)
    cases = []  # (pose index, what, detail) of every miss, spurious solution and nearest violation
    for k, (q, t) in enumerate(zip(Q, T)):
        t0 = time.perf_counter()
        res = arm.ik_all(t)
        t_all.append(time.perf_counter() - t0)
        if not any(O.same_mod_2pi(r.q, q, 1e-6) for r in res):
            gen_miss += 1
        for j, r in enumerate(res):
            pe, oe = O.pose_errors(chain.fk(r.q), t)
            if not (pe < 1e-10 and oe < 1e-10 and arm.within_limits(r.q)):
                bad += 1
            incomplete += not r.complete
            if any(O.same_mod_2pi(x.q, r.q, 1e-6) for x in res[:j]):
                twins += 1
                cases.append((k, "duplicate", r.q.round(6).tolist()))
        # nearest, at every pose: no farther from q_ref than the generating configuration's
        # nearest whole-turn copy (an answer the oracle needs no search for)
        copies = _turns(O.wrap(q), arm.lower, arm.upper)
        for scale in (0.02, 0.6):
            ref = q + rng_ref.normal(0.0, scale, 6)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                r = arm.ik(t, q_ref=ref)
            g = min(copies, key=lambda x: float(np.linalg.norm(x - ref)))
            gen = float(np.linalg.norm(g - ref))
            same = float(np.abs(r.q - g).max()) < SAME_SOLUTION  # the generating one itself
            if not (r.success and r.complete and (same or np.linalg.norm(r.q - ref) <= gen + 1e-9)):
                beyond_generating += 1
                cases.append((k, "nearest (generating)", f"ref {ref.round(6).tolist()}: got {r.q.round(6).tolist()} "
                              f"at {np.linalg.norm(r.q - ref):.9g}, the generating configuration at {gen:.9g}, "
                              f"{float(np.abs(r.q - g).max()):.1e} rad from it"))
        if k < n_oracle:
            oracle = O.in_limit_solutions(chain, t, n_starts=300, rng=rng, extra_starts=q)
            total_oracle += len(oracle)
            for o in oracle:
                if not any(O.same_mod_2pi(o, r.q, 1e-6) for r in res):
                    miss += 1
                    cases.append((k, "missed", O.wrap(o).round(6).tolist()))
            for j, r in enumerate(res):
                if not any(O.same_mod_2pi(o, r.q, 1e-6) for o in oracle):
                    near = min((float(O.angle_diff(o, r.q).max()) for o in oracle), default=math.inf)
                    dp, da = O.pose_errors(chain.fk(r.q), t)
                    twin = any(O.same_mod_2pi(x.q, r.q, 1e-6) for x in res[:j])
                    # a solution by the oracle's own FK that its 300 starts did not reach is
                    # the oracle's miss, not a spurious answer: counted apart (and listed)
                    real = dp + da < 1e-10 and arm.within_limits(r.q) and not twin
                    if real:
                        oracle_missed += 1
                        oracle.append(np.asarray(r.q, dtype=float))
                    else:
                        spurious += 1
                    cases.append((k, "oracle missed" if real else "spurious",
                                  f"{r.q.round(6).tolist()} (nearest oracle solution {near:.2e} rad away; its "
                                  f"pose error {dp:.1e} m {da:.1e} rad, σ_min {sigma_min(chain, r.q):.2e}"
                                  f"{', a duplicate' if twin else ''})"))
            reps = [x for o in oracle for x in _turns(O.wrap(o), arm.lower, arm.upper)]
            for scale in (0.02, 0.6):
                ref = q + rng.normal(0.0, scale, 6)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    r = arm.ik(t, q_ref=ref)
                best_x = min(reps, key=lambda x: float(np.linalg.norm(x - ref)), default=None)
                best = math.inf if best_x is None else float(np.linalg.norm(best_x - ref))
                # the oracle's nearest itself, to the solutions' accuracy (a root known to
                # 1e-10 m + rad is known to ~1e-9 rad where σ_min is ~0.1): not a violation
                same = best_x is not None and float(np.abs(r.q - best_x).max()) < SAME_SOLUTION
                if not (r.success and r.complete and (same or np.linalg.norm(r.q - ref) <= best + 1e-9)):
                    nearest_bad += 1
                    same = "" if best_x is None else f", {float(np.abs(r.q - best_x).max()):.1e} rad from it"
                    cases.append((k, "nearest", f"ref {ref.round(6).tolist()}: got {r.q.round(6).tolist()} at "
                                  f"{np.linalg.norm(r.q - ref):.9g}, oracle's nearest at {best:.9g}{same}, "
                                  f"σ_min {sigma_min(chain, r.q):.2e} ({r.reason.value})"))
    return {"arm": name, "method": arm.solver_class.method, "label": arm.solver_class.label,
            "n": n, "generating_missed": gen_miss, "bad": bad, "incomplete": incomplete,
            "oracle_poses": min(n, n_oracle), "oracle_solutions": total_oracle, "missed": miss,
            "spurious": spurious, "oracle_missed": oracle_missed, "nearest_violations": nearest_bad,
            "duplicates": twins, "beyond_generating": beyond_generating,
            "ik_all_median_us": 1e6 * float(np.median(t_all)), "cases": cases}


def check_band(name, joint, n, seed, n_oracle=0):
    arm, chain = load(name)
    rng = np.random.default_rng(seed)
    far, empty, done, smins = 0, 0, 0, []
    oracle_solutions = oracle_missed = 0  # the other solutions of the pose, on the first n_oracle
    tries = 0
    while done < n and tries < 20 * n:
        tries += 1
        q = arm.random_q(rng=rng)
        t_s = singular_value(chain, q, joint, rng)
        if t_s is None:
            continue
        q[joint] = t_s + rng.choice([-1.0, 1.0]) * 10 ** rng.uniform(-10, -7)
        if not arm.within_limits(q):
            continue
        smins.append(sigma_min(chain, q))
        t = chain.fk(q)
        res = arm.ik_all(t)
        empty += not res
        if not any(O.angle_diff(r.q, q).max() < 1e-3 for r in res):
            far += 1
        if done < n_oracle:
            # every in-limit solution, not only the generating one: at a pose one of whose
            # solutions is singular, a method can lose the regular ones too
            for o in O.in_limit_solutions(chain, t, n_starts=300, rng=rng, extra_starts=q):
                oracle_solutions += 1
                oracle_missed += not any(O.angle_diff(o, r.q).max() < 1e-3 for r in res)
        done += 1
    return {"arm": name, "joint": joint + 1, "poses": done, "far": far, "empty": empty,
            "oracle_poses": min(done, n_oracle), "oracle_solutions": oracle_solutions,
            "oracle_missed": oracle_missed,
            "sigma_min": (float(np.min(smins)), float(np.max(smins))) if smins else (math.nan, math.nan)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000, help="random poses per arm")
    ap.add_argument("--oracle", type=int, default=1_000, help="of them, compared with the brute-force oracle")
    ap.add_argument("--band", type=int, default=2_000, help="poses per near-singular band")
    ap.add_argument("--band-oracle", type=int, default=50,
                    help="of them, every in-limit solution compared with the brute-force oracle's")
    ap.add_argument("--arms", nargs="*", default=list(ARMS), help=f"of {sorted(ARMS)}")
    ap.add_argument("--seed", type=int, default=20261219)
    ap.add_argument("--out", type=Path, help="also write the Markdown here")
    args = ap.parse_args(argv)
    lines = ["# offsetik: completeness per geometry class", "",
             f"offsetik {offsetik.__version__}; `python scripts/check_classes.py --n {args.n} "
             f"--oracle {args.oracle} --band {args.band}`", "",
             "| arm | class | poses | generating missed | bad | duplicates | incomplete "
             "| ik(T, q_ref) farther than the generating q | oracle poses (solutions) "
             "| missed | spurious | verified, the oracle missed | nearest violations | ik_all median |",
             "|---" * 14 + "|"]
    t0 = time.perf_counter()
    for name in args.arms:
        r = check_arm(name, args.n, args.oracle, args.seed)
        lines.append(f"| {name} | {r['label']} ({r['method']}) | {r['n']} | {r['generating_missed']} | "
                     f"{r['bad']} | {r['duplicates']} | {r['incomplete']} | {r['beyond_generating']} | "
                     f"{r['oracle_poses']} ({r['oracle_solutions']}) | "
                     f"{r['missed']} | {r['spurious']} | {r['oracle_missed']} | {r['nearest_violations']} | "
                     f"{r['ik_all_median_us']:.0f} µs |")
        print(lines[-1], flush=True)
        for k, what, detail in r["cases"][:20]:
            print(f"    pose {k}: {what} {detail}", flush=True)
    if args.band:
        lines += ["", "## Near-singular bands (distance 1e-10 … 1e-7 from a singular configuration)", "",
                  "| arm | joint moved to its singular value | poses | none within 1e-3 rad | empty "
                  "| σ_min range | oracle poses (solutions) | oracle solutions missed |",
                  "|---" * 8 + "|"]
        for name in args.arms:
            for joint, what in ((4, "q5 (wrist)"), (2, "q3 (elbow)"), (1, "q2 (shoulder)")):
                b = check_band(name, joint, args.band, args.seed + joint, args.band_oracle)
                lines.append(f"| {name} | {what} | {b['poses']} | {b['far']} | {b['empty']} | "
                             f"{b['sigma_min'][0]:.1e} … {b['sigma_min'][1]:.1e} | "
                             f"{b['oracle_poses']} ({b['oracle_solutions']}) | {b['oracle_missed']} |")
                print(lines[-1], flush=True)
    lines += ["", f"(wall time {time.perf_counter() - t0:.0f} s)"]
    if args.out:
        args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
