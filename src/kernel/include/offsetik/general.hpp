// Every solution of a general 6R arm: an algebraic elimination in the style of Raghavan and
// Roth (1993) and Manocha and Canny (1994), written on the arm's screw axes instead of a DH
// table, so that it needs no structure at all (docs/general_6r.md derives it).
//
// The loop.  FK(θ) = T closes the loop K1 K2 K3 K4 K5 K6 G = I, where K_j are the joints
// (rotations about lines) and G a rigid motion fixed by the pose.  Joint 6's own line ℓ6 is
// left in place by K6, so
//     K4 K5 ℓ6 = K3⁻¹ K2⁻¹ K1⁻¹ G⁻¹ ℓ6.
// A line as the pair (point p, direction l) is mapped to 14 quantities
//     Φ = (p, l, p·p, p·l, p×l, (p·p) l − 2 (p·l) p)
// (with a constant 1: 15 numbers) on which every rigid motion acts linearly, and a rotation
// by θ about a line acts as D⁰ + cos θ D^c + sin θ D^s.  The left side is then linear in
// the 9 products of (1, c4, s4) and (1, c5, s5); eliminating the 8 non-constant ones (the
// left null space N of those 8 columns) leaves 6 equations trilinear in (1, c_i, s_i) of
// joints 1, 2, 3.  With half-angle tangents x_i, multiplied by x_u, they are 12 equations
// linear in the 12 monomials x_u^{0..3} x_v^{0..2} with coefficients quadratic in x_e:
// det(Σ0 + x Σ1 + x² Σ2) = 0, a 24-eigenvalue problem (16 roots of the 6R, 8 spurious at
// ±i).  Every real solution of the arm is a real eigenvalue; its null vector gives the two
// dialytic joints, a least-squares solve joints 4 and 5, and the loop joint 6.
//
// Which joints play which part (a cyclic shift of the loop, its direction, the eigen
// variable and the dialytic pair) is chosen at load time: special geometry (parallel or
// intersecting axes) makes some arrangements degenerate (det ≡ 0).  The constructor scores
// every arrangement and keeps one that recovers every generating configuration of a
// self-test; `ok()` is false when none does.
#pragma once

#include <utility>
#include <vector>

#include "offsetik/arm.hpp"
#include "offsetik/dense.hpp"

namespace offsetik {

struct Arrangement {
    int shift = 0;     // cyclic shift of the loop (0-5)
    bool rev = false;  // the loop walked backwards
    int eig = 0;       // which of the three dialytic-side joints is the eigen variable
    int mult = 0;      // which of the other two is multiplied by its half-angle tangent
};

// Per-call workspace (about 30 KB; one per thread).
struct GeneralWork {
    double sig[3][144];    // Σ0, Σ1, Σ2 (12 x 12)
    double comp[576];      // the 24 x 24 companion matrix
    double wr[24], wi[24];
    double P[14 * 9];      // left side's 9 columns
    dense::QR Pqr;         // and their factorisation (joints 4, 5 of each root)
    double N[6 * 14];      // left null space of the 8 non-constant ones
    double E[6 * 27];      // the 6 trilinear equations
    double rhs[27][15];    // D3^a D2^b D1^c Φt
    double phit[15];
    double lines[6][6];    // the loop's joint lines for this pose (w, a), scaled
    double G[12];          // the pose's rigid motion (R row-major, t), scaled
};

struct GeneralCandidate {
    double q[6];
    double imag;  // rad, the eigenvalue's imaginary part as an angle (0 for a real root)
};

class General {
public:
    explicit General(const ArmConstants& arm);
    bool ok() const { return ok_; }
    const Arrangement& arrangement() const { return arr_; }
    // The load-time self-test: configurations tried and recovered, and the score (the
    // smallest ratio of the second-smallest to the largest pivot of Σ(x) at true roots).
    int tested() const { return tested_; }
    int recovered() const { return recovered_; }
    double score() const { return score_; }
    // The band test (constructor): near-singular poses tried, and of the solutions the
    // passing arrangements reached there together, how many the kept one reached.
    int band_poses() const { return band_poses_; }
    int band_reached() const { return band_reached_; }
    int band_union() const { return band_union_; }
    // Of the kept arrangement's candidates at GENERAL_WASTE_TESTS poses, how many reach no
    // solution (each costs a Newton run).
    int waste() const { return waste_; }

    // Candidate configurations (at most 24) for the pose (R, p): one per real or nearly
    // real eigenvalue; Newton on the real arm polishes them.  Returns how many, or -1 when
    // the elimination failed numerically for this pose (no eigenvalues).
    int candidates(const Mat3& R, const Vec3& p, GeneralCandidate* out, GeneralWork& w) const;
    // The same with another arrangement than the one chosen at load time (diagnostics and
    // tests: which arrangements stay accurate at a pose).
    int candidates_with(const Arrangement& a, const Mat3& R, const Vec3& p, GeneralCandidate* out,
                        GeneralWork& w) const {
        return solve(a, R, p, out, w);
    }

    // For tests and the self-test: the smallest pivot ratio of Σ(x) at the configuration
    // q's own root (0 when the arrangement is degenerate there).
    double root_margin(const double* q, GeneralWork& w) const;

private:
    // the pose's equations in w (Σ0, Σ1, Σ2); false when degenerate (rank of the left side)
    bool build(const Arrangement& a, const Mat3& R, const Vec3& p, GeneralWork& w, int eig_offset) const;
    int solve(const Arrangement& a, const Mat3& R, const Vec3& p, GeneralCandidate* out, GeneralWork& w) const;
    double margin_at(const Arrangement& a, const double* q, GeneralWork& w) const;
    void joint_order(const Arrangement& a, int* orig) const;
    static std::vector<std::pair<Mat3, Vec3>> band_poses(const ArmConstants& arm);

    const ArmConstants& arm_;
    Arrangement arr_;
    bool ok_ = false;
    int tested_ = 0, recovered_ = 0;
    double score_ = 0.0;
    int band_poses_ = 0, band_reached_ = 0, band_union_ = 0, waste_ = 0;
    double scale_ = 1.0;   // m, lengths are divided by it
    double offset_[3];     // rad, the half-angle substitution θ = offset + 2 atan x per dialytic-side joint
};

}  // namespace offsetik
