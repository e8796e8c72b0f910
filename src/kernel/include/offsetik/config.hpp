// The kernel's tuning constants, in one place, with units: one X-macro list, from which
// this header defines them and the binding's offsetik._core.constants() exports them with
// their descriptions (src/offsetik/config.py reads both), so each exists once.
//
// X(type, NAME, value, "description with units")
#pragma once

// clang-format off
// --- input ---
#define OFFSETIK_CONFIG_INPUT(X) \
    X(double, ORTHO_TOL, 1e-9, "max |RᵀR − I| of a target rotation accepted as it is") \
    X(double, MAX_TRANSLATION, 1e9, "m, largest |x|, |y|, |z| of a target (beyond: not metres)")

// --- Newton (the paper's Eqs. 11-20) ---
#define OFFSETIK_CONFIG_NEWTON(X) \
    X(double, MAX_STEP, 0.5, "rad, largest joint step (max norm) per iteration") \
    X(double, RCOND_MIN, 1e-9, "below: the Jacobian is treated as singular") \
    X(double, CHECK_STEP, 0.05, "m + rad, above this error steps are capped") \
    X(double, DAMPING, 1e-4, "m/rad, damping of the least-squares step") \
    X(double, BOUNDS_KAPPA_MAX, 1e7, "κ_F(J) from which σ_min bounds are not used (sigma_min_bounds6)") \
    X(double, BOUNDS_MARGIN, 1e-6, "relative widening of those bounds (their rounding: < 1e-8)")

// --- analytic seeds ---
#define OFFSETIK_CONFIG_ANALYTIC_SEEDS(X) \
    X(double, SUB_EPS, 1e-12, "subproblem degeneracy (m^2)") \
    X(double, PARALLEL, 1e-9, "|w_a x w_b| below: parallel axes") \
    X(double, WRIST_SINGULAR, 1e-9, "|R5 w6 x w4| below: axes 4, 6 aligned") \
    X(int, EXACT_REFINE, 2, "refinement passes of the \"exact\" seed")

// --- solver ---
#define OFFSETIK_CONFIG_SOLVER(X) \
    X(double, NEAR_SOLUTION, 1e-8, "m + rad, a failed solve below this was converging") \
    X(double, DEDUP_TOL, 1e-6, "rad, two solutions closer are one") \
    X(double, LIMIT_TOL, 1e-9, "rad, allowed excursion past a limit") \
    X(int, COLD_TRIES, 8, "seeds tried by ik without q_ref") \
    X(int, COLD_ITER, 12, "Newton iterations per seed in that pass") \
    X(double, SINGULAR_SIGMA, 1e-7, "sigma_min below: flagged singular") \
    X(double, WARM_RADIUS, 0.5, "rad, warm start accepted within this distance")

// --- every solution (solve_all) ---
#define OFFSETIK_CONFIG_EVERY_SOLUTION(X) \
    X(double, SCAN_EXCESS_TOL, 1e-7, "m, a scan root missing the wrist centre by more is refined fully") \
    X(double, MERGE_EXCESS, 0.02, "m, such roots within this of a merge are still polished") \
    X(int, SLOW_POLISH, 4, "a root needing more Newton steps is refined and polished again") \
    X(double, BRACKET_SLACK, 1e-9, "rad, θ6 of a root's Newton result past its bracket: refine the root fully") \
    X(double, NEAR_TOL, 1e-3, "rad, closer solutions are one when their midpoint solves too") \
    X(double, MID_FACTOR, 4.0, "... with an error at most MID_FACTOR times theirs") \
    X(double, MID_FLOOR, 1e-14, "... plus this (m + rad, round-off)") \
    X(double, CLIP_TOL, 1e-6, "rad, a solution this close outside a limit is put onto it") \
    X(double, POLISH_BELOW, 1e-2, "roots with error in [POLISH_BELOW*tol, tol) get 2 more steps") \
    X(double, REPLACE_MARGIN, 1e-13, "m + rad, a duplicate replaces the first when more exact by this") \
    X(int, PIN_ITERS, 4, "Gauss-Newton steps polishing a solution put onto its limits")

// --- θ6 scan (offset wrists, scan.cpp; the former exhaustive.py) ---
#define OFFSETIK_CONFIG_THETA6_SCAN(X) \
    X(int, GRID, 256, "samples of θ6 over one turn") \
    X(int, QUICK_ITERS, 2, "Illinois steps per bracket before Newton polishes") \
    X(int, REFINE_ITERS, 40, "Illinois steps, at most, of refine()") \
    X(int, MIN_ITERS, 30, "golden-section iterations for minima of |f|, at most") \
    X(double, ROOT_TOL, 1e-12, "|f| (dimensionless, cos difference): refinement stops below at every bracket") \
    X(double, MERGE_F, 0.1, "|f| (dimensionless) next to a branch merge below which its arc is searched") \
    X(int, ARC_ITERS, 12, "Illinois steps, at most, for a root on an arc through a merge") \
    X(int, ARC_SUB, 8, "extra samples per arc half at |u| = k / ARC_SUB, k = 1 .. ARC_SUB − 1") \
    X(int, MERGE_ITERS, 5, "regula-falsi steps locating a merge point") \
    X(double, MIN_MARGIN, 0.5, "fraction of |f|: a minimum whose parabola comes this close to 0 is searched") \
    X(double, TOUCH_TOL, 1e-7, "|f| (dimensionless) at a refined minimum below which it is a touching root") \
    X(double, CLUSTER_F, 1e-3, "|f| (dimensionless) at both ends of a sign change below which ...") \
    X(int, CLUSTER_SUB, 64, "... the cell and its neighbours are resampled this many times per cell") \
    X(double, FAMILY_TOL, 1e-9, "|f| (dimensionless) of a sample on a one-parameter family") \
    X(double, FAMILY_FLAT, 1e-13, "|f| (dimensionless) on every sample of a family below which it is exact (any point solves)") \
    X(int, FAMILY_BISECT, 60, "bisection steps for a root of f on a near family (θ6 to ~1e-19 rad of the cell)") \
    X(double, FAMILY_NEAR_ERR, 1e-6, "m + rad, a near family's local minima of the pose error below this are starts") \
    X(double, FAMILY_FLAT_ERR, 1e-13, "m + rad, a family whose pose error stays below this is exact (rounding noise)") \
    X(int, FAMILY_MIN, 8, "samples below FAMILY_TOL making a branch a family") \
    X(double, TOUCH_EXC, 1e-9, "m, reach excess below which an out-of-reach family's best point counts") \
    X(int, FAMILY_NEAREST_ITERS, 40, "golden-section steps on θ6 for a family's point nearest q_ref") \
    X(double, FAR_MARGIN, 0.2, "rad, beyond the window's half width: a bracket this far from ref is skipped ...") \
    X(double, FAR_SPREAD, 0.05, "rad, ... when that joint varies by less than this across it")

// --- numeric-only arms (the multi-start Newton, all.cpp) and the failure diagnosis ---
#define OFFSETIK_CONFIG_NUMERIC(X) \
    X(int, NUMERIC_STARTS, 64, "Newton starts per pose of a numeric-only arm (fixed generator, within the limits)") \
    X(int, NUMERIC_RETRY_STARTS, 192, "further starts ik tries before it fails (a solution near tight limits has a small basin)") \
    X(int, NUMERIC_ITER, 100, "Newton iterations per start, at least (a random start is far away)") \
    X(int, NUMERIC_ROUND, 16, "starts per round of ik without q_ref (the first in-limit solution is returned)") \
    X(int, LSQ_ITERS, 100, "Levenberg-Marquardt iterations per start of best_effort") \
    X(double, LSQ_LAMBDA0, 1e-3, "its initial damping (relative to the diagonal of JᵀJ)") \
    X(int, INTERRUPT_POSES, 64, "poses between two looks at Ctrl-C in a long kernel call") \
    X(double, INTERRUPT_SECONDS, 0.05, "s, at most this often (the look takes the GIL)")

// --- general 6R elimination (general.cpp) ---
#define OFFSETIK_CONFIG_GENERAL_6R_ELIMINATION(X) \
    X(double, GENERAL_IMAG, 1e-3, "rad, eigenvalues whose imaginary part (as an angle) is below are roots") \
    X(double, GENERAL_RANK_TOL, 1e-9, "smallest/largest |R_ii| of the left side below which it is degenerate") \
    X(double, GENERAL_LEAD_RCOND, 1e-12, "pivot ratio of Σ2 below which the eigen variable is turned and retried") \
    X(double, GENERAL_RETRY_TURN, 0.9, "rad, how far the eigen variable's half-angle origin turns per retry") \
    X(int, GENERAL_RETRIES, 3, "retries of a pose with an ill-conditioned Σ2") \
    X(int, GENERAL_SELF_TEST, 24, "configurations of the load-time self-test") \
    X(int, GENERAL_TRIALS, 12, "arrangements self-tested at most (best scores first)") \
    X(double, GENERAL_SCORE_MIN, 1e-8, "pivot ratio at true roots below which an arrangement is degenerate") \
    X(int, GENERAL_BAND_TESTS, 3, "load-time near-singular poses per joint (2, 3, 5) that choose the arrangement") \
    X(double, GENERAL_BAND_STEP, 1e-8, "rad, their distance from the singular value of the joint") \
    X(double, GENERAL_BAND_SINGULAR, 1e-6, "least sigma_min below which a joint has a singular value") \
    X(int, GENERAL_BAND_ITERS, 3, "Newton steps from a candidate that count as reaching a solution there") \
    X(int, GENERAL_WASTE_TESTS, 4, "load-time poses that count each arrangement's candidates reaching no solution") \
    X(double, PIEPER_MEET_TOL, 1e-9, "m per m of reach, three axes this close to one point meet (Pieper)") \
    X(double, THREE_PARALLEL_EDGE, 1e-4, "rad (or rad²), a closed-form subproblem this near its edge hands the pose to the θ6 search") \
    X(double, PIEPER_NEAR_WRIST, 1e-3, "|w6 turned by the wrist, across w4| below which the wrist is near singular (Pieper)") \
    X(double, PIEPER_EXCESS, 1e-6, "relative, a subproblem out of range by more has no real root (Pieper)")

#define OFFSETIK_CONFIG(X) \
    OFFSETIK_CONFIG_NUMERIC(X) \
    OFFSETIK_CONFIG_INPUT(X) \
    OFFSETIK_CONFIG_NEWTON(X) \
    OFFSETIK_CONFIG_ANALYTIC_SEEDS(X) \
    OFFSETIK_CONFIG_SOLVER(X) \
    OFFSETIK_CONFIG_EVERY_SOLUTION(X) \
    OFFSETIK_CONFIG_THETA6_SCAN(X) \
    OFFSETIK_CONFIG_GENERAL_6R_ELIMINATION(X)
// clang-format on

namespace offsetik::config {

#define OFFSETIK_DEFINE_CONSTANT(type, name, value, doc) inline constexpr type name = value;
OFFSETIK_CONFIG(OFFSETIK_DEFINE_CONSTANT)
#undef OFFSETIK_DEFINE_CONSTANT

}  // namespace offsetik::config
