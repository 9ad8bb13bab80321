// Lip sync from timed phones (the `transcript` source; the `phonetic` source takes only the vowels'
// heights and visemes from it, since recognised places of articulation are unreliable: lipsync.cpp,
// docs/scheduler.md "Lip-sync sources"): the same jaw curve and mouth events as the acoustic source,
// but each phone says what the mouth does instead of the spectrum guessing it:
//   - /p b m/ shut the lips and the jaw (PP), the closure ending at the stop's release and held at
//     least min_closure_ms, approached over close_ms (anticipation) and opened over release_ms;
//   - /f v/ put the lower lip to the teeth (FF), /w/ rounds the lips (U), both on an almost closed jaw
//     (lip_consonant_open);
//   - sibilants and dentals bring the teeth near together (SS), /t d n l/ raise the tongue (nn), both at
//     consonant_open;
//   - /k g ng y r/ are made behind the lips with the tongue, on the jaw of /t d n l/ (consonant_open);
//     /h/ takes the jaw of the next vowel (it is that vowel breathed);
//   - vowels open the jaw by height (open 1, mid half way, close close_vowel_open), diphthongs glide
//     diphthong_glide of the way to their second element (0 by default: one height), and rounded
//     vowels round the lips from the start of the consonants before them (anticipatory rounding);
//   - every phone holds its target over its middle half (consonants as vowels do);
//   - silence of kPhonePauseS or more closes the mouth; shorter silences inside speech (stop closures,
//     recognition gaps) are bridged, and frames of vowels and silences whose signal is below the
//     speech gate are shut (an aligned vowel stretched over a pause).
// The targets are joined linearly, smoothed with a zero-phase Gaussian of phone_smoothing_ms, and the
// closures are imposed afterwards so that no smoothing opens them.
#include <algorithm>
#include <cmath>

#include "promanim/phones.hpp"
#include "promanim/schedule.hpp"
#include "schedule/mouth_curves.hpp"

namespace promanim {

namespace {

// Pauses are silences of at least kPhonePauseS (promanim/analysis.hpp); shorter ones keep the
// neighbours' shapes.

// A stop's burst follows its closure; the lips open this long before the phone's end (at most a
// quarter of the phone).
constexpr double kBurstS = 0.01;
// Rounding starts at most this long before a rounded vowel (over the consonants before it).
constexpr double kRoundingLeadS = 0.2;
// Shapes shorter than this (two 100 Hz frames) are held to it: a one-frame shape is not seen.
constexpr double kMinShapeS = 0.02;

enum class Kind { Silence, Bilabial, Labiodental, Rounded, Sibilant, Alveolar, Back, Breath, Vowel };

Kind kind_of(const std::string& p) {
    if (p == "SIL") return Kind::Silence;
    if (is_bilabial_phone(p)) return Kind::Bilabial;
    if (p == "F" || p == "V") return Kind::Labiodental;
    if (p == "W") return Kind::Rounded;
    if (p == "S" || p == "Z" || p == "SH" || p == "ZH" || p == "CH" || p == "JH" || p == "TH" || p == "DH") return Kind::Sibilant;
    if (p == "T" || p == "D" || p == "N" || p == "L") return Kind::Alveolar;
    if (p == "HH") return Kind::Breath;
    if (is_vowel_phone(p)) return Kind::Vowel;
    return Kind::Back;  // K G NG Y R
}

struct VowelShape {
    double first = 1.0, second = 1.0;  // jaw at the start and end (diphthongs glide)
    const char* viseme = "aa";
    bool rounded = false;
};

// A vowel's jaw heights at its start and end (a diphthong's second element in full), viseme and rounding.
VowelShape vowel_shape_with_glide(const std::string& p, const LipSyncParams& params) {
    const double open = 1.0, close = params.close_vowel_open, mid = 0.5 * (open + close);
    if (p == "AA" || p == "AE") return {open, open, "aa", false};
    if (p == "AH") return {mid, mid, "aa", false};
    if (p == "AO") return {open, open, "O", true};
    if (p == "AY") return {open, close, "aa", false};
    if (p == "AW") return {open, close, "aa", true};
    if (p == "EH") return {mid, mid, "E", false};
    if (p == "ER") return {mid, mid, "E", false};
    if (p == "EY") return {mid, close, "E", false};
    if (p == "OW") return {mid, close, "O", true};
    if (p == "OY") return {mid, close, "O", true};
    if (p == "IH" || p == "IY") return {close, close, "I", false};
    return {close, close, "U", true};  // UH UW
}

// A diphthong's jaw moves diphthong_glide of the way from its first height to its second element's.
VowelShape vowel_shape(const std::string& p, const LipSyncParams& params) {
    VowelShape v = vowel_shape_with_glide(p, params);
    v.second = v.first + params.diphthong_glide * (v.second - v.first);
    return v;
}

MouthEvent shape_event(const char* shape, double start, double peak, double release, double end, double duration) {
    MouthEvent e;
    e.shape = shape;
    e.start_s = std::max(0.0, start);
    e.peak_s = std::max(peak, e.start_s + 1e-3);
    e.release_s = std::max(release, e.peak_s);
    e.end_s = std::min(duration, std::max(end, e.release_s + 1e-3));
    return e;
}

// The quietest level that is still speech: the acoustic jaw's gate (gate_db under the file's loud
// speech, never under silence_floor_db, and noise_gate_db over the steady noise floor).
double speech_gate_db(const std::vector<float>& level, const LipSyncParams& params) {
    auto quantile = [&level](double q) {
        std::vector<float> v = level;
        const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
        std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
        return static_cast<double>(v[k]);
    };
    double gate = std::max(quantile(0.95) + params.gate_db, params.silence_floor_db);
    if (params.noise_percentile > 0.0) gate = std::max(gate, quantile(params.noise_percentile) + params.noise_gate_db);
    return gate;
}

// Frames the phones give to a vowel or a silence but whose signal is below the speech gate are a pause:
// an aligner stretches a phrase's last vowel over the quiet after it and leaves the pause a few frames
// (dev corpus: a 135 ms comma pause aligned as 30 ms of silence, the mouth open at 0.87 through it).
// Consonants are left alone: a stop's closure is silent and its jaw stays where the consonant holds it.
void close_silent_vowels_and_pauses(std::vector<float>& open, const Contour& jaw, const std::vector<float>& level,
                                    const std::vector<TimedPhone>& phones, const LipSyncParams& params) {
    if (level.size() != open.size() || level.empty()) return;
    const double gate = speech_gate_db(level, params);
    std::size_t p = 0;
    for (std::size_t i = 0; i < open.size(); ++i) {
        const double t = jaw.time_at(i);
        while (p < phones.size() && phones[p].end_s <= t) ++p;
        if (p == phones.size()) break;
        if (t < phones[p].start_s || level[i] >= gate) continue;
        const Kind kind = kind_of(phones[p].phone);
        if (kind == Kind::Vowel || kind == Kind::Silence) open[i] = 0.0f;
    }
}

}  // namespace

LipSync schedule_lipsync_phones(const SpeechAnalysis& analysis, const LipSyncParams& params) {
    LipSync out;
    Contour& jaw = out.jaw_open;
    jaw.start_s = analysis.rms_db.start_s;
    jaw.step_s = analysis.rms_db.step_s > 0.0 ? analysis.rms_db.step_s : 0.01;
    const std::size_t n = analysis.rms_db.values.size();
    jaw.values.assign(n, 0.0f);
    const std::vector<TimedPhone>& phones = analysis.phones;
    if (n == 0 || phones.empty()) return out;

    // The next vowel after each phone (its anticipation target), -1 when a pause or the end comes first.
    std::vector<int> next_vowel(phones.size(), -1);
    for (std::size_t i = phones.size(); i-- > 0;) {
        const bool pause = phones[i].phone == "SIL" && phones[i].end_s - phones[i].start_s >= kPhonePauseS;
        if (i + 1 < phones.size() && !pause)
            next_vowel[i] = is_vowel_phone(phones[i + 1].phone) ? static_cast<int>(i + 1) : next_vowel[i + 1];
    }
    auto anticipated = [&](std::size_t i) {
        return next_vowel[i] < 0 ? params.consonant_open : vowel_shape(phones[static_cast<std::size_t>(next_vowel[i])].phone, params).first;
    };

    // Targets: (time, jaw) knots joined linearly.
    std::vector<std::pair<double, double>> knots;
    std::vector<std::pair<double, double>> closures;  // (close, release)
    const double duration = analysis.duration_s;
    for (std::size_t i = 0; i < phones.size(); ++i) {
        const TimedPhone& p = phones[i];
        const double a = p.start_s, b = p.end_s, d = b - a;
        // A consonant holds its target over its middle half, as a vowel does: the constriction lasts the
        // phone (a fricative's frication, a nasal's murmur), and the smoothing makes the transitions. One
        // knot at its midpoint left the jaw half way to the vowels at both its edges (transcript r on the
        // dev corpus 0.698 -> 0.716).
        auto hold = [&](double value) {
            knots.emplace_back(a + 0.25 * d, value);
            knots.emplace_back(b - 0.25 * d, value);
        };
        switch (kind_of(p.phone)) {
        case Kind::Silence:
            if (d >= kPhonePauseS) {
                const double ramp = std::min(0.05, 0.25 * d);
                knots.emplace_back(a + ramp, 0.0);
                knots.emplace_back(b - ramp, 0.0);
            }
            break;
        case Kind::Bilabial: {
            hold(0.0);
            // A voiceless closure is often recognised as a short silence just before the stop: the lips
            // are shut through it too.
            double close = a;
            if (i > 0 && phones[i - 1].phone == "SIL" && phones[i - 1].end_s - phones[i - 1].start_s < kPhonePauseS)
                close = phones[i - 1].start_s;
            const double release = p.phone == "M" ? b : b - std::min(kBurstS, 0.25 * d);
            close = std::max(0.0, std::min(close, release - params.min_closure_ms / 1000.0));
            if (!closures.empty() && close <= closures.back().second) closures.back().second = std::max(closures.back().second, release);
            else closures.emplace_back(close, release);
            break;
        }
        case Kind::Labiodental:
            hold(params.lip_consonant_open);
            out.consonants.push_back(shape_event("FF", a - params.release_ms / 1000.0, a, std::max(b, a + kMinShapeS),
                                                 b + params.release_ms / 1000.0, duration));
            break;
        case Kind::Rounded:
            hold(params.lip_consonant_open);
            out.consonants.push_back(shape_event("U", a - params.close_ms / 1000.0, a, std::max(b, a + kMinShapeS),
                                                 b + params.release_ms / 1000.0, duration));
            break;
        case Kind::Sibilant:
        case Kind::Alveolar:
            hold(params.consonant_open);
            out.consonants.push_back(shape_event(kind_of(p.phone) == Kind::Sibilant ? "SS" : "nn", a - params.release_ms / 1000.0,
                                                 a, std::max(b, a + kMinShapeS), b + params.release_ms / 1000.0, duration));
            break;
        case Kind::Back:
            hold(params.consonant_open);
            break;
        case Kind::Breath:
            hold(std::max(params.consonant_open, anticipated(i)));
            break;
        case Kind::Vowel: {
            const VowelShape v = vowel_shape(p.phone, params);
            knots.emplace_back(a + 0.25 * d, v.first);
            knots.emplace_back(b - 0.25 * d, v.second);
            // Vowel viseme by identity; the schedule relabels the formant-chosen vowel shapes with it.
            out.vowel_visemes.push_back(shape_event(v.viseme, a, a + 0.25 * d, b - 0.25 * d, b, duration));
            if (v.rounded) {
                // Rounding starts over the consonants before the vowel, not across a pause or a closure.
                double lead = a;
                for (std::size_t k = i; k-- > 0;) {
                    const Kind kk = kind_of(phones[k].phone);
                    if (kk == Kind::Vowel || kk == Kind::Silence || kk == Kind::Bilabial || a - phones[k].start_s > kRoundingLeadS) break;
                    lead = phones[k].start_s;
                }
                out.consonants.push_back(shape_event(v.viseme, std::min(lead, a - params.close_ms / 1000.0), a,
                                                     std::max(b - 0.25 * d, a + kMinShapeS), b + params.release_ms / 1000.0, duration));
            }
            break;
        }
        }
    }
    std::sort(knots.begin(), knots.end());

    std::vector<float> open(n, 0.0f);
    std::size_t k = 0;
    const double speech_start = phones.front().start_s, speech_end = phones.back().end_s;
    for (std::size_t i = 0; i < n && !knots.empty(); ++i) {
        const double t = jaw.time_at(i);
        if (t < speech_start || t > speech_end) continue;  // outside what was decoded: closed
        while (k + 1 < knots.size() && knots[k + 1].first <= t) ++k;
        double v = knots[k].second;
        if (t < knots[k].first) v = knots[k].second * std::clamp(1.0 - (knots[k].first - t) / 0.05, 0.0, 1.0);
        else if (k + 1 < knots.size())
            v += (knots[k + 1].second - v) * (t - knots[k].first) / std::max(1e-9, knots[k + 1].first - knots[k].first);
        else v *= std::clamp(1.0 - (t - knots[k].first) / 0.05, 0.0, 1.0);
        open[i] = static_cast<float>(std::clamp(v, 0.0, 1.0));
    }
    close_silent_vowels_and_pauses(open, jaw, analysis.rms_db.values, phones, params);
    open = gaussian_smooth(open, params.phone_smoothing_ms / 1000.0 / jaw.step_s);

    const double close_s = params.close_ms / 1000.0, release_s = params.release_ms / 1000.0;
    shut_on_closures(open, jaw, closures, close_s, release_s);
    for (const auto& [close, release] : closures) {
        MouthEvent e = shape_event("PP", close - close_s, close, release, release + release_s, duration);
        if (e.end_s > e.release_s && e.start_s < e.peak_s) out.consonants.push_back(e);
    }
    // Lip shapes do not overlap a closure's hold: the lips are shut there.
    std::vector<MouthEvent> kept;
    for (MouthEvent& e : out.consonants) {
        if (e.shape != "PP")
            for (const auto& [close, release] : closures) {
                if (close <= e.peak_s && e.peak_s < release) e.peak_s = release;
                if (close < e.end_s && e.end_s <= release) e.end_s = close;
            }
        e.release_s = std::max(e.release_s, e.peak_s);
        if (e.start_s < e.peak_s && e.peak_s <= e.release_s && e.release_s < e.end_s && e.end_s <= duration) kept.push_back(e);
    }
    out.consonants = std::move(kept);
    std::stable_sort(out.consonants.begin(), out.consonants.end(),
                     [](const MouthEvent& x, const MouthEvent& y) { return x.start_s < y.start_s; });
    for (float& v : open)  // the acoustic jaw's deadband: exactly closed, not nearly
        v = v <= params.min_open ? 0.0f : static_cast<float>(std::clamp((v - params.min_open) / (1.0 - params.min_open), 0.0, 1.0));
    jaw.values = std::move(open);
    return out;
}

}  // namespace promanim
