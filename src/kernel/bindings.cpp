// The one binding file: offsetik._core, the kernel seen from Python.  Arrays in, arrays out;
// loops over poses run with the GIL released; C++ errors leave as offsetik's named errors.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <vector>
#include <exception>
#include <memory>
#include <new>
#include <string>

#include "offsetik/arm.hpp"
#include "offsetik/config.hpp"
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
        arm_ = std::make_unique<ArmConstants>(screws.data(), home.data(), lower.data(), upper.data(), kind,
                                              center.data(), shifts.data(), hess_bound);
        if (kind == 1) scan_ = std::make_unique<Scan>(*arm_);
    }
    const ArmConstants& arm() const { return *arm_; }
    // the θ6 scan (offset wrists only), and a workspace for the scan_* functions (they
    // run with the GIL held, so one per kernel is enough)
    const Scan& scan() const {
        if (!scan_) throw std::invalid_argument("kernel: the θ6 scan exists for offset wrists (kind 1) only");
        return *scan_;
    }
    ScanWork& scan_work() const { return scan_work_; }

private:
    std::unique_ptr<const ArmConstants> arm_;
    std::unique_ptr<const Scan> scan_;
    mutable ScanWork scan_work_;
};

nb::tuple fk_many(const Kernel& k, In Q, bool with_jacobian) {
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
    return nb::make_tuple(T, J);
}

nb::tuple seeds_of(const Kernel& k, In T, int seed, nb::object hint) {
    check_shape(T, {4, 4}, "pose");
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    double h[6];
    const double* hp = nullptr;
    if (!hint.is_none()) {
        In H = nb::cast<In>(hint);
        check_shape(H, {6}, "hint");
        std::memcpy(h, H.data(), sizeof h);
        hp = h;
    }
    AnalyticSolution s[8];
    seeds(k.arm(), R, p, static_cast<SeedKind>(seed), hp, s);
    auto q = empty<double>({8, 6});
    auto exc = empty<double>({8});
    auto sing = empty<bool>({8});
    for (int b = 0; b < 8; ++b) {
        std::memcpy(q.data() + 6 * b, s[b].q, sizeof(double) * 6);
        exc.data()[b] = s[b].excess;
        sing.data()[b] = s[b].singular;
    }
    return nb::make_tuple(q, exc, sing);
}

// Newton from each start (K, 6) towards one target pose.
nb::tuple newton_many(const Kernel& k, In Q0, In T, double tol, int max_iter) {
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
    return nb::make_tuple(q, it, pe, oe);
}

// One pose: the tuple solve_pose's result unpacks into (see offsetik/solver.py).
nb::tuple pose_tuple(const PoseResult& r) {
    auto vec = [](const double* x) { return nb::make_tuple(x[0], x[1], x[2], x[3], x[4], x[5]); };
    auto att = [&](const Attempt& a) -> nb::object {
        if (!a.valid) return nb::none();
        return nb::make_tuple(a.err, vec(a.q), a.iterations, a.pe, a.oe, a.branch);
    };
    return nb::make_tuple(static_cast<int>(r.status), vec(r.q), r.iterations, r.pe, r.oe, r.branch,
                          static_cast<int>(r.reason), r.singular, att(r.best), att(r.near),
                          nb::make_tuple(r.warm_converged, vec(r.warm_q), r.warm_dist, r.warm_viol, r.warm_smin));
}

nb::tuple ik_one(const Kernel& k, In T, nb::object q_ref, double tol, int max_iter, int seed, bool nearest) {
    check_shape(T, {4, 4}, "pose");
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    double qr[6];
    const double* qp = nullptr;
    if (!q_ref.is_none()) {
        In Qr = nb::cast<In>(q_ref);
        check_shape(Qr, {6}, "q_ref");
        std::memcpy(qr, Qr.data(), sizeof qr);
        qp = qr;
    }
    PoseResult r;
    solve_pose(k.arm(), R, p, qp, options(tol, max_iter, seed, nearest), r);
    return pose_tuple(r);
}

// Many poses (N, 4, 4), optional q_ref (N, 6): the first stage of ik for each, in C++ with
// the GIL released.  Returns arrays; poses with status 1 need the complete search.
nb::dict ik_many(const Kernel& k, In T, nb::object q_ref, double tol, int max_iter, int seed, bool nearest) {
    check_shape(T, {-1, 4, 4}, "poses");
    const size_t n = T.shape(0);
    const double* qr = nullptr;
    In Qr;
    if (!q_ref.is_none()) {
        Qr = nb::cast<In>(q_ref);
        check_shape(Qr, {static_cast<long>(n), 6}, "q_ref");
        qr = Qr.data();
    }
    auto status = empty<int8_t>({n});
    auto q = empty<double>({n, 6});
    auto it = empty<int>({n});
    auto pe = empty<double>({n});
    auto oe = empty<double>({n});
    auto branch = empty<int8_t>({n});
    auto reason = empty<int8_t>({n});
    auto singular = empty<bool>({n});
    const SolveOptions opt = options(tol, max_iter, seed, nearest);
    {
        nb::gil_scoped_release release;
        const ArmConstants& arm = k.arm();
        for (size_t i = 0; i < n; ++i) {
            Mat3 R;
            Vec3 p;
            to_pose(T.data() + 16 * i, R, p);
            PoseResult r;
            solve_pose(arm, R, p, qr ? qr + 6 * i : nullptr, opt, r);
            status.data()[i] = static_cast<int8_t>(r.status);
            std::memcpy(q.data() + 6 * i, r.q, sizeof r.q);
            it.data()[i] = r.iterations;
            pe.data()[i] = r.pe;
            oe.data()[i] = r.oe;
            branch.data()[i] = static_cast<int8_t>(r.branch);
            reason.data()[i] = static_cast<int8_t>(r.reason);
            singular.data()[i] = r.singular;
        }
    }
    nb::dict d;
    d["status"] = status;
    d["q"] = q;
    d["iterations"] = it;
    d["position_error"] = pe;
    d["orientation_error"] = oe;
    d["branch"] = branch;
    d["reason"] = reason;
    d["singular"] = singular;
    return d;
}


// ============================================================================ θ6 scan
// (offset wrists; the port of exhaustive.py's OffsetScan, for tests and comparisons)

// optional (n,) array argument into buf (nullptr for None)
const double* opt_array(nb::object o, long n, const char* name, double* buf) {
    if (o.is_none()) return nullptr;
    In a = nb::cast<In>(o);
    check_shape(a, {n}, name);
    std::memcpy(buf, a.data(), sizeof(double) * static_cast<size_t>(n));
    return buf;
}

nb::object scan_result(const ScanWork& w, bool ok) {
    if (!ok) return nb::none();
    nb::list cands;
    for (const Candidate& c : w.cand) cands.append(nb::make_tuple(c.t6, c.branch, c.family, c.bracket));
    return nb::make_tuple(cands, w.min_excess, w.families, w.unreachable, w.known_found);
}

bool run_scan(const Kernel& k, In T, nb::object hint6, nb::object window, nb::object known, nb::object ref) {
    check_shape(T, {4, 4}, "pose");
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    double h = 0.0, win[2], kn[6], rf[6];
    const double* hp = nullptr;
    if (!hint6.is_none()) {
        h = nb::cast<double>(hint6);
        hp = &h;
    }
    const double* wp = opt_array(window, 2, "window", win);
    const double* kp = opt_array(known, 6, "known", kn);
    const double* rp = opt_array(ref, 6, "ref", rf);
    return k.scan().candidates(R, p, hp, wp, kp, rp, k.scan_work());
}

// None (the window holds a family) or (candidates [(t6, branch, family, bracket)], min_excess,
// families, unreachable, known_found)
nb::object scan_candidates(const Kernel& k, In T, nb::object hint6, nb::object window, nb::object known,
                           nb::object ref) {
    const bool ok = run_scan(k, T, hint6, window, known, ref);
    return scan_result(k.scan_work(), ok);
}

// candidates, then refine(indices): (the candidates tuple or None, refined t6 (m,))
nb::tuple scan_candidates_refined(const Kernel& k, In T, nb::object hint6, nb::object window, nb::object known,
                                  nb::object ref, nb::ndarray<const int, nb::ndim<1>, nb::c_contig, nb::device::cpu> idx) {
    const bool ok = run_scan(k, T, hint6, window, known, ref);
    const size_t m = idx.shape(0);
    auto t6 = empty<double>({m});
    if (ok) k.scan().refine(k.scan_work(), idx.data(), static_cast<int>(m), t6.data());
    return nb::make_tuple(scan_result(k.scan_work(), ok), t6);
}

// (q (n, 6), excess (n,)) of roots t6 (n,) on branches (n,)
nb::tuple scan_joint_angles(const Kernel& k, In T, In t6, nb::ndarray<const int, nb::ndim<1>, nb::c_contig, nb::device::cpu> branch) {
    check_shape(T, {4, 4}, "pose");
    check_shape(t6, {-1}, "t6");
    const size_t n = t6.shape(0);
    if (branch.shape(0) != n) throw std::invalid_argument("kernel: t6 and branch differ in length");
    Mat3 R;
    Vec3 p;
    to_pose(T.data(), R, p);
    auto q = empty<double>({n, 6});
    auto exc = empty<double>({n});
    k.scan().joint_angles(R, p, t6.data(), branch.data(), static_cast<int>(n), q.data(), exc.data());
    return nb::make_tuple(q, exc);
}

// Median over the poses (N, 4, 4) of the time (seconds) of one full-turn candidates() call
// (each pose's mean over `repeats` calls; no Python in the loop, the workspace warm)
double scan_time(const Kernel& k, In T, int repeats) {
    check_shape(T, {-1, 4, 4}, "poses");
    const size_t n = T.shape(0);
    if (n == 0 || repeats < 1) return 0.0;
    std::vector<double> times(n);
    const Scan& scan = k.scan();
    ScanWork& w = k.scan_work();
    for (size_t i = 0; i < n; ++i) {
        Mat3 R;
        Vec3 p;
        to_pose(T.data() + 16 * i, R, p);
        scan.candidates(R, p, nullptr, nullptr, nullptr, nullptr, w);  // warm
        const auto t0 = std::chrono::steady_clock::now();
        for (int r = 0; r < repeats; ++r) scan.candidates(R, p, nullptr, nullptr, nullptr, nullptr, w);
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

nb::dict constants() {
    namespace c = offsetik::config;
    nb::dict d;
    d["MAX_STEP"] = c::MAX_STEP;
    d["RCOND_MIN"] = c::RCOND_MIN;
    d["CHECK_STEP"] = c::CHECK_STEP;
    d["DAMPING"] = c::DAMPING;
    d["SUB_EPS"] = c::SUB_EPS;
    d["PARALLEL"] = c::PARALLEL;
    d["WRIST_SINGULAR"] = c::WRIST_SINGULAR;
    d["EXACT_REFINE"] = c::EXACT_REFINE;
    d["NEAR_SOLUTION"] = c::NEAR_SOLUTION;
    d["DEDUP_TOL"] = c::DEDUP_TOL;
    d["LIMIT_TOL"] = c::LIMIT_TOL;
    d["COLD_TRIES"] = c::COLD_TRIES;
    d["COLD_ITER"] = c::COLD_ITER;
    d["SINGULAR_SIGMA"] = c::SINGULAR_SIGMA;
    d["WARM_RADIUS"] = c::WARM_RADIUS;
    d["GRID"] = c::GRID;
    d["QUICK_ITERS"] = c::QUICK_ITERS;
    d["REFINE_ITERS"] = c::REFINE_ITERS;
    d["MIN_ITERS"] = c::MIN_ITERS;
    d["ROOT_TOL"] = c::ROOT_TOL;
    d["MERGE_F"] = c::MERGE_F;
    d["ARC_ITERS"] = c::ARC_ITERS;
    d["ARC_SUB"] = c::ARC_SUB;
    d["MERGE_ITERS"] = c::MERGE_ITERS;
    d["MIN_MARGIN"] = c::MIN_MARGIN;
    d["TOUCH_TOL"] = c::TOUCH_TOL;
    d["FAMILY_TOL"] = c::FAMILY_TOL;
    d["FAMILY_MIN"] = c::FAMILY_MIN;
    d["TOUCH_EXC"] = c::TOUCH_EXC;
    d["FAR_MARGIN"] = c::FAR_MARGIN;
    d["FAR_SPREAD"] = c::FAR_SPREAD;
    return d;
}

void raise_named(const char* cls, const char* msg) {
    nb::object err = nb::module_::import_("offsetik.errors").attr(cls);
    PyErr_SetString(err.ptr(), msg);
}

}  // namespace

NB_MODULE(_core, m) {
    m.doc() = "offsetik's compiled kernel (private: use the offsetik package).";
    nb::register_exception_translator([](const std::exception_ptr& p, void*) {
        try {
            std::rethrow_exception(p);
        } catch (const GeometryError& e) {
            raise_named("UnsupportedGeometryError", e.what);
        } catch (const std::bad_alloc&) {
            PyErr_NoMemory();
        } catch (const std::exception& e) {
            raise_named("KernelError", e.what());
        }
    });
    nb::class_<Kernel>(m, "Kernel")
        .def(nb::init<In, In, In, In, int, In, In, double>(), "screws"_a, "home"_a, "lower"_a, "upper"_a,
             "kind"_a, "center"_a, "shifts"_a, "hess_bound"_a);
    m.def("fk_many", &fk_many, "kernel"_a, "q"_a, "jacobian"_a = false);
    m.def("seeds", &seeds_of, "kernel"_a, "pose"_a, "seed"_a, "hint"_a.none() = nb::none());
    m.def("newton_many", &newton_many, "kernel"_a, "q0"_a, "pose"_a, "tol"_a, "max_iter"_a);
    m.def("ik_one", &ik_one, "kernel"_a, "pose"_a, "q_ref"_a.none(), "tol"_a, "max_iter"_a, "seed"_a, "nearest"_a);
    m.def("ik_many", &ik_many, "kernel"_a, "poses"_a, "q_ref"_a.none(), "tol"_a, "max_iter"_a, "seed"_a, "nearest"_a);
    m.def("sigma_min", &sigma_min, "kernel"_a, "q"_a);
    m.def("constants", &constants);
    // θ6 scan
    m.def("scan_candidates", &scan_candidates, "kernel"_a, "pose"_a, "hint6"_a.none() = nb::none(),
          "window"_a.none() = nb::none(), "known"_a.none() = nb::none(), "ref"_a.none() = nb::none());
    m.def("scan_candidates_refined", &scan_candidates_refined, "kernel"_a, "pose"_a, "hint6"_a.none() = nb::none(),
          "window"_a.none() = nb::none(), "known"_a.none() = nb::none(), "ref"_a.none() = nb::none(),
          "indices"_a);
    m.def("scan_joint_angles", &scan_joint_angles, "kernel"_a, "pose"_a, "t6"_a, "branch"_a);
    m.def("scan_time", &scan_time, "kernel"_a, "poses"_a, "repeats"_a = 1);
}
