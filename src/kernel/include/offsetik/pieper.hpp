// Every solution of an arm with three consecutive axes meeting in one point at either end
// (Pieper's condition): axes 4, 5, 6 (a spherical wrist) or axes 1, 2, 3 (a spherical
// shoulder, solved on the reversed chain), with joints 1-3 of any geometry: 7-DOF S-R-S
// arms with a joint locked, arms with both a spherical shoulder and a spherical wrist.
//
// The wrist centre c (on axes 4, 5, 6) is placed by joints 1-3 alone.  Rotating about axis
// 1 keeps the height w1·(x − o1) and the distance |x − o1|, so with u = e^{S2θ2} e^{S3θ3} c0
// two equations remain, each linear in (1, cos θ2, sin θ2) with coefficients linear in
// (1, cos θ3, sin θ3).  Solving them for (cos θ2, sin θ2) and asking cos² + sin² = 1 leaves
// one trigonometric polynomial of degree 4 in θ3: a degree-8 polynomial in its half-angle
// tangent, whose roots come from an 8 x 8 companion matrix.  When axes 1 and 2 meet (or are
// parallel) one of the two equations holds θ3 alone and is solved directly.  θ2 follows, θ1 turns u onto the
// target, and the spherical wrist gives two (θ4, θ5, θ6) for each.  Newton on the real arm
// polishes every candidate; roots that are not solutions fail it.
#pragma once

#include "offsetik/arm.hpp"

namespace offsetik {

struct PieperCandidate {
    double q[6];
};

class Pieper {
public:
    // Builds the solver when the arm meets Pieper's condition (axes 4, 5, 6 or 1, 2, 3 within
    // `tol` metres of one point) and the position equations are not degenerate (checked
    // by a self-test); `ok()` says whether it applies.
    Pieper(const ArmConstants& arm, double tol);
    bool ok() const { return ok_; }
    bool reversed() const { return rev_; }
    // Candidates (at most 16) for the pose (R, p); returns how many.
    int candidates(const Mat3& R, const Vec3& p, PieperCandidate* out) const;

private:
    int solve(const Mat3& R, const Vec3& p, PieperCandidate* out) const;
    // the wrist's candidates for joints 1-3 near its singularity (dips of the closure error
    // along θ4), appended to out[n..]; returns the new count
    int near_singular_wrist(const Mat3& Rw, double th1, double th2, double th3, PieperCandidate* out, int n) const;

    const ArmConstants& arm_;
    bool ok_ = false, rev_ = false;
    // the chain solved (the arm's or the reversed one): axes, points, home
    Vec3 w_[6], o_[6];
    Mat3 RM_;
    Vec3 pM_;
    Vec3 c0_;  // the centre of the three meeting axes 4, 5, 6 of that chain
    double offset_ = 0.0;  // rad, origin of θ3's half-angle tangent
    // special position chains, solved without the quartic: axes 1 and 2 meet (o1 = o2 is
    // their common point, so the distance equation holds θ3 alone), or are parallel (then
    // the height equation holds θ3 alone)
    enum class Shoulder { General, Meet, Parallel } shoulder_ = Shoulder::General;
};

}  // namespace offsetik
