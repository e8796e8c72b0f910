// Small fixed-size linear algebra for the kernel: 3-vectors, row-major 3x3 matrices,
// rotations about unit axes, the SO(3) logarithm and 6x6 solves.  No allocation.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace offsetik {

using Vec3 = std::array<double, 3>;
using Mat3 = std::array<double, 9>;  // row-major
using Vec6 = std::array<double, 6>;
using Mat6 = std::array<double, 36>;  // row-major

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kEps = std::numeric_limits<double>::epsilon();

inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
// component of a perpendicular to the unit axis w
inline Vec3 perp(const Vec3& a, const Vec3& w) { return sub(a, scale(w, dot(a, w))); }

inline Vec3 matvec(const Mat3& A, const Vec3& v) {
    return {A[0] * v[0] + A[1] * v[1] + A[2] * v[2], A[3] * v[0] + A[4] * v[1] + A[5] * v[2],
            A[6] * v[0] + A[7] * v[1] + A[8] * v[2]};
}
inline Vec3 matTvec(const Mat3& A, const Vec3& v) {
    return {A[0] * v[0] + A[3] * v[1] + A[6] * v[2], A[1] * v[0] + A[4] * v[1] + A[7] * v[2],
            A[2] * v[0] + A[5] * v[1] + A[8] * v[2]};
}
inline Mat3 matmul(const Mat3& A, const Mat3& B) {
    Mat3 C{};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
    return C;
}
// Aᵀ·B
inline Mat3 matTmul(const Mat3& A, const Mat3& B) {
    Mat3 C{};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            C[3 * i + j] = A[i] * B[j] + A[3 + i] * B[3 + j] + A[6 + i] * B[6 + j];
    return C;
}
inline Mat3 transpose(const Mat3& A) { return {A[0], A[3], A[6], A[1], A[4], A[7], A[2], A[5], A[8]}; }
inline Mat3 identity3() { return {1, 0, 0, 0, 1, 0, 0, 0, 1}; }

// Rotate v about the unit axis w by the angle whose cosine is c and sine s (Rodrigues).
inline Vec3 rotv(const Vec3& w, double c, double s, const Vec3& v) {
    const double h = (w[0] * v[0] + w[1] * v[1] + w[2] * v[2]) * (1.0 - c);
    return {v[0] * c + (w[1] * v[2] - w[2] * v[1]) * s + w[0] * h,
            v[1] * c + (w[2] * v[0] - w[0] * v[2]) * s + w[1] * h,
            v[2] * c + (w[0] * v[1] - w[1] * v[0]) * s + w[2] * h};
}
// The rotation matrix R(w, θ) for a unit axis w.
inline Mat3 rot(const Vec3& w, double theta) {
    const double c = std::cos(theta), s = std::sin(theta), v = 1.0 - c;
    const double x = w[0], y = w[1], z = w[2];
    return {c + x * x * v,     x * y * v - z * s, x * z * v + y * s,
            y * x * v + z * s, c + y * y * v,     y * z * v - x * s,
            z * x * v - y * s, z * y * v + x * s, c + z * z * v};
}

// The rotation exp(v̂) of a rotation vector v (axis · angle, radians): Rodrigues' formula,
// its Taylor series I + v̂ + v̂²/2 below 1e-8 rad (where the axis is lost in rounding).
inline Mat3 exp3(const Vec3& v) {
    const double t = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (t >= 1e-8) return rot({v[0] / t, v[1] / t, v[2] / t}, t);
    const double x = v[0], y = v[1], z = v[2];
    return {1.0 - 0.5 * (y * y + z * z), -z + 0.5 * x * y,            y + 0.5 * x * z,
            z + 0.5 * x * y,            1.0 - 0.5 * (x * x + z * z), -x + 0.5 * y * z,
            -y + 0.5 * x * z,           x + 0.5 * y * z,             1.0 - 0.5 * (x * x + y * y)};
}

// std::fmod(a, b) for b > 0, bit for bit, without the library call for |a| < 2b (the
// common case of an angle): there a − b and a + b are exact (Sterbenz), and fmod(−b, b)
// is −0.
inline double fmod_pos(double a, double b) {
    const double x = std::fabs(a);
    if (x < b) return a;
    if (x < 2.0 * b) {
        if (a == -b) return -0.0;
        return a > 0.0 ? a - b : a + b;
    }
    return std::fmod(a, b);
}

// Angle wrapped into (−π, π].
inline double wrap(double theta) {
    double t = fmod_pos(theta + kPi, kTwoPi);
    if (t <= 0.0) t += kTwoPi;
    return t - kPi;
}
// Python's a % b for b > 0 (result in [0, b)).
inline double pymod(double a, double b) {
    double r = b > 0.0 ? fmod_pos(a, b) : std::fmod(a, b);
    if (r != 0.0 && (r < 0.0) != (b < 0.0)) r += b;
    return r;
}
// Signed difference a − b reduced to [−π, π).
inline double angdiff(double a, double b) { return pymod(a - b + kPi, kTwoPi) - kPi; }

// The largest difference of six angles modulo 2π (radians, [0, π]).
inline double max_angle_diff(const double* a, const double* b) {
    double m = 0.0;
    for (int i = 0; i < 6; ++i) {
        double d = pymod(std::fabs(a[i] - b[i]), kTwoPi);
        d = std::min(d, kTwoPi - d);
        m = std::max(m, d);
    }
    return m;
}

// Golden-section minimum of f over [a, b] in `iters` steps: returns the argmin, its value
// into f_best.
template <class F>
double golden_section(double a, double b, int iters, F f, double& f_best) {
    constexpr double g = 0.6180339887498949;
    double x1 = b - g * (b - a), x2 = a + g * (b - a);
    double f1 = f(x1), f2 = f(x2);
    for (int it = 0; it < iters; ++it) {
        if (f1 <= f2) {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = f(x2);
        }
    }
    f_best = f1 <= f2 ? f1 : f2;
    return f1 <= f2 ? x1 : x2;
}

// Rotation angle of R (radians, [0, π]).
inline double angle_of(const Mat3& R) {
    const double c = (R[0] + R[4] + R[8] - 1.0) * 0.5;
    const double a = R[7] - R[5], b = R[2] - R[6], d = R[3] - R[1];
    const double s = 0.5 * std::sqrt(a * a + b * b + d * d);
    return std::atan2(s, c);
}

// SO(3) logarithm (rotation vector, angle in [0, π]), after Pinocchio's log3: the matrix
// is re-orthonormalised, series are used near 0 and π, and the axis near π is read from
// the largest diagonal term.
Vec3 log3(const Mat3& R);

// 6x6 systems.  solve6 factors A (LU, partial pivoting) and solves A x = b; it returns the
// reciprocal condition number in the 1-norm (exact, from the inverse) or 0 when singular.
double lu_solve6(const Mat6& A, const Vec6& b, Vec6& x);
// Smallest singular value of a 6x6 matrix (one-sided Jacobi: accurate for small values).
double sigma_min6(const Mat6& A);
// Cheap bounds lo ≤ σ_min(A) ≤ hi from A⁻¹ (LU): σ_min = 1/‖A⁻¹‖₂ and
// ‖A⁻¹‖₂ ≤ ‖A⁻¹‖_F ≤ √6 ‖A⁻¹‖₂, widened by a margin far above the rounding of A⁻¹.
// False (no bounds) when A is singular or κ_F(A) ≥ BOUNDS_KAPPA_MAX, where that rounding
// could reach the margin: then use sigma_min6.
bool sigma_min_bounds6(const Mat6& A, double& lo, double& hi);
// Least-squares solve of the m columns `cols` of a 6xn matrix (normal equations by
// Householder QR on the selected columns); returns false when rank deficient.
bool lstsq6(const Mat6& A, const int* cols, int m, const Vec6& b, double* x);

}  // namespace offsetik
