// Pitch in the manner of Boersma (1993), "Accurate short-term analysis of the fundamental frequency and
// the harmonics-to-noise ratio of a sampled sound", the algorithm behind Praat's To Pitch (ac):
//  - per 10 ms frame, a Hann window of 3 periods of the floor; the autocorrelation of the windowed
//    signal divided by the autocorrelation of the window (his eq. 9) estimates the signal's own;
//  - local maxima in the lag range 1/ceiling..1/floor, refined by parabolic interpolation, are the
//    voiced candidates, strength r - octave_cost * log2(floor * lag); one unvoiced candidate per frame
//    with strength voicing_threshold + max(0, 2 - (local/global peak) / (silence_threshold / (1 + voicing_threshold)));
//  - a Viterbi path with octave_jump_cost * |log2(f1 / f2)| between voiced candidates and
//    voiced_unvoiced_cost across a voicing change picks one candidate per frame.
// The signal is first decimated to ~analysis_rate_hz (8 kHz: a 600 Hz ceiling needs far less), which
// keeps 60 minutes of speech at a few hundred milliseconds. Eigen's FFT stays in this file.
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>

#include <unsupported/Eigen/FFT>

#include "analysis/analysis_internal.hpp"

namespace promanim::analysis {

namespace {
struct Candidate {
    float f0 = 0.0f;  // 0 = unvoiced
    float r = 0.0f;   // autocorrelation peak
    float strength = 0.0f;
};
}  // namespace

PitchTrack track_pitch(const std::vector<float>& x, double rate, const PitchParams& p) {
    PitchTrack out;
    out.f0_hz.step_s = p.hop_ms / 1000.0;
    if (x.empty() || rate <= 0.0) return out;
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    const double hop = p.hop_ms / 1000.0;
    const auto frames = static_cast<std::size_t>(std::floor(static_cast<double>(n - 1) / rate / hop)) + 1;
    out.f0_hz.values.assign(frames, 0.0f);
    out.strength.assign(frames, 0.0f);

    const auto win_len = std::max<std::ptrdiff_t>(8, std::llround(p.periods_per_window / p.floor_hz * rate));
    const auto min_lag = std::max<std::ptrdiff_t>(2, static_cast<std::ptrdiff_t>(std::floor(rate / p.ceiling_hz)));
    const auto max_lag = std::min<std::ptrdiff_t>(win_len / 2, static_cast<std::ptrdiff_t>(std::ceil(rate / p.floor_hz)));
    std::size_t nfft = 1;
    while (nfft < static_cast<std::size_t>(win_len + max_lag + 2)) nfft <<= 1;

    std::vector<float> window(static_cast<std::size_t>(win_len));
    for (std::ptrdiff_t i = 0; i < win_len; ++i)
        window[i] = static_cast<float>(0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * (static_cast<double>(i) + 0.5) / static_cast<double>(win_len)));

    Eigen::FFT<float> fft;
    std::vector<float> buf(nfft, 0.0f), ac;
    std::vector<std::complex<float>> spec;
    auto autocorrelate = [&](std::vector<float>& result) {
        fft.fwd(spec, buf);
        for (auto& c : spec) c = std::complex<float>(std::norm(c), 0.0f);
        fft.inv(result, spec);
    };
    std::copy(window.begin(), window.end(), buf.begin());
    std::vector<float> wac;
    autocorrelate(wac);
    const float wac0 = wac[0];

    double mean_all = 0.0;
    for (float v : x) mean_all += v;
    mean_all /= static_cast<double>(n);
    double global_peak = 0.0;
    for (float v : x) global_peak = std::max(global_peak, std::abs(v - mean_all));

    const int max_cand = std::max(2, p.max_candidates);
    std::vector<Candidate> cands(frames * static_cast<std::size_t>(max_cand));
    std::vector<int> ncand(frames, 0);
    std::vector<float> seg(static_cast<std::size_t>(win_len));
    const double unvoiced_scale = p.silence_threshold / (1.0 + p.voicing_threshold);

    for (std::size_t f = 0; f < frames; ++f) {
        const auto centre = static_cast<std::ptrdiff_t>(std::llround(static_cast<double>(f) * hop * rate));
        const std::ptrdiff_t start = centre - win_len / 2;
        double mean = 0.0;
        for (std::ptrdiff_t i = 0; i < win_len; ++i) {
            const std::ptrdiff_t j = start + i;
            seg[i] = (j >= 0 && j < n) ? x[j] : 0.0f;
            mean += seg[i];
        }
        mean /= static_cast<double>(win_len);
        double local_peak = 0.0;
        for (std::ptrdiff_t i = 0; i < win_len; ++i) {
            seg[i] = static_cast<float>(seg[i] - mean);
            local_peak = std::max(local_peak, static_cast<double>(std::abs(seg[i])));
        }
        Candidate* c = &cands[f * static_cast<std::size_t>(max_cand)];
        const double rel = global_peak > 0.0 ? local_peak / global_peak : 0.0;
        c[0].strength = static_cast<float>(p.voicing_threshold + std::max(0.0, 2.0 - rel / unvoiced_scale));
        int count = 1;
        // Below half the silence level the unvoiced candidate outscores any voiced one by more than two
        // voiced/unvoiced transitions, so the path never takes a voiced candidate there: skip the work.
        if (local_peak > 0.0 && rel > 0.5 * unvoiced_scale) {
            std::fill(buf.begin(), buf.end(), 0.0f);
            for (std::ptrdiff_t i = 0; i < win_len; ++i) buf[i] = seg[i] * window[i];
            autocorrelate(ac);
            const float ac0 = ac[0];
            if (ac0 > 0.0f) {
                auto r_at = [&](std::ptrdiff_t lag) {
                    return static_cast<double>(ac[lag] / ac0) / static_cast<double>(wac[lag] / wac0);
                };
                double rm = r_at(min_lag - 1), r0 = r_at(min_lag);
                for (std::ptrdiff_t lag = min_lag; lag < max_lag; ++lag) {
                    const double rp = r_at(lag + 1);
                    if (r0 > rm && r0 >= rp && r0 > 0.5 * p.voicing_threshold) {
                        const double d = parabolic_offset(rm, r0, rp);
                        double r = r0 + 0.25 * (rp - rm) * d;
                        if (r > 1.0) r = 1.0 / r;
                        const double lag_s = (static_cast<double>(lag) + d) / rate;
                        const double strength = r - p.octave_cost * std::log2(p.floor_hz * lag_s);
                        Candidate cand{static_cast<float>(1.0 / lag_s), static_cast<float>(r), static_cast<float>(strength)};
                        if (count < max_cand) {
                            c[count++] = cand;
                        } else {  // replace the weakest voiced candidate
                            int weakest = 1;
                            for (int k = 2; k < count; ++k)
                                if (c[k].strength < c[weakest].strength) weakest = k;
                            if (c[weakest].strength < cand.strength) c[weakest] = cand;
                        }
                    }
                    rm = r0;
                    r0 = rp;
                }
            }
        }
        ncand[f] = count;
    }

    // Viterbi over the candidates (maximise total strength minus transition costs).
    const double time_corr = 0.01 / hop;
    std::vector<double> score(static_cast<std::size_t>(max_cand)), next(static_cast<std::size_t>(max_cand));
    std::vector<int> back(frames * static_cast<std::size_t>(max_cand), 0);
    for (int k = 0; k < ncand[0]; ++k) score[k] = cands[k].strength;
    for (std::size_t f = 1; f < frames; ++f) {
        const Candidate* prev = &cands[(f - 1) * static_cast<std::size_t>(max_cand)];
        const Candidate* cur = &cands[f * static_cast<std::size_t>(max_cand)];
        for (int k = 0; k < ncand[f]; ++k) {
            double best = -std::numeric_limits<double>::infinity();
            int arg = 0;
            for (int j = 0; j < ncand[f - 1]; ++j) {
                double cost = 0.0;
                const bool pv = prev[j].f0 > 0.0f, cv = cur[k].f0 > 0.0f;
                if (pv && cv) cost = p.octave_jump_cost * std::abs(std::log2(static_cast<double>(cur[k].f0 / prev[j].f0)));
                else if (pv != cv) cost = p.voiced_unvoiced_cost;
                const double s = score[j] - cost * time_corr;
                if (s > best) {
                    best = s;
                    arg = j;
                }
            }
            next[k] = best + cur[k].strength;
            back[f * static_cast<std::size_t>(max_cand) + static_cast<std::size_t>(k)] = arg;
        }
        std::swap(score, next);
    }
    int k = 0;
    for (int j = 1; j < ncand[frames - 1]; ++j)
        if (score[j] > score[k]) k = j;
    for (std::size_t f = frames; f-- > 0;) {
        const Candidate& c = cands[f * static_cast<std::size_t>(max_cand) + static_cast<std::size_t>(k)];
        out.f0_hz.values[f] = c.f0;
        out.strength[f] = c.f0 > 0.0f ? c.r : 0.0f;
        if (f > 0) k = back[f * static_cast<std::size_t>(max_cand) + static_cast<std::size_t>(k)];
    }
    return out;
}

}  // namespace promanim::analysis
