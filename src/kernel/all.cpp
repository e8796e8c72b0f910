#include "offsetik/all.hpp"

#include <algorithm>

#include "offsetik/config.hpp"
#include "offsetik/newton.hpp"
#include "offsetik/solve.hpp"

namespace offsetik {

namespace {

using Start = AllStart;

bool same(const double* a, const double* b) { return max_angle_diff(a, b) < config::DEDUP_TOL; }

double error_of(const ArmConstants& arm, const double* q, const Mat3& R, const Vec3& p) {
    double pe, oe;
    pose_error(arm, q, R, p, pe, oe);
    return pe + oe;
}

// Same configuration: equal modulo 2π, or so close on a flat, singular part of the
// solution set that their midpoint also solves the pose no worse than they do.
bool same_solution(const ArmConstants& arm, const double* a, const double* b, const Mat3& R, const Vec3& p,
                   double tol) {
    if (same(a, b)) return true;
    if (max_angle_diff(a, b) > config::NEAR_TOL) return false;
    double mid[6];
    for (int i = 0; i < 6; ++i) mid[i] = a[i] + 0.5 * angdiff(b[i], a[i]);
    const double em = error_of(arm, mid, R, p);
    if (em >= tol) return false;
    const double ends = std::max(error_of(arm, a, R, p), error_of(arm, b, R, p));
    return em <= config::MID_FACTOR * ends + config::MID_FLOOR;
}

// A converged solution just outside its limits (by at most CLIP_TOL), put onto them:
// clipped, and when the clipped q no longer solves the pose, polished by Gauss-Newton on
// the other joints with the clipped ones held on their limits.
void onto_limits(const ArmConstants& arm, const double* qw, const Mat3& R, const Vec3& p, double tol, double* out,
                 double& pe_out, double& oe_out) {
    double qc[6];
    for (int i = 0; i < 6; ++i) qc[i] = std::min(std::max(qw[i], arm.lower[i]), arm.upper[i]);
    double pc, oc;
    pose_error(arm, qc, R, p, pc, oc);
    for (int i = 0; i < 6; ++i) out[i] = qc[i];
    pe_out = pc;
    oe_out = oc;
    if (pc + oc < tol) return;
    int free[6], m = 0;
    for (int i = 0; i < 6; ++i)
        if (qw[i] >= arm.lower[i] && qw[i] <= arm.upper[i]) free[m++] = i;
    if (m == 0) return;
    double q[6];
    for (int i = 0; i < 6; ++i) q[i] = qc[i];
    for (int it = 0; it < config::PIN_ITERS; ++it) {
        Mat3 Rq;
        Vec3 pq;
        Mat6 J;
        fk_jacobian(arm, q, Rq, pq, J);
        const Vec3 dp = sub(p, pq);
        const Vec3 dr = matvec(Rq, log3(matTmul(Rq, R)));
        const Vec6 dx{dp[0], dp[1], dp[2], dr[0], dr[1], dr[2]};
        double step[6];
        if (!lstsq6(J, free, m, dx, step)) break;
        bool finite = true;
        for (int k = 0; k < m; ++k) finite = finite && std::isfinite(step[k]);
        if (!finite) break;
        for (int k = 0; k < m; ++k) q[free[k]] += step[k];
        double pe, oe;
        pose_error(arm, q, R, p, pe, oe);
        if (pe + oe < tol) {
            bool inside = true;
            for (int i = 0; i < 6; ++i)
                inside = inside && q[i] >= arm.lower[i] - config::LIMIT_TOL && q[i] <= arm.upper[i] + config::LIMIT_TOL;
            if (inside) {
                for (int i = 0; i < 6; ++i) out[i] = q[i];
                pe_out = pe;
                oe_out = oe;
            }
            return;
        }
    }
}

// Second pass for scan roots that Newton could not polish, or that converged onto the same
// configuration as another root: refine their θ6 to full precision and polish again.
void repolish(const ArmConstants& arm, const Scan& scan, const Mat3& R, const Vec3& p, const AllOptions& opt,
              const std::vector<Start>& starts, std::vector<NewtonResult>& polished, const std::vector<int>& scan_pos,
              ScanWork& sw, std::vector<int>& bad, std::vector<int>& good, std::vector<double>& buf, AllWork& aw) {
    const double tol = opt.tol;
    auto bracketed = [&](int k) { return scan_pos[k] >= 0 && sw.cand[scan_pos[k]].bracket >= 0; };
    // Newton from a quickly refined root landed on a root outside that root's bracket (two
    // roots a fold apart: both starts may land on one of them)
    auto left_bracket = [&](int k) {
        const int j = sw.cand[scan_pos[k]].bracket;
        const double a = sw.br_a[j], b = sw.br_b[j];
        const double t = a + pymod(polished[k].q[5] - a, kTwoPi);  // θ6 turned to lie past a
        return t > b + config::BRACKET_SLACK && kTwoPi - (t - a) > config::BRACKET_SLACK;
    };
    bad.clear();
    good.clear();
    auto add_bad = [&](int k) {
        if (std::find(bad.begin(), bad.end(), k) == bad.end()) bad.push_back(k);
    };
    for (int k = 0; k < static_cast<int>(scan_pos.size()); ++k) {
        const NewtonResult& r = polished[k];
        if (bracketed(k) && (r.err() >= tol || r.iterations > config::SLOW_POLISH || left_bracket(k))) {
            add_bad(k);
            continue;
        }
        if (r.err() >= tol) continue;
        for (int other : good) {
            if (max_angle_diff(polished[other].q, r.q) < config::DEDUP_TOL) {
                if (bracketed(k)) add_bad(k);
                if (bracketed(other)) add_bad(other);
            }
        }
        good.push_back(k);
    }
    if (bad.empty()) return;
    std::sort(bad.begin(), bad.end());
    const int nb = static_cast<int>(bad.size());
    // buf: [cand idx | t6 | branch | q (6 nb) | excess | old results]
    buf.resize(static_cast<size_t>(nb) * 9);
    std::vector<int>& idx = aw.idx;
    std::vector<int>& br = aw.br2;
    idx.resize(nb);
    br.resize(nb);
    for (int m = 0; m < nb; ++m) {
        idx[m] = scan_pos[bad[m]];
        br[m] = starts[bad[m]].branch;
    }
    double* t6 = buf.data();
    double* Q = t6 + nb;
    double* exc = Q + 6 * nb;
    scan.refine(sw, idx.data(), nb, t6);
    scan.joint_angles(R, p, t6, br.data(), nb, Q, exc);
    std::vector<NewtonResult>& old = aw.old;
    old.resize(nb);
    for (int m = 0; m < nb; ++m) {
        old[m] = polished[bad[m]];
        polished[bad[m]] = newton(arm, Q + 6 * m, R, p, tol, opt.max_iter);
    }
    // a root that had converged (slowly) to a configuration of its own and now lands on
    // another start's keeps its first result
    std::vector<int>& back = aw.back;
    back.clear();
    for (int m = 0; m < nb; ++m) {
        const int k = bad[m];
        if (old[m].err() >= tol) continue;
        bool lands = false, was = false;
        for (int j = 0; j < static_cast<int>(polished.size()); ++j) {
            if (j == k || polished[j].err() >= tol) continue;
            lands = lands || same(polished[k].q, polished[j].q);
            was = was || same(old[m].q, polished[j].q);
        }
        if (lands && !was) back.push_back(m);
    }
    for (int m : back) polished[bad[m]] = old[m];
}

// Branch `branch` of the θ6 search sampled on the grid: θ6 into w.t2, joints (n x 6) into
// w.Q2, reach excess into w.e2.
void sample_branch(const Scan& scan, const Mat3& R, const Vec3& p, int branch, AllWork& w) {
    const int n = config::GRID;
    const double h = kTwoPi / n;
    w.t2.resize(n);
    w.Q2.resize(6 * n);
    w.e2.resize(n);
    w.br2.resize(n);
    for (int i = 0; i < n; ++i) {
        w.t2[i] = -kPi + h * i;
        w.br2[i] = branch;
    }
    scan.joint_angles(R, p, w.t2.data(), w.br2.data(), n, w.Q2.data(), w.e2.data());
}

// Golden-section minimum of f(t, q) (q: the configuration at t, written by f) over [a, b]
// in `iters` steps; the argmin's configuration goes to q_best, its value is returned.
template <class Fn>
double golden_min(double a, double b, int iters, Fn f, double* q_best) {
    double q[6], fb;
    const double t = golden_section(a, b, iters, [&](double x) { return f(x, q); }, fb);
    f(t, q_best);
    return fb;
}

// A branch of the θ6 search flagged a family: when the pose is only near a family pose
// (θ5 = 1e-8 on a UR), its isolated solutions are where the pose error along the branch is
// least.  Sampled on the grid (joints 1-5 from the scan's closed form at each θ6), every
// marked local minimum below FAMILY_NEAR_ERR is refined by golden section on the pose error
// and added as a start.  An exact family (the error along its stretch is rounding noise,
// below FAMILY_FLAT_ERR) adds nothing: its representative stands for it.
void family_minima(const ArmConstants& arm, const Scan& scan, const Mat3& R, const Vec3& p, int branch,
                   AllWork& w, std::vector<Start>& starts) {
    const int n = config::GRID;
    const double h = kTwoPi / n;
    sample_branch(scan, R, p, branch, w);
    const std::vector<double>&t6 = w.t2, &Q = w.Q2, &exc = w.e2;
    std::vector<double>& err = w.buf;
    err.resize(n);
    double emax = 0.0;  // over the family's stretch (the samples near solving the pose)
    for (int i = 0; i < n; ++i) {
        err[i] = exc[i] > config::SCAN_EXCESS_TOL ? 1e300 : error_of(arm, &Q[6 * i], R, p);
        if (err[i] < config::FAMILY_NEAR_ERR) emax = std::max(emax, err[i]);
    }
    if (emax < config::FAMILY_FLAT_ERR) return;  // an exact family: rounding noise, no dip
    auto err_at = [&](double t, double* q) {
        double e;
        scan.joint_angles(R, p, &t, &branch, 1, q, &e);
        return e > config::SCAN_EXCESS_TOL ? 1e300 : error_of(arm, q, R, p);
    };
    for (int i = 0; i < n; ++i) {
        const double el = err[(i + n - 1) % n], e = err[i], er = err[(i + 1) % n];
        // a dip: both neighbours clearly above the rounding noise of an exact family's stretch
        const double en = std::min(el, er);
        if (!(e < config::FAMILY_NEAR_ERR && en > config::FAMILY_FLAT_ERR && e <= el && e <= er)) continue;
        double best[6];
        golden_min(t6[i] - h, t6[i] + h, config::FAMILY_NEAREST_ITERS, err_at, best);
        Start st;
        for (int c = 0; c < 6; ++c) st.q[c] = best[c];
        st.origin = Origin::Scan;
        st.branch = branch;
        st.singular = true;
        starts.push_back(st);
    }
}

// Newton on the arm from starts k0.. of w.starts (max_iter iterations each), the θ6 scan's
// second pass where it applies, then each converged result put into the limits (whole
// turns, nearest qr), onto them when just outside, and kept once: into w.found (in-limit,
// distinct) or w.outside; w.best tracks the best result, converged or not.
void polish_collect(const Model& model, const Mat3& R, const Vec3& p, const double* qr, const AllOptions& opt,
                    int max_iter, size_t k0, bool any_bracket, AllWork& w) {
    const ArmConstants& arm = model.arm();
    const Scan* scan = model.scan();
    const double tol = opt.tol;
    std::vector<Start>& starts = w.starts;
    std::vector<int>& scan_pos = w.scan_pos;
    ScanWork& sw = w.scan;
    std::vector<NewtonResult>& polished = w.polished;
    polished.resize(starts.size());
    for (size_t k = k0; k < starts.size(); ++k) {
        const Origin o = starts[k].origin;
        const bool exact = o == Origin::Closed || o == Origin::Pieper || o == Origin::General;
        polished[k] = newton(arm, starts[k].q, R, p, tol, max_iter, exact);
    }
    if (scan && any_bracket) repolish(arm, *scan, R, p, opt, starts, polished, scan_pos, sw, w.ibuf, w.ibuf2, w.buf, w);
    for (size_t k = k0; k < polished.size(); ++k) {
        NewtonResult& r = polished[k];
        // converged, but not deeply: at an ill-conditioned root two more steps reach it
        if (config::POLISH_BELOW * tol <= r.err() && r.err() < tol) {
            const NewtonResult r2 = newton(arm, r.q, R, p, config::POLISH_BELOW * tol, 2);
            if (r2.err() < r.err()) {
                const int it = r.iterations + r2.iterations;
                r = r2;
                r.iterations = it;
            }
        }
    }
    for (size_t k = k0; k < starts.size(); ++k) {
        const NewtonResult& r = polished[k];
        if (!w.best.valid || r.err() < w.best.err) {
            w.best.valid = true;
            w.best.err = r.err();
            for (int c = 0; c < 6; ++c) w.best.q[c] = r.q[c];
            w.best.iterations = r.iterations;
            w.best.pe = r.pe;
            w.best.oe = r.oe;
            w.best.branch = starts[k].branch;
            w.best.origin = starts[k].origin;
        }
        if (r.err() >= tol) continue;
        double qw[6];
        double viol = wrap_into_limits(arm, r.q, qr, qw);
        double pe = r.pe, oe = r.oe;
        if (0.0 < viol && viol <= config::CLIP_TOL) {
            double qc[6], pc, oc;
            onto_limits(arm, qw, R, p, tol, qc, pc, oc);
            if (pc + oc < tol) {
                for (int c = 0; c < 6; ++c) qw[c] = qc[c];
                viol = 0.0;
                pe = pc;
                oe = oc;
            }
        }
        if (viol > 0.0) {
            OutsideSolution o;
            o.violation = viol;
            for (int c = 0; c < 6; ++c) o.q[c] = qw[c];
            o.iterations = r.iterations;
            o.pe = pe;
            o.oe = oe;
            o.origin = starts[k].origin;
            o.branch = starts[k].branch;
            w.outside.push_back(o);
            continue;
        }
        int dup = -1;
        for (int j = 0; j < static_cast<int>(w.found.size()); ++j) {
            const double d = max_angle_diff(w.found[j].q, qw);
            if (d <= config::NEAR_TOL && (d < config::DEDUP_TOL || same_solution(arm, qw, w.found[j].q, R, p, tol))) {
                dup = j;
                break;
            }
        }
        Solution s;
        for (int c = 0; c < 6; ++c) s.q[c] = qw[c];
        s.iterations = r.iterations;
        s.pe = pe;
        s.oe = oe;
        s.origin = starts[k].origin;
        s.branch = starts[k].branch;
        s.singular = starts[k].singular;
        if (dup < 0) w.found.push_back(s);
        else if (pe + oe < w.found[dup].err() - config::REPLACE_MARGIN) w.found[dup] = s;
    }
}

// w.found sorted by Euclidean distance to qr (stable; nothing without qr).
void sort_by_reference(const double* qr, AllWork& w) {
    if (!qr) return;
    auto d2 = [&](const Solution& s) {
        double d = 0.0;
        for (int c = 0; c < 6; ++c) d += (s.q[c] - qr[c]) * (s.q[c] - qr[c]);
        return d;
    };
    std::stable_sort(w.found.begin(), w.found.end(), [&](const Solution& a, const Solution& b) { return d2(a) < d2(b); });
}

// A numeric-only arm: Newton from q_ref (max_iter), then from the model's fixed starts
// (NUMERIC_ITER at least), in rounds of NUMERIC_ROUND when opt.first_only (ik without q_ref
// stops at the first in-limit solution), and from the retry starts when nothing was found
// and opt.retry.  Not proven complete (w.incomplete).
void solve_numeric(const Model& model, const Mat3& R, const Vec3& p, const double* qr, const AllOptions& opt,
                   AllWork& w) {
    w.incomplete = true;
    const int iters = std::max(opt.max_iter, config::NUMERIC_ITER);
    const double* S = model.numeric_starts();
    auto push = [&](const double* q, int branch) {
        Start st;
        for (int c = 0; c < 6; ++c) st.q[c] = q[c];
        st.origin = Origin::Numeric;
        st.branch = branch;
        st.singular = false;
        w.starts.push_back(st);
    };
    if (qr) {
        push(qr, -1);
        polish_collect(model, R, p, qr, opt, opt.max_iter, 0, false, w);
    }
    const int n = config::NUMERIC_STARTS;
    const int round = opt.first_only ? config::NUMERIC_ROUND : n;
    for (int a = 0; a < n; a += round) {
        const size_t k0 = w.starts.size();
        for (int k = a; k < std::min(n, a + round); ++k) push(S + 6 * k, k);
        polish_collect(model, R, p, qr, opt, iters, k0, false, w);
        if (opt.first_only && !w.found.empty()) break;
    }
    if (w.found.empty() && opt.retry) {
        const size_t k0 = w.starts.size();
        for (int k = n; k < n + config::NUMERIC_RETRY_STARTS; ++k) push(S + 6 * k, k);
        polish_collect(model, R, p, qr, opt, iters, k0, false, w);
    }
    sort_by_reference(qr, w);
}

}  // namespace

void solve_all(const Model& model, const Mat3& R, const Vec3& p, const double* qr_in, const AllOptions& opt,
               const double* window, const double* known, AllWork& w) {
    double qr_buf[6];
    const double* qr = nullptr;
    if (qr_in) {
        effective_reference(model.arm(), qr_in, qr_buf);
        qr = qr_buf;
    }
    const ArmConstants& arm = model.arm();
    const Scan* scan = model.scan();
    w.incomplete = false;
    w.best = Attempt{};
    w.found.clear();
    w.outside.clear();
    std::vector<Start>& starts = w.starts;
    std::vector<int>& scan_pos = w.scan_pos;
    starts.clear();
    scan_pos.clear();
    if (model.kind() == SolverKind::Numeric) {
        solve_numeric(model, R, p, qr, opt, w);
        return;
    }
    bool extra_seeds = opt.extra_seeds;
    ScanWork& sw = w.scan;
    bool any_bracket = false;
    bool closed = false;  // the closed form of a three-parallel arm gave every solution
    if (const ThreeParallel* tp = model.three_parallel()) {
        // complete away from its singularities; there, and for a pose it cannot place (for
        // the scan's measure of how far out of reach), the θ6 search
        const int n = tp->candidates(R, p, w.tcand);
        if (n > 0) {
            closed = true;
            scan = nullptr;
            for (int k = 0; k < n; ++k) {
                Start st;
                for (int c = 0; c < 6; ++c) st.q[c] = w.tcand[k].q[c];
                st.origin = Origin::Closed;
                st.branch = k;
                st.singular = false;
                starts.push_back(st);
            }
        }
    }
    if (scan) {
        bool ok = false;
        if (window) {
            const double win[2] = {qr[5], *window + 1e-9};
            ok = scan->candidates(R, p, win, known, qr, sw);
        }
        if (!ok) scan->candidates(R, p, nullptr, nullptr, nullptr, sw);
        std::vector<int>& keep = w.keep;
        keep.clear();
        for (int i = 0; i < static_cast<int>(sw.cand.size()); ++i) {
            // a family's representative is kept whatever its θ6: its point nearest qr may lie in the window
            if (!window || sw.cand[i].family || std::fabs(angdiff(sw.cand[i].t6, qr[5])) <= *window + 1e-9)
                keep.push_back(i);
            any_bracket = any_bracket || sw.cand[i].bracket >= 0;
        }
        const int nk = static_cast<int>(keep.size());
        if (nk) {
            std::vector<double>&t6 = w.t6, &Q = w.Q, &exc = w.exc;
            std::vector<int>& br = w.br;
            t6.resize(nk);
            Q.resize(6 * nk);
            exc.resize(nk);
            br.resize(nk);
            for (int m = 0; m < nk; ++m) {
                t6[m] = sw.cand[keep[m]].t6;
                br[m] = sw.cand[keep[m]].branch;
            }
            scan->joint_angles(R, p, t6.data(), br.data(), nk, Q.data(), exc.data());
            // a quickly refined root that seems to lie where its branch does not exist may
            // be a real root next to a branch merge: refine it fully first
            std::vector<int>& redo = w.redo;
            redo.clear();
            for (int m = 0; m < nk; ++m)
                if (exc[m] > config::SCAN_EXCESS_TOL && sw.cand[keep[m]].bracket >= 0) redo.push_back(m);
            if (!redo.empty()) {
                const int nr = static_cast<int>(redo.size());
                std::vector<int>&idx = w.idx, &br2 = w.br2;
                std::vector<double>&t2 = w.t2, &Q2 = w.Q2, &e2 = w.e2;
                idx.resize(nr);
                br2.resize(nr);
                t2.resize(nr);
                Q2.resize(6 * nr);
                e2.resize(nr);
                for (int j = 0; j < nr; ++j) {
                    idx[j] = keep[redo[j]];
                    br2[j] = br[redo[j]];
                }
                scan->refine(sw, idx.data(), nr, t2.data());
                scan->joint_angles(R, p, t2.data(), br2.data(), nr, Q2.data(), e2.data());
                for (int j = 0; j < nr; ++j) {
                    for (int c = 0; c < 6; ++c) Q[6 * redo[j] + c] = Q2[6 * j + c];
                    exc[redo[j]] = e2[j];
                }
            }
            for (int m = 0; m < nk; ++m) {
                // roots of the clamped continuation just past a branch merge are kept as
                // starts: the real root is often on the other side of the merge
                if (exc[m] <= config::MERGE_EXCESS) {
                    Start s;
                    for (int c = 0; c < 6; ++c) s.q[c] = Q[6 * m + c];
                    s.origin = Origin::Scan;
                    s.branch = sw.cand[keep[m]].branch;
                    s.singular = sw.cand[keep[m]].family;
                    starts.push_back(s);
                    scan_pos.push_back(keep[m]);
                }
            }
        }
        if (window) {
            extra_seeds = false;
            if (starts.empty()) return;
        }
        if (sw.families > 0 && !window) {
            bool done[4] = {false, false, false, false};
            const size_t scan_starts = starts.size();
            for (const Candidate& c : sw.cand)
                if (c.family && !done[c.branch]) {
                    done[c.branch] = true;
                    family_minima(arm, *scan, R, p, c.branch, w, starts);
                }
            for (size_t k = scan_starts; k < starts.size(); ++k) scan_pos.push_back(-1);
        }
    }
    // the candidates of the general elimination or of Pieper's quartic (q_of(k): the k-th)
    auto add_candidates = [&](int n, Origin origin, auto q_of) {
        for (int k = 0; k < n; ++k) {
            Start st;
            const double* q = q_of(k);
            for (int c = 0; c < 6; ++c) st.q[c] = q[c];
            st.origin = origin;
            st.branch = k;
            st.singular = false;
            starts.push_back(st);
        }
    };
    if (const General* g = model.general()) {
        const int n = g->candidates(R, p, w.gcand, w.general);
        if (n < 0) w.incomplete = true;  // the elimination failed numerically on this pose
        add_candidates(n, Origin::General, [&](int k) { return w.gcand[k].q; });
    }
    if (const Pieper* pp = model.pieper())
        add_candidates(pp->candidates(R, p, w.pcand), Origin::Pieper, [&](int k) { return w.pcand[k].q; });
    const int families = scan ? sw.families : 0;
    if (scan && sw.unreachable) return;  // no θ6 places the wrist centre: nothing to polish
    const bool seeded = (model.general() || model.pieper() || closed) ? (extra_seeds || w.incomplete)
                                                                      : (!scan || extra_seeds || starts.empty());
    if (model.has_seeds() && seeded) {
        AnalyticSolution s[8];
        seeds(arm, R, p, opt.seed, qr, s);
        for (const AnalyticSolution& a : s) {
            if (a.singular && families) continue;  // a member of a family the scan represents
            Start st;
            for (int c = 0; c < 6; ++c) st.q[c] = a.q[c];
            st.origin = Origin::Virtual;
            st.branch = a.branch;
            st.singular = a.singular;
            starts.push_back(st);
        }
    }
    polish_collect(model, R, p, qr, opt, opt.max_iter, 0, any_bracket, w);
    sort_by_reference(qr, w);
}

void family_nearest(const ArmConstants& arm, const Scan& scan, const Mat3& R, const Vec3& p, const double* qr,
                    const AllOptions& opt, AllWork& w, Solution& s) {
    const int n = config::GRID;
    const double h = kTwoPi / n;
    sample_branch(scan, R, p, s.branch, w);
    const std::vector<double>&t6 = w.t2, &Q = w.Q2, &exc = w.e2;
    // squared distance to qr of the family's point at θ6 (wrapped into the limits nearest
    // qr), +inf off the family (not solving the pose to tol) or outside the limits
    constexpr double kOff = 1e300;
    auto d2_of = [&](const double* q, double e, double* qw) {
        if (e > config::SCAN_EXCESS_TOL || !(error_of(arm, q, R, p) < opt.tol)) return kOff;
        if (wrap_into_limits(arm, q, qr, qw) > 0.0) return kOff;
        double d2 = 0.0;
        for (int c = 0; c < 6; ++c) d2 += (qw[c] - qr[c]) * (qw[c] - qr[c]);
        return d2;
    };
    double qw[6];
    int ib = -1;
    double best = kOff;
    for (int i = 0; i < n; ++i) {
        const double d2 = d2_of(&Q[6 * i], exc[i], qw);
        if (d2 < best) {
            best = d2;
            ib = i;
        }
    }
    if (ib < 0) return;
    auto d2_at = [&](double t, double* q) {
        double e;
        scan.joint_angles(R, p, &t, &s.branch, 1, q, &e);
        double x[6];
        return d2_of(q, e, x);
    };
    // golden section on [θ − h, θ + h] around the nearest sample
    double golden[6];
    const double fg = golden_min(t6[ib] - h, t6[ib] + h, config::FAMILY_NEAREST_ITERS, d2_at, golden);
    // the golden-section point, else the nearest sample: taken as it is when it solves the
    // pose to tol, polished by Newton otherwise; s replaced when the result is nearer qr
    const double* tries[2] = {fg < best ? golden : &Q[6 * ib], &Q[6 * ib]};
    double dold = 0.0;
    for (int c = 0; c < 6; ++c) dold += (s.q[c] - qr[c]) * (s.q[c] - qr[c]);
    for (const double* start : tries) {
        NewtonResult r;
        for (int c = 0; c < 6; ++c) r.q[c] = start[c];
        pose_error(arm, r.q, R, p, r.pe, r.oe);
        r.iterations = 0;
        if (!(r.err() < opt.tol)) r = newton(arm, start, R, p, opt.tol, opt.max_iter);
        if (!(r.err() < opt.tol) || wrap_into_limits(arm, r.q, qr, qw) > 0.0) continue;
        double dnew = 0.0;
        for (int c = 0; c < 6; ++c) dnew += (qw[c] - qr[c]) * (qw[c] - qr[c]);
        if (dnew >= dold) continue;
        for (int c = 0; c < 6; ++c) s.q[c] = qw[c];
        s.iterations = r.iterations;
        s.pe = r.pe;
        s.oe = r.oe;
        return;
    }
}

}  // namespace offsetik
