#include "offsetik/newton.hpp"

#include "offsetik/config.hpp"

namespace offsetik {

NewtonResult newton(const ArmConstants& arm, const double* q0, const Mat3& Rt, const Vec3& pt, double tol,
                    int max_iter, bool likely_exact) {
    NewtonResult r;
    double* q = r.q;
    for (int i = 0; i < 6; ++i) q[i] = q0[i];
    int it = 0;
    Mat3 R;
    Vec3 p;
    Mat6 J;
    Vec6 dx, dq;
    if (likely_exact) {
        fk(arm, q, R, p);
        const double perr = norm(sub(pt, p)), oerr = norm(log3(matTmul(R, Rt)));
        if (perr + oerr < tol || max_iter <= 0) {
            r.iterations = 0;
            r.pe = perr;
            r.oe = oerr;
            return r;
        }
    }
    while (true) {
        fk_jacobian(arm, q, R, p, J);
        const Vec3 dp = sub(pt, p);
        const Vec3 rv = log3(matTmul(R, Rt));
        const double perr = norm(dp), oerr = norm(rv);
        if (perr + oerr < tol || it >= max_iter) {
            r.iterations = it;
            r.pe = perr;
            r.oe = oerr;
            return r;
        }
        const Vec3 drot = matvec(R, rv);
        for (int k = 0; k < 3; ++k) {
            dx[k] = dp[k];
            dx[k + 3] = drot[k];
        }
        const double rc = lu_solve6(J, dx, dq);
        if (!(rc > config::RCOND_MIN)) {
            // damped least squares: dq = Jᵀ (J Jᵀ + λ² I)⁻¹ dx
            Mat6 JJt;
            for (int i = 0; i < 6; ++i)
                for (int j = 0; j < 6; ++j) {
                    double s = 0.0;
                    for (int k = 0; k < 6; ++k) s += J[6 * i + k] * J[6 * j + k];
                    JJt[6 * i + j] = s + (i == j ? config::DAMPING * config::DAMPING : 0.0);
                }
            Vec6 y;
            lu_solve6(JJt, dx, y);
            for (int i = 0; i < 6; ++i) {
                double s = 0.0;
                for (int k = 0; k < 6; ++k) s += J[6 * k + i] * y[k];
                dq[i] = s;
            }
        }
        if (perr + oerr > config::CHECK_STEP) {
            double m = 0.0;
            bool finite = true;
            for (int i = 0; i < 6; ++i) {
                if (!std::isfinite(dq[i])) finite = false;
                m = std::max(m, std::fabs(dq[i]));
            }
            if (!finite) {
                r.iterations = it;
                r.pe = perr;
                r.oe = oerr;
                return r;
            }
            if (m > config::MAX_STEP)
                for (int i = 0; i < 6; ++i) dq[i] *= config::MAX_STEP / m;
        } else if (!std::isfinite(dq[0] + dq[1] + dq[2] + dq[3] + dq[4] + dq[5])) {
            r.iterations = it;
            r.pe = perr;
            r.oe = oerr;
            return r;
        }
        for (int i = 0; i < 6; ++i) q[i] += dq[i];
        ++it;
    }
}

double jacobian_sigma_min(const ArmConstants& arm, const double* q) {
    Mat3 R;
    Vec3 p;
    Mat6 J;
    fk_jacobian(arm, q, R, p, J);
    return sigma_min6(J);
}

JacobianSigma::JacobianSigma(const ArmConstants& arm, const double* q) {
    Mat3 R;
    Vec3 p;
    fk_jacobian(arm, q, R, p, J_);
    bounded_ = sigma_min_bounds6(J_, lo_, hi_);
}

double JacobianSigma::exact() {
    if (!have_) {
        s_ = sigma_min6(J_);
        have_ = true;
    }
    return s_;
}

double JacobianSigma::for_flag() {
    if (have_) return s_;
    if (bounded_ && lo_ >= config::SINGULAR_SIGMA) return lo_;
    if (bounded_ && hi_ < config::SINGULAR_SIGMA) return hi_;
    return exact();
}

}  // namespace offsetik
