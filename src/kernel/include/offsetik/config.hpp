// The kernel's tuning constants, in one place, with units.  src/offsetik/config.py reads
// them from the compiled module (offsetik._core.constants()), so they exist once.
#pragma once

namespace offsetik::config {

// --- Newton (the paper's Eqs. 11-20) ---
inline constexpr double MAX_STEP = 0.5;     // rad, largest joint step (max norm) per iteration
inline constexpr double RCOND_MIN = 1e-9;   // below: the Jacobian is treated as singular
inline constexpr double CHECK_STEP = 0.05;  // m + rad, above this error steps are capped
inline constexpr double DAMPING = 1e-4;     // m/rad, damping of the least-squares step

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

}  // namespace offsetik::config
