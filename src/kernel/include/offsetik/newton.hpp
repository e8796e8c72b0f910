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

NewtonResult newton(const ArmConstants& arm, const double* q0, const Mat3& Rt, const Vec3& pt, double tol,
                    int max_iter);

// Smallest singular value of the Jacobian at q.
double jacobian_sigma_min(const ArmConstants& arm, const double* q);

}  // namespace offsetik
