"""Check timed trajectories on random solvable paths of every bundled arm (issue 21's targets).

For each arm, random lines (orientation held or turned by SLERP) and arcs are tracked from a
random in-limit start; the solvable ones (every point solved, no restart) are timed with
``TrajectoryResult.timed(arm, dt=0.002)`` and checked against computations made here:

* every sample within the velocity and acceleration limits: the largest ``|qd| / v_max − 1``
  and ``|qdd| / a_max − 1`` (must be <= 1e-6);
* the positions on the Cartesian path (points at most SPACING = 5 mm apart): the arm's FK of every sample (2 ms apart) against the
  analytic line or arc: distance of the tool position from it (m) and, for lines, the
  orientation's angle from the path's (held or SLERP at the same fraction, rad);
* zero velocity at both ends;
* the duration against toppra's own optimum, computed here with 3000 uniform grid points on
  the cubic spline through the path's configurations (must be within 2 %).

Usage::

    python scripts/check_timing.py                 # 200 paths per arm
    python scripts/check_timing.py --paths 20 --json
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

import offsetik
from offsetik import paths
from offsetik.poses import _exp_so3, geodesic

DT = 0.002
#: largest distance between consecutive points of the random paths (m): the geometric path
#: between them is the joint-space cubic spline, whose distance from the Cartesian path
#: grows as the fourth power of the spacing
SPACING = 0.005
#: grid points of the reference optimum (uniform in the joint-space arc length)
REFERENCE_GRID = 3000


def random_path(arm, rng):
    """A random line or arc (points 1 to SPACING apart) from a random start, tracked;
    retried until fully solvable."""
    while True:
        q0 = arm.random_q(rng=rng)
        T0 = arm.fk(q0)
        spacing = rng.uniform(0.001, SPACING)
        if rng.random() < 0.6:
            d = rng.normal(size=3)
            length = rng.uniform(0.05, 0.3)
            n = int(np.ceil(length / spacing)) + 1
            d *= length / np.linalg.norm(d)
            T1 = T0.copy()
            T1[:3, 3] += d
            hold = bool(rng.random() < 0.5)
            if not hold:
                w = rng.normal(size=3)
                w *= rng.uniform(0.05, 0.6) / np.linalg.norm(w)
                T1[:3, :3] = _exp_so3(w[None])[0] @ T0[:3, :3]
            poses = paths.line(T0, T1, n, orientation="hold" if hold else "slerp")
            spec = {"kind": "line", "T0": T0, "T1": T1, "hold": hold}
        else:
            normal = rng.normal(size=3)
            normal /= np.linalg.norm(normal)
            r = rng.uniform(0.03, 0.15)
            e1, _ = paths._circle_basis(normal, None)
            centre = T0.copy()
            centre[:3, 3] -= r * e1
            sweep = rng.uniform(0.5, 2 * np.pi) * rng.choice([-1, 1])
            n = int(np.ceil(abs(sweep) * r / spacing)) + 1
            poses = paths.arc(centre, r, normal, n, sweep=sweep)
            spec = {"kind": "arc", "c": centre[:3, 3], "r": r, "normal": normal, "R": T0[:3, :3]}
        tr = arm.track(poses, q0)
        if tr.all_solved and not tr.restarted.any():
            return spec, tr


def _angle(R):
    return np.arccos(np.clip((np.trace(R, axis1=-2, axis2=-1) - 1) / 2, -1, 1))


def path_error(arm, spec, q):
    """(position error m, orientation error rad) of FK(q) against the analytic path."""
    T = arm.fk_batch(q)
    p = T[:, :3, 3]
    if spec["kind"] == "line":
        p0, p1 = spec["T0"][:3, 3], spec["T1"][:3, 3]
        d = p1 - p0
        lam = np.clip((p - p0) @ d / (d @ d), 0, 1)
        pos = np.linalg.norm(p - (p0 + lam[:, None] * d), axis=1)
        if spec["hold"]:
            R = np.broadcast_to(spec["T0"][:3, :3], T[:, :3, :3].shape)
        else:
            R = geodesic(spec["T0"][:3, :3], spec["T1"][:3, :3], lam)
    else:
        v = p - spec["c"]
        h = v @ spec["normal"]
        radial = np.linalg.norm(v - h[:, None] * spec["normal"], axis=1)
        pos = np.hypot(h, radial - spec["r"])
        R = np.broadcast_to(spec["R"], T[:, :3, :3].shape)
    rot = _angle(np.einsum("nji,njk->nik", R, T[:, :3, :3]))
    return float(pos.max()), float(rot.max())


def reference_optimum(tr, v, a):
    """toppra's optimal duration on a fine uniform grid, computed here (not by offsetik)."""
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as tc

    Q = tr.q
    keep = np.concatenate([[True], np.abs(np.diff(Q, axis=0)).max(axis=1) > 1e-12])
    Q = Q[keep]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Q, axis=0), axis=1))])
    path = toppra.SplineInterpolator(s, Q)
    grid = np.linspace(0, s[-1], REFERENCE_GRID)
    inst = algo.TOPPRA([tc.JointVelocityConstraint(v), tc.JointAccelerationConstraint(
        a, discretization_scheme=tc.DiscretizationType.Interpolation)], path, gridpoints=grid,
        parametrizer="ParametrizeConstAccel")
    _, sd, _ = inst.compute_parameterization(0.0, 0.0)
    return float(np.sum(2 * np.diff(grid) / (sd[1:] + sd[:-1])))


def check_arm(name, n_paths, seed=0, progress=None):
    arm = offsetik.load(name)
    rng = np.random.default_rng(seed)
    worst = {"velocity_excess": -np.inf, "acceleration_excess": -np.inf, "position_error_m": 0.0,
             "orientation_error_rad": 0.0, "end_velocity": 0.0, "duration_ratio_max": 0.0,
             "duration_ratio_min": np.inf}
    times = []
    for i in range(n_paths):
        spec, tr = random_path(arm, rng)
        t0 = time.perf_counter()
        tt = tr.timed(arm, dt=DT)
        times.append(time.perf_counter() - t0)
        v, a = tt.velocity_limit, tt.acceleration_limit
        worst["velocity_excess"] = max(worst["velocity_excess"], float((np.abs(tt.qd) / v).max() - 1))
        worst["acceleration_excess"] = max(worst["acceleration_excess"],
                                           float((np.abs(tt.qdd) / a).max() - 1))
        pe, oe = path_error(arm, spec, tt.q)
        worst["position_error_m"] = max(worst["position_error_m"], pe)
        if spec["kind"] == "line":
            worst["orientation_error_rad"] = max(worst["orientation_error_rad"], oe)
        worst["end_velocity"] = max(worst["end_velocity"], float(np.abs(tt.qd[[0, -1]]).max()))
        ratio = tt.duration / reference_optimum(tr, v, a)
        worst["duration_ratio_max"] = max(worst["duration_ratio_max"], ratio)
        worst["duration_ratio_min"] = min(worst["duration_ratio_min"], ratio)
        if progress:
            progress(i + 1, n_paths)
    worst["paths"] = n_paths
    worst["median_time_s"] = float(np.median(times))
    return worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--paths", type=int, default=200, help="random paths per arm (default 200)")
    ap.add_argument("--arms", nargs="+", default=None, help="default: every bundled arm")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    report = {}
    for name in args.arms or offsetik.bundled_robots():
        bar = None if args.json else offsetik.trajectory.ProgressBar(label=name)
        report[name] = check_arm(name, args.paths, args.seed, bar)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        for name, r in report.items():
            print(f"{name}: {r['paths']} paths; max |qd|/v - 1 = {r['velocity_excess']:.2e}, "
                  f"max |qdd|/a - 1 = {r['acceleration_excess']:.2e}; FK off the path "
                  f"{r['position_error_m']:.2e} m, {r['orientation_error_rad']:.2e} rad; end "
                  f"velocity {r['end_velocity']:.1e}; duration / optimum "
                  f"{r['duration_ratio_min']:.4f}..{r['duration_ratio_max']:.4f}; "
                  f"median {1e3 * r['median_time_s']:.1f} ms per path")
    ok = all(r["velocity_excess"] <= 1e-6 and r["acceleration_excess"] <= 1e-6
             and r["position_error_m"] <= 1e-6 and r["end_velocity"] == 0.0
             and r["duration_ratio_max"] <= 1.02 for r in report.values())
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
