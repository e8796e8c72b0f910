// One pose, first stage of offsetik's ik: the analytic seeds polished by Newton (no
// q_ref), or Newton from q_ref with the nearest-solution certificate.  When this stage
// cannot conclude (no seed converged within limits, or the warm result is not certified),
// status says so and the caller runs the complete θ6 search.  The batch loop and the
// single-pose call both run exactly this function.
#pragma once

#include "offsetik/arm.hpp"
#include "offsetik/diagnose.hpp"
#include "offsetik/model.hpp"
#include "offsetik/newton.hpp"
#include "offsetik/seed.hpp"

namespace offsetik {

// NotClean: the pose is not a clean rigid transform (the binding's fast path hands it to the
// Python layer's full check, which names the fault or repairs it).
enum class Status : int { Solved = 0, NeedSearch = 1, Failed = 2, NotClean = 3 };
enum class ReasonCode : int { Converged = 0, Analytic = 1 };

struct PoseResult {
    Status status = Status::NeedSearch;
    double q[6] = {0, 0, 0, 0, 0, 0};
    int iterations = 0;
    double pe = 0.0, oe = 0.0;
    int branch = -1;  // within its origin (virtual 0-7, scan 0-3, general 0-23); -1: q_ref
    Origin origin = Origin::Virtual;
    bool complete = true;  // false when the complete method could not run on this pose
    Failure failure;       // status Failed: why, and the configuration to report (diagnose.hpp)
    ReasonCode reason = ReasonCode::Converged;
    bool singular = false;
    Attempt best, near;
    // warm start (q_ref given): Newton's raw result and its measures
    bool warm_converged = false;
    double warm_q[6] = {0, 0, 0, 0, 0, 0};  // wrapped towards q_ref
    double warm_dist = 0.0;                  // rad, Euclidean from q_ref
    double warm_viol = 0.0;                  // rad, left outside the limits
    double warm_smin = 0.0;                  // σ_min of J at the result
};

struct SolveOptions {
    double tol = 1e-10;
    int max_iter = 30;
    SeedKind seed = SeedKind::Exact;
    bool nearest = true;
    bool best_effort = false;  // a failure reports the least-squares nearest configuration
};

// Shift angles by turns into the limits (near ref, or the middle of the range); returns the
// largest violation left (0 when within limits up to LIMIT_TOL).
double wrap_into_limits(const ArmConstants& arm, const double* q, const double* ref, double* out);

// Without q_ref on an arm without analytic seeds, status NeedSearch at once.
// A reference configuration as the solvers use it: each angle clamped into [lower − 2π,
// upper + 2π].  The in-limit solution nearest the reference is the same (the distance to a
// reference farther out only grows with it), and no angle of a huge magnitude reaches Newton
// or the whole-turn shifts, where its rounding (1e-8 rad at 1e8 rad) would make a reported
// pose error that is not the error of the angles returned.
void effective_reference(const ArmConstants& arm, const double* q_ref, double* out);

void solve_pose(const Model& m, const Mat3& Rt, const Vec3& pt, const double* q_ref, const SolveOptions& opt,
                PoseResult& res);

// Continuation along a path: Newton from q_prev; true (res filled, branch −1) when it
// converges within the limits and no joint moved more than max_step (rad).  Without
// flag_singular res.singular is left false (σ_min is not computed).
bool follow(const ArmConstants& arm, const Mat3& Rt, const Vec3& pt, const double* q_prev, double max_step,
            double tol, int max_iter, PoseResult& res, bool flag_singular = true);

// The common case of a target pose (row-major 4×4): finite, translation within
// MAX_TRANSLATION, last row exactly (0, 0, 0, 1), rotation orthonormal within ORTHO_TOL and
// right-handed.  Anything else is left to the Python layer's full check (which names the
// fault, or repairs and warns).
bool pose_is_clean(const double* T);

// Points [k0, k_end) of a path followed by continuation, as trajectory.track does for each
// point while the path stays on one branch: point k is solved by follow() from the
// joint-velocity prediction q_good + (q_good − q_last) (from q_good alone when q_last is null,
// i.e. at the first point after a start or a failure), with max_step widened by the
// prediction's own step, and accepted when no joint moved more than max_step from q_good.
// T: row-major 4×4 poses; the run also stops at a pose that is not pose_is_clean.  Writes, for
// each accepted point j = k − k0: q_out[6 j ..], it_out, pe_out, oe_out, step_out (largest
// joint change from the point before, rad) and time_out (s).  Returns the index of the
// first point not accepted (k_end when every one is).
int follow_path(const ArmConstants& arm, const double* T, int k0, int k_end, const double* q_good,
                const double* q_last, double max_step, double tol, int max_iter, double* q_out, int* it_out,
                double* pe_out, double* oe_out, double* step_out, double* time_out);

struct AllWork;
// The whole of ik for one pose: the first stage, then (where it cannot conclude) the
// complete search of solve_all, windowed around q_ref where Newton's answer bounds it.
// Status Failed: no in-limit solution; res.failure says why and what to report.
void solve_pose_complete(const Model& m, const Mat3& Rt, const Vec3& pt, const double* q_ref,
                         const SolveOptions& opt, AllWork& w, PoseResult& res);

}  // namespace offsetik
