// Section 2.1, Equation (1): vowel events from the first derivative of the intensity contour of the
// band-passed signal. Positive maxima of d/dt are candidate onsets, negative minima candidate offsets.
// Pairing rules (docs/analysis.md "Vowel detection"):
//  1. Intensity peaks above the silence gate (reference_percentile of the file's frames minus
//     silence_gate_db) are the vowel nuclei; two neighbours whose valley is shallower than min_dip_db
//     merge into one (the higher peak stays).
//  2. Between a nucleus and the valleys either side, the steepest rise is its onset candidate and the
//     steepest fall its offset candidate; both must exceed min_slope_db_per_s and the nucleus must rise
//     min_rise_db above its lower valley.
//  3. Derivative extrema of a dB contour lie ~30 ms outside the vowel (the rise starts in the
//     consonant), so the boundary moves inward to where the contour is onset_drop_db / offset_drop_db
//     below the peak (0 keeps the extremum).
//  4. min/max duration, then a voicing check: fricative and noise bursts that pass the band are unvoiced.
//     With max_f0_deviation_st, a frame whose F0 is that far from the median F0 of the file's voiced
//     frames does not count as voiced: the aperiodic burst or aspiration of a stop (human /t/, /k/) is
//     often "voiced" by the tracker at 400-600 Hz, near its ceiling, two octaves above a male speaker.
//     Only weak events are checked (peak more than f0_band_below_db under the reference level): a burst
//     is weak in the vowel band, while a loud event at such an F0 is a vowel the tracker got wrong.
#include <algorithm>
#include <cmath>
#include <limits>

#include "analysis/analysis_internal.hpp"

namespace promanim::analysis {

namespace {
double percentile(std::vector<float> v, double q) {
    if (v.empty()) return -150.0;
    const auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
}
}  // namespace

std::vector<Vowel> detect_vowels(const Contour& in, const PitchTrack& pitch, const VowelDetectParams& p) {
    std::vector<Vowel> out;
    const auto& I = in.values;
    const std::size_t n = I.size();
    if (n < 3) return out;
    const double h = in.step_s;
    const double ref = percentile(I, p.reference_percentile);
    if (ref < -110.0) return out;  // digital silence
    const double gate = ref - p.silence_gate_db;

    std::vector<double> D(n, 0.0);
    for (std::size_t i = 1; i + 1 < n; ++i) D[i] = (I[i + 1] - I[i - 1]) / (2.0 * h);

    // 1. nuclei with dip merging (a stack of kept peaks).
    std::vector<std::size_t> peaks;
    for (std::size_t i = 1; i + 1 < n; ++i) {
        if (!(I[i] > I[i - 1] && I[i] >= I[i + 1]) || I[i] < gate) continue;
        std::size_t cur = i;
        while (!peaks.empty()) {
            const std::size_t prev = peaks.back();
            const float valley = *std::min_element(I.begin() + static_cast<std::ptrdiff_t>(prev), I.begin() + static_cast<std::ptrdiff_t>(cur) + 1);
            if (std::min(I[prev], I[cur]) - valley >= p.min_dip_db && (p.min_dip_db > 0.0 || valley < std::min(I[prev], I[cur])))
                break;
            if (I[cur] <= I[prev]) cur = prev;
            peaks.pop_back();
        }
        peaks.push_back(cur);
    }

    auto argmin_range = [&](std::size_t a, std::size_t b) {  // inclusive
        std::size_t m = a;
        for (std::size_t i = a; i <= b; ++i) if (I[i] < I[m]) m = i;
        return m;
    };
    const double min_dur = p.min_duration_ms / 1000.0, max_dur = p.max_duration_ms / 1000.0;
    // Plausible F0 band for the voicing check: [median / r, median * r] with r = 2^(deviation / 12).
    double f0_lo = 0.0, f0_hi = std::numeric_limits<double>::infinity();
    if (p.max_f0_deviation_st > 0.0) {
        std::vector<float> voiced_f0;
        for (const float f : pitch.f0_hz.values) if (f > 0.0f) voiced_f0.push_back(f);
        if (!voiced_f0.empty()) {
            const double med = percentile(std::move(voiced_f0), 0.5);
            const double r = std::exp2(p.max_f0_deviation_st / 12.0);
            f0_lo = med / r;
            f0_hi = med * r;
        }
    }
    for (std::size_t k = 0; k < peaks.size(); ++k) {
        const std::size_t pk = peaks[k];
        const std::size_t lv = k == 0 ? argmin_range(0, pk) : argmin_range(peaks[k - 1], pk);
        const std::size_t rv = k + 1 == peaks.size() ? argmin_range(pk, n - 1) : argmin_range(pk, peaks[k + 1]);
        // 2. candidates
        if (I[pk] - std::min(I[lv], I[rv]) < p.min_rise_db) continue;
        std::size_t on = lv, off = rv;
        for (std::size_t i = lv; i <= pk; ++i) if (D[i] > D[on]) on = i;
        for (std::size_t i = pk; i <= rv; ++i) if (D[i] < D[off]) off = i;
        if (D[on] < p.min_slope_db_per_s || -D[off] < p.min_slope_db_per_s) continue;
        // 3. boundary refinement (linear interpolation between frames)
        double t_on = in.time_at(on), t_off = in.time_at(off);
        if (p.onset_drop_db > 0.0) {
            const double level = I[pk] - p.onset_drop_db;
            for (std::size_t i = pk; i > on; --i) {
                if (I[i - 1] < level) {
                    const double f = (level - I[i - 1]) / std::max(1e-9, static_cast<double>(I[i] - I[i - 1]));
                    t_on = in.time_at(i - 1) + f * h;
                    break;
                }
            }
        }
        if (p.offset_drop_db > 0.0) {
            const double level = I[pk] - p.offset_drop_db;
            for (std::size_t i = pk; i < off; ++i) {
                if (I[i + 1] < level) {
                    const double f = (I[i] - level) / std::max(1e-9, static_cast<double>(I[i] - I[i + 1]));
                    t_off = in.time_at(i) + f * h;
                    break;
                }
            }
        }
        const double d = pk > 0 && pk + 1 < n ? parabolic_offset(I[pk - 1], I[pk], I[pk + 1]) : 0.0;
        const double t_pk = in.time_at(pk) + d * h;
        // 4. duration and voicing
        if (t_off - t_on < min_dur) continue;
        if (t_off - t_on > max_dur) {
            const double lo = std::max(t_on, t_pk - 0.5 * max_dur);
            t_off = std::min(t_off, lo + max_dur);
            t_on = std::max(t_on, t_off - max_dur);
        }
        if (p.min_voiced_fraction > 0.0 && !pitch.f0_hz.values.empty()) {
            const bool band = p.f0_band_below_db <= 0.0 || I[pk] < ref - p.f0_band_below_db;  // weak: an F0 outside the band is no voicing
            const double ps = pitch.f0_hz.step_s;
            const auto a = static_cast<std::size_t>(std::max(0.0, std::ceil(t_on / ps)));
            const auto b = std::min(pitch.f0_hz.values.size() - 1, static_cast<std::size_t>(std::max(0.0, std::floor(t_off / ps))));
            std::size_t voiced = 0, total = 0;
            for (std::size_t i = a; i <= b; ++i, ++total) {
                const double f = pitch.f0_hz.values[i];
                voiced += f > 0.0 && (!band || (f >= f0_lo && f <= f0_hi)) ? 1 : 0;
            }
            if (total == 0 || static_cast<double>(voiced) < p.min_voiced_fraction * static_cast<double>(total)) continue;
        }
        Vowel v;
        v.onset_s = std::max(0.0, t_on);
        v.offset_s = t_off;
        v.peak_s = std::clamp(t_pk, v.onset_s, v.offset_s);
        v.intensity_db = I[pk];
        if (!out.empty() && v.onset_s < out.back().offset_s) {  // keep the list non-overlapping
            const double mid = 0.5 * (v.onset_s + out.back().offset_s);
            out.back().offset_s = std::max(out.back().peak_s, mid);
            v.onset_s = std::min(v.peak_s, mid);
        }
        out.push_back(v);
    }
    return out;
}

}  // namespace promanim::analysis
