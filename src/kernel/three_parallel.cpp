#include "offsetik/three_parallel.hpp"

#include <cmath>

#include "offsetik/config.hpp"
#include "offsetik/seed.hpp"

namespace offsetik {

ThreeParallel::ThreeParallel(const ArmConstants& arm) : arm_(arm) {
    const Vec3 &w2 = arm.w[1], &w3 = arm.w[2], &w4 = arm.w[3], &w5 = arm.w[4], &w6 = arm.w[5];
    if (norm(cross(w2, w3)) > config::PARALLEL || norm(cross(w2, w4)) > config::PARALLEL) return;
    if (norm(cross(arm.w[0], w2)) < config::PARALLEL) return;  // axis 1 parallel too: planar
    // axes 5 and 6 meet (not parallel)
    const Vec3 n = cross(w5, w6);
    const double sn = norm(n);
    if (sn < config::PARALLEL) return;
    const Vec3 d = sub(arm.p[5], arm.p[4]);
    const double reach = std::max(1.0, arm.hess_bound - 1.0);
    if (std::fabs(dot(d, n)) / sn > config::PIEPER_MEET_TOL * reach) return;
    // the point of axis 5 nearest axis 6
    const double c = dot(w5, w6), e5 = dot(w5, d), e6 = dot(w6, d);
    const double s = (e5 - c * e6) / (1.0 - c * c);
    o56_ = add(arm.p[4], scale(w5, s));
    // axes 5 and 6 not parallel to axis 2 at q = 0 is not needed; the wrist must not have
    // axis 5 parallel to axis 2 (θ5 would leave w2·R5 w6 unchanged)
    if (norm(cross(w5, w2)) < config::PARALLEL) return;
    h56_ = dot(w2, sub(o56_, arm.p[0]));
    ok_ = true;
}

int ThreeParallel::candidates(const Mat3& Rt, const Vec3& pt, ThreeParallelCandidate* out) const {
    const ArmConstants& a = arm_;
    const Vec3 &w1 = a.w[0], &w2 = a.w[1], &w3 = a.w[2], &w4 = a.w[3], &w5 = a.w[4], &w6 = a.w[5];
    const double edge = config::THREE_PARALLEL_EDGE;
    // X = T M⁻¹ = (G, pt − G pM)
    const Mat3 G = matmul(Rt, transpose(a.RM));
    const Vec3 tX = sub(pt, matvec(G, a.pM));
    const Vec3 o56t = add(matvec(G, o56_), tX);
    const Vec3 gw6 = matvec(G, w6);
    double t1[2], excess;
    angles_for_dot(w1, w2, sub(o56t, a.p[0]), h56_, t1[0], t1[1], excess);
    if (excess > config::SUB_EPS) return 0;  // O56 cannot be placed: no solution
    if (std::fabs(t1[0] - t1[1]) < edge || std::fabs(std::fabs(t1[0] - t1[1]) - kTwoPi) < edge) return -1;
    int n = 0;
    for (double th1 : t1) {
        const Vec3 g = rotv(w1, std::cos(th1), std::sin(th1), w2);  // R1 w2
        double t5[2];
        angles_for_dot(w5, w6, w2, dot(g, gw6), t5[0], t5[1], excess);
        if (excess > config::SUB_EPS) continue;
        const Vec3 b = matTvec(G, g);  // Gᵀ R1 w2
        const Mat3 R1t = transpose(rot(w1, th1));
        for (double th5 : t5) {
            const Mat3 R5 = rot(w5, th5);
            const Vec3 av = matTvec(R5, w2);  // R5ᵀ w2
            double size;
            const double th6 = rotate_onto(w6, b, av, size);
            if (size < edge) return -1;  // the wrist at its singularity: θ6 free
            // H = e^{−S1θ1} X e^{−S6θ6} e^{−S5θ5}: the motion of joints 2-4
            const Mat3 R6 = rot(w6, th6);
            // rotation: R234 = R1ᵀ G R6ᵀ R5ᵀ
            const Mat3 R234 = matmul(matmul(R1t, G), transpose(matmul(R5, R6)));
            // a point of axis 4 (joint 4 fixes it): where joints 2, 3 must place it, its
            // image y = H(o4), H = e^{−S1θ1} X e^{−S6θ6} e^{−S5θ5} applied right to left
            const Vec3 x5 = add(a.p[4], matTvec(R5, sub(a.p[3], a.p[4])));  // e^{−S5θ5} o4
            const Vec3 x6 = add(a.p[5], matTvec(R6, sub(x5, a.p[5])));       // e^{−S6θ6}
            const Vec3 xX = add(matvec(G, x6), tX);                          // X
            const Vec3 y = add(a.p[0], matvec(R1t, sub(xX, a.p[0])));        // e^{−S1θ1}
            // θ3: the distance of e^{S3θ3} o4 from axis 2 equals that of y
            const Vec3 ap = perp(sub(a.p[2], a.p[1]), w2), bp = perp(sub(a.p[3], a.p[2]), w2);
            const Vec3 yp = perp(sub(y, a.p[1]), w2);
            const double D2 = dot(yp, yp);
            double t3[2];
            angles_for_dot(w3, bp, ap, 0.5 * (D2 - dot(ap, ap) - dot(bp, bp)), t3[0], t3[1], excess);
            if (excess > config::SUB_EPS) continue;
            if (std::fabs(t3[0] - t3[1]) < edge || std::fabs(std::fabs(t3[0] - t3[1]) - kTwoPi) < edge) return -1;
            for (double th3 : t3) {
                const Vec3 u = add(ap, rotv(w3, std::cos(th3), std::sin(th3), bp));
                const double th2 = rotate_onto(w2, u, yp, size);
                if (size < edge * edge) return -1;  // the point on axis 2: θ2 free
                const Mat3 R4 = matTmul(matmul(rot(w2, th2), rot(w3, th3)), R234);
                const Vec3 hlp = std::fabs(w4[0]) < 0.9 ? Vec3{1.0, 0.0, 0.0} : Vec3{0.0, 1.0, 0.0};
                const Vec3 xv = cross(w4, hlp);
                const double th4 = rotate_onto(w4, xv, matvec(R4, xv), size);
                const double q[6] = {th1, th2, th3, th4, th5, th6};
                for (int i = 0; i < 6; ++i) out[n].q[i] = wrap(q[i]);
                ++n;
            }
        }
    }
    return n;
}

}  // namespace offsetik
