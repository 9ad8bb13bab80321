// Section 2.1: the intensity contour of the band-passed signal with a long Gaussian window ("80 ms, to
// avoid shimmer" [16]). Praat's To Intensity uses a window of 3.2 / minimum pitch (80 ms for 40 Hz)
// whose effective Gaussian sigma is ~18 ms; that is the default. Values are dBFS of the mean power.
#include <algorithm>
#include <cmath>

#include "analysis/analysis_internal.hpp"

namespace promanim::analysis {

GaussianIntensity::GaussianIntensity(double rate, std::size_t n, const IntensityParams& p)
    : rate_(rate), n_(static_cast<std::ptrdiff_t>(n)), step_s_(p.hop_ms / 1000.0) {
    if (n == 0 || rate <= 0.0) return;
    const double sigma = p.sigma_ms / 1000.0 * rate;  // samples
    half_ = std::max<std::ptrdiff_t>(1, static_cast<std::ptrdiff_t>(std::ceil(3.0 * sigma)));
    w_.resize(static_cast<std::size_t>(2 * half_ + 1));
    for (std::ptrdiff_t k = -half_; k <= half_; ++k)
        w_[static_cast<std::size_t>(k + half_)] = std::exp(-0.5 * static_cast<double>(k * k) / (sigma * sigma));
    frames_ = static_cast<std::size_t>(std::floor(static_cast<double>(n_ - 1) / rate / step_s_)) + 1;
    // Frames whose window lies inside the signal all have the same weight sum (the same additions in
    // the same order), so it is summed once.
    for (double wi : w_) ws_full_ += wi;
}

std::ptrdiff_t GaussianIntensity::centre(std::size_t f) const {
    return static_cast<std::ptrdiff_t>(std::llround((0.0 + static_cast<double>(f) * step_s_) * rate_));
}

void GaussianIntensity::run(const float* x, std::ptrdiff_t x_base, std::size_t f_begin, std::size_t f_end, float* out) const {
    auto level_db = [](double e, double ws) {
        const double mean = ws > 0.0 ? e / ws : 0.0;
        return static_cast<float>(std::max(-150.0, 10.0 * std::log10(std::max(mean, 1e-15))));
    };
    // x[i - x_base] is signal sample i. Energies go four frames at a time, one per vector lane, each
    // lane summing in the scalar order (the same bits as one frame at a time, wherever a run starts).
    auto at = [&](std::ptrdiff_t i) { return static_cast<double>(x[i - x_base]); };
    typedef double Lanes __attribute__((vector_size(32)));
    const std::ptrdiff_t half = half_;
    std::size_t f = f_begin;
    while (f < f_end) {
        const std::ptrdiff_t c = centre(f);
        bool inside4 = f + 4 <= f_end && c - half >= 0;
        std::ptrdiff_t cs[4] = {c, 0, 0, 0};
        for (std::size_t l = 1; inside4 && l < 4; ++l) cs[l] = centre(f + l);
        inside4 = inside4 && cs[3] + half <= n_ - 1;
        if (inside4) {
            Lanes e{};
            for (std::ptrdiff_t k = -half; k <= half; ++k) {
                const double wi = w_[static_cast<std::size_t>(k + half)];
                const Lanes xi{at(cs[0] + k), at(cs[1] + k), at(cs[2] + k), at(cs[3] + k)};
                e += wi * xi * xi;
            }
            for (std::size_t l = 0; l < 4; ++l) out[f - f_begin + l] = level_db(e[l], ws_full_);
            f += 4;
            continue;
        }
        const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(0, c - half);
        const std::ptrdiff_t hi = std::min<std::ptrdiff_t>(n_ - 1, c + half);
        double e = 0.0, ws = 0.0;
        for (std::ptrdiff_t i = lo; i <= hi; ++i) {
            const double wi = w_[static_cast<std::size_t>(i - c + half)];
            e += wi * at(i) * at(i);
            ws += wi;
        }
        out[f - f_begin] = level_db(e, ws);
        ++f;
    }
}

Contour gaussian_intensity_db(const std::vector<float>& x, double rate, const IntensityParams& p) {
    const GaussianIntensity g(rate, x.size(), p);
    Contour out;
    out.step_s = g.step_s();
    out.values.resize(g.frames());
    g.run(x.data(), 0, 0, g.frames(), out.values.data());
    return out;
}

}  // namespace promanim::analysis
