#!/usr/bin/env python
"""Reproduce the experiments of the source paper's Sections 3.1-3.3 on the HSR-BR606.

Usage::

    python scripts/reproduce_paper.py --out DIR            # full run (100 repetitions)
    python scripts/reproduce_paper.py --quick --out DIR    # CI run, well under a minute

Writes ``DIR/report.md`` (tables headed with the paper's names: Table III, IV, V and
Fig. 7, 9, 10, 12, 13, 14), the PNG plots it links to, and ``DIR/results.json`` with every
number of the report.

Needs matplotlib (``pip install 'offsetik[plots]'``).  The Section 3.3 comparison peer is
Robotics Toolbox for Python's ``ikine_LM`` (``pip install 'offsetik[bench]'``); without it
the report says so in that section and the script still succeeds.

Units: metres and radians in every computation; tables state their units (the paper's
tables use 1e-6 rad, 1e-6 (m + rad), seconds and milliseconds).
"""

from __future__ import annotations

import argparse
import datetime
import importlib.metadata
import json
import math
import os
import platform
import re
import sys
import time
import warnings
from pathlib import Path

import numpy as np

# ----------------------------------------------------------------------------- the paper
POSE_A_DEG = (20.0, 90.0, 30.0, 10.0, -90.0, 0.0)
POSE_B_DEG = (-80.0, 50.0, 15.0, -80.0, 0.0, 10.0)
N_AB = 1000
#: Section 3.2's start pose "0° 90° 0° −90° 0°" with the missing value read as θ4 = 0
#: (see the report for why); the tool axis is then vertical, pointing down.
RECT_START_DEG = (0.0, 90.0, 0.0, 0.0, -90.0, 0.0)
RECT_SIDE = 0.5
RECT_PER_SIDE = 20
RECT_PLANE = "yz"
TOLS_FIG9 = (1e-5, 1e-6, 1e-7)
PAPER_TOL = 1e-6
OUR_TOL = 1e-10

PAPER = {
    "machine": "MATLAB 2019b, Intel Core i5-7400 3.00 GHz, 16 GB RAM",
    "table3": {  # 1e-6 rad, rows min/max/mean/std, joints 1..6
        "Min": (-0.116, -1.44, -2.71, -2.02, -0.857, -13.5),
        "Max": (1.17, 1.04, 2.27, 14.6, 1.67, 1.95),
        "Mean": (0.0186, 0.0476, 0.134, 0.223, 0.0932, 0.208),
        "Std": (0.0921, 0.153, 0.369, 1.17, 0.229, 1.08),
    },
    "fig7_mean_e": 1.09e-7,
    "fig7_std_e": 2.07e-7,
    "fig7_peak_dang": 9.698e-7,
    "fig9_max_iter": {1e-5: 5, 1e-6: 9, 1e-7: 12},
    "fig10_ms_per_solve": {1e-7: 0.393, 1e-6: 0.346, 1e-5: 0.263},
    "fig10_s_per_trajectory": {1e-7: 0.255, 1e-6: 0.149, 1e-5: 0.215},
    "rect_ms_mean": 14.43,
    "rect_ms_std": 1.66,
    "rect_ms_range": (11.0, 20.0),
    "rect_max_iter": 4,
    "rect_peak_dev_m": (8.989e-7, 8.452e-7),
    "table4": {"proposed": (0.067, 0.946, 0.173), "IJT": (0.242, 0.959, 0.265)},
    "table5": {"proposed": (0.00119, 0.01438), "IJT": (0.02846, 2.09050)},
}


# ----------------------------------------------------------------------------- helpers
def rot_angle(R: np.ndarray) -> float:
    """Rotation angle (radians) of a rotation matrix, robust near 0 and π."""
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    s = 0.5 * math.sqrt((R[2, 1] - R[1, 2]) ** 2 + (R[0, 2] - R[2, 0]) ** 2 + (R[1, 0] - R[0, 1]) ** 2)
    return math.atan2(s, c)


def fk_errors(arm, Q: np.ndarray, targets: np.ndarray):
    """Position (m) and orientation (rad) errors of configurations against targets, by FK."""
    dp = np.empty(len(Q))
    da = np.empty(len(Q))
    dev = np.empty((len(Q), 3))
    for i, (q, T) in enumerate(zip(Q, targets)):
        Tq = arm.fk(q)
        dev[i] = Tq[:3, 3] - T[:3, 3]
        dp[i] = np.linalg.norm(dev[i])
        da[i] = rot_angle(Tq[:3, :3].T @ T[:3, :3])
    return dp, da, dev


def stats(x) -> dict:
    """Min, max, mean, std and median of an array, as floats."""
    x = np.asarray(x, dtype=float)
    return {"min": float(x.min()), "max": float(x.max()), "mean": float(x.mean()),
            "std": float(x.std()), "median": float(np.median(x))}


def fmt(x: float, digits: int = 3) -> str:
    """A number with ``digits`` significant digits ('–' for None/NaN)."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    if x == 0:
        return "0"
    if abs(x) >= 1e4 or abs(x) < 1e-3:
        return f"{x:.{digits}g}"
    return f"{x:.{digits}g}"


def ratio(paper: float, ours: float) -> str:
    """``paper ÷ ours`` as 'N×' (how many times faster/smaller ours is)."""
    if not ours or not math.isfinite(ours):
        return "–"
    return f"{paper / ours:.2g}×"


def md_table(header: list[str], rows: list[list[str]]) -> list[str]:
    """Lines of a Markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def version_of(dist: str) -> str:
    """Installed version of a distribution, or 'not installed'."""
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def machine() -> dict:
    """Platform, CPU model and count, load average and Python version of this machine."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    load = None
    if hasattr(os, "getloadavg"):
        try:
            load = [round(x, 2) for x in os.getloadavg()]
        except OSError:
            load = None
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu": cpu or "unknown",
        "cpu_count": os.cpu_count(),
        "cpus_usable": usable,
        "load_average_at_start": load,
        "python": platform.python_version(),
    }


def versions() -> dict:
    """Versions of offsetik and of the packages the figures depend on."""
    return {name: version_of(dist) for name, dist in (
        ("offsetik", "offsetik"), ("numpy", "numpy"), ("pinocchio", "pin"),
        ("matplotlib", "matplotlib"), ("roboticstoolbox-python", "roboticstoolbox-python"),
        ("spatialmath-python", "spatialmath-python"),
    )}


# ----------------------------------------------------------------------------- Section 3.1
def section_31(arm, cfg, plt, out: Path) -> tuple[list[str], dict]:
    """Sec. 3.1: Pose A -> B quintic; Table III, Fig. 7, Fig. 9, Fig. 10."""
    from offsetik import paths

    qA = np.radians(POSE_A_DEG)
    qB = np.radians(POSE_B_DEG)
    Q = paths.quintic(qA, qB, N_AB)
    targets = np.array([arm.fk(q) for q in Q])
    res: dict = {}

    # Every run below is timed; the first repetition also provides the solutions.
    reps = cfg["reps_31"]
    reps_exact = cfg["reps_31_exact"]
    timing: dict = {}
    per_point: dict = {}

    def timed_independent(seed: str, tol: float, n_rep: int):
        ik = arm.ik
        pts = np.empty((n_rep, N_AB))
        totals = np.empty(n_rep)
        first = []
        for r in range(n_rep):
            t_start = time.perf_counter()
            for k in range(N_AB):
                t0 = time.perf_counter()
                sol = ik(targets[k], tol=tol, seed=seed)
                pts[r, k] = time.perf_counter() - t0
                if r == 0:
                    first.append(sol)
            totals[r] = time.perf_counter() - t_start
        return first, pts, totals

    def timed_tracking(tol: float, n_rep: int):
        pts = np.empty((n_rep, N_AB))
        totals = np.empty(n_rep)
        first = None
        for r in range(n_rep):
            tr = arm.track(targets, qA, tol=tol)
            first = tr if first is None else first
            pts[r] = tr.time
            totals[r] = tr.total_time
        return first, pts, totals

    # tracking: each point seeded by the previous solution (the way a trajectory is solved)
    tracks = {}
    for tol in TOLS_FIG9 + (OUR_TOL,):
        tracks[tol], pts, totals = timed_tracking(tol, reps if tol in TOLS_FIG9 else 1)
        timing["tracking", tol] = {"per_solve": stats(pts), "per_trajectory": stats(totals), "reps": len(totals)}
        per_point["tracking", tol] = np.median(pts, axis=0)
    # independent solves from the matrix alone (the paper's input), paper seed and default seed
    indep = {}
    for seed, mode, n_rep in (("paper", "paper seed", reps), ("exact", "default seed", reps_exact)):
        for tol in TOLS_FIG9 + (OUR_TOL,):
            indep[seed, tol], pts, totals = timed_independent(seed, tol, n_rep if tol in TOLS_FIG9 else 1)
            timing[mode, tol] = {"per_solve": stats(pts), "per_trajectory": stats(totals), "reps": len(totals)}
            per_point[mode, tol] = np.median(pts, axis=0)

    # ---- Table III: per-joint differences, tracking at 1e-6 and 1e-10
    lines = ["## Sec. 3.1 — Accuracy and efficiency (Pose A → Pose B)", ""]
    lines += [
        f"Pose A = {POSE_A_DEG}°, Pose B = {POSE_B_DEG}°; {N_AB} points of the joint-space "
        "quintic (zero velocity and acceleration at both ends, `offsetik.paths.quintic`); "
        "targets by FK, then IK.  Three ways of solving are measured:",
        "",
        "* **tracking** — `arm.track(poses, q_A, tol=…)`: each point's reference is the "
        "previous solution (how a trajectory is solved in practice);",
        "* **independent, paper seed** — `arm.ik(T, tol=…, seed=\"paper\")` per pose, from the "
        "matrix alone: the paper's algorithm (Eq. 10 seed, then Newton);",
        "* **independent, default seed** — `arm.ik(T, tol=…)` (offsetik's exact-offset seed).",
        "",
    ]
    on_branch = {}
    for seed in ("paper", "exact"):
        d = np.array([r.q for r in indep[seed, PAPER_TOL]]) - Q
        on_branch[seed] = int(np.sum(np.abs(d).max(axis=1) < 1e-3))
    lines += [
        f"Solving each pose independently, without a reference, returns the solver's default "
        f"branch; it is the interpolated configuration's branch for {on_branch['paper']} of "
        f"{N_AB} poses (paper seed) and {on_branch['exact']} of {N_AB} (default seed) — the "
        "others are another exact solution of the same pose.  Table III therefore compares "
        "the **tracked** solutions with the interpolated angles, as the paper does.",
        "",
        "### Table III — Statistical analysis of differences of the IK solution for each joint",
        "",
    ]
    t3 = {}
    for tol in (PAPER_TOL, OUR_TOL):
        D = (tracks[tol].q - Q) * 1e6
        t3[tol] = {
            "Min": D.min(axis=0).tolist(), "Max": D.max(axis=0).tolist(),
            "Mean": D.mean(axis=0).tolist(), "Std": D.std(axis=0).tolist(),
        }
    header = ["", "source"] + [f"Joint {j} (1e-6 rad)" for j in range(1, 7)]
    rows = []
    for stat in ("Min", "Max", "Mean", "Std"):
        rows.append([stat, "paper (tol 1e-6)"] + [fmt(v) for v in PAPER["table3"][stat]])
        rows.append([stat, "ours (tol 1e-6)"] + [fmt(v) for v in t3[PAPER_TOL][stat]])
        rows.append([stat, "ours (tol 1e-10)"] + [fmt(v) for v in t3[OUR_TOL][stat]])
    lines += md_table(header, rows) + [""]
    res["table3"] = {str(k): v for k, v in t3.items()}

    # ---- Fig. 7: error distribution at tolerance 1e-6
    tr6 = tracks[PAPER_TOL]
    dp, da, _ = fk_errors(arm, tr6.q, targets)
    e = dp + da
    dp_i = np.array([r.position_error for r in indep["paper", 1e-6]])
    da_i = np.array([r.orientation_error for r in indep["paper", 1e-6]])
    fig, ax = plt.subplots(figsize=(9, 4))
    idx = np.arange(1, N_AB + 1)
    floor = 1e-18
    ax.semilogy(idx, np.maximum(e, floor), label="synthetical error e = ‖dP‖ + ‖dAng‖", lw=1.2)
    ax.semilogy(idx, np.maximum(dp, floor), label="‖dP‖ (m)", lw=0.8)
    ax.semilogy(idx, np.maximum(da, floor), label="‖dAng‖ (rad)", lw=0.8)
    ax.axhline(PAPER_TOL, color="k", ls="--", lw=0.8, label="tolerance 1e-6")
    ax.set_xlabel("trajectory point")
    ax.set_ylabel("error (m, rad)")
    ax.set_title("Fig. 7 — error distribution, Pose A → B, tol 1e-6 (tracking; FK-verified)")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(out / "fig07_error_distribution.png", dpi=110)
    plt.close(fig)
    lines += [
        "### Fig. 7 — The distribution of the error and its components during convergence",
        "",
        "![Fig. 7](fig07_error_distribution.png)",
        "",
    ]
    lines += md_table(
        ["tol 1e-6", "mean e", "std e", "max e", "peak ‖dAng‖", "points solved"],
        [
            ["paper", fmt(PAPER["fig7_mean_e"]), fmt(PAPER["fig7_std_e"]), "< 1e-6",
             fmt(PAPER["fig7_peak_dang"]), "1000 / 1000"],
            ["ours, tracking (FK)", fmt(e.mean()), fmt(e.std()), fmt(e.max()), fmt(da.max()),
             f"{tr6.n_solved} / {N_AB}"],
            ["ours, independent paper seed", fmt((dp_i + da_i).mean()), fmt((dp_i + da_i).std()),
             fmt((dp_i + da_i).max()), fmt(da_i.max()),
             f"{sum(r.success for r in indep['paper', 1e-6])} / {N_AB}"],
        ],
    ) + [""]
    res["fig7"] = {"tracking": stats(e), "independent_paper_seed": stats(dp_i + da_i),
                   "peak_dang": float(da.max())}

    # ---- Fig. 9: iterations at 1e-5, 1e-6, 1e-7
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.5), sharey=True)
    it_rows = []
    res["fig9"] = {}
    for ax, tol in zip(axes, TOLS_FIG9):
        itp = np.array([r.iterations for r in indep["paper", tol]])
        ite = np.array([r.iterations for r in indep["exact", tol]])
        itt = tracks[tol].iterations
        ax.plot(idx, itp, ".", ms=2, label="paper seed")
        ax.plot(idx, ite, ".", ms=2, label="default seed")
        ax.plot(idx, itt, ".", ms=2, label="tracking")
        ax.axhline(PAPER["fig9_max_iter"][tol], color="k", ls="--", lw=0.8, label="paper's max")
        ax.set_title(f"tol {tol:g}")
        ax.set_xlabel("trajectory point")
        it_rows.append([f"{tol:g}", str(PAPER["fig9_max_iter"][tol]), str(int(itp.max())),
                        f"{itp.mean():.2f}", str(int(ite.max())), f"{ite.mean():.2f}",
                        str(int(itt.max())), f"{itt.mean():.2f}"])
        res["fig9"][str(tol)] = {"paper_max": PAPER["fig9_max_iter"][tol],
                                 "paper_seed": [int(itp.max()), float(itp.mean())],
                                 "default_seed": [int(ite.max()), float(ite.mean())],
                                 "tracking": [int(itt.max()), float(itt.mean())]}
    axes[0].set_ylabel("Newton iterations")
    axes[0].legend(fontsize=7)
    fig.suptitle("Fig. 9 — number of iterations for different tolerances")
    fig.tight_layout()
    fig.savefig(out / "fig09_iterations.png", dpi=110)
    plt.close(fig)
    lines += [
        "### Fig. 9 — The number of iterations for different tolerance",
        "",
        "![Fig. 9](fig09_iterations.png)",
        "",
        "Iterations are Newton steps after the analytic seed (0 when the seed is already "
        "within tolerance).",
        "",
    ]
    lines += md_table(
        ["tolerance", "paper max", "paper seed max", "mean", "default seed max", "mean",
         "tracking max", "mean"], it_rows) + [""]

    # ---- Fig. 10: time per solve and per 1000-point trajectory (measured above)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4), gridspec_kw={"width_ratios": [2, 1]})
    for tol in TOLS_FIG9:
        ax1.semilogy(idx, per_point["paper seed", tol] * 1e3, lw=0.7, label=f"paper seed, tol {tol:g}")
    ax1.semilogy(idx, per_point["tracking", 1e-6] * 1e3, lw=0.7, label="tracking, tol 1e-6")
    ax1.set_xlabel("trajectory point")
    ax1.set_ylabel("time per solve (ms, median over repetitions)")
    ax1.legend(fontsize=7)
    labels, means, pmeans = [], [], []
    for tol in TOLS_FIG9:
        labels.append(f"{tol:g}")
        means.append(timing["paper seed", tol]["per_trajectory"]["mean"])
        pmeans.append(PAPER["fig10_s_per_trajectory"][tol])
    x = np.arange(3)
    ax2.bar(x - 0.2, pmeans, 0.4, label="paper (MATLAB)")
    ax2.bar(x + 0.2, means, 0.4, label="ours, paper seed")
    ax2.set_xticks(x, labels)
    ax2.set_xlabel("tolerance")
    ax2.set_ylabel(f"s per {N_AB}-point trajectory (mean)")
    ax2.legend(fontsize=7)
    fig.suptitle("Fig. 10 — computation time per solve and per 1000-point trajectory")
    fig.tight_layout()
    fig.savefig(out / "fig10_time.png", dpi=110)
    plt.close(fig)
    lines += [
        "### Fig. 10 — The computation time of single joint configuration and of 1000 joint configurations",
        "",
        "![Fig. 10](fig10_time.png)",
        "",
        f"Repetitions: {reps} of the {N_AB}-point trajectory ({reps_exact} for the default "
        "seed).  *Per solve* is one `arm.ik` call (or one tracked point), timed with "
        "`time.perf_counter`; *per trajectory* is the whole loop.  Ratios are paper ÷ ours "
        "(how many times faster we are) for the paper-seed rows, which do the paper's work: "
        "one solve per pose from the matrix alone, with the paper's seed.",
        "",
    ]
    rows = []
    for tol in TOLS_FIG9:
        p_ms = PAPER["fig10_ms_per_solve"][tol]
        p_s = PAPER["fig10_s_per_trajectory"][tol]
        for mode in ("paper seed", "default seed", "tracking"):
            t = timing[mode, tol]
            ms = t["per_solve"]["mean"] * 1e3
            med = t["per_solve"]["median"] * 1e3
            s = t["per_trajectory"]["mean"]
            same = mode == "paper seed"
            rows.append([f"{tol:g}", mode, f"{p_ms:.3f}", f"{ms:.4f}", f"{med:.4f}",
                         ratio(p_ms, ms) if same else "–", f"{p_s:.3f}", f"{s:.4f}",
                         f"{t['per_trajectory']['std']:.4f}", ratio(p_s, s) if same else "–"])
    lines += md_table(
        ["tol", "ours", "paper ms/solve", "ours mean ms/solve", "ours median", "ratio",
         "paper s/traj", "ours mean s/traj", "ours std", "ratio"], rows) + [""]
    lines += [
        "The paper's own figures are not mutually consistent (0.346 ms/solve × 1000 = 0.346 s, "
        "but 0.149 s per trajectory at the same tolerance); each is compared as stated.",
        "",
    ]
    res["fig10"] = {f"{mode}|{tol:g}": v for (mode, tol), v in timing.items()}
    res["sec31_points_on_interpolated_branch"] = on_branch
    return lines, res


# ----------------------------------------------------------------------------- Section 3.2
def section_32(arm, cfg, plt, out: Path) -> tuple[list[str], dict, dict]:
    """Sec. 3.2: the 0.5 m rectangle; Fig. 12, 13, 14 and the time per rectangle."""
    from offsetik import paths

    q0 = np.radians(RECT_START_DEG)
    T0 = arm.fk(q0)
    z = T0[:3, 2]
    res: dict = {"start_deg": RECT_START_DEG, "tool_axis": z.tolist(),
                 "start_position": T0[:3, 3].tolist()}
    alt = arm.fk(np.radians((0.0, 90.0, 0.0, -90.0, 0.0, 0.0)))[:3, 2]
    lines = ["## Sec. 3.2 — Motion planning (the 0.5 m rectangle)", ""]
    lines += [
        "**The start pose.**  The paper gives five angles, \"0° 90° 0° −90° 0°\" (docs/errata.md item "
        "6).  Appending the sixth as θ6 = 0, i.e. (0, 90, 0, −90, 0, 0)°, puts the tool axis "
        f"along ({', '.join(f'{v:+.3f}' for v in alt)}): horizontal, whatever θ6 is, since θ6 "
        "turns about that axis.  Reading the missing value as one of the two zeros in the "
        "middle (θ3 = θ4 = 0) gives **(0, 90, 0, 0, −90, 0)°**, which has the same −90° at θ5 "
        "and 0° at θ6 as Pose A and a **vertical tool axis**: "
        f"z_tool = ({', '.join(f'{v:+.3f}' for v in z)}) (checked: |z_tool · (0, 0, −1) − 1| = "
        f"{abs(float(z @ (0, 0, -1)) - 1):.1e}), at p = "
        f"({', '.join(f'{v:.4f}' for v in T0[:3, 3])}) m.  We use it; so the sixth value is 0°, "
        "at θ4.",
        "",
    ]
    if abs(float(z @ (0, 0, -1)) - 1) > 1e-9:
        raise SystemExit("internal check failed: the rectangle's start pose is not tool-down")

    # ---- which plane: scan the base planes, clockwise and counter-clockwise
    n_scan = cfg["scan_per_side"]
    scan = []
    for plane in ("xy", "yx", "xz", "zx", "yz", "zy"):
        for cw in (True, False):
            P = paths.rectangle(T0, RECT_SIDE, RECT_SIDE, n_scan, plane=plane, clockwise=cw)
            tr = arm.track(P, q0, tol=PAPER_TOL, max_step=math.inf)
            limited = sorted({int(m) + 1 for r in np.array(tr.reasons)[~tr.success]
                              for m in re.findall(r"violates \w+ \(q\[(\d)\]\)", r)})
            scan.append((plane, cw, tr.n_solved, len(P), limited))
    res["plane_scan"] = [list(s) for s in scan]
    lines += [
        "**The plane.**  \"Clockwise\" and \"0.5 m sides\" leave the plane and the first "
        "direction open.  Starting at that pose as a corner, a 0.5 m square in each plane of "
        f"the base frame ({n_scan} points per side, tol 1e-6, joint limits of Table II; "
        "reachability only, no continuity check) is solved for this many points:",
        "",
    ]
    lines += md_table(
        ["plane (first side, second axis)", "direction about u × v", "points solved",
         "joints whose limits the failing points violate"],
        [[p, "clockwise" if cw else "counter-clockwise", f"{k} / {n}",
          ", ".join(f"q{j}" for j in lim) or "–"] for p, cw, k, n, lim in scan],
    ) + [""]
    full = [f"{p} {'clockwise' if cw else 'counter-clockwise'}" for p, cw, k, n, _ in scan if k == n]
    horiz = [s for s in scan if s[0] in ("xy", "yx")]
    lines += [
        f"Squares solved at every point: {', '.join(full) or 'none'}.  "
        + (
            "No horizontal square (planes xy/yx) is: their failing points leave the range of "
            f"joint(s) {', '.join(sorted({f'q{j}' for s in horiz for j in s[4]}))} (±96.5° for "
            "q5) — with the tool held vertical, θ5 ≈ −(θ2 + θ3) must stay above −96.5° and is "
            "−90° at the start.  "
            if all(k < n for _, _, k, n, _ in horiz) else ""
        )
        + "We run the square in the vertical **y–z plane** through the start "
        "(normal +x, the arm's forward direction): `paths.rectangle(T0, 0.5, 0.5, 20, "
        "plane=\"yz\", clockwise=True)`, i.e. +y, then −z, then −y, then +z — clockwise as seen "
        "from in front of the robot (from +x).  80 points, 20 per side with the corners "
        "repeated (points 20/21, 40/41, 60/61 coincide, as the paper's Sec. 3.3 says), "
        "orientation held, tolerance 1e-6.",
        "",
    ]

    poses = paths.rectangle(T0, RECT_SIDE, RECT_SIDE, RECT_PER_SIDE, plane=RECT_PLANE, clockwise=True)
    tr6 = arm.track(poses, q0, tol=PAPER_TOL)
    tr10 = arm.track(poses, q0, tol=OUR_TOL)
    dp, da, dev = fk_errors(arm, tr6.q, poses)
    dp10, da10, _ = fk_errors(arm, tr10.q, poses)
    idx = np.arange(1, len(poses) + 1)

    # ---- Fig. 12: joint trajectories
    fig, ax = plt.subplots(figsize=(9, 4))
    for j in range(6):
        ax.plot(idx, np.degrees(tr6.q[:, j]), ".-", ms=3, lw=1, label=f"joint {j + 1}")
    ax.set_xlabel("path point")
    ax.set_ylabel("joint angle (deg)")
    ax.set_title("Fig. 12 — joint trajectories for the rectangular path (tol 1e-6)")
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(out / "fig12_joint_trajectories.png", dpi=110)
    plt.close(fig)
    lines += [
        "### Fig. 12 — The joint trajectories for the rectangular path",
        "",
        "![Fig. 12](fig12_joint_trajectories.png)",
        "",
        f"Points solved: {tr6.n_solved} / {len(poses)} at tol 1e-6, {tr10.n_solved} / "
        f"{len(poses)} at tol 1e-10.  Largest joint step between consecutive points "
        f"{tr6.max_joint_step:.4f} rad (continuity threshold {tr6.max_step:g} rad): the "
        f"trajectories are continuous.  Iterations: max {int(tr6.iterations.max())}, mean "
        f"{tr6.iterations.mean():.2f} (paper, Fig. 15: max {PAPER['rect_max_iter']}).",
        "",
    ]

    # ---- Fig. 13: error along the path
    fig, ax = plt.subplots(figsize=(9, 4))
    floor = 1e-18
    ax.semilogy(idx, np.maximum(dp + da, floor), ".-", ms=3, lw=1, label="e = ‖dP‖ + ‖dAng‖ (tol 1e-6)")
    ax.semilogy(idx, np.maximum(dp, floor), lw=0.8, label="‖dP‖ (m)")
    ax.semilogy(idx, np.maximum(da, floor), lw=0.8, label="‖dAng‖ (rad)")
    ax.semilogy(idx, np.maximum(dp10 + da10, floor), lw=0.8, ls=":", label="e at tol 1e-10")
    ax.axhline(PAPER_TOL, color="k", ls="--", lw=0.8)
    ax.set_xlabel("path point")
    ax.set_ylabel("error (m, rad)")
    ax.set_title("Fig. 13 — error along the rectangular path (FK-verified)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fig13_path_error.png", dpi=110)
    plt.close(fig)
    lines += [
        "### Fig. 13 — The distribution of the error along the path",
        "",
        "![Fig. 13](fig13_path_error.png)",
        "",
    ]
    lines += md_table(
        ["", "max e", "mean e", "max ‖dP‖ (m)", "max ‖dAng‖ (rad)"],
        [["paper (tol 1e-6)", "< 1e-6", "–", "≈ 9e-7", "< 1e-7"],
         ["ours, tol 1e-6", fmt((dp + da).max()), fmt((dp + da).mean()), fmt(dp.max()), fmt(da.max())],
         ["ours, tol 1e-10", fmt((dp10 + da10).max()), fmt((dp10 + da10).mean()), fmt(dp10.max()),
          fmt(da10.max())]],
    ) + [""]

    # ---- Fig. 14: planned vs actual and per-axis deviation
    reached = np.array([arm.fk(q)[:3, 3] for q in tr6.q])
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    ax1.plot(poses[:, 1, 3], poses[:, 2, 3], "o", mfc="none", color="tab:red", ms=7, label="planned")
    ax1.plot(reached[:, 1], reached[:, 2], "*", color="tab:blue", ms=5, label="reached (FK of IK)")
    for k, lab in zip((0, 20, 40, 60), "1234"):
        ax1.annotate(lab, poses[k, 1:3, 3], textcoords="offset points", xytext=(6, 6))
    ax1.set_xlabel("y (m)")
    ax1.set_ylabel("z (m)")
    ax1.set_aspect("equal")
    ax1.set_title(f"(a) path in the y–z plane at x = {T0[0, 3]:.4f} m")
    ax1.legend(fontsize=8)
    for a, name in enumerate("xyz"):
        ax2.plot(idx, dev[:, a], ".-", ms=3, lw=0.8, label=f"{name}")
    ax2.set_xlabel("path point")
    ax2.set_ylabel("reached − planned (m)")
    ax2.set_title("(b) deviation per axis, tol 1e-6")
    ax2.legend(fontsize=8)
    fig.suptitle("Fig. 14 — actual tracking of the rectangular path")
    fig.tight_layout()
    fig.savefig(out / "fig14_tracking.png", dpi=110)
    plt.close(fig)
    worst = np.argsort(-np.abs(dev).max(axis=1))[:2]
    lines += [
        "### Fig. 14 — Actual tracking of the rectangular path",
        "",
        "![Fig. 14](fig14_tracking.png)",
        "",
        f"Largest per-axis deviations: point {worst[0] + 1} "
        f"({'xyz'[int(np.argmax(np.abs(dev[worst[0]])))]}: {np.abs(dev[worst[0]]).max():.3g} m) and "
        f"point {worst[1] + 1} ({'xyz'[int(np.argmax(np.abs(dev[worst[1]])))]}: "
        f"{np.abs(dev[worst[1]]).max():.3g} m); the paper's were points 12 and 47 (x: "
        f"{PAPER['rect_peak_dev_m'][0]:.4g} m and {PAPER['rect_peak_dev_m'][1]:.4g} m).",
        "",
    ]

    # ---- time per rectangle
    reps = cfg["reps_rect"]
    totals = np.empty(reps)
    per_pt = np.empty((reps, len(poses)))
    for r in range(reps):
        tr = arm.track(poses, q0, tol=PAPER_TOL)
        totals[r] = tr.total_time
        per_pt[r] = tr.time
    t_rect = {"per_path": stats(totals), "per_point": stats(per_pt), "reps": reps}
    lines += [
        "**Time per rectangle** (`arm.track`, tol 1e-6, "
        f"{reps} repetitions): mean {totals.mean() * 1e3:.3f} ms, std {totals.std() * 1e3:.3f} ms, "
        f"range {totals.min() * 1e3:.3f}–{totals.max() * 1e3:.3f} ms; paper {PAPER['rect_ms_mean']} ± "
        f"{PAPER['rect_ms_std']} ms (range {PAPER['rect_ms_range'][0]:g}–{PAPER['rect_ms_range'][1]:g} ms): "
        f"ratio paper ÷ ours = {ratio(PAPER['rect_ms_mean'], totals.mean() * 1e3)} (same work: "
        "80 poses, each seeded by the previous solution).",
        "",
    ]
    res.update({
        "solved_1e-6": tr6.n_solved, "solved_1e-10": tr10.n_solved,
        "max_joint_step": tr6.max_joint_step, "max_iter": int(tr6.iterations.max()),
        "errors_1e-6": stats(dp + da), "errors_1e-10": stats(dp10 + da10),
        "time": t_rect,
    })
    shared = {"poses": poses, "q0": q0, "e_ours": dp + da, "e_ours_10": dp10 + da10,
              "time_ours": t_rect, "tr6": tr6}
    return lines, res, shared


# ----------------------------------------------------------------------------- Section 3.3
def rtb_robot(arm):
    """The HSR-BR606 as a Robotics Toolbox DHRobot built from the same MDH table, or None."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            import roboticstoolbox as rtb
        except Exception as exc:  # ImportError, or a broken install
            return None, f"{type(exc).__name__}: {exc}"
    from offsetik.bundled import robots_dir
    from offsetik.description import load_dh_table

    table = load_dh_table(robots_dir() / "hsr_br606.yaml")
    if table.convention != "modified":
        return None, f"the table is in the {table.convention} convention, not modified DH"
    links = [
        rtb.RevoluteMDH(a=row.a, alpha=row.alpha, d=row.d, offset=row.theta_offset, qlim=[lo, hi])
        for row, lo, hi in zip(table.rows, table.lower, table.upper)
    ]
    return rtb.DHRobot(links, name=table.name), ""


def section_33(arm, cfg, plt, out: Path, shared: dict) -> tuple[list[str], dict]:
    """Sec. 3.3: Table IV and Table V, against RTB's ikine_LM when it is installed."""
    poses, q0 = shared["poses"], shared["q0"]
    e_ours = shared["e_ours"]
    t_ours = shared["time_ours"]
    lines = ["## Sec. 3.3 — Comparison with a general numerical solver", ""]
    res: dict = {}
    robot, why = (None, "disabled with --no-rtb") if cfg["no_rtb"] else rtb_robot(arm)
    rtb_rows = None
    if robot is None:
        lines += [
            "**Comparison peer not available**: Robotics Toolbox for Python "
            f"(roboticstoolbox-python) could not be used ({why}).  Install it with "
            "`pip install 'offsetik[bench]'` to compare against `ikine_LM`; the tables below "
            "show ours beside the paper's figures only.",
            "",
        ]
        res["rtb"] = {"available": False, "why": why}
    else:
        ets = robot.ets()
        rng = np.random.default_rng(0)
        qs = arm.random_q(5, rng)
        fk_diff = max(float(np.abs(np.asarray(ets.fkine(q).A) - arm.fk(q)).max()) for q in qs)
        # ikine_LM's tol is on E = ½ eᵀ e with e = (dP, dAng): ‖e‖ ≤ 1e-6/√2 keeps e_paper ≤ 1e-6
        tol_E = 0.5 * (PAPER_TOL / math.sqrt(2.0)) ** 2

        def run_rtb():
            q = q0.copy()
            Q = np.empty((len(poses), 6))
            ts = np.empty(len(poses))
            its = np.empty(len(poses), dtype=int)
            t_start = time.perf_counter()
            for k, T in enumerate(poses):
                t0 = time.perf_counter()
                sol = ets.ikine_LM(T, q0=q, tol=tol_E, seed=0)
                ts[k] = time.perf_counter() - t0
                Q[k] = sol.q
                its[k] = sol.iterations
                q = np.asarray(sol.q, dtype=float)
            return Q, ts, its, time.perf_counter() - t_start

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            Q_rtb, _, its_rtb, _ = run_rtb()
            reps = cfg["reps_rtb"]
            totals = np.empty(reps)
            per_pt = np.empty((reps, len(poses)))
            for r in range(reps):
                _, per_pt[r], _, totals[r] = run_rtb()
        dp, da, _ = fk_errors(arm, Q_rtb, poses)
        e_rtb = dp + da
        within = np.array([arm.within_limits(q) for q in Q_rtb])
        ok = (e_rtb <= PAPER_TOL) & within
        t_rtb = {"per_path": stats(totals), "per_point": stats(per_pt), "reps": reps}
        res["rtb"] = {"available": True, "version": version_of("roboticstoolbox-python"),
                      "fk_max_diff": fk_diff, "solved": int(ok.sum()), "errors": stats(e_rtb),
                      "max_iter": int(its_rtb.max()), "time": t_rtb}
        rtb_rows = (e_rtb, t_rtb, ok, its_rtb)
        lines += [
            f"Peer: Robotics Toolbox for Python {version_of('roboticstoolbox-python')} "
            "`ikine_LM` (Levenberg–Marquardt, Chan's damping; pure Python on NumPy), on a "
            "`DHRobot` of `RevoluteMDH` links built from the same MDH table "
            "(`robots/hsr_br606.yaml`) with Table II's joint limits; its FK agrees with "
            f"offsetik's to {fk_diff:.1e} m.  Like the paper's IJT it is warm-started from the "
            "previous point's solution (the first from the start pose).  Its `tol` bounds "
            "E = ½‖(dP, dAng)‖², so we pass E ≤ "
            f"{tol_E:.3g} (‖(dP, dAng)‖ ≤ 1e-6/√2, hence e = ‖dP‖ + ‖dAng‖ ≤ 1e-6); success is "
            "judged by offsetik's FK (e ≤ 1e-6 and within limits): "
            f"{int(ok.sum())} / {len(poses)} points; max iterations {int(its_rtb.max())}.",
            "",
        ]

    # ---- Fig. 17-like plot (not required, but it shows Table IV's data)
    idx = np.arange(1, len(poses) + 1)
    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.semilogy(idx, np.maximum(e_ours, 1e-18), ".-", ms=3, lw=1, label="offsetik, tol 1e-6")
    if rtb_rows is not None:
        ax.semilogy(idx, np.maximum(rtb_rows[0], 1e-18), ".-", ms=3, lw=1, label="RTB ikine_LM")
    ax.axhline(PAPER_TOL, color="k", ls="--", lw=0.8)
    ax.set_xlabel("path point")
    ax.set_ylabel("synthetical error e (m + rad)")
    ax.set_title("Synthetical errors on the rectangle (data of Table IV)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "fig17_table4_errors.png", dpi=110)
    plt.close(fig)

    lines += [
        "### Table IV — Statistical analysis of synthetical errors for the proposed and IJT algorithm",
        "",
        "e = ‖dP‖ + ‖dAng‖ (m + rad, measured by offsetik's FK), over the 80 rectangle points, "
        "in units of 1e-6.",
        "",
    ]
    e10 = shared["e_ours_10"]
    rows = [
        ["paper: the proposed algorithm", *(f"{v:.3f}" for v in PAPER["table4"]["proposed"])],
        ["paper: the IJT algorithm", *(f"{v:.3f}" for v in PAPER["table4"]["IJT"])],
        ["ours: offsetik, tol 1e-6", fmt(e_ours.mean() * 1e6), fmt(e_ours.max() * 1e6), fmt(e_ours.std() * 1e6)],
        ["ours: offsetik, tol 1e-10", fmt(e10.mean() * 1e6), fmt(e10.max() * 1e6), fmt(e10.std() * 1e6)],
    ]
    if rtb_rows is not None:
        e_rtb = rtb_rows[0]
        rows.append(["ours: RTB ikine_LM", fmt(e_rtb.mean() * 1e6), fmt(e_rtb.max() * 1e6), fmt(e_rtb.std() * 1e6)])
    else:
        rows.append(["ours: RTB ikine_LM", "not installed", "–", "–"])
    lines += md_table(["algorithm", "Mean (1e-6)", "Max (1e-6)", "Std (1e-6)"], rows) + [""]
    lines += ["![errors](fig17_table4_errors.png)", ""]

    lines += [
        "### Table V — Statistical analysis of computation time for the proposed and IJT algorithm",
        "",
        f"Mean over {t_ours['reps']} repetitions of the 80-point rectangle (ikine_LM: "
        f"{cfg['reps_rtb']}).  Ratios: paper ÷ ours for the same algorithm role "
        "(the paper's method ÷ offsetik, IJT ÷ ikine_LM), and ikine_LM ÷ offsetik within this run.",
        "",
    ]
    pp, pl = PAPER["table5"]["proposed"]
    ip, il = PAPER["table5"]["IJT"]
    o_pt = t_ours["per_point"]["mean"]
    o_path = t_ours["per_path"]["mean"]
    rows = [
        ["paper: the proposed algorithm", f"{pp:.5f}", f"{pl:.5f}", "", ""],
        ["paper: the IJT algorithm", f"{ip:.5f}", f"{il:.5f}", "", ""],
        ["ours: offsetik (tol 1e-6)", f"{o_pt:.6f}", f"{o_path:.6f}",
         f"paper ÷ ours: {ratio(pp, o_pt)} per point, {ratio(pl, o_path)} per path", ""],
    ]
    res["table5"] = {"offsetik": [o_pt, o_path]}
    if rtb_rows is not None:
        t_rtb = rtb_rows[1]
        r_pt = t_rtb["per_point"]["mean"]
        r_path = t_rtb["per_path"]["mean"]
        rows.append(["ours: RTB ikine_LM", f"{r_pt:.6f}", f"{r_path:.6f}",
                     f"IJT ÷ ikine_LM: {ratio(ip, r_pt)} per point, {ratio(il, r_path)} per path",
                     f"ikine_LM ÷ offsetik: {r_pt / o_pt:.3g}× per point, {r_path / o_path:.3g}× per path"])
        res["table5"]["ikine_LM"] = [r_pt, r_path]
        res["table5"]["ikine_LM_over_offsetik"] = [r_pt / o_pt, r_path / o_path]
    else:
        rows.append(["ours: RTB ikine_LM", "not installed", "–", "", ""])
    lines += md_table(["algorithm", "mean time per point (s)", "mean time per path (s)",
                       "vs paper", "in this run"], rows) + [""]
    lines += [
        "The paper's per-point mean (0.00119 s) is 6.6 times its per-path mean ÷ 80 "
        "(0.00018 s); ours are measured in the same loop, so per point × 80 ≈ per path.",
        "",
    ]
    return lines, res


# ----------------------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> int:
    """Run every section and write DIR/report.md, the PNGs and DIR/results.json."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", required=True, type=Path, help="output folder (created)")
    parser.add_argument("--quick", action="store_true",
                        help="few repetitions (CI): timings are indicative only")
    parser.add_argument("--no-rtb", action="store_true",
                        help="skip the Robotics Toolbox comparison even if it is installed")
    parser.add_argument("--robot", default="hsr_br606", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)

    try:
        import matplotlib
    except ImportError:
        print("reproduce_paper.py needs matplotlib for its plots: pip install 'offsetik[plots]' "
              "(or pip install matplotlib)", file=sys.stderr)
        return 2
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import offsetik

    cfg = {
        "reps_31": 1 if args.quick else 100,
        "reps_31_exact": 1 if args.quick else 10,
        "reps_rect": 3 if args.quick else 100,
        "reps_rtb": 1 if args.quick else 100,
        "scan_per_side": 5 if args.quick else 20,
        "no_rtb": args.no_rtb,
    }
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    arm = offsetik.load(args.robot)
    t_start = time.perf_counter()
    mach = machine()
    vers = versions()

    l31, r31 = section_31(arm, cfg, plt, out)
    l32, r32, shared = section_32(arm, cfg, plt, out)
    l33, r33 = section_33(arm, cfg, plt, out, shared)
    elapsed = time.perf_counter() - t_start

    cmd = "python scripts/reproduce_paper.py " + " ".join(sys.argv[1:] if argv is None else argv)
    head = [
        "# The paper reproduced: Sections 3.1–3.3 on the HSR-BR606",
        "",
        f"Generated {datetime.datetime.now().isoformat(timespec='seconds')} by `{cmd}` "
        f"({'quick mode: few repetitions, timings indicative only' if args.quick else 'full run'}; "
        f"{elapsed:.1f} s).",
        "",
        "## Machine and versions",
        "",
    ]
    head += md_table(["", "this run", "the paper"], [
        ["platform", mach["platform"], "Windows, MATLAB 2019b"],
        ["CPU", f"{mach['cpu']} ({mach['cpu_count']} logical CPUs, {mach['cpus_usable']} usable)",
         "Intel Core i5-7400 3.00 GHz, 16 GB RAM"],
        ["load average at start", str(mach["load_average_at_start"]), "–"],
        ["Python", mach["python"], "–"],
        *[[name, v, "–"] for name, v in vers.items()],
    ]) + [""]
    head += [
        "Units: metres and radians throughout; the paper's figures (docs/errata.md item 9) are quoted "
        "beside ours, as ratios where the work is the same.  Timings are wall-clock on a "
        "machine that may be shared; medians are given beside means where outliers matter.",
        "",
    ]
    report = head + l31 + l32 + l33
    (out / "report.md").write_text("\n".join(report) + "\n", encoding="utf-8")
    results = {"machine": mach, "versions": vers, "config": cfg, "elapsed_s": elapsed,
               "sec31": r31, "sec32": r32, "sec33": r33, "paper": {
                   k: (v if not isinstance(v, dict) else {str(a): b for a, b in v.items()})
                   for k, v in PAPER.items()}}
    (out / "results.json").write_text(json.dumps(results, indent=1, default=float) + "\n")
    print(f"wrote {out / 'report.md'} ({elapsed:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
