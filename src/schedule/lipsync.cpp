// Section 5.4, lip synchronisation from amplitude. The paper drives the jaw from audioop's RMS and
// smooths the curve with Maya's filterCurve to remove jitter; here:
//   1. level relative to the file's loud speech (95th percentile of the envelope), so a quiet
//      recording opens the mouth as wide as a loud one, but never below an absolute silence floor;
//   2. linear map of [gate, gate + range] dB onto openness [0, 1];
//   3. zero-phase Gaussian smoothing (offline, so no lag between sound and mouth);
//   4. a deadband that snaps tiny values to exactly 0, so the jaw is fully closed in silence.
#include <algorithm>
#include <cmath>

#include "promanim/schedule.hpp"

namespace promanim {

namespace {

float percentile(std::vector<float> values, double q) {
    if (values.empty()) return 0.0f;
    const auto k = static_cast<std::size_t>(std::floor(q * static_cast<double>(values.size() - 1)));
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
    return values[k];
}

std::vector<float> gaussian_smooth(const std::vector<float>& x, double sigma_frames) {
    if (sigma_frames < 0.5 || x.size() < 2) return x;
    const auto radius = static_cast<std::ptrdiff_t>(std::ceil(3.0 * sigma_frames));
    std::vector<double> kernel(static_cast<std::size_t>(2 * radius + 1));
    for (std::ptrdiff_t k = -radius; k <= radius; ++k)
        kernel[static_cast<std::size_t>(k + radius)] = std::exp(-0.5 * static_cast<double>(k * k) / (sigma_frames * sigma_frames));
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    std::vector<float> y(x.size());
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        // Renormalise at the edges instead of padding: padding with zeros would pull the first and
        // last frames towards closed, padding with copies would invent sound.
        double sum = 0.0, weight = 0.0;
        for (std::ptrdiff_t k = std::max(-radius, -i); k <= std::min(radius, n - 1 - i); ++k) {
            const double w = kernel[static_cast<std::size_t>(k + radius)];
            sum += w * x[static_cast<std::size_t>(i + k)];
            weight += w;
        }
        y[static_cast<std::size_t>(i)] = static_cast<float>(sum / weight);
    }
    return y;
}

}  // namespace

Contour schedule_jaw(const SpeechAnalysis& analysis, const LipSyncParams& params) {
    Contour jaw;
    jaw.start_s = analysis.rms_db.start_s;
    jaw.step_s = analysis.rms_db.step_s;
    const std::vector<float>& level = analysis.rms_db.values;
    if (level.empty()) return jaw;

    const double loud = percentile(level, 0.95);
    // The absolute floor keeps a silent file (whose "loud speech" is silence) from opening the mouth.
    const double gate = std::max(loud + params.gate_db, params.silence_floor_db);
    std::vector<float> open(level.size());
    for (std::size_t i = 0; i < level.size(); ++i)
        open[i] = static_cast<float>(std::clamp((level[i] - gate) / params.range_db, 0.0, 1.0));

    open = gaussian_smooth(open, params.smoothing_ms / 1000.0 / jaw.step_s);

    const double floor = params.min_open;
    for (float& v : open) {
        // Rescale above the deadband so the curve stays continuous at the threshold.
        v = v <= floor ? 0.0f : static_cast<float>(std::clamp((v - floor) / (1.0 - floor), 0.0, 1.0));
    }
    jaw.values = std::move(open);
    return jaw;
}

}  // namespace promanim
