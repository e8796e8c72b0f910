// Every solution of an arm with axes 2, 3, 4 parallel and axes 5, 6 meeting (the UR
// family, Techman, Doosan H ...) in closed form, by subproblems on the screw axes:
//
//   θ1  the point O56 (axes 5 ∩ 6) is moved by joints 1-4 only, and joints 2-4 keep its
//       component along their common direction: (R1 w2)·(O56_t − o1) = w2·(O56 − o1);
//   θ5  the same for axis 6's direction: (R1 w2)·(G w6) = w2·(R5 w6), G = Rt RMᵀ;
//   θ6  R6ᵀ (R5ᵀ w2) = Gᵀ (R1 w2);
//   θ3  a point of axis 4 (fixed by joint 4) is placed by the planar pair 2, 3: its
//       distance from axis 2;
//   θ2  the angle that turns it onto its target about axis 2;  θ4 closes the rotation.
//
// 2 × 2 × 2 = 8 candidates, polished by Newton like every class's.  Where a subproblem is
// at the edge of its range or the wrist near its singularity (axis 6 turned parallel to
// axis 2: the UR's θ5 = 0), the angles it gives are lost in rounding: candidates() says so,
// and the caller runs the θ6 search instead (scan.hpp), which keeps those bands.
#pragma once

#include "offsetik/arm.hpp"

namespace offsetik {

struct ThreeParallelCandidate {
    double q[6];
};

class ThreeParallel {
public:
    explicit ThreeParallel(const ArmConstants& arm);
    bool ok() const { return ok_; }
    // Candidates (at most 8) for the pose (R, p); returns how many, or −1 when the pose is
    // near a singularity of the closed form (then use the θ6 search).
    int candidates(const Mat3& R, const Vec3& p, ThreeParallelCandidate* out) const;

private:
    const ArmConstants& arm_;
    bool ok_ = false;
    Vec3 o56_;  // axes 5 ∩ 6 at q = 0
    double h56_;  // w2·(O56 − o1)
};

}  // namespace offsetik
