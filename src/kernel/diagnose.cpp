#include "offsetik/diagnose.hpp"

#include <algorithm>
#include <cmath>

#include "offsetik/config.hpp"

namespace offsetik {

namespace {
// the residual [dp; R log(Rᵀ Rt)] at q, its squared norm, and the Jacobian
double residual(const ArmConstants& arm, const double* q, const Mat3& Rt, const Vec3& pt, Mat6& J, Vec6& dx) {
    Mat3 R;
    Vec3 p;
    fk_jacobian(arm, q, R, p, J);
    const Vec3 dp = sub(pt, p);
    const Vec3 dr = matvec(R, log3(matTmul(R, Rt)));
    double e = 0.0;
    for (int k = 0; k < 3; ++k) {
        dx[k] = dp[k];
        dx[k + 3] = dr[k];
        e += dp[k] * dp[k] + dr[k] * dr[k];
    }
    return e;
}
}  // namespace

int least_squares(const ArmConstants& arm, const double* starts, int n, const Mat3& Rt, const Vec3& pt, double* q_out,
                  double& pe, double& oe) {
    double best_err = 1e300;
    int best_it = 0;
    for (int s = 0; s < n; ++s) {
        double q[6];
        for (int i = 0; i < 6; ++i) q[i] = std::min(std::max(starts[6 * s + i], arm.lower[i]), arm.upper[i]);
        Mat6 J;
        Vec6 dx;
        double err = residual(arm, q, Rt, pt, J, dx);
        double lam = config::LSQ_LAMBDA0;
        int it = 0;
        for (; it < config::LSQ_ITERS; ++it) {
            Mat6 H;
            Vec6 g, dq;
            for (int i = 0; i < 6; ++i) {
                double gi = 0.0;
                for (int k = 0; k < 6; ++k) gi += J[6 * k + i] * dx[k];
                g[i] = gi;
                for (int j = 0; j < 6; ++j) {
                    double h = 0.0;
                    for (int k = 0; k < 6; ++k) h += J[6 * k + i] * J[6 * k + j];
                    H[6 * i + j] = h;
                }
            }
            for (int i = 0; i < 6; ++i) H[6 * i + i] += lam * (H[6 * i + i] + 1e-9);
            lu_solve6(H, g, dq);
            double qn[6];
            bool finite = true;
            for (int i = 0; i < 6; ++i) {
                qn[i] = std::min(std::max(q[i] + dq[i], arm.lower[i]), arm.upper[i]);
                finite = finite && std::isfinite(qn[i]);
            }
            Mat6 Jn;
            Vec6 dxn;
            const double errn = finite ? residual(arm, qn, Rt, pt, Jn, dxn) : 1e300;
            if (errn < err) {
                const bool done = err - errn < 1e-15 * std::max(1.0, err);
                for (int i = 0; i < 6; ++i) q[i] = qn[i];
                J = Jn;
                dx = dxn;
                err = errn;
                lam = std::max(lam / 3.0, 1e-12);
                if (done) break;
            } else {
                lam *= 4.0;
                if (lam > 1e8) break;
            }
        }
        if (err < best_err) {
            best_err = err;
            best_it = it;
            for (int i = 0; i < 6; ++i) q_out[i] = q[i];
        }
    }
    pose_error(arm, q_out, Rt, pt, pe, oe);
    return best_it;
}

}  // namespace offsetik
