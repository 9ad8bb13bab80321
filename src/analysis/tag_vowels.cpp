// Per-vowel stress tags of Figure 1: duration, F0 statistics and contour [17], intensity statistics and
// contour [18]. F0 frames count when their centre lies inside [onset, offset]; slope is the
// least-squares line through the voiced frames in semitones per second (needs two voiced frames).
#include <algorithm>
#include <cmath>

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

}  // namespace promanim::analysis
