// Section 5.4, lip synchronisation. The paper drives the jaw from audioop's RMS and smooths the curve
// with Maya's filterCurve; that keeps the mouth open through /m/, /b/, /p/ (a nasal or a voiced stop is
// loud) and makes /i/ and /a/ look alike. The acoustic source (the default) keeps the paper's amplitude
// jaw and adds, from the signal alone and so in any language (docs/scheduler.md "Lip sync"):
//   1. vowel height: the jaw opens by the vowel's F1 measured against this speaker's own close and open
//      vowels (close vowels ~a third as wide as open ones), held over each vowel and interpolated from
//      one vowel to the next, so the jaw glides between heights;
//   2. consonants, frame by frame, from the band levels measured against the nearby vowel (the loudest
//      frame within local_ms): a stop closure is a gap in the broadband level; a frame whose
//      first-formant band has gone is a consonant, and its spectrum says which kind: high band =
//      frication (teeth near together), a balance moved to the low band against the nearby vowel's =
//      a murmur (nasal or voice bar) whose 2-3 kHz band tells bilabial /m/ (lips shut) from alveolar
//      /n/ (lips apart), and a murmur read as /n/ is /m/ after all when the next vowel's F2 rises out of
//      the lips' low locus (formant transitions: its onset's F2 labial_f2_rise_hz under its middle's);
//   3. lip closures: held at least min_closure_ms, ending at the release (the lips close before a
//      stop's burst, not around it), approached from close_ms before (anticipation) and opened within
//      release_ms after. The jaw closes with the lips even when the murmur is loud; the PP shape presses
//      the lips over the closed jaw, and FF/SS/nn shapes mark the other consonants. A closure released
//      into a tongue burst (/t d k g/: high band over the energy below 1.3 kHz) keeps the lips apart and
//      the jaw at consonant_open, silent or not, and so does a nasal run into such a closure (/nt/).
//      A band no louder than its own noise floor is read as empty (noise under speech).
// Steps of the amplitude jaw (both sources):
//   a. level relative to the file's loud speech (95th percentile of the envelope), so a quiet
//      recording opens the mouth as wide as a loud one, but never below an absolute silence floor;
//   b. linear map of [gate, gate + range] dB onto openness [0, 1];
//   c. zero-phase Gaussian smoothing (offline, so no lag between sound and mouth);
//   d. a deadband that snaps tiny values to exactly 0, so the jaw is fully closed in silence.
#include <algorithm>
#include <cmath>
#include <deque>

#include "promanim/phones.hpp"
#include "promanim/schedule.hpp"
#include "schedule/mouth_curves.hpp"

namespace promanim {

namespace {

float percentile(std::vector<float> values, double q) {
    if (values.empty()) return 0.0f;
    const auto k = static_cast<std::size_t>(std::floor(q * static_cast<double>(values.size() - 1)));
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
    return values[k];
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

// The F1 of this speaker's close and of their open vowels (speaker normalisation, Gerstman's range
// method made robust): the detected vowels' F1 at rank quantile vowel_range_quantile from the bottom
// and from the top, each pulled towards the profile's fixed anchor as if vowel_range_prior more vowels
// had that F1, so a file of a few vowels keeps about the fixed anchors. A female voice's F1 is 15-20 %
// higher than a male's for the same vowel, and a language's vowel space is its own: fixed anchors
// left most of one speaker's vowels in the middle of the range (dev corpus: the F1 of open and close
// vowels tells them apart with an AUC of 0.94, but their fixed-anchor heights differed by 0.36 of 0.7).
std::pair<double, double> vowel_range(const std::vector<Vowel>& vowels, const LipSyncParams& p) {
    double close_f1 = p.close_vowel_f1_hz, open_f1 = p.open_vowel_f1_hz;
    if (p.vowel_range_quantile <= 0.0) return {close_f1, open_f1};
    std::vector<float> f1;
    for (const Vowel& v : vowels)
        if (v.f1_hz) f1.push_back(static_cast<float>(*v.f1_hz));
    if (f1.empty()) return {close_f1, open_f1};
    // The two quantiles symmetric in rank (the k-th lowest and the k-th highest F1), so two vowels
    // are the close and the open one, not the close one twice.
    std::sort(f1.begin(), f1.end());
    const auto rank = static_cast<std::size_t>(std::floor(p.vowel_range_quantile * static_cast<double>(f1.size() - 1)));
    const double n = static_cast<double>(f1.size()), k = p.vowel_range_prior;
    close_f1 = (n * f1[rank] + k * close_f1) / (n + k);
    open_f1 = (n * f1[f1.size() - 1 - rank] + k * open_f1) / (n + k);
    // At least 100 Hz apart, as the profile requires of the fixed anchors: a file whose vowels all have
    // about one F1 is not stretched over the whole range.
    const double centre = 0.5 * (close_f1 + open_f1);
    if (open_f1 - close_f1 < 100.0) close_f1 = centre - 50.0, open_f1 = centre + 50.0;
    return {close_f1, open_f1};
}

// Jaw height of each frame from the vowels' F1: over each vowel close_vowel_open (F1 at or below
// close_vowel_f1_hz) .. 1 (at or above open_vowel_f1_hz), linear from one vowel's offset to the next's
// onset; vowels without a measured F1 count as open (the paper's jaw).
std::vector<float> vowel_height(const SpeechAnalysis& analysis, const LipSyncParams& p, const Contour& grid, std::size_t n) {
    std::vector<float> out(n, 1.0f);
    if (p.close_vowel_open >= 1.0 || analysis.vowels.empty()) return out;
    // Each vowel holds its height from onset to offset, and the jaw glides from one vowel's height to the
    // next over the consonants between them: knots at the vowel peaks alone gave every frame of a close
    // vowel between two open ones the open vowels' height (dev corpus vowel_open 0.208 -> 0.235).
    const auto [close_f1, open_f1] = vowel_range(analysis.vowels, p);
    std::vector<std::pair<double, double>> knots;  // (time, height)
    for (const Vowel& v : analysis.vowels) {
        double h = 1.0;
        if (v.f1_hz) {
            const double u = std::clamp((*v.f1_hz - close_f1) / (open_f1 - close_f1), 0.0, 1.0);
            h = p.close_vowel_open + (1.0 - p.close_vowel_open) * u;
        }
        // Vowels do not overlap; should one start before the previous knot, its peak alone keeps the
        // knots in time order.
        if (knots.empty() || knots.back().first < v.onset_s) {
            knots.emplace_back(v.onset_s, h);
            knots.emplace_back(std::max(v.offset_s, v.onset_s + 1e-3), h);
        } else {
            knots.emplace_back(std::max(v.peak_s, knots.back().first), h);
        }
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
std::vector<float> amplitude_open(const std::vector<float>& level, const LipSyncParams& params, double noise_floor_db = -1e9,
                                  bool fit_range = false) {
    const double loud = percentile(level, 0.95);
    // The absolute floor keeps a silent file (whose "loud speech" is silence) from opening the mouth;
    // the noise floor keeps steady noise under speech from opening it.
    const double gate = std::max({loud + params.gate_db, params.silence_floor_db, noise_floor_db});
    // With fit_range (the acoustic source), a gate raised above loud + gate_db by the noise or the silence
    // floor takes the bottom off the speech's level range, not the top: the range shrinks to the span
    // from the gate to the loud speech, so the file's loud vowels still open the mouth fully. The paper's
    // map keeps range_db: under white noise at 10 dB SNR (slt_s02__snr10) the loud speech sat 12 dB over
    // the gate and the mouth opened a third of the way on open vowels (vowel_open 0.04 against the clean
    // copy's 0.34). The 1 dB floor only keeps the division finite (a file all at one level).
    const double range = fit_range && gate > loud + params.gate_db ? std::clamp(loud - gate, 1.0, params.range_db) : params.range_db;
    std::vector<float> open(level.size());
    for (std::size_t i = 0; i < level.size(); ++i)
        open[i] = static_cast<float>(std::clamp((level[i] - gate) / range, 0.0, 1.0));
    return open;
}

// A band's steady noise (the degraded copies' white noise, a fan) sits under every frame: its floor,
// the level at quantile q of the file's frames (pauses), is taken off in power, so a murmur under
// noise keeps its shape instead of looking like frication. Clean speech has digital or near-silent
// pauses, whose floor is far below every speech frame: nothing changes there.
std::vector<float> without_noise_floor(const std::vector<float>& db, double q) {
    if (q <= 0.0 || db.empty()) return db;
    const double floor_power = std::pow(10.0, percentile(db, q) / 10.0);
    std::vector<float> out(db.size());
    for (std::size_t i = 0; i < db.size(); ++i)
        out[i] = static_cast<float>(std::max(-120.0, 10.0 * std::log10(std::max(std::pow(10.0, db[i] / 10.0) - floor_power, 1e-12))));
    return out;
}

// In-between heights on large jumps (Rhubarb's tweening idea, done on a continuous curve): no frame
// may differ from its neighbour by more than `step`. Forward and backward passes that only lower
// values, so a closure stays shut and its edges become ramps instead of cuts.
void limit_speed(std::vector<float>& open, double step) {
    for (std::size_t i = 1; i < open.size(); ++i) open[i] = std::min<float>(open[i], static_cast<float>(open[i - 1] + step));
    for (std::size_t i = open.size(); i-- > 1;) open[i - 1] = std::min<float>(open[i - 1], static_cast<float>(open[i] + step));
}

void apply_deadband(std::vector<float>& open, double floor) {
    for (float& v : open) {
        // Rescale above the deadband so the curve stays continuous at the threshold.
        v = v <= floor ? 0.0f : static_cast<float>(std::clamp((v - floor) / (1.0 - floor), 0.0, 1.0));
    }
}

// The first frame of `grid` at or after time t (0 before the grid starts).
std::size_t first_frame_from(const Contour& grid, double t) {
    return static_cast<std::size_t>(std::max(0.0, std::ceil((t - grid.start_s) / grid.step_s - 1e-9)));
}

// The acoustic source's schedule, whatever source params name: what the phone sources refine.
LipSync heard_lipsync(const SpeechAnalysis& analysis, LipSyncParams params) {
    params.source = LipSyncSource::Acoustic;
    return schedule_lipsync(analysis, params);
}

// The phonetic source: the acoustic source's jaw, closures and consonant shapes, with the recognised
// vowels' identities. Pocketsphinx's allphone recognition hears vowels far better than places of
// articulation: on the dev corpus it labels 29 of 81 true /p b m/ as /p b m/ (19 as /n l d/, 10 as
// silence), so its own closures reached 0.58 of the bilabials where the spectrum reaches 0.85, and
// vetoing the acoustic closures it calls /t d n l s k/ removed true closures as fast as false ones
// (docs/scheduler.md "Lip-sync sources"). Its vowels, though, tell open from close better than F1 does
// on a short vowel. So on frames of a recognised vowel where both jaws are open (above the consonant
// jaw: not a closure, not a consonant the spectrum heard), recognised_vowel_weight of the phones' vowel
// height is mixed in, and each vowel's mouth shape is the recognised vowel's viseme.
LipSync fuse_recognised_vowels(const SpeechAnalysis& analysis, const LipSyncParams& params) {
    LipSync out = heard_lipsync(analysis, params);
    if (analysis.phones.empty()) return out;
    const LipSync phones = schedule_lipsync_phones(analysis, params);
    out.vowel_visemes = phones.vowel_visemes;
    std::vector<float>& jaw = out.jaw_open.values;
    if (phones.jaw_open.values.size() != jaw.size() || params.recognised_vowel_weight <= 0.0) return out;
    // The mix's weight per frame: recognised_vowel_weight inside a recognised vowel, 0 elsewhere,
    // smoothed like the phone targets so it does not switch in one frame at a vowel's edge.
    std::vector<float> weight(jaw.size(), 0.0f);
    const Contour& grid = out.jaw_open;
    for (const TimedPhone& p : analysis.phones) {
        if (!is_vowel_phone(p.phone)) continue;
        for (std::size_t i = first_frame_from(grid, p.start_s); i < jaw.size() && grid.time_at(i) < p.end_s; ++i)
            weight[i] = static_cast<float>(params.recognised_vowel_weight);
    }
    weight = gaussian_smooth(weight, params.phone_smoothing_ms / 1000.0 / out.jaw_open.step_s);
    const auto floor = static_cast<float>(params.consonant_open);
    for (std::size_t i = 0; i < jaw.size(); ++i) {
        const float recognised = phones.jaw_open.values[i];
        if (jaw[i] > floor && recognised > floor) jaw[i] += weight[i] * (recognised - jaw[i]);
    }
    limit_speed(jaw, params.max_jaw_speed * out.jaw_open.step_s);
    return out;
}

// The transcript source: the aligned phones' mouth, with each aligned /p b m/'s closure refined by the
// acoustic source. Forced alignment steps in 10 ms frames through three HMM states a phone, so a 30-50 ms
// stop lands 20-40 ms off (eSpeak's slower voices: the /p/ of "opened" aligned at 0.37-0.41 s against
// 0.40-0.44 s), while the acoustic source times a closure by its silence and burst but cannot always
// tell its place. Each aligned bilabial claims the nearest acoustic lip closure within closure_snap_ms of
// it (one to one; the gap between the two spans), and the lips are shut over the acoustic closure's span
// as well (the jaw the lower of the two there); overlapping PP events become one. Acoustic closures no
// aligned bilabial claims are ignored: the transcript says what was said. The one-to-one claim keeps a
// wide snap from also shutting the lingual closures beside a bilabial (every closure within 150 ms of
// any aligned bilabial: chatter 0.021 -> 0.031 on dev + generated), which a 150 ms snap needs to reach a
// word the alignment put 100-200 ms off where the models fit the voice badly (eSpeak's "On Monday": its
// /m/ aligned at 0.38-0.43 s against 0.17-0.26 s). closure_snap_ms stays 30 by default: with the acoustic
// source's formant-transition cue (labial_f2_rise_hz) four of five cross-validation folds of the dev
// corpus and the generated English set (174 files) chose 30 from 0 / 30 / 60 / 100 / 150 (r binds: 0.752
// against 0.751 at 150 ms; closure 0.964 against 0.973; docs/scheduler.md "Beyond the dev corpus").
// Where the alignment says silence but the acoustic source hears speech, heard_in_silence of the heard
// jaw is the floor: band-limited and coded copies (telephone, mp3, vorbis) align whole words as a long
// silence between 30 ms phones (the /r k/ of "four clubs" on a telephone copy: R 30 ms, SIL 450 ms,
// K 30 ms), and the mouth stayed shut over consonants and vowels. The phones' own lip closures are
// left shut.
void heard_jaw_in_aligned_silence(LipSync& out, const LipSync& heard, const SpeechAnalysis& analysis, const LipSyncParams& params) {
    std::vector<float>& jaw = out.jaw_open.values;
    if (params.heard_in_silence <= 0.0 || heard.jaw_open.values.size() != jaw.size()) return;
    const Contour& grid = out.jaw_open;
    // The phones' lip closures as a frame mask, once (a search of every event per frame was quadratic in
    // the length of a long recording).
    std::vector<bool> shut(jaw.size(), false);
    for (const MouthEvent& e : out.consonants) {
        if (e.shape != "PP") continue;
        for (std::size_t i = first_frame_from(grid, e.start_s); i < jaw.size() && grid.time_at(i) <= e.end_s; ++i) shut[i] = true;
    }
    for (const TimedPhone& p : analysis.phones) {
        if (p.phone != "SIL") continue;
        for (std::size_t i = first_frame_from(grid, p.start_s); i < jaw.size() && grid.time_at(i) < p.end_s; ++i)
            if (!shut[i]) jaw[i] = std::max(jaw[i], static_cast<float>(params.heard_in_silence) * heard.jaw_open.values[i]);
    }
}

LipSync snap_aligned_closures(const SpeechAnalysis& analysis, const LipSyncParams& params) {
    LipSync out = schedule_lipsync_phones(analysis, params);
    if ((params.closure_snap_ms <= 0.0 && params.heard_in_silence <= 0.0) || analysis.phones.empty()) return out;
    const LipSync heard = heard_lipsync(analysis, params);
    heard_jaw_in_aligned_silence(out, heard, analysis, params);
    if (params.closure_snap_ms <= 0.0) return out;
    std::vector<float>& jaw = out.jaw_open.values;
    if (heard.jaw_open.values.size() != jaw.size()) return out;
    const double snap = params.closure_snap_ms / 1000.0;
    std::vector<std::pair<double, double>> bilabials;  // aligned /p b m/ spans, in time order
    for (const TimedPhone& p : analysis.phones)
        if (is_bilabial_phone(p.phone)) bilabials.emplace_back(p.start_s, p.end_s);
    std::vector<const MouthEvent*> heard_closures;  // the acoustic lip closures, in time order
    for (const MouthEvent& e : heard.consonants)
        if (e.shape == "PP") heard_closures.push_back(&e);
    // One to one: each aligned bilabial claims the nearest unclaimed acoustic closure within the snap
    // (gap between the spans, 0 when they overlap), so a wide snap finds a stop the alignment put
    // 50-150 ms off (eSpeak voices, coded copies) without also shutting the lips on the lingual
    // closures beside it.
    const auto gap = [](const MouthEvent& e, const std::pair<double, double>& b) {
        return std::max({0.0, b.first - e.release_s, e.start_s - b.second});
    };
    std::vector<bool> claimed(heard_closures.size(), false);
    std::size_t first = 0;
    const Contour& grid = out.jaw_open;
    for (const auto& b : bilabials) {
        while (first < heard_closures.size() && heard_closures[first]->release_s + snap < b.first) ++first;
        std::size_t best = heard_closures.size();
        double best_gap = 0.0;
        for (std::size_t k = first; k < heard_closures.size() && heard_closures[k]->start_s - snap <= b.second; ++k) {
            if (claimed[k]) continue;
            const double g = gap(*heard_closures[k], b);
            // Within the snap; among those, strictly nearer than the one found (ties keep the earlier).
            if (best == heard_closures.size() ? g <= snap : g < best_gap) best = k, best_gap = g;
        }
        if (best == heard_closures.size()) continue;
        claimed[best] = true;
        const MouthEvent& e = *heard_closures[best];
        for (std::size_t i = first_frame_from(grid, e.start_s); i < jaw.size() && grid.time_at(i) <= e.end_s; ++i)
            jaw[i] = std::min(jaw[i], heard.jaw_open.values[i]);
        // One PP event over both closures where they overlap, else the acoustic one beside it.
        auto same = std::find_if(out.consonants.begin(), out.consonants.end(), [&](const MouthEvent& x) {
            return x.shape == "PP" && x.start_s < e.end_s && e.start_s < x.end_s;
        });
        if (same == out.consonants.end()) {
            out.consonants.push_back(e);
            continue;
        }
        same->start_s = std::min(same->start_s, e.start_s);
        same->peak_s = std::min(same->peak_s, e.peak_s);
        same->release_s = std::max(same->release_s, e.release_s);
        same->end_s = std::max(same->end_s, e.end_s);
    }
    std::stable_sort(out.consonants.begin(), out.consonants.end(),
                     [](const MouthEvent& x, const MouthEvent& y) { return x.start_s < y.start_s; });
    return out;
}
}  // namespace

bool needs_onset_f2(const LipSyncParams& params) { return params.labial_f2_rise_hz > 0.0; }

LipSync schedule_lipsync(const SpeechAnalysis& analysis, const LipSyncParams& params) {
    if (params.source == LipSyncSource::Transcript) return snap_aligned_closures(analysis, params);
    if (params.source == LipSyncSource::Phonetic) return fuse_recognised_vowels(analysis, params);
    LipSync out;
    Contour& jaw = out.jaw_open;
    jaw.start_s = analysis.rms_db.start_s;
    jaw.step_s = analysis.rms_db.step_s;
    if (analysis.rms_db.values.empty()) return out;
    const BandLevels& bands = analysis.bands;
    const std::size_t n = analysis.rms_db.values.size();
    const bool acoustic = params.source == LipSyncSource::Acoustic && bands.mid_db.values.size() == n &&
                          bands.low_db.values.size() == n && bands.upper_db.values.size() == n && bands.high_db.values.size() == n;
    if (!acoustic) {
        std::vector<float> open = amplitude_open(analysis.rms_db.values, params);
        open = gaussian_smooth(open, params.smoothing_ms / 1000.0 / jaw.step_s);
        apply_deadband(open, params.min_open);
        jaw.values = std::move(open);
        return out;
    }
    const std::vector<float> level = without_noise_floor(analysis.rms_db.values, params.noise_percentile);
    struct {
        std::vector<float> low, mid, upper, high;
    } bv{without_noise_floor(bands.low_db.values, params.noise_percentile), without_noise_floor(bands.mid_db.values, params.noise_percentile),
         without_noise_floor(bands.upper_db.values, params.noise_percentile), without_noise_floor(bands.high_db.values, params.noise_percentile)};
    const double noise_floor_db = params.noise_percentile > 0.0
                                      ? percentile(analysis.rms_db.values, params.noise_percentile) + params.noise_gate_db
                                      : -1e9;
    std::vector<float> open = amplitude_open(level, params, noise_floor_db, true);
    // The 2-3 kHz and high bands' own noise floors (raw level at noise_percentile) plus noise_gate_db:
    // below them the band is noise, not speech.
    const double upper_noise_db = params.noise_percentile > 0.0
                                      ? percentile(bands.upper_db.values, params.noise_percentile) + params.noise_gate_db
                                      : -1e9;
    const double high_noise_db = params.noise_percentile > 0.0
                                     ? percentile(bands.high_db.values, params.noise_percentile) + params.noise_gate_db
                                     : -1e9;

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
    const auto radius = static_cast<std::size_t>(std::llround(params.local_ms / 1000.0 / jaw.step_s));
    const std::vector<float> level_near = running_max(level, radius);
    const std::vector<float> mid_near = running_max(bv.mid, radius);
    // Spectral balance of the nearby vowel: the lowest low-over-mid balance within the window (a vowel
    // has its first formant in the mid band). A murmur is a frame whose balance has moved to the low
    // band against it, so a voice that is low-heavy throughout (a hum, a tone) is not a murmur.
    std::vector<float> negative_balance(n);
    for (std::size_t i = 0; i < n; ++i) negative_balance[i] = bv.mid[i] - bv.low[i];
    const std::vector<float> balance_near = running_max(negative_balance, radius);  // = -(lowest low - mid)

    // The core of a detected vowel (inside it, within vowel_core_db of the nearby vowel's level) is
    // vowel whatever its spectrum: a close front vowel (/i/) has a weak 700-1300 Hz band and bright
    // upper bands, which alone would read as frication or as a stop's burst.
    std::vector<char> vowel_core(n, 0);
    if (params.vowel_core_db > 0.0)
        for (const Vowel& v : analysis.vowels) {
            const auto first = static_cast<std::size_t>(std::max(0.0, std::ceil((v.onset_s - jaw.start_s) / jaw.step_s)));
            for (std::size_t i = first; i < n && jaw.time_at(i) <= v.offset_s; ++i)
                vowel_core[i] = level_near[i] - level[i] < params.vowel_core_db;
        }
    // Step 2: what each frame's spectrum says the mouth is doing. Only frames the amplitude map opens
    // are classified: silence is closed already.
    std::vector<Frame> kind(n, Frame::Open);
    for (std::size_t i = 0; i < n; ++i) {
        if (open[i] <= 0.0f || vowel_core[i]) continue;
        const double mid = bv.mid[i];
        const bool gap = level_near[i] - level[i] >= params.stop_gap_db;
        if (!gap && mid_near[i] - mid < params.consonant_db) continue;  // a vowel or an approximant
        const double high = bv.high[i] - mid, low = bv.low[i] - mid, upper = bv.upper[i] - mid;
        // Frication first: a burst's aspiration is quiet too, but the lips are open by then.
        // A band no louder than its own noise floor says nothing of the mouth: noise under speech
        // fills the empty bands of a murmur, and the high band at the noise level is not frication.
        if (high >= params.fricative_db && bands.high_db.values[i] >= high_noise_db)
            kind[i] = high >= params.sibilant_db ? Frame::Sibilant : Frame::Labiodental;
        else if (gap) kind[i] = Frame::Closed;
        else if (low + balance_near[i] >= params.murmur_db) {
            // Likewise a 2-3 kHz band at its noise floor says nothing of the place: noise under speech
            // filled it and made every /m/ of the 10 and 20 dB SNR copies an /n/.
            const bool upper_in_noise = bands.upper_db.values[i] < upper_noise_db;
            kind[i] = upper <= params.labial_upper_db || upper_in_noise ? Frame::Closed : Frame::Alveolar;
        }
    }
    // Formant transitions (locus): leaving a lip closure, F2 rises from the lips' low locus (~700-1000 Hz)
    // to the vowel's own F2; leaving the tongue's, it starts near 1700-1800 Hz and falls to a back vowel or
    // stays by a front one. So a murmur run the 2-3 kHz band read as /n/ is /m/ (lips shut) when the next
    // vowel (onset within local_ms of the run's end) starts with its F2 at least labial_f2_rise_hz below its
    // middle's. The band cue stays the first test: the transition is weaker evidence (AUC 0.72-0.76 for
    // /p b m/ against /t d n k g/ on detected murmur and closure runs followed by a vowel, and many runs
    // have none), so it only adds closures; the threshold is small (25 Hz: the sign of the transition with a
    // small margin), as the cross-validation chose (docs/scheduler.md "Beyond the dev corpus").
    // The run must be released into speech read as vowel within one RMS window (rms_window_s) of its end.
    // Frames whose RMS window (rms_window_s) can reach a given time: the locus rule's release into a vowel
    // and the burst search inside a closure run below.
    const auto rms_window = static_cast<std::size_t>(std::ceil(analysis.rms_window_s / jaw.step_s - 1e-9));
    if (needs_onset_f2(params)) {
        std::size_t v = 0;  // the first vowel whose peak lies after the run (runs come in time order)
        for (std::size_t i = 0; i < n;) {
            if (kind[i] != Frame::Alveolar) { ++i; continue; }
            std::size_t j = i + 1;
            while (j < n && kind[j] == Frame::Alveolar) ++j;
            const double end = jaw.time_at(j);
            bool into_vowel = false;
            for (std::size_t k = j; k < std::min(n, j + rms_window) && !into_vowel; ++k) into_vowel = kind[k] == Frame::Open && open[k] > 0.0f;
            while (v < analysis.vowels.size() && analysis.vowels[v].peak_s <= end) ++v;
            if (j - i >= 2 && into_vowel && v < analysis.vowels.size()) {
                const Vowel& next = analysis.vowels[v];
                if (next.onset_s - end <= params.local_ms / 1000.0 && next.f2_hz && next.onset_f2_hz &&
                    *next.f2_hz - *next.onset_f2_hz >= params.labial_f2_rise_hz)
                    for (std::size_t k = i; k < j; ++k) kind[k] = Frame::Closed;
            }
            i = j;
        }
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
    const std::vector<float> height = vowel_height(analysis, params, jaw, n);
    // Step 3: runs of closed frames (one open frame inside a run does not split it) become closures.
    const double min_closure = params.min_closure_ms / 1000.0;
    struct Run {
        std::size_t first, end;  // frames [first, end)
        double release;
        bool lingual, silent;
    };
    std::vector<Run> runs;
    for (std::size_t i = 0; i < n;) {
        if (kind[i] != Frame::Closed) { ++i; continue; }
        std::size_t j = i + 1;
        while (j < n && (kind[j] == Frame::Closed || (j + 1 < n && kind[j + 1] == Frame::Closed))) ++j;
        // Frame j is the first whose level came back; frame j - 1's window was still closed. The band
        // levels' window is two hops (frame j - 1's ends at frame j's time, frame j's a hop later): the
        // release is most likely half a hop after frame j's time. A run whose last frame is under the
        // gate ended on the RMS level, whose window (rms_window_s, 30 ms) reaches further: frame j - 1's
        // ended half a window minus a hop after frame j's time, frame j's half a window after it, and the
        // release lies between (10 ms after frame j's time, not 5: dev open_in_closure 0.1132 -> 0.1128,
        // chatter 0.087 -> 0.085, six languages' closure 0.810 -> 0.832, mostly eSpeak's voiceless stops,
        // whose phone starts at the burst).
        const bool ends_silent = open[j - 1] <= 0.0f;
        const double half_window = ends_silent ? std::max(0.5 * analysis.rms_window_s, jaw.step_s) : jaw.step_s;
        const double release = jaw.time_at(j) + half_window - 0.5 * jaw.step_s;
        // A stop released with a burst that is loud in the high band was made by the tongue (/t d k g/:
        // alveolar and velar bursts are compact or high, a bilabial burst is weak with a falling
        // spectrum): the teeth come together, the lips stay apart. The burst's high band is measured
        // against all its energy below 1.3 kHz (low and first-formant bands together): against the
        // first-formant band alone, a voice bar or a voiced burst that is strong at the bottom and
        // nothing at 700-1300 Hz looked high-heavy (dev corpus, closure runs released into a burst:
        // AUC of bilabial against other 0.72 -> 0.76; six other languages 0.71 -> 0.76).
        // The burst is what follows the release before the vowel: the search stops at the first frame
        // whose first-formant band is back (the vowel, or a nasal's vowel with no burst at all).
        auto burst_of = [&](std::size_t k) {
            const double below = 10.0 * std::log10(std::pow(10.0, bv.low[k] / 10.0) + std::pow(10.0, bv.mid[k] / 10.0));
            return static_cast<double>(bv.high[k]) - below;
        };
        double burst = -1e9;
        for (std::size_t k = j; k < std::min(n, j + 3); ++k) {
            if (vowel_core[k] || mid_near[k] - bv.mid[k] < params.consonant_db) break;
            burst = std::max(burst, burst_of(k));
        }
        bool lingual = burst >= params.lingual_burst_db;
        // A weak burst, or one under noise, does not lift the level over the gate and stays inside the run
        // (slt_s02's telephone and 10 dB SNR copies lost every /t d k/ burst that way, and the lips shut
        // on them). It is looked for in the run's last RMS window (the frames whose window can reach the
        // release), on frames where sound has come back (noise_gate_db over the run's quietest frame) and
        // the high band is over its noise floor, at inside_burst_db: stricter than lingual_burst_db, as
        // those frames are mostly closure (at -5 dB, eSpeak's Spanish and French /p/ and the clipped
        // copy's /b/, at 2.5 to 3 dB, lost their closures; the masked tongue bursts measure 4.4-5.6 dB).
        if (!lingual) {
            float quietest = level[i];
            for (std::size_t k = i; k < j; ++k) quietest = std::min(quietest, level[k]);
            for (std::size_t k = std::max(i + 1, j > rms_window ? j - rms_window : 0); k < j && !lingual; ++k)
                lingual = level[k] >= quietest + params.noise_gate_db && bands.high_db.values[k] >= high_noise_db &&
                          burst_of(k) >= params.inside_burst_db;
        }
        // A frame below the gate inside the run is a whole window of silence.
        bool silent = false;
        for (std::size_t k = i; k < j && !silent; ++k) silent = open[k] <= 0.0f;
        runs.push_back({i, j, release, lingual, silent});
        i = j;
    }
    // A nasal before a stop is made at the stop's place (/nt nd ŋk mp/: nasal place assimilation, in
    // English and most languages): a murmur or closure that runs into a tongue stop's closure with no
    // vowel between is that stop's nasal, and the lips stay apart through both (dev corpus: the /n/ of
    // "and to", read as /m/ by its band spectrum).
    for (std::size_t r = runs.size(); r-- > 1;) {
        Run& a = runs[r - 1];
        const Run& b = runs[r];
        if (a.lingual || !b.lingual || b.first - a.end > radius) continue;
        bool vowel_between = false;
        for (std::size_t k = a.end; k < b.first && !vowel_between; ++k) vowel_between = kind[k] == Frame::Open && open[k] > 0.0f;
        a.lingual = !vowel_between;
    }
    // Frames of a tongue stop's closure: silent, yet the jaw is not shut (teeth near, lips apart).
    std::vector<char> lingual_stop(n, 0);
    std::vector<std::pair<double, double>> closures;  // (close, release) in seconds
    for (const Run& run : runs) {
        if (run.lingual) {
            for (std::size_t k = run.first; k < run.end; ++k) {
                kind[k] = Frame::Alveolar;
                lingual_stop[k] = 1;
            }
            continue;
        }
        // Too short to be a closure a viewer sees, unless it is held to the minimum: a stop closure or
        // murmur of one frame is noise; two frames (20 ms) is the shortest /b/ in running speech.
        // A silent frame makes the closure real even when the run is one frame (eSpeak's and careful
        // speakers' voiceless stops).
        if (run.end - run.first >= 2 || run.silent) {
            const double close = std::max(0.0, std::min(jaw.time_at(run.first), run.release - min_closure));
            if (!closures.empty() && close <= closures.back().second) closures.back().second = run.release;
            else closures.emplace_back(close, run.release);
        }
    }
    // Vowel height scales the amplitude jaw; frication and alveolar murmur bring the teeth near together.
    // Outside the lip closures the lips part in speech: no speech frame is shut by the height scaling.
    for (std::size_t i = 0; i < n; ++i) {
        if (lingual_stop[i]) {
            open[i] = static_cast<float>(params.consonant_open);
            continue;
        }
        if (open[i] <= 0.0f) continue;
        if (kind[i] == Frame::Sibilant || kind[i] == Frame::Labiodental || kind[i] == Frame::Alveolar)
            open[i] = static_cast<float>(params.consonant_open);
        else
            open[i] = static_cast<float>(std::max<double>(open[i] * height[i], std::min<double>(open[i], params.consonant_open)));
    }
    // Lighter smoothing than the paper's jaw (acoustic_smoothing_ms, 5 ms against smoothing_ms' 25): the
    // jaw speed limit below already turns every jump into a ramp, and a 25 ms Gaussian blurred each
    // consonant's dip into its vowels and each vowel's height into its consonants (dev corpus,
    // docs/scheduler.md: open_in_closure 0.128 -> 0.113, chatter 0.098 -> 0.085, vowel_open 0.282 -> 0.301).
    open = gaussian_smooth(open, params.acoustic_smoothing_ms / 1000.0 / jaw.step_s);

    const double close_s = params.close_ms / 1000.0, release_s = params.release_ms / 1000.0;
    shut_on_closures(open, jaw, closures, close_s, release_s);
    for (const auto& [close, release] : closures) {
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
            // Held at least min_shape_ms, centred on the run: a shorter shape flickers (Rhubarb's
            // timing optimisation holds shapes 70 ms for the same reason).
            const double centre = 0.5 * (jaw.time_at(i) + jaw.time_at(j - 1));
            const double half = 0.5 * std::max(jaw.time_at(j - 1) - jaw.time_at(i), params.min_shape_ms / 1000.0);
            MouthEvent e;
            e.peak_s = std::max(0.0, centre - half);
            e.release_s = std::min(analysis.duration_s, centre + half);
            e.start_s = std::max(0.0, e.peak_s - release_s);
            e.end_s = std::min(analysis.duration_s, e.release_s + release_s);
            e.shape = shape_of(k);
            if (e.start_s < e.peak_s && e.release_s < e.end_s) out.consonants.push_back(e);
        }
        i = j;
    }
    std::sort(out.consonants.begin(), out.consonants.end(),
              [](const MouthEvent& x, const MouthEvent& y) { return x.start_s < y.start_s; });
    limit_speed(open, params.max_jaw_speed * jaw.step_s);
    apply_deadband(open, params.min_open);
    jaw.values = std::move(open);
    return out;
}

Contour schedule_jaw(const SpeechAnalysis& analysis, const LipSyncParams& params) {
    return schedule_lipsync(analysis, params).jaw_open;
}

}  // namespace promanim
