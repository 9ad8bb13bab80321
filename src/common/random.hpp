// Reproducible randomness. One generator per concern (blinks, gaze, clip choice...), each seeded from
// the run's seed and the concern's name, so adding a gaze point never reshuffles the blinks.
// std::mt19937_64 is specified bit for bit by the standard, the *_distribution classes are not:
// every mapping from raw 64-bit draws to numbers is done here, so output is the same on every compiler.
#pragma once

#include <cstdint>
#include <random>
#include <string_view>

namespace promanim {

class Random {
public:
    Random(std::uint64_t seed, std::string_view concern);

    std::uint64_t next_u64() { return engine_(); }
    // Uniform in [0, 1) with 53 random bits.
    double uniform();
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    // Standard normal by Box-Muller on our own uniforms.
    double normal();
    // Uniform integer in [0, n) without modulo bias; n > 0.
    std::uint64_t below(std::uint64_t n);

private:
    std::mt19937_64 engine_;
};

}  // namespace promanim
