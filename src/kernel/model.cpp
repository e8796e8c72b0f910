#include "offsetik/model.hpp"

#include <algorithm>
#include <cstdio>

#include "offsetik/config.hpp"

namespace offsetik {

Model::Model(const double* screws, const double* home, const double* lower, const double* upper, int wrist_kind,
             const double* center, const double* shifts, double hess_bound)
    : arm_(screws, home, lower, upper, wrist_kind, center, shifts, hess_bound) {
    if (has_seeds() && arm_.kind == WristKind::Spherical) {
        kind_ = SolverKind::Spherical;
    } else if (has_seeds() && arm_.kind == WristKind::Offset) {
        kind_ = SolverKind::Offset;
        scan_ = std::make_unique<Scan>(arm_);
    } else {
        auto pieper = std::make_unique<Pieper>(arm_, config::PIEPER_MEET_TOL);
        if (pieper->ok()) {
            pieper_ = std::move(pieper);
            kind_ = SolverKind::Pieper;
            return;
        }
        general_ = std::make_unique<General>(arm_);
        kind_ = general_->ok() ? SolverKind::General : SolverKind::Numeric;
    }
}

int branch_code(Origin origin, int branch) {
    if (branch < 0) return 0;
    switch (origin) {
        case Origin::Virtual: return 1 + std::min(branch, 7);
        case Origin::Scan: return 9 + std::min(branch, 3);
        case Origin::General: return 13 + std::min(branch, 23);
        case Origin::Pieper: return 37 + std::min(branch, 15);
    }
    return 0;
}

void branch_label(int code, char* buf) {
    if (code <= 0) std::snprintf(buf, 24, "q_ref");
    else if (code < 9) std::snprintf(buf, 24, "virtual:%d", code - 1);
    else if (code < 13) std::snprintf(buf, 24, "scan:%d", code - 9);
    else if (code < 37) std::snprintf(buf, 24, "general:%d", code - 13);
    else std::snprintf(buf, 24, "pieper:%d", code - 37);
}

void Model::require_complete() const {
    if (kind_ == SolverKind::Numeric)
        throw GeometryError{"no arrangement of the general 6R elimination passed its self-test on this arm's "
                            "geometry: ik and ik_all use a multi-start Newton, which may miss solutions"};
}

}  // namespace offsetik
