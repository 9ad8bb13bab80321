// Section 2.1: the intensity contour of the band-passed signal with a long Gaussian window ("80 ms, to
// avoid shimmer" [16]). Praat's To Intensity uses a window of 3.2 / minimum pitch (80 ms for 40 Hz)
// whose effective Gaussian sigma is ~18 ms; that is the default. Values are dBFS of the mean power.
#include <algorithm>
#include <cmath>
#include <cstring>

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
    // x[i - x_base] is signal sample i. A frame whose window lies inside the signal is a dot product
    // of the window with the squared samples, in eight interleaved partial sums over contiguous
    // memory (a fixed order per frame, so the bits do not depend on where a run starts); frames at
    // the ends sum their part of the window in order.
    auto at = [&](std::ptrdiff_t i) { return static_cast<double>(x[i - x_base]); };
    typedef double Pair __attribute__((vector_size(16)));  // one SSE register: no spills
    const std::ptrdiff_t half = half_, taps = 2 * half_ + 1;
    std::vector<double> squares;  // squares[j] = sample (sq_base + j) squared
    std::ptrdiff_t sq_base = 0;
    if (f_begin < f_end) {
        sq_base = std::max<std::ptrdiff_t>(0, centre(f_begin) - half);
        const std::ptrdiff_t sq_end = std::min<std::ptrdiff_t>(n_, centre(f_end - 1) + half + 1);
        squares.resize(static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, sq_end - sq_base)));
        for (std::size_t j = 0; j < squares.size(); ++j) {
            const double v = at(sq_base + static_cast<std::ptrdiff_t>(j));
            squares[j] = v * v;
        }
    }
    auto load = [](const double* p) {
        Pair v;
        std::memcpy(&v, p, sizeof v);
        return v;
    };
    std::size_t f = f_begin;
    while (f < f_end) {
        const std::ptrdiff_t c = centre(f);
        if (c - half >= 0 && c + half <= n_ - 1) {
            const double* sq = squares.data() + (c - half - sq_base);
            const double* w = w_.data();
            Pair e0{}, e1{}, e2{}, e3{};
            std::ptrdiff_t k = 0;
            for (; k + 8 <= taps; k += 8) {
                e0 += load(w + k) * load(sq + k);
                e1 += load(w + k + 2) * load(sq + k + 2);
                e2 += load(w + k + 4) * load(sq + k + 4);
                e3 += load(w + k + 6) * load(sq + k + 6);
            }
            const Pair e4 = (e0 + e1) + (e2 + e3);
            double e = e4[0] + e4[1];
            for (; k < taps; ++k) e += w[k] * sq[k];
            out[f - f_begin] = level_db(e, ws_full_);
            ++f;
            continue;
        }
        const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(0, c - half);
        const std::ptrdiff_t hi = std::min<std::ptrdiff_t>(n_ - 1, c + half);
        double e = 0.0, ws = 0.0;
        for (std::ptrdiff_t i = lo; i <= hi; ++i) {
            const double wi = w_[static_cast<std::size_t>(i - c + half)];
            e += wi * (at(i) * at(i));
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
