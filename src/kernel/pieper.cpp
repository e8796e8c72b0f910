#include "offsetik/pieper.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "offsetik/config.hpp"
#include "offsetik/dense.hpp"
#include "offsetik/newton.hpp"
#include "offsetik/seed.hpp"
#include "offsetik/selftest.hpp"

namespace offsetik {

namespace {

// f = k[0] + k[1] cos θ + k[2] sin θ
struct Trig {
    double k[3];
    double at(double c, double s) const { return k[0] + k[1] * c + k[2] * s; }
};
Trig dot_trig(const Vec3& z, const Vec3& y0, const Vec3& yc, const Vec3& ys) {
    return {{dot(z, y0), dot(z, yc), dot(z, ys)}};
}

// (1 + x²)·f with θ = φ + 2 atan x, as coefficients of x^0, x^1, x^2
void to_poly(const Trig& f, double phi, double* p) {
    const double c = std::cos(phi), s = std::sin(phi);
    p[0] = f.k[0] + c * f.k[1] + s * f.k[2];
    p[1] = 2.0 * (c * f.k[2] - s * f.k[1]);
    p[2] = f.k[0] - c * f.k[1] - s * f.k[2];
}
void poly_mul(const double* a, int na, const double* b, int nb, double* out) {  // degrees na, nb
    for (int i = 0; i <= na + nb; ++i) out[i] = 0.0;
    for (int i = 0; i <= na; ++i)
        for (int j = 0; j <= nb; ++j) out[i + j] += a[i] * b[j];
}

// (largest point-to-line distance, the point) nearest, in least squares, to three lines
double meeting_point(const Vec3* w, const Vec3* o, Vec3& c) {
    double A[9] = {0}, b[3] = {0};
    for (int k = 0; k < 3; ++k) {
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                const double P = (i == j ? 1.0 : 0.0) - w[k][i] * w[k][j];
                A[3 * i + j] += P;
                b[i] += P * o[k][j];
            }
    }
    int piv[3];
    if (dense::lu(A, 3, piv) < 1e-12) return 1e300;  // two of the lines parallel
    dense::lu_solve(A, 3, piv, b, 1);
    c = {b[0], b[1], b[2]};
    double worst = 0.0;
    for (int k = 0; k < 3; ++k) worst = std::max(worst, norm(perp(sub(c, o[k]), w[k])));
    return worst;
}


}  // namespace

Pieper::Pieper(const ArmConstants& arm, double tol) : arm_(arm) {
    offset_ = 0.7853981633974483 + 0.1234567;
    Vec3 c;
    const double reach = std::max(1.0, arm.hess_bound - 1.0);
    if (meeting_point(arm.w + 3, arm.p + 3, c) <= tol * reach) {
        for (int i = 0; i < 6; ++i) {
            w_[i] = arm.w[i];
            o_[i] = arm.p[i];
        }
        RM_ = arm.RM;
        pM_ = arm.pM;
        c0_ = c;
    } else if (meeting_point(arm.w, arm.p, c) <= tol * reach) {
        // the reversed chain: T⁻¹ = M⁻¹ e^{−S6 θ6} ... e^{−S1 θ1}, axes moved by M⁻¹
        rev_ = true;
        for (int k = 0; k < 6; ++k) {
            w_[k] = matTvec(arm.RM, scale(arm.w[5 - k], -1.0));
            o_[k] = matTvec(arm.RM, sub(arm.p[5 - k], arm.pM));
        }
        RM_ = transpose(arm.RM);
        pM_ = scale(matTvec(arm.RM, arm.pM), -1.0);
        c0_ = matTvec(arm.RM, sub(c, arm.pM));
    } else {
        return;
    }
    // axes 1 and 2 of the chain solved: meeting (their common point on both) or parallel
    const Vec3 n12 = cross(w_[0], w_[1]);
    const double s12 = norm(n12);
    const Vec3 d12 = sub(o_[1], o_[0]);
    if (s12 < config::PARALLEL) {
        shoulder_ = Shoulder::Parallel;
    } else if (std::fabs(dot(d12, n12)) / s12 <= tol * reach) {
        // o1 + a w1 = o2 + b w2 (least squares)
        const double c12 = dot(w_[0], w_[1]);
        const double e1 = dot(w_[0], d12), e2 = dot(w_[1], d12);
        const double a = (e1 - c12 * e2) / (1.0 - c12 * c12);
        const Vec3 m = add(o_[0], scale(w_[0], a));
        o_[0] = m;
        o_[1] = m;
        shoulder_ = Shoulder::Meet;
    }
    // self-test on configurations over the whole torus
    const int tests = config::GENERAL_SELF_TEST;
    PieperCandidate cand[16];
    const int found = self_test_recovered(
        arm, tests, 0x70696570657221ull, [&](const Mat3& R, const Vec3& p) { return solve(R, p, cand); },
        [&](int i) { return cand[i].q; });
    ok_ = found == tests;
}

namespace {
// The wrist angles for a given θ4: θ5 turns w6 onto R4ᵀ Rw w6 about w5, θ6 closes the
// rotation; returns the closure error (rad) and writes θ5, θ6.
double wrist_for(const Vec3* w, const Mat3& Rw, double t4, double& t5, double& t6) {
    const Mat3 R4 = rot(w[3], t4);
    const Vec3 u = matTvec(R4, matvec(Rw, w[5]));
    double size;
    t5 = rotate_onto(w[4], w[5], u, size);
    const Mat3 R45 = matmul(R4, rot(w[4], t5));
    const Mat3 R6 = matTmul(R45, Rw);
    const Vec3 hlp = std::fabs(w[5][0]) < 0.9 ? Vec3{1.0, 0.0, 0.0} : Vec3{0.0, 1.0, 0.0};
    const Vec3 x = cross(w[5], hlp);
    t6 = rotate_onto(w[5], x, matvec(R6, x), size);
    return angle_of(matTmul(matmul(R45, rot(w[5], t6)), Rw));
}
}  // namespace

int Pieper::near_singular_wrist(const Mat3& Rw, double th1, double th2, double th3, PieperCandidate* out,
                                int n) const {
    constexpr int kSamples = 64;
    const double h = kTwoPi / kSamples;
    double err[kSamples];
    double emax = 0.0;
    for (int i = 0; i < kSamples; ++i) {
        double t5, t6;
        err[i] = wrist_for(w_, Rw, -kPi + h * i, t5, t6);
        emax = std::max(emax, err[i]);
    }
    auto push = [&](double t4) {
        double t5, t6;
        wrist_for(w_, Rw, t4, t5, t6);
        const double q[6] = {th1, th2, th3, t4, t5, t6};
        for (int c = 0; c < 6; ++c) out[n].q[rev_ ? 5 - c : c] = wrap(q[c]);
        ++n;
    };
    if (emax < config::FAMILY_FLAT_ERR) {  // exactly singular: any θ4 (θ6 follows) solves
        push(0.0);
        return n;
    }
    for (int i = 0; i < kSamples && n < 16; ++i) {
        const double el = err[(i + kSamples - 1) % kSamples], e = err[i], er = err[(i + 1) % kSamples];
        if (!(e <= el && e <= er && std::min(el, er) > config::FAMILY_FLAT_ERR)) continue;
        double t5, t6, fb;
        push(golden_section(-kPi + h * (i - 1), -kPi + h * (i + 1), config::FAMILY_NEAREST_ITERS,
                            [&](double t4) { return wrist_for(w_, Rw, t4, t5, t6); }, fb));
    }
    return n;
}

int Pieper::candidates(const Mat3& R, const Vec3& p, PieperCandidate* out) const { return solve(R, p, out); }

int Pieper::solve(const Mat3& R_in, const Vec3& p_in, PieperCandidate* out) const {
    Mat3 Rt = R_in;
    Vec3 pt = p_in;
    if (rev_) {  // the reversed chain reaches T⁻¹
        Rt = transpose(R_in);
        pt = scale(matvec(Rt, p_in), -1.0);
    }
    // the wrist centre's target: T M⁻¹ c0
    const Vec3 ct = add(matvec(Rt, matTvec(RM_, sub(c0_, pM_))), pt);
    const Vec3 &w1 = w_[0], &w2 = w_[1], &w3 = w_[2];
    const Vec3 g = sub(o_[1], o_[0]);
    const Vec3 e = sub(ct, o_[0]);
    const double h = dot(w1, e), rho2 = dot(e, e);
    // y(θ3) = (o3 − o2) + R3(θ3)(c0 − o3) = y0 + cos θ3 yc + sin θ3 ys
    const Vec3 d = sub(c0_, o_[2]);
    const Vec3 o32 = sub(o_[2], o_[1]);
    const double w3d = dot(w3, d);
    const Vec3 y0 = add(o32, scale(w3, w3d)), yc = sub(d, scale(w3, w3d)), ys = cross(w3, d);
    const Trig yy{{dot(o32, o32) + dot(d, d) + 2.0 * dot(o32, scale(w3, w3d)), 2.0 * dot(o32, yc),
                   2.0 * dot(o32, ys)}};
    const double w12 = dot(w1, w2), g2 = dot(g, w2), gg = dot(g, g);
    const Trig t_w2y = dot_trig(w2, y0, yc, ys), t_w1y = dot_trig(w1, y0, yc, ys), t_gy = dot_trig(g, y0, yc, ys);
    const Trig t_g1 = dot_trig(cross(w1, w2), y0, yc, ys);  // w1·(w2 × y)
    const Trig t_g2 = dot_trig(cross(g, w2), y0, yc, ys);   // g·(w2 × y)
    Trig a1, b1, a2, b2;
    for (int k = 0; k < 3; ++k) {
        a1.k[k] = w12 * t_w2y.k[k];
        b1.k[k] = t_w1y.k[k] - w12 * t_w2y.k[k];
        a2.k[k] = g2 * t_w2y.k[k] + 0.5 * yy.k[k];
        b2.k[k] = t_gy.k[k] - g2 * t_w2y.k[k];
    }
    a1.k[0] -= h - dot(w1, g);
    a2.k[0] -= 0.5 * (rho2 - gg);
    double th3[9];
    int n3 = 0;
    if (shoulder_ != Shoulder::General) {
        // one equation in θ3 alone: k0 + k1 cos θ3 + k2 sin θ3 = 0 (the distance equation when
        // axes 1, 2 meet, g = 0; the height equation when they are parallel, w1 = ±w2)
        const Trig& f = shoulder_ == Shoulder::Meet ? a2 : a1;
        Trig ff = f;
        if (shoulder_ == Shoulder::Parallel) {  // the height of R2 y along w1 = ±w2 is w2·y
            for (int k = 0; k < 3; ++k) ff.k[k] = w12 * t_w2y.k[k];
            ff.k[0] -= h - dot(w1, g);
        }
        const double r = std::hypot(ff.k[1], ff.k[2]);
        if (!(r > 1e-300)) return 0;
        const double x0 = -ff.k[0] / r;
        if (std::fabs(x0) > 1.0 + config::PIEPER_EXCESS) return 0;  // no θ3 places the centre
        const double phi = std::atan2(ff.k[2], ff.k[1]), x = std::max(-1.0, std::min(1.0, x0));
        th3[n3++] = phi + std::acos(x);
        th3[n3++] = phi - std::acos(x);
    }
    // F = Nc² + Ns² − D², Nc = a2 g1 − a1 g2, Ns = b2 a1 − b1 a2, D = b1 g2 − b2 g1
    double pa1[3], pb1[3], pg1[3], pa2[3], pb2[3], pg2[3];
    to_poly(a1, offset_, pa1);
    to_poly(b1, offset_, pb1);
    to_poly(t_g1, offset_, pg1);
    to_poly(a2, offset_, pa2);
    to_poly(b2, offset_, pb2);
    to_poly(t_g2, offset_, pg2);
    double x1[5], x2[5], Nc[5], Ns[5], D[5], F[9], tmp[9];
    poly_mul(pa2, 2, pg1, 2, x1);
    poly_mul(pa1, 2, pg2, 2, x2);
    for (int i = 0; i < 5; ++i) Nc[i] = x1[i] - x2[i];
    poly_mul(pb2, 2, pa1, 2, x1);
    poly_mul(pb1, 2, pa2, 2, x2);
    for (int i = 0; i < 5; ++i) Ns[i] = x1[i] - x2[i];
    poly_mul(pb1, 2, pg2, 2, x1);
    poly_mul(pb2, 2, pg1, 2, x2);
    for (int i = 0; i < 5; ++i) D[i] = x1[i] - x2[i];
    poly_mul(Nc, 4, Nc, 4, F);
    poly_mul(Ns, 4, Ns, 4, tmp);
    for (int i = 0; i < 9; ++i) F[i] += tmp[i];
    poly_mul(D, 4, D, 4, tmp);
    for (int i = 0; i < 9; ++i) F[i] -= tmp[i];
    double fmax = 0.0;
    for (double f : F) fmax = std::max(fmax, std::fabs(f));
    if (!(fmax > 0.0)) return 0;
    int deg = 8;
    while (deg > 0 && std::fabs(F[deg]) <= 1e-13 * fmax) --deg;
    // the roots θ3: eigenvalues of the companion matrix, and θ3 = φ + π when the degree dropped
    if (shoulder_ != Shoulder::General) deg = 0;
    else if (deg < 8) th3[n3++] = offset_ + kPi;
    if (deg > 0) {
        double C[64], wr[8], wi[8];
        for (int i = 0; i < deg * deg; ++i) C[i] = 0.0;
        for (int j = 0; j < deg; ++j) C[j] = -F[deg - 1 - j] / F[deg];
        for (int i = 1; i < deg; ++i) C[i * deg + i - 1] = 1.0;
        if (dense::eigenvalues(C, deg, wr, wi)) {
            for (int k = 0; k < deg; ++k) {
                if (wi[k] < 0.0) continue;
                const double imag = 2.0 * wi[k] / (1.0 + wr[k] * wr[k] + wi[k] * wi[k]);
                if (imag > config::GENERAL_IMAG) continue;
                th3[n3++] = offset_ + 2.0 * std::atan(wr[k]);
            }
        }
    }
    const Mat3 RtRM = matmul(Rt, transpose(RM_));  // R1 ... R6
    int n = 0;
    for (int k = 0; k < n3; ++k) {
        const double c3 = std::cos(th3[k]), s3 = std::sin(th3[k]);
        const double A1 = a1.at(c3, s3), B1 = b1.at(c3, s3), G1 = t_g1.at(c3, s3);
        const double A2 = a2.at(c3, s3), B2 = b2.at(c3, s3), G2 = t_g2.at(c3, s3);
        const double det = B1 * G2 - B2 * G1;
        double th2[2];
        int n2 = 0;
        const double sz = std::max({std::fabs(B1 * G2), std::fabs(B2 * G1), 1e-300});
        if (std::fabs(det) > 1e-9 * sz) {
            th2[n2++] = std::atan2((B2 * A1 - B1 * A2) / det, (A2 * G1 - A1 * G2) / det);
        } else {  // E1 alone (B1 c + G1 s = −A1), both of its solutions
            const double r = std::hypot(B1, G1);
            if (r < 1e-300) continue;
            if (std::fabs(A1) > (1.0 + config::PIEPER_EXCESS) * r) continue;  // no θ2 for this θ3
            const double phi = std::atan2(G1, B1), x = std::max(-1.0, std::min(1.0, -A1 / r));
            th2[n2++] = phi + std::acos(x);
            th2[n2++] = phi - std::acos(x);
        }
        for (int j = 0; j < n2; ++j) {
            const Vec3 y = add(y0, add(scale(yc, c3), scale(ys, s3)));
            const Vec3 u = add(g, rotv(w2, std::cos(th2[j]), std::sin(th2[j]), y));
            double size;
            const double th1 = rotate_onto(w1, u, e, size);
            // the wrist: R4 R5 R6 = (R1 R2 R3)ᵀ Rt RMᵀ
            const Mat3 R123 = matmul(matmul(rot(w1, th1), rot(w2, th2[j])), rot(w3, th3[k]));
            const Mat3 Rw = matTmul(R123, RtRM);
            const Vec3 &w4 = w_[3], &w5 = w_[4], &w6 = w_[5];
            const Vec3 t6 = matvec(Rw, w6);
            if (norm(perp(t6, w4)) < config::PIEPER_NEAR_WRIST) {
                // the wrist near its singularity (axis 6 turned onto axis 4): θ5 from the dot
                // product and θ4 from vectors of length ~|θ5| are lost in rounding, and the
                // solutions lie where the wrist's closure error along θ4 dips
                n = near_singular_wrist(Rw, th1, th2[j], th3[k], out, n);
                if (n >= 16) return n;
                continue;
            }
            double ta, tb, excess;
            angles_for_dot(w5, w6, w4, dot(w4, t6), ta, tb, excess);
            if (excess > config::PIEPER_EXCESS) continue;  // the wrist cannot take this orientation
            const double t5s[2] = {ta, tb};
            for (double t5 : t5s) {
                const Vec3 r6 = rotv(w5, std::cos(t5), std::sin(t5), w6);
                const double t4 = rotate_onto(w4, r6, t6, size);
                const Mat3 R6 = matmul(transpose(matmul(rot(w4, t4), rot(w5, t5))), Rw);
                const Vec3 hlp = std::fabs(w6[0]) < 0.9 ? Vec3{1.0, 0.0, 0.0} : Vec3{0.0, 1.0, 0.0};
                const Vec3 x = cross(w6, hlp);
                const double t6a = rotate_onto(w6, x, matvec(R6, x), size);
                const double q[6] = {th1, th2[j], th3[k], t4, t5, t6a};
                PieperCandidate& cand = out[n++];
                for (int i = 0; i < 6; ++i) cand.q[rev_ ? 5 - i : i] = wrap(q[i]);
                if (n >= 16) return n;
            }
        }
    }
    return n;
}

}  // namespace offsetik
