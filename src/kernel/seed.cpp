#include "offsetik/seed.hpp"

#include "offsetik/config.hpp"

namespace offsetik {

double rotate_onto(const Vec3& w, const Vec3& u, const Vec3& v, double& size) {
    const double wx = w[0], wy = w[1], wz = w[2];
    const double ux = u[0], uy = u[1], uz = u[2];
    const double vx = v[0], vy = v[1], vz = v[2];
    const double s = wx * (uy * vz - uz * vy) + wy * (uz * vx - ux * vz) + wz * (ux * vy - uy * vx);
    const double c = ux * vx + uy * vy + uz * vz - (wx * ux + wy * uy + wz * uz) * (wx * vx + wy * vy + wz * vz);
    size = std::hypot(s, c);
    if (size < config::SUB_EPS) return 0.0;
    return std::atan2(s, c);
}

void angles_for_dot(const Vec3& w, const Vec3& u, const Vec3& v, double delta, double& ta, double& tb,
                    double& excess) {
    const double wx = w[0], wy = w[1], wz = w[2];
    const double ux = u[0], uy = u[1], uz = u[2];
    const double vx = v[0], vy = v[1], vz = v[2];
    const double wu = wx * ux + wy * uy + wz * uz;
    const double wv = wx * vx + wy * vy + wz * vz;
    const double a = wu * wv;
    const double A = ux * vx + uy * vy + uz * vz - a;
    const double B = (wy * uz - wz * uy) * vx + (wz * ux - wx * uz) * vy + (wx * uy - wy * ux) * vz;
    const double r = std::hypot(A, B);
    const double phi = std::atan2(B, A);
    const double rhs = delta - a;
    if (r < config::SUB_EPS) {
        ta = tb = phi;
        excess = std::fabs(rhs);
        return;
    }
    double x = rhs / r;
    excess = 0.0;
    if (x > 1.0) {
        excess = rhs - r;
        x = 1.0;
    } else if (x < -1.0) {
        excess = -r - rhs;
        x = -1.0;
    }
    const double g = std::acos(x);
    ta = phi + g;
    tb = phi - g;
}

void wrist_centre(const VirtualArmConsts& va, const Mat3& Rt, const Vec3& pt, Mat3& RG, Vec3& ct) {
    RG = matmul(Rt, transpose(va.RM));
    const Vec3 pM = matvec(RG, va.pM);
    const Vec3 c = matvec(RG, va.c0);
    ct = {c[0] + pt[0] - pM[0], c[1] + pt[1] - pM[1], c[2] + pt[2] - pM[2]};
}

namespace {
void shoulder(const VirtualArmConsts& va, const Vec3& ct, double hint1, Vec3& v, double& t1a, double& t1b,
              double& e1) {
    v = sub(ct, va.p[0]);
    angles_for_dot(va.w[0], va.w[1], v, va.delta1, t1a, t1b, e1);
    const Vec3 vp = perp(v, va.w[0]);
    if (dot(vp, vp) < 1e-24) t1a = t1b = hint1;  // wrist centre on axis 1: θ1 is free
}

void elbow(const VirtualArmConsts& va, const Vec3& v, double t1, Vec3& q, double& t3a, double& t3b, double& e3) {
    const Vec3 r = rotv(va.w[0], std::cos(t1), -std::sin(t1), v);
    const Vec3& p1 = va.p[0];
    const Vec3& p2 = va.p[1];
    q = {r[0] + p1[0] - p2[0], r[1] + p1[1] - p2[1], r[2] + p1[2] - p2[2]};
    const Vec3 qp = perp(q, va.w[1]);
    const double D = std::sqrt(dot(qp, qp));
    e3 = std::max(0.0, std::max(D - (va.nx3 + va.ny3), std::fabs(va.nx3 - va.ny3) - D));
    double unused;
    angles_for_dot(va.w[2], va.x3, va.y3, 0.5 * (D * D - va.nx3 * va.nx3 - va.ny3 * va.ny3), t3a, t3b, unused);
}

double theta2(const VirtualArmConsts& va, const Vec3& q, double t3) {
    Vec3 a = rotv(va.w[2], std::cos(t3), std::sin(t3), va.c0_p3);
    a = {a[0] + va.p3_p2[0], a[1] + va.p3_p2[1], a[2] + va.p3_p2[2]};
    double size;
    return rotate_onto(va.w[1], a, q, size);
}
}  // namespace

void position(const VirtualArmConsts& va, const Vec3& ct, double hint1, Position out[4]) {
    Vec3 v;
    double t1s[2], e1;
    shoulder(va, ct, hint1, v, t1s[0], t1s[1], e1);
    int k = 0;
    for (double t1 : t1s) {
        Vec3 q;
        double t3s[2], e3;
        elbow(va, v, t1, q, t3s[0], t3s[1], e3);
        for (double t3 : t3s) out[k++] = {t1, theta2(va, q, t3), t3, e1 + e3};
    }
}

Position position_branch(const VirtualArmConsts& va, const Vec3& ct, int i1, int i3, double hint1) {
    Vec3 v;
    double t1a, t1b, e1;
    shoulder(va, ct, hint1, v, t1a, t1b, e1);
    const double t1 = i1 ? t1b : t1a;
    Vec3 q;
    double t3a, t3b, e3;
    elbow(va, v, t1, q, t3a, t3b, e3);
    const double t3 = i3 ? t3b : t3a;
    return {t1, theta2(va, q, t3), t3, e1 + e3};
}

int wrist(const VirtualArmConsts& va, const Mat3& RG, const Position& pos, double h4, int base_branch,
          const int* flips, int nflips, AnalyticSolution* out) {
    const Vec3 &w1 = va.w[0], &w2 = va.w[1], &w3 = va.w[2], &w4 = va.w[3], &w5 = va.w[4], &w6 = va.w[5];
    const double c1 = std::cos(pos.t1), s1 = -std::sin(pos.t1);
    const double c2 = std::cos(pos.t2), s2 = -std::sin(pos.t2);
    const double c3 = std::cos(pos.t3), s3 = -std::sin(pos.t3);
    Vec3 g6 = matvec(RG, w6);
    g6 = rotv(w1, c1, s1, g6);
    g6 = rotv(w2, c2, s2, g6);
    g6 = rotv(w3, c3, s3, g6);
    Vec3 z = matvec(RG, va.x6);
    z = rotv(w1, c1, s1, z);
    z = rotv(w2, c2, s2, z);
    z = rotv(w3, c3, s3, z);
    double t5a, t5b, unused;
    angles_for_dot(w5, w6, w4, dot(w4, g6), t5a, t5b, unused);
    for (int k = 0; k < nflips; ++k) {
        const int j = flips[k];
        const double t5 = j ? t5b : t5a;
        const double c5 = std::cos(t5), s5 = std::sin(t5);
        double size;
        double t4 = rotate_onto(w4, rotv(w5, c5, s5, w6), g6, size);
        const bool singular = size < config::WRIST_SINGULAR;
        if (singular) t4 = h4;
        Vec3 y = rotv(w4, std::cos(t4), -std::sin(t4), z);
        y = rotv(w5, c5, -s5, y);
        const double t6 = rotate_onto(w6, va.x6, y, size);
        AnalyticSolution& s = out[k];
        s.q[0] = wrap(pos.t1);
        s.q[1] = wrap(pos.t2);
        s.q[2] = wrap(pos.t3);
        s.q[3] = wrap(t4);
        s.q[4] = wrap(t5);
        s.q[5] = wrap(t6);
        s.branch = base_branch + j;
        s.excess = pos.excess;
        s.singular = singular;
    }
    return nflips;
}

void solve_virtual(const VirtualArmConsts& va, const Mat3& Rt, const Vec3& pt, const double* hint,
                   AnalyticSolution out[8]) {
    const double h1 = hint ? hint[0] : 0.0, h4 = hint ? hint[3] : 0.0;
    Mat3 RG;
    Vec3 ct;
    wrist_centre(va, Rt, pt, RG, ct);
    Position pos[4];
    position(va, ct, h1, pos);
    static const int both[2] = {0, 1};
    for (int k = 0; k < 4; ++k) wrist(va, RG, pos[k], h4, 2 * k, both, 2, out + 2 * k);
}

AnalyticSolution solve_virtual_branch(const VirtualArmConsts& va, const Mat3& Rt, const Vec3& pt, int branch,
                                      const double* hint) {
    const double h1 = hint ? hint[0] : 0.0, h4 = hint ? hint[3] : 0.0;
    Mat3 RG;
    Vec3 ct;
    wrist_centre(va, Rt, pt, RG, ct);
    const Position pos = position_branch(va, ct, branch >> 2, (branch >> 1) & 1, h1);
    const int flip = branch & 1;
    AnalyticSolution s;
    wrist(va, RG, pos, h4, branch & 6, &flip, 1, &s);
    return s;
}

Vec3 paper_target(const ArmConstants& arm, const Mat3& Rt, const Vec3& pt) {
    const Vec3 sh = matvec(Rt, arm.off_tool);
    return {pt[0] - sh[0], pt[1] - sh[1], pt[2] - sh[2]};
}

AnalyticSolution refine_seed(const ArmConstants& arm, const Mat3& Rt, const Vec3& pt, AnalyticSolution s,
                             const double* hint) {
    const VirtualArmConsts& va = arm.va;
    for (int k = 0; k < config::EXACT_REFINE; ++k) {
        // RMᵀ·R6(θ6)ᵀ·RM rotates the tool-frame offset at θ6 = 0 to its value at θ6
        const Mat3 T = matTmul(va.RM, matmul(transpose(rot(va.w[5], s.q[5])), va.RM));
        const Vec3 o = matvec(T, arm.off_tool);
        const Vec3 sh = matvec(Rt, o);
        const Vec3 target{pt[0] - sh[0], pt[1] - sh[1], pt[2] - sh[2]};
        double qs[6];
        for (int i = 0; i < 6; ++i) qs[i] = s.q[i];
        s = solve_virtual_branch(va, Rt, target, s.branch, hint ? hint : qs);
    }
    return s;
}

void seeds(const ArmConstants& arm, const Mat3& Rt, const Vec3& pt, SeedKind kind, const double* hint,
           AnalyticSolution out[8]) {
    if (!arm.has_offset) {
        solve_virtual(arm.va, Rt, pt, hint, out);
        return;
    }
    solve_virtual(arm.va, Rt, paper_target(arm, Rt, pt), hint, out);
    if (kind == SeedKind::Paper || arm.kind != WristKind::Offset) return;
    for (int b = 0; b < 8; ++b) out[b] = refine_seed(arm, Rt, pt, out[b], hint);
}

}  // namespace offsetik
