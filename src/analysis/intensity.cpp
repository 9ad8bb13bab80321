// Section 2.1: the intensity contour of the band-passed signal with a long Gaussian window ("80 ms, to
// avoid shimmer" [16]). Praat's To Intensity uses a window of 3.2 / minimum pitch (80 ms for 40 Hz)
// whose effective Gaussian sigma is ~18 ms; that is the default. Values are dBFS of the mean power.
#include <algorithm>
#include <cmath>

#include "analysis/analysis_internal.hpp"

namespace promanim::analysis {

Contour gaussian_intensity_db(const std::vector<float>& x, double rate, const IntensityParams& p) {
    Contour out;
    out.step_s = p.hop_ms / 1000.0;
    if (x.empty() || rate <= 0.0) return out;
    const double sigma = p.sigma_ms / 1000.0 * rate;  // samples
    const auto half = std::max<std::ptrdiff_t>(1, static_cast<std::ptrdiff_t>(std::ceil(3.0 * sigma)));
    std::vector<double> w(static_cast<std::size_t>(2 * half + 1));
    for (std::ptrdiff_t k = -half; k <= half; ++k)
        w[static_cast<std::size_t>(k + half)] = std::exp(-0.5 * static_cast<double>(k * k) / (sigma * sigma));
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    const auto frames = static_cast<std::size_t>(std::floor(static_cast<double>(n - 1) / rate / out.step_s)) + 1;
    out.values.resize(frames);
    auto level_db = [](double e, double ws) {
        const double mean = ws > 0.0 ? e / ws : 0.0;
        return static_cast<float>(std::max(-150.0, 10.0 * std::log10(std::max(mean, 1e-15))));
    };
    auto centre_of = [&](std::size_t f) { return static_cast<std::ptrdiff_t>(std::llround(out.time_at(f) * rate)); };
    // Frames whose window lies inside the signal all have the same weight sum (the same additions in
    // the same order), so it is summed once; their energies go four frames at a time, one per vector
    // lane, each lane summing in the scalar order (the same bits as one frame at a time).
    double ws_full = 0.0;
    for (double wi : w) ws_full += wi;
    typedef double Lanes __attribute__((vector_size(32)));
    std::size_t f = 0;
    while (f < frames) {
        const std::ptrdiff_t c = centre_of(f);
        bool inside4 = f + 4 <= frames && c - half >= 0;
        std::ptrdiff_t cs[4] = {c, 0, 0, 0};
        for (std::size_t l = 1; inside4 && l < 4; ++l) cs[l] = centre_of(f + l);
        inside4 = inside4 && cs[3] + half <= n - 1;
        if (inside4) {
            Lanes e{};
            for (std::ptrdiff_t k = -half; k <= half; ++k) {
                const double wi = w[static_cast<std::size_t>(k + half)];
                const Lanes xi{x[cs[0] + k], x[cs[1] + k], x[cs[2] + k], x[cs[3] + k]};
                e += wi * xi * xi;
            }
            for (std::size_t l = 0; l < 4; ++l) out.values[f + l] = level_db(e[l], ws_full);
            f += 4;
            continue;
        }
        const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(0, c - half);
        const std::ptrdiff_t hi = std::min<std::ptrdiff_t>(n - 1, c + half);
        double e = 0.0, ws = 0.0;
        for (std::ptrdiff_t i = lo; i <= hi; ++i) {
            const double wi = w[static_cast<std::size_t>(i - c + half)];
            e += wi * static_cast<double>(x[i]) * x[i];
            ws += wi;
        }
        out.values[f] = level_db(e, ws);
        ++f;
    }
    return out;
}

}  // namespace promanim::analysis
