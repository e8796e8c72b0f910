#include "offsetik/arm.hpp"

#include "offsetik/config.hpp"

namespace offsetik {

namespace {
Vec3 v3(const double* x) { return {x[0], x[1], x[2]}; }
}  // namespace

ArmConstants::ArmConstants(const double* S, const double* home, const double* lower_, const double* upper_,
                           int kind_, const double* center_, const double* shifts_, double hess_bound_)
    : kind(static_cast<WristKind>(kind_)), hess_bound(hess_bound_) {
    for (int i = 0; i < 6; ++i) {
        Vec3 v{S[0 * 6 + i], S[1 * 6 + i], S[2 * 6 + i]};
        Vec3 om{S[3 * 6 + i], S[4 * 6 + i], S[5 * 6 + i]};
        const double n = norm(om);
        w[i] = scale(om, 1.0 / n);
        // v = −ω × p  ⇒  p = ω × v for a unit ω (the point of the axis nearest the origin)
        p[i] = cross(w[i], scale(v, 1.0 / n));
        lower[i] = lower_[i];
        upper[i] = upper_[i];
        mid[i] = 0.5 * (lower[i] + upper[i]);
    }
    RM = {home[0], home[1], home[2], home[4], home[5], home[6], home[8], home[9], home[10]};
    pM = {home[3], home[7], home[11]};
    center = v3(center_);
    for (int k = 0; k < 3; ++k) shifts[k] = v3(shifts_ + 3 * k);

    // the virtual arm (see analytic.py's history: axes 5, 6 and the tool moved onto O4)
    VirtualArmConsts& a = va;
    for (int i = 0; i < 6; ++i) {
        a.w[i] = w[i];
        a.p[i] = i >= 3 ? add(p[i], shifts[i - 3]) : p[i];
    }
    if (norm(cross(w[1], w[2])) > config::PARALLEL)
        unsupported = GeometryError{"the analytic seed needs axes 2 and 3 parallel (as on HSR, UR, FANUC CRX and most "
                            "industrial arms); this arm's axes 2 and 3 are not"};
    else if (norm(cross(w[0], w[1])) < config::PARALLEL)
        unsupported = GeometryError{"the analytic seed needs axis 1 not parallel to axes 2 and 3 (a shoulder); this arm "
                            "has axes 1, 2, 3 all parallel (a planar 3R position structure)"};
    else if (norm(cross(w[3], w[4])) < config::PARALLEL || norm(cross(w[4], w[5])) < config::PARALLEL)
        unsupported = GeometryError{"two consecutive wrist axes are parallel: not a wrist the virtual-wrist method can "
                            "decouple"};
    a.c0 = center;
    a.RM = RM;
    a.pM = add(pM, shifts[2]);
    a.delta1 = dot(a.w[1], sub(a.c0, a.p[0]));
    a.x3 = perp(sub(a.c0, a.p[2]), a.w[2]);
    a.y3 = perp(sub(a.p[2], a.p[1]), a.w[2]);
    a.nx3 = norm(a.x3);
    a.ny3 = norm(a.y3);
    a.c0_p3 = sub(a.c0, a.p[2]);
    a.p3_p2 = sub(a.p[2], a.p[1]);
    const Vec3 helper = std::fabs(w[5][0]) < 0.9 ? Vec3{1.0, 0.0, 0.0} : Vec3{0.0, 1.0, 0.0};
    const Vec3 x6 = cross(w[5], helper);
    a.x6 = scale(x6, 1.0 / norm(x6));
    // the offset in the tool frame at θ6 = 0: RMᵀ·(O5 − O4) = RMᵀ·(−shift6)
    off_tool = matTvec(RM, scale(shifts[2], -1.0));
    has_offset = off_tool[0] != 0.0 || off_tool[1] != 0.0 || off_tool[2] != 0.0;
}

namespace {
// T_{i} = T_{i-1}·exp([S_i] q_i): R_i = R_{i-1} R(w_i, q_i), t_i = t_{i-1} + R_{i-1} (I − R(w_i, q_i)) p_i
template <bool WithJ>
void chain(const ArmConstants& arm, const double* q, Mat3& R, Vec3& t, Mat6* J) {
    R = identity3();
    t = {0.0, 0.0, 0.0};
    Vec3 wz[6], pz[6];
    for (int i = 0; i < 6; ++i) {
        const Vec3& w = arm.w[i];
        const Vec3& pi = arm.p[i];
        if (WithJ) {
            wz[i] = matvec(R, w);
            pz[i] = add(matvec(R, pi), t);
        }
        const Mat3 Ri = rot(w, q[i]);
        const Vec3 d = sub(pi, matvec(Ri, pi));
        t = add(t, matvec(R, d));
        R = matmul(R, Ri);
    }
    // tip = T6·M
    t = add(t, matvec(R, arm.pM));
    R = matmul(R, arm.RM);
    if (WithJ) {
        Mat6& Jm = *J;
        for (int i = 0; i < 6; ++i) {
            const Vec3 lin = cross(wz[i], sub(t, pz[i]));
            for (int r = 0; r < 3; ++r) {
                Jm[6 * r + i] = lin[r];
                Jm[6 * (r + 3) + i] = wz[i][r];
            }
        }
    }
}
}  // namespace

void fk(const ArmConstants& arm, const double* q, Mat3& R, Vec3& p) { chain<false>(arm, q, R, p, nullptr); }

void fk_jacobian(const ArmConstants& arm, const double* q, Mat3& R, Vec3& p, Mat6& J) {
    chain<true>(arm, q, R, p, &J);
}

void pose_error(const ArmConstants& arm, const double* q, const Mat3& Rt, const Vec3& pt, double& pe,
                double& oe) {
    Mat3 R;
    Vec3 p;
    fk(arm, q, R, p);
    pe = norm(sub(pt, p));
    oe = angle_of(matTmul(R, Rt));
}

}  // namespace offsetik
