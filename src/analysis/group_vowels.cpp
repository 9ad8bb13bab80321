// Section 2.2, Table 1: the phonological hierarchy above the syllable, which the paper leaves as
// future work. A new tone unit starts at a gap of tone_unit_pause_ms between one vowel's offset and
// the next onset, or at an F0 reset (mean F0 up by f0_reset_st semitones from the previous voiced
// vowel); a new locution group starts at a gap of locution_pause_ms (always also a tone unit break).
#include <cmath>

#include "analysis/analysis_internal.hpp"

namespace promanim::analysis {

void group_vowels(SpeechAnalysis& a, const GroupParams& p) {
    a.tone_units.clear();
    a.locution_groups.clear();
    std::optional<double> last_f0;
    for (std::size_t i = 0; i < a.vowels.size(); ++i) {
        Vowel& v = a.vowels[i];
        bool new_tu = i == 0, new_lg = i == 0;
        if (i > 0) {
            const double gap = v.onset_s - a.vowels[i - 1].offset_s;
            new_lg = gap >= p.locution_pause_ms / 1000.0;
            new_tu = new_lg || gap >= p.tone_unit_pause_ms / 1000.0;
            if (!new_tu && p.f0_reset_st > 0.0 && last_f0 && v.f0_mean_hz &&
                12.0 * std::log2(*v.f0_mean_hz / *last_f0) >= p.f0_reset_st)
                new_tu = true;
        }
        if (v.f0_mean_hz) last_f0 = v.f0_mean_hz;
        if (new_lg) {
            LocutionGroup g;
            g.start_s = v.onset_s;
            g.first_tone_unit = static_cast<int>(a.tone_units.size());
            a.locution_groups.push_back(g);
        }
        if (new_tu) {
            ToneUnit t;
            t.start_s = v.onset_s;
            t.first_vowel = static_cast<int>(i);
            t.locution_group = static_cast<int>(a.locution_groups.size()) - 1;
            a.tone_units.push_back(t);
            ++a.locution_groups.back().tone_unit_count;
        }
        ToneUnit& t = a.tone_units.back();
        ++t.vowel_count;
        t.end_s = v.offset_s;
        a.locution_groups.back().end_s = v.offset_s;
        v.tone_unit = static_cast<int>(a.tone_units.size()) - 1;
        v.locution_group = t.locution_group;
    }
}

}  // namespace promanim::analysis
