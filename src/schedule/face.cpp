// Section 5.1 eyebrows and section 5.4 mouth shapes, both allocated on vowels.
#include <algorithm>
#include <cmath>

#include "promanim/schedule.hpp"

namespace promanim {

namespace {

double semitones(double hz) { return 12.0 * std::log2(hz / 100.0); }

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
}

}  // namespace

std::string vowel_viseme(const Vowel& vowel) { return vowel_class(vowel); }

std::vector<BrowEvent> schedule_brows(const SpeechAnalysis& analysis, const BrowParams& p) {
    std::vector<BrowEvent> out;
    if (!p.enabled) return out;
    // For pitch-driven brows: the vowel's F0 peak against the utterance, in robust deviations.
    std::vector<double> peaks;
    for (const Vowel& v : analysis.vowels)
        if (v.f0_max_hz) peaks.push_back(semitones(*v.f0_max_hz));
    const double centre = median(peaks);
    std::vector<double> deviations;
    for (double x : peaks) deviations.push_back(std::abs(x - centre));
    const double spread = std::max(0.5, 1.4826 * median(deviations));

    for (const Vowel& v : analysis.vowels) {
        if (v.prominence < p.min_level) continue;
        BrowEvent e;
        e.peak_s = v.peak_s;
        e.start_s = std::max(0.0, v.peak_s - p.rise_s);
        e.release_s = std::min(analysis.duration_s, v.peak_s + p.hold_s);
        e.end_s = std::min(analysis.duration_s, e.release_s + p.fall_s);
        e.amount = p.amount;
        if (p.pitch_driven && v.f0_max_hz)
            e.amount = p.amount * std::clamp(0.5 + 0.25 * (semitones(*v.f0_max_hz) - centre) / spread, 0.2, 1.0);
        e.frown = p.frowns && v.f0_slope_st_per_s && *v.f0_slope_st_per_s <= p.frown_slope_st_per_s;
        // The paper's brows move the same amount for every such vowel, as discrete raises: a vowel
        // whose raise would start before the previous one is back down gets none (the brows do not
        // stay up through a run of prominent vowels, nor flicker).
        if (!out.empty() && e.start_s < out.back().end_s) continue;
        if (e.peak_s <= e.start_s || e.end_s <= e.release_s || e.release_s < e.peak_s) continue;
        out.push_back(e);
    }
    return out;
}

std::vector<MouthEvent> schedule_mouth(const SpeechAnalysis& analysis, const MouthParams& p, bool have_visemes) {
    std::vector<MouthEvent> out;
    if (!p.enabled) return out;
    for (const Vowel& v : analysis.vowels) {
        MouthEvent e;
        // Lips anticipate the vowel slightly and relax after it.
        e.start_s = std::max(0.0, v.onset_s - 0.04);
        e.peak_s = std::clamp(v.peak_s, e.start_s + 0.01, analysis.duration_s);
        e.end_s = std::min(analysis.duration_s, std::max(v.offset_s + 0.06, e.peak_s + 0.02));
        if (e.end_s <= e.peak_s) continue;
        e.weight = p.amount * (p.scale_by_prominence ? (1.0 + 2.0 * v.prominence / 3.0) / 3.0 : 1.0);
        const std::string viseme = have_visemes && p.visemes ? vowel_viseme(v) : std::string();
        e.shape = viseme.empty() ? "U" : viseme;
        out.push_back(e);
    }
    return out;
}

}  // namespace promanim
