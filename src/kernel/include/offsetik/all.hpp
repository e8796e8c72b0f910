// Every in-limit solution of one pose (the port of the former Solver._solve_all and its
// helpers _repolish, _onto_limits, _same_solution): the θ6 scan's roots (offset wrists) or
// the virtual-wrist seeds (other kinds) polished by Newton, put into the limits,
// deduplicated.
#pragma once

#include <vector>

#include "offsetik/arm.hpp"
#include "offsetik/newton.hpp"
#include "offsetik/scan.hpp"
#include "offsetik/seed.hpp"

namespace offsetik {

// Where a solution came from: "scan:<b>" (θ6 root on branch b, 0-3) or "virtual:<b>" (seed b, 0-7).
enum class Origin : int { Scan = 0, Virtual = 1 };

struct Solution {
    double q[6];
    int iterations;
    double pe, oe;  // m, rad
    Origin origin;
    int branch;
    bool singular;
    double err() const { return pe + oe; }
};

struct OutsideSolution {  // converged but outside the limits
    double violation;      // rad
    double q[6];
    int iterations;
    double pe, oe;
    Origin origin;
    int branch;
};

struct AllStart {  // a Newton start (all.cpp)
    double q[6];
    Origin origin;
    int branch;
    bool singular;
};

struct AllWork {  // per-call / per-thread workspace, reused (clear()ed, never shrunk)
    ScanWork scan;
    std::vector<Solution> found;
    std::vector<OutsideSolution> outside;
    std::vector<double> buf;
    std::vector<int> ibuf, ibuf2;
    // solve_all's buffers
    std::vector<AllStart> starts;
    std::vector<int> scan_pos, keep, br, redo, idx, br2, back;
    std::vector<double> t6, Q, exc, t2, Q2, e2;
    std::vector<NewtonResult> polished, old;
};

struct AllOptions {
    double tol = 1e-10;
    int max_iter = 30;
    SeedKind seed = SeedKind::Exact;
    bool extra_seeds = false;
};

// Fills w.found (in-limit, sorted by distance to qr when given) and w.outside.
// scan is null for non-offset wrists.  window (with qr): only θ6 roots within window of
// qr[5] are polished and no seeds are used; known: a solution already in hand (its root is
// not polished again).
void solve_all(const ArmConstants& arm, const Scan* scan, const Mat3& R, const Vec3& p, const double* qr,
               const AllOptions& opt, const double* window, const double* known, AllWork& w);

// On a one-parameter family (a scan solution with singular set: branch s.branch of the θ6
// search at a singular pose) the in-limit point nearest qr: the family sampled at the scan's
// grid, the nearest sample refined by golden section on θ6, polished by Newton.  s is
// replaced by that point when it is nearer qr than s.  Uses w's buffers (not w.found).
void family_nearest(const ArmConstants& arm, const Scan& scan, const Mat3& R, const Vec3& p, const double* qr,
                    const AllOptions& opt, AllWork& w, Solution& s);

}  // namespace offsetik
