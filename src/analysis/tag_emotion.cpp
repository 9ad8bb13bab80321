// The emotional dimensions of Figure 1 [20], as utterance-relative proxies in [-1, 1]. Each feature is
// a robust z-score against the utterance (median, 1.4826 * MAD; 0 when missing or without spread):
//   activation = tanh((z(peak intensity dB) + z(F0 mean, semitones) + z(F0 range max-min, st)) / 3)
//     (arousal raises loudness, pitch and pitch excursion);
//   evaluation = tanh((z(HNR) - z(jitter) - z(shimmer)) / 3)
//     (a clear, regular voice is heard as more positive than a rough or breathy one).
// These are documented heuristics, not a trained model: the scheduler uses them only relatively.
#include <cmath>
#include <functional>

#include "analysis/analysis_internal.hpp"

namespace promanim::analysis {

namespace {
std::vector<double> zscores(const std::vector<Vowel>& vs, const std::function<std::optional<double>(const Vowel&)>& get) {
    std::vector<double> vals;
    for (const auto& v : vs)
        if (auto x = get(v)) vals.push_back(*x);
    const Spread s = spread_of(vals, true);
    std::vector<double> z(vs.size(), 0.0);
    if (s.deviation <= 0.0) return z;
    for (std::size_t i = 0; i < vs.size(); ++i)
        if (auto x = get(vs[i])) z[i] = std::clamp((*x - s.centre) / s.deviation, -5.0, 5.0);
    return z;
}
std::optional<double> semitones(std::optional<double> hz) {
    if (!hz || *hz <= 0.0) return std::nullopt;
    return 12.0 * std::log2(*hz / 100.0);
}
}  // namespace

void tag_emotion(std::vector<Vowel>& vs) {
    const auto zi = zscores(vs, [](const Vowel& v) { return std::optional<double>(v.intensity_db); });
    const auto zf = zscores(vs, [](const Vowel& v) { return semitones(v.f0_mean_hz); });
    const auto zr = zscores(vs, [](const Vowel& v) -> std::optional<double> {
        if (!v.f0_min_hz || !v.f0_max_hz) return std::nullopt;
        return 12.0 * std::log2(*v.f0_max_hz / *v.f0_min_hz);
    });
    const auto zh = zscores(vs, [](const Vowel& v) { return v.hnr_db; });
    const auto zj = zscores(vs, [](const Vowel& v) { return v.jitter_local; });
    const auto zs = zscores(vs, [](const Vowel& v) { return v.shimmer_local; });
    for (std::size_t i = 0; i < vs.size(); ++i) {
        vs[i].activation = std::tanh((zi[i] + zf[i] + zr[i]) / 3.0);
        vs[i].evaluation = std::tanh((zh[i] - zj[i] - zs[i]) / 3.0);
    }
}

}  // namespace promanim::analysis
