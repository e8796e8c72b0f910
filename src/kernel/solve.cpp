#include "offsetik/solve.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <vector>
#include <cmath>

#include "offsetik/all.hpp"
#include "offsetik/config.hpp"

namespace offsetik {

double wrap_into_limits(const ArmConstants& arm, const double* q, const double* ref, double* x) {
    const double tol = config::LIMIT_TOL;
    bool outside = false;
    for (int i = 0; i < 6; ++i) {
        const double c = ref ? ref[i] : arm.mid[i];
        x[i] = q[i] + std::nearbyint((c - q[i]) / kTwoPi) * kTwoPi;
        if (x[i] < arm.lower[i] - tol || x[i] > arm.upper[i] + tol) outside = true;
    }
    if (!outside) return 0.0;
    // an angle still outside: the in-limit representative nearest ref (as many turns as it
    // takes: ref may be far outside the limits); when no turn fits, the representative just
    // below or just above the range, whichever violates it less
    double worst = -1e300;
    for (int i = 0; i < 6; ++i) {
        const double lo = arm.lower[i] - tol, hi = arm.upper[i] + tol;
        if (x[i] >= lo && x[i] <= hi) continue;
        // the smallest representative >= lo, and the largest one below it
        const double above = x[i] + std::ceil((lo - x[i]) / kTwoPi) * kTwoPi, below = above - kTwoPi;
        if (above <= hi) {
            // x (the turn nearest ref) lies below the range: the smallest in-limit value is
            // the nearest to ref; above the range: the largest
            double top = above;
            while (top + kTwoPi <= hi) top += kTwoPi;
            x[i] = x[i] < lo ? above : top;
        } else {
            x[i] = (above - arm.upper[i] <= arm.lower[i] - below) ? above : below;
        }
    }
    for (int i = 0; i < 6; ++i) worst = std::max(worst, std::max(arm.lower[i] - x[i], x[i] - arm.upper[i]));
    return worst > tol ? worst : 0.0;
}

namespace {
bool angle_fits(const ArmConstants& arm, int i, double x) {
    const double lo = arm.lower[i], hi = arm.upper[i];
    return (lo <= x && x <= hi) || (lo <= x + kTwoPi && x + kTwoPi <= hi) || (lo <= x - kTwoPi && x - kTwoPi <= hi);
}
bool fits3(const ArmConstants& arm, const Position& p) {
    return angle_fits(arm, 0, p.t1) && angle_fits(arm, 1, p.t2) && angle_fits(arm, 2, p.t3);
}
bool seed_fits(const ArmConstants& arm, const double* q) {
    for (int i = 0; i < 6; ++i)
        if (!angle_fits(arm, i, q[i])) return false;
    return true;
}
void copy6(const double* a, double* b) {
    for (int i = 0; i < 6; ++i) b[i] = a[i];
}
void set_attempt(Attempt& a, const double* q, const NewtonResult& n, int branch) {
    a.valid = true;
    a.err = n.pe + n.oe;
    copy6(q, a.q);
    a.iterations = n.iterations;
    a.pe = n.pe;
    a.oe = n.oe;
    a.branch = branch;
}

// res: solved by Newton from q_ref / q_prev (branch −1), q wrapped into the limits as qw.
void solved_from_newton(PoseResult& res, const double* qw, const NewtonResult& n, double smin) {
    res.status = Status::Solved;
    copy6(qw, res.q);
    res.iterations = n.iterations;
    res.pe = n.pe;
    res.oe = n.oe;
    res.branch = -1;
    res.singular = smin < config::SINGULAR_SIGMA;
}

// ik without q_ref: seeds in the order "fits the limits first, then branch order", each
// polished by Newton (COLD_ITER at most); the first in-limit convergence wins.
void cold(const ArmConstants& arm, const Mat3& Rt, const Vec3& pt, const SolveOptions& opt, PoseResult& res) {
    const VirtualArmConsts& va = arm.va;
    const Vec3 target = arm.has_offset ? paper_target(arm, Rt, pt) : pt;
    Mat3 RG;
    Vec3 ct;
    wrist_centre(va, Rt, target, RG, ct);
    Position pos[4];
    position(va, ct, 0.0, pos);
    int rank[4] = {0, 1, 2, 3};
    std::stable_sort(rank, rank + 4, [&](int a, int b) { return fits3(arm, pos[a]) && !fits3(arm, pos[b]); });
    AnalyticSolution later[8];
    int nlater = 0, tried = 0;
    const int tries = arm.kind == WristKind::Offset ? config::COLD_TRIES : 8;
    const bool refine = arm.has_offset && opt.seed == SeedKind::Exact && arm.kind == WristKind::Offset;
    const int iters = std::min(opt.max_iter, config::COLD_ITER);
    auto attempt = [&](AnalyticSolution s) -> bool {
        if (refine) s = refine_seed(arm, Rt, pt, s, nullptr);
        const NewtonResult n = newton(arm, s.q, Rt, pt, opt.tol, iters);
        if (n.err() < opt.tol) {
            double qw[6];
            if (wrap_into_limits(arm, n.q, nullptr, qw) == 0.0) {
                res.status = Status::Solved;
                copy6(qw, res.q);
                res.iterations = n.iterations;
                res.pe = n.pe;
                res.oe = n.oe;
                res.branch = s.branch;
                res.reason = (n.iterations == 0 && arm.kind == WristKind::Spherical) ? ReasonCode::Analytic
                                                                                     : ReasonCode::Converged;
                res.singular = s.singular;
                return true;
            }
        }
        if (!res.best.valid || n.err() < res.best.err) set_attempt(res.best, n.q, n, s.branch);
        if (n.err() < config::NEAR_SOLUTION && (!res.near.valid || n.err() < res.near.err)) {
            double qn[6];
            if (wrap_into_limits(arm, n.q, nullptr, qn) == 0.0) set_attempt(res.near, qn, n, s.branch);
        }
        return false;
    };
    static const int both[2] = {0, 1};
    for (int k : rank) {
        AnalyticSolution sols[2];
        wrist(va, RG, pos[k], 0.0, 2 * k, both, 2, sols);
        for (const AnalyticSolution& s : sols) {
            if (seed_fits(arm, s.q)) {
                if (tried++ >= tries) return;
                if (attempt(s)) return;
            } else {
                later[nlater++] = s;
            }
        }
    }
    std::stable_sort(later, later + nlater, [](const AnalyticSolution& a, const AnalyticSolution& b) {
        return a.branch < b.branch;
    });
    for (int k = 0; k < nlater; ++k) {
        if (tried++ >= tries) return;
        if (attempt(later[k])) return;
    }
}

// ik with q_ref: Newton from q_ref, accepted when certainly the nearest solution.
void warm(const ArmConstants& arm, const Mat3& Rt, const Vec3& pt, const double* qr, const SolveOptions& opt,
          PoseResult& res) {
    const NewtonResult n = newton(arm, qr, Rt, pt, opt.tol, opt.max_iter);
    set_attempt(res.best, n.q, n, -1);
    if (n.err() < opt.tol) {
        double qw[6];
        const double viol = wrap_into_limits(arm, n.q, qr, qw);
        double d2 = 0.0;
        for (int i = 0; i < 6; ++i) d2 += (qw[i] - qr[i]) * (qw[i] - qr[i]);
        const double dist = std::sqrt(d2);
        res.warm_converged = true;
        copy6(qw, res.warm_q);
        res.warm_dist = dist;
        res.warm_viol = viol;
        if (viol == 0.0) {
            // Two distinct solutions q, q' satisfy 0 = J Δ + ½ H[Δ, Δ], so ‖Δ‖ ≥ 2 σ_min / ‖H‖:
            // no other solution lies within σ_min / hess_bound of q, and q is the nearest
            // to q_ref when dist ≤ half that (and within WARM_RADIUS).
            // (σ_min from cheap bounds where they decide: JacobianSigma)
            JacobianSigma sm(arm, n.q);
            bool isolated = false;
            if (dist <= config::WARM_RADIUS && opt.nearest) {
                if (sm.bounded() && dist <= 0.5 * sm.lo() / arm.hess_bound) isolated = true;
                else if (sm.bounded() && dist > 0.5 * sm.hi() / arm.hess_bound) isolated = false;
                else isolated = dist <= 0.5 * sm.exact() / arm.hess_bound;
            }
            res.warm_smin = sm.for_flag();
            if (isolated || (!opt.nearest && dist <= config::WARM_RADIUS)) {
                solved_from_newton(res, qw, n, res.warm_smin);
                return;
            }
        }
    }
    if (n.err() < config::NEAR_SOLUTION) {
        double qn[6];
        if (wrap_into_limits(arm, n.q, qr, qn) == 0.0) set_attempt(res.near, n.q, n, -1);
    }
}
}  // namespace

void effective_reference(const ArmConstants& arm, const double* q_ref, double* out) {
    for (int i = 0; i < 6; ++i)
        out[i] = std::min(std::max(q_ref[i], arm.lower[i] - kTwoPi), arm.upper[i] + kTwoPi);
}

void solve_pose(const Model& m, const Mat3& Rt, const Vec3& pt, const double* q_ref_in, const SolveOptions& opt,
                PoseResult& res) {
    res = PoseResult{};
    res.complete = m.complete();
    double qr[6];
    const double* q_ref = nullptr;
    if (q_ref_in) {
        effective_reference(m.arm(), q_ref_in, qr);
        q_ref = qr;
    }
    if (q_ref) warm(m.arm(), Rt, pt, q_ref, opt, res);
    else if (m.has_seeds()) cold(m.arm(), Rt, pt, opt, res);
}


namespace {
void take(const Solution& s, PoseResult& res) {
    res.status = Status::Solved;
    copy6(s.q, res.q);
    res.iterations = s.iterations;
    res.pe = s.pe;
    res.oe = s.oe;
    res.branch = s.branch;
    res.origin = s.origin;
    res.reason = ReasonCode::Converged;
    res.singular = s.singular;
}

double dist2(const double* a, const double* b) {
    double d = 0.0;
    for (int i = 0; i < 6; ++i) d += (a[i] - b[i]) * (a[i] - b[i]);
    return d;
}

// The solution of w.found nearest q_ref, a family's representative standing for its point
// nearest q_ref (family_nearest); -1 when none.
int nearest_found(const Model& m, const Mat3& Rt, const Vec3& pt, const double* q_ref, const AllOptions& ao,
                  AllWork& w) {
    const ArmConstants& arm = m.arm();
    const Scan* scan = m.scan();
    int best = -1;
    for (int j = 0; j < static_cast<int>(w.found.size()); ++j) {
        Solution& s = w.found[j];
        if (scan && s.singular && s.origin == Origin::Scan) family_nearest(arm, *scan, Rt, pt, q_ref, ao, w, s);
        if (best < 0 || dist2(s.q, q_ref) < dist2(w.found[best].q, q_ref)) best = j;
    }
    return best;
}
}  // namespace

bool follow(const ArmConstants& arm, const Mat3& Rt, const Vec3& pt, const double* q_prev_in, double max_step,
            double tol, int max_iter, PoseResult& res, bool flag_singular) {
    res = PoseResult{};
    double q_prev[6];
    effective_reference(arm, q_prev_in, q_prev);
    const NewtonResult n = newton(arm, q_prev, Rt, pt, tol, max_iter);
    if (!(n.err() < tol)) return false;
    double qw[6];
    if (wrap_into_limits(arm, n.q, q_prev, qw) > 0.0) return false;
    for (int i = 0; i < 6; ++i)
        if (std::fabs(qw[i] - q_prev[i]) > max_step) return false;
    solved_from_newton(res, qw, n, flag_singular ? JacobianSigma(arm, n.q).for_flag() : config::SINGULAR_SIGMA);
    return true;
}

bool pose_is_clean(const double* T) {
    if (T[12] != 0.0 || T[13] != 0.0 || T[14] != 0.0 || T[15] != 1.0) return false;
    for (int i = 0; i < 12; ++i)
        if (!std::isfinite(T[i])) return false;
    for (int i = 3; i < 12; i += 4)
        if (std::fabs(T[i]) > config::MAX_TRANSLATION) return false;
    for (int i = 0; i < 3; ++i)
        for (int j = i; j < 3; ++j) {
            const double d = T[i] * T[j] + T[4 + i] * T[4 + j] + T[8 + i] * T[8 + j] - (i == j ? 1.0 : 0.0);
            if (std::fabs(d) > config::ORTHO_TOL) return false;
        }
    const double det = T[0] * (T[5] * T[10] - T[6] * T[9]) - T[1] * (T[4] * T[10] - T[6] * T[8]) +
                       T[2] * (T[4] * T[9] - T[5] * T[8]);
    return det >= 0.0;
}

namespace {
double max_abs_diff(const double* a, const double* b) {
    double m = 0.0;
    for (int i = 0; i < 6; ++i) m = std::max(m, std::fabs(a[i] - b[i]));
    return m;
}
}  // namespace

int follow_path(const ArmConstants& arm, const double* T, int k0, int k_end, const double* q_good,
                const double* q_last, double max_step, double tol, int max_iter, double* q_out, int* it_out,
                double* pe_out, double* oe_out, double* step_out, double* time_out) {
    using clock = std::chrono::steady_clock;
    double good[6], last[6], pred[6];
    copy6(q_good, good);
    bool have_last = q_last != nullptr;
    if (have_last) copy6(q_last, last);
    for (int k = k0; k < k_end; ++k) {
        const auto t0 = clock::now();
        const double* Tk = T + 16 * static_cast<size_t>(k);
        if (!pose_is_clean(Tk)) return k;  // for the caller's full check
        const Mat3 R{Tk[0], Tk[1], Tk[2], Tk[4], Tk[5], Tk[6], Tk[8], Tk[9], Tk[10]};
        const Vec3 p{Tk[3], Tk[7], Tk[11]};
        double widen = 0.0;
        if (have_last) {
            for (int i = 0; i < 6; ++i) pred[i] = good[i] + (good[i] - last[i]);
            widen = max_abs_diff(pred, good);
        } else {
            copy6(good, pred);
        }
        PoseResult r;
        if (!follow(arm, R, p, pred, max_step + widen, tol, max_iter, r, false)) return k;
        const double step = max_abs_diff(r.q, good);
        if (step > max_step) return k;
        const int j = k - k0;
        copy6(r.q, q_out + 6 * static_cast<size_t>(j));
        it_out[j] = r.iterations;
        pe_out[j] = r.pe;
        oe_out[j] = r.oe;
        step_out[j] = step;
        copy6(good, last);
        have_last = true;
        copy6(r.q, good);
        time_out[j] = std::chrono::duration<double>(clock::now() - t0).count();
    }
    return k_end;
}

namespace {
// The in-limit copy of q (wrapped nearest the middle; clipped when no turn fits) and its
// pose error.
void reportable(const ArmConstants& arm, const double* q, const Mat3& Rt, const Vec3& pt, Failure& f) {
    if (wrap_into_limits(arm, q, nullptr, f.q) > 0.0)
        for (int i = 0; i < 6; ++i) f.q[i] = std::min(std::max(f.q[i], arm.lower[i]), arm.upper[i]);
    pose_error(arm, f.q, Rt, pt, f.pe, f.oe);
}

// The failure diagnosis of a pose with no in-limit solution (diagnose.hpp), from what the
// first stage and the complete search left in res and w.
void diagnose(const Model& m, const Mat3& Rt, const Vec3& pt, const SolveOptions& opt, AllWork& w, PoseResult& res) {
    const ArmConstants& arm = m.arm();
    Failure& f = res.failure;
    f = Failure{};
    // (a numeric-only arm reports solutions outside the limits before a nearly converged start)
    const Attempt* near = res.near.valid ? &res.near : nullptr;
    if (!near && m.kind() == SolverKind::Numeric && w.outside.empty() && res.best.valid &&
        res.best.err < config::NEAR_SOLUTION)
        near = &res.best;
    auto report = [&f](FailKind kind, const double* q, int iterations, double pe, double oe, int code) {
        f.kind = kind;
        copy6(q, f.q);
        f.iterations = iterations;
        f.pe = pe;
        f.oe = oe;
        f.code = code;
    };
    if (near) {  // converging, but not to tol (best effort or not: the plain answer is as near)
        report(FailKind::MaxIter, near->q, near->iterations, near->pe, near->oe, branch_code(near->origin, near->branch));
        return;
    }
    if (!w.outside.empty()) {  // solutions, every one outside the limits: the least violating
        const OutsideSolution* o = &w.outside[0];
        for (const OutsideSolution& x : w.outside)
            if (x.violation < o->violation) o = &x;
        report(FailKind::OutsideLimits, o->q, o->iterations, o->pe, o->oe, branch_code(o->origin, o->branch));
        for (int i = 0; i < 6; ++i) {
            const double v = std::max(arm.lower[i] - o->q[i], o->q[i] - arm.upper[i]);
            if (f.joint < 0 || v > f.violation) {
                f.joint = i;
                f.violation = v;
            }
        }
        f.violation = std::max(f.violation, 0.0);
        return;
    }
    // how far joints 1-3 fall short of placing the wrist centre
    double seedq[8 * 6];
    int nseeds = 0;
    if (m.scan()) {
        f.excess = std::max(w.scan.min_excess, 0.0);
    } else if (m.has_seeds()) {
        AnalyticSolution s[8];
        seeds(arm, Rt, pt, opt.seed, nullptr, s);
        f.excess = 1e300;
        for (const AnalyticSolution& a : s) {
            f.excess = std::min(f.excess, a.excess);
            copy6(a.q, seedq + 6 * nseeds++);
        }
    } else if (m.kind() != SolverKind::Numeric) {
        f.excess = std::numeric_limits<double>::infinity();  // the complete search found nothing
    }
    if (opt.best_effort) {
        // LM from the plain answer (so best effort is never farther), the seeds, the general
        // elimination's roots (their real parts lie near the closest configurations), the
        // multi-start's first starts
        std::vector<double>& S = w.buf;
        S.clear();
        double first[6];
        if (res.best.valid) wrap_into_limits(arm, res.best.q, nullptr, first);
        else copy6(arm.mid, first);
        S.insert(S.end(), first, first + 6);
        if (m.scan() && m.has_seeds()) {
            AnalyticSolution s[8];
            seeds(arm, Rt, pt, opt.seed, nullptr, s);
            for (const AnalyticSolution& a : s) S.insert(S.end(), a.q, a.q + 6);
        }
        S.insert(S.end(), seedq, seedq + 6 * nseeds);
        if (const General* g = m.general()) {
            const int n = g->candidates(Rt, pt, w.gcand, w.general);
            for (int k = 0; k < n; ++k) S.insert(S.end(), w.gcand[k].q, w.gcand[k].q + 6);
        }
        if (m.kind() == SolverKind::Numeric) S.insert(S.end(), m.numeric_starts(), m.numeric_starts() + 6 * 8);
        f.kind = FailKind::BestEffort;
        f.iterations = least_squares(arm, S.data(), static_cast<int>(S.size() / 6), Rt, pt, f.q, f.pe, f.oe);
        f.code = -1;
        return;
    }
    if (res.best.valid) {
        reportable(arm, res.best.q, Rt, pt, f);
        f.iterations = res.best.iterations;
        f.code = branch_code(res.best.origin, res.best.branch);
    } else {  // nothing was even tried: no start exists
        reportable(arm, arm.mid, Rt, pt, f);
        f.code = -2;
    }
    f.kind = f.excess > 0.0 ? FailKind::OutOfReach : FailKind::NoSolution;
}
}  // namespace

void solve_pose_complete(const Model& m, const Mat3& Rt, const Vec3& pt, const double* q_ref_in,
                         const SolveOptions& opt, AllWork& w, PoseResult& res) {
    const Scan* scan = m.scan();
    double qr[6];
    const double* q_ref = nullptr;
    if (q_ref_in) {
        effective_reference(m.arm(), q_ref_in, qr);
        q_ref = qr;
    }
    solve_pose(m, Rt, pt, q_ref, opt, res);
    if (res.status == Status::Solved) return;
    AllOptions ao;
    ao.tol = opt.tol;
    ao.max_iter = opt.max_iter;
    ao.seed = opt.seed;
    ao.extra_seeds = false;
    if (q_ref && res.warm_converged && res.warm_viol == 0.0 && res.warm_dist <= config::WARM_RADIUS && scan) {
        // a nearer solution has |θ6 − q_ref6| < dist: polish only those roots
        const double dist = res.warm_dist;
        solve_all(m, Rt, pt, q_ref, ao, &dist, res.warm_q, w);
        res.complete = !w.incomplete;
        const int j = nearest_found(m, Rt, pt, q_ref, ao, w);
        // (on a singular flat the scan's root may differ from Newton's landing point by
        // ~1e-6 without being a different configuration)
        if (j < 0 || std::sqrt(dist2(w.found[j].q, q_ref)) > dist - config::DEDUP_TOL) {
            res.status = Status::Solved;
            copy6(res.warm_q, res.q);
            res.iterations = res.best.iterations;
            res.pe = res.best.pe;
            res.oe = res.best.oe;
            res.branch = -1;
            res.origin = Origin::Virtual;
            res.reason = ReasonCode::Converged;
            res.singular = res.warm_smin < config::SINGULAR_SIGMA;
            return;
        }
        take(w.found[j], res);
        return;
    }
    ao.first_only = !q_ref;
    ao.retry = true;
    solve_all(m, Rt, pt, q_ref, ao, nullptr, nullptr, w);
    res.complete = !w.incomplete;
    if (w.best.valid && (!res.best.valid || w.best.err < res.best.err)) res.best = w.best;
    const int j = q_ref ? nearest_found(m, Rt, pt, q_ref, ao, w) : (w.found.empty() ? -1 : 0);
    if (j >= 0) {
        take(w.found[j], res);
        return;
    }
    res.status = Status::Failed;
    diagnose(m, Rt, pt, opt, w, res);
}

}  // namespace offsetik
