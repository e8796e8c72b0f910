// The θ6 search for offset wrists: the port of exhaustive.py's OffsetScan.
//
// The arithmetic follows the Python formula for formula (same association order, same
// thresholds, same order of the candidates), so that both agree to the last bits: the
// differences left come from the platform's cos/sin/atan2/acos and from NumPy's BLAS
// 3x3 products.  The vectorised NumPy searches (Illinois, golden section) run all
// brackets in lockstep with one shared early stop; the loops below do the same.
//
// Layout: per-sample arrays hold branch b, sample i at b * n + i.  Branch b: bit 1 the
// shoulder sign (s1 = +1 for b < 2), bit 0 the elbow sign (s3 = +1 for even b).
//
// Over 800 lines: Scan::candidates is one search (grid, brackets, minima, merge arcs,
// families) whose phases share the pose's constants and ScanWork's buffers; issue 19's
// cheaper offset search replaces it, and its split is left to that rewrite.
#include "offsetik/scan.hpp"

#include <algorithm>
#include <cmath>

#include "offsetik/config.hpp"

namespace offsetik {

namespace cfg = offsetik::config;
using scan_detail::Arc;
using scan_detail::ArcBracket;
using scan_detail::ArcMin;
using scan_detail::Golden;
using scan_detail::GridMin;

namespace {

constexpr double kGolden = 0.6180339887498949;

inline double sgn_of(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : (x == 0.0 ? 0.0 : x)); }
// np.minimum (NaN propagates)
inline double npmin(double a, double b) {
    if (std::isnan(a)) return a;
    if (std::isnan(b)) return b;
    return b < a ? b : a;
}
inline double npmax(double a, double b) {
    if (std::isnan(a)) return a;
    if (std::isnan(b)) return b;
    return b > a ? b : a;
}
inline double clamp1(double x) { return npmin(npmax(x, -1.0), 1.0); }
inline Vec3 col(const Mat3& A, int j) { return {A[j], A[3 + j], A[6 + j]}; }
inline Vec3 neg(const Vec3& a) { return {-a[0], -a[1], -a[2]}; }

// _angle_about: angle about unit w turning u towards v (components ⊥ w)
double angle_about(const Vec3& w, const Vec3& u, const Vec3& v) {
    const double wx = w[0], wy = w[1], wz = w[2];
    const double ku = u[0] * wx + u[1] * wy + u[2] * wz;
    const double ux = u[0] - ku * wx, uy = u[1] - ku * wy, uz = u[2] - ku * wz;
    const double kv = v[0] * wx + v[1] * wy + v[2] * wz;
    const double vx = v[0] - kv * wx, vy = v[1] - kv * wy, vz = v[2] - kv * wz;
    const double trip = wx * (uy * vz - uz * vy) + wy * (uz * vx - ux * vz) + wz * (ux * vy - uy * vx);
    return std::atan2(trip, ux * vx + uy * vy + uz * vz);
}

}  // namespace

Scan::Scan(const ArmConstants& arm) {
    for (int i = 0; i < 6; ++i) {
        w_[i] = arm.w[i];
        p_[i] = arm.p[i];
    }
    const Vec3 &w1 = w_[0], &w2 = w_[1], &w3 = w_[2], &w4 = w_[3], &w5 = w_[4], &w6 = w_[5];
    const Vec3 &p1 = p_[0], &p2 = p_[1], &p3 = p_[2], &p6 = p_[5];
    c0_ = arm.center;
    RM_ = arm.RM;
    pM_ = arm.pM;
    const double step = (kPi - (-kPi)) / cfg::GRID;  // np.linspace(−π, π, GRID, endpoint=False)
    for (int i = 0; i < cfg::GRID; ++i) {
        gth_[i] = static_cast<double>(i) * step + (-kPi);
        gcos_[i] = std::cos(gth_[i]);
        gsin_[i] = std::sin(gth_[i]);
    }
    delta1_ = dot(w2, sub(c0_, p1));
    w12_ = dot(w1, w2);
    w2p_ = sub(w2, scale(w1, w12_));
    w1xw2_ = cross(w1, w2);
    p12_ = sub(p1, p2);
    const Vec3 c0p3 = sub(c0_, p3), p3p2 = sub(p3, p2);
    const Vec3 x3 = sub(c0p3, scale(w3, dot(c0p3, w3)));
    const Vec3 y3 = sub(p3p2, scale(w3, dot(p3p2, w3)));
    nx3_ = norm(x3);
    ny3_ = norm(y3);
    const double sy = dot(cross(w3, x3), y3), cy = dot(x3, y3);
    phi3_ = std::atan2(sy, cy);
    r3_ = std::hypot(sy, cy);
    w45_ = dot(w4, w5);
    const Vec3 u0 = sub(c0_, p6);
    const Vec3 u0_par = scale(w6, dot(u0, w6));
    const Vec3 u0_perp = sub(u0, u0_par);
    const Vec3 w6xu0 = cross(w6, u0);
    radius_ = norm(u0_perp);
    const Vec3 w5_par = scale(w6, dot(w5, w6));
    const Vec3 w5_perp = sub(w5, w5_par);
    const Vec3 w6xw5 = cross(w6, w5);
    const Vec3 helper = std::fabs(w5[0]) < 0.9 ? Vec3{1.0, 0.0, 0.0} : Vec3{0.0, 1.0, 0.0};
    const Vec3 x5 = cross(w5, helper);
    const double nx5 = norm(x5);
    x5_ = {x5[0] / nx5, x5[1] / nx5, x5[2] / nx5};
    // _rot_matrix(w3, c0 − p3, p3 − p2) and _rot_matrix(w3, w4, 0): columns (cos, sin, 1)
    {
        const Vec3 par = scale(w3, dot(w3, c0p3));
        A0_ = sub(c0p3, par);
        A1_ = cross(w3, c0p3);
        A2_ = add(par, p3p2);
    }
    {
        const Vec3 par = scale(w3, dot(w3, w4));
        U0_ = sub(w4, par);
        U1_ = cross(w3, w4);
        U2_ = par;
    }
    W0_ = cross(w2, A0_);
    W1_ = cross(w2, A1_);
    W2_ = cross(w2, A2_);
    uw_[0] = dot(w2, U0_);
    uw_[1] = dot(w2, U1_);
    uw_[2] = dot(w2, U2_);
    cphi3_ = std::cos(phi3_);
    sphi3_ = std::sin(phi3_);
    const Vec3 k0 = sub(add(u0_par, p6), pM_), k2 = neg(w6xu0), b2 = neg(w6xw5);
    for (int i = 0; i < 3; ++i) {
        Kbase_[3 * i + 0] = k0[i];
        Kbase_[3 * i + 1] = u0_perp[i];
        Kbase_[3 * i + 2] = k2[i];
        Bbase_[3 * i + 0] = w5_par[i];
        Bbase_[3 * i + 1] = w5_perp[i];
        Bbase_[3 * i + 2] = b2[i];
    }
}

// ---------------------------------------------------------------------------- f(θ6)

void Scan::pose_constants(const Mat3& R, const Vec3& p, Mat3& K, Mat3& B) const {
    const Mat3 L = matmul(R, transpose(RM_));
    K = matmul(L, Kbase_);
    for (int i = 0; i < 3; ++i) K[3 * i] += p[i] - p_[0][i];
    B = matmul(L, Bbase_);
}

void Scan::evaluate(const Mat3& K, const Mat3& B, double c, double s, int b, Eval& e) const {
    const double s1 = b < 2 ? 1.0 : -1.0;
    const double s3 = (b & 1) ? -1.0 : 1.0;
    const Vec3 V{K[0] + K[1] * c + K[2] * s, K[3] + K[4] * c + K[5] * s, K[6] + K[7] * c + K[8] * s};
    const Vec3 G{B[0] + B[1] * c + B[2] * s, B[3] + B[4] * c + B[5] * s, B[6] + B[7] * c + B[8] * s};
    const Vec3 &w1 = w_[0], &w2 = w_[1];
    const double A1 = dot(w2p_, V), Bb = dot(w1xw2_, V), vw1 = dot(w1, V);
    const double r1 = std::hypot(A1, Bb);
    const double rhs1 = delta1_ - w12_ * vw1;
    const double m1 = r1 - std::fabs(rhs1);
    double exc = npmax(-m1, 0.0);
    const double x1 = clamp1(rhs1 / npmax(r1, 1e-300));
    const double t1 = std::atan2(Bb, A1) + s1 * std::acos(x1);
    const double c1 = std::cos(t1), n1 = std::sin(t1);
    // q = R1ᵀ v + (p1 − p2), then its component ⊥ w2
    Vec3 q = rotv(w1, c1, -n1, V);
    const Vec3& p1p2 = p12_;
    q = {q[0] + p1p2[0], q[1] + p1p2[1], q[2] + p1p2[2]};
    {
        const double k = dot(w2, q);
        q = {q[0] - w2[0] * k, q[1] - w2[1] * k, q[2] - w2[2] * k};
    }
    const double D2 = dot(q, q);
    const double D = std::sqrt(D2);
    const double m3 = npmin((nx3_ + ny3_) - D, D - std::fabs(nx3_ - ny3_));
    exc += npmax(-m3, 0.0);
    const double x3 = clamp1((0.5 / r3_) * (D2 - nx3_ * nx3_ - ny3_ * ny3_));
    const double t3 = phi3_ + s3 * std::acos(x3);
    const double c3 = std::cos(t3), n3 = std::sin(t3);
    Vec3 a{A0_[0] * c3 + A1_[0] * n3 + A2_[0], A0_[1] * c3 + A1_[1] * n3 + A2_[1],
           A0_[2] * c3 + A1_[2] * n3 + A2_[2]};
    {
        const double k = dot(w2, a);
        a = {a[0] - w2[0] * k, a[1] - w2[1] * k, a[2] - w2[2] * k};
    }
    const double t2 = std::atan2(dot(q, cross(w2, a)), dot(a, q));
    const double c2 = std::cos(t2), n2 = std::sin(t2);
    Vec3 u{U0_[0] * c3 + U1_[0] * n3 + U2_[0], U0_[1] * c3 + U1_[1] * n3 + U2_[1],
           U0_[2] * c3 + U1_[2] * n3 + U2_[2]};
    u = rotv(w2, c2, n2, u);
    u = rotv(w1, c1, n1, u);
    e.f = dot(u, G) - w45_;
    e.exc = exc;
    e.m1 = m1;
    e.m3 = m3;
    e.t1 = t1;
    e.t2 = t2;
    e.t3 = t3;
}

// The same f without trigonometry: where evaluate() takes an angle φ = atan2(B, A) ± acos(x)
// only to use its cos and sin, these follow algebraically (cos φ = A/r, sin φ = B/r,
// cos g = x, sin g = sqrt((1 − x)(1 + x))), and θ2 = atan2(Y, X) gives (X, Y)/hypot(X, Y).
// The margins m1, m3, the clamping of x and the reach excess are those of evaluate();
// the values agree with it to round-off.  The products with R2 and R3 are expanded on
// (cos θ3, sin θ3, 1) so that the elbow stage is a handful of scalar operations.
inline void Scan::stage1(const Mat3& K, const Mat3& B, double c, double s, Stage1& a) const {
    a.V = {K[0] + K[1] * c + K[2] * s, K[3] + K[4] * c + K[5] * s, K[6] + K[7] * c + K[8] * s};
    a.G = {B[0] + B[1] * c + B[2] * s, B[3] + B[4] * c + B[5] * s, B[6] + B[7] * c + B[8] * s};
    const Vec3& V = a.V;
    const double A1 = dot(w2p_, V), Bb = dot(w1xw2_, V), vw1 = dot(w_[0], V);
    const double r1 = std::sqrt(A1 * A1 + Bb * Bb);
    const double rhs1 = delta1_ - w12_ * vw1;
    a.m1 = r1 - std::fabs(rhs1);
    a.x1 = clamp1(rhs1 / npmax(r1, 1e-300));
    a.sg1 = std::sqrt((1.0 - a.x1) * (1.0 + a.x1));
    if (r1 > 0.0) {
        a.cp = A1 / r1;
        a.sp = Bb / r1;
    } else {  // atan2(0, 0) = 0
        a.cp = 1.0;
        a.sp = 0.0;
    }
}

inline void Scan::stage2(const Stage1& a, double s1, Stage2& e) const {
    // θ1 = φ + s1 g
    const double c1 = a.cp * a.x1 - s1 * (a.sp * a.sg1);
    const double n1 = a.sp * a.x1 + s1 * (a.cp * a.sg1);
    const Vec3 &w1 = w_[0], &w2 = w_[1];
    Vec3 q = rotv(w1, c1, -n1, a.V);
    q = {q[0] + p12_[0], q[1] + p12_[1], q[2] + p12_[2]};
    {
        const double k = dot(w2, q);
        q = {q[0] - w2[0] * k, q[1] - w2[1] * k, q[2] - w2[2] * k};
    }
    const double D2 = dot(q, q);
    const double D = std::sqrt(D2);
    e.m3 = npmin((nx3_ + ny3_) - D, D - std::fabs(nx3_ - ny3_));
    e.exc = npmax(-a.m1, 0.0) + npmax(-e.m3, 0.0);
    e.x3 = clamp1((0.5 / r3_) * (D2 - nx3_ * nx3_ - ny3_ * ny3_));
    e.sg3 = std::sqrt((1.0 - e.x3) * (1.0 + e.x3));
    e.qa[0] = dot(A0_, q);
    e.qa[1] = dot(A1_, q);
    e.qa[2] = dot(A2_, q);
    e.qb[0] = dot(q, W0_);
    e.qb[1] = dot(q, W1_);
    e.qb[2] = dot(q, W2_);
    const Vec3 g = rotv(w1, c1, -n1, a.G);  // R1ᵀ G
    const Vec3 wg = cross(w2, g);
    e.gw = dot(w2, g);
    e.gu[0] = dot(U0_, g);
    e.gu[1] = dot(U1_, g);
    e.gu[2] = dot(U2_, g);
    e.gv[0] = dot(U0_, wg);
    e.gv[1] = dot(U1_, wg);
    e.gv[2] = dot(U2_, wg);
}

inline double Scan::stage3(const Stage2& e, double s3) const {
    // θ3 = φ3 + s3 g3
    const double c3 = cphi3_ * e.x3 - s3 * (sphi3_ * e.sg3);
    const double n3 = sphi3_ * e.x3 + s3 * (cphi3_ * e.sg3);
    // θ2 = atan2(Y, X)
    const double X = e.qa[0] * c3 + e.qa[1] * n3 + e.qa[2];
    const double Y = e.qb[0] * c3 + e.qb[1] * n3 + e.qb[2];
    const double h = std::sqrt(X * X + Y * Y);
    double c2 = 1.0, n2 = 0.0;
    if (h > 0.0) {
        c2 = X / h;
        n2 = Y / h;
    }
    // (R1 R2 u)·G = u·(R2ᵀ g) = c2 u·g − n2 u·(w2 × g) + (1 − c2)(w2·g)(w2·u)
    const double ug = e.gu[0] * c3 + e.gu[1] * n3 + e.gu[2];
    const double uv = e.gv[0] * c3 + e.gv[1] * n3 + e.gv[2];
    const double uw = uw_[0] * c3 + uw_[1] * n3 + uw_[2];
    return (c2 * ug - n2 * uv + (1.0 - c2) * (e.gw * uw)) - w45_;
}

inline Scan::Fast Scan::fast(const Mat3& K, const Mat3& B, double c, double s, int b) const {
    Stage1 a;
    stage1(K, B, c, s, a);
    Stage2 e;
    stage2(a, b < 2 ? 1.0 : -1.0, e);
    return {stage3(e, (b & 1) ? -1.0 : 1.0), e.exc, a.m1, e.m3};
}

double Scan::f_at(const Mat3& K, const Mat3& B, double t, int b) const {
    return fast(K, B, std::cos(t), std::sin(t), b).f;
}

// ---------------------------------------------------------------------------- searches

// Illinois on the brackets w.ia/ib/ifa/ifb/ibr (all in lockstep, one shared early stop);
// the roots go to w.it.
void Scan::illinois(const Mat3& K, const Mat3& B, ScanWork& w, int iters) const {
    const size_t m = w.ia.size();
    w.iside.assign(m, 0);
    w.it.resize(m);
    for (int it = 0; it < iters; ++it) {
        bool small = true;
        for (size_t k = 0; k < m; ++k) {
            double &a = w.ia[k], &b = w.ib[k], &fa = w.ifa[k], &fb = w.ifb[k];
            const double denom = fb - fa;
            const double t = denom != 0.0 ? b - fb * (b - a) / denom : 0.5 * (a + b);
            const double ft = f_at(K, B, t, w.ibr[k]);
            const bool left = fa * ft < 0.0;  // root in [a, t]
            if (left) {
                b = t;
                fb = ft;
                if (w.iside[k] == -1) fa = 0.5 * fa;
            } else {
                a = t;
                fa = ft;
                if (w.iside[k] == 1) fb = 0.5 * fb;
            }
            w.iside[k] = left ? -1 : 1;
            if (!(std::fabs(ft) < cfg::ROOT_TOL)) small = false;
        }
        if (small) break;
    }
    for (size_t k = 0; k < m; ++k) w.it[k] = std::fabs(w.ifa[k]) < std::fabs(w.ifb[k]) ? w.ia[k] : w.ib[k];
}

// Golden-section search for the extremum towards zero (min of sgn·f) on each [a, b], all in
// lockstep; stops once every search has crossed zero or every interval is below 1e-10.
// fun(k, x) evaluates search k at x.  Results in g[k].t and g[k].fmin (= sgn·min).
template <class Fn>
void Scan::extremum(std::vector<Golden>& g, Fn fun) const {
    const double gr = kGolden;
    for (size_t k = 0; k < g.size(); ++k) {
        Golden& s = g[k];
        s.x1 = s.b - gr * (s.b - s.a);
        s.x2 = s.a + gr * (s.b - s.a);
        s.f1 = s.sgn * fun(k, s.x1);
        s.f2 = s.sgn * fun(k, s.x2);
    }
    for (int it = 0; it < cfg::MIN_ITERS; ++it) {
        bool all_neg = true, narrow = true;
        for (size_t k = 0; k < g.size(); ++k) {
            Golden& s = g[k];
            const bool left = s.f1 < s.f2;  // the minimum lies in [a, x2]
            if (left)
                s.b = s.x2;
            else
                s.a = s.x1;
            const double nx1 = left ? s.b - gr * (s.b - s.a) : s.x2;
            const double nx2 = left ? s.x1 : s.a + gr * (s.b - s.a);
            const double fn = s.sgn * fun(k, left ? nx1 : nx2);
            if (left) {
                s.f2 = s.f1;
                s.f1 = fn;
            } else {
                s.f1 = s.f2;
                s.f2 = fn;
            }
            s.x1 = nx1;
            s.x2 = nx2;
            if (!(npmin(s.f1, s.f2) < 0.0)) all_neg = false;
            if (!(s.b - s.a < 1e-10)) narrow = false;
        }
        if (all_neg || narrow) break;
    }
    for (Golden& s : g) {
        s.t = s.f1 < s.f2 ? s.x1 : s.x2;
        s.fmin = s.sgn * npmin(s.f1, s.f2);
    }
}

namespace {

// Joints 1-3 of the samples are evaluated only where a far test asks for them (the brackets
// of a windowed search are a few of its 4 n samples): `done` marks the (branch, sample)
// pairs already evaluated into t[0..2].
struct FarCtx {
    double* t[3];
    char* done;
    const double* exc;
    const double* ref;
    double half;
    int n;
    const Scan* scan;
    const Mat3* K;
    const Mat3* B;
    const double* cs;
    const double* sn;
    void need(int b, int i) const {
        const int k = b * n + i;
        if (done[k]) return;
        Scan::Eval e;
        scan->evaluate(*K, *B, cs[i], sn[i], b, e);
        t[0][k] = e.t1;
        t[1][k] = e.t2;
        t[2][k] = e.t3;
        done[k] = 1;
    }
};

// _far: no root in samples i0..i1 of branch b can lie within half of ref
bool far(const FarCtx& c, int b, int i0, int i1) {
    i0 = std::max(i0, 0);
    i1 = std::min(i1, c.n - 1);
    if (i1 < i0) return false;
    for (int i = i0; i <= i1; ++i)
        if (c.exc[b * c.n + i] != 0.0) return false;
    for (int i = i0; i <= i1; ++i) c.need(b, i);
    for (int j = 0; j < 3; ++j) {
        const double* a = c.t[j] + b * c.n;
        double amax = a[i0], amin = a[i0], dmin = std::fabs(angdiff(a[i0], c.ref[j]));
        for (int i = i0 + 1; i <= i1; ++i) {
            amax = npmax(amax, a[i]);
            amin = npmin(amin, a[i]);
            dmin = npmin(dmin, std::fabs(angdiff(a[i], c.ref[j])));
        }
        const double spread = std::fabs(pymod(amax - amin + kPi, kTwoPi) - kPi);
        if (dmin > c.half + cfg::FAR_MARGIN && spread < cfg::FAR_SPREAD) return true;
    }
    return false;
}

// _far_arc: no root on the arc through the merge of b and partner (valid i, clamped j)
bool far_arc(const FarCtx& c, int b, int partner, int i, int j) {
    const int n = c.n;
    c.need(b, i);
    c.need(partner, i);
    c.need(b, j);
    c.need(partner, j);
    for (int k = 0; k < 3; ++k) {
        const double* t = c.t[k];
        const double v[4] = {t[b * n + i], t[partner * n + i], t[b * n + j], t[partner * n + j]};
        double dmin = std::fabs(angdiff(v[0], c.ref[k]));
        for (int m = 1; m < 4; ++m) dmin = npmin(dmin, std::fabs(angdiff(v[m], c.ref[k])));
        if (dmin <= c.half + cfg::FAR_MARGIN) continue;
        double amax = 0.0, amin = 0.0;
        for (int m = 0; m < 4; ++m) {
            const double x = pymod(v[m] - v[0] + kPi, kTwoPi) - kPi;
            if (m == 0) {
                amax = amin = x;
            } else {
                amax = npmax(amax, x);
                amin = npmin(amin, x);
            }
        }
        if (amax - amin < cfg::FAR_SPREAD) return true;
    }
    return false;
}

}  // namespace

// The cubic through (−1, fm), (0, f0), (1, f1), (2, f2) (samples one cell apart, f0 and f1
// of the same sign): does it come within margin·min(|f0|, |f1|) of zero, or cross it, inside
// the middle cell (0, 1)?
bool cubic_dips(double fm, double f0, double f1, double f2, double margin) {
    // Newton form on x = −1, 0, 1, 2; as monomials p = a x³ + bq x² + c x + (fm + d1), whose
    // extrema are where 3a x² + 2bq x + c = 0
    const double d1 = f0 - fm, d2 = (f1 - 2.0 * f0 + fm) / 2.0, d3 = (f2 - 3.0 * f1 + 3.0 * f0 - fm) / 6.0;
    const double a = d3, bq = d2, c = d1 + d2 - d3;
    auto p = [&](double x) { return fm + d1 + x * (c + x * (bq + x * a)); };
    const double ends = std::min(std::fabs(f0), std::fabs(f1));
    const double sg = f0 > 0.0 ? 1.0 : -1.0;
    double xs[2];
    int m = 0;
    if (a != 0.0) {
        const double disc = bq * bq - 3.0 * a * c;
        if (disc >= 0.0) {
            const double r = std::sqrt(disc);
            xs[m++] = (-bq + r) / (3.0 * a);
            xs[m++] = (-bq - r) / (3.0 * a);
        }
    } else if (bq != 0.0) {
        xs[m++] = -c / (2.0 * bq);
    }
    for (int k = 0; k < m; ++k)
        if (0.0 < xs[k] && xs[k] < 1.0 && sg * p(xs[k]) < margin * ends) return true;
    return false;
}

bool Scan::candidates(const Mat3& R, const Vec3& p, const double* window,
                      const double* known, const double* ref, ScanWork& w) const {
    Mat3 K, B;
    pose_constants(R, p, K, B);
    int n = cfg::GRID;
    const double step = 2.0 * kPi / n;
    bool strip = false;
    double k0 = 0.0, half = 0.0, centre = 0.0;
    if (window != nullptr) {
        centre = window[0];
        half = window[1];
        k0 = std::floor((centre - half + kPi) / step) - 2.0;
        const double k1 = std::ceil((centre + half + kPi) / step) + 2.0;
        const double count = k1 - k0 + 1.0;
        if (count < n) {
            // (a negative half width leaves no sample: Python raised there; here: None)
            if (!(count >= 1.0)) return false;
            strip = true;
            n = static_cast<int>(count);
        }
    }
    int kb = -1;
    double kt = 0.0;
    if (!strip) known = ref = nullptr;
    const int extra = known != nullptr ? 4 : 0;
    w.th.resize(n);
    w.cs.resize(n);
    w.sn.resize(n);
    if (!strip) {
        for (int i = 0; i < n; ++i) {
            w.th[i] = gth_[i];
            w.cs[i] = gcos_[i];
            w.sn[i] = gsin_[i];
        }
    } else {
        for (int i = 0; i < n; ++i) {
            w.th[i] = -kPi + step * (k0 + i);
            w.cs[i] = std::cos(w.th[i]);
            w.sn[i] = std::sin(w.th[i]);
        }
    }
    const size_t tot = static_cast<size_t>(4 * n + extra);
    w.F.resize(tot);
    w.exc.resize(tot);
    w.m1.resize(tot);
    w.m3.resize(tot);
    w.t1.resize(tot);
    w.t2.resize(tot);
    w.t3.resize(tot);
    // the grid: the four branches of each sample together (stage 1 shared by all four,
    // stage 2 by the two elbow branches of a shoulder sign)
    for (int i = 0; i < n; ++i) {
        Stage1 a;
        stage1(K, B, w.cs[i], w.sn[i], a);
        for (int sh = 0; sh < 2; ++sh) {
            Stage2 e;
            stage2(a, sh ? -1.0 : 1.0, e);
            for (int el = 0; el < 2; ++el) {
                const int k = (2 * sh + el) * n + i;
                w.F[k] = stage3(e, el ? -1.0 : 1.0);
                w.exc[k] = e.exc;
                w.m1[k] = a.m1;
                w.m3[k] = e.m3;
            }
        }
    }
    if (ref != nullptr) w.tdone.assign(4 * static_cast<size_t>(n), 0);  // joints 1-3: FarCtx::need
    if (extra) {
        // the known root's branch: the one whose joints 1-3 at its θ6 are its own
        const double c = std::cos(known[5]), s = std::sin(known[5]);
        double ang[4];
        bool any = false;
        for (int b = 0; b < 4; ++b) {
            Eval e;
            evaluate(K, B, c, s, b, e);
            const double t[3] = {e.t1, e.t2, e.t3};
            double mx = 0.0;
            for (int j = 0; j < 3; ++j) {
                const double d = std::fabs(angdiff(t[j], known[j]));
                mx = j == 0 ? d : npmax(mx, d);
            }
            ang[b] = mx;
            if (mx < 1e-6 && e.exc == 0.0) any = true;
        }
        if (any) {
            kb = 0;
            for (int b = 1; b < 4; ++b)
                if (ang[b] < ang[kb]) kb = b;
        }
        kt = known[5] + kTwoPi * std::nearbyint((centre - known[5]) / kTwoPi);
    }
    const double* F = w.F.data();
    const double* E = w.exc.data();
    const double* M1 = w.m1.data();
    const double* th = w.th.data();
    FarCtx fc{{w.t1.data(), w.t2.data(), w.t3.data()}, w.tdone.data(), E, ref, half, n, this, &K, &B,
              w.cs.data(), w.sn.data()};
    w.known_found = false;
    w.valid.resize(4 * n);
    for (int k = 0; k < 4 * n; ++k) w.valid[k] = E[k] <= 1e-12;
    const char* valid = w.valid.data();
    if (strip) {
        for (int k = 0; k < 4 * n; ++k)
            if (std::fabs(F[k]) < cfg::FAMILY_TOL) return false;  // a family may cross the arc
    }
    auto inner = [&](int i) { return !strip || (i != 0 && i != n - 1); };
    auto nxt = [&](int i) { return i + 1 == n ? 0 : i + 1; };
    auto prv = [&](int i) { return i == 0 ? n - 1 : i - 1; };
    w.cand.clear();
    w.merges.clear();
    std::vector<Candidate>& out = w.cand;

    // families: many samples with f ≈ 0
    bool fam[4] = {false, false, false, false};
    for (int b = 0; b < 4; ++b) {
        int ntiny = 0, nflat = 0;
        for (int i = 0; i < n; ++i) {
            const bool tiny = std::fabs(F[b * n + i]) < cfg::FAMILY_TOL;
            ntiny += tiny;
            nflat += tiny && valid[b * n + i];
        }
        if (ntiny < cfg::FAMILY_MIN) continue;
        fam[b] = true;
        if (nflat >= cfg::FAMILY_MIN) {
            int ib = -1;
            double best = 0.0, fmax = 0.0;
            for (int i = 0; i < n; ++i) {
                if (!(std::fabs(F[b * n + i]) < cfg::FAMILY_TOL && valid[b * n + i])) continue;
                // the representative does not depend on q_ref (ik's nearest point of the
                // family is family_nearest's, all.cpp): the sample nearest θ6 = 0
                const double d = std::fabs(th[i]);
                if (ib < 0 || d < best) {
                    ib = i;
                    best = d;
                }
                fmax = std::max(fmax, std::fabs(F[b * n + i]));
            }
            int roots = 0;
            if (fmax >= cfg::FAMILY_FLAT) {
                // a pose within rounding of a family pose (e.g. θ5 = 1e-8 on a UR): its isolated
                // solutions are the sign changes of f along the branch, each bisected to the root
                for (int i = 0; i < n; ++i) {
                    const int j = (i + 1) % n;
                    const double fi = F[b * n + i], fj = F[b * n + j];
                    if (!(valid[b * n + i] && valid[b * n + j] && std::fabs(fi) < cfg::FAMILY_TOL &&
                          std::fabs(fj) < cfg::FAMILY_TOL && ((fi < 0.0 && fj > 0.0) || (fi > 0.0 && fj < 0.0))))
                        continue;
                    double a = th[i], c = th[i] + step, fa = fi;
                    for (int it = 0; it < cfg::FAMILY_BISECT; ++it) {
                        const double m = 0.5 * (a + c), fm = f_at(K, B, m, b);
                        if (fm == 0.0) {
                            a = c = m;
                            break;
                        }
                        if ((fm < 0.0) == (fa < 0.0)) {
                            a = m;
                            fa = fm;
                        } else {
                            c = m;
                        }
                    }
                    out.push_back({wrap(0.5 * (a + c)), b, true, -1});
                    ++roots;
                }
            }
            // an exact family (any point solves the pose), or no root seen: the representative
            // (solve_all adds the near family's most exact points, by the pose error itself)
            if (fmax < cfg::FAMILY_FLAT || roots == 0) out.push_back({th[ib], b, true, -1});
        } else {
            // out of reach on (nearly) every sample: the point of least reach excess
            int ib = 0;
            for (int i = 1; i < n; ++i)
                if (E[b * n + i] < E[b * n + ib]) ib = i;
            w.gold.clear();
            Golden g{};
            g.a = th[ib] - step;
            g.b = th[ib] + step;
            g.sgn = 1.0;
            w.gold.push_back(g);
            extremum(w.gold, [&](size_t, double x) { return fast(K, B, std::cos(x), std::sin(x), b).exc; });
            if (w.gold[0].fmin < cfg::TOUCH_EXC) out.push_back({w.gold[0].t, b, true, -1});
        }
    }
    w.families = fam[0] + fam[1] + fam[2] + fam[3];

    // exact zeros, then sign changes
    for (int b = 0; b < 4; ++b)
        for (int i = 0; i < n; ++i)
            if (F[b * n + i] == 0.0 && !fam[b]) out.push_back({th[i], b, false, -1});
    // the brackets (and the pose they belong to) of this call, for refine()
    w.K = K;
    w.B = B;
    w.br_a.clear();
    w.br_b.clear();
    w.br_fa.clear();
    w.br_fb.clear();
    w.br_branch.clear();
    auto push_bracket = [&](double a, double b_, double fa, double fb, int br) {
        w.br_a.push_back(a);
        w.br_b.push_back(b_);
        w.br_fa.push_back(fa);
        w.br_fb.push_back(fb);
        w.br_branch.push_back(br);
    };
    for (int b = 0; b < 4; ++b) {
        if (fam[b]) continue;
        for (int i = 0; i < n; ++i) {
            const double f0 = F[b * n + i], fn = F[b * n + nxt(i)];
            if (!(f0 * fn < 0.0)) continue;
            if (strip && i == n - 1) continue;
            if (known != nullptr && b == kb && th[i] <= kt && kt <= th[i] + step) {
                w.known_found = true;
                continue;
            }
            if (ref != nullptr && far(fc, b, i, i + 1)) continue;
            if (std::max(std::fabs(f0), std::fabs(fn)) < cfg::CLUSTER_F) {
                // f flat across the sign change: up to three roots may lie within a cell or
                // two of it (near a cusp of the solution set); bracket the sign changes of
                // CLUSTER_SUB samples per cell over the cell and its neighbours instead
                const int c0 = (strip && i == 0) ? 0 : -1, c1 = (strip && i + 2 >= n) ? 1 : 2;
                const int m = (c1 - c0) * cfg::CLUSTER_SUB;
                const double t0 = th[i] + c0 * step, h = step / cfg::CLUSTER_SUB;
                // (and a pair closer than h: a local minimum of |f| whose extremum crosses 0)
                double tp = t0 - h, fp = f_at(K, B, tp, b), ta = t0, fa = f_at(K, B, t0, b);
                for (int j = 1; j <= m; ++j) {
                    const double tb = t0 + h * j, fb = f_at(K, B, tb, b);
                    if (fa * fb < 0.0 || fb == 0.0) push_bracket(ta, tb, fa, fb, b);
                    if (fp * fa > 0.0 && fa * fb > 0.0 && std::fabs(fa) <= std::fabs(fp) &&
                        std::fabs(fa) <= std::fabs(fb)) {
                        w.gold.clear();
                        Golden g{};
                        g.sgn = sgn_of(fa);
                        g.a = tp;
                        g.b = tb;
                        w.gold.push_back(g);
                        extremum(w.gold, [&](size_t, double x) { return f_at(K, B, x, b); });
                        const Golden& r = w.gold[0];
                        if (r.sgn * r.fmin <= 0.0) {
                            push_bracket(tp, r.t, fp, r.fmin, b);
                            push_bracket(r.t, tb, r.fmin, fb, b);
                        }
                    }
                    tp = ta;
                    fp = fa;
                    ta = tb;
                    fa = fb;
                }
                continue;
            }
            push_bracket(th[i], th[i] + step, f0, fn, b);
        }
    }

    // branch merges
    w.arcs.clear();
    for (int d : {1, -1}) {
        for (int b = 0; b < 4; ++b)
            for (int i = 0; i < n; ++i) {
                const int j = d == 1 ? nxt(i) : prv(i);
                if (!(valid[b * n + i] && !valid[b * n + j])) continue;
                if (!inner(i)) continue;
                const int partner = M1[b * n + j] < 0.0 ? (b ^ 2) : (b ^ 1);
                if (partner < b || fam[b] || fam[partner]) continue;
                if (!valid[partner * n + i]) continue;
                const double fb = F[b * n + i], fp = F[partner * n + i];
                if (ref != nullptr && far_arc(fc, b, partner, i, j)) continue;
                if (fb * fp < 0.0 || std::min(std::fabs(fb), std::fabs(fp)) < cfg::MERGE_F) {
                    Arc a{};
                    a.b = b;
                    a.partner = partner;
                    a.i = i;
                    a.j = j;
                    a.d = d;
                    a.shoulder = partner == (b ^ 2);
                    w.arcs.push_back(a);
                }
            }
    }
    if (!w.arcs.empty()) merge_roots(w, n);
    double mn = E[0];
    for (int k = 1; k < 4 * n; ++k) mn = npmin(mn, E[k]);
    w.min_excess = mn;
    w.unreachable = !strip && w.min_excess > 2.0 * step * radius_ + 1e-12;

    // local minima of |f| with no sign change around them
    w.mins.clear();
    for (int b = 0; b < 4; ++b)
        for (int i = 0; i < n; ++i) {
            const double f0 = F[b * n + i], fp = F[b * n + prv(i)], fn = F[b * n + nxt(i)];
            const double af = std::fabs(f0);
            if (!(af <= std::fabs(fp) && af <= std::fabs(fn) && f0 * fp > 0 && f0 * fn > 0)) continue;
            const double curv = fp - 2.0 * f0 + fn;
            const double f_est = f0 - (fn - fp) * (fn - fp) / (8.0 * curv);
            if (!(sgn_of(f0) * f_est < cfg::MIN_MARGIN * af || af < std::fabs(curv))) continue;
            if (!inner(i) || fam[b]) continue;
            if (ref != nullptr && far(fc, b, i - 1, i + 1)) continue;
            w.mins.push_back({b, i, -1, 1, fp, fn});
        }
    // a pair of roots in a cell next to a sign change (three roots within two cells, no
    // sign change across the pair's cell): the cubic through the cell's samples and their
    // outer neighbours dips past zero, or close to it, inside the cell
    for (int b = 0; b < 4; ++b) {
        if (fam[b]) continue;
        for (int i = 0; i < n; ++i) {
            if (!(F[b * n + i] * F[b * n + nxt(i)] < 0.0)) continue;
            // the cell [i−1, i] before the sign change, and [i+1, i+2] after it
            for (int c : {prv(i), nxt(i)}) {
                const int cm = prv(c), c1 = nxt(c), c2 = nxt(c1);
                if (strip && (c == 0 || c + 2 >= n)) continue;
                if (!(valid[b * n + cm] && valid[b * n + c] && valid[b * n + c1] && valid[b * n + c2])) continue;
                const double fa = F[b * n + c], fb = F[b * n + c1];
                if (!(fa * fb > 0.0)) continue;
                if (!cubic_dips(F[b * n + cm], fa, fb, F[b * n + c2], cfg::MIN_MARGIN)) continue;
                if (ref != nullptr && far(fc, b, c, c + 1)) continue;
                w.mins.push_back({b, c, 0, 1, fa, fb});
            }
        }
    }
    for (int pass = 0; pass < 2; ++pass)
        for (int b = 0; b < 4; ++b)
            for (int i = 0; i < n; ++i) {
                const int k = b * n + i;
                const double f0 = F[k], fp = F[b * n + prv(i)], fn = F[b * n + nxt(i)];
                const bool vn = valid[b * n + nxt(i)], vp = valid[b * n + prv(i)];
                const double af = std::fabs(f0);
                if (pass == 0) {
                    const bool end_hi = valid[k] && !vn && vp && af < std::fabs(fp) && f0 * fp > 0 && af < cfg::MERGE_F;
                    if (!end_hi || !inner(i) || fam[b]) continue;
                    if (ref != nullptr && far(fc, b, i - 1, i)) continue;
                    w.mins.push_back({b, i, -1, 0, fp, f0});
                } else {
                    const bool end_lo = valid[k] && !vp && vn && af < std::fabs(fn) && f0 * fn > 0 && af < cfg::MERGE_F;
                    if (!end_lo || !inner(i) || fam[b]) continue;
                    if (ref != nullptr && far(fc, b, i, i + 1)) continue;
                    w.mins.push_back({b, i, 0, 1, f0, fn});
                }
            }
    if (!w.mins.empty()) {
        w.gold.clear();
        for (const GridMin& m : w.mins) {
            Golden g{};
            g.sgn = sgn_of(F[m.b * n + m.i]);
            g.a = th[m.i] + step * m.lo;
            g.b = th[m.i] + step * m.hi;
            w.gold.push_back(g);
        }
        extremum(w.gold, [&](size_t k, double x) { return f_at(K, B, x, w.mins[k].b); });
        for (size_t k = 0; k < w.mins.size(); ++k) {
            const GridMin& m = w.mins[k];
            const Golden& g = w.gold[k];
            if (g.sgn * g.fmin <= 0.0) {
                // the extremum crosses zero: two roots, bracket both sides
                push_bracket(th[m.i] + step * m.lo, g.t, m.flo, g.fmin, m.b);
                push_bracket(g.t, th[m.i] + step * m.hi, g.fmin, m.fhi, m.b);
            } else if (std::fabs(g.fmin) < cfg::TOUCH_TOL) {
                out.push_back({g.t, m.b, false, -1});
            }
        }
    }
    if (!w.br_a.empty()) {
        w.ia = w.br_a;
        w.ib = w.br_b;
        w.ifa = w.br_fa;
        w.ifb = w.br_fb;
        w.ibr = w.br_branch;
        illinois(K, B, w, cfg::QUICK_ITERS);
        for (size_t k = 0; k < w.it.size(); ++k)
            out.push_back({w.it[k], w.br_branch[k], false, static_cast<int>(k)});
    }
    out.insert(out.end(), w.merges.begin(), w.merges.end());
    return true;
}

// Roots of f on the arcs through branch merges (exhaustive.py's _merge_roots), into w.merges.
void Scan::merge_roots(ScanWork& w, int n) const {
    const Mat3 K = w.K, B = w.B;
    const double* th = w.th.data();
    const double* F = w.F.data();
    const double step = th[1] - th[0];
    std::vector<Arc>& arcs = w.arcs;
    // θm: where the margin crosses 0, by regula falsi on [θi, θj]
    for (Arc& a : arcs) {
        a.ti = th[a.i];
        a.tj = a.ti + a.d * step;
        const double* M = a.shoulder ? w.m1.data() : w.m3.data();
        a.lo = a.ti;
        a.hi = a.tj;
        a.mlo = M[a.b * n + a.i];
        a.mhi = M[a.b * n + a.j];
        for (int it = 0; it < cfg::MERGE_ITERS; ++it) {
            const double den = a.mhi - a.mlo;
            const double t = den != 0.0 ? a.lo - a.mlo * (a.hi - a.lo) / den : 0.5 * (a.lo + a.hi);
            const Fast e = fast(K, B, std::cos(t), std::sin(t), a.b);
            const double m = a.shoulder ? e.m1 : e.m3;
            if (m > 0.0) {
                a.lo = t;
                a.mlo = m;
                a.mhi = 0.5 * a.mhi;
            } else {
                a.hi = t;
                a.mhi = m;
                a.mlo = 0.5 * a.mlo;
            }
        }
        a.tm = a.lo;  // the last point known to be inside: both branches exist there
    }
    auto arc_t = [&](const Arc& a, double u) { return a.tm + (a.ti - a.tm) * u * u; };
    auto arc_b = [&](const Arc& a, double u) { return u >= 0.0 ? a.b : a.partner; };
    auto f_arc = [&](const Arc& a, double u) { return f_at(K, B, arc_t(a, u), arc_b(a, u)); };
    for (Arc& a : arcs) {
        a.fpos = F[a.b * n + a.i];
        a.fneg = F[a.partner * n + a.i];
        a.f0 = f_arc(a, 0.0);
    }
    w.abr.clear();
    w.amin.clear();
    w.flat.clear();
    auto bracket = [&](int k, double a, double b, double fa, double fb) { w.abr.push_back({k, a, b, fa, fb}); };
    const int na = static_cast<int>(arcs.size());
    constexpr int NS = cfg::ARC_SUB + 1;  // samples per half: the merge, ARC_SUB − 1 inside, the grid sample
    double U[NS], V[NS];
    for (int k = 0; k < na; ++k) {
        const Arc& a = arcs[k];
        const bool cross_neg = a.fneg * a.f0 <= 0.0;
        const bool cross_pos = a.f0 * a.fpos < 0.0;
        if (!(cross_neg || cross_pos) && std::fabs(a.f0) < cfg::MIN_MARGIN * std::min(std::fabs(a.fneg), std::fabs(a.fpos))) {
            w.flat.push_back(k);  // f dips towards zero at the merge: search its extremum
            continue;
        }
        for (double sd : {-1.0, 1.0}) {
            U[0] = 0.0;
            V[0] = a.f0;
            for (int m = 1; m < cfg::ARC_SUB; ++m) {
                U[m] = sd * (static_cast<double>(m) / cfg::ARC_SUB);
                V[m] = f_arc(a, U[m]);
            }
            U[NS - 1] = sd;
            V[NS - 1] = sd > 0.0 ? a.fpos : a.fneg;
            // _half_tests
            bool changes[NS - 1], minima[NS - 2];
            int nchanges = 0;
            bool anymin = false;
            for (int m = 0; m < NS - 1; ++m) {
                changes[m] = V[m] * V[m + 1] < 0.0;
                nchanges += changes[m];
            }
            for (int m = 0; m < NS - 2; ++m) {
                const double P = V[m], C = V[m + 1], N = V[m + 2], aC = std::fabs(C);
                const bool is_min = aC <= std::fabs(P) && aC <= std::fabs(N) && C * P > 0.0 && C * N > 0.0;
                bool mm = false;
                if (is_min) {
                    const double curv = P - 2.0 * C + N;
                    const double f_est = C - (N - P) * (N - P) / (8.0 * curv);
                    mm = sgn_of(C) * f_est < cfg::MIN_MARGIN * aC;
                }
                minima[m] = mm;
                anymin = anymin || mm;
            }
            const bool crossed = sd < 0.0 ? cross_neg : cross_pos;
            if (crossed && nchanges == 1 && !anymin) {
                if (sd < 0.0)
                    bracket(k, -1.0, 0.0, a.fneg, a.f0);
                else
                    bracket(k, 0.0, 1.0, a.f0, a.fpos);
                continue;
            }
            for (int m = 0; m < NS - 1; ++m) {
                if (!changes[m]) continue;
                // sorted(((U[m], V[m]), (U[m+1], V[m+1])))
                const bool first = U[m] < U[m + 1] || (U[m] == U[m + 1] && V[m] <= V[m + 1]);
                if (first)
                    bracket(k, U[m], U[m + 1], V[m], V[m + 1]);
                else
                    bracket(k, U[m + 1], U[m], V[m + 1], V[m]);
            }
            for (int m = 0; m < NS - 2; ++m) {
                if (!minima[m]) continue;
                const double ua = U[m], ub = U[m + 2], fa = V[m], fb = V[m + 2];
                const bool swap = ua > ub;
                w.amin.push_back({k, swap ? ub : ua, swap ? ua : ub, swap ? fb : fa, swap ? fa : fb, sgn_of(V[m + 1])});
            }
        }
    }
    if (!w.flat.empty()) {
        w.gold.clear();
        for (int k : w.flat) {
            Golden g{};
            g.a = -1.0;
            g.b = 1.0;
            g.sgn = sgn_of(arcs[k].f0);
            w.gold.push_back(g);
        }
        extremum(w.gold, [&](size_t m, double u) { return f_arc(arcs[w.flat[m]], u); });
        for (size_t m = 0; m < w.flat.size(); ++m) {
            const int k = w.flat[m];
            const Arc& a = arcs[k];
            const Golden& g = w.gold[m];
            if (g.sgn * g.fmin <= 0.0) {
                bracket(k, -1.0, g.t, a.fneg, g.fmin);
                bracket(k, g.t, 1.0, g.fmin, a.fpos);
            } else if (std::fabs(g.fmin) < cfg::TOUCH_TOL) {
                w.merges.push_back({arc_t(a, g.t), arc_b(a, g.t), false, -1});
            }
        }
    }
    if (!w.amin.empty()) {
        w.gold.clear();
        for (const ArcMin& am : w.amin) {
            Golden g{};
            g.a = am.a;
            g.b = am.b;
            g.sgn = am.sgn;
            w.gold.push_back(g);
        }
        extremum(w.gold, [&](size_t m, double u) { return f_arc(arcs[w.amin[m].k], u); });
        for (size_t m = 0; m < w.amin.size(); ++m) {
            const ArcMin& am = w.amin[m];
            const Arc& a = arcs[am.k];
            const Golden& g = w.gold[m];
            if (g.sgn * g.fmin <= 0.0) {
                bracket(am.k, am.a, g.t, am.fa, g.fmin);
                bracket(am.k, g.t, am.b, g.fmin, am.fb);
            } else if (std::fabs(g.fmin) < cfg::TOUCH_TOL) {
                w.merges.push_back({arc_t(a, g.t), arc_b(a, g.t), false, -1});
            }
        }
    }
    if (w.abr.empty()) return;
    // Illinois in u, all brackets in lockstep
    for (int it = 0; it < cfg::ARC_ITERS; ++it) {
        bool small = true;
        for (ArcBracket& r : w.abr) {
            const Arc& a = arcs[r.k];
            const double u = r.b - r.fb * (r.b - r.a) / (r.fb != r.fa ? r.fb - r.fa : 1.0);
            const double fu = f_arc(a, u);
            const bool left = r.fa * fu < 0.0;
            if (left) {
                r.b = u;
                r.fb = fu;
                r.fa = 0.5 * r.fa;
            } else {
                r.a = u;
                r.fa = fu;
                r.fb = 0.5 * r.fb;
            }
            if (!(std::fabs(fu) < cfg::ROOT_TOL)) small = false;
        }
        if (small) break;
    }
    for (const ArcBracket& r : w.abr) {
        const Arc& a = arcs[r.k];
        const double u = std::fabs(r.fa) < std::fabs(r.fb) ? r.a : r.b;
        w.merges.push_back({arc_t(a, u), arc_b(a, u), false, -1});
    }
}

void Scan::refine(ScanWork& w, const int* idx, int n, double* t6_out) const {
    w.ia.clear();
    w.ib.clear();
    w.ifa.clear();
    w.ifb.clear();
    w.ibr.clear();
    const int nc = static_cast<int>(w.cand.size());
    const int nb = static_cast<int>(w.br_a.size());
    for (int m = 0; m < n; ++m) {
        const int i = idx[m];
        if (i < 0 || i >= nc) continue;
        const int k = w.cand[i].bracket;
        if (k < 0 || k >= nb) continue;
        w.ia.push_back(w.br_a[k]);
        w.ib.push_back(w.br_b[k]);
        w.ifa.push_back(w.br_fa[k]);
        w.ifb.push_back(w.br_fb[k]);
        w.ibr.push_back(w.br_branch[k]);
    }
    illinois(w.K, w.B, w, cfg::REFINE_ITERS);
    size_t r = 0;
    for (int m = 0; m < n; ++m) {
        const int i = idx[m];
        if (i < 0 || i >= nc) {
            t6_out[m] = std::nan("");
            continue;
        }
        const int k = w.cand[i].bracket;
        t6_out[m] = (k < 0 || k >= nb) ? w.cand[i].t6 : w.it[r++];
    }
}

void Scan::joint_angles(const Mat3& R, const Vec3& p, const double* t6, const int* branch, int n, double* q,
                        double* excess) const {
    Mat3 K, B;
    pose_constants(R, p, K, B);
    const Mat3 L = matmul(R, transpose(RM_));
    for (int k = 0; k < n; ++k) {
        const double c6 = std::cos(t6[k]), s6 = std::sin(t6[k]);
        const int b = branch[k] & 3;
        Eval e;
        evaluate(K, B, c6, s6, b, e);
        const double ts[3] = {e.t1, e.t2, e.t3};
        double uc[3], us[3];
        for (int j = 0; j < 3; ++j) {
            uc[j] = std::cos(ts[j]);
            us[j] = -std::sin(ts[j]);
        }
        auto undo123 = [&](Vec3 x) {
            for (int j = 0; j < 3; ++j) x = rotv(w_[j], uc[j], us[j], x);
            return x;
        };
        const Vec3 g{B[0] + c6 * B[1] + s6 * B[2], B[3] + c6 * B[4] + s6 * B[5], B[6] + c6 * B[7] + s6 * B[8]};
        const Vec3 Xw5 = undo123(g);
        const double t4 = angle_about(w_[3], w_[4], Xw5);
        Vec3 y = rotv(w_[5], c6, -s6, x5_);  // R6ᵀ x5
        y = matvec(L, y);
        y = undo123(y);
        y = rotv(w_[3], std::cos(t4), -std::sin(t4), y);
        const double t5 = angle_about(w_[4], x5_, y);
        double* qk = q + 6 * k;
        qk[0] = e.t1;
        qk[1] = e.t2;
        qk[2] = e.t3;
        qk[3] = t4;
        qk[4] = t5;
        qk[5] = t6[k];
        excess[k] = e.exc;
    }
}

}  // namespace offsetik
