// The kernel's tuning constants, in one place, with units.  src/offsetik/config.py reads
// them from the compiled module (offsetik._core.constants()), so they exist once.
#pragma once

namespace offsetik::config {

// --- input ---
inline constexpr double ORTHO_TOL = 1e-9;  // max |RᵀR − I| of a target rotation accepted as it is
inline constexpr double MAX_TRANSLATION = 1e9;  // m, largest |x|, |y|, |z| of a target (beyond: not metres)

// --- Newton (the paper's Eqs. 11-20) ---
inline constexpr double MAX_STEP = 0.5;     // rad, largest joint step (max norm) per iteration
inline constexpr double RCOND_MIN = 1e-9;   // below: the Jacobian is treated as singular
inline constexpr double CHECK_STEP = 0.05;  // m + rad, above this error steps are capped
inline constexpr double DAMPING = 1e-4;     // m/rad, damping of the least-squares step
inline constexpr double BOUNDS_KAPPA_MAX = 1e7;  // κ_F(J) from which σ_min bounds are not used (sigma_min_bounds6)
inline constexpr double BOUNDS_MARGIN = 1e-6;    // relative widening of those bounds (their rounding: < 1e-8)

// --- analytic seeds ---
inline constexpr double SUB_EPS = 1e-12;         // subproblem degeneracy (m^2)
inline constexpr double PARALLEL = 1e-9;         // |w_a x w_b| below: parallel axes
inline constexpr double WRIST_SINGULAR = 1e-9;   // |R5 w6 x w4| below: axes 4, 6 aligned
inline constexpr int EXACT_REFINE = 2;           // refinement passes of the "exact" seed

// --- solver ---
inline constexpr double NEAR_SOLUTION = 1e-8;   // m + rad, a failed solve below this was converging
inline constexpr double DEDUP_TOL = 1e-6;       // rad, two solutions closer are one
inline constexpr double LIMIT_TOL = 1e-9;       // rad, allowed excursion past a limit
inline constexpr int COLD_TRIES = 8;            // seeds tried by ik without q_ref
inline constexpr int COLD_ITER = 12;            // Newton iterations per seed in that pass
inline constexpr double SINGULAR_SIGMA = 1e-7;  // sigma_min below: flagged singular
inline constexpr double WARM_RADIUS = 0.5;      // rad, warm start accepted within this distance

// --- every solution (solve_all) ---
inline constexpr double SCAN_EXCESS_TOL = 1e-7;  // m, a scan root missing the wrist centre by more is refined fully
inline constexpr double MERGE_EXCESS = 0.02;     // m, such roots within this of a merge are still polished
inline constexpr int SLOW_POLISH = 4;            // a root needing more Newton steps is refined and polished again
inline constexpr double BRACKET_SLACK = 1e-9;  // rad, θ6 of a root's Newton result past its bracket: refine the root fully
inline constexpr double NEAR_TOL = 1e-3;         // rad, closer solutions are one when their midpoint solves too
inline constexpr double MID_FACTOR = 4.0;        // ... with an error at most MID_FACTOR times theirs
inline constexpr double MID_FLOOR = 1e-14;       // ... plus this (m + rad, round-off)
inline constexpr double CLIP_TOL = 1e-6;         // rad, a solution this close outside a limit is put onto it
inline constexpr double POLISH_BELOW = 1e-2;     // roots with error in [POLISH_BELOW*tol, tol) get 2 more steps
inline constexpr double REPLACE_MARGIN = 1e-13;  // m + rad, a duplicate replaces the first when more exact by this
inline constexpr int PIN_ITERS = 4;              // Gauss-Newton steps polishing a solution put onto its limits
// --- θ6 scan (offset wrists, scan.cpp; the former exhaustive.py) ---
inline constexpr int GRID = 256;             // samples of θ6 over one turn
inline constexpr int QUICK_ITERS = 2;        // Illinois steps per bracket before Newton polishes
inline constexpr int REFINE_ITERS = 40;      // Illinois steps, at most, of refine()
inline constexpr int MIN_ITERS = 30;         // golden-section iterations for minima of |f|, at most
inline constexpr double ROOT_TOL = 1e-12;    // |f| (dimensionless, cos difference): refinement stops below at every bracket
inline constexpr double MERGE_F = 0.1;       // |f| (dimensionless) next to a branch merge below which its arc is searched
inline constexpr int ARC_ITERS = 12;         // Illinois steps, at most, for a root on an arc through a merge
inline constexpr int ARC_SUB = 8;            // extra samples per arc half at |u| = k / ARC_SUB, k = 1 .. ARC_SUB − 1
inline constexpr int MERGE_ITERS = 5;        // regula-falsi steps locating a merge point
inline constexpr double MIN_MARGIN = 0.5;    // fraction of |f|: a minimum whose parabola comes this close to 0 is searched
inline constexpr double TOUCH_TOL = 1e-7;    // |f| (dimensionless) at a refined minimum below which it is a touching root
inline constexpr double CLUSTER_F = 1e-3;    // |f| (dimensionless) at both ends of a sign change below which ...
inline constexpr int CLUSTER_SUB = 64;       // ... the cell and its neighbours are resampled this many times per cell
inline constexpr double FAMILY_TOL = 1e-9;   // |f| (dimensionless) of a sample on a one-parameter family
inline constexpr int FAMILY_MIN = 8;         // samples below FAMILY_TOL making a branch a family
inline constexpr double TOUCH_EXC = 1e-9;    // m, reach excess below which an out-of-reach family's best point counts
inline constexpr int FAMILY_NEAREST_ITERS = 40;   // golden-section steps on θ6 for a family's point nearest q_ref
inline constexpr double FAR_MARGIN = 0.2;    // rad, beyond the window's half width: a bracket this far from ref is skipped ...
inline constexpr double FAR_SPREAD = 0.05;   // rad, ... when that joint varies by less than this across it

}  // namespace offsetik::config
