"""Check timed trajectories on random solvable paths of every bundled arm (issue 21's first target).

For each arm, random lines (orientation held or turned by SLERP) and arcs start at the FK of a
random in-limit configuration; each is tracked by ``arm.track`` from that configuration and
kept when it is solvable (every point solved, no restart), else drawn again.  The kept paths
are timed with ``TrajectoryResult.timed(arm, dt=0.002)`` and checked against computations
made here, none of which calls offsetik's kinematics:

* **limits at every sample**: the largest ``|qd| / v_max − 1`` and ``|qdd| / a_max − 1``
  (must be <= 1e-6);
* **the limits between samples, by finite differences of q alone**: for any motion with
  ``|q̈| <= a_max`` the second difference ``(q[k+1] − 2q[k] + q[k−1]) / dt²`` is within
  ``a_max`` and the mean velocity ``(q[k+1] − q[k]) / dt`` within ``v_max`` (both <= 1e-6
  over); the trapezoid residual ``|(q[k+1] − q[k]) / dt − (qd[k] + qd[k+1]) / 2|`` is at most
  ``a_max · dt / 4`` (ratio <= 1 + 1e-6);
* **qd and qdd are the derivatives of q**: q integrated from qd by the trapezoid rule
  matches q (<= 1e-4 rad) and qd integrated from qdd matches qd (<= 1 % of v_max; the
  acceleration switches between the samples at toppra's grid points, so that the
  trapezoid rule of qdd is only first-order there);
* **the positions are on the Cartesian path**: the tool pose of every sample (2 ms apart)
  by the FK of ``tests/_oracle.py`` (numpy; the URDF read with the standard library) against
  the analytic line or arc: distance of the tool position from it (m, <= 1e-6), for lines
  the orientation's angle from the path's (held, or the geodesic at the same fraction, by
  scipy's Rotation; rad, <= 1e-5: offsetik refines the path by positions), and the progress along the path never going back
  (the path fraction decreases by at most 1e-9 from one sample to the next);
* **at rest at both ends**: ``qd`` exactly 0 at the first and last sample, which are the
  path's first and last configurations (<= 1e-12 rad);
* **the duration against toppra's own optimum**, computed here by toppra directly with
  3000 uniform grid points on the cubic spline through the path's configurations: the
  ratio duration / optimum within [0.98, 1.02].

A tracked path whose configurations jump where the solutions fold near a singularity (the
tracker's steps are small enough not to call it a branch change, but no smooth joint motion
between the solved points keeps to the path) is refused by ``timed`` with a TimingError
naming the point; such paths are counted (with the smallest singular value of the oracle's
Jacobian at the named point, which shows the singularity) and another path is drawn.

Prints one table (a row per check, a column per arm, the worst value over the paths and
the bound) and exits 1 when a bound is broken, naming the arm, the path and the check.

Usage::

    python scripts/check_timing.py                 # 200 paths per arm
    python scripts/check_timing.py --paths 20 --arms ur5 --json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

import _oracle as O  # noqa: E402

import offsetik  # noqa: E402
from offsetik import paths  # noqa: E402

DT = 0.002
#: largest distance between consecutive points of the random paths (m): the geometric path
#: between them is the joint-space cubic spline, whose distance from the Cartesian path
#: grows as the fourth power of the spacing (offsetik refines it where it strays)
SPACING = 0.005
#: grid points of the reference optimum (uniform in the joint-space arc length)
REFERENCE_GRID = 3000

#: (key, what, bound, worst is the max (+1) or the min (-1))
CHECKS = (
    ("velocity_excess", "max |qd|/v_max - 1", 1e-6, 1),
    ("acceleration_excess", "max |qdd|/a_max - 1", 1e-6, 1),
    ("fd_velocity_excess", "max |dq/dt|/v_max - 1 (mean velocity)", 1e-6, 1),
    ("fd_acceleration_excess", "max |d2q/dt2|/a_max - 1 (2nd difference)", 1e-6, 1),
    ("trapezoid_ratio", "max trapezoid residual / (a_max dt/4)", 1 + 1e-6, 1),
    ("q_from_qd_rad", "max |q - q0 - int qd| (rad)", 1e-4, 1),
    ("qd_from_qdd", "max |qd - int qdd| / v_max", 1e-2, 1),
    ("position_error_m", "max FK distance from the path (m)", 1e-6, 1),
    ("orientation_error_rad", "max FK angle from the path's (rad, lines)", 1e-5, 1),
    ("backtrack", "max decrease of the path fraction", 1e-9, 1),
    ("end_velocity", "max |qd| at the ends (rad/s)", 0.0, 1),
    ("end_position_rad", "max |q - path's q| at the ends (rad)", 1e-12, 1),
    ("duration_ratio_max", "max duration / toppra optimum", 1.02, 1),
    ("duration_ratio_min", "min duration / toppra optimum", 0.98, -1),
)


def oracle_chain(arm):
    """The arm's chain read from its URDF by tests/_oracle.py, checked to be the same chain."""
    chain = O.Chain.from_urdf(arm.urdf_path, tip=arm.tip, base=arm.base)
    q = arm.random_q(20, rng=np.random.default_rng(1))
    err = np.abs(chain.fk(q) - np.stack([arm.fk(x) for x in q])).max()
    if err > 1e-9:
        raise SystemExit(f"{arm.name}: the oracle's FK differs from the arm's by {err:.1e}: "
                         "not the same chain (locked joints or a base offset?)")
    return chain


def _unit(v):
    return v / np.linalg.norm(v)


def random_path(arm, chain, rng):
    """A random line or arc (points 1 mm to SPACING apart) from the FK of a random in-limit
    start, tracked from that start; drawn again until fully solvable.

    Returns (the analytic path, the TrajectoryResult, the number of draws)."""
    draws = 0
    while True:
        draws += 1
        q0 = arm.random_q(rng=rng)
        T0 = chain.fk(q0)
        spacing = rng.uniform(0.001, SPACING)
        if rng.random() < 0.6:
            length = rng.uniform(0.05, 0.3)
            n = int(np.ceil(length / spacing)) + 1
            T1 = T0.copy()
            T1[:3, 3] += length * _unit(rng.normal(size=3))
            hold = bool(rng.random() < 0.5)
            if not hold:
                w = rng.uniform(0.05, 0.6) * _unit(rng.normal(size=3))
                T1[:3, :3] = Rotation.from_rotvec(w).as_matrix() @ T0[:3, :3]
            poses = paths.line(T0, T1, n, orientation="hold" if hold else "slerp")
            spec = {"kind": "line", "T0": T0, "T1": T1, "hold": hold}
        else:
            normal = _unit(rng.normal(size=3))
            e1 = _unit(np.cross(normal, rng.normal(size=3)))
            e2 = np.cross(normal, e1)
            r = rng.uniform(0.03, 0.15)
            centre = T0.copy()
            centre[:3, 3] -= r * e1  # T0 is at angle 0
            sweep = float(rng.uniform(0.5, 2 * np.pi) * rng.choice([-1, 1]))
            n = int(np.ceil(abs(sweep) * r / spacing)) + 1
            poses = paths.arc(centre, r, normal, n, sweep=sweep, x_axis=e1)
            spec = {"kind": "arc", "c": centre[:3, 3], "r": r, "normal": normal, "e1": e1,
                    "e2": e2, "sweep": sweep, "R": T0[:3, :3]}
        tr = arm.track(poses, q0)
        if tr.all_solved and not tr.restarted.any():
            return spec, tr, draws


def path_error(chain, spec, q):
    """(position error m, orientation error rad, largest backward step of the path
    fraction) of the oracle's FK of q against the analytic path."""
    T = chain.fk(q)
    p, R = T[:, :3, 3], T[:, :3, :3]
    if spec["kind"] == "line":
        p0, p1 = spec["T0"][:3, 3], spec["T1"][:3, 3]
        d = p1 - p0
        frac = (p - p0) @ d / (d @ d)
        lam = np.clip(frac, 0, 1)
        pos = np.linalg.norm(p - (p0 + lam[:, None] * d), axis=1)
        R0 = spec["T0"][:3, :3]
        if spec["hold"]:
            Rp = np.broadcast_to(R0, R.shape)
        else:
            w = Rotation.from_matrix(R0.T @ spec["T1"][:3, :3]).as_rotvec()
            Rp = R0 @ Rotation.from_rotvec(lam[:, None] * w).as_matrix()
    else:
        v = p - spec["c"]
        h = v @ spec["normal"]
        pos = np.hypot(h, np.linalg.norm(v - h[:, None] * spec["normal"], axis=1) - spec["r"])
        theta = np.unwrap(np.arctan2(v @ spec["e2"], v @ spec["e1"]))
        frac = theta / spec["sweep"]
        Rp = np.broadcast_to(spec["R"], R.shape)
    rot = Rotation.from_matrix(np.einsum("nji,njk->nik", Rp, R)).magnitude()
    back = max(0.0, float(-np.diff(frac).min())) if len(frac) > 1 else 0.0
    return float(pos.max()), float(rot.max()), back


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


def _cumtrapz(f, dt):
    return np.vstack([np.zeros((1, f.shape[1])), np.cumsum(dt * (f[1:] + f[:-1]) / 2, axis=0)])


def check_path(chain, spec, tr, tt) -> dict:
    """Every figure of CHECKS for one timed path."""
    q, qd, qdd, dt = tt.q, tt.qd, tt.qdd, tt.dt
    v, a = tt.velocity_limit, tt.acceleration_limit
    dq = np.diff(q, axis=0)
    d2 = (q[2:] - 2 * q[1:-1] + q[:-2]) / dt**2
    trap = np.abs(dq / dt - (qd[1:] + qd[:-1]) / 2)
    pe, oe, back = path_error(chain, spec, q)
    ratio = tt.duration / reference_optimum(tr, v, a)
    return {
        "velocity_excess": float((np.abs(qd) / v).max() - 1),
        "acceleration_excess": float((np.abs(qdd) / a).max() - 1),
        "fd_velocity_excess": float((np.abs(dq) / dt / v).max() - 1),
        "fd_acceleration_excess": float((np.abs(d2) / a).max() - 1) if len(d2) else -1.0,
        "trapezoid_ratio": float((trap / (a * dt / 4)).max()),
        "q_from_qd_rad": float(np.abs(q[0] + _cumtrapz(qd, dt) - q).max()),
        "qd_from_qdd": float((np.abs(_cumtrapz(qdd, dt) - qd) / v).max()),
        "position_error_m": pe,
        "orientation_error_rad": oe if spec["kind"] == "line" else 0.0,
        "backtrack": back,
        "end_velocity": float(np.abs(qd[[0, -1]]).max()),
        "end_position_rad": float(max(np.abs(q[0] - tr.q[0]).max(), np.abs(q[-1] - tr.q[-1]).max())),
        "duration_ratio_max": ratio,
        "duration_ratio_min": ratio,
    }


def _sigma_min(chain, q) -> float:
    J, _ = chain.jacobian(np.atleast_2d(q))
    return float(np.linalg.svd(J[0], compute_uv=False)[-1])


def check_arm(name, n_paths, seed=0, progress=None):
    """The worst of every check over n_paths random paths of the bundled arm ``name``,
    with the violations (path index, check, value) and the refused paths."""
    arm = offsetik.load(name)
    chain = oracle_chain(arm)
    rng = np.random.default_rng(seed)
    worst = {key: (-np.inf if sign > 0 else np.inf) for key, _, _, sign in CHECKS}
    violations, refused, times, draws, samples = [], [], [], 0, 0
    i = 0
    while i < n_paths:
        spec, tr, d = random_path(arm, chain, rng)
        draws += d
        t0 = time.perf_counter()
        try:
            tt = tr.timed(arm, dt=DT)
        except offsetik.TimingError as exc:
            k = exc.point
            refused.append({"kind": spec["kind"], "point": k, "points": len(tr), "message": str(exc),
                            "sigma_min": min(_sigma_min(chain, tr.q[k]),
                                             _sigma_min(chain, tr.q[min(k + 1, len(tr) - 1)]))})
            continue
        times.append(time.perf_counter() - t0)
        samples += len(tt)
        figures = check_path(chain, spec, tr, tt)
        for key, _, bound, sign in CHECKS:
            x = figures[key]
            worst[key] = max(worst[key], x) if sign > 0 else min(worst[key], x)
            if (x > bound) if sign > 0 else (x < bound):
                violations.append({"path": i, "kind": spec["kind"], "check": key, "value": x,
                                   "bound": bound, "points": len(tr)})
        i += 1
        if progress:
            progress(i, n_paths)
    worst.update(paths=n_paths, draws=draws, samples=samples, violations=violations, refused=refused,
                 refused_sigma_max=max((r["sigma_min"] for r in refused), default=0.0),
                 median_time_s=float(np.median(times)))
    return worst


def table(report) -> str:
    names = list(report)
    w = max(len(c[1]) for c in CHECKS) + 2
    col = max(11, *(len(n) + 2 for n in names))
    lines = ["check".ljust(w) + "bound".rjust(10) + "".join(n.rjust(col) for n in names)]
    lines.append("-" * len(lines[0]))
    for key, what, bound, sign in CHECKS:
        lines.append(what.ljust(w) + f"{'>=' if sign < 0 else '<='}{bound:.3g}".rjust(10)
                     + "".join(f"{report[n][key]:.3e}".rjust(col) for n in names))
    lines.append("-" * len(lines[0]))
    for key, what, fmt in (("paths", "paths checked", "d"), ("draws", "paths drawn (solvable or not)", "d"),
                           ("samples", "samples checked (2 ms)", "d")):
        lines.append(what.ljust(w) + "".rjust(10) + "".join(format(report[n][key], fmt).rjust(col) for n in names))
    lines.append("median time to time a path (ms)".ljust(w) + "".rjust(10)
                 + "".join(f"{1e3 * report[n]['median_time_s']:.1f}".rjust(col) for n in names))
    lines.append("paths refused by timed (solutions fold)".ljust(w) + "".rjust(10)
                 + "".join(str(len(report[n]["refused"])).rjust(col) for n in names))
    lines.append("  largest sigma_min of J at a refused point".ljust(w) + "".rjust(10)
                 + "".join(f"{report[n]['refused_sigma_max']:.1e}".rjust(col) for n in names))
    lines.append("violations".ljust(w) + "".rjust(10)
                 + "".join(str(len(report[n]["violations"])).rjust(col) for n in names))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--paths", type=int, default=200, help="random paths per arm (default 200)")
    ap.add_argument("--arms", nargs="+", default=None, help="default: every bundled arm")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true", help="print the figures as JSON instead of a table")
    args = ap.parse_args(argv)
    report = {}
    for name in args.arms or offsetik.bundled_robots():
        bar = None if args.json else offsetik.trajectory.ProgressBar(label=name)
        report[name] = check_arm(name, args.paths, args.seed, bar)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"timed at dt = {DT * 1e3:g} ms; seed {args.seed}; the worst value over the paths of each arm")
        print(table(report))
        for name, r in report.items():
            for v in r["violations"][:10]:
                print(f"VIOLATION {name} path {v['path']} ({v['kind']}, {v['points']} points): "
                      f"{v['check']} = {v['value']:.3e} (bound {v['bound']:.3g})")
            for ref in r["refused"][:3]:
                print(f"refused {name} ({ref['kind']}, {ref['points']} points, sigma_min "
                      f"{ref['sigma_min']:.1e} at the point): {ref['message']}")
    return 0 if not any(r["violations"] for r in report.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
