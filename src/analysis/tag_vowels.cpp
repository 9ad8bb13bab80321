// Per-vowel stress tags of Figure 1: duration, F0 statistics and contour [17], intensity statistics and
// contour [18]. F0 frames count when their centre lies inside [onset, offset]; slope is the
// least-squares line through the voiced frames in semitones per second (needs two voiced frames).
// The broadband energy is the stress correlate the vowel band cannot see: stressed vowels are louder
// across the spectrum (flatter tilt), not only in the first formant's band (Sluijter & van Heuven 1996),
// and longer.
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

void measure_broadband(std::span<Vowel> vowels, const std::vector<float>& x, double rate) {
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    for (auto& v : vowels) {
        const auto a = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(std::floor(v.onset_s * rate)), 0, n);
        const auto b = std::clamp<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(std::ceil(v.offset_s * rate)), a, n);
        const std::ptrdiff_t len = b - a;
        if (len < 2) { v.broadband_db = -150.0; continue; }
        // DC removed over the vowel (a recorder's offset is not loudness). Energy, not power: level
        // and duration together, as perceived loudness integrates over ~200 ms; the Hann window
        // favours the vowel's centre over the consonant transitions at its edges. Dividing by the
        // rate makes it a time integral, the same at every sample rate. (Measured on the dev corpus:
        // energy beats mean power and plain-w weighting for accent detection.)
        double mean = 0.0;
        for (std::ptrdiff_t i = a; i < b; ++i) mean += x[static_cast<std::size_t>(i)];
        mean /= static_cast<double>(len);
        double energy = 0.0;
        // cos of the Hann phase by rotation, not one std::cos per sample (a vowel is at most a few
        // thousand samples, so the rounding drift stays near 1e-13).
        const double step = 2.0 * std::numbers::pi / static_cast<double>(len);
        const double cos_step = std::cos(step), sin_step = std::sin(step);
        double c = std::cos(0.5 * step), s = std::sin(0.5 * step);
        for (std::ptrdiff_t i = 0; i < len; ++i) {
            const double w = 0.5 - 0.5 * c;
            const double y = x[static_cast<std::size_t>(a + i)] - mean;
            energy += w * w * y * y;
            const double c_next = c * cos_step - s * sin_step;
            s = s * cos_step + c * sin_step;
            c = c_next;
        }
        v.broadband_db = 10.0 * std::log10(std::max(1e-15, energy / rate));
    }
}

}  // namespace promanim::analysis
