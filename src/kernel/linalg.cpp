#include "offsetik/linalg.hpp"

#include "offsetik/config.hpp"

#include <algorithm>

namespace offsetik {

namespace {
const double kPrec2 = std::cbrt(kEps);  // Pinocchio's TaylorSeriesExpansion precision<2>
}

Vec3 log3(const Mat3& Rin) {
    // re-orthonormalise: columns c0, c1 normalised, c2 = c0 × c1, c0 = c1 × c2
    const double r00 = Rin[0], r10 = Rin[3], r20 = Rin[6];
    const double r01 = Rin[1], r11 = Rin[4], r21 = Rin[7];
    const double n0 = std::sqrt(r00 * r00 + r10 * r10 + r20 * r20);
    double a0 = r00 / n0, a1 = r10 / n0, a2 = r20 / n0;
    const double n1 = std::sqrt(r01 * r01 + r11 * r11 + r21 * r21);
    const double b0 = r01 / n1, b1 = r11 / n1, b2 = r21 / n1;
    const double c0 = a1 * b2 - a2 * b1, c1 = a2 * b0 - a0 * b2, c2 = a0 * b1 - a1 * b0;
    a0 = b1 * c2 - b2 * c1;
    a1 = b2 * c0 - b0 * c2;
    a2 = b0 * c1 - b1 * c0;
    const Mat3 R{a0, b0, c0, a1, b1, c1, a2, b2, c2};
    const double tr = a0 + b1 + c2;
    const double cosv = (tr - 1.0) / 2.0;
    const double acos_exp = std::sqrt(2.0 * (1.0 - cosv) + kEps * kEps);
    double theta;
    if (tr <= 3.0 - kPrec2) {
        theta = tr >= -1.0 + kPrec2 ? std::acos(std::clamp(cosv, -1.0, 1.0)) : kPi - acos_exp;
    } else {
        theta = acos_exp;
    }
    if (cosv < -1.0 + kPrec2) {
        // near π: the axis from the largest diagonal term
        double val[3];
        for (int i = 0; i < 3; ++i) val[i] = 2.0 * R[4 * i] - tr + 1.0;
        int k;
        if (val[0] >= val[1]) k = val[0] >= val[2] ? 0 : 2;
        else k = val[1] >= val[2] ? 1 : 2;
        const int i0 = k, i1 = (k + 1) % 3, i2 = (k + 2) % 3;
        auto at = [&](int i, int j) { return R[3 * i + j]; };
        const double s = std::sqrt(val[i0] + kEps + kEps * kEps) * (at(i2, i1) >= at(i1, i2) ? 1.0 : -1.0);
        Vec3 axis{};
        axis[i0] = s / 2.0;
        axis[i1] = 1.0 / (2 * s) * (at(i1, i0) + at(i0, i1));
        axis[i2] = 1.0 / (2 * s) * (at(i2, i0) + at(i0, i2));
        const double w = 1.0 / (2 * s) * (at(i2, i1) - at(i1, i2));
        const double nrm = norm(axis);
        const double angle = 2.0 * std::atan2(nrm, w);
        return scale(axis, angle / nrm);
    }
    const double ax = 0.5 * (b2 - c1), ay = 0.5 * (c0 - a2), az = 0.5 * (a1 - b0);
    const double nsq = ax * ax + ay * ay + az * az;
    const double t = theta >= kPrec2 ? theta / std::sin(theta) : 1.0 + nsq / 6.0 + nsq * nsq * 3.0 / 40.0;
    return {t * ax, t * ay, t * az};
}

namespace {
// LU with partial pivoting in place; returns false when a pivot is exactly zero.
bool lu6(Mat6& A, int* piv) {
    for (int k = 0; k < 6; ++k) {
        int p = k;
        double m = std::fabs(A[6 * k + k]);
        for (int i = k + 1; i < 6; ++i)
            if (std::fabs(A[6 * i + k]) > m) { m = std::fabs(A[6 * i + k]); p = i; }
        piv[k] = p;
        if (!(m > 0.0)) return false;
        if (p != k)
            for (int j = 0; j < 6; ++j) std::swap(A[6 * k + j], A[6 * p + j]);
        const double inv = 1.0 / A[6 * k + k];
        for (int i = k + 1; i < 6; ++i) {
            const double f = A[6 * i + k] * inv;
            A[6 * i + k] = f;
            for (int j = k + 1; j < 6; ++j) A[6 * i + j] -= f * A[6 * k + j];
        }
    }
    return true;
}
void lu6_solve(const Mat6& LU, const int* piv, double* x) {
    for (int k = 0; k < 6; ++k)
        if (piv[k] != k) std::swap(x[k], x[piv[k]]);
    for (int i = 1; i < 6; ++i)
        for (int j = 0; j < i; ++j) x[i] -= LU[6 * i + j] * x[j];
    for (int i = 5; i >= 0; --i) {
        for (int j = i + 1; j < 6; ++j) x[i] -= LU[6 * i + j] * x[j];
        x[i] /= LU[6 * i + i];
    }
}
}  // namespace

double lu_solve6(const Mat6& A, const Vec6& b, Vec6& x) {
    Mat6 LU = A;
    int piv[6];
    if (!lu6(LU, piv)) return 0.0;
    double anorm = 0.0;
    for (int j = 0; j < 6; ++j) {
        double s = 0.0;
        for (int i = 0; i < 6; ++i) s += std::fabs(A[6 * i + j]);
        anorm = std::max(anorm, s);
    }
    // ‖A⁻¹‖₁: the largest column sum of the inverse
    double inorm = 0.0;
    for (int j = 0; j < 6; ++j) {
        double e[6] = {0, 0, 0, 0, 0, 0};
        e[j] = 1.0;
        lu6_solve(LU, piv, e);
        double s = 0.0;
        for (int i = 0; i < 6; ++i) s += std::fabs(e[i]);
        inorm = std::max(inorm, s);
    }
    for (int i = 0; i < 6; ++i) x[i] = b[i];
    lu6_solve(LU, piv, x.data());
    const double rc = 1.0 / (anorm * inorm);
    return std::isfinite(rc) ? rc : 0.0;
}

bool sigma_min_bounds6(const Mat6& A, double& lo, double& hi) {
    Mat6 LU = A;
    int piv[6];
    if (!lu6(LU, piv)) return false;
    double a2 = 0.0, f2 = 0.0;
    for (int i = 0; i < 36; ++i) a2 += A[i] * A[i];
    for (int j = 0; j < 6; ++j) {
        double e[6] = {0, 0, 0, 0, 0, 0};
        e[j] = 1.0;
        lu6_solve(LU, piv, e);
        for (int i = 0; i < 6; ++i) f2 += e[i] * e[i];
    }
    const double finv = std::sqrt(f2);
    if (!(finv * std::sqrt(a2) < config::BOUNDS_KAPPA_MAX)) return false;  // (NaN: false too)
    lo = (1.0 - config::BOUNDS_MARGIN) / finv;
    hi = (1.0 + config::BOUNDS_MARGIN) * std::sqrt(6.0) / finv;
    return true;
}

double sigma_min6(const Mat6& A) {
    // one-sided Jacobi on the columns of a copy of A
    double U[36];
    for (int i = 0; i < 36; ++i) U[i] = A[i];
    for (int sweep = 0; sweep < 60; ++sweep) {
        double off = 0.0;
        for (int p = 0; p < 5; ++p)
            for (int q = p + 1; q < 6; ++q) {
                double alpha = 0.0, beta = 0.0, gamma = 0.0;
                for (int i = 0; i < 6; ++i) {
                    alpha += U[6 * i + p] * U[6 * i + p];
                    beta += U[6 * i + q] * U[6 * i + q];
                    gamma += U[6 * i + p] * U[6 * i + q];
                }
                if (gamma == 0.0) continue;
                const double c2 = std::fabs(gamma) / std::sqrt(alpha * beta);
                off = std::max(off, c2);
                if (c2 < 1e-15) continue;
                const double zeta = (beta - alpha) / (2.0 * gamma);
                const double t = (zeta >= 0 ? 1.0 : -1.0) / (std::fabs(zeta) + std::sqrt(1.0 + zeta * zeta));
                const double c = 1.0 / std::sqrt(1.0 + t * t), s = c * t;
                for (int i = 0; i < 6; ++i) {
                    const double up = U[6 * i + p], uq = U[6 * i + q];
                    U[6 * i + p] = c * up - s * uq;
                    U[6 * i + q] = s * up + c * uq;
                }
            }
        if (off < 1e-15) break;
    }
    double smin = std::numeric_limits<double>::infinity();
    for (int j = 0; j < 6; ++j) {
        double s = 0.0;
        for (int i = 0; i < 6; ++i) s += U[6 * i + j] * U[6 * i + j];
        smin = std::min(smin, std::sqrt(s));
    }
    return smin;
}

bool lstsq6(const Mat6& A, const int* cols, int m, const Vec6& b, double* x) {
    // Householder QR of the 6 x m matrix of the chosen columns
    double Q[36];
    double rhs[6];
    for (int i = 0; i < 6; ++i) {
        rhs[i] = b[i];
        for (int j = 0; j < m; ++j) Q[6 * i + j] = A[6 * i + cols[j]];
    }
    double scale_ = 0.0;
    for (int i = 0; i < 6 * m && i < 36; ++i) scale_ = std::max(scale_, std::fabs(Q[i]));
    for (int k = 0; k < m; ++k) {
        double nrm = 0.0;
        for (int i = k; i < 6; ++i) nrm += Q[6 * i + k] * Q[6 * i + k];
        nrm = std::sqrt(nrm);
        if (nrm <= 1e-14 * std::max(scale_, 1.0)) return false;
        const double alpha = Q[6 * k + k] > 0 ? -nrm : nrm;
        double v[6];
        for (int i = 0; i < 6; ++i) v[i] = i < k ? 0.0 : Q[6 * i + k];
        v[k] -= alpha;
        double vv = 0.0;
        for (int i = k; i < 6; ++i) vv += v[i] * v[i];
        if (vv == 0.0) continue;
        for (int j = k; j < m; ++j) {
            double s = 0.0;
            for (int i = k; i < 6; ++i) s += v[i] * Q[6 * i + j];
            s *= 2.0 / vv;
            for (int i = k; i < 6; ++i) Q[6 * i + j] -= s * v[i];
        }
        double s = 0.0;
        for (int i = k; i < 6; ++i) s += v[i] * rhs[i];
        s *= 2.0 / vv;
        for (int i = k; i < 6; ++i) rhs[i] -= s * v[i];
    }
    for (int k = m - 1; k >= 0; --k) {
        double s = rhs[k];
        for (int j = k + 1; j < m; ++j) s -= Q[6 * k + j] * x[j];
        x[k] = s / Q[6 * k + k];
    }
    return true;
}

}  // namespace offsetik
