// An arm as the kernel solves it: its constants and the complete method of its geometry
// class, all built once at load time and read-only afterwards (shared by threads; every
// call brings its own workspace).
//
// The class is decided here, from the screw axes:
//   Spherical  joints 1-3 a shoulder with axes 2 and 3 parallel, axes 4, 5, 6 meeting:
//              the virtual-wrist closed form (every solution);
//   Offset     the same shoulder, axis 4 meeting 5 and 5 meeting 6 at another point: the
//              closed form made complete by the θ6 search (scan.hpp); with axes 2, 3, 4
//              parallel (the UR family) a closed form of its own (three_parallel.hpp),
//              the θ6 search only near its singularities;
//   Pieper     three consecutive axes meeting at either end (axes 4, 5, 6 or 1, 2, 3), joints
//              1-3 (or 4-6) of any geometry: the position quartic of pieper.hpp;
//   General    anything else: the algebraic elimination of general.hpp (every solution),
//              with the virtual-wrist seeds for the first stage of ik where they apply;
//   Numeric    a geometry on which no arrangement of the elimination passes its load-time
//              self-test: a multi-start Newton from fixed starts (not proven complete).
#pragma once

#include <memory>
#include <vector>

#include "offsetik/arm.hpp"
#include "offsetik/general.hpp"
#include "offsetik/pieper.hpp"
#include "offsetik/scan.hpp"
#include "offsetik/three_parallel.hpp"

namespace offsetik {

enum class SolverKind : int { Spherical = 0, Offset = 1, General = 2, Numeric = 3, Pieper = 4 };

// Where a solution came from: the θ6 scan's branch 0-3, the virtual-wrist seed 0-7, the
// general elimination's root 0-23, Pieper's candidate 0-15, the multi-start's start, or
// the three-parallel closed form's branch 0-7.
enum class Origin : int { Scan = 0, Virtual = 1, General = 2, Pieper = 3, Numeric = 4, Closed = 5 };

// The one table of branch labels: code 0 "q_ref" (Newton from the reference), 1-8
// "virtual:0-7", 9-12 "scan:0-3", 13-36 "general:0-23", 37-52 "pieper:0-15",
// 53-308 "numeric:0-255", 309-316 "closed:0-7".  branch < 0 means q_ref.
inline constexpr int kBranchCodes = 317;
int branch_code(Origin origin, int branch);
// The best (or nearly converged) attempt of a solve, for the failure diagnosis.
struct Attempt {
    bool valid = false;
    double err = 0.0;  // m + rad
    double q[6] = {0, 0, 0, 0, 0, 0};
    int iterations = 0;
    double pe = 0.0, oe = 0.0;
    int branch = -1;  // within its origin, or -1 for q_ref
    Origin origin = Origin::Virtual;
};

// the label of a code ("q_ref", "virtual:3", ...), into buf (at least 24 chars)
void branch_label(int code, char* buf);

class Model {
public:
    // screws: 6x6 row-major (rows v; ω), home 4x4 row-major, limits (rad), the wrist kind
    // read from the axes (0 spherical, 1 offset, 2 general), its centre and the virtual
    // wrist's shifts (3x3), and the bound on FK's second derivative (m + rad).
    Model(const double* screws, const double* home, const double* lower, const double* upper, int wrist_kind,
          const double* center, const double* shifts, double hess_bound);
    Model(const Model&) = delete;
    Model& operator=(const Model&) = delete;

    const ArmConstants& arm() const { return arm_; }
    SolverKind kind() const { return kind_; }
    const Scan* scan() const { return scan_.get(); }
    const General* general() const { return general_.get(); }
    const Pieper* pieper() const { return pieper_.get(); }
    // Offset arms with axes 2, 3, 4 parallel and 5, 6 meeting: their closed form (the scan
    // stays for poses near its singularities)
    const ThreeParallel* three_parallel() const { return three_parallel_.get(); }
    // Numeric: the multi-start's starts (NUMERIC_STARTS, then NUMERIC_RETRY_STARTS), rows of 6
    const double* numeric_starts() const { return numeric_starts_.data(); }
    // the analytic virtual-wrist seeds apply (joints 1-3 a shoulder with axes 2 ∥ 3)
    bool has_seeds() const { return arm_.unsupported.what == nullptr; }
    // every solution is found (Spherical, Offset, General)
    bool complete() const { return kind_ != SolverKind::Numeric; }

private:
    ArmConstants arm_;
    std::unique_ptr<const Scan> scan_;
    std::unique_ptr<const General> general_;
    std::unique_ptr<const Pieper> pieper_;
    std::unique_ptr<const ThreeParallel> three_parallel_;
    std::vector<double> numeric_starts_;
    SolverKind kind_ = SolverKind::Numeric;
};

}  // namespace offsetik
