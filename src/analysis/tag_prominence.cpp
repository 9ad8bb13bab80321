// The promoter of section 2.1 ("a simple promoter system based around deviation from the mean" [22]):
// a vowel starts at level 0 and each of pitch (F0 max, semitones), intensity (peak dB) and duration
// that lies more than k deviations above the utterance centre promotes it one level, so 0..3.
//  - robust: centre = median and deviation = 1.4826 * MAD, so one shouted or drawn-out vowel does not
//    raise the bar for all others; when more than half the values tie (MAD 0) the SD is used.
//  - pitch_detrend: F0 is measured against a least-squares declination line over the utterance
//    (pitch falls through a sentence, so late accents are lower than early unaccented vowels).
//  - a feature without spread (one vowel, or all equal) promotes nothing; unvoiced vowels get no pitch
//    promotion; "above" is strict, so a value equal to the threshold does not promote.
// Combined promoter (p.combined, the default): the same family on better features. Per vowel,
//   I = peak dB minus the mean peak dB of its context_vowels neighbours each side (local contrast),
//   M = mean dB over the vowel, B = broadband level minus its neighbours' mean, N = mean dB minus the
//   next vowel's mean dB (stressed vowels are followed by weaker ones; the last vowel has none),
//   D = log duration minus its neighbours' mean, P = F0 max (st) minus its pitch_context_vowels
//   neighbours' mean (voiced neighbours only), H = HNR dB;
// each becomes a robust z-score against the utterance, or with per_locution_group against the vowel's
// locution group (its neighbours' contrasts still cross group borders) (a missing value - unvoiced, no HNR, no
// neighbours - is 0, i.e. "at the centre"). Two scores, because stress and accent differ: the accent
// score sum(w z) / sum(w) (exported as prominence_score) above level3_k makes a vowel level 3; below
// it, the stress score, which adds Q = broadband level minus the previous vowel's (stress alternates:
// a stressed vowel stands out from the one before) with previous_contrast_weight, U = the syllable
// nucleus's energy with nucleus_weight (lexical stress is a property of the syllable's loudness, wider
// than the vowel band's interval) and S = spectral emphasis minus its context_vowels neighbours' mean with
// emphasis_weight (Sluijter & van Heuven 1996: a correlate of stress, not accent), gives 0, 1 or 2 by
// level1_k < level2_k (strictly above). With those weights 0 the two scores are one and the levels are
// the count of thresholds passed. Ties: equal scores get equal levels.
#include <algorithm>
#include <cmath>
#include <optional>

#include "analysis/analysis_internal.hpp"

namespace promanim::analysis {

namespace {
// x[i] minus the mean of the present x[j], 0 < |j - i| <= half; x[i] itself when half is 0; empty when
// x[i] is empty, 0 when it has no present neighbour.
std::vector<std::optional<double>> local_contrast(const std::vector<std::optional<double>>& x, int half) {
    std::vector<std::optional<double>> out(x.size());
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        if (!x[i]) continue;
        if (half <= 0) { out[i] = x[i]; continue; }
        double s = 0.0;
        int c = 0;
        for (std::ptrdiff_t j = std::max<std::ptrdiff_t>(0, i - half); j <= std::min(n - 1, i + half); ++j)
            if (j != i && x[j]) s += *x[j], ++c;
        out[i] = c > 0 ? *x[i] - s / c : 0.0;
    }
    return out;
}

// x[i] minus x[i + step] (step +1: the next vowel, -1: the previous one); missing where that vowel
// does not exist or either value is missing.
std::vector<std::optional<double>> step_contrast(const std::vector<std::optional<double>>& x, std::ptrdiff_t step) {
    std::vector<std::optional<double>> out(x.size());
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    for (std::ptrdiff_t i = 0; i < n; ++i)
        if (i + step >= 0 && i + step < n && x[i] && x[i + step]) out[i] = *x[i] - *x[i + step];
    return out;
}

// Robust z-scores (median, 1.4826 MAD, SD when MAD is 0); missing values and no spread give 0. A
// spread at the level of rounding (equal durations computed as offset - onset differ in the last
// bits) is no spread: dividing by it would turn rounding noise into whole deviations.
std::vector<double> robust_z(const std::vector<std::optional<double>>& x) {
    std::vector<double> present;
    for (const auto& v : x) if (v) present.push_back(*v);
    const Spread s = spread_of(present, true);
    const bool spread = s.deviation > 1e-9 * std::max(1.0, std::abs(s.centre));
    std::vector<double> z(x.size(), 0.0);
    for (std::size_t i = 0; i < x.size(); ++i)
        if (x[i] && spread) z[i] = (*x[i] - s.centre) / s.deviation;
    return z;
}

// robust_z within each run of vowels of one locution group (groups are consecutive), or over all of x.
std::vector<double> robust_z_grouped(const std::vector<std::optional<double>>& x, const std::vector<Vowel>& vs,
                                     bool per_group) {
    if (!per_group) return robust_z(x);
    std::vector<double> z(x.size(), 0.0);
    for (std::size_t b = 0; b < x.size();) {
        std::size_t e = b + 1;
        while (e < x.size() && vs[e].locution_group == vs[b].locution_group) ++e;
        const std::vector<double> zg = robust_z(std::vector<std::optional<double>>(x.begin() + static_cast<std::ptrdiff_t>(b),
                                                                                   x.begin() + static_cast<std::ptrdiff_t>(e)));
        std::copy(zg.begin(), zg.end(), z.begin() + static_cast<std::ptrdiff_t>(b));
        b = e;
    }
    return z;
}

// F0 max over the syllable nucleus (semitones) minus the declination line of the vowel's tone unit at
// its peak: the least-squares line through the tone unit's voiced vowels' F0 minima against their peak
// times (the baseline an accent rises from, 't Hart, Collier & Cohen 1990; Terken 1991), their mean with
// fewer than three. Missing for an unvoiced nucleus (the vowel's own F0 max stands in when the nucleus
// has none but the vowel has) or a tone unit without a voiced vowel.
std::vector<std::optional<double>> declination_contrast(const std::vector<Vowel>& vs) {
    const auto st = [](double hz) { return 12.0 * std::log2(hz / 100.0); };
    std::vector<std::optional<double>> out(vs.size());
    for (std::size_t b = 0; b < vs.size();) {
        std::size_t e = b + 1;
        while (e < vs.size() && vs[e].tone_unit == vs[b].tone_unit) ++e;
        double c = 0.0, t = 0.0, tt = 0.0, y = 0.0, ty = 0.0;
        for (std::size_t i = b; i < e; ++i) {
            if (!vs[i].f0_min_hz || *vs[i].f0_min_hz <= 0.0) continue;
            const double ti = vs[i].peak_s, yi = st(*vs[i].f0_min_hz);
            c += 1.0, t += ti, tt += ti * ti, y += yi, ty += ti * yi;
        }
        if (c > 0.0) {
            double slope = 0.0, icpt = y / c;
            const double den = c * tt - t * t;
            if (c >= 3.0 && den > 1e-12 * c * c) {
                slope = (c * ty - t * y) / den;
                icpt = (y - slope * t) / c;
            }
            for (std::size_t i = b; i < e; ++i) {
                const std::optional<double> f = vs[i].nucleus_f0_max_hz ? vs[i].nucleus_f0_max_hz : vs[i].f0_max_hz;
                if (f && *f > 0.0) out[i] = st(*f) - (icpt + slope * vs[i].peak_s);
            }
        }
        b = e;
    }
    return out;
}

void tag_prominence_combined(std::vector<Vowel>& vs, const ProminenceParams& p) {
    const std::size_t n = vs.size();
    const auto zscore = [&](const std::vector<std::optional<double>>& x) {
        return robust_z_grouped(x, vs, p.per_locution_group);
    };
    std::vector<std::optional<double>> peak(n), mean(n), broadband(n), dur(n), pitch(n), hnr(n), nucleus(n), emphasis(n);
    for (std::size_t i = 0; i < n; ++i) {
        nucleus[i] = vs[i].nucleus_db;
        emphasis[i] = vs[i].emphasis_db;
        peak[i] = vs[i].intensity_db;
        mean[i] = vs[i].intensity_mean_db;
        broadband[i] = vs[i].broadband_db;
        dur[i] = std::log(std::max(1e-3, p.nucleus_duration ? vs[i].nucleus_offset_s - vs[i].nucleus_onset_s
                                                            : vs[i].duration_s()));
        if (vs[i].f0_max_hz && *vs[i].f0_max_hz > 0.0) pitch[i] = 12.0 * std::log2(*vs[i].f0_max_hz / 100.0);
        hnr[i] = vs[i].hnr_db;
    }
    const std::vector<std::optional<double>> pitch_feature =
        p.pitch_declination ? declination_contrast(vs) : local_contrast(pitch, p.pitch_context_vowels);
    const std::vector<double> zi = zscore(local_contrast(peak, p.context_vowels));
    const std::vector<double> zm = zscore(mean);
    const std::vector<double> zb = zscore(local_contrast(broadband, p.broadband_context_vowels));
    const std::vector<double> zn = zscore(step_contrast(mean, +1));
    const std::vector<double> zd = zscore(local_contrast(dur, p.context_vowels));
    const std::vector<double> zp = zscore(pitch_feature);
    const std::vector<double> zh = zscore(hnr);
    const std::vector<double> zq = zscore(step_contrast(broadband, -1));
    const std::vector<double> zu = zscore(nucleus);
    const std::vector<double> zs = zscore(local_contrast(emphasis, p.context_vowels));
    const double wsum = p.intensity_weight + p.intensity_mean_weight + p.broadband_weight + p.next_contrast_weight +
                        p.duration_weight + p.pitch_weight + p.voice_weight + p.nucleus_accent_weight;
    const double stress_wsum = wsum + p.previous_contrast_weight + p.nucleus_weight + p.emphasis_weight;
    for (std::size_t i = 0; i < n; ++i) {
        const double sum = p.intensity_weight * zi[i] + p.intensity_mean_weight * zm[i] + p.broadband_weight * zb[i] +
                           p.next_contrast_weight * zn[i] + p.duration_weight * zd[i] + p.pitch_weight * zp[i] +
                           p.voice_weight * zh[i] + p.nucleus_accent_weight * zu[i];
        const double accent = wsum > 0.0 ? sum / wsum : 0.0;
        const double stress_sum = sum + p.previous_contrast_weight * zq[i] + p.nucleus_weight * zu[i] + p.emphasis_weight * zs[i];
        const double stress = stress_wsum > 0.0 ? stress_sum / stress_wsum : 0.0;
        vs[i].prominence_score = accent;
        vs[i].prominence = accent > p.level3_k ? 3 : (stress > p.level1_k ? 1 : 0) + (stress > p.level2_k ? 1 : 0);
    }
}
}  // namespace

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
    if (p.combined) {
        tag_prominence_combined(vs, p);
        return;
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
