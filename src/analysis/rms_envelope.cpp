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
    // memory stays at one float per hop even for hours of audio. Windows that lie inside the signal go
    // four at a time, one per vector lane, each lane summing in the scalar order (the same bits).
    auto level_db = [](double energy) {
        return static_cast<float>(std::max(-120.0, 10.0 * std::log10(std::max(energy, 1e-12))));
    };
    auto centre_of = [&](std::size_t f) { return static_cast<std::int64_t>(std::llround(out.time_at(f) * rate)); };
    typedef double Lanes __attribute__((vector_size(32)));
    const float* s = audio.samples.data();
    std::size_t f = 0;
    while (f < frames) {
        const std::int64_t centre = centre_of(f);
        if (f + 4 <= frames && centre - half >= 0 && centre_of(f + 3) + half <= n) {
            std::int64_t lo[4];
            for (std::size_t l = 0; l < 4; ++l) lo[l] = centre_of(f + l) - half;
            Lanes energy{};
            for (std::int64_t i = 0; i < 2 * half; ++i) {
                const Lanes v{s[lo[0] + i], s[lo[1] + i], s[lo[2] + i], s[lo[3] + i]};
                energy += v * v;
            }
            for (std::size_t l = 0; l < 4; ++l) out.values[f + l] = level_db(energy[l] / static_cast<double>(2 * half));
            f += 4;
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
