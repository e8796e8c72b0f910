#include "offsetik/model.hpp"

#include <algorithm>
#include <cstdio>

#include "offsetik/config.hpp"
#include "offsetik/selftest.hpp"

namespace offsetik {

Model::Model(const double* screws, const double* home, const double* lower, const double* upper, int wrist_kind,
             const double* center, const double* shifts, double hess_bound)
    : arm_(screws, home, lower, upper, wrist_kind, center, shifts, hess_bound) {
    if (has_seeds() && arm_.kind == WristKind::Spherical) {
        kind_ = SolverKind::Spherical;
    } else if (has_seeds() && arm_.kind == WristKind::Offset) {
        kind_ = SolverKind::Offset;
        scan_ = std::make_unique<Scan>(arm_);
        auto tp = std::make_unique<ThreeParallel>(arm_);
        if (tp->ok()) three_parallel_ = std::move(tp);
    } else {
        auto pieper = std::make_unique<Pieper>(arm_, config::PIEPER_MEET_TOL);
        if (pieper->ok()) {
            pieper_ = std::move(pieper);
            kind_ = SolverKind::Pieper;
            return;
        }
        general_ = std::make_unique<General>(arm_);
        kind_ = general_->ok() ? SolverKind::General : SolverKind::Numeric;
        if (kind_ == SolverKind::Numeric) {
            general_.reset();
            // the middle of the limits, then uniform draws within them (each range cut to one
            // turn about its middle), from a fixed generator: the same poses, the same answers
            const int n = config::NUMERIC_STARTS + config::NUMERIC_RETRY_STARTS;
            numeric_starts_.resize(6 * static_cast<size_t>(n));
            AngleStream gen{0x6e756d65726963ull};
            for (int k = 0; k < n; ++k)
                for (int i = 0; i < 6; ++i) {
                    const double lo = std::max(arm_.lower[i], arm_.mid[i] - kPi);
                    const double hi = std::min(arm_.upper[i], arm_.mid[i] + kPi);
                    const double u = (gen.next() + kPi) / kTwoPi;  // [0, 1)
                    numeric_starts_[6 * k + i] = k == 0 ? arm_.mid[i] : lo + (hi - lo) * u;
                }
        }
    }
}

int branch_code(Origin origin, int branch) {
    if (branch < 0) return 0;
    switch (origin) {
        case Origin::Virtual: return 1 + std::min(branch, 7);
        case Origin::Scan: return 9 + std::min(branch, 3);
        case Origin::General: return 13 + std::min(branch, 23);
        case Origin::Pieper: return 37 + std::min(branch, 15);
        case Origin::Numeric: return 53 + std::min(branch, 255);
        case Origin::Closed: return 309 + std::min(branch, 7);
    }
    return 0;
}

void branch_label(int code, char* buf) {
    if (code <= 0) std::snprintf(buf, 24, "q_ref");
    else if (code < 9) std::snprintf(buf, 24, "virtual:%d", code - 1);
    else if (code < 13) std::snprintf(buf, 24, "scan:%d", code - 9);
    else if (code < 37) std::snprintf(buf, 24, "general:%d", code - 13);
    else if (code < 53) std::snprintf(buf, 24, "pieper:%d", code - 37);
    else if (code < 309) std::snprintf(buf, 24, "numeric:%d", code - 53);
    else std::snprintf(buf, 24, "closed:%d", code - 309);
}


}  // namespace offsetik
