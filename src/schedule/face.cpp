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

namespace {

// Seconds of speech: the locution groups' spans (pauses between them excluded), else the vowels' span.
double speech_seconds(const SpeechAnalysis& analysis) {
    double total = 0.0;
    for (const LocutionGroup& g : analysis.locution_groups) total += std::max(0.0, g.end_s - g.start_s);
    if (total > 0.0 || analysis.vowels.empty()) return total;
    return std::max(0.0, analysis.vowels.back().offset_s - analysis.vowels.front().onset_s);
}

}  // namespace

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

    // Candidates are the vowels of level >= min_level (section 5.1). The paper raised the brows on
    // every one of them, about once a second in running speech; people raise them occasionally, on
    // the strongest accents and where a phrase starts (issue 12). So candidates are ranked, and taken
    // best first while the rate cap and the refractory time allow.
    struct Candidate {
        BrowEvent event;
        int rank = 0;            // prominence level, +1 at a phrase start
        double score = 0.0;      // the promoter's accent score (0 with the paper preset)
        double loudness = 0.0;   // broadband energy: the last tie-break before time
    };
    std::vector<Candidate> candidates;
    int last_tone_unit = -1;
    for (const Vowel& v : analysis.vowels) {
        if (v.prominence < p.min_level) continue;
        Candidate c;
        BrowEvent& e = c.event;
        e.peak_s = v.peak_s;
        e.start_s = std::max(0.0, v.peak_s - p.rise_s);
        e.release_s = std::min(analysis.duration_s, v.peak_s + p.hold_s);
        e.end_s = std::min(analysis.duration_s, e.release_s + p.fall_s);
        e.amount = p.amount;
        if (p.pitch_driven && v.f0_max_hz)
            e.amount = p.amount * std::clamp(0.5 + 0.25 * (semitones(*v.f0_max_hz) - centre) / spread, 0.2, 1.0);
        e.frown = p.frowns && v.f0_slope_st_per_s && *v.f0_slope_st_per_s <= p.frown_slope_st_per_s;
        const bool phrase_start = v.tone_unit != last_tone_unit;
        last_tone_unit = v.tone_unit;
        if (e.peak_s <= e.start_s || e.end_s <= e.release_s || e.release_s < e.peak_s) continue;
        c.rank = v.prominence + (p.phrase_starts && phrase_start ? 1 : 0);
        c.score = v.prominence_score;
        c.loudness = v.broadband_db;
        candidates.push_back(c);
    }
    // Stable and total: equal keys keep time order, so the choice is deterministic.
    std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
        if (a.rank != b.rank) return a.rank > b.rank;
        if (a.score != b.score) return a.score > b.score;
        return a.loudness > b.loudness;
    });

    // The cap: `max_per_minute` per minute of speech over the whole file (at least one raise when
    // there is speech at all), and never more than that many in any 60 s, so a long file's raises
    // do not all crowd into its most emphatic minute.
    const bool capped = p.max_per_minute > 0.0;
    const auto per_window = static_cast<std::size_t>(std::max(1.0, std::floor(p.max_per_minute + 1e-9)));
    const auto budget = static_cast<std::size_t>(
        std::max(1.0, std::floor(p.max_per_minute * speech_seconds(analysis) / 60.0 + 1e-9)));
    for (const Candidate& c : candidates) {
        if (capped && out.size() >= budget) break;
        const BrowEvent& e = c.event;
        const auto at = std::lower_bound(out.begin(), out.end(), e.peak_s,
                                         [](const BrowEvent& b, double t) { return b.peak_s < t; });
        const auto i = static_cast<std::size_t>(at - out.begin());
        // Discrete raises, as in the paper: one starts only when its neighbours are back down.
        if (i > 0 && (e.start_s < out[i - 1].end_s || e.peak_s - out[i - 1].peak_s < p.refractory_s)) continue;
        if (i < out.size() && (out[i].start_s < e.end_s || out[i].peak_s - e.peak_s < p.refractory_s)) continue;
        if (capped) {
            // Every run of per_window + 1 consecutive raises through the new one must span 60 s.
            bool crowded = false;
            for (std::size_t first = i >= per_window ? i - per_window : 0; first <= i && !crowded; ++first) {
                const std::size_t last = first + per_window;  // index in the list with e inserted at i
                if (last > out.size()) break;
                auto peak = [&](std::size_t k) { return k == i ? e.peak_s : out[k < i ? k : k - 1].peak_s; };
                crowded = peak(last) - peak(first) < 60.0;
            }
            if (crowded) continue;
        }
        out.insert(at, e);
    }
    return out;
}

std::vector<MouthEvent> schedule_mouth(const SpeechAnalysis& analysis, const MouthParams& p, bool have_visemes) {
    std::vector<MouthEvent> out;
    if (!p.enabled) return out;
    const double lead = p.anticipation_ms / 1000.0;
    for (std::size_t k = 0; k < analysis.vowels.size(); ++k) {
        const Vowel& v = analysis.vowels[k];
        MouthEvent e;
        // Coarticulation: the lips take the vowel's shape during the consonants before it (they round
        // for /u/ through /st/ in "stoop"), from anticipation_ms before its onset but not before the
        // previous vowel's peak, which still owns the mouth until then; they relax after it.
        e.start_s = std::max(0.0, v.onset_s - lead);
        if (k > 0) e.start_s = std::max(e.start_s, std::min(analysis.vowels[k - 1].peak_s, v.onset_s));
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
