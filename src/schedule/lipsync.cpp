// Section 5.4, lip synchronisation. The paper drives the jaw from audioop's RMS and smooths the curve
// with Maya's filterCurve; that keeps the mouth open through /m/, /b/, /p/ (a nasal or a voiced stop is
// loud) and makes /i/ and /a/ look alike. The acoustic source (the default) keeps the paper's amplitude
// jaw and adds, from the signal alone and so in any language (docs/scheduler.md "Lip sync"):
//   1. vowel height: the jaw opens by the vowel's F1 (close vowels ~half as wide as open ones),
//      interpolated from vowel peak to vowel peak, so the jaw glides between vowel heights;
//   2. consonants, frame by frame, from the band levels measured against the nearby vowel (the loudest
//      frame within local_ms): a stop closure is a gap in the broadband level; a frame whose
//      first-formant band has gone is a consonant, and its spectrum says which kind: high band =
//      frication (teeth near together), a balance moved to the low band against the nearby vowel's =
//      a murmur (nasal or voice bar) whose 2-3 kHz band tells bilabial /m/ (lips shut) from alveolar
//      /n/ (lips apart);
//   3. lip closures: held at least min_closure_ms, ending at the release (the lips close before a
//      stop's burst, not around it), approached from close_ms before (anticipation) and opened within
//      release_ms after. The jaw closes with the lips even when the murmur is loud; the PP shape presses
//      the lips over the closed jaw, and FF/SS/nn shapes mark the other consonants.
// Steps of the amplitude jaw (both sources):
//   a. level relative to the file's loud speech (95th percentile of the envelope), so a quiet
//      recording opens the mouth as wide as a loud one, but never below an absolute silence floor;
//   b. linear map of [gate, gate + range] dB onto openness [0, 1];
//   c. zero-phase Gaussian smoothing (offline, so no lag between sound and mouth);
//   d. a deadband that snaps tiny values to exactly 0, so the jaw is fully closed in silence.
#include <algorithm>
#include <cmath>
#include <deque>

#include "promanim/schedule.hpp"

namespace promanim {

namespace {

float percentile(std::vector<float> values, double q) {
    if (values.empty()) return 0.0f;
    const auto k = static_cast<std::size_t>(std::floor(q * static_cast<double>(values.size() - 1)));
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
    return values[k];
}

std::vector<float> gaussian_smooth(const std::vector<float>& x, double sigma_frames) {
    if (sigma_frames < 0.5 || x.size() < 2) return x;
    const auto radius = static_cast<std::ptrdiff_t>(std::ceil(3.0 * sigma_frames));
    std::vector<double> kernel(static_cast<std::size_t>(2 * radius + 1));
    for (std::ptrdiff_t k = -radius; k <= radius; ++k)
        kernel[static_cast<std::size_t>(k + radius)] = std::exp(-0.5 * static_cast<double>(k * k) / (sigma_frames * sigma_frames));
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    std::vector<float> y(x.size());
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        // Renormalise at the edges instead of padding: padding with zeros would pull the first and
        // last frames towards closed, padding with copies would invent sound.
        double sum = 0.0, weight = 0.0;
        for (std::ptrdiff_t k = std::max(-radius, -i); k <= std::min(radius, n - 1 - i); ++k) {
            const double w = kernel[static_cast<std::size_t>(k + radius)];
            sum += w * x[static_cast<std::size_t>(i + k)];
            weight += w;
        }
        y[static_cast<std::size_t>(i)] = static_cast<float>(sum / weight);
    }
    return y;
}

// Largest value within `radius` frames of each frame (a monotonic deque: linear time).
std::vector<float> running_max(const std::vector<float>& x, std::size_t radius) {
    std::vector<float> out(x.size());
    std::deque<std::size_t> window;  // indices whose values decrease from front to back
    std::size_t next = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        for (; next < x.size() && next <= i + radius; ++next) {
            while (!window.empty() && x[window.back()] <= x[next]) window.pop_back();
            window.push_back(next);
        }
        while (window.front() + radius < i) window.pop_front();
        out[i] = x[window.front()];
    }
    return out;
}

// Jaw height of each frame from the vowels' F1: at each vowel peak close_vowel_open (F1 at or below
// close_vowel_f1_hz) .. 1 (at or above open_vowel_f1_hz), linear between peaks; vowels without a
// measured F1 count as open (the paper's jaw).
std::vector<float> vowel_height(const SpeechAnalysis& analysis, const LipSyncParams& p, const Contour& grid, std::size_t n) {
    std::vector<float> out(n, 1.0f);
    if (p.close_vowel_open >= 1.0 || analysis.vowels.empty()) return out;
    std::vector<std::pair<double, double>> knots;  // (time, height)
    for (const Vowel& v : analysis.vowels) {
        double h = 1.0;
        if (v.f1_hz) {
            const double u = std::clamp((*v.f1_hz - p.close_vowel_f1_hz) / (p.open_vowel_f1_hz - p.close_vowel_f1_hz), 0.0, 1.0);
            h = p.close_vowel_open + (1.0 - p.close_vowel_open) * u;
        }
        knots.emplace_back(v.peak_s, h);
    }
    std::size_t k = 0;
    for (std::size_t i = 0; i < out.size(); ++i) {
        const double t = grid.time_at(i);
        while (k + 1 < knots.size() && knots[k + 1].first <= t) ++k;
        double h = knots[k].second;
        if (t > knots[k].first && k + 1 < knots.size()) {
            const double u = (t - knots[k].first) / (knots[k + 1].first - knots[k].first);
            h += (knots[k + 1].second - h) * u;
        }
        out[i] = static_cast<float>(h);
    }
    return out;
}

enum class Frame { Open, Closed, Labiodental, Sibilant, Alveolar };

const char* shape_of(Frame f) {
    switch (f) {
    case Frame::Closed: return "PP";
    case Frame::Labiodental: return "FF";
    case Frame::Sibilant: return "SS";
    case Frame::Alveolar: return "nn";
    case Frame::Open: break;
    }
    return "";
}

// The amplitude map of steps a-b, before smoothing.
std::vector<float> amplitude_open(const std::vector<float>& level, const LipSyncParams& params) {
    const double loud = percentile(level, 0.95);
    // The absolute floor keeps a silent file (whose "loud speech" is silence) from opening the mouth.
    const double gate = std::max(loud + params.gate_db, params.silence_floor_db);
    std::vector<float> open(level.size());
    for (std::size_t i = 0; i < level.size(); ++i)
        open[i] = static_cast<float>(std::clamp((level[i] - gate) / params.range_db, 0.0, 1.0));
    return open;
}

void apply_deadband(std::vector<float>& open, double floor) {
    for (float& v : open) {
        // Rescale above the deadband so the curve stays continuous at the threshold.
        v = v <= floor ? 0.0f : static_cast<float>(std::clamp((v - floor) / (1.0 - floor), 0.0, 1.0));
    }
}

}  // namespace

LipSync schedule_lipsync(const SpeechAnalysis& analysis, const LipSyncParams& params) {
    if (params.source == LipSyncSource::Phonetic || params.source == LipSyncSource::Transcript)
        return schedule_lipsync_phones(analysis, params);
    LipSync out;
    Contour& jaw = out.jaw_open;
    jaw.start_s = analysis.rms_db.start_s;
    jaw.step_s = analysis.rms_db.step_s;
    const std::vector<float>& level = analysis.rms_db.values;
    if (level.empty()) return out;
    std::vector<float> open = amplitude_open(level, params);
    const double sigma = params.smoothing_ms / 1000.0 / jaw.step_s;
    const BandLevels& b = analysis.bands;
    const std::size_t n = level.size();
    const bool acoustic = params.source == LipSyncSource::Acoustic && b.mid_db.values.size() == n &&
                          b.low_db.values.size() == n && b.upper_db.values.size() == n && b.high_db.values.size() == n;
    if (!acoustic) {
        open = gaussian_smooth(open, sigma);
        apply_deadband(open, params.min_open);
        jaw.values = std::move(open);
        return out;
    }

    // Speech has vowels (voiced, found by the analysis): sound farther than vowel_reach_ms from every
    // vowel is noise, breath or a hum, and keeps the mouth shut. A noise-only file has no vowels at all.
    {
        const double reach = params.vowel_reach_ms / 1000.0;
        std::size_t v = 0;
        const std::vector<Vowel>& vowels = analysis.vowels;
        for (std::size_t i = 0; i < n; ++i) {
            const double t = jaw.time_at(i);
            while (v < vowels.size() && vowels[v].offset_s + reach < t) ++v;
            if (v == vowels.size() || vowels[v].onset_s - reach > t) open[i] = 0.0f;
        }
    }
    const std::vector<float> height = vowel_height(analysis, params, jaw, n);
    const auto radius = static_cast<std::size_t>(std::llround(params.local_ms / 1000.0 / jaw.step_s));
    const std::vector<float> level_near = running_max(level, radius);
    const std::vector<float> mid_near = running_max(b.mid_db.values, radius);
    // Spectral balance of the nearby vowel: the lowest low-over-mid balance within the window (a vowel
    // has its first formant in the mid band). A murmur is a frame whose balance has moved to the low
    // band against it, so a voice that is low-heavy throughout (a hum, a tone) is not a murmur.
    std::vector<float> negative_balance(n);
    for (std::size_t i = 0; i < n; ++i) negative_balance[i] = b.mid_db.values[i] - b.low_db.values[i];
    const std::vector<float> balance_near = running_max(negative_balance, radius);  // = -(lowest low - mid)

    // Step 2: what each frame's spectrum says the mouth is doing. Only frames the amplitude map opens
    // are classified: silence is closed already.
    std::vector<Frame> kind(n, Frame::Open);
    for (std::size_t i = 0; i < n; ++i) {
        if (open[i] <= 0.0f) continue;
        const double mid = b.mid_db.values[i];
        const bool gap = level_near[i] - level[i] >= params.stop_gap_db;
        if (!gap && mid_near[i] - mid < params.consonant_db) continue;  // a vowel or an approximant
        const double high = b.high_db.values[i] - mid, low = b.low_db.values[i] - mid, upper = b.upper_db.values[i] - mid;
        // Frication first: a burst's aspiration is quiet too, but the lips are open by then.
        if (high >= params.fricative_db) kind[i] = high >= params.sibilant_db ? Frame::Sibilant : Frame::Labiodental;
        else if (gap) kind[i] = Frame::Closed;
        else if (low + balance_near[i] >= params.murmur_db) kind[i] = upper <= params.labial_upper_db ? Frame::Closed : Frame::Alveolar;
    }
    // Silence inside speech no longer than local_ms is a stop closure too (a voiceless closure falls
    // under the gate in a quiet file); a longer one is a pause, whose mouth the gate closes anyway.
    for (std::size_t i = 0; i < n;) {
        if (open[i] > 0.0f) { ++i; continue; }
        std::size_t j = i + 1;
        while (j < n && open[j] <= 0.0f) ++j;
        if (i > 0 && j < n && j - i <= radius)
            for (std::size_t k = i; k < j; ++k) kind[k] = Frame::Closed;
        i = j;
    }
    // Step 3: runs of closed frames (one open frame inside a run does not split it) become closures.
    const double min_closure = params.min_closure_ms / 1000.0;
    std::vector<std::pair<double, double>> closures;  // (close, release) in seconds
    for (std::size_t i = 0; i < n;) {
        if (kind[i] != Frame::Closed) { ++i; continue; }
        std::size_t j = i + 1;
        while (j < n && (kind[j] == Frame::Closed || (j + 1 < n && kind[j + 1] == Frame::Closed))) ++j;
        const double release = jaw.time_at(j);
        // A stop released with a burst that is loud in the high bands was made by the tongue (/t d k
        // g/: alveolar and velar bursts are compact or high, a bilabial burst is weak and flat): the
        // teeth come together, the lips stay apart.
        double burst = -1e9;
        for (std::size_t k = j; k < std::min(n, j + 3); ++k)
            burst = std::max<double>(burst, std::max(b.high_db.values[k], b.upper_db.values[k]) - b.mid_db.values[k]);
        if (burst >= params.lingual_burst_db) {
            for (std::size_t k = i; k < j; ++k) kind[k] = Frame::Alveolar;
            i = j;
            continue;
        }
        // Too short to be a closure a viewer sees, unless it is held to the minimum: a stop closure or
        // murmur of one frame is noise; two frames (20 ms) is the shortest /b/ in running speech.
        if (j - i >= 2) {
            const double close = std::max(0.0, std::min(jaw.time_at(i), release - min_closure));
            if (!closures.empty() && close <= closures.back().second) closures.back().second = release;
            else closures.emplace_back(close, release);
        }
        i = j;
    }
    // Vowel height scales the amplitude jaw; frication and alveolar murmur bring the teeth near together.
    // Outside the lip closures the lips part in speech: no speech frame is shut by the height scaling.
    for (std::size_t i = 0; i < n; ++i) {
        if (open[i] <= 0.0f) continue;
        if (kind[i] == Frame::Sibilant || kind[i] == Frame::Labiodental || kind[i] == Frame::Alveolar)
            open[i] = static_cast<float>(params.consonant_open);
        else
            open[i] = static_cast<float>(std::max<double>(open[i] * height[i], std::min<double>(open[i], params.consonant_open)));
    }
    open = gaussian_smooth(open, sigma);

    const double close_s = params.close_ms / 1000.0, release_s = params.release_ms / 1000.0;
    for (const auto& [close, release] : closures) {
        const auto first = static_cast<std::size_t>(std::max(0.0, std::floor((close - close_s - jaw.start_s) / jaw.step_s)));
        for (std::size_t i = first; i < n; ++i) {
            const double t = jaw.time_at(i);
            if (t > release + release_s) break;
            double gain = 0.0;
            if (t < close) gain = close_s > 0.0 ? (close - t) / close_s : 1.0;
            else if (t > release) gain = release_s > 0.0 ? (t - release) / release_s : 1.0;
            open[i] = static_cast<float>(open[i] * std::clamp(gain, 0.0, 1.0));
        }
        MouthEvent e;
        e.start_s = std::max(0.0, close - close_s);
        e.peak_s = std::max(close, e.start_s + 1e-3);
        e.release_s = std::max(release, e.peak_s);
        e.end_s = std::min(analysis.duration_s, std::max(release + release_s, e.release_s + 1e-3));
        e.shape = "PP";
        if (e.end_s > e.release_s) out.consonants.push_back(e);
    }
    // The other consonant shapes, one event per run of frames of one kind (at least two frames).
    for (std::size_t i = 0; i < n;) {
        const Frame k = kind[i];
        std::size_t j = i + 1;
        while (j < n && kind[j] == k) ++j;
        if (k != Frame::Open && k != Frame::Closed && j - i >= 2) {
            MouthEvent e;
            e.start_s = std::max(0.0, jaw.time_at(i) - release_s);
            e.peak_s = jaw.time_at(i);
            e.release_s = jaw.time_at(j - 1);
            e.end_s = std::min(analysis.duration_s, jaw.time_at(j - 1) + release_s);
            e.shape = shape_of(k);
            if (e.start_s < e.peak_s && e.release_s < e.end_s) out.consonants.push_back(e);
        }
        i = j;
    }
    std::sort(out.consonants.begin(), out.consonants.end(),
              [](const MouthEvent& x, const MouthEvent& y) { return x.start_s < y.start_s; });
    apply_deadband(open, params.min_open);
    jaw.values = std::move(open);
    return out;
}

Contour schedule_jaw(const SpeechAnalysis& analysis, const LipSyncParams& params) {
    return schedule_lipsync(analysis, params).jaw_open;
}

}  // namespace promanim
