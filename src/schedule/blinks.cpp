// Section 5.2, spontaneous eye blinks. Intervals are measured onset to onset.
//   itype  (paper default): uniform from one blink length upwards. The paper quotes the range
//          "between one blink length and SEBR (0.5-2.4 seconds)" for 21.5 blinks/min, but a uniform
//          interval on [0.5, 60/21.5] s averages 1.64 s, i.e. about 36 blinks/min: the range and
//          the rate contradict each other. We keep the rate, which is what users tune: the upper
//          bound is 2 * 60/rate - d, so the mean interval is exactly 60/rate (0.5-5.08 s at the
//          defaults) and the realised rate matches rate_per_min.
//   normal: Gaussian around 60/rate with Doughty's normal-type spread (IEBI 5.1 +- 1.3 s, i.e. a
//          coefficient of variation of 0.25), clipped below at one blink length.
//   jtype:  mostly short intervals with occasional long ones: log-normal with mean 60/rate and
//          median 0.6 of it (sigma of the log ~1.01), clipped below at one blink length.
#include <algorithm>
#include <cmath>

#include "common/random.hpp"
#include "promanim/schedule.hpp"

namespace promanim {

namespace {

double next_interval(const BlinkParams& p, Random& rng) {
    const double mean = 60.0 / p.rate_per_min;
    const double shortest = p.duration_s;
    switch (p.interval) {
    case BlinkInterval::IType: return rng.uniform(shortest, std::max(shortest, 2.0 * mean - shortest));
    case BlinkInterval::Normal: return std::max(shortest, mean + 0.255 * mean * rng.normal());
    case BlinkInterval::JType: {
        const double median = 0.6 * mean;
        const double sigma = std::sqrt(2.0 * std::log(mean / median));
        return std::max(shortest, median * std::exp(sigma * rng.normal()));
    }
    }
    return mean;
}

}  // namespace

std::vector<BlinkEvent> schedule_blinks(double duration_s, const BlinkParams& params, std::uint64_t seed) {
    Random rng(seed, "blinks");
    std::vector<BlinkEvent> blinks;
    const double close = params.duration_s * params.close_fraction;
    const double open = params.duration_s - close;
    // The first blink comes a random share of one interval in, so clips do not all open with a blink.
    double start = rng.uniform() * next_interval(params, rng);
    while (start + params.duration_s <= duration_s) {
        blinks.push_back(BlinkEvent{start, close, open});
        start += std::max(next_interval(params, rng), params.duration_s);
    }
    return blinks;
}

}  // namespace promanim
