// Every in-limit solution of one pose: the starts of the arm's complete method (the θ6
// scan's roots for offset wrists, the general elimination's roots for general arms, the
// virtual-wrist closed form for spherical wrists) polished by Newton on the real arm, put
// into the limits, deduplicated.
#pragma once

#include <vector>

#include "offsetik/arm.hpp"
#include "offsetik/general.hpp"
#include "offsetik/model.hpp"
#include "offsetik/newton.hpp"
#include "offsetik/scan.hpp"
#include "offsetik/seed.hpp"

namespace offsetik {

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
    GeneralWork general;
    GeneralCandidate gcand[24];
    PieperCandidate pcand[16];
    ThreeParallelCandidate tcand[8];
    bool incomplete = false;  // the last solve_all could not run its complete method on the pose
    Attempt best;             // its best Newton result, converged or not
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
    // numeric-only arms: stop at the first in-limit solution (ik without q_ref), and try the
    // retry starts when none was found (ik)
    bool first_only = false;
    bool retry = false;
};

// Fills w.found (in-limit, sorted by distance to qr when given) and w.outside.
// window (with qr, offset wrists): only θ6 roots within window of qr[5] are polished and no
// seeds are used; known: a solution already in hand (its root is not polished again).
// A Numeric arm runs its multi-start Newton (opt.first_only, opt.retry) and sets w.incomplete.
void solve_all(const Model& m, const Mat3& R, const Vec3& p, const double* qr, const AllOptions& opt,
               const double* window, const double* known, AllWork& w);

// On a one-parameter family (a scan solution with singular set: branch s.branch of the θ6
// search at a singular pose) the in-limit point nearest qr: the family sampled at the scan's
// grid, the nearest sample refined by golden section on θ6, polished by Newton.  s is
// replaced by that point when it is nearer qr than s.  Uses w's buffers (not w.found).
void family_nearest(const ArmConstants& arm, const Scan& scan, const Mat3& R, const Vec3& p, const double* qr,
                    const AllOptions& opt, AllWork& w, Solution& s);

}  // namespace offsetik
