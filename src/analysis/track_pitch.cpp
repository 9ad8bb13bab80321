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
// keeps 60 minutes of speech at a few hundred milliseconds.
// The autocorrelations are the hot loop of the whole stage: they go through LaneFft (lane_fft.hpp), four
// frames at once in the lanes of a 4-float vector with exactly Eigen's kissfft arithmetic, and only
// frames whose voiced candidates could win get one.
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <utility>

#include <unsupported/Eigen/FFT>

#include "analysis/analysis_internal.hpp"
#include "analysis/lane_fft.hpp"

namespace promanim::analysis {

namespace {
struct Candidate {
    float f0 = 0.0f;  // 0 = unvoiced
    float r = 0.0f;   // autocorrelation peak
    float strength = 0.0f;
};

// Four floats processed together (GCC/Clang vector extension: plain SSE/NEON, no intrinsics).
typedef float Lanes __attribute__((vector_size(16)));
typedef double DoublePair __attribute__((vector_size(16)));

// Sum in four interleaved partial sums (two SSE registers), then the tail in order: a fixed order,
// without one long chain of dependent additions.
double mean_of(const float* x, std::size_t n) {
    DoublePair s01{}, s23{};
    std::size_t i = 0;
    for (; i + 4 <= n; i += 4) {
        s01 += DoublePair{x[i], x[i + 1]};
        s23 += DoublePair{x[i + 2], x[i + 3]};
    }
    double sum = (s01[0] + s01[1]) + (s23[0] + s23[1]);
    for (; i < n; ++i) sum += x[i];
    return sum / static_cast<double>(n);
}

// Smallest and largest of x[0..n), n >= 1, with four running minima and maxima (exact in any order).
std::pair<float, float> extremes(const float* x, std::size_t n) {
    Lanes lo4 = Lanes{x[0], x[0], x[0], x[0]}, hi4 = lo4;
    std::size_t i = 0;
    for (; i + 4 <= n; i += 4) {
        const Lanes v{x[i], x[i + 1], x[i + 2], x[i + 3]};
        hi4 = v > hi4 ? v : hi4;
        lo4 = v < lo4 ? v : lo4;
    }
    float lo = std::min(std::min(lo4[0], lo4[1]), std::min(lo4[2], lo4[3]));
    float hi = std::max(std::max(hi4[0], hi4[1]), std::max(hi4[2], hi4[3]));
    for (; i < n; ++i) lo = std::min(lo, x[i]), hi = std::max(hi, x[i]);
    return {lo, hi};
}

// max |x - mean|: subtracting and rounding are monotonic, so it is at the smallest or largest x.
double peak_deviation(const float* x, std::size_t n, double mean) {
    const auto [lo, hi] = extremes(x, n);
    return std::max(std::abs(static_cast<double>(lo) - mean), std::abs(static_cast<double>(hi) - mean));
}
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

    // Lags min_lag - 1 .. max_lag + 1 are read below.
    const auto lags = static_cast<std::size_t>(max_lag + 2);
    LaneFft batch(nfft);  // autocorrelations: forward, |X|^2, inverse, four frames at a time
    auto autocorrelate = [&batch] {
        batch.forward();
        batch.square_magnitudes();
        batch.inverse();
    };
    batch.set(0, window.data(), window.size());
    autocorrelate();
    std::vector<float> wac(lags);
    for (std::size_t lag = 0; lag < lags; ++lag) wac[lag] = batch.at(0, lag);
    const float wac0 = wac[0];

    const double mean_all = mean_of(x.data(), x.size());
    const double global_peak = peak_deviation(x.data(), x.size(), mean_all);

    const int max_cand = std::max(2, p.max_candidates);
    const auto mc = static_cast<std::size_t>(max_cand);
    const double unvoiced_scale = p.silence_threshold / (1.0 + p.voicing_threshold);
    const double time_corr = 0.01 / hop;
    // A frame whose unvoiced candidate outscores the strongest voiced candidate it could have (r <= 1,
    // at the shortest lag, which the octave cost favours most) by more than two voiced/unvoiced
    // transitions is unvoiced on the best path into every candidate of the next frame, so its voiced
    // candidates can never be chosen: it gets no autocorrelation. The margin keeps the rounding of the
    // path scores from mattering. Below half the silence level (the rule before this bound, kept so
    // that no parameter set changes) the same holds. The bound needs non-negative costs (the profile's
    // ranges); the strength r - octave_cost * log2(floor * lag) is largest at one end of the lag range.
    auto octave_term = [&](double lag) { return -p.octave_cost * std::log2(p.floor_hz * lag / rate); };
    const double best_voiced = 1.0 + std::max({0.0, octave_term(static_cast<double>(min_lag - 1)), octave_term(static_cast<double>(max_lag + 1))});
    const double skip_margin = 2.0 * p.voiced_unvoiced_cost * time_corr + 1e-6;
    const bool bound_holds = p.octave_cost >= 0.0 && p.octave_jump_cost >= 0.0 && p.voiced_unvoiced_cost >= 0.0;

    // Frames go in chunks: unvoiced candidates and windowed segments first, the autocorrelations
    // four at a time, then the Viterbi step per frame in order.
    constexpr std::size_t kChunk = 128;
    std::vector<float> seg(static_cast<std::size_t>(win_len));
    std::vector<float> slot_ac(lags);  // one slot's autocorrelation at a time
    std::vector<std::size_t> slot_frame;  // chunk-relative frame of each filled slot
    std::vector<Candidate> chunk_cands(kChunk * mc);
    std::vector<int> chunk_ncand(kChunk);

    // The normalised autocorrelation r(lag) = (ac / ac0) / (wac / wac0): the window's term once, and
    // a frame's r for all lags in one loop the compiler vectorises (element-wise, so the same bits as
    // one lag at a time); the peak search then only compares.
    std::vector<double> window_r(lags), frame_r(lags);
    for (std::size_t lag = 0; lag < lags; ++lag) window_r[lag] = static_cast<double>(wac[lag] / wac0);
    auto find_candidates = [&](const float* ac, Candidate* c, int& count) {
        const float ac0 = ac[0];
        if (!(ac0 > 0.0f)) return;
        const std::size_t r_end = std::min(lags, static_cast<std::size_t>(max_lag) + 1);
        for (std::size_t lag = static_cast<std::size_t>(min_lag - 1); lag < r_end; ++lag)
            frame_r[lag] = static_cast<double>(ac[lag] / ac0) / window_r[lag];
        auto r_at = [&](std::ptrdiff_t lag) { return frame_r[static_cast<std::size_t>(lag)]; };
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
    };
    auto flush_batch = [&]() {
        if (slot_frame.empty()) return;
        autocorrelate();
        for (std::size_t s = 0; s < slot_frame.size(); ++s) {
            for (std::size_t lag = 0; lag < lags; ++lag) slot_ac[lag] = batch.at(static_cast<int>(s), lag);
            const std::size_t i = slot_frame[s];
            find_candidates(slot_ac.data(), &chunk_cands[i * mc], chunk_ncand[i]);
        }
        slot_frame.clear();
        batch.clear();
    };

    // Viterbi over the candidates (maximise total strength minus transition costs), streamed: a frame
    // with only its unvoiced candidate is on every path, so at each such frame the path behind it is
    // final and is traced back at once. Only the frames since the last one are kept (a voiced stretch,
    // not the whole file), in buffers reused across stretches. The scores are accumulated exactly as a
    // whole-file Viterbi would, so the result is the same.
    std::vector<Candidate> cands;  // frames span_start.. of the current stretch, max_cand each
    std::vector<int> back, ncand;
    std::vector<double> score(mc), next(mc);
    std::size_t span_start = 0;
    auto trace_back = [&](std::size_t last, int k) {  // frames last down to span_start
        for (std::size_t f = last + 1; f-- > span_start;) {
            const std::size_t i = f - span_start;
            const Candidate& c = cands[i * mc + static_cast<std::size_t>(k)];
            out.f0_hz.values[f] = c.f0;
            out.strength[f] = c.f0 > 0.0f ? c.r : 0.0f;
            if (f > span_start) k = back[i * mc + static_cast<std::size_t>(k)];
        }
    };
    auto viterbi_step = [&](std::size_t f, const Candidate* frame_cands, int count) {
        const std::size_t i_f = f - span_start;
        cands.resize((i_f + 1) * mc);
        ncand.resize(i_f + 1);
        back.resize((i_f + 1) * mc);
        Candidate* c = &cands[i_f * mc];
        std::copy(frame_cands, frame_cands + count, c);
        ncand[i_f] = count;
        if (f == 0) {
            for (int k = 0; k < count; ++k) score[k] = c[k].strength;
        } else {
            const Candidate* prev = &cands[(i_f - 1) * mc];
            const int nprev = ncand[i_f - 1];
            for (int k = 0; k < count; ++k) {
                double best = -std::numeric_limits<double>::infinity();
                int arg = 0;
                for (int j = 0; j < nprev; ++j) {
                    double cost = 0.0;
                    const bool pv = prev[j].f0 > 0.0f, cv = c[k].f0 > 0.0f;
                    if (pv && cv) cost = p.octave_jump_cost * std::abs(std::log2(static_cast<double>(c[k].f0 / prev[j].f0)));
                    else if (pv != cv) cost = p.voiced_unvoiced_cost;
                    const double s = score[j] - cost * time_corr;
                    if (s > best) {
                        best = s;
                        arg = j;
                    }
                }
                next[k] = best + c[k].strength;
                back[i_f * mc + static_cast<std::size_t>(k)] = arg;
            }
            std::swap(score, next);
        }
        if (count == 1) {  // the path goes through this frame's only candidate
            trace_back(f, 0);
            // This frame stays as the first of the next stretch (the next frame's back pointers refer to it).
            std::copy(c, c + 1, cands.begin());
            span_start = f;
            cands.resize(mc);
            ncand.assign(1, 1);
            back.resize(mc);
        }
    };

    for (std::size_t chunk_start = 0; chunk_start < frames; chunk_start += kChunk) {
        const std::size_t chunk_len = std::min(kChunk, frames - chunk_start);
        for (std::size_t i = 0; i < chunk_len; ++i) {
            const std::size_t f = chunk_start + i;
            const auto centre = static_cast<std::ptrdiff_t>(std::llround(static_cast<double>(f) * hop * rate));
            const std::ptrdiff_t start = centre - win_len / 2;
            if (start >= 0 && start + win_len <= n) {
                std::copy(x.begin() + start, x.begin() + start + win_len, seg.begin());
            } else {
                for (std::ptrdiff_t k = 0; k < win_len; ++k) {
                    const std::ptrdiff_t j = start + k;
                    seg[k] = (j >= 0 && j < n) ? x[j] : 0.0f;
                }
            }
            // The peak of the mean-removed segment, which is stored as float: rounding to float is
            // monotonic too, so it is at the segment's extremes.
            const double mean = mean_of(seg.data(), seg.size());
            const auto [lo, hi] = extremes(seg.data(), seg.size());
            for (float& v : seg) v = static_cast<float>(v - mean);
            const double local_peak = std::max(std::abs(static_cast<double>(static_cast<float>(lo - mean))),
                                               std::abs(static_cast<double>(static_cast<float>(hi - mean))));
            Candidate* c = &chunk_cands[i * mc];
            const double rel = global_peak > 0.0 ? local_peak / global_peak : 0.0;
            c[0] = Candidate{0.0f, 0.0f, static_cast<float>(p.voicing_threshold + std::max(0.0, 2.0 - rel / unvoiced_scale))};
            chunk_ncand[i] = 1;
            if (local_peak > 0.0 && rel > 0.5 * unvoiced_scale &&
                (!bound_holds || static_cast<double>(c[0].strength) - best_voiced <= skip_margin)) {
                for (std::ptrdiff_t k = 0; k < win_len; ++k) seg[k] *= window[k];
                batch.set(static_cast<int>(slot_frame.size()), seg.data(), seg.size());
                slot_frame.push_back(i);
                if (slot_frame.size() == LaneFft::kSlots) flush_batch();
            }
        }
        flush_batch();
        for (std::size_t i = 0; i < chunk_len; ++i) viterbi_step(chunk_start + i, &chunk_cands[i * mc], chunk_ncand[i]);
    }
    int k = 0;
    for (int j = 1; j < ncand[frames - 1 - span_start]; ++j)
        if (score[j] > score[k]) k = j;
    trace_back(frames - 1, k);
    return out;
}

}  // namespace promanim::analysis
