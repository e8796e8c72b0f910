"""offsetik's tuning constants, in one place, with units.

The numeric ones the compiled kernel uses are defined once, in
``src/kernel/include/offsetik/config.hpp``, and read here from the compiled module
(``offsetik._core.constants()``); the rest belong to the Python layer (input checks).

Kernel constants (see config.hpp for each one's role)
-----------------------------------------------------
ORTHO_TOL (max |RᵀR − I| of a target rotation accepted as it is; up to ORTHO_REPAIR_TOL
it is re-orthonormalised with a warning), MAX_TRANSLATION (m, largest |x|, |y|, |z| of a
target: beyond, the pose is refused as not in metres),
MAX_STEP (rad), RCOND_MIN, CHECK_STEP (m + rad), DAMPING (m/rad), BOUNDS_KAPPA_MAX and
BOUNDS_MARGIN (the cheap σ_min bounds of the nearest certificate), SUB_EPS (m²), PARALLEL,
WRIST_SINGULAR, EXACT_REFINE, NEAR_SOLUTION (m + rad), DEDUP_TOL (rad), LIMIT_TOL (rad),
COLD_TRIES, COLD_ITER, SINGULAR_SIGMA, WARM_RADIUS (rad), SCAN_EXCESS_TOL (m),
MERGE_EXCESS (m), SLOW_POLISH, BRACKET_SLACK (rad), NEAR_TOL (rad), MID_FACTOR, MID_FLOOR (m + rad), CLIP_TOL
(rad), POLISH_BELOW, REPLACE_MARGIN (m + rad), PIN_ITERS, and the θ6 search's GRID,
QUICK_ITERS, REFINE_ITERS, MIN_ITERS, ROOT_TOL, MERGE_F, ARC_ITERS, MERGE_ITERS,
MIN_MARGIN, TOUCH_TOL, CLUSTER_F, CLUSTER_SUB, FAMILY_TOL, FAMILY_MIN, TOUCH_EXC (m),
FAMILY_NEAREST_ITERS, FAR_MARGIN (rad),
FAR_SPREAD (rad).
"""

from __future__ import annotations

from . import _core

#: Every kernel constant by name.
KERNEL: dict = dict(_core.constants())
globals().update(KERNEL)

#: Numeric-only arms (outside the analytic class): Newton starts per pose, spread within the
#: limits by a fixed generator (the same poses give the same answers), plus q_ref when given.
NUMERIC_STARTS = 64
#: Numeric-only arms, ik: further starts tried when none of the first NUMERIC_STARTS gave an
#: in-limit solution (a solution near tight limits has a small basin), before failing.
NUMERIC_RETRY_STARTS = 192
#: Numeric-only arms: Newton iterations per start, at least (a random start is far away).
NUMERIC_ITER = 100
#: Numeric-only arms, ik without q_ref: starts tried per round before the first in-limit
#: solution is returned.
NUMERIC_ROUND = 16

#: Between ORTHO_TOL and this, the rotation is re-orthonormalised with a warning; above, rejected.
ORTHO_REPAIR_TOL = 1e-4

#: Largest ``max_iter`` accepted (Newton iterations per start; the default is 30, and an
#: ``ik_all`` at this bound takes about half a second).
MAX_ITER = 10_000
#: Largest ``tol`` accepted, metres + radians (a looser tolerance accepts wrong poses).
MAX_TOL = 1.0
#: Largest number of workers (threads) accepted by the batch functions.
MAX_WORKERS = 1024
#: Largest number of points a path builder (``offsetik.paths``) makes, and ``track`` solves.
MAX_POINTS = 1_000_000

# ---- timed trajectories (offsetik.timing)
#: Default control period of a timed trajectory, seconds.
TIMING_DT = 0.008
#: Default acceleration limit of a joint: its velocity limit reached in this many seconds
#: (a_max = v_max / TIMING_ACCELERATION_TIME, rad/s²), when neither ``acceleration=`` nor a
#: joint_limits YAML gives one.
TIMING_ACCELERATION_TIME = 0.5
#: Time-optimal grid: at least this many grid points per stretch of path between two stops.
TIMING_GRID_MIN = 100
#: Time-optimal grid: spacing h where 0.5·|q''(s)|·h² stays below this (rad), as toppra's
#: propose_gridpoints measures it.
TIMING_GRID_ERROR = 1e-5
#: Time-optimal grid: at most this many grid points per stretch.
TIMING_GRID_MAX = 5000
#: A corner of the Cartesian path (the arm stops there): consecutive steps whose directions
#: (translation in m, rotation in rad, as one 6-vector) turn by more than this (rad).
TIMING_CORNER_ANGLE = 0.35
#: Where the FK of the joint spline's midpoint between two path points is farther than this
#: (m) from the Cartesian path, the midpoint's pose is solved and added (at most
#: TIMING_REFINE_ROUNDS halvings).
TIMING_PATH_TOL = 1e-7
TIMING_REFINE_ROUNDS = 4
#: Consecutive path points whose joints differ by less than this (rad) are one point.
TIMING_SAME_POINT = 1e-9

__all__ = sorted([*KERNEL, "KERNEL", "MAX_ITER", "MAX_POINTS", "MAX_TOL", "MAX_WORKERS",
                  "NUMERIC_ITER", "NUMERIC_RETRY_STARTS", "NUMERIC_ROUND", "NUMERIC_STARTS",
                  "ORTHO_REPAIR_TOL", "ORTHO_TOL", "TIMING_ACCELERATION_TIME",
                  "TIMING_CORNER_ANGLE", "TIMING_DT", "TIMING_GRID_ERROR", "TIMING_GRID_MAX",
                  "TIMING_GRID_MIN", "TIMING_PATH_TOL", "TIMING_REFINE_ROUNDS",
                  "TIMING_SAME_POINT"])
