// Per-vowel stress tags of Figure 1: duration, F0 statistics and contour [17], intensity statistics and
// contour [18]. F0 frames count when their centre lies inside [onset, offset]; slope is the
// least-squares line through the voiced frames in semitones per second (needs two voiced frames).
// The broadband energy is the stress correlate the vowel band cannot see: stressed vowels are louder
// across the spectrum (flatter tilt), not only in the first formant's band (Sluijter & van Heuven 1996),
// and longer. Two more measures of the same family: the spectral emphasis (the share of that energy
// above ~1 kHz) and the energy of the syllable nucleus, the stretch around the vowel that stays near its
// loudest level (the vowel detector's interval is the vowel band's, tighter than the syllable's loudness).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "analysis/analysis_internal.hpp"

namespace promanim::analysis {

namespace {
// Frames of `c` whose times fall inside [a, b]; at least the nearest frame.
std::pair<std::size_t, std::size_t> frames_in(const Contour& c, double a, double b) {
    const std::size_t n = c.values.size();
    auto lo = static_cast<std::ptrdiff_t>(std::ceil((a - c.start_s) / c.step_s - 1e-9));
    auto hi = static_cast<std::ptrdiff_t>(std::floor((b - c.start_s) / c.step_s + 1e-9));
    lo = std::clamp<std::ptrdiff_t>(lo, 0, static_cast<std::ptrdiff_t>(n) - 1);
    hi = std::clamp<std::ptrdiff_t>(hi, 0, static_cast<std::ptrdiff_t>(n) - 1);
    if (hi < lo) {
        const auto mid = std::clamp<std::ptrdiff_t>(std::llround((0.5 * (a + b) - c.start_s) / c.step_s), 0, static_cast<std::ptrdiff_t>(n) - 1);
        lo = hi = mid;
    }
    return {static_cast<std::size_t>(lo), static_cast<std::size_t>(hi)};
}

Contour slice(const Contour& c, std::size_t lo, std::size_t hi) {
    Contour s;
    s.step_s = c.step_s;
    s.start_s = c.time_at(lo);
    s.values.assign(c.values.begin() + static_cast<std::ptrdiff_t>(lo), c.values.begin() + static_cast<std::ptrdiff_t>(hi) + 1);
    return s;
}
}  // namespace

void tag_vowels(std::vector<Vowel>& vowels, const Contour& intensity, const PitchTrack& pitch) {
    for (auto& v : vowels) {
        if (!intensity.values.empty()) {
            const auto [lo, hi] = frames_in(intensity, v.onset_s, v.offset_s);
            v.intensity_contour = slice(intensity, lo, hi);
            double s = 0.0;
            for (float x : v.intensity_contour.values) s += x;
            v.intensity_mean_db = s / static_cast<double>(v.intensity_contour.values.size());
        }
        if (pitch.f0_hz.values.empty()) continue;
        const auto [lo, hi] = frames_in(pitch.f0_hz, v.onset_s, v.offset_s);
        v.f0_contour = slice(pitch.f0_hz, lo, hi);
        double sum = 0.0, mn = 1e9, mx = 0.0;
        double st = 0.0, stt = 0.0, sy = 0.0, sty = 0.0;
        std::size_t count = 0;
        for (std::size_t i = lo; i <= hi; ++i) {
            const double f = pitch.f0_hz.values[i];
            if (f <= 0.0) continue;
            sum += f;
            mn = std::min(mn, f);
            mx = std::max(mx, f);
            const double t = pitch.f0_hz.time_at(i), y = 12.0 * std::log2(f / 100.0);
            st += t; stt += t * t; sy += y; sty += t * y;
            ++count;
        }
        if (count == 0) continue;
        const double c = static_cast<double>(count);
        v.f0_mean_hz = sum / c;
        v.f0_min_hz = mn;
        v.f0_max_hz = mx;
        const double den = c * stt - st * st;
        v.f0_slope_st_per_s = count >= 2 && den > 0.0 ? (c * sty - st * sy) / den : 0.0;
    }
}

namespace {
// One section of a high-pass biquad (RBJ cookbook), transposed direct form II in double precision.
struct HighPass {
    double b0 = 0.0, b1 = 0.0, b2 = 0.0, a1 = 0.0, a2 = 0.0, s1 = 0.0, s2 = 0.0;
    HighPass(double hz, double rate, double q) {
        const double w0 = 2.0 * std::numbers::pi * hz / rate, c = std::cos(w0), alpha = std::sin(w0) / (2.0 * q);
        const double a0 = 1.0 + alpha;
        b0 = b2 = 0.5 * (1.0 + c) / a0;
        b1 = -(1.0 + c) / a0;
        a1 = -2.0 * c / a0;
        a2 = (1.0 - alpha) / a0;
    }
    double operator()(double x) {
        const double y = b0 * x + s1;
        s1 = b1 * x - a1 * y + s2;
        s2 = b2 * x - a2 * y;
        return y;
    }
};

struct WindowedEnergy {
    double all = 0.0;   // energy of the Hann-windowed, DC-removed samples, FS^2 s
    double high = 0.0;  // the same after the high-pass (when asked for)
};

// Energy of x[a, b) with its DC offset removed and a Hann window over it, divided by the rate (a time
// integral, the same at every sample rate); with high_hz > 0 also of the same samples through a 4th-order
// Butterworth high-pass at high_hz (two biquads, Q = 1 / (2 cos(pi/8)) and 1 / (2 cos(3 pi/8))), run
// from rest at a: the window is ~0 there, so the filter's start-up transient does not count.
WindowedEnergy windowed_energy(const std::vector<float>& x, std::ptrdiff_t a, std::ptrdiff_t b, double rate,
                               double high_hz) {
    WindowedEnergy out;
    const std::ptrdiff_t len = b - a;
    if (len < 2) return out;
    double mean = 0.0;
    for (std::ptrdiff_t i = a; i < b; ++i) mean += x[static_cast<std::size_t>(i)];
    mean /= static_cast<double>(len);
    const bool high = high_hz > 0.0;
    HighPass h1(high ? high_hz : 1.0, rate, 0.5 / std::cos(std::numbers::pi / 8.0));
    HighPass h2(high ? high_hz : 1.0, rate, 0.5 / std::cos(3.0 * std::numbers::pi / 8.0));
    // cos of the Hann phase by rotation, not one std::cos per sample (a vowel is at most a few
    // thousand samples, so the rounding drift stays near 1e-13).
    const double step = 2.0 * std::numbers::pi / static_cast<double>(len);
    const double cos_step = std::cos(step), sin_step = std::sin(step);
    double c = std::cos(0.5 * step), s = std::sin(0.5 * step);
    for (std::ptrdiff_t i = 0; i < len; ++i) {
        const double w = 0.5 - 0.5 * c;
        const double y = x[static_cast<std::size_t>(a + i)] - mean;
        out.all += w * w * y * y;
        if (high) {
            const double z = h2(h1(y));
            out.high += w * w * z * z;
        }
        const double c_next = c * cos_step - s * sin_step;
        s = s * cos_step + c * sin_step;
        c = c_next;
    }
    out.all /= rate;
    out.high /= rate;
    return out;
}

double energy_db(double e) { return 10.0 * std::log10(std::max(1e-15, e)); }
}  // namespace

void measure_broadband(std::span<Vowel> vowels, const std::vector<float>& x, double rate, double emphasis_hz) {
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    // The high band needs room below the Nyquist frequency (the decimation filter's edge is 0.45 of it).
    const double high_hz = emphasis_hz > 0.0 && emphasis_hz < 0.45 * rate ? emphasis_hz : 0.0;
    for (auto& v : vowels) {
        const auto a = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(std::floor(v.onset_s * rate)), 0, n);
        const auto b = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(std::ceil(v.offset_s * rate)), a, n);
        v.emphasis_db.reset();
        if (b - a < 2) { v.broadband_db = -150.0; continue; }
        // DC removed over the vowel (a recorder's offset is not loudness). Energy, not power: level
        // and duration together, as perceived loudness integrates over ~200 ms; the Hann window
        // favours the vowel's centre over the consonant transitions at its edges. (Measured on the dev
        // corpus: energy beats mean power and plain-w weighting for accent detection.)
        const WindowedEnergy e = windowed_energy(x, a, b, rate, high_hz);
        v.broadband_db = energy_db(e.all);
        // Spectral emphasis (Sluijter & van Heuven 1996): a stressed vowel is louder above ~1 kHz
        // relative to the whole band (flatter tilt), a correlate of stress rather than of overall level.
        if (high_hz > 0.0 && e.all > 1e-15) v.emphasis_db = energy_db(e.high) - v.broadband_db;
    }
}

void measure_nucleus(std::vector<Vowel>& vowels, std::size_t begin, std::size_t end, const std::vector<float>& x,
                     double rate, const EnvelopeParams& frames, double drop_db) {
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    const double hop = frames.hop_ms / 1000.0;
    const auto half = std::max<std::ptrdiff_t>(1, std::llround(frames.window_ms / 2000.0 * rate));
    const auto last = static_cast<std::ptrdiff_t>(std::floor(static_cast<double>(n) / rate / hop));
    // Mean power of the window centred on frame f (time f * hop, as the RMS envelope), in dB; the
    // window is cut at the ends of the signal.
    const auto level = [&](std::ptrdiff_t f) {
        const auto c = static_cast<std::ptrdiff_t>(std::llround(static_cast<double>(f) * hop * rate));
        const std::ptrdiff_t a = std::max<std::ptrdiff_t>(0, c - half), b = std::min(n, c + half);
        // Four interleaved partial sums (a fixed order, so the same bits everywhere; independent chains
        // instead of one long dependent one).
        double e[4] = {0.0, 0.0, 0.0, 0.0};
        std::ptrdiff_t i = a;
        for (; i + 4 <= b; i += 4)
            for (int l = 0; l < 4; ++l) {
                const double y = x[static_cast<std::size_t>(i + l)];
                e[l] += y * y;
            }
        for (; i < b; ++i) e[0] += static_cast<double>(x[static_cast<std::size_t>(i)]) * x[static_cast<std::size_t>(i)];
        return 10.0 * std::log10(std::max(1e-12, ((e[0] + e[1]) + (e[2] + e[3])) / static_cast<double>(2 * half)));
    };
    for (std::size_t i = begin; i < end; ++i) {
        Vowel& v = vowels[i];
        v.nucleus_onset_s = v.onset_s;
        v.nucleus_offset_s = v.offset_s;
        if (n < 2 || last < 0) { v.nucleus_db = -150.0; continue; }
        // Frames strictly between the neighbouring vowels' peaks: a nucleus never takes in the next one.
        const double lo_t = i > 0 ? vowels[i - 1].peak_s : -1.0;
        const double hi_t = i + 1 < vowels.size() ? vowels[i + 1].peak_s : 1e300;
        const std::ptrdiff_t flo = std::max<std::ptrdiff_t>(0, static_cast<std::ptrdiff_t>(std::floor(lo_t / hop)) + 1);
        const std::ptrdiff_t fhi = std::min<std::ptrdiff_t>(
            last, hi_t > 1e299 ? last : static_cast<std::ptrdiff_t>(std::ceil(hi_t / hop)) - 1);
        // The loudest frame inside the vowel (the nearest to its peak when none is), then outwards while
        // the level stays within drop_db of it.
        std::ptrdiff_t a = std::max(flo, static_cast<std::ptrdiff_t>(std::ceil(v.onset_s / hop)));
        std::ptrdiff_t b = std::min(fhi, static_cast<std::ptrdiff_t>(std::floor(v.offset_s / hop)));
        if (b < a) a = b = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(std::llround(v.peak_s / hop)), flo, std::max(flo, fhi));
        std::ptrdiff_t k = a;
        double top = level(a);
        for (std::ptrdiff_t f = a + 1; f <= b; ++f) {
            const double l = level(f);
            if (l > top) top = l, k = f;
        }
        std::ptrdiff_t s = k, e = k;
        while (s > flo && level(s - 1) > top - drop_db) --s;
        while (e < fhi && level(e + 1) > top - drop_db) ++e;
        // Samples from half a hop before the first frame to half a hop after the last.
        const auto sa = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(std::floor((static_cast<double>(s) - 0.5) * hop * rate)), 0, n);
        const auto sb = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(std::ceil((static_cast<double>(e) + 0.5) * hop * rate)), sa, n);
        v.nucleus_db = sb - sa < 2 ? -150.0 : energy_db(windowed_energy(x, sa, sb, rate, 0.0).all);
        if (sb - sa >= 2) {
            v.nucleus_onset_s = static_cast<double>(sa) / rate;
            v.nucleus_offset_s = static_cast<double>(sb) / rate;
        }
    }
}

void measure_nucleus_f0(std::vector<Vowel>& vowels, const PitchTrack& pitch) {
    for (auto& v : vowels) {
        v.nucleus_f0_max_hz.reset();
        if (pitch.f0_hz.values.empty()) continue;
        const Contour& c = pitch.f0_hz;
        // Frames whose centre lies inside the span (none when it is shorter than a hop: then no value).
        const auto lo = std::max<std::ptrdiff_t>(0, static_cast<std::ptrdiff_t>(std::ceil((v.nucleus_onset_s - c.start_s) / c.step_s - 1e-9)));
        const auto hi = std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(c.values.size()) - 1,
                                                 static_cast<std::ptrdiff_t>(std::floor((v.nucleus_offset_s - c.start_s) / c.step_s + 1e-9)));
        double mx = 0.0;
        for (std::ptrdiff_t i = lo; i <= hi; ++i) mx = std::max(mx, static_cast<double>(c.values[static_cast<std::size_t>(i)]));
        if (mx > 0.0) v.nucleus_f0_max_hz = mx;
    }
}

}  // namespace promanim::analysis
