"""offsetik's tuning constants, in one place, with units.

The numeric ones the compiled kernel uses are defined once, in
``src/kernel/include/offsetik/config.hpp``, and read here from the compiled module
(``offsetik._core.constants()``); the rest belong to the Python layer (input checks).

Kernel constants (see config.hpp for each one's role)
-----------------------------------------------------
ORTHO_TOL (max |RᵀR − I| of a target rotation accepted as it is; up to ORTHO_REPAIR_TOL
it is re-orthonormalised with a warning), MAX_TRANSLATION (m, largest |x|, |y|, |z| of a
target: beyond, the pose is refused as not in metres),
MAX_STEP (rad), RCOND_MIN, CHECK_STEP (m + rad), DAMPING (m/rad), SUB_EPS (m²), PARALLEL,
WRIST_SINGULAR, EXACT_REFINE, NEAR_SOLUTION (m + rad), DEDUP_TOL (rad), LIMIT_TOL (rad),
COLD_TRIES, COLD_ITER, SINGULAR_SIGMA, WARM_RADIUS (rad), SCAN_EXCESS_TOL (m),
MERGE_EXCESS (m), SLOW_POLISH, NEAR_TOL (rad), MID_FACTOR, MID_FLOOR (m + rad), CLIP_TOL
(rad), POLISH_BELOW, REPLACE_MARGIN (m + rad), PIN_ITERS, and the θ6 search's GRID,
QUICK_ITERS, REFINE_ITERS, MIN_ITERS, ROOT_TOL, MERGE_F, ARC_ITERS, MERGE_ITERS,
MIN_MARGIN, TOUCH_TOL, FAMILY_TOL, FAMILY_MIN, TOUCH_EXC (m), FAR_MARGIN (rad),
FAR_SPREAD (rad).
"""

from __future__ import annotations

from . import _core

#: Every kernel constant by name.
KERNEL: dict = dict(_core.constants())
globals().update(KERNEL)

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

__all__ = sorted([*KERNEL, "KERNEL", "MAX_ITER", "MAX_POINTS", "MAX_TOL", "MAX_WORKERS",
                  "ORTHO_REPAIR_TOL", "ORTHO_TOL"])
