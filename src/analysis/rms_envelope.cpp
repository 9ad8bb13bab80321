// The "audio float" of section 5.4: the paper drives the jaw from the input amplitude (Python's
// audioop.rms per block). We take a centred RMS window per hop, in dBFS, so later stages can gate and
// normalise it relative to the file's own level.
#include <algorithm>
#include <cmath>

#include "promanim/analysis.hpp"

namespace promanim {

Contour rms_envelope_db(const Audio& audio, const EnvelopeParams& params) {
    Contour out;
    out.step_s = params.hop_ms / 1000.0;
    out.start_s = 0.0;
    if (audio.samples.empty() || audio.sample_rate_hz <= 0) return out;

    const double rate = audio.sample_rate_hz;
    const auto n = static_cast<std::int64_t>(audio.samples.size());
    const auto half = std::max<std::int64_t>(1, std::llround(params.window_ms / 2000.0 * rate));
    // One frame per hop from t=0 to the last sample inclusive, so the envelope covers the whole file.
    const auto frames = static_cast<std::size_t>(std::floor(audio.duration_s() / out.step_s)) + 1;
    out.values.resize(frames);

    // Each window is summed directly (about 3 samples per sample at the defaults): no prefix array, so
    // memory stays at one float per hop even for hours of audio. A window inside the signal is summed
    // in eight interleaved partial sums held in SSE registers (a fixed order per window, so the bits
    // do not depend on the machine); windows at the ends in order.
    auto level_db = [](double energy) {
        return static_cast<float>(std::max(-120.0, 10.0 * std::log10(std::max(energy, 1e-12))));
    };
    auto centre_of = [&](std::size_t f) { return static_cast<std::int64_t>(std::llround(out.time_at(f) * rate)); };
    typedef double Pair __attribute__((vector_size(16)));
    auto pair = [](const float* p) { return Pair{static_cast<double>(p[0]), static_cast<double>(p[1])}; };
    const float* s = audio.samples.data();
    const std::int64_t len = 2 * half;
    std::size_t f = 0;
    while (f < frames) {
        const std::int64_t centre = centre_of(f);
        if (centre - half >= 0 && centre + half <= n) {
            const float* p = s + (centre - half);
            Pair e0{}, e1{}, e2{}, e3{};
            std::int64_t i = 0;
            for (; i + 8 <= len; i += 8) {
                const Pair v0 = pair(p + i), v1 = pair(p + i + 2), v2 = pair(p + i + 4), v3 = pair(p + i + 6);
                e0 += v0 * v0;
                e1 += v1 * v1;
                e2 += v2 * v2;
                e3 += v3 * v3;
            }
            const Pair e4 = (e0 + e1) + (e2 + e3);
            double energy = e4[0] + e4[1];
            for (; i < len; ++i) energy += static_cast<double>(p[i]) * p[i];
            out.values[f] = level_db(energy / static_cast<double>(len));
            ++f;
            continue;
        }
        const std::int64_t lo = std::clamp<std::int64_t>(centre - half, 0, n);
        const std::int64_t hi = std::clamp<std::int64_t>(centre + half, 0, n);
        double energy = 0.0;
        for (std::int64_t i = lo; i < hi; ++i) energy += static_cast<double>(audio.samples[i]) * audio.samples[i];
        if (hi > lo) energy /= static_cast<double>(hi - lo);
        out.values[f] = level_db(energy);
        ++f;
    }
    return out;
}

}  // namespace promanim
