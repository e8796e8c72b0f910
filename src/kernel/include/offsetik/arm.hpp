// An arm's constants: built once at load time from the screw axes Pinocchio gives, then
// read-only (shared by every thread).  Everything per call lives in the caller's stack.
#pragma once

#include "offsetik/linalg.hpp"

namespace offsetik {

enum class WristKind : int { Spherical = 0, Offset = 1, General = 2 };

// Raised (as offsetik.UnsupportedGeometryError on the Python side) when the arm is not of
// the structure the analytic seed handles.
struct GeometryError {
    const char* what;
};

// The virtual arm: axes 5, 6 and the tool translated so that axes 4, 5, 6 meet at c0.
struct VirtualArmConsts {
    Vec3 w[6];   // unit axis directions
    Vec3 p[6];   // points on the (shifted) axes
    Vec3 c0;     // wrist centre at q = 0
    Mat3 RM;     // home rotation
    Vec3 pM;     // home position, moved with axis 6
    double delta1;
    Vec3 x3, y3;
    double nx3, ny3;
    Vec3 c0_p3, p3_p2;
    Vec3 x6;     // a unit vector perpendicular to w6
};

struct ArmConstants {
    // screw axes at q = 0, base frame: direction w and the point of the axis nearest the origin
    Vec3 w[6];
    Vec3 p[6];
    Mat3 RM;  // home pose of the tip
    Vec3 pM;
    double lower[6], upper[6], mid[6];
    WristKind kind;
    Vec3 center;     // O4 (or the general wrist's nearest point)
    Vec3 shifts[3];  // translations of axes 4, 5, 6 for the virtual wrist
    VirtualArmConsts va;
    Vec3 off_tool;   // RMᵀ (O5 − O4): the offset in the tool frame at θ6 = 0
    bool has_offset;
    double hess_bound;  // bound on FK's second derivative (reach + 1, m + rad)
    // Set when joints 1-3 or the wrist are not of the structure the analytic seed handles:
    // FK and Jacobian still work, the solvers raise it (require_analytic).
    GeometryError unsupported{nullptr};

    void require_analytic() const {
        if (unsupported.what) throw unsupported;
    }

    // screws: 6x6 row-major with rows (v; ω) and one column per joint; home: 4x4 row-major.
    ArmConstants(const double* screws, const double* home, const double* lower_, const double* upper_,
                 int kind_, const double* center_, const double* shifts_, double hess_bound_);
};

// Forward kinematics of the tip in the base frame; with J, the geometric Jacobian in the
// base frame at the tip's origin, linear rows first ([v; ω] = J dq).
void fk(const ArmConstants& arm, const double* q, Mat3& R, Vec3& p);
void fk_jacobian(const ArmConstants& arm, const double* q, Mat3& R, Vec3& p, Mat6& J);

// Position (m) and orientation (rad) error of q against a target.
void pose_error(const ArmConstants& arm, const double* q, const Mat3& Rt, const Vec3& pt, double& pe,
                double& oe);

}  // namespace offsetik
