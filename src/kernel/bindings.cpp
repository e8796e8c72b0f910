// The one binding file: offsetik._core, the kernel seen from Python.  Arrays in, arrays out;
// loops over poses run with the GIL released; C++ errors leave as offsetik's named errors.
//
// Over 800 lines for one reason: the brief asks for one binding file, so every bound type
// and call of the kernel (about sixty, each a short shim) is here, grouped by subject.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <array>
#include <optional>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <vector>
#include <exception>
#include <memory>
#include <new>
#include <string>

#include "offsetik/all.hpp"
#include "offsetik/arm.hpp"
#include "offsetik/config.hpp"
#include "offsetik/general.hpp"
#include "offsetik/model.hpp"
#include "offsetik/newton.hpp"
#include "offsetik/scan.hpp"
#include "offsetik/seed.hpp"
#include "offsetik/solve.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace offsetik;

namespace {

using In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
template <class T>
using Out = nb::ndarray<nb::numpy, T>;

template <class T>
Out<T> empty(std::initializer_list<size_t> shape) {
    size_t n = 1;
    for (size_t s : shape) n *= s;
    T* data = new T[n == 0 ? 1 : n]();
    nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<T*>(p); });
    return Out<T>(data, shape, owner);
}

void check_shape(const In& a, std::initializer_list<long> shape, const char* name) {
    bool ok = a.ndim() == shape.size();
    size_t k = 0;
    for (long s : shape) {
        if (!ok) break;
        if (s >= 0 && a.shape(k) != static_cast<size_t>(s)) ok = false;
        ++k;
    }
    if (!ok) throw std::invalid_argument(std::string("kernel: ") + name + " has the wrong shape");
}

void to_pose(const double* T, Mat3& R, Vec3& p) {
    R = {T[0], T[1], T[2], T[4], T[5], T[6], T[8], T[9], T[10]};
    p = {T[3], T[7], T[11]};
}
void from_pose(const Mat3& R, const Vec3& p, double* T) {
    const double v[16] = {R[0], R[1], R[2], p[0], R[3], R[4], R[5], p[1], R[6], R[7], R[8], p[2], 0, 0, 0, 1};
    std::memcpy(T, v, sizeof v);
}

SolveOptions options(double tol, int max_iter, int seed, bool nearest) {
    SolveOptions o;
    o.tol = tol;
    o.max_iter = max_iter;
    o.seed = static_cast<SeedKind>(seed);
    o.nearest = nearest;
    return o;
}

// Six angles as a read-only NumPy array (IKResult.q is immutable).
nb::ndarray<nb::numpy, const double> readonly6(const double* x) {
    double* d = new double[6];
    std::memcpy(d, x, sizeof(double) * 6);
    nb::capsule owner(d, [](void* p) noexcept { delete[] static_cast<double*>(p); });
    return nb::ndarray<nb::numpy, const double>(d, {6}, owner);
}

// optional (6,) argument: a copy in buf, or null for None
const double* read_vec6(nb::object o, double* buf, const char* name) {
    if (o.is_none()) return nullptr;
    In a = nb::cast<In>(o);
    check_shape(a, {6}, name);
    std::memcpy(buf, a.data(), sizeof(double) * 6);
    return buf;
}

// optional (n, 6) q_ref of a batch: its data (kept alive by `hold`), or null for None
const double* read_qref_many(nb::object o, size_t n, In& hold) {
    if (o.is_none()) return nullptr;
    hold = nb::cast<In>(o);
    check_shape(hold, {static_cast<long>(n), 6}, "q_ref");
    return hold.data();
}

// The Python handle of a Model (model.hpp): built once, read-only afterwards.
class Kernel {
public:
    Kernel(In screws, In home, In lower, In upper, int kind, In center, In shifts, double hess_bound) {
        check_shape(screws, {6, 6}, "screws");
        check_shape(home, {4, 4}, "home");
        check_shape(lower, {6}, "lower");
        check_shape(upper, {6}, "upper");
        check_shape(center, {3}, "center");
        check_shape(shifts, {3, 3}, "shifts");
        if (kind < 0 || kind > 2) throw std::invalid_argument("kernel: wrist kind must be 0, 1 or 2");
        model_ = std::make_unique<Model>(screws.data(), home.data(), lower.data(), upper.data(), kind, center.data(),
                                         shifts.data(), hess_bound);
    }
    const Model& model() const { return *model_; }
    const ArmConstants& arm() const { return model_->arm(); }
    const Scan* scan() const { return model_->scan(); }
    const Scan& require_scan() const {
        if (!scan()) throw std::invalid_argument("kernel: the θ6 scan exists for offset wrists (kind 1) only");
        return *scan();
    }
    const General& require_general() const {
        if (!model_->general())
            throw std::invalid_argument("kernel: the general elimination exists for general arms only");
        return *model_->general();
    }

private:
    std::unique_ptr<const Model> model_;
};

// The arm's solver class (model.hpp SolverKind as a name) and, for general arms, the
// elimination's arrangement and self-test.
nb::dict solver_info(const Kernel& k) {
    static const char* kinds[5] = {"spherical", "offset", "general", "numeric", "pieper"};
    nb::dict d;
    d["kind"] = kinds[static_cast<int>(k.model().kind())];
    d["seeds"] = k.model().has_seeds();
    d["complete"] = k.model().complete();
    if (const Pieper* pp = k.model().pieper()) d["reversed"] = pp->reversed();
    d["three_parallel"] = k.model().three_parallel() != nullptr;
    if (!k.model().general()) return d;
    const General& g = *k.model().general();
    d["ok"] = g.ok();
    d["shift"] = g.arrangement().shift;
    d["rev"] = g.arrangement().rev;
    d["eig"] = g.arrangement().eig;
    d["mult"] = g.arrangement().mult;
    d["tested"] = g.tested();
    d["recovered"] = g.recovered();
    d["score"] = g.score();
    d["band_poses"] = g.band_poses();
    d["band_reached"] = g.band_reached();
    d["band_union"] = g.band_union();
    d["waste"] = g.waste();
    return d;
}

nb::list branch_labels() {
    nb::list out;
    char buf[24];
    for (int c = 0; c < kBranchCodes; ++c) {
        branch_label(c, buf);
        out.append(nb::str(buf));
    }
    return out;
}

// ---- a long loop over poses can be interrupted ----

// A loop over poses (the GIL released) asks every INTERRUPT_POSES poses, at most every
// INTERRUPT_SECONDS, whether Python has a pending signal (Ctrl-C) or the caller's StopToken
// was set: the call then ends with KeyboardInterrupt, the kernel untouched (its model is
// read-only; each call's workspace is its own).
struct StopToken {
    std::atomic<bool> stop{false};
};
struct StopRequested {};
class Interrupt {
public:
    explicit Interrupt(const StopToken* token) : token_(token), last_(std::chrono::steady_clock::now()) {}
    // call with the GIL released
    void poll(size_t i) {
        if (i % config::INTERRUPT_POSES != 0) return;
        if (token_ && token_->stop.load(std::memory_order_relaxed)) throw StopRequested{};
        const auto now = std::chrono::steady_clock::now();
        if (std::chrono::duration<double>(now - last_).count() < config::INTERRUPT_SECONDS) return;
        last_ = now;
        nb::gil_scoped_acquire acquire;
        if (PyErr_CheckSignals() != 0) throw nb::python_error();
    }

private:
    const StopToken* token_;
    std::chrono::steady_clock::time_point last_;
};
const StopToken* read_token(nb::object o) { return o.is_none() ? nullptr : nb::cast<const StopToken*>(o); }

// ---- kernel pieces, for the tests and the Python layer's own needs ----

nb::dict fk_many(const Kernel& k, In Q, bool with_jacobian) {
    check_shape(Q, {-1, 6}, "q");
    const size_t n = Q.shape(0);
    auto T = empty<double>({n, 4, 4});
    auto J = empty<double>({with_jacobian ? n : 0, 6, 6});
    {
        nb::gil_scoped_release release;
        const ArmConstants& arm = k.arm();
        const double* q = Q.data();
        double* t = T.data();
        double* j = J.data();
        for (size_t i = 0; i < n; ++i) {
            Mat3 R;
            Vec3 p;
            if (with_jacobian) {
                Mat6 Jm;
                fk_jacobian(arm, q + 6 * i, R, p, Jm);
                std::memcpy(j + 36 * i, Jm.data(), sizeof(double) * 36);
            } else {
                fk(arm, q + 6 * i, R, p);
            }
            from_pose(R, p, t + 16 * i);
        }
    }
    nb::dict d;
    d["poses"] = T;
    d["jacobians"] = J;
    return d;
}

nb::dict solutions_dict(const AnalyticSolution* s, int n) {
    auto q = empty<double>({static_cast<size_t>(n), 6});
    auto exc = empty<double>({static_cast<size_t>(n)});
    auto sing = empty<bool>({static_cast<size_t>(n)});
    auto br = empty<int>({static_cast<size_t>(n)});
    for (int b = 0; b < n; ++b) {
        std::memcpy(q.data() + 6 * b, s[b].q, sizeof(double) * 6);
        exc.data()[b] = s[b].excess;
        sing.data()[b] = s[b].singular;
        br.data()[b] = s[b].branch;
    }
    nb::dict d;
    d["q"] = q;
    d["excess"] = exc;
    d["singular"] = sing;
    d["branch"] = br;
    return d;
}

const double* read_hint(nb::object hint, double* h) {
    if (hint.is_none()) return nullptr;
    In H = nb::cast<In>(hint);
    check_shape(H, {6}, "hint");
    std::memcpy(h, H.data(), sizeof(double) * 6);
    return h;
}

// The virtual arm's closed form for a tool pose of the virtual arm (all 8 branches, or one).
nb::dict virtual_solve(const Kernel& k, In T, int branch, nb::object hint) {
    check_shape(T, {4, 4}, "pose");
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    double h[6];
    const double* hp = read_hint(hint, h);
    k.arm().require_analytic();
    AnalyticSolution s[8];
    if (branch < 0) {
        solve_virtual(k.arm().va, R, p, hp, s);
        return solutions_dict(s, 8);
    }
    if (branch > 7) throw std::invalid_argument("kernel: branch must be 0-7");
    s[0] = solve_virtual_branch(k.arm().va, R, p, branch, hp);
    return solutions_dict(s, 1);
}

// The 8 analytic seeds of the real arm for a base-frame target.
nb::dict seeds_of(const Kernel& k, In T, int seed, nb::object hint) {
    check_shape(T, {4, 4}, "pose");
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    double h[6];
    const double* hp = read_hint(hint, h);
    k.arm().require_analytic();
    AnalyticSolution s[8];
    seeds(k.arm(), R, p, static_cast<SeedKind>(seed), hp, s);
    return solutions_dict(s, 8);
}

// Newton from each start (K, 6) towards one target pose.
nb::dict newton_many(const Kernel& k, In Q0, In T, double tol, int max_iter) {
    check_shape(Q0, {-1, 6}, "q0");
    check_shape(T, {4, 4}, "pose");
    const size_t n = Q0.shape(0);
    auto q = empty<double>({n, 6});
    auto it = empty<int>({n});
    auto pe = empty<double>({n});
    auto oe = empty<double>({n});
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    {
        nb::gil_scoped_release release;
        for (size_t i = 0; i < n; ++i) {
            const NewtonResult r = newton(k.arm(), Q0.data() + 6 * i, R, p, tol, max_iter);
            std::memcpy(q.data() + 6 * i, r.q, sizeof r.q);
            it.data()[i] = r.iterations;
            pe.data()[i] = r.pe;
            oe.data()[i] = r.oe;
        }
    }
    nb::dict d;
    d["q"] = q;
    d["iterations"] = it;
    d["position_error"] = pe;
    d["orientation_error"] = oe;
    return d;
}

// Pieper's method built on this arm (whatever its class) and its candidates for one pose.
nb::dict pieper_candidates(const Kernel& k, In T) {
    check_shape(T, {4, 4}, "pose");
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    const Pieper pp(k.arm(), config::PIEPER_MEET_TOL);
    PieperCandidate c[16];
    const int n = pp.candidates(R, p, c);
    auto q = empty<double>({static_cast<size_t>(n), 6});
    for (int i = 0; i < n; ++i) std::memcpy(q.data() + 6 * i, c[i].q, sizeof(double) * 6);
    nb::dict d;
    d["applies"] = pp.ok();
    d["reversed"] = pp.reversed();
    d["q"] = q;
    return d;
}

// The three-parallel closed form's candidates for one pose (n < 0: near its singularities).
nb::dict three_parallel_candidates(const Kernel& k, In T) {
    check_shape(T, {4, 4}, "pose");
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    const ThreeParallel* tp = k.model().three_parallel();
    if (!tp) throw std::invalid_argument("kernel: the three-parallel closed form exists for UR-like arms only");
    ThreeParallelCandidate c[8];
    const int n = tp->candidates(R, p, c);
    const size_t m = n < 0 ? 0 : static_cast<size_t>(n);
    auto q = empty<double>({m, 6});
    for (size_t i = 0; i < m; ++i) std::memcpy(q.data() + 6 * i, c[i].q, sizeof(double) * 6);
    nb::dict d;
    d["n"] = n;
    d["q"] = q;
    return d;
}

// The general elimination's candidates for one pose (n < 0: it failed numerically).
// arrangement (shift 0-5, rev 0/1, eig 0-2, mult 0/1): another than the arm's own.
nb::dict general_candidates(const Kernel& k, In T, std::optional<std::array<int, 4>> arrangement) {
    check_shape(T, {4, 4}, "pose");
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    GeneralWork w;
    GeneralCandidate c[24];
    int n;
    const General& g = k.require_general();
    Arrangement a = g.arrangement();
    if (arrangement) {
        const auto& x = *arrangement;
        if (x[0] < 0 || x[0] > 5 || x[1] < 0 || x[1] > 1 || x[2] < 0 || x[2] > 2 || x[3] < 0 || x[3] > 1)
            throw std::invalid_argument("kernel: arrangement must be (shift 0-5, rev 0-1, eig 0-2, mult 0-1)");
        a = Arrangement{x[0], x[1] != 0, x[2], x[3]};
    }
    {
        nb::gil_scoped_release release;
        n = g.candidates_with(a, R, p, c, w);
    }
    const size_t m = n < 0 ? 0 : static_cast<size_t>(n);
    auto q = empty<double>({m, 6});
    auto im = empty<double>({m});
    for (size_t i = 0; i < m; ++i) {
        std::memcpy(q.data() + 6 * i, c[i].q, sizeof(double) * 6);
        im.data()[i] = c[i].imag;
    }
    nb::dict d;
    d["n"] = n;
    d["q"] = q;
    d["imag"] = im;
    return d;
}

// ---- the whole of ik, and every solution ----

// ik of one pose, complete: the kernel's PoseResult (offsetik._core.PoseResult, named
// read-only fields); status NotClean when the pose is not a clean rigid transform (nothing
// solved: the caller checks it in full).
PoseResult ik_one(const Kernel& k, In T, nb::object q_ref, double tol, int max_iter, int seed, bool nearest,
                  bool best_effort) {
    check_shape(T, {4, 4}, "pose");
    PoseResult r;
    if (!pose_is_clean(T.data())) {
        r.status = Status::NotClean;
        return r;
    }
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    double qr[6];
    const double* qp = read_vec6(q_ref, qr, "q_ref");
    thread_local AllWork w;  // one workspace per thread, reused from call to call
    {
        nb::gil_scoped_release release;
        SolveOptions opt = options(tol, max_iter, seed, nearest);
        opt.best_effort = best_effort;
        solve_pose_complete(k.model(), R, p, qp, opt, w, r);
    }
    return r;
}

// Continuation (Solver.follow): status Solved (converged within max_step of q_prev),
// Failed, or NotClean for a pose that is not a clean rigid transform.
PoseResult follow_one(const Kernel& k, In T, In q_prev, double max_step, double tol, int max_iter) {
    check_shape(T, {4, 4}, "pose");
    check_shape(q_prev, {6}, "q_prev");
    PoseResult r;
    if (!pose_is_clean(T.data())) {
        r.status = Status::NotClean;
        return r;
    }
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    bool ok;
    {
        nb::gil_scoped_release release;
        ok = follow(k.arm(), R, p, q_prev.data(), max_step, tol, max_iter, r);
    }
    if (!ok) r.status = Status::Failed;
    return r;
}

// trajectory.track's continuation from point k0 (solve.hpp follow_path), up to the first
// point it does not accept or that is not a clean pose: "end" (that point's index, N when
// all are accepted) and the arrays q, iterations, position_error, orientation_error, step,
// time of points k0 .. end − 1.  Run in pieces of INTERRUPT_POSES points, so Ctrl-C ends it.
nb::dict follow_path_many(const Kernel& k, In T, int k0, In q_good, nb::object q_last, double max_step,
                          double tol, int max_iter, nb::object stop) {
    check_shape(T, {-1, 4, 4}, "poses");
    check_shape(q_good, {6}, "q_good");
    const int n = static_cast<int>(T.shape(0));
    if (k0 < 0 || k0 > n) throw std::invalid_argument("kernel: k0 outside the path");
    double ql[6];
    const double* qlp = read_vec6(q_last, ql, "q_last");
    const size_t m = static_cast<size_t>(n - k0);
    auto q = empty<double>({m, 6});
    auto it = empty<int>({m});
    auto pe = empty<double>({m});
    auto oe = empty<double>({m});
    auto step = empty<double>({m});
    auto tm = empty<double>({m});
    int k1 = k0;
    {
        nb::gil_scoped_release release;
        Interrupt interrupt(read_token(stop));
        double good[6], last[6];
        std::memcpy(good, q_good.data(), sizeof good);
        bool have_last = qlp != nullptr;
        if (have_last) std::memcpy(last, qlp, sizeof last);
        const int piece = config::INTERRUPT_POSES;
        while (k1 < n) {
            const int end = std::min(n, k1 + piece);
            const size_t j = static_cast<size_t>(k1 - k0);
            const int got = follow_path(k.arm(), T.data(), k1, end, good, have_last ? last : nullptr, max_step, tol,
                                        max_iter, q.data() + 6 * j, it.data() + j, pe.data() + j, oe.data() + j,
                                        step.data() + j, tm.data() + j);
            const int accepted = got - k1;
            if (accepted > 0) {  // the state the next piece starts from: its last two points
                const double* qa = q.data() + 6 * (j + accepted - 1);
                if (accepted > 1) std::memcpy(last, qa - 6, sizeof last);
                else std::memcpy(last, good, sizeof last);
                have_last = true;
                std::memcpy(good, qa, sizeof good);
            }
            k1 = got;
            if (got < end) break;
            interrupt.poll(0);
        }
    }
    nb::dict d;
    d["end"] = k1;
    d["q"] = q;
    d["iterations"] = it;
    d["position_error"] = pe;
    d["orientation_error"] = oe;
    d["step"] = step;
    d["time"] = tm;
    return d;
}

// Many poses: ik for each, in C++ with the GIL released (one workspace for the loop),
// failed poses with their diagnosis: their q, errors, iterations and branch are the
// failure's configuration (Failure in diagnose.hpp), with its kind, joint, violation and
// excess in failure_* arrays.
nb::dict ik_many(const Kernel& k, In T, nb::object q_ref, double tol, int max_iter, int seed, bool nearest,
                 bool best_effort, nb::object stop) {
    check_shape(T, {-1, 4, 4}, "poses");
    const size_t n = T.shape(0);
    In Qr;
    const double* qr = read_qref_many(q_ref, n, Qr);
    auto status = empty<int8_t>({n});
    auto q = empty<double>({n, 6});
    auto it = empty<int>({n});
    auto pe = empty<double>({n});
    auto oe = empty<double>({n});
    auto branch = empty<int16_t>({n});
    auto complete = empty<bool>({n});
    auto reason = empty<int8_t>({n});
    auto singular = empty<bool>({n});
    auto fkind = empty<int8_t>({n});
    auto fjoint = empty<int8_t>({n});
    auto fviol = empty<double>({n});
    auto fexc = empty<double>({n});
    SolveOptions opt = options(tol, max_iter, seed, nearest);
    opt.best_effort = best_effort;
    {
        nb::gil_scoped_release release;
        Interrupt interrupt(read_token(stop));
        AllWork w;
        for (size_t i = 0; i < n; ++i) {
            interrupt.poll(i);
            PoseResult r;
            const double* Ti = T.data() + 16 * i;
            if (!pose_is_clean(Ti)) {
                r.status = Status::NotClean;
            } else {
                Mat3 R;
                Vec3 p;
                to_pose(Ti, R, p);
                solve_pose_complete(k.model(), R, p, qr ? qr + 6 * i : nullptr, opt, w, r);
            }
            status.data()[i] = static_cast<int8_t>(r.status);
            const bool failed = r.status == Status::Failed;
            const Failure& f = r.failure;
            std::memcpy(q.data() + 6 * i, failed ? f.q : r.q, sizeof r.q);
            it.data()[i] = failed ? f.iterations : r.iterations;
            pe.data()[i] = failed ? f.pe : r.pe;
            oe.data()[i] = failed ? f.oe : r.oe;
            branch.data()[i] = static_cast<int16_t>(failed ? f.code : branch_code(r.origin, r.branch));
            complete.data()[i] = r.complete;
            reason.data()[i] = static_cast<int8_t>(r.reason);
            singular.data()[i] = r.singular;
            fkind.data()[i] = static_cast<int8_t>(f.kind);
            fjoint.data()[i] = static_cast<int8_t>(f.joint);
            fviol.data()[i] = f.violation;
            fexc.data()[i] = f.excess;
        }
    }
    nb::dict d;
    d["status"] = status;
    d["q"] = q;
    d["iterations"] = it;
    d["position_error"] = pe;
    d["orientation_error"] = oe;
    d["branch"] = branch;
    d["complete"] = complete;
    d["reason"] = reason;
    d["singular"] = singular;
    d["failure_kind"] = fkind;
    d["failure_joint"] = fjoint;
    d["failure_violation"] = fviol;
    d["failure_excess"] = fexc;
    return d;
}

AllOptions all_options(double tol, int max_iter, int seed, bool extra_seeds) {
    AllOptions o;
    o.tol = tol;
    o.max_iter = max_iter;
    o.seed = static_cast<SeedKind>(seed);
    o.extra_seeds = extra_seeds;
    return o;
}

// Every in-limit solution of one pose, as solve_all leaves them (offsetik._core.AllAnswer).
struct AllAnswer {
    std::vector<Solution> found;
    std::vector<OutsideSolution> outside;
    double min_excess = 0.0;  // m, offset wrists: the θ6 search's smallest reach excess
    bool complete = true;
};

// solve_all of one pose (the GIL released) into this thread's workspace, reused from call
// to call; read it before the thread's next call.
const AllWork& solve_all_pose(const Kernel& k, In T, nb::object q_ref, double tol, int max_iter, int seed,
                              bool extra_seeds) {
    check_shape(T, {4, 4}, "pose");
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    double qr[6];
    const double* qp = read_vec6(q_ref, qr, "q_ref");
    thread_local AllWork w;
    nb::gil_scoped_release release;
    solve_all(k.model(), R, p, qp, all_options(tol, max_iter, seed, extra_seeds), nullptr, nullptr, w);
    return w;
}

AllAnswer solve_all_one(const Kernel& k, In T, nb::object q_ref, double tol, int max_iter, int seed, bool extra_seeds) {
    const AllWork& w = solve_all_pose(k, T, q_ref, tol, max_iter, seed, extra_seeds);
    AllAnswer a;
    a.found = w.found;
    a.outside = w.outside;
    a.min_excess = k.scan() ? w.scan.min_excess : 0.0;
    a.complete = !w.incomplete;
    return a;
}

// ---- ik_all's results, built here (offsetik.results.IKResult, registered by solver.py) ----
//
// Building a frozen dataclass per solution in Python (object.__new__, a 12-entry dict) was
// most of ik_all's time on closed-form arms (UR5: 3.5 µs a solution, 7 solutions a pose,
// beside a 20 µs solve).  The type stays Python's: solver.py registers the class, its field
// names (checked against the ones set here), the CONVERGED reason and the branch labels once,
// and each result is object.__new__(IKResult) with its __dict__ filled, as results.new_solved
// does in Python.  The references are kept for the interpreter's life (never released).
struct ResultType {
    PyObject* cls = nullptr;
    PyObject* converged = nullptr;
    PyObject* empty_str = nullptr;
    PyObject* empty_tuple = nullptr;
    std::vector<PyObject*> labels;  // by branch code
    PyObject* keys[12] = {};
};
const char* const kResultFields[12] = {"q",      "success",  "iterations", "position_error", "orientation_error",
                                       "branch", "reason",   "detail",     "singular",       "complete",
                                       "collision", "extra"};
ResultType* g_result = nullptr;

void register_result_type(nb::handle cls, nb::handle converged, const std::vector<std::string>& fields) {
    if (fields.size() != 12) throw std::invalid_argument("kernel: IKResult must have the 12 fields solve_all_results sets");
    for (size_t i = 0; i < 12; ++i)
        if (fields[i] != kResultFields[i])
            throw std::invalid_argument("kernel: IKResult's field " + std::to_string(i) + " is '" + fields[i] +
                                        "', solve_all_results sets '" + kResultFields[i] + "'");
    if (!PyType_Check(cls.ptr())) throw std::invalid_argument("kernel: the result type must be a class");
    auto* r = new ResultType;  // kept for the interpreter's life
    r->cls = Py_NewRef(cls.ptr());
    r->converged = Py_NewRef(converged.ptr());
    r->empty_str = PyUnicode_FromString("");
    r->empty_tuple = PyTuple_New(0);
    char buf[24];
    for (int c = 0; c < kBranchCodes; ++c) {
        branch_label(c, buf);
        r->labels.push_back(PyUnicode_FromString(buf));
    }
    for (int i = 0; i < 12; ++i) r->keys[i] = PyUnicode_InternFromString(kResultFields[i]);
    g_result = r;  // (a second registration replaces the first; the old one stays alive)
}

// dict[key] = value, stealing the reference to value
bool put(PyObject* d, PyObject* key, PyObject* value) {
    if (!value) return false;
    const int rc = PyDict_SetItem(d, key, value);
    Py_DECREF(value);
    return rc == 0;
}

// One IKResult for solution s, its angles the row view of Q; nullptr with a Python error set.
// object.__new__(IKResult), then its own __dict__ filled (as results.new_solved does: the
// instance dict fetched, not replaced, so the interpreter's inline-values layout of 3.11+
// stays consistent).
PyObject* new_result(const ResultType& rt, PyObject* row, const Solution& s, double tol, bool complete) {
    auto* type = reinterpret_cast<PyTypeObject*>(rt.cls);
    PyObject* o = type->tp_new(type, rt.empty_tuple, nullptr);
    if (!o) return nullptr;
    PyObject* d = PyObject_GenericGetDict(o, nullptr);
    if (!d) {
        Py_DECREF(o);
        return nullptr;
    }
    const int code = branch_code(s.origin, s.branch);
    PyObject* label = code >= 0 && code < static_cast<int>(rt.labels.size()) ? rt.labels[code] : rt.empty_str;
    const bool ok = put(d, rt.keys[0], Py_NewRef(row)) && put(d, rt.keys[1], PyBool_FromLong(s.pe + s.oe < tol)) &&
                    put(d, rt.keys[2], PyLong_FromLong(s.iterations)) && put(d, rt.keys[3], PyFloat_FromDouble(s.pe)) &&
                    put(d, rt.keys[4], PyFloat_FromDouble(s.oe)) && put(d, rt.keys[5], Py_NewRef(label)) &&
                    put(d, rt.keys[6], Py_NewRef(rt.converged)) && put(d, rt.keys[7], Py_NewRef(rt.empty_str)) &&
                    put(d, rt.keys[8], PyBool_FromLong(s.singular)) && put(d, rt.keys[9], PyBool_FromLong(complete)) &&
                    put(d, rt.keys[10], Py_NewRef(rt.empty_tuple)) && put(d, rt.keys[11], PyDict_New());
    Py_DECREF(d);
    if (!ok) {
        Py_DECREF(o);
        return nullptr;
    }
    return o;
}

// ik_all of one pose as a list of IKResult (registered type), their angles rows of one
// read-only (n, 6) array.
nb::list solve_all_results(const Kernel& k, In T, nb::object q_ref, double tol, int max_iter, int seed,
                           bool extra_seeds) {
    if (!g_result) throw std::invalid_argument("kernel: no result type registered (offsetik.solver does it on import)");
    const AllWork& w = solve_all_pose(k, T, q_ref, tol, max_iter, seed, extra_seeds);
    const size_t n = w.found.size();
    const bool complete = !w.incomplete;
    double* data = new double[n == 0 ? 1 : 6 * n];
    for (size_t i = 0; i < n; ++i) std::memcpy(data + 6 * i, w.found[i].q, sizeof(double) * 6);
    nb::capsule owner(data, [](void* ptr) noexcept { delete[] static_cast<double*>(ptr); });
    nb::object Q = nb::cast(nb::ndarray<nb::numpy, const double>(data, {n, 6}, owner));  // read-only
    nb::list out;
    for (size_t i = 0; i < n; ++i) {
        PyObject* row = PySequence_GetItem(Q.ptr(), static_cast<Py_ssize_t>(i));
        if (!row) throw nb::python_error();
        PyObject* r = new_result(*g_result, row, w.found[i], tol, complete);
        Py_DECREF(row);
        if (!r) throw nb::python_error();
        out.append(nb::steal(r));
    }
    return out;
}

// Every in-limit solution of many poses, flat: counts (N,) and complete (N,), and per
// solution q, iterations, position_error, orientation_error, branch (code), singular.
nb::dict ik_all_many(const Kernel& k, In T, nb::object q_ref, double tol, int max_iter, int seed, bool extra_seeds,
                     nb::object stop) {
    check_shape(T, {-1, 4, 4}, "poses");
    const size_t n = T.shape(0);
    In Qr;
    const double* qr = read_qref_many(q_ref, n, Qr);
    auto counts = empty<int32_t>({n});
    auto complete = empty<bool>({n});
    std::vector<Solution> all;
    {
        nb::gil_scoped_release release;
        Interrupt interrupt(read_token(stop));
        const AllOptions opt = all_options(tol, max_iter, seed, extra_seeds);
        AllWork w;
        all.reserve(8 * n);
        for (size_t i = 0; i < n; ++i) {
            interrupt.poll(i);
            Mat3 R;
            Vec3 p;
            to_pose(T.data() + 16 * i, R, p);
            solve_all(k.model(), R, p, qr ? qr + 6 * i : nullptr, opt, nullptr, nullptr, w);
            counts.data()[i] = static_cast<int32_t>(w.found.size());
            complete.data()[i] = !w.incomplete;
            all.insert(all.end(), w.found.begin(), w.found.end());
        }
    }
    const size_t m = all.size();
    auto q = empty<double>({m, 6});
    auto it = empty<int32_t>({m});
    auto pe = empty<double>({m});
    auto oe = empty<double>({m});
    auto branch = empty<int16_t>({m});
    auto singular = empty<bool>({m});
    for (size_t j = 0; j < m; ++j) {
        std::memcpy(q.data() + 6 * j, all[j].q, sizeof(double) * 6);
        it.data()[j] = all[j].iterations;
        pe.data()[j] = all[j].pe;
        oe.data()[j] = all[j].oe;
        branch.data()[j] = static_cast<int16_t>(branch_code(all[j].origin, all[j].branch));
        singular.data()[j] = all[j].singular;
    }
    nb::dict d;
    d["counts"] = counts;
    d["q"] = q;
    d["iterations"] = it;
    d["position_error"] = pe;
    d["orientation_error"] = oe;
    d["branch"] = branch;
    d["complete"] = complete;
    d["singular"] = singular;
    return d;
}

// q shifted by whole turns into the limits (near ref, or the middle), and the violation left.
nb::dict wrap_limits(const Kernel& k, In q, nb::object ref) {
    check_shape(q, {6}, "q");
    double r[6];
    const double* rp = read_vec6(ref, r, "ref");
    auto out = empty<double>({6});
    const double viol = wrap_into_limits(k.arm(), q.data(), rp, out.data());
    nb::dict d;
    d["q"] = out;
    d["violation"] = viol;
    return d;
}

// The kernel's SO(3) logarithm of many rotations (N, 3, 3) -> (N, 3), for the tests.
Out<double> log3_many(In R) {
    check_shape(R, {-1, 3, 3}, "rotations");
    const size_t n = R.shape(0);
    auto out = empty<double>({n, 3});
    for (size_t i = 0; i < n; ++i) {
        Mat3 M;
        std::memcpy(M.data(), R.data() + 9 * i, sizeof(double) * 9);
        const Vec3 v = log3(M);
        std::memcpy(out.data() + 3 * i, v.data(), sizeof(double) * 3);
    }
    return out;
}

// The kernel's SO(3) exponential of many rotation vectors (N, 3) -> (N, 3, 3): the
// rotations of offsetik.paths' SLERP.
Out<double> exp3_many(In V) {
    check_shape(V, {-1, 3}, "rotation vectors");
    const size_t n = V.shape(0);
    auto out = empty<double>({n, 3, 3});
    for (size_t i = 0; i < n; ++i) {
        const double* v = V.data() + 3 * i;
        const Mat3 M = exp3({v[0], v[1], v[2]});
        std::memcpy(out.data() + 9 * i, M.data(), sizeof(double) * 9);
    }
    return out;
}

// ============================================================================ θ6 scan
// (offset wrists: for the tests of scan.cpp and comparisons)

// optional (n,) array argument into buf (nullptr for None)
const double* opt_array(nb::object o, long n, const char* name, double* buf) {
    if (o.is_none()) return nullptr;
    In a = nb::cast<In>(o);
    check_shape(a, {n}, name);
    std::memcpy(buf, a.data(), sizeof(double) * static_cast<size_t>(n));
    return buf;
}

// None (the window holds a family) or the candidates as arrays t6, branch, family,
// bracket, and min_excess, families, unreachable, known_found.
nb::object scan_result(const ScanWork& w, bool ok) {
    if (!ok) return nb::none();
    const size_t n = w.cand.size();
    auto t6 = empty<double>({n});
    auto br = empty<int>({n});
    auto fam = empty<bool>({n});
    auto bk = empty<int>({n});
    for (size_t i = 0; i < n; ++i) {
        t6.data()[i] = w.cand[i].t6;
        br.data()[i] = w.cand[i].branch;
        fam.data()[i] = w.cand[i].family;
        bk.data()[i] = w.cand[i].bracket;
    }
    nb::dict d;
    d["t6"] = t6;
    d["branch"] = br;
    d["family"] = fam;
    d["bracket"] = bk;
    d["min_excess"] = w.min_excess;
    d["families"] = w.families;
    d["unreachable"] = w.unreachable;
    d["known_found"] = w.known_found;
    return std::move(d);
}

bool run_scan(const Kernel& k, In T, nb::object window, nb::object known, nb::object ref, ScanWork& w) {
    check_shape(T, {4, 4}, "pose");
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    double win[2], kn[6], rf[6];
    const double* wp = opt_array(window, 2, "window", win);
    const double* kp = opt_array(known, 6, "known", kn);
    const double* rp = opt_array(ref, 6, "ref", rf);
    return k.require_scan().candidates(R, p, wp, kp, rp, w);
}

nb::object scan_candidates(const Kernel& k, In T, nb::object window, nb::object known, nb::object ref) {
    ScanWork w;
    const bool ok = run_scan(k, T, window, known, ref, w);
    return scan_result(w, ok);
}

// candidates, then refine(indices): "scan" (as scan_candidates) and the refined "t6" (m,)
nb::dict scan_candidates_refined(const Kernel& k, In T, nb::object window, nb::object known, nb::object ref,
                                 nb::ndarray<const int, nb::ndim<1>, nb::c_contig, nb::device::cpu> idx) {
    ScanWork w;
    const bool ok = run_scan(k, T, window, known, ref, w);
    const size_t m = idx.shape(0);
    for (size_t j = 0; j < m; ++j)
        if (!ok || idx.data()[j] < 0 || static_cast<size_t>(idx.data()[j]) >= w.cand.size() ||
            w.cand[idx.data()[j]].bracket < 0)
            throw std::invalid_argument("kernel: refine takes indices of bracketed candidates");
    auto t6 = empty<double>({m});
    k.require_scan().refine(w, idx.data(), static_cast<int>(m), t6.data());
    nb::dict d;
    d["scan"] = scan_result(w, ok);
    d["t6"] = t6;
    return d;
}

// q (n, 6) and excess (n,) of roots t6 (n,) on branches (n,)
nb::dict scan_joint_angles(const Kernel& k, In T, In t6,
                           nb::ndarray<const int, nb::ndim<1>, nb::c_contig, nb::device::cpu> branch) {
    check_shape(T, {4, 4}, "pose");
    check_shape(t6, {-1}, "t6");
    const size_t n = t6.shape(0);
    if (branch.shape(0) != n) throw std::invalid_argument("kernel: t6 and branch differ in length");
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    auto q = empty<double>({n, 6});
    auto exc = empty<double>({n});
    for (size_t j = 0; j < n; ++j)
        if (branch.data()[j] < 0 || branch.data()[j] > 3) throw std::invalid_argument("kernel: branch must be 0-3");
    k.require_scan().joint_angles(R, p, t6.data(), branch.data(), static_cast<int>(n), q.data(), exc.data());
    nb::dict d;
    d["q"] = q;
    d["excess"] = exc;
    return d;
}

// Median over the poses (N, 4, 4) of the time (seconds) of one full-turn candidates() call
// (each pose's mean over `repeats` calls; no Python in the loop, the workspace warm)
double scan_time(const Kernel& k, In T, int repeats) {
    check_shape(T, {-1, 4, 4}, "poses");
    const size_t n = T.shape(0);
    if (n == 0 || repeats < 1) return 0.0;
    std::vector<double> times(n);
    const Scan& scan = k.require_scan();
    ScanWork w;
    for (size_t i = 0; i < n; ++i) {
        Mat3 R;
        Vec3 p;
        to_pose(T.data() + 16 * i, R, p);
        scan.candidates(R, p, nullptr, nullptr, nullptr, w);  // warm
        const auto t0 = std::chrono::steady_clock::now();
        for (int r = 0; r < repeats; ++r) scan.candidates(R, p, nullptr, nullptr, nullptr, w);
        const auto t1 = std::chrono::steady_clock::now();
        times[i] = std::chrono::duration<double>(t1 - t0).count() / repeats;
    }
    std::nth_element(times.begin(), times.begin() + n / 2, times.end());
    return times[n / 2];
}
// ============================================================================ end θ6 scan

double sigma_min(const Kernel& k, In q) {
    check_shape(q, {6}, "q");
    return jacobian_sigma_min(k.arm(), q.data());
}

// every config.hpp constant by name, and its description (units first)
nb::dict constants() {
    nb::dict d;
#define OFFSETIK_EXPORT_CONSTANT(type, name, value, doc) d[#name] = offsetik::config::name;
    OFFSETIK_CONFIG(OFFSETIK_EXPORT_CONSTANT)
#undef OFFSETIK_EXPORT_CONSTANT
    return d;
}
nb::dict constant_docs() {
    nb::dict d;
#define OFFSETIK_EXPORT_DOC(type, name, value, doc) d[#name] = doc;
    OFFSETIK_CONFIG(OFFSETIK_EXPORT_DOC)
#undef OFFSETIK_EXPORT_DOC
    return d;
}

void raise_named(const char* cls, const char* msg) {
    nb::object err = nb::module_::import_("offsetik.errors").attr(cls);
    PyErr_SetString(err.ptr(), msg);
}

}  // namespace

// the six angles of a kernel struct as a read-only array
template <class S>
auto q_of() {
    return [](const S& x) { return readonly6(x.q); };
}

NB_MODULE(_core, m) {
    m.doc() = "offsetik's compiled kernel (private: use the offsetik package).";
    nb::register_exception_translator([](const std::exception_ptr& p, void*) {
        try {
            std::rethrow_exception(p);
        } catch (const GeometryError& e) {
            raise_named("UnsupportedGeometryError", e.what);
        } catch (const StopRequested&) {
            PyErr_SetNone(PyExc_KeyboardInterrupt);
        } catch (const std::bad_alloc&) {
            PyErr_NoMemory();
        } catch (const std::exception& e) {
            raise_named("KernelError", e.what());
        }
    });
    nb::class_<Kernel>(m, "Kernel")
        .def(nb::init<In, In, In, In, int, In, In, double>(), "screws"_a, "home"_a, "lower"_a, "upper"_a,
             "kind"_a, "center"_a, "shifts"_a, "hess_bound"_a);
    nb::class_<StopToken>(m, "StopToken", "Set from another thread to end a long kernel call (KeyboardInterrupt).")
        .def(nb::init<>())
        .def("set", [](StopToken& t) { t.stop.store(true); })
        .def_prop_ro("is_set", [](const StopToken& t) { return t.stop.load(); });
    nb::enum_<Status>(m, "Status", nb::is_arithmetic())
        .value("SOLVED", Status::Solved)
        .value("NEED_SEARCH", Status::NeedSearch)
        .value("FAILED", Status::Failed)
        .value("NOT_CLEAN", Status::NotClean);
    nb::enum_<ReasonCode>(m, "ReasonCode", nb::is_arithmetic()).value("CONVERGED", ReasonCode::Converged).value("ANALYTIC", ReasonCode::Analytic);
    nb::enum_<FailKind>(m, "FailKind", nb::is_arithmetic())
        .value("NONE", FailKind::None)
        .value("MAX_ITER", FailKind::MaxIter)
        .value("OUTSIDE_LIMITS", FailKind::OutsideLimits)
        .value("OUT_OF_REACH", FailKind::OutOfReach)
        .value("NO_SOLUTION", FailKind::NoSolution)
        .value("BEST_EFFORT", FailKind::BestEffort);
    nb::class_<Attempt>(m, "Attempt", "The best (or nearly converged) Newton attempt of a solve.")
        .def_ro("valid", &Attempt::valid)
        .def_ro("err", &Attempt::err)
        .def_prop_ro("q", q_of<Attempt>(), nb::rv_policy::reference)
        .def_ro("iterations", &Attempt::iterations)
        .def_ro("position_error", &Attempt::pe)
        .def_ro("orientation_error", &Attempt::oe)
        .def_prop_ro("branch", [](const Attempt& a) { return branch_code(a.origin, a.branch); });
    nb::class_<Failure>(m, "Failure", "Why a pose has no in-limit solution, and the configuration reported.")
        .def_ro("kind", &Failure::kind)
        .def_prop_ro("q", q_of<Failure>(), nb::rv_policy::reference)
        .def_ro("iterations", &Failure::iterations)
        .def_ro("position_error", &Failure::pe)
        .def_ro("orientation_error", &Failure::oe)
        .def_ro("branch", &Failure::code)
        .def_ro("joint", &Failure::joint)
        .def_ro("violation", &Failure::violation)
        .def_ro("excess", &Failure::excess);
    nb::class_<PoseResult>(m, "PoseResult", "The kernel's answer for one pose (solve.hpp).")
        .def_ro("status", &PoseResult::status)
        .def_prop_ro("q", q_of<PoseResult>(), nb::rv_policy::reference)
        .def_ro("iterations", &PoseResult::iterations)
        .def_ro("position_error", &PoseResult::pe)
        .def_ro("orientation_error", &PoseResult::oe)
        .def_prop_ro("branch", [](const PoseResult& r) { return branch_code(r.origin, r.branch); })
        .def_ro("reason", &PoseResult::reason)
        .def_ro("singular", &PoseResult::singular)
        .def_ro("complete", &PoseResult::complete)
        .def_ro("best", &PoseResult::best)
        .def_ro("near", &PoseResult::near)
        .def_ro("failure", &PoseResult::failure);
    nb::class_<Solution>(m, "Solution", "One in-limit solution found by solve_all.")
        .def_prop_ro("q", q_of<Solution>(), nb::rv_policy::reference)
        .def_ro("iterations", &Solution::iterations)
        .def_ro("position_error", &Solution::pe)
        .def_ro("orientation_error", &Solution::oe)
        .def_prop_ro("branch", [](const Solution& s) { return branch_code(s.origin, s.branch); })
        .def_ro("singular", &Solution::singular);
    nb::class_<OutsideSolution>(m, "OutsideSolution", "A converged solution outside the limits.")
        .def_ro("violation", &OutsideSolution::violation)
        .def_prop_ro("q", q_of<OutsideSolution>(), nb::rv_policy::reference)
        .def_ro("iterations", &OutsideSolution::iterations)
        .def_ro("position_error", &OutsideSolution::pe)
        .def_ro("orientation_error", &OutsideSolution::oe)
        .def_prop_ro("branch", [](const OutsideSolution& s) { return branch_code(s.origin, s.branch); });
    nb::class_<AllAnswer>(m, "AllAnswer", "Every in-limit solution of one pose (solve_all).")
        .def_ro("found", &AllAnswer::found)
        .def_prop_ro(
            "q",
            [](const AllAnswer& a) {
                auto Q = empty<double>({a.found.size(), 6});
                for (size_t i = 0; i < a.found.size(); ++i) std::memcpy(Q.data() + 6 * i, a.found[i].q, sizeof(double) * 6);
                return Q;
            },
            nb::rv_policy::move, "The angles of every solution in found, one row each (a new (n, 6) array).")
        .def_ro("outside", &AllAnswer::outside)
        .def_ro("min_excess", &AllAnswer::min_excess)
        .def_ro("complete", &AllAnswer::complete);

    m.def("fk_many", &fk_many, "kernel"_a, "q"_a, "jacobian"_a = false);
    m.def("virtual_solve", &virtual_solve, "kernel"_a, "pose"_a, "branch"_a = -1, "hint"_a.none() = nb::none());
    m.def("seeds", &seeds_of, "kernel"_a, "pose"_a, "seed"_a, "hint"_a.none() = nb::none());
    m.def("newton_many", &newton_many, "kernel"_a, "q0"_a, "pose"_a, "tol"_a, "max_iter"_a);
    m.def("ik_one", &ik_one, "kernel"_a, "pose"_a, "q_ref"_a.none(), "tol"_a, "max_iter"_a, "seed"_a, "nearest"_a,
          "best_effort"_a = false);
    m.def("follow", &follow_one, "kernel"_a, "pose"_a, "q_prev"_a, "max_step"_a, "tol"_a, "max_iter"_a);
    m.def("follow_path", &follow_path_many, "kernel"_a, "poses"_a, "k0"_a, "q_good"_a, "q_last"_a.none(),
          "max_step"_a, "tol"_a, "max_iter"_a, "stop"_a.none() = nb::none());
    m.def("ik_many", &ik_many, "kernel"_a, "poses"_a, "q_ref"_a.none(), "tol"_a, "max_iter"_a, "seed"_a, "nearest"_a,
          "best_effort"_a = false, "stop"_a.none() = nb::none());
    m.def("sigma_min", &sigma_min, "kernel"_a, "q"_a);
    m.def("solve_all", &solve_all_one, "kernel"_a, "pose"_a, "q_ref"_a.none(), "tol"_a, "max_iter"_a, "seed"_a,
          "extra_seeds"_a);
    m.def("register_result_type", &register_result_type, "cls"_a, "converged"_a, "fields"_a,
          "ik_all's result class (offsetik.results.IKResult), its CONVERGED reason and field names.");
    m.def("solve_all_results", &solve_all_results, "kernel"_a, "pose"_a, "q_ref"_a.none(), "tol"_a, "max_iter"_a,
          "seed"_a, "extra_seeds"_a);
    m.def("ik_all_many", &ik_all_many, "kernel"_a, "poses"_a, "q_ref"_a.none(), "tol"_a, "max_iter"_a, "seed"_a,
          "extra_seeds"_a, "stop"_a.none() = nb::none());
    m.def("wrap_limits", &wrap_limits, "kernel"_a, "q"_a, "ref"_a.none() = nb::none());
    m.def("log3_many", &log3_many, "rotations"_a);
    m.def("exp3_many", &exp3_many, "rotation_vectors"_a);
    m.def("solver_info", &solver_info, "kernel"_a);
    m.def("branch_labels", &branch_labels);
    m.def("pieper_candidates", &pieper_candidates, "kernel"_a, "pose"_a);
    m.def("general_candidates", &general_candidates, "kernel"_a, "pose"_a, "arrangement"_a.none() = nb::none());
    m.def("three_parallel_candidates", &three_parallel_candidates, "kernel"_a, "pose"_a);
    m.def("constants", &constants);
    m.def("constant_docs", &constant_docs);
    m.def("pose_is_clean", [](In T) {
        check_shape(T, {4, 4}, "pose");
        return pose_is_clean(T.data());
    }, "pose"_a);
    // θ6 scan
    m.def("scan_candidates", &scan_candidates, "kernel"_a, "pose"_a,
          "window"_a.none() = nb::none(), "known"_a.none() = nb::none(), "ref"_a.none() = nb::none());
    m.def("scan_candidates_refined", &scan_candidates_refined, "kernel"_a, "pose"_a,
          "window"_a.none() = nb::none(), "known"_a.none() = nb::none(), "ref"_a.none() = nb::none(),
          "indices"_a);
    m.def("scan_joint_angles", &scan_joint_angles, "kernel"_a, "pose"_a, "t6"_a, "branch"_a);
    m.def("scan_time", &scan_time, "kernel"_a, "poses"_a, "repeats"_a = 1);
}
