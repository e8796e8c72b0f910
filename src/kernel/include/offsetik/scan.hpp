// The complete θ6 search for offset wrists (the port of the former exhaustive.py).
//
// For the offset family (axis 4 meets axis 5 at O4, axis 5 meets axis 6 at O5) the target
// fixes axis 6 and O5; the wrist centre O4 lies on a circle around axis 6 parameterised by
// θ6.  For each θ6, joints 1-3 follow from the position subproblems (4 branches: shoulder
// x elbow) and one scalar condition remains:
//     f(θ6) = (R1 R2 R3 w4)·(R_G(θ6) w5) − w4·w5 = 0.
// Every root of f on every branch is a solution of the real arm.  See scan.cpp for the
// search (grid, sign changes, minima, branch-merge arcs, families, Illinois refinement).
//
// Scan is built once per arm and is read-only; every call writes only into the caller's
// ScanWork (one per thread), whose vectors are reused, so nothing is allocated per pose
// once a workspace has warmed up.
#pragma once

#include <vector>

#include "offsetik/arm.hpp"

namespace offsetik {

struct Candidate {
    double t6;    // rad
    int branch;   // 0-3: bit 1 shoulder sign, bit 0 elbow sign (as exhaustive.py numbered them)
    bool family;  // representative of a one-parameter family (singular pose)
    int bracket;  // index of its sign-change bracket (for refine), or -1
};

struct ScanWork {
    std::vector<Candidate> cand;  // the result of the last candidates() call
    double min_excess = 0.0;      // m, smallest reach excess of joints 1-3 over the circle
    int families = 0;             // branches that are one-parameter families
    bool unreachable = false;     // the wrist centre certainly cannot be placed for any θ6
    bool known_found = false;     // candidates(known=...): its bracket was found and left out
    // internal buffers of scan.cpp (sized on first use, then reused)
    std::vector<double> buf;
    std::vector<int> ibuf;
    std::vector<double> br_a, br_b, br_fa, br_fb;  // brackets of the last call (for refine)
    std::vector<int> br_branch;
    Mat3 R{};
    Vec3 p{};
};

class Scan {
public:
    explicit Scan(const ArmConstants& arm);

    // Roots of f into w.cand.  window = {centre, half_width} (rad) restricts the search to
    // that arc of θ6 (+2 grid samples each side); known (6 angles) is a solution in the arc
    // whose own bracket is left out; ref (6 angles) skips brackets whose joints 1-3 stay far
    // from it.  hint6 (may be null): preferred θ6 for a family's representative.
    // Returns false when the window holds samples of a family (then search the whole turn),
    // as the Python code returned None.
    bool candidates(const Mat3& R, const Vec3& p, const double* hint6, const double* window, const double* known,
                    const double* ref, ScanWork& w) const;
    // Refine the bracketed candidates idx[0..n) of the last call to full precision.
    void refine(ScanWork& w, const int* idx, int n, double* t6_out) const;
    // The six angles (n x 6, row-major) and reach excess (m) of roots θ6 on their branches.
    void joint_angles(const Mat3& R, const Vec3& p, const double* t6, const int* branch, int n, double* q,
                      double* excess) const;

private:
    // constants built from the arm (see scan.cpp)
    struct Consts;
    const ArmConstants& arm_;
    std::vector<double> store_;  // the constants' storage (read-only after construction)
};

}  // namespace offsetik
