// The load-time self-test of a complete method (general.cpp, pieper.cpp): configurations
// drawn over the whole torus by a fixed generator, their poses by the arm's FK, and whether
// Newton on the arm from one of the method's candidates lands on the configuration again.
#pragma once

#include <cstdint>

#include "offsetik/arm.hpp"
#include "offsetik/newton.hpp"

namespace offsetik {

// splitmix64: a fixed stream of angles uniform in [−π, π)
struct AngleStream {
    std::uint64_t s;
    double next() {
        std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        z ^= z >> 31;
        return -kPi + kTwoPi * (static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0));
    }
};

// How many of `tests` configurations (drawn from `seed`) are recovered: candidates(R, p)
// returns how many candidates the method gives for the pose, q_of(i) the i-th of them.
template <class Fn, class Q>
int self_test_recovered(const ArmConstants& arm, int tests, std::uint64_t seed, Fn candidates, Q q_of) {
    AngleStream gen{seed};
    int found = 0;
    for (int t = 0; t < tests; ++t) {
        double q[6];
        for (double& x : q) x = gen.next();
        Mat3 R;
        Vec3 p;
        fk(arm, q, R, p);
        const int n = candidates(R, p);
        bool hit = false;
        for (int i = 0; i < n && !hit; ++i) {
            const NewtonResult r = newton(arm, q_of(i), R, p, 1e-10, 30);
            hit = r.err() < 1e-10 && max_angle_diff(r.q, q) < 1e-6;
        }
        found += hit;
    }
    return found;
}

}  // namespace offsetik
