// The virtual-wrist arm solved in closed form (8 branches by geometric subproblems,
// Paden-Kahan style) and the seeds built from it: "paper" (the target shifted by the
// offset as at θ6 = 0, the paper's Eq. 10 generalised) and "exact" (the offset rotated by
// the branch's own θ6, EXACT_REFINE passes).
#pragma once

#include "offsetik/arm.hpp"

namespace offsetik {

enum class SeedKind : int { Exact = 0, Paper = 1 };

struct AnalyticSolution {
    double q[6];      // wrapped into (−π, π]
    int branch;       // bit 2 shoulder, bit 1 elbow, bit 0 wrist flip
    double excess;    // m, how far the wrist centre is out of reach of joints 1-3
    bool singular;    // axes 4 and 6 aligned (θ4 taken from the hint)
};

struct Position {
    double t1, t2, t3, excess;
};

// Subproblems (unit axis w).
// rotate_onto: the angle about w turning u towards v; size = |u⊥||v⊥| (0 angle when tiny).
double rotate_onto(const Vec3& w, const Vec3& u, const Vec3& v, double& size);
// angles_for_dot: θ with (R(w, θ) u)·v = δ; both solutions, and how far δ is out of range.
void angles_for_dot(const Vec3& w, const Vec3& u, const Vec3& v, double delta, double& ta, double& tb,
                    double& excess);

// R_G = Rt·RMᵀ and the wrist-centre target c_t = R_G·c0 + pt − R_G·pM.
void wrist_centre(const VirtualArmConsts& va, const Mat3& Rt, const Vec3& pt, Mat3& RG, Vec3& ct);
// Joints 1-3 of the four (shoulder, elbow) branches.
void position(const VirtualArmConsts& va, const Vec3& ct, double hint1, Position out[4]);
Position position_branch(const VirtualArmConsts& va, const Vec3& ct, int i1, int i3, double hint1);
// The wrist angles for joints 1-3, for the flips listed (0 and/or 1); returns how many.
int wrist(const VirtualArmConsts& va, const Mat3& RG, const Position& pos, double h4, int base_branch,
          const int* flips, int nflips, AnalyticSolution* out);
// All 8 branches for a virtual-arm tool pose, in branch order.
void solve_virtual(const VirtualArmConsts& va, const Mat3& Rt, const Vec3& pt, const double* hint,
                   AnalyticSolution out[8]);
AnalyticSolution solve_virtual_branch(const VirtualArmConsts& va, const Mat3& Rt, const Vec3& pt, int branch,
                                      const double* hint);

// Seeds of the real arm for a base-frame target.
Vec3 paper_target(const ArmConstants& arm, const Mat3& Rt, const Vec3& pt);
AnalyticSolution refine_seed(const ArmConstants& arm, const Mat3& Rt, const Vec3& pt, AnalyticSolution s,
                             const double* hint);
void seeds(const ArmConstants& arm, const Mat3& Rt, const Vec3& pt, SeedKind kind, const double* hint,
           AnalyticSolution out[8]);

}  // namespace offsetik
