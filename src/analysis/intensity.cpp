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
    for (std::size_t f = 0; f < frames; ++f) {
        const auto c = static_cast<std::ptrdiff_t>(std::llround(out.time_at(f) * rate));
        const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(0, c - half);
        const std::ptrdiff_t hi = std::min<std::ptrdiff_t>(n - 1, c + half);
        double e = 0.0, ws = 0.0;
        for (std::ptrdiff_t i = lo; i <= hi; ++i) {
            const double wi = w[static_cast<std::size_t>(i - c + half)];
            e += wi * static_cast<double>(x[i]) * x[i];
            ws += wi;
        }
        const double mean = ws > 0.0 ? e / ws : 0.0;
        out.values[f] = static_cast<float>(std::max(-150.0, 10.0 * std::log10(std::max(mean, 1e-15))));
    }
    return out;
}

}  // namespace promanim::analysis
