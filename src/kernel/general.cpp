#include "offsetik/general.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "offsetik/config.hpp"
#include "offsetik/dense.hpp"
#include "offsetik/newton.hpp"
#include "offsetik/selftest.hpp"

namespace offsetik {

namespace {

// ---- the 15-number image of a line: Φ = (p, l, p·p, p·l, p×l, (p·p) l − 2 (p·l) p, 1) ----
void phi_of(const Vec3& p, const Vec3& l, double* f) {
    const double pp = dot(p, p), pl = dot(p, l);
    const Vec3 c = cross(p, l);
    for (int i = 0; i < 3; ++i) {
        f[i] = p[i];
        f[3 + i] = l[i];
        f[8 + i] = c[i];
        f[11 + i] = pp * l[i] - 2.0 * pl * p[i];
    }
    f[6] = pp;
    f[7] = pl;
    f[14] = 1.0;
}

// Φ of the line moved by the translation t (linear in Φ, the constant entry included)
void translate(const double* t, const double* v, double* o) {
    const double tt = t[0] * t[0] + t[1] * t[1] + t[2] * t[2];
    const double* p = v;
    const double* l = v + 3;
    const double* c = v + 8;
    const double tp = t[0] * p[0] + t[1] * p[1] + t[2] * p[2];
    const double tl = t[0] * l[0] + t[1] * l[1] + t[2] * l[2];
    const double txl[3] = {t[1] * l[2] - t[2] * l[1], t[2] * l[0] - t[0] * l[2], t[0] * l[1] - t[1] * l[0]};
    const double txc[3] = {t[1] * c[2] - t[2] * c[1], t[2] * c[0] - t[0] * c[2], t[0] * c[1] - t[1] * c[0]};
    const double k = v[14];
    for (int i = 0; i < 3; ++i) {
        o[i] = p[i] + t[i] * k;
        o[3 + i] = l[i];
        o[8 + i] = c[i] + txl[i];
        o[11 + i] = v[11 + i] - 2.0 * txc[i] + tt * l[i] - 2.0 * tl * t[i] - 2.0 * t[i] * v[7];
    }
    o[6] = v[6] + 2.0 * tp + tt * k;
    o[7] = v[7] + tl;
    o[14] = k;
}

// The three parts of a rotation about the line (w through a) acting on Φ:
// D(θ) v = out[0] + cos θ out[1] + sin θ out[2]; sgn = −1 gives D(−θ).
void joint_parts(const double* line, const double* v, double out[3][15], double sgn) {
    const double* w = line;
    const double ma[3] = {-line[3], -line[4], -line[5]};
    double u[15];
    translate(ma, v, u);
    double r[3][15];
    static const int blocks[4] = {0, 3, 8, 11};
    for (int b : blocks) {
        const double* x = u + b;
        const double d = w[0] * x[0] + w[1] * x[1] + w[2] * x[2];
        for (int i = 0; i < 3; ++i) {
            r[0][b + i] = w[i] * d;
            r[1][b + i] = x[i] - w[i] * d;
        }
        r[2][b + 0] = sgn * (w[1] * x[2] - w[2] * x[1]);
        r[2][b + 1] = sgn * (w[2] * x[0] - w[0] * x[2]);
        r[2][b + 2] = sgn * (w[0] * x[1] - w[1] * x[0]);
    }
    r[0][6] = u[6];
    r[0][7] = u[7];
    r[0][14] = u[14];
    for (int k = 1; k < 3; ++k) r[k][6] = r[k][7] = r[k][14] = 0.0;
    for (int k = 0; k < 3; ++k) translate(line + 3, r[k], out[k]);
}

// (1 + x²)·(1, cos θ, sin θ) with θ = φ + 2 atan x, as coefficients of (1, x, x²):
// H[i][a] is the x^i coefficient of the a-th trigonometric monomial.
void half_angle(double phi, double H[3][3]) {
    const double c = std::cos(phi), s = std::sin(phi);
    H[0][0] = 1.0, H[0][1] = c, H[0][2] = s;
    H[1][0] = 0.0, H[1][1] = -2.0 * s, H[1][2] = 2.0 * c;
    H[2][0] = 1.0, H[2][1] = -c, H[2][2] = -s;
}

// angle of the rotation R about the unit axis w
double angle_about(const Vec3& w, const Mat3& R) {
    const Vec3 h = std::fabs(w[0]) < 0.9 ? Vec3{1.0, 0.0, 0.0} : Vec3{0.0, 1.0, 0.0};
    Vec3 x = cross(w, h);
    x = scale(x, 1.0 / norm(x));
    const Vec3 y = matvec(R, x);
    return std::atan2(dot(w, cross(x, y)), dot(x, y));
}


// the position (0, 1, 2) of the eigen variable and of the dialytic pair (u, v)
void roles(const Arrangement& a, int& e, int& u, int& v) {
    e = a.eig;
    int rest[2], n = 0;
    for (int i = 0; i < 3; ++i)
        if (i != e) rest[n++] = i;
    u = a.mult ? rest[1] : rest[0];
    v = a.mult ? rest[0] : rest[1];
}


}  // namespace

void General::joint_order(const Arrangement& a, int* orig) const {
    for (int j = 0; j < 6; ++j) {
        const int idx = (a.shift + j) % 6;
        orig[j] = a.rev ? 5 - idx : idx;
    }
}

bool General::build(const Arrangement& a, const Mat3& Rt, const Vec3& pt, GeneralWork& w, int eig_offset) const {
    const double inv = 1.0 / scale_;
    // X = M T⁻¹ closes the loop J1 ... J6 X = I
    const Mat3 RX = matmul(arm_.RM, transpose(Rt));
    const Vec3 tX = sub(arm_.pM, matvec(RX, pt));
    Mat3 RG;
    Vec3 tG;
    if (!a.rev) {
        RG = RX;
        tG = tX;
    } else {  // the reversed loop J6⁻¹ ... J1⁻¹ X⁻¹ = I
        RG = transpose(RX);
        tG = scale(matvec(RG, tX), -1.0);
    }
    tG = scale(tG, inv);
    for (int j = 0; j < 6; ++j) {
        const int idx = (a.shift + j) % 6;
        const int o = a.rev ? 5 - idx : idx;
        Vec3 dir = a.rev ? scale(arm_.w[o], -1.0) : arm_.w[o];
        Vec3 pnt = scale(arm_.p[o], inv);
        if (j >= 6 - a.shift) {  // moved past the ground: conjugated by G
            dir = matvec(RG, dir);
            pnt = add(matvec(RG, pnt), tG);
        }
        for (int i = 0; i < 3; ++i) {
            w.lines[j][i] = dir[i];
            w.lines[j][3 + i] = pnt[i];
        }
    }
    for (int i = 0; i < 9; ++i) w.G[i] = RG[i];
    for (int i = 0; i < 3; ++i) w.G[9 + i] = tG[i];
    // left side: D_K4^a D_K5^b Φ(ℓ6)
    const Vec3 w6{w.lines[5][0], w.lines[5][1], w.lines[5][2]};
    const Vec3 a6{w.lines[5][3], w.lines[5][4], w.lines[5][5]};
    double ph6[15], t5[3][15], t4[3][15];
    phi_of(a6, w6, ph6);
    joint_parts(w.lines[4], ph6, t5, 1.0);
    for (int b = 0; b < 3; ++b) {
        joint_parts(w.lines[3], t5[b], t4, 1.0);
        for (int aa = 0; aa < 3; ++aa)
            for (int r = 0; r < 14; ++r) w.P[r * 9 + 3 * aa + b] = t4[aa][r];
    }
    double Pn[14 * 8];
    for (int r = 0; r < 14; ++r)
        for (int c = 0; c < 8; ++c) Pn[r * 8 + c] = w.P[r * 9 + 1 + c];
    const double margin = dense::left_null_space(Pn, 14, 8, w.N);
    if (!(margin > config::GENERAL_RANK_TOL)) return false;
    // right side: D_K3^a(−) D_K2^b(−) D_K1^c(−) Φ(G⁻¹ ℓ6)
    const Vec3 pt6 = matTvec(RG, sub(a6, tG));
    const Vec3 lt6 = matTvec(RG, w6);
    phi_of(pt6, lt6, w.phit);
    double t1[3][15], t2[3][15];
    joint_parts(w.lines[0], w.phit, t1, -1.0);
    for (int c = 0; c < 3; ++c) {
        joint_parts(w.lines[1], t1[c], t2, -1.0);
        for (int b = 0; b < 3; ++b) {
            double t3[3][15];
            joint_parts(w.lines[2], t2[b], t3, -1.0);
            for (int aa = 0; aa < 3; ++aa)
                for (int r = 0; r < 15; ++r) w.rhs[9 * aa + 3 * b + c][r] = t3[aa][r];
        }
    }
    for (int e = 0; e < 6; ++e) {
        const double* n = w.N + 14 * e;
        for (int m = 0; m < 27; ++m) {
            double s = 0.0;
            for (int r = 0; r < 14; ++r) s += n[r] * w.rhs[m][r];
            w.E[27 * e + m] = s;
        }
        double s0 = 0.0;
        for (int r = 0; r < 14; ++r) s0 += n[r] * w.P[r * 9];
        w.E[27 * e] -= s0;
    }
    // half-angle polynomials C[e][i2][i1][i0] (i_k: power of x of position k)
    int pe, pu, pv;
    roles(a, pe, pu, pv);
    double H[3][3][3];
    for (int k = 0; k < 3; ++k)
        half_angle(offset_[k] + (k == pe ? eig_offset * config::GENERAL_RETRY_TURN : 0.0), H[k]);
    for (int k = 0; k < 3; ++k)
        for (int i = 0; i < 144; ++i) w.sig[k][i] = 0.0;
    for (int e = 0; e < 6; ++e) {
        const double* Ee = w.E + 27 * e;
        double C[3][3][3];  // [i2][i1][i0]
        for (int i2 = 0; i2 < 3; ++i2)
            for (int i1 = 0; i1 < 3; ++i1)
                for (int i0 = 0; i0 < 3; ++i0) {
                    double s = 0.0;
                    for (int aa = 0; aa < 3; ++aa) {
                        const double h2 = H[2][i2][aa];
                        if (h2 == 0.0) continue;
                        for (int b = 0; b < 3; ++b) {
                            const double h21 = h2 * H[1][i1][b];
                            if (h21 == 0.0) continue;
                            for (int c = 0; c < 3; ++c) s += h21 * H[0][i0][c] * Ee[9 * aa + 3 * b + c];
                        }
                    }
                    C[i2][i1][i0] = s;
                }
        for (int pw[3] = {0, 0, 0}; pw[0] < 3; ++pw[0])
            for (pw[1] = 0; pw[1] < 3; ++pw[1])
                for (pw[2] = 0; pw[2] < 3; ++pw[2]) {
                    const double c = C[pw[2]][pw[1]][pw[0]];
                    const int k = pw[pe], iu = pw[pu], iv = pw[pv];
                    for (int r = 0; r < 2; ++r) w.sig[k][(2 * e + r) * 12 + 3 * (iu + r) + iv] += c;
                }
    }
    return true;
}

int General::solve(const Arrangement& a, const Mat3& Rt, const Vec3& pt, GeneralCandidate* out,
                   GeneralWork& w) const {
    int pe, pu, pv;
    roles(a, pe, pu, pv);
    double LU[144];
    int piv[12];
    int retry = 0;
    for (;; ++retry) {
        if (retry > config::GENERAL_RETRIES) return -1;
        if (!build(a, Rt, pt, w, retry)) return -1;
        for (int i = 0; i < 144; ++i) LU[i] = w.sig[2][i];
        if (dense::lu(LU, 12, piv) > config::GENERAL_LEAD_RCOND) break;
    }
    const double eoff = offset_[pe] + retry * config::GENERAL_RETRY_TURN;
    // companion [[0, I], [−Σ2⁻¹Σ0, −Σ2⁻¹Σ1]]
    double B[12 * 24];
    for (int i = 0; i < 12; ++i)
        for (int j = 0; j < 12; ++j) {
            B[i * 24 + j] = w.sig[0][i * 12 + j];
            B[i * 24 + 12 + j] = w.sig[1][i * 12 + j];
        }
    dense::lu_solve(LU, 12, piv, B, 24);
    for (int i = 0; i < 576; ++i) w.comp[i] = 0.0;
    for (int i = 0; i < 12; ++i) {
        w.comp[i * 24 + 12 + i] = 1.0;
        for (int j = 0; j < 24; ++j) w.comp[(12 + i) * 24 + j] = -B[i * 24 + j];
    }
    if (!dense::eigenvalues(w.comp, 24, w.wr, w.wi)) return -1;
    dense::qr_factor(w.P, 14, 9, w.Pqr);
    int orig[6];
    joint_order(a, orig);
    int n = 0;
    for (int k = 0; k < 24; ++k) {
        const double xr = w.wr[k], xi = w.wi[k];
        if (xi < 0.0 || !std::isfinite(xr)) continue;  // one of each conjugate pair
        const double imag = 2.0 * xi / (1.0 + xr * xr + xi * xi);  // rad
        if (imag > config::GENERAL_IMAG) continue;
        double S[144], m[12];
        for (int i = 0; i < 144; ++i) S[i] = w.sig[0][i] + xr * (w.sig[1][i] + xr * w.sig[2][i]);
        dense::inverse_iteration(S, 12, m);
        // the dialytic tangents from the monomials x_u^i x_v^j (index 3 i + j), by least squares
        double nu = 0.0, du = 0.0, nv = 0.0, dv = 0.0;
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 3; ++j) {
                if (i < 3) {
                    nu += m[3 * (i + 1) + j] * m[3 * i + j];
                    du += m[3 * i + j] * m[3 * i + j];
                }
                if (j < 2) {
                    nv += m[3 * i + j + 1] * m[3 * i + j];
                    dv += m[3 * i + j] * m[3 * i + j];
                }
            }
        if (!(du > 0.0) || !(dv > 0.0)) continue;
        double th[6];  // by position in the loop
        th[pe] = eoff + 2.0 * std::atan(xr);
        th[pu] = offset_[pu] + 2.0 * std::atan(nu / du);
        th[pv] = offset_[pv] + 2.0 * std::atan(nv / dv);
        // joints 4, 5 of the loop: the left side's monomials by least squares
        double f1[3][15], f2[3][15], f3[3][15], v1[15], v2[15], v3[15];
        auto combine = [](double parts[3][15], double t, double* o) {
            const double c = std::cos(t), s = std::sin(t);
            for (int r = 0; r < 15; ++r) o[r] = parts[0][r] + c * parts[1][r] + s * parts[2][r];
        };
        joint_parts(w.lines[0], w.phit, f1, -1.0);
        combine(f1, th[0], v1);
        joint_parts(w.lines[1], v1, f2, -1.0);
        combine(f2, th[1], v2);
        joint_parts(w.lines[2], v2, f3, -1.0);
        combine(f3, th[2], v3);
        double X[9];
        if (!dense::qr_solve(w.Pqr, v3, X)) continue;
        th[3] = std::atan2(X[6], X[3]);
        th[4] = std::atan2(X[2], X[1]);
        // joint 6 of the loop closes it: R(K6) = (R1 ... R5)ᵀ R_Gᵀ
        Mat3 Rall = identity3();
        for (int j = 0; j < 5; ++j) {
            const Vec3 wj{w.lines[j][0], w.lines[j][1], w.lines[j][2]};
            Rall = matmul(Rall, rot(wj, th[j]));
        }
        const Mat3 RG{w.G[0], w.G[1], w.G[2], w.G[3], w.G[4], w.G[5], w.G[6], w.G[7], w.G[8]};
        const Mat3 R6 = matTmul(Rall, transpose(RG));
        th[5] = angle_about(Vec3{w.lines[5][0], w.lines[5][1], w.lines[5][2]}, R6);
        GeneralCandidate& g = out[n];
        bool finite = true;
        for (int j = 0; j < 6; ++j) {
            g.q[orig[j]] = wrap(th[j]);
            finite = finite && std::isfinite(th[j]);
        }
        if (!finite) continue;
        g.imag = imag;
        ++n;
    }
    return n;
}

int General::candidates(const Mat3& R, const Vec3& p, GeneralCandidate* out, GeneralWork& w) const {
    return solve(arr_, R, p, out, w);
}

double General::margin_at(const Arrangement& a, const double* q, GeneralWork& w) const {
    Mat3 R;
    Vec3 p;
    fk(arm_, q, R, p);
    if (!build(a, R, p, w, 0)) return 0.0;
    int pe, pu, pv;
    roles(a, pe, pu, pv);
    int orig[6];
    joint_order(a, orig);
    const double x = std::tan(0.5 * (q[orig[pe]] - offset_[pe]));
    double S[144], m[12], second;
    for (int i = 0; i < 144; ++i) S[i] = w.sig[0][i] + x * (w.sig[1][i] + x * w.sig[2][i]);
    dense::null_vector(S, 12, m, second);
    return second;
}

namespace {
// The value of joint j (others as in q) where σ_min of the Jacobian is least: the best of
// 90 samples refined by golden section.
double singular_value(const ArmConstants& arm, double* q, int j, double& smin) {
    const double keep = q[j];
    auto s_at = [&](double t) {
        q[j] = t;
        return jacobian_sigma_min(arm, q);
    };
    constexpr int kSamples = 90;
    const double h = kTwoPi / kSamples;
    int ib = 0;
    double fb = 1e300;
    for (int i = 0; i < kSamples; ++i) {
        const double f = s_at(-kPi + h * i);
        if (f < fb) {
            fb = f;
            ib = i;
        }
    }
    const double t = golden_section(-kPi + h * (ib - 1), -kPi + h * (ib + 1), 60, s_at, smin);
    q[j] = keep;
    return t;
}
}  // namespace

// Poses GENERAL_BAND_STEP from a singularity of joint 2, 3 or 5 (GENERAL_BAND_TESTS
// configurations each, from a fixed stream; a joint whose least σ_min is not singular gives
// none).
std::vector<std::pair<Mat3, Vec3>> General::band_poses(const ArmConstants& arm) {
    std::vector<std::pair<Mat3, Vec3>> out;
    AngleStream gen{0x62616e64ull};
    for (int j : {1, 2, 4})
        for (int t = 0; t < config::GENERAL_BAND_TESTS; ++t) {
            double q[6];
            for (double& x : q) x = gen.next();
            double smin;
            const double ts = singular_value(arm, q, j, smin);
            if (!(smin < config::GENERAL_BAND_SINGULAR)) continue;
            q[j] = ts + config::GENERAL_BAND_STEP;
            Mat3 R;
            Vec3 p;
            fk(arm, q, R, p);
            out.emplace_back(R, p);
        }
    return out;
}

double General::root_margin(const double* q, GeneralWork& w) const { return margin_at(arr_, q, w); }

General::General(const ArmConstants& arm) : arm_(arm) {
    scale_ = std::max(0.1, arm.hess_bound - 1.0);
    offset_[0] = 0.4142135623730951;
    offset_[1] = -1.0233403713;
    offset_[2] = 2.3716049382;
    // the self-test's configurations: uniform over the torus (limits play no part here)
    constexpr int kScore = 8, kTest = config::GENERAL_SELF_TEST;
    double Q[kScore][6];
    AngleStream gen{0x73636f7265ull};
    for (auto& q : Q)
        for (double& x : q) x = gen.next();
    GeneralWork w;
    struct Scored {
        Arrangement a;
        double score;
        int waste = 0;
    };
    Scored all[72];
    int na = 0;
    for (int shift = 0; shift < 6; ++shift)
        for (int rev = 0; rev < 2; ++rev)
            for (int eig = 0; eig < 3; ++eig)
                for (int mult = 0; mult < 2; ++mult) {
                    Arrangement a{shift, rev != 0, eig, mult};
                    double s = 1e300;
                    for (int t = 0; t < kScore && s > 0.0; ++t) s = std::min(s, margin_at(a, Q[t], w));
                    all[na++] = {a, s};
                }
    // Waste: of the candidates at the poses of the first GENERAL_WASTE_TESTS score
    // configurations, those Newton does not bring to a solution in GENERAL_BAND_ITERS steps
    // (spurious eigenvalues, or roots the arrangement computes poorly: each costs a full
    // Newton run per pose).  Arrangements are tried by least waste, then best pivot score.
    {
        Mat3 Rw[kScore];
        Vec3 pw[kScore];
        const int nw = std::min(kScore, config::GENERAL_WASTE_TESTS);
        for (int t = 0; t < nw; ++t) fk(arm_, Q[t], Rw[t], pw[t]);
        GeneralCandidate c[24];
        for (int i = 0; i < na; ++i) {
            if (!(all[i].score > config::GENERAL_SCORE_MIN)) continue;
            for (int t = 0; t < nw; ++t) {
                const int n = solve(all[i].a, Rw[t], pw[t], c, w);
                if (n < 0) all[i].waste += 24;
                for (int j = 0; j < n; ++j)
                    all[i].waste += !(newton(arm_, c[j].q, Rw[t], pw[t], 1e-10, config::GENERAL_BAND_ITERS).err() < 1e-10);
            }
        }
    }
    std::stable_sort(all, all + na, [](const Scored& x, const Scored& y) {
        const bool gx = x.score > config::GENERAL_SCORE_MIN, gy = y.score > config::GENERAL_SCORE_MIN;
        if (gx != gy) return gx;
        if (gx && x.waste != y.waste) return x.waste < y.waste;
        return x.score > y.score;
    });
    // Near-singular poses: at a pose one of whose solutions is singular, an arrangement can
    // lose the accuracy of every root (its eigen variable caught in the singular solution's
    // degeneracy), not only the singular one's.  Poses a distance GENERAL_BAND_STEP from the
    // singularities of joints 2, 3 and 5; for each arrangement that passes the self-test, the
    // solutions its candidates reach in GENERAL_BAND_ITERS Newton steps; the arrangement kept
    // is the one reaching the most of the union over the arrangements tried.
    std::vector<std::pair<Mat3, Vec3>> band = band_poses(arm_);
    const size_t nb = band.size();
    struct Tried {
        Arrangement a;
        double score;
        int waste;
        std::vector<std::vector<std::array<double, 6>>> reached;  // per band pose
    };
    std::vector<Tried> passed;
    // one solution is another when every angle is within 1e-3 rad (NEAR_TOL's scale)
    auto near_any = [](const std::vector<std::array<double, 6>>& list, const double* q) {
        for (const auto& x : list)
            if (max_angle_diff(x.data(), q) < 1e-3) return true;
        return false;
    };
    GeneralCandidate cand[24];
    for (int k = 0; k < config::GENERAL_TRIALS && k < na; ++k) {
        if (!(all[k].score > config::GENERAL_SCORE_MIN)) break;  // (sorted last)
        const Arrangement arr = all[k].a;
        const int found = self_test_recovered(
            arm_, kTest, 0x6f666673657469ull, [&](const Mat3& R, const Vec3& p) { return solve(arr, R, p, cand, w); },
            [&](int i) { return cand[i].q; });
        if (found > recovered_ || k == 0) {
            arr_ = all[k].a;
            recovered_ = found;
            score_ = all[k].score;
        }
        if (found < kTest) continue;
        Tried t{arr, all[k].score, all[k].waste, {}};
        t.reached.resize(nb);
        for (size_t b = 0; b < nb; ++b) {
            const int n = std::max(0, solve(arr, band[b].first, band[b].second, cand, w));
            for (int i = 0; i < n; ++i) {
                const NewtonResult r = newton(arm_, cand[i].q, band[b].first, band[b].second, 1e-10,
                                              config::GENERAL_BAND_ITERS);
                if (!(r.err() < 1e-10)) continue;
                if (!near_any(t.reached[b], r.q)) t.reached[b].push_back({r.q[0], r.q[1], r.q[2], r.q[3], r.q[4], r.q[5]});
            }
        }
        passed.push_back(std::move(t));
        if (nb == 0) break;  // no singular band to tell them apart: the first that passes
    }
    if (!passed.empty()) {
        // the union of what the passing arrangements reached, per band pose
        std::vector<std::vector<std::array<double, 6>>> uni(nb);
        for (const Tried& t : passed)
            for (size_t b = 0; b < nb; ++b)
                for (const auto& x : t.reached[b])
                    if (!near_any(uni[b], x.data())) uni[b].push_back(x);
        int best = -1;
        size_t best_cov = 0;
        for (size_t i = 0; i < passed.size(); ++i) {
            size_t cov = 0;
            for (size_t b = 0; b < nb; ++b)
                for (const auto& y : uni[b]) cov += near_any(passed[i].reached[b], y.data());
            if (best < 0 || cov > best_cov) {  // ties: the earlier (less waste, then better score)
                best = static_cast<int>(i);
                best_cov = cov;
            }
        }
        size_t total = 0;
        for (const auto& u : uni) total += u.size();
        arr_ = passed[best].a;
        score_ = passed[best].score;
        waste_ = passed[best].waste;
        recovered_ = kTest;
        band_reached_ = static_cast<int>(best_cov);
        band_union_ = static_cast<int>(total);
        band_poses_ = static_cast<int>(nb);
    }
    tested_ = kTest;
    ok_ = recovered_ == tested_;
}

}  // namespace offsetik
