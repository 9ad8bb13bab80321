// Voice quality of Figure 1 [19]: local jitter and shimmer from glottal pulses, HNR from the pitch
// tracker's autocorrelation peak (Boersma 1993: HNR = 10 log10(r / (1 - r)), averaged in dB over the
// vowel's voiced frames). Pulses: the highest positive sample in the first period, then the highest
// sample within 0.8..1.2 expected periods of the previous pulse, the period taken from the F0 track;
// times and amplitudes refined by parabolic interpolation. Jitter (local) = mean |T(i) - T(i-1)| /
// mean T, shimmer (local) = mean |A(i) - A(i-1)| / mean A, over consecutive periods whose ratio stays
// below max_period_factor (Praat's rule). Needs three pulses.
#include <algorithm>
#include <cmath>

#include "analysis/analysis_internal.hpp"

namespace promanim::analysis {

void measure_voice_quality(std::span<Vowel> vowels, const std::vector<float>& x, double rate,
                           const PitchTrack& pitch, const VoiceQualityParams& p) {
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    for (auto& v : vowels) {
        if (!v.f0_mean_hz) continue;
        // HNR
        double hsum = 0.0;
        int hcount = 0;
        const auto& fc = v.f0_contour;
        for (std::size_t i = 0; i < fc.values.size(); ++i) {
            if (fc.values[i] <= 0.0f) continue;
            const auto gi = static_cast<std::size_t>(std::llround((fc.time_at(i) - pitch.f0_hz.start_s) / pitch.f0_hz.step_s));
            if (gi >= pitch.strength.size()) continue;
            const double r = std::clamp(static_cast<double>(pitch.strength[gi]), 1e-6, 1.0 - 1e-6);
            hsum += 10.0 * std::log10(r / (1.0 - r));
            ++hcount;
        }
        if (hcount > 0) v.hnr_db = hsum / hcount;

        // pulses
        std::vector<double> times, amps;
        auto f0_at = [&](double t) { return static_cast<double>(pitch.f0_hz.sample(t)); };
        double t = v.onset_s;
        const double f_start = f0_at(t) > 0.0 ? f0_at(t) : *v.f0_mean_hz;
        auto peak_in = [&](double a, double b, double& pt, double& pa) {
            auto i0 = std::max<std::ptrdiff_t>(1, static_cast<std::ptrdiff_t>(std::ceil(a * rate)));
            auto i1 = std::min<std::ptrdiff_t>(n - 2, static_cast<std::ptrdiff_t>(std::floor(b * rate)));
            if (i1 < i0) return false;
            std::ptrdiff_t m = i0;
            for (std::ptrdiff_t i = i0; i <= i1; ++i) if (x[i] > x[m]) m = i;
            const double d = parabolic_offset(x[m - 1], x[m], x[m + 1]);
            pt = (static_cast<double>(m) + d) / rate;
            pa = x[m] + 0.25 * (x[m + 1] - x[m - 1]) * d;
            return pa > 0.0;
        };
        double pt = 0.0, pa = 0.0;
        if (!peak_in(t, t + 1.0 / f_start, pt, pa)) continue;
        times.push_back(pt);
        amps.push_back(pa);
        while (true) {
            const double f = f0_at(times.back());
            if (f <= 0.0) break;
            const double T = 1.0 / f;
            if (times.back() + 0.8 * T > v.offset_s) break;
            if (!peak_in(times.back() + 0.8 * T, std::min(v.offset_s, times.back() + 1.2 * T), pt, pa)) break;
            times.push_back(pt);
            amps.push_back(pa);
        }
        if (times.size() < 3) continue;
        double jsum = 0.0, tsum = 0.0, ssum = 0.0, asum = 0.0;
        int jn = 0, tn = 0, sn = 0;
        for (std::size_t i = 1; i < times.size(); ++i) {
            const double T1 = times[i] - times[i - 1];
            tsum += T1;
            ++tn;
            if (i >= 2) {
                const double T0 = times[i - 1] - times[i - 2];
                if (std::max(T0, T1) / std::min(T0, T1) <= p.max_period_factor) {
                    jsum += std::abs(T1 - T0);
                    ++jn;
                }
            }
            ssum += std::abs(amps[i] - amps[i - 1]);
            ++sn;
        }
        for (double a : amps) asum += a;
        if (jn > 0 && tsum > 0.0) v.jitter_local = (jsum / jn) / (tsum / tn);
        if (sn > 0 && asum > 0.0) v.shimmer_local = (ssum / sn) / (asum / static_cast<double>(amps.size()));
    }
}

}  // namespace promanim::analysis
