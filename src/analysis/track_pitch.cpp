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
#include <condition_variable>
#include <exception>
#include <limits>
#include <mutex>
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

// Everything a frame's candidates depend on besides the signal, fixed before the first frame.
struct Setup {
    const std::vector<float>* x = nullptr;
    std::ptrdiff_t n = 0;
    double rate = 0.0, hop = 0.0;
    const PitchParams* p = nullptr;
    std::ptrdiff_t win_len = 0, min_lag = 0, max_lag = 0;
    std::size_t nfft = 0, lags = 0, mc = 0, frames = 0;
    int max_cand = 0;
    std::vector<float> window;
    double global_peak = 0.0, unvoiced_scale = 0.0, best_voiced = 0.0, skip_margin = 0.0;
    bool bound_holds = false;
};

// Frames go in chunks: unvoiced candidates and windowed segments first, the autocorrelations four at a
// time. One finder per thread; a chunk's candidates are the same bits from any finder: every lane of
// LaneFft is computed on its own, and every set() writes a slot's first win_len values, beyond which
// nothing is ever written (zero since construction), so a filled lane's input is its frame alone and
// the batch needs no clear() between flushes (a lane left from an earlier batch is computed, not read).
constexpr std::size_t kChunk = 128;

class Finder {
public:
    explicit Finder(const Setup& s)
        : s_(s), batch_(s.nfft), seg_(static_cast<std::size_t>(s.win_len)), slot_ac_(s.lags), window_r_(s.lags), frame_r_(s.lags) {
        batch_.set(0, s.window.data(), s.window.size());
        autocorrelate();
        std::vector<float> wac(s.lags);
        for (std::size_t lag = 0; lag < s.lags; ++lag) wac[lag] = batch_.at(0, lag);
        const float wac0 = wac[0];
        // The normalised autocorrelation r(lag) = (ac / ac0) / (wac / wac0): the window's term once, and
        // a frame's r for all lags in one loop the compiler vectorises (element-wise, so the same bits as
        // one lag at a time); the peak search then only compares.
        for (std::size_t lag = 0; lag < s.lags; ++lag) window_r_[lag] = static_cast<double>(wac[lag] / wac0);
    }

    // Candidates of frames chunk_start .. chunk_start + chunk_len - 1 into c (max_cand per frame) and count.
    void chunk(std::size_t chunk_start, std::size_t chunk_len, Candidate* chunk_cands, int* chunk_ncand) {
        const Setup& s = s_;
        const PitchParams& p = *s.p;
        const std::vector<float>& x = *s.x;
        for (std::size_t i = 0; i < chunk_len; ++i) {
            const std::size_t f = chunk_start + i;
            const auto centre = static_cast<std::ptrdiff_t>(std::llround(static_cast<double>(f) * s.hop * s.rate));
            const std::ptrdiff_t start = centre - s.win_len / 2;
            if (start >= 0 && start + s.win_len <= s.n) {
                std::copy(x.begin() + start, x.begin() + start + s.win_len, seg_.begin());
            } else {
                for (std::ptrdiff_t k = 0; k < s.win_len; ++k) {
                    const std::ptrdiff_t j = start + k;
                    seg_[k] = (j >= 0 && j < s.n) ? x[j] : 0.0f;
                }
            }
            // The peak of the mean-removed segment, which is stored as float: rounding to float is
            // monotonic too, so it is at the segment's extremes.
            const double mean = mean_of(seg_.data(), seg_.size());
            const auto [lo, hi] = extremes(seg_.data(), seg_.size());
            for (float& v : seg_) v = static_cast<float>(v - mean);
            const double local_peak = std::max(std::abs(static_cast<double>(static_cast<float>(lo - mean))),
                                               std::abs(static_cast<double>(static_cast<float>(hi - mean))));
            Candidate* c = &chunk_cands[i * s.mc];
            const double rel = s.global_peak > 0.0 ? local_peak / s.global_peak : 0.0;
            c[0] = Candidate{0.0f, 0.0f, static_cast<float>(p.voicing_threshold + std::max(0.0, 2.0 - rel / s.unvoiced_scale))};
            chunk_ncand[i] = 1;
            if (local_peak > 0.0 && rel > 0.5 * s.unvoiced_scale &&
                (!s.bound_holds || static_cast<double>(c[0].strength) - s.best_voiced <= s.skip_margin)) {
                for (std::ptrdiff_t k = 0; k < s.win_len; ++k) seg_[k] *= s.window[k];
                batch_.set(static_cast<int>(slot_frame_.size()), seg_.data(), seg_.size());
                slot_frame_.push_back(i);
                if (slot_frame_.size() == LaneFft::kSlots) flush(chunk_cands, chunk_ncand);
            }
        }
        flush(chunk_cands, chunk_ncand);
    }

private:
    void autocorrelate() {  // forward, |X|^2, inverse, four frames at a time
        batch_.forward();
        batch_.square_magnitudes();
        batch_.inverse();
    }

    void find_candidates(const float* ac, Candidate* c, int& count) {
        const Setup& s = s_;
        const PitchParams& p = *s.p;
        const float ac0 = ac[0];
        if (!(ac0 > 0.0f)) return;
        const std::size_t r_end = std::min(s.lags, static_cast<std::size_t>(s.max_lag) + 1);
        for (std::size_t lag = static_cast<std::size_t>(s.min_lag - 1); lag < r_end; ++lag)
            frame_r_[lag] = static_cast<double>(ac[lag] / ac0) / window_r_[lag];
        auto r_at = [&](std::ptrdiff_t lag) { return frame_r_[static_cast<std::size_t>(lag)]; };
        double rm = r_at(s.min_lag - 1), r0 = r_at(s.min_lag);
        for (std::ptrdiff_t lag = s.min_lag; lag < s.max_lag; ++lag) {
            const double rp = r_at(lag + 1);
            if (r0 > rm && r0 >= rp && r0 > 0.5 * p.voicing_threshold) {
                const double d = parabolic_offset(rm, r0, rp);
                double r = r0 + 0.25 * (rp - rm) * d;
                if (r > 1.0) r = 1.0 / r;
                const double lag_s = (static_cast<double>(lag) + d) / s.rate;
                const double strength = r - p.octave_cost * std::log2(p.floor_hz * lag_s);
                Candidate cand{static_cast<float>(1.0 / lag_s), static_cast<float>(r), static_cast<float>(strength)};
                if (count < s.max_cand) {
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

    void flush(Candidate* chunk_cands, int* chunk_ncand) {
        if (slot_frame_.empty()) return;
        autocorrelate();
        for (std::size_t slot = 0; slot < slot_frame_.size(); ++slot) {
            for (std::size_t lag = 0; lag < s_.lags; ++lag) slot_ac_[lag] = batch_.at(static_cast<int>(slot), lag);
            const std::size_t i = slot_frame_[slot];
            find_candidates(slot_ac_.data(), &chunk_cands[i * s_.mc], chunk_ncand[i]);
        }
        slot_frame_.clear();
    }

    const Setup& s_;
    LaneFft batch_;
    std::vector<float> seg_, slot_ac_;  // one slot's autocorrelation at a time
    std::vector<std::size_t> slot_frame_;  // chunk-relative frame of each filled slot
    std::vector<double> window_r_, frame_r_;
};
}  // namespace

// The chunks shared between the tracker and its helpers (PitchHelp): chunks below `front` are the
// tracker's own, chunks from `back` on were taken by helpers, which fill `done` in any order.
struct PitchHelp::State {
    std::mutex m;
    std::condition_variable cv;
    const Setup* setup = nullptr;  // set while the tracker runs
    bool closed = false;
    std::size_t front = 0, back = 0, in_hand = 0;
    struct Chunk {
        enum class Status : unsigned char { Pending, Ready, Failed } status = Status::Pending;
        std::vector<Candidate> cands;
        std::vector<int> ncand;
    };
    std::vector<Chunk> chunks;
};

PitchHelp::PitchHelp() : s_(std::make_unique<State>()) {}
PitchHelp::~PitchHelp() { close(); }

void PitchHelp::close() {
    std::unique_lock lock(s_->m);
    s_->closed = true;
    s_->setup = nullptr;
    s_->cv.notify_all();
    s_->cv.wait(lock, [&] { return s_->in_hand == 0; });
}

void PitchHelp::help() {
    State& st = *s_;
    std::unique_lock lock(st.m);
    st.cv.wait(lock, [&] { return st.setup != nullptr || st.closed; });
    std::unique_ptr<Finder> finder;
    while (!st.closed && st.back > st.front) {
        const std::size_t c = --st.back;
        ++st.in_hand;
        const Setup& s = *st.setup;
        lock.unlock();
        State::Chunk::Status status = State::Chunk::Status::Ready;
        std::vector<Candidate> cands;
        std::vector<int> ncand;
        try {
            if (!finder) finder = std::make_unique<Finder>(s);
            const std::size_t begin = c * kChunk, len = std::min(kChunk, s.frames - begin);
            cands.resize(len * s.mc);
            ncand.resize(len);
            finder->chunk(begin, len, cands.data(), ncand.data());
        } catch (...) {  // out of memory: the tracker computes the chunk itself
            status = State::Chunk::Status::Failed;
        }
        lock.lock();
        State::Chunk& chunk = st.chunks[c];
        chunk.cands = std::move(cands);
        chunk.ncand = std::move(ncand);
        chunk.status = status;
        --st.in_hand;
        st.cv.notify_all();
    }
}

PitchTrack track_pitch(const std::vector<float>& x, double rate, const PitchParams& p, PitchHelp* help) {
    Setup s;
    struct Closer {  // helpers stop, and chunks in their hands are finished, before the set-up goes
        PitchHelp* help;
        ~Closer() {
            if (help) help->close();
        }
    } closer{help};
    PitchTrack out;
    out.f0_hz.step_s = p.hop_ms / 1000.0;
    if (x.empty() || rate <= 0.0) return out;
    s.x = &x;
    s.p = &p;
    s.rate = rate;
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    s.n = n;
    const double hop = p.hop_ms / 1000.0;
    s.hop = hop;
    const auto frames = static_cast<std::size_t>(std::floor(static_cast<double>(n - 1) / rate / hop)) + 1;
    s.frames = frames;
    out.f0_hz.values.assign(frames, 0.0f);
    out.strength.assign(frames, 0.0f);

    const auto win_len = std::max<std::ptrdiff_t>(8, std::llround(p.periods_per_window / p.floor_hz * rate));
    const auto min_lag = std::max<std::ptrdiff_t>(2, static_cast<std::ptrdiff_t>(std::floor(rate / p.ceiling_hz)));
    const auto max_lag = std::min<std::ptrdiff_t>(win_len / 2, static_cast<std::ptrdiff_t>(std::ceil(rate / p.floor_hz)));
    s.win_len = win_len;
    s.min_lag = min_lag;
    s.max_lag = max_lag;
    std::size_t nfft = 1;
    while (nfft < static_cast<std::size_t>(win_len + max_lag + 2)) nfft <<= 1;
    s.nfft = nfft;

    s.window.resize(static_cast<std::size_t>(win_len));
    for (std::ptrdiff_t i = 0; i < win_len; ++i)
        s.window[i] = static_cast<float>(0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * (static_cast<double>(i) + 0.5) / static_cast<double>(win_len)));

    // Lags min_lag - 1 .. max_lag + 1 are read below.
    s.lags = static_cast<std::size_t>(max_lag + 2);

    const double mean_all = mean_of(x.data(), x.size());
    s.global_peak = peak_deviation(x.data(), x.size(), mean_all);

    s.max_cand = std::max(2, p.max_candidates);
    const auto mc = static_cast<std::size_t>(s.max_cand);
    s.mc = mc;
    s.unvoiced_scale = p.silence_threshold / (1.0 + p.voicing_threshold);
    const double time_corr = 0.01 / hop;
    // A frame whose unvoiced candidate outscores the strongest voiced candidate it could have (r <= 1,
    // at the shortest lag, which the octave cost favours most) by more than two voiced/unvoiced
    // transitions is unvoiced on the best path into every candidate of the next frame, so its voiced
    // candidates can never be chosen: it gets no autocorrelation. The margin keeps the rounding of the
    // path scores from mattering. Below half the silence level (the rule before this bound, kept so
    // that no parameter set changes) the same holds. The bound needs non-negative costs (the profile's
    // ranges); the strength r - octave_cost * log2(floor * lag) is largest at one end of the lag range.
    auto octave_term = [&](double lag) { return -p.octave_cost * std::log2(p.floor_hz * lag / rate); };
    s.best_voiced = 1.0 + std::max({0.0, octave_term(static_cast<double>(min_lag - 1)), octave_term(static_cast<double>(max_lag + 1))});
    s.skip_margin = 2.0 * p.voiced_unvoiced_cost * time_corr + 1e-6;
    s.bound_holds = p.octave_cost >= 0.0 && p.octave_jump_cost >= 0.0 && p.voiced_unvoiced_cost >= 0.0;

    Finder finder(s);
    std::vector<Candidate> chunk_cands(kChunk * mc);
    std::vector<int> chunk_ncand(kChunk);
    const std::size_t chunks = (frames + kChunk - 1) / kChunk;
    if (help) {  // helpers may take chunks from the end from now on
        PitchHelp::State& st = help->state();
        std::lock_guard lock(st.m);
        if (!st.closed) {
            st.chunks.resize(chunks);
            st.front = 0;
            st.back = chunks;
            st.setup = &s;
            st.cv.notify_all();
        }
    }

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
                    const double sc = score[j] - cost * time_corr;
                    if (sc > best) {
                        best = sc;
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

    for (std::size_t chunk = 0; chunk < chunks; ++chunk) {
        const std::size_t chunk_start = chunk * kChunk;
        const std::size_t chunk_len = std::min(kChunk, frames - chunk_start);
        const Candidate* frame_cands = chunk_cands.data();
        const int* frame_ncand = chunk_ncand.data();
        std::vector<Candidate> taken_cands;
        std::vector<int> taken_ncand;
        bool mine = true;
        if (help) {  // the chunk is the tracker's unless a helper took it: then wait for it
            PitchHelp::State& st = help->state();
            std::unique_lock lock(st.m);
            if (st.setup == &s && chunk >= st.back) {
                st.cv.wait(lock, [&] { return st.chunks[chunk].status != PitchHelp::State::Chunk::Status::Pending; });
                if (st.chunks[chunk].status == PitchHelp::State::Chunk::Status::Ready) {
                    mine = false;
                    taken_cands = std::move(st.chunks[chunk].cands);
                    taken_ncand = std::move(st.chunks[chunk].ncand);
                    frame_cands = taken_cands.data();
                    frame_ncand = taken_ncand.data();
                }
            } else {
                st.front = chunk + 1;
            }
        }
        if (mine) finder.chunk(chunk_start, chunk_len, chunk_cands.data(), chunk_ncand.data());
        for (std::size_t i = 0; i < chunk_len; ++i) viterbi_step(chunk_start + i, &frame_cands[i * mc], frame_ncand[i]);
    }
    int k = 0;
    for (int j = 1; j < ncand[frames - 1 - span_start]; ++j)
        if (score[j] > score[k]) k = j;
    trace_back(frames - 1, k);
    return out;
}

}  // namespace promanim::analysis
