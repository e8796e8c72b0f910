// Why a pose has no in-limit solution, and the configuration to report instead (never NaN):
// the kernel's failure diagnosis, after the complete search has run.  The Python layer only
// words it (offsetik.solver).
//
//   MaxIter        a start converged to NEAR_SOLUTION but not to tol (raise max_iter);
//   OutsideLimits  solutions exist, every one outside the limits: the one violating them
//                  least, with the joint and the amount;
//   OutOfReach     joints 1-3 cannot place the wrist centre (short by `excess` metres), or,
//                  on arms without that measure, the complete search found no configuration
//                  at all (excess = inf);
//   NoSolution     none of the above (a numeric-only arm whose starts all failed, or a pose
//                  within reach that no configuration reaches);
//   BestEffort     best_effort=True: the box-constrained least-squares nearest configuration.
#pragma once

#include "offsetik/arm.hpp"

namespace offsetik {

enum class FailKind : int { None = 0, MaxIter = 1, OutsideLimits = 2, OutOfReach = 3, NoSolution = 4, BestEffort = 5 };

struct Failure {
    FailKind kind = FailKind::None;
    double q[6] = {0, 0, 0, 0, 0, 0};  // the configuration reported (within the limits but for MaxIter)
    int iterations = 0;
    double pe = 0.0, oe = 0.0;  // its pose error, m and rad
    int code = 0;               // its branch code (model.hpp), −1: least squares, −2: none
    int joint = -1;             // OutsideLimits: the joint violating its limits most (0-5)
    double violation = 0.0;     // rad, by how much
    double excess = 0.0;        // m, how far the wrist centre is out of reach (inf: nothing reaches)
};

// Box-constrained Levenberg–Marquardt on [dp; R log(Rᵀ Rt)] (metres and radians) from each
// of the n starts (n x 6, clipped into the limits): the in-limit configuration nearest the
// pose in least squares.  LM only descends, so the result is no farther from the pose than
// the best start.  Writes q and returns the iterations of the best start; pe, oe its error.
int least_squares(const ArmConstants& arm, const double* starts, int n, const Mat3& Rt, const Vec3& pt, double* q,
                  double& pe, double& oe);

}  // namespace offsetik
