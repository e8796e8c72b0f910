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
#include "offsetik/config.hpp"

namespace offsetik {

struct Candidate {
    double t6;    // rad
    int branch;   // 0-3: bit 1 shoulder sign, bit 0 elbow sign (as exhaustive.py numbered them)
    bool family;  // representative of a one-parameter family (singular pose)
    int bracket;  // index of its sign-change bracket (for refine), or -1
};

namespace scan_detail {
// one search interval of a golden-section extremum search (scan.cpp's extremum)
struct Golden {
    double a, b, x1, x2, f1, f2, sgn;
    double t, fmin;  // the result
};
// a local minimum of |f| on the grid, or a branch end where |f| decreases towards it
struct GridMin {
    int b, i, lo, hi;  // branch, sample, interval offsets (samples)
    double flo, fhi;   // f at the interval's ends
};
// an arc through the merge of branches b and partner (valid sample i, clamped sample j)
struct Arc {
    int b, partner, i, j, d;
    bool shoulder;
    double ti, tj, mlo, mhi, lo, hi;  // merge-point search
    double tm, f0, fneg, fpos;
};
// a bracket in u on an arc (arc index k)
struct ArcBracket {
    int k;
    double a, b, fa, fb;
};
// extremum searches on arcs: (arc, bracket ends and their values)
struct ArcMin {
    int k;
    double a, b, fa, fb, sgn;
};
}  // namespace scan_detail

struct ScanWork {
    std::vector<Candidate> cand;  // the result of the last candidates() call
    double min_excess = 0.0;      // m, smallest reach excess of joints 1-3 over the circle
    int families = 0;             // branches that are one-parameter families
    bool unreachable = false;     // the wrist centre certainly cannot be placed for any θ6
    bool known_found = false;     // candidates(known=...): its bracket was found and left out
    // internal buffers of scan.cpp (sized on first use, then reused)
    std::vector<double> th, cs, sn;                  // samples θ6 and their cos, sin
    std::vector<double> F, exc, m1, m3, t1, t2, t3;  // per (branch, sample): b * n + i
    std::vector<char> valid, tdone;                  // tdone: t1..t3 of (branch, sample) evaluated
    std::vector<double> br_a, br_b, br_fa, br_fb;  // brackets of the last call (for refine)
    std::vector<int> br_branch;
    std::vector<double> ia, ib, ifa, ifb, it;      // Illinois state
    std::vector<int> iside, ibr;
    std::vector<scan_detail::Golden> gold;
    std::vector<scan_detail::GridMin> mins;
    std::vector<scan_detail::Arc> arcs;
    std::vector<scan_detail::ArcBracket> abr;
    std::vector<scan_detail::ArcMin> amin;
    std::vector<int> flat, halves;                  // arc indices; halves: 2 * arc + (side > 0)
    std::vector<double> hV, hU;                     // samples of the halves (9 per half)
    std::vector<Candidate> merges;
    Mat3 K{}, B{};  // the pose's constants of the last call (v(θ6) and R_G(θ6) w5 on (1, cos, sin))
};

class Scan {
public:
    explicit Scan(const ArmConstants& arm);

    // Roots of f into w.cand.  window = {centre, half_width} (rad) restricts the search to
    // that arc of θ6 (+2 grid samples each side); known (6 angles) is a solution in the arc
    // whose own bracket is left out; ref (6 angles) skips brackets whose joints 1-3 stay far
    // from it.  A family's representative is its sample nearest θ6 = 0.
    // Returns false when the window holds samples of a family (then search the whole turn),
    // as the Python code returned None.
    bool candidates(const Mat3& R, const Vec3& p, const double* window, const double* known,
                    const double* ref, ScanWork& w) const;
    // Refine the bracketed candidates idx[0..n) of the last call to full precision.
    void refine(ScanWork& w, const int* idx, int n, double* t6_out) const;
    // The six angles (n x 6, row-major) and reach excess (m) of roots θ6 on their branches.
    void joint_angles(const Mat3& R, const Vec3& p, const double* t6, const int* branch, int n, double* q,
                      double* excess) const;

    // f, the margins and joints 1-3 at θ6 given by its cos c and sin s, on branch b (angles
    // by atan2/acos: for the roots' joint angles and the ref tests)
    struct Eval {
        double f, exc, m1, m3, t1, t2, t3;
    };
    void evaluate(const Mat3& K, const Mat3& B, double c, double s, int b, Eval& e) const;

private:
    // the trigonometry-free evaluation (see scan.cpp): stage 1 depends on θ6 only, stage 2
    // on θ6 and the shoulder sign, stage 3 on the elbow sign as well
    struct Stage1 {
        Vec3 V, G;
        double m1, x1, sg1, cp, sp;
    };
    struct Stage2 {
        double m3, exc, x3, sg3;
        double qa[3], qb[3];  // a·q and q·(w2 × a) on (cos θ3, sin θ3, 1)
        double gu[3], gv[3];  // u·g and u·(w2 × g), g = R1ᵀ G, on (cos θ3, sin θ3, 1)
        double gw;            // w2·g
    };
    struct Fast {
        double f, exc, m1, m3;
    };
    void stage1(const Mat3& K, const Mat3& B, double c, double s, Stage1& a) const;
    void stage2(const Stage1& a, double s1, Stage2& e) const;
    double stage3(const Stage2& e, double s3) const;
    // f and the margins at θ6 (cos c, sin s) on branch b, without the angles
    Fast fast(const Mat3& K, const Mat3& B, double c, double s, int b) const;
    void pose_constants(const Mat3& R, const Vec3& p, Mat3& K, Mat3& B) const;
    double f_at(const Mat3& K, const Mat3& B, double t, int b) const;
    void illinois(const Mat3& K, const Mat3& B, ScanWork& w, int iters) const;
    template <class Fn>
    void extremum(std::vector<scan_detail::Golden>& g, Fn fun) const;
    void merge_roots(ScanWork& w, int n) const;

    // constants built from the arm (see scan.cpp)
    Vec3 w_[6], p_[6];
    Mat3 RM_;
    Vec3 pM_, c0_;
    double delta1_, w12_;
    Vec3 w2p_, w1xw2_, p12_;
    double nx3_, ny3_, phi3_, r3_, w45_, radius_;
    Vec3 A0_, A1_, A2_;  // R3 (c0 − p3) + (p3 − p2) on (cos θ3, sin θ3, 1)
    Vec3 U0_, U1_, U2_;  // R3 w4 on (cos θ3, sin θ3, 1)
    Vec3 W0_, W1_, W2_;  // w2 × A0, w2 × A1, w2 × A2
    double uw_[3];       // w2·U0, w2·U1, w2·U2
    double cphi3_, sphi3_;
    Mat3 Kbase_, Bbase_;  // columns on (1, cos θ6, sin θ6)
    Vec3 x5_;
    double gcos_[config::GRID], gsin_[config::GRID], gth_[config::GRID];
};

}  // namespace offsetik
