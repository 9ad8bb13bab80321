// The promoter of section 2.1 ("a simple promoter system based around deviation from the mean" [22]):
// a vowel starts at level 0 and each of pitch (F0 max, semitones), intensity (peak dB) and duration
// that lies more than k deviations above the utterance centre promotes it one level, so 0..3.
//  - robust: centre = median and deviation = 1.4826 * MAD, so one shouted or drawn-out vowel does not
//    raise the bar for all others; when more than half the values tie (MAD 0) the SD is used.
//  - pitch_detrend: F0 is measured against a least-squares declination line over the utterance
//    (pitch falls through a sentence, so late accents are lower than early unaccented vowels).
//  - a feature without spread (one vowel, or all equal) promotes nothing; unvoiced vowels get no pitch
//    promotion; "above" is strict, so a value equal to the threshold does not promote.
#include <cmath>

#include "analysis/analysis_internal.hpp"

namespace promanim::analysis {

void tag_prominence(std::vector<Vowel>& vs, const ProminenceParams& p) {
    const std::size_t n = vs.size();
    std::vector<double> pitch(n, 0.0);
    std::vector<bool> voiced(n, false);
    double st = 0.0, stt = 0.0, sy = 0.0, sty = 0.0, c = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        if (!vs[i].f0_max_hz || *vs[i].f0_max_hz <= 0.0) continue;
        voiced[i] = true;
        pitch[i] = 12.0 * std::log2(*vs[i].f0_max_hz / 100.0);
        const double t = vs[i].peak_s;
        st += t; stt += t * t; sy += pitch[i]; sty += t * pitch[i]; c += 1.0;
    }
    if (p.pitch_detrend && c >= 3.0) {
        const double den = c * stt - st * st;
        if (den > 0.0) {
            const double slope = (c * sty - st * sy) / den, icpt = (sy - slope * st) / c;
            for (std::size_t i = 0; i < n; ++i)
                if (voiced[i]) pitch[i] -= icpt + slope * vs[i].peak_s;
        }
    }
    std::vector<double> pv, iv, dv;
    for (std::size_t i = 0; i < n; ++i) {
        if (voiced[i]) pv.push_back(pitch[i]);
        iv.push_back(vs[i].intensity_db);
        dv.push_back(vs[i].duration_s());
    }
    const Spread sp = spread_of(pv, p.robust), si = spread_of(iv, p.robust), sd = spread_of(dv, p.robust);
    auto above = [](double x, const Spread& s, double k) { return s.deviation > 0.0 && x > s.centre + k * s.deviation; };
    for (std::size_t i = 0; i < n; ++i) {
        int level = 0;
        if (voiced[i] && above(pitch[i], sp, p.pitch_k)) ++level;
        if (above(vs[i].intensity_db, si, p.intensity_k)) ++level;
        if (above(vs[i].duration_s(), sd, p.duration_k)) ++level;
        vs[i].prominence = level;
    }
}

}  // namespace promanim::analysis
