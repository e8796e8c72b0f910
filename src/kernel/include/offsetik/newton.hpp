// Newton's iteration on the real arm (the paper's Eqs. 11-20) with the kernel's own
// product-of-exponentials FK and Jacobian: error [dP; R·log(Rᵀ R_target)], step J⁻¹ dX
// (damped least squares when rcond < RCOND_MIN), steps capped at MAX_STEP far from the target.
#pragma once

#include "offsetik/arm.hpp"

namespace offsetik {

struct NewtonResult {
    double q[6];
    int iterations;
    double pe;  // m
    double oe;  // rad
    double err() const { return pe + oe; }
};

// likely_exact: q0 comes from a closed form or an elimination and usually solves the pose
// already: its error is measured by FK alone first (the Jacobian only if a step is needed;
// the same answer bit for bit, FK and FK + Jacobian compute the pose alike).
NewtonResult newton(const ArmConstants& arm, const double* q0, const Mat3& Rt, const Vec3& pt, double tol,
                    int max_iter, bool likely_exact = false);

// Smallest singular value of the Jacobian at q.
double jacobian_sigma_min(const ArmConstants& arm, const double* q);

// σ_min of the Jacobian at q computed only as far as a decision needs it: the bounds of
// sigma_min_bounds6 first, the one-sided Jacobi value (sigma_min6) when they do not decide.
class JacobianSigma {
public:
    JacobianSigma(const ArmConstants& arm, const double* q);
    bool bounded() const { return bounded_; }
    double lo() const { return lo_; }
    double hi() const { return hi_; }
    double exact();
    // a value v with (v < SINGULAR_SIGMA) exactly when σ_min < SINGULAR_SIGMA (for the flag)
    double for_flag();

private:
    Mat6 J_;
    double lo_ = 0.0, hi_ = 0.0, s_ = 0.0;
    bool bounded_ = false, have_ = false;
};

}  // namespace offsetik
