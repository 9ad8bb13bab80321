// Section 2.1: "a Hann bandpass filter centred around 750Hz to accentuate vowels ... whilst removing
// the higher fricative and plosive energy". Praat's "Filter (pass Hann band)" has a flat pass band with
// raised-cosine (Hann) edges of width `smoothing`; we sample that response and turn it into a
// linear-phase FIR (frequency sampling, Hann-windowed), applied by FFT overlap-add.
// The default band is 300-1000 Hz: close vowels (iy, ih, uw) have F1 below 500 Hz (issue 3).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "analysis/analysis_internal.hpp"

namespace promanim::analysis {

namespace {
double hann_band_response(double f, double lo, double hi, double w) {
    auto edge = [w](double d) {  // d: distance past the edge into the pass band, in Hz
        if (d <= -0.5 * w) return 0.0;
        if (d >= 0.5 * w) return 1.0;
        return 0.5 - 0.5 * std::cos(std::numbers::pi * (d / w + 0.5));
    };
    return edge(f - lo) * edge(hi - f);
}
}  // namespace

std::vector<float> design_hann_band(double rate, const VowelFilterParams& p) {
    const double w = std::max(1.0, p.smoothing_hz);
    // Length: a few times the inverse of the edge width, so the FIR resolves the Hann edges.
    auto half = static_cast<int>(std::ceil(2.0 * rate / w));
    half = std::clamp(half, 8, 4096);
    const int n = 2 * half + 1;
    std::vector<float> h(static_cast<std::size_t>(n));
    // h[k] = (1/rate) * integral of H(f) cos(2 pi f k / rate) df over [-rate/2, rate/2], numerically.
    const int bins = 4 * n;
    const double df = 0.5 * rate / bins;
    std::vector<double> resp(static_cast<std::size_t>(bins) + 1);
    for (int b = 0; b <= bins; ++b) resp[b] = hann_band_response(b * df, p.low_hz, p.high_hz, w);
    for (int k = -half; k <= half; ++k) {
        double acc = 0.0;
        for (int b = 0; b <= bins; ++b) {
            const double wt = (b == 0 || b == bins) ? 0.5 : 1.0;
            if (resp[b] == 0.0) continue;
            acc += wt * resp[b] * std::cos(2.0 * std::numbers::pi * b * df * k / rate);
        }
        const double win = 0.5 + 0.5 * std::cos(std::numbers::pi * k / (half + 1));
        h[static_cast<std::size_t>(k + half)] = static_cast<float>(2.0 * acc * df / rate * win);
    }
    return h;
}

std::vector<float> vowel_band_filter(const std::vector<float>& x, double rate, const VowelFilterParams& p) {
    return convolve_same(x, design_hann_band(rate, p));
}

}  // namespace promanim::analysis
