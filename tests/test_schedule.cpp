// Scheduler: lip sync from the amplitude envelope (section 5.4) and spontaneous blinks (section 5.2).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/random.hpp"
#include "promanim/analysis.hpp"
#include "promanim/audio.hpp"
#include "promanim/profile.hpp"
#include "promanim/rig.hpp"
#include "promanim/motion.hpp"
#include "promanim/schedule.hpp"
#include "test_support.hpp"

using namespace promanim;

namespace {

// Tone bursts of `on` seconds separated by `off` seconds of silence.
Audio bursts(double on, double off, int count, int rate = 16000) {
    Audio a;
    a.sample_rate_hz = rate;
    const auto period = static_cast<std::size_t>((on + off) * rate);
    a.samples.assign(period * static_cast<std::size_t>(count) + static_cast<std::size_t>(off * rate), 0.0f);
    for (int b = 0; b < count; ++b)
        for (std::size_t i = 0; i < static_cast<std::size_t>(on * rate); ++i) {
            const std::size_t at = static_cast<std::size_t>(off * rate) + static_cast<std::size_t>(b) * period + i;
            a.samples[at] = 0.5f * static_cast<float>(std::sin(2.0 * std::numbers::pi * 200.0 * double(i) / rate));
        }
    return a;
}

SpeechAnalysis analyse(const Audio& a) { return analyse_speech(a, AnalysisParams{}); }

// Source-filter speech at 16 kHz for the consonant tests: a 120 Hz pulse train (voiced) or white
// noise through second-order resonators, each segment scaled to an RMS level in dB re the vowels.
constexpr int kSynthRate = 16000;

std::vector<float> resonated(std::vector<float> x, std::initializer_list<std::pair<double, double>> formants) {
    return test::resonated(std::move(x), formants, kSynthRate);
}

std::vector<float> pulses(double dur) {
    std::vector<float> x(static_cast<std::size_t>(dur * kSynthRate), 0.0f);
    for (std::size_t i = 0; i < x.size(); i += kSynthRate / 120) x[i] = 1.0f;
    return x;
}

std::vector<float> noise(double dur, std::uint64_t seed) {
    Random rng(seed, "synth-noise");
    std::vector<float> x(static_cast<std::size_t>(dur * kSynthRate));
    for (float& v : x) v = static_cast<float>(rng.uniform(-1.0, 1.0));
    return x;
}

// White noise tilted +12 dB/octave (two passes of first differences): frication or a tongue burst,
// loud in the high band.
std::vector<float> high_noise(double dur, std::uint64_t seed) {
    std::vector<float> x = noise(dur, seed);
    for (int pass = 0; pass < 2; ++pass)
        for (std::size_t i = x.size() - 1; i > 0; --i) x[i] -= x[i - 1];
    return x;
}

void append(Audio& a, std::vector<float> x, double level_db) {
    double e = 0.0;
    for (float v : x) e += double(v) * v;
    const double rms = std::sqrt(e / static_cast<double>(std::max<std::size_t>(1, x.size())));
    const double gain = rms > 0.0 ? 0.1 * std::pow(10.0, level_db / 20.0) / rms : 0.0;
    for (float v : x) a.samples.push_back(static_cast<float>(v * gain));
}

std::vector<float> vowel(double f1, double f2, double dur) {
    return resonated(pulses(dur), {{f1, 80.0}, {f2, 100.0}, {2600.0, 150.0}});
}

// silence, /a/, the consonant, /a/, silence; the consonant spans [0.55, 0.55 + its length) s.
Audio vcv(const std::vector<float>& consonant, double level_db) {
    Audio a;
    a.sample_rate_hz = kSynthRate;
    append(a, std::vector<float>(static_cast<std::size_t>(0.3 * kSynthRate), 0.0f), 0.0);
    append(a, vowel(750.0, 1250.0, 0.25), 0.0);
    append(a, consonant, level_db);
    append(a, vowel(750.0, 1250.0, 0.25), 0.0);
    append(a, std::vector<float>(static_cast<std::size_t>(0.3 * kSynthRate), 0.0f), 0.0);
    return a;
}

// /ama/: a 90 ms nasal murmur (two 250 Hz resonances) 6 dB under the vowels, spanning 0.55-0.64 s.
SpeechAnalysis analysed_ama() {
    return analyse(vcv(resonated(pulses(0.09), {{250.0, 100.0}, {250.0, 100.0}}), -6.0));
}

// The longest stretch, in 10 ms frames, of [from, to) where the jaw is below `below`.
int closed_frames(const Contour& jaw, double from, double to, float below) {
    int run = 0, best = 0;
    for (double t = from; t < to; t += 0.01) {
        run = jaw.sample(t) < below ? run + 1 : 0;
        best = std::max(best, run);
    }
    return best;
}

float lowest(const Contour& jaw, double from, double to) {
    float m = 1.0f;
    for (double t = from; t < to; t += 0.01) m = std::min(m, jaw.sample(t));
    return m;
}

}  // namespace

TEST_CASE("lips shut on a voiced stop closure and a bilabial murmur even when the signal is loud", "[schedule]") {
    // /aba/: a 70 ms voice bar (voicing through a 150 Hz resonance, the first formant gone) ending in a
    // 15 ms burst; /ama/: 90 ms of nasal murmur (250 Hz resonance, nothing at 2-3 kHz) only 6 dB down.
    std::vector<float> voice_bar = resonated(pulses(0.07), {{150.0, 60.0}});
    const std::vector<float> burst = resonated(noise(0.015, 3), {{1200.0, 800.0}});
    for (std::size_t i = 0; i < burst.size(); ++i) voice_bar.push_back(burst[i] * 0.02f);
    const std::vector<float> murmur = resonated(pulses(0.09), {{250.0, 100.0}, {250.0, 100.0}});
    struct Case { const char* name; const std::vector<float>* x; double level_db, length_s; };
    for (const Case c : {Case{"aba", &voice_bar, -14.0, 0.085}, Case{"ama", &murmur, -6.0, 0.09}}) {
        INFO(c.name);
        const Audio a = vcv(*c.x, c.level_db);
        const SpeechAnalysis s = analyse(a);
        const LipSync lips = schedule_lipsync(s, LipSyncParams{});
        // Shut (below 5 % of the range) for at least 20 ms inside the consonant, open in the vowels.
        CHECK(closed_frames(lips.jaw_open, 0.55, 0.55 + c.length_s, 0.05f) >= 2);
        CHECK(lips.jaw_open.sample(0.42f) > 0.5f);
        CHECK(lips.jaw_open.sample(0.55 + c.length_s + 0.13) > 0.5f);
        // A PP closure ends at the release, within 30 ms of the consonant's end, and starts before it.
        const auto pp = std::find_if(lips.consonants.begin(), lips.consonants.end(), [&](const MouthEvent& e) {
            return e.shape == "PP" && e.release_s > 0.55 && e.peak_s < 0.55 + c.length_s;
        });
        REQUIRE(pp != lips.consonants.end());
        CHECK(std::abs(pp->release_s - (0.55 + c.length_s)) < 0.03);
        CHECK(pp->release_s - pp->peak_s >= LipSyncParams{}.min_closure_ms / 1000.0 - 1e-9);
        // The paper's amplitude jaw keeps the mouth open through both: what the closure detection adds.
        LipSyncParams paper;
        paper.source = LipSyncSource::Amplitude;
        CHECK(lowest(schedule_jaw(s, paper), 0.55, 0.55 + c.length_s) > 0.15f);
    }
}

TEST_CASE("frication and an alveolar murmur bring the teeth together without shutting the lips", "[schedule]") {
    // /asa/: 100 ms of high-band noise 12 dB down; /ana/: murmur with energy at 2.2 kHz (the /n/
    // antiresonance sits higher than /m/'s, so its upper band stays).
    const std::vector<float> hiss = high_noise(0.1, 5);
    const std::vector<float> alveolar = resonated(pulses(0.09), {{250.0, 100.0}, {2200.0, 200.0}});
    struct Case { const char* name; const std::vector<float>* x; double level_db; const char* shape; };
    for (const Case c : {Case{"asa", &hiss, -12.0, "SS"}, Case{"ana", &alveolar, -6.0, "nn"}}) {
        INFO(c.name);
        const LipSync lips = schedule_lipsync(analyse(vcv(*c.x, c.level_db)), LipSyncParams{});
        // Never shut inside the consonant: a viewer would see a /p/.
        CHECK(lowest(lips.jaw_open, 0.57, 0.63) >= 0.15f);
        if (std::string(c.shape) == "SS") CHECK(lowest(lips.jaw_open, 0.57, 0.63) <= LipSyncParams{}.consonant_open + 0.05);
        for (const MouthEvent& e : lips.consonants) CHECK_FALSE((e.shape == "PP" && e.release_s > 0.56 && e.peak_s < 0.63));
        CHECK(std::any_of(lips.consonants.begin(), lips.consonants.end(),
                          [&](const MouthEvent& e) { return e.shape == c.shape && e.peak_s < 0.6 && e.release_s > 0.58; }));
    }
}

TEST_CASE("a murmur read as /n/ shuts the lips when the next vowel's F2 rises out of the labial locus", "[schedule][lipsync]") {
    // /ana/'s murmur keeps its 2-3 kHz band, so the band cue reads /n/ (lips apart). Leaving the lips,
    // F2 starts low and rises to the vowel's own; leaving the tongue it starts near the vowel's here
    // (F2 1250 Hz, close to the alveolar locus' side). The analysis measures F2 at the vowel's onset;
    // the same murmur with the onset's F2 set 300 Hz under the middle's is /m/.
    const std::vector<float> alveolar = resonated(pulses(0.09), {{250.0, 100.0}, {2200.0, 200.0}});
    SpeechAnalysis s = analyse(vcv(alveolar, -6.0));
    REQUIRE(s.vowels.size() == 2);
    const Vowel& after = s.vowels[1];
    REQUIRE(after.f2_hz);
    REQUIRE(after.onset_f2_hz);
    // The synthetic vowel is steady; its onset's frames reach into the murmur's 2.2 kHz resonance, so
    // the measured onset F2 lies above the middle's: no rise, and the band cue's /n/ stands.
    CHECK(*after.onset_f2_hz > *after.f2_hz);
    auto shut = [](const SpeechAnalysis& a, const LipSyncParams& p) {
        const LipSync lips = schedule_lipsync(a, p);
        return closed_frames(lips.jaw_open, 0.55, 0.64, 0.05f) >= 2 &&
               std::any_of(lips.consonants.begin(), lips.consonants.end(),
                           [](const MouthEvent& e) { return e.shape == "PP" && e.release_s > 0.56 && e.peak_s < 0.64; });
    };
    CHECK_FALSE(shut(s, LipSyncParams{}));
    s.vowels[1].onset_f2_hz = *s.vowels[1].f2_hz - 300.0;
    CHECK(shut(s, LipSyncParams{}));
    LipSyncParams off;
    off.labial_f2_rise_hz = 0.0;  // the cue off: the band cue alone, lips apart
    CHECK_FALSE(shut(s, off));
    LipSyncParams strict;
    strict.labial_f2_rise_hz = 400.0;  // a 300 Hz rise is not enough at 400
    CHECK_FALSE(shut(s, strict));
}

TEST_CASE("an open vowel opens the jaw wider than a close one at the same loudness", "[schedule]") {
    Audio a;
    a.sample_rate_hz = kSynthRate;
    const std::vector<float> gap(static_cast<std::size_t>(0.3 * kSynthRate), 0.0f);
    append(a, gap, 0.0);
    append(a, vowel(750.0, 1250.0, 0.25), 0.0);  // /a/ at 0.3-0.55 s
    append(a, gap, 0.0);
    append(a, vowel(300.0, 2300.0, 0.25), 0.0);  // /i/ at 0.85-1.1 s
    append(a, gap, 0.0);
    const SpeechAnalysis s = analyse(a);
    REQUIRE(s.vowels.size() == 2);
    const Contour jaw = schedule_jaw(s, LipSyncParams{});
    const float open_a = jaw.sample(s.vowels[0].peak_s), open_i = jaw.sample(s.vowels[1].peak_s);
    INFO("/a/ " << open_a << " /i/ " << open_i);
    CHECK(open_a > 0.8f);
    CHECK(open_i < 0.6f * open_a);
    CHECK(open_i > 0.2f);
    LipSyncParams off;
    off.close_vowel_open = 1.0;  // vowel height off: the amplitude alone, both alike
    const Contour flat = schedule_jaw(s, off);
    CHECK(flat.sample(s.vowels[1].peak_s) == Approx(flat.sample(s.vowels[0].peak_s)).margin(0.1));
}

TEST_CASE("vowel height is measured against the speaker's own vowels", "[schedule]") {
    // A voice whose open vowels have F1 600 Hz and close ones 350 Hz (a low, compressed vowel space):
    // against the fixed anchors (300 and 800 Hz) both sit in the middle of the range; against the
    // speaker's own range the open vowels open fully and the close ones close_vowel_open of the way.
    Audio a;
    a.sample_rate_hz = kSynthRate;
    const std::vector<float> gap(static_cast<std::size_t>(0.25 * kSynthRate), 0.0f);
    append(a, gap, 0.0);
    for (int k = 0; k < 4; ++k) {
        append(a, vowel(600.0, 1200.0, 0.2), 0.0);
        append(a, gap, 0.0);
        append(a, vowel(350.0, 2200.0, 0.2), 0.0);
        append(a, gap, 0.0);
    }
    const SpeechAnalysis s = analyse(a);
    REQUIRE(s.vowels.size() == 8);
    auto heights = [&](const LipSyncParams& p) {
        const Contour jaw = schedule_jaw(s, p);
        double open_sum = 0.0, close_sum = 0.0;
        for (std::size_t k = 0; k < s.vowels.size(); ++k) (k % 2 == 0 ? open_sum : close_sum) += jaw.sample(s.vowels[k].peak_s);
        return std::pair<double, double>{open_sum / 4.0, close_sum / 4.0};
    };
    LipSyncParams fixed, own;
    fixed.vowel_range_quantile = 0.0;
    own.vowel_range_prior = 0.0;  // the file's own range alone
    const auto [open_own, close_own] = heights(own);
    const auto [open_fixed, close_fixed] = heights(fixed);
    const auto [open_default, close_default] = heights(LipSyncParams{});
    INFO("own range: open " << open_own << " close " << close_own << "; fixed anchors: open " << open_fixed << " close "
                            << close_fixed << "; default: open " << open_default << " close " << close_default);
    CHECK(open_own > 0.85);
    CHECK(open_own > open_fixed + 0.1);
    CHECK(close_own < close_fixed);
    CHECK(open_own - close_own > open_fixed - close_fixed + 0.15);
    // The default weighs the file's eight vowels against eight at the fixed anchors: in between.
    CHECK(open_default > open_fixed + 0.03);
    CHECK(open_default < open_own - 0.03);
    // Weighed against many vowels at the fixed anchors, the file's own range hardly moves them.
    LipSyncParams prior;
    prior.vowel_range_prior = 1000.0;
    const auto [open_prior, close_prior] = heights(prior);
    CHECK(open_prior == Approx(open_fixed).margin(0.03));
    CHECK(close_prior == Approx(close_fixed).margin(0.03));
}

TEST_CASE("a nasal before a tongue stop keeps the lips apart and before a lip stop shuts them", "[schedule]") {
    // /a/, a murmur whose spectrum alone reads as /m/ (250 Hz, nothing at 2-3 kHz), an alveolar murmur
    // (2.2 kHz present), a 60 ms silent closure, a burst, /a/. Released into a high burst (/t/) the
    // cluster is /nt/: the nasal is made where the stop is, and no lip closure is shown; released into
    // a weak low burst (/p/) it is /mp/ and the lips shut.
    const std::vector<float> labial_murmur = resonated(pulses(0.06), {{250.0, 100.0}, {250.0, 100.0}});
    const std::vector<float> alveolar_murmur = resonated(pulses(0.03), {{250.0, 100.0}, {2200.0, 200.0}});
    const std::vector<float> high_burst = high_noise(0.015, 11);
    const std::vector<float> low_burst = resonated(noise(0.015, 12), {{300.0, 300.0}});
    struct Case { const char* name; const std::vector<float>* burst; bool lips_shut; };
    for (const Case c : {Case{"anta", &high_burst, false}, Case{"ampa", &low_burst, true}}) {
        INFO(c.name);
        Audio a;
        a.sample_rate_hz = kSynthRate;
        append(a, std::vector<float>(static_cast<std::size_t>(0.3 * kSynthRate), 0.0f), 0.0);
        append(a, vowel(750.0, 1250.0, 0.25), 0.0);   // 0.30-0.55 s
        append(a, labial_murmur, -6.0);                // 0.55-0.61 s
        append(a, alveolar_murmur, -6.0);              // 0.61-0.64 s
        append(a, std::vector<float>(static_cast<std::size_t>(0.06 * kSynthRate), 0.0f), 0.0);  // 0.64-0.70 s
        append(a, *c.burst, -12.0);                     // 0.70-0.715 s
        append(a, vowel(750.0, 1250.0, 0.25), 0.0);
        append(a, std::vector<float>(static_cast<std::size_t>(0.3 * kSynthRate), 0.0f), 0.0);
        const LipSync lips = schedule_lipsync(analyse(a), LipSyncParams{});
        const bool pp_on_murmur = std::any_of(lips.consonants.begin(), lips.consonants.end(), [](const MouthEvent& e) {
            return e.shape == "PP" && e.release_s > 0.56 && e.peak_s < 0.60;
        });
        CHECK(pp_on_murmur == c.lips_shut);
        if (c.lips_shut) CHECK(closed_frames(lips.jaw_open, 0.55, 0.72, 0.05f) >= 2);
        else CHECK(lowest(lips.jaw_open, 0.56, 0.60) >= 0.15f);
    }
}

TEST_CASE("a bilabial murmur under steady noise still shuts the lips", "[schedule]") {
    // /ama/ under white noise 20 dB below the vowels, over the whole file (so its floor is measured in
    // the pauses): the noise fills the murmur's 2-3 kHz band, which must not make the /m/ an /n/.
    const std::vector<float> murmur = resonated(pulses(0.09), {{250.0, 100.0}, {250.0, 100.0}});
    Audio a = vcv(murmur, -6.0);
    Random rng(21, "test-noise");
    for (float& v : a.samples) v += static_cast<float>(0.01 * rng.uniform(-1.0, 1.0) * std::sqrt(3.0));
    const LipSync lips = schedule_lipsync(analyse(a), LipSyncParams{});
    CHECK(closed_frames(lips.jaw_open, 0.55, 0.64, 0.05f) >= 2);
    CHECK(std::any_of(lips.consonants.begin(), lips.consonants.end(),
                      [](const MouthEvent& e) { return e.shape == "PP" && e.release_s > 0.56 && e.peak_s < 0.64; }));
}

TEST_CASE("under noise that raises the gate, loud open vowels still open the mouth fully", "[schedule]") {
    // /a/ and /i/ under white noise 12 dB below the vowels over the whole file: the noise floor lifts the
    // gate to about 12 dB under the loud speech, and the acoustic source fits its level range to the span
    // left (fit_range), so /a/ opens fully and /i/ stays apart from it. With the paper's fixed 30 dB range
    // the /a/ opened only about a quarter of the way (0.27 here; slt_s02__snr10 of the dev corpus: vowel_open 0.04 against 0.34 clean).
    Audio a;
    a.sample_rate_hz = kSynthRate;
    const std::vector<float> gap(static_cast<std::size_t>(0.3 * kSynthRate), 0.0f);
    for (int k = 0; k < 3; ++k) {
        append(a, gap, 0.0);
        append(a, vowel(750.0, 1250.0, 0.25), 0.0);
        append(a, gap, 0.0);
        append(a, vowel(300.0, 2300.0, 0.25), 0.0);
    }
    append(a, gap, 0.0);
    Random rng(33, "test-noise");
    for (float& v : a.samples) v += static_cast<float>(0.025 * rng.uniform(-1.0, 1.0) * std::sqrt(3.0));
    const SpeechAnalysis s = analyse(a);
    REQUIRE(s.vowels.size() == 6);
    const Contour jaw = schedule_jaw(s, LipSyncParams{});
    for (std::size_t k = 0; k < s.vowels.size(); k += 2) {
        INFO("vowel " << k << " /a/ " << jaw.sample(s.vowels[k].peak_s) << " /i/ " << jaw.sample(s.vowels[k + 1].peak_s));
        CHECK(jaw.sample(s.vowels[k].peak_s) > 0.8f);
        CHECK(jaw.sample(s.vowels[k + 1].peak_s) < 0.7f * jaw.sample(s.vowels[k].peak_s));
    }
    CHECK(jaw.sample(0.15) == 0.0f);  // the noise alone keeps the mouth shut
}

TEST_CASE("a tongue burst that stays under the gate keeps the lips apart, a weak lip burst does not", "[schedule]") {
    // /ata/ and /apa/ with a 60 ms silent closure and a burst too weak to lift the level over the gate
    // (-36 dB re the vowels): the closure run takes the burst in. Inside the run's last RMS window the
    // burst is still weighed (inside_burst_db): a high /t/ burst keeps the lips apart (the teeth close),
    // a low /p/ burst shuts them.
    const std::vector<float> high_burst = high_noise(0.015, 41);
    const std::vector<float> low_burst = resonated(noise(0.015, 42), {{300.0, 300.0}});
    struct Case { const char* name; const std::vector<float>* burst; bool lips_shut; };
    for (const Case c : {Case{"ata", &high_burst, false}, Case{"apa", &low_burst, true}}) {
        INFO(c.name);
        std::vector<float> stop(static_cast<std::size_t>(0.06 * kSynthRate), 0.0f);
        Audio a = vcv(stop, 0.0);  // silence, /a/, 60 ms closure at 0.55 s, /a/, silence
        // The burst's samples go at the end of the closure, scaled to -36 dB re the vowels.
        Audio b;
        b.sample_rate_hz = kSynthRate;
        append(b, *c.burst, -36.0);
        const auto at = static_cast<std::size_t>(0.595 * kSynthRate);  // 0.595-0.61 s, just before the vowel
        for (std::size_t i = 0; i < b.samples.size(); ++i) a.samples[at + i] += b.samples[i];
        const LipSync lips = schedule_lipsync(analyse(a), LipSyncParams{});
        const bool pp = std::any_of(lips.consonants.begin(), lips.consonants.end(), [](const MouthEvent& e) {
            return e.shape == "PP" && e.release_s > 0.56 && e.peak_s < 0.63;
        });
        CHECK(pp == c.lips_shut);
        LipSyncParams never;
        never.inside_burst_db = 40.0;  // the burst inside the run not weighed: both read as /p/
        const LipSync without = schedule_lipsync(analyse(a), never);
        CHECK(std::any_of(without.consonants.begin(), without.consonants.end(), [](const MouthEvent& e) {
            return e.shape == "PP" && e.release_s > 0.56 && e.peak_s < 0.63;
        }));
    }
}

TEST_CASE("the phonetic source keeps the acoustic closures and mixes in the recognised vowels' heights", "[schedule]") {
    // /ama/ with two open /a/ vowels, and recognised phones that call the murmur /n/ and the vowels /iy/:
    // the recogniser's place of articulation is not trusted (the lips still shut on the murmur the
    // spectrum reads as /m/), its vowel identity is (the jaw closes part of the way towards /iy/, and
    // the vowel's mouth shape is I).
    SpeechAnalysis s = analysed_ama();
    s.phones = {{"SIL", 0.0, 0.3}, {"IY", 0.3, 0.55}, {"N", 0.55, 0.64}, {"IY", 0.64, 0.89}, {"SIL", 0.89, s.duration_s}};
    LipSyncParams phonetic;
    phonetic.source = LipSyncSource::Phonetic;
    const LipSync acoustic = schedule_lipsync(s, LipSyncParams{});
    const LipSync mixed = schedule_lipsync(s, phonetic);
    CHECK(closed_frames(mixed.jaw_open, 0.55, 0.64, 0.05f) >= 2);
    CHECK(std::any_of(mixed.consonants.begin(), mixed.consonants.end(),
                      [](const MouthEvent& e) { return e.shape == "PP" && e.release_s > 0.56 && e.peak_s < 0.64; }));
    const float heard = acoustic.jaw_open.sample(0.42), recognised = mixed.jaw_open.sample(0.42);
    INFO("mid-vowel jaw: acoustic " << heard << ", phonetic " << recognised);
    CHECK(heard > 0.8f);
    // Three quarters of the way (recognised_vowel_weight 0.75) from the heard /a/ to an /iy/ (close_vowel_open).
    CHECK(phonetic.recognised_vowel_weight == 0.75);
    CHECK(recognised == Approx(0.25 * heard + 0.75 * phonetic.close_vowel_open).margin(0.05));
    CHECK(std::any_of(mixed.vowel_visemes.begin(), mixed.vowel_visemes.end(),
                      [](const MouthEvent& e) { return e.shape == "I" && e.peak_s > 0.3 && e.release_s < 0.55; }));
    // Weight 0: the acoustic jaw exactly; weight 1: the recognised height.
    phonetic.recognised_vowel_weight = 0.0;
    CHECK(schedule_lipsync(s, phonetic).jaw_open.values == acoustic.jaw_open.values);
    phonetic.recognised_vowel_weight = 1.0;
    CHECK(schedule_lipsync(s, phonetic).jaw_open.sample(0.42) == Approx(phonetic.close_vowel_open).margin(0.05));
    // No recognised phones (a decoder that found nothing): the acoustic source.
    s.phones.clear();
    CHECK(schedule_lipsync(s, phonetic).jaw_open.values == acoustic.jaw_open.values);
}

TEST_CASE("closure_snap_ms: an aligned /m/ placed early takes the heard closure's span, a far one does not", "[schedule]") {
    // /ama/ with the murmur at 0.55-0.64 s, and an alignment that put the /m/ 30 ms early (0.52-0.58 s).
    SpeechAnalysis s = analysed_ama();
    auto aligned = [&](double m_start, double m_end) {
        s.phones = {{"SIL", 0.0, 0.3}, {"AA", 0.3, m_start}, {"M", m_start, m_end}, {"AA", m_end, 0.89}, {"SIL", 0.89, s.duration_s}};
    };
    aligned(0.52, 0.58);
    LipSyncParams params;
    params.source = LipSyncSource::Transcript;
    CHECK(params.closure_snap_ms == 30.0);  // the default (docs/scheduler.md "Beyond the dev corpus")
    params.closure_snap_ms = 0.0;
    const LipSync alone = schedule_lipsync(s, params);
    params.closure_snap_ms = 30.0;
    const LipSync snapped = schedule_lipsync(s, params);
    INFO("jaw at 0.61 s: alignment alone " << alone.jaw_open.sample(0.61) << ", snapped " << snapped.jaw_open.sample(0.61));
    CHECK(closed_frames(alone.jaw_open, 0.6, 0.64, 0.05f) == 0);  // the alignment alone reopens before the murmur ends
    CHECK(closed_frames(snapped.jaw_open, 0.55, 0.64, 0.05f) >= 6);
    CHECK(closed_frames(snapped.jaw_open, 0.52, 0.56, 0.05f) >= 2);  // the aligned closure is kept too
    const auto pp = std::count_if(snapped.consonants.begin(), snapped.consonants.end(), [](const MouthEvent& e) { return e.shape == "PP"; });
    CHECK(pp == 1);  // one lip closure, not two overlapping
    // An /m/ aligned far from the heard closure (an /n/ read as /m/ elsewhere) takes nothing from it.
    aligned(0.75, 0.8);
    const LipSync far = schedule_lipsync(s, params);
    params.closure_snap_ms = 0.0;
    CHECK(far.jaw_open.values == schedule_lipsync(s, params).jaw_open.values);
}

TEST_CASE("closure_snap_ms: each aligned /m/ claims the nearest heard closure only, one to one", "[schedule]") {
    // /amama/: murmurs at 0.55-0.64 s and 0.89-0.98 s, and an alignment that has one /m/ between them
    // (0.70-0.76 s, 60 ms after the first, 130 ms before the second) and an /a/ over the second: the
    // wide snap finds the first; the second, a murmur the transcript does not call bilabial, stays open.
    const std::vector<float> murmur = resonated(pulses(0.09), {{250.0, 100.0}, {250.0, 100.0}});
    Audio a;
    a.sample_rate_hz = kSynthRate;
    append(a, std::vector<float>(static_cast<std::size_t>(0.3 * kSynthRate), 0.0f), 0.0);
    append(a, vowel(750.0, 1250.0, 0.25), 0.0);
    append(a, murmur, -6.0);
    append(a, vowel(750.0, 1250.0, 0.25), 0.0);
    append(a, murmur, -6.0);
    append(a, vowel(750.0, 1250.0, 0.25), 0.0);
    append(a, std::vector<float>(static_cast<std::size_t>(0.3 * kSynthRate), 0.0f), 0.0);
    SpeechAnalysis s = analyse(a);
    const LipSync heard = schedule_lipsync(s, LipSyncParams{});
    REQUIRE(closed_frames(heard.jaw_open, 0.55, 0.64, 0.05f) >= 3);  // the acoustic source shuts both
    REQUIRE(closed_frames(heard.jaw_open, 0.89, 0.98, 0.05f) >= 3);
    s.phones = {{"SIL", 0.0, 0.3}, {"AA", 0.3, 0.70}, {"M", 0.70, 0.76}, {"AA", 0.76, 1.23}, {"SIL", 1.23, s.duration_s}};
    LipSyncParams params;
    params.source = LipSyncSource::Transcript;
    params.closure_snap_ms = 150.0;
    const LipSync snapped = schedule_lipsync(s, params);
    INFO("jaw at 0.60 / 0.93 s: " << snapped.jaw_open.sample(0.60) << " / " << snapped.jaw_open.sample(0.93));
    CHECK(closed_frames(snapped.jaw_open, 0.55, 0.64, 0.05f) >= 3);
    CHECK(snapped.jaw_open.sample(0.93) > 0.3f);
    CHECK(std::count_if(snapped.consonants.begin(), snapped.consonants.end(), [](const MouthEvent& e) { return e.shape == "PP"; }) == 2);
}

TEST_CASE("heard_in_silence: speech the alignment gave to silence takes the heard jaw, a closure stays shut", "[schedule]") {
    // /ama/ (the murmur at 0.55-0.64 s) aligned as a coded copy's alignment goes: the second /a/ squeezed to
    // 30 ms and the rest of it given to the final silence.
    SpeechAnalysis s = analysed_ama();
    s.phones = {{"SIL", 0.0, 0.3}, {"AA", 0.3, 0.55}, {"M", 0.55, 0.64}, {"AA", 0.64, 0.67}, {"SIL", 0.67, s.duration_s}};
    LipSyncParams params;
    params.source = LipSyncSource::Transcript;
    params.heard_in_silence = 0.0;
    const LipSync alone = schedule_lipsync(s, params);
    params.heard_in_silence = 1.0;
    const LipSync filled = schedule_lipsync(s, params);
    const LipSync heard = schedule_lipsync(s, LipSyncParams{});
    INFO("jaw at 0.78 s: alignment alone " << alone.jaw_open.sample(0.78) << ", filled " << filled.jaw_open.sample(0.78)
                                          << ", heard " << heard.jaw_open.sample(0.78));
    CHECK(alone.jaw_open.sample(0.78) < 0.05f);   // the alignment alone shuts the mouth over the vowel
    CHECK(heard.jaw_open.sample(0.78) > 0.5f);
    CHECK(filled.jaw_open.sample(0.78) == Approx(heard.jaw_open.sample(0.78)).margin(0.01));
    CHECK(closed_frames(filled.jaw_open, 0.56, 0.63, 0.05f) >= 5);  // the aligned /m/ stays shut
    CHECK(filled.jaw_open.sample(0.1) < 0.05f);                     // silence before the speech stays shut
    CHECK(filled.jaw_open.sample(0.42) == Approx(alone.jaw_open.sample(0.42)).margin(1e-6));  // the aligned vowel is the phones'
}

TEST_CASE("the jaw opens on sound and is exactly closed in silence", "[schedule]") {
    const Audio a = bursts(0.3, 0.5, 4);
    // The paper's amplitude jaw opens fully on a loud tone; the acoustic source hears a 200 Hz tone as a
    // close vowel (its only resonance is at 200 Hz) and opens it close_vowel_open of the way.
    LipSyncParams amplitude;
    amplitude.source = LipSyncSource::Amplitude;
    const SpeechAnalysis s = analyse(a);
    const Contour paper = schedule_jaw(s, amplitude);
    const Contour jaw = schedule_jaw(s, LipSyncParams{});
    REQUIRE_FALSE(jaw.values.empty());
    for (int b = 0; b < 4; ++b) {
        const double start = 0.5 + b * 0.8;
        INFO("burst " << b);
        CHECK(paper.sample(start + 0.15) > 0.8f);  // mid-burst: wide open
        CHECK(jaw.sample(start + 0.15) > 0.8f * LipSyncParams{}.close_vowel_open);
        CHECK(paper.sample(start - 0.2) == 0.0f);
        CHECK(jaw.sample(start - 0.2) == 0.0f);   // in the gap before it: closed, not nearly closed
        CHECK(jaw.sample(start + 0.55) == 0.0f);  // and after it
    }
    for (float v : jaw.values) CHECK((v >= 0.0f && v <= 1.0f));
}

TEST_CASE("the jaw curve is smooth and silence or an empty file keeps it shut", "[schedule]") {
    const Audio a = bursts(0.3, 0.5, 3);
    LipSyncParams p;
    const Contour jaw = schedule_jaw(analyse(a), p);
    // With 25 ms smoothing, no 10 ms step moves the jaw by more than a third of its range.
    float worst = 0.0f;
    for (std::size_t i = 1; i < jaw.values.size(); ++i) worst = std::max(worst, std::abs(jaw.values[i] - jaw.values[i - 1]));
    CHECK(worst < 0.34f);

    Audio silence;
    silence.sample_rate_hz = 16000;
    silence.samples.assign(16000, 0.0f);
    for (float v : schedule_jaw(analyse(silence), p).values) CHECK(v == 0.0f);
    Audio empty;
    empty.sample_rate_hz = 16000;
    CHECK(schedule_jaw(analyse(empty), p).values.size() <= 1);
}

TEST_CASE("a quiet recording opens the mouth as wide as a loud one", "[schedule]") {
    Audio loud = bursts(0.3, 0.5, 3);
    Audio quiet = loud;
    for (float& s : quiet.samples) s *= 0.03f;  // -30 dB: still above the absolute silence floor
    const Contour a = schedule_jaw(analyse(loud), LipSyncParams{});
    const Contour b = schedule_jaw(analyse(quiet), LipSyncParams{});
    REQUIRE(a.values.size() == b.values.size());
    for (std::size_t i = 0; i < a.values.size(); ++i) CHECK(a.values[i] == Approx(b.values[i]).margin(0.02));
}

TEST_CASE("blinks follow the configured rate for every interval model", "[schedule]") {
    const double minutes = 10.0;
    for (BlinkInterval mode : {BlinkInterval::IType, BlinkInterval::Normal, BlinkInterval::JType}) {
        BlinkParams p;
        p.interval = mode;
        const auto blinks = schedule_blinks(minutes * 60.0, p, 42);
        const double rate = static_cast<double>(blinks.size()) / minutes;
        INFO("mode " << static_cast<int>(mode) << " rate " << rate);
        CHECK(rate == Approx(21.5).epsilon(0.05));
        for (std::size_t i = 0; i < blinks.size(); ++i) {
            CHECK(blinks[i].close_s + blinks[i].open_s == Approx(0.5));
            CHECK(blinks[i].close_s < blinks[i].open_s);  // fast close, slow open
            if (i > 0) CHECK(blinks[i].start_s >= blinks[i - 1].start_s + 0.5);
        }
        CHECK(blinks.back().start_s + 0.5 <= minutes * 60.0);
    }
}

TEST_CASE("itype intervals stay between one blink and twice the mean and jtype is skewed", "[schedule]") {
    BlinkParams p;
    const auto itype = schedule_blinks(3600.0, p, 3);
    double shortest = 1e9, longest = 0.0;
    for (std::size_t i = 1; i < itype.size(); ++i) {
        const double gap = itype[i].start_s - itype[i - 1].start_s;
        shortest = std::min(shortest, gap);
        longest = std::max(longest, gap);
    }
    CHECK(shortest >= 0.5);
    CHECK(longest <= 2.0 * 60.0 / 21.5 - 0.5 + 1e-9);

    p.interval = BlinkInterval::JType;
    const auto jtype = schedule_blinks(3600.0, p, 3);
    std::vector<double> gaps;
    for (std::size_t i = 1; i < jtype.size(); ++i) gaps.push_back(jtype[i].start_s - jtype[i - 1].start_s);
    std::sort(gaps.begin(), gaps.end());
    const double median = gaps[gaps.size() / 2];
    CHECK(median < 0.8 * 60.0 / 21.5);  // mostly short intervals...
    CHECK(gaps.back() > 3.0 * median);  // ...with occasional long ones
}

TEST_CASE("blinks are reproducible per seed and differ between seeds", "[schedule]") {
    const BlinkParams p;
    const auto a = schedule_blinks(120.0, p, 5);
    const auto b = schedule_blinks(120.0, p, 5);
    const auto c = schedule_blinks(120.0, p, 6);
    REQUIRE(a.size() == b.size());
    for (std::size_t i = 0; i < a.size(); ++i) CHECK(a[i].start_s == b[i].start_s);
    CHECK((a.size() != c.size() || a[0].start_s != c[0].start_s));
    CHECK(schedule_blinks(0.3, p, 5).empty());  // shorter than one blink
}

TEST_CASE("the schedule's invariant check catches overlaps and out-of-range values", "[schedule]") {
    Schedule s;
    s.duration_s = 2.0;
    s.blinks = {{0.0, 0.15, 0.35}, {0.3, 0.15, 0.35}, {1.8, 0.15, 0.35}};
    s.jaw_open.values = {0.0f, 1.5f};
    const auto problems = validate(s);
    CHECK(problems.size() == 3);
    s.blinks = {{0.0, 0.15, 0.35}, {1.0, 0.15, 0.35}};
    s.jaw_open.values = {0.0f, 1.0f};
    CHECK(validate(s).empty());
}

// ---- Gestures and face (sections 4, 5.1, 5.3) on long synthetic analyses ----

namespace {

// Ten minutes of "speech": a vowel every 0.3 s in phrases of 8, a 0.6 s pause between phrases, a
// prominence pattern of 0..3, tone units = phrases, locution groups = 4 phrases.
SpeechAnalysis synthetic_speech(double minutes, std::uint64_t seed = 9) {
    Random rng(seed, "test");
    SpeechAnalysis a;
    a.duration_s = minutes * 60.0;
    double t = 0.5;
    int phrase = 0;
    while (t + 3.0 < a.duration_s) {
        for (int i = 0; i < 8; ++i) {
            Vowel v;
            v.onset_s = t;
            v.peak_s = t + 0.05;
            v.offset_s = t + 0.12;
            const double r = rng.uniform();
            v.prominence = r < 0.4 ? 0 : r < 0.7 ? 1 : r < 0.9 ? 2 : 3;
            v.tone_unit = phrase;
            v.locution_group = phrase / 4;
            v.activation = rng.uniform(-1.0, 1.0);
            v.f0_max_hz = 120.0 + 40.0 * rng.uniform();
            v.f0_slope_st_per_s = rng.uniform(-30.0, 30.0);
            a.vowels.push_back(v);
            t += 0.3;
        }
        t += 0.6;
        ++phrase;
    }
    a.rms_db.step_s = 0.01;
    return a;
}

const Rig& bundled() {
    static const RigDocument doc = read_rig(test::bundled_rig(), RigLimits{});
    return doc.rig();
}

}  // namespace

TEST_CASE("head strokes land on the peaks of vowels at or above the level", "[schedule]") {
    const SpeechAnalysis a = synthetic_speech(10);
    const Profile p = load_profile(test::bundled_profile());
    const auto clips = schedule_gestures(a, bundled(), p.gestures, 7);
    std::size_t head = 0;
    for (const ClipEvent& c : clips) {
        if (c.set != CharacterSet::head) continue;
        ++head;
        REQUIRE(c.vowel >= 0);
        const Vowel& v = a.vowels[static_cast<std::size_t>(c.vowel)];
        CHECK(v.prominence >= 3);
        CHECK(std::abs(c.stroke_s - v.peak_s) <= 1.0 / 30.0);
        // The stroke is where the clip's own apex plays.
        const RigClip& clip = bundled().clips[static_cast<std::size_t>(bundled().find_clip(c.clip))];
        CHECK(c.start_s + *clip.stroke_s / c.speed == Approx(c.stroke_s).margin(1e-9));
    }
    std::size_t level3 = 0;
    for (const Vowel& v : a.vowels) level3 += v.prominence == 3;
    INFO("head clips " << head << " of " << level3 << " level-3 vowels");
    CHECK(head > level3 / 4);  // most are placed; some fall inside the previous clip
}

TEST_CASE("no two clips overlap in one set and excluded pairs never clash", "[schedule]") {
    const SpeechAnalysis a = synthetic_speech(10);
    Profile p = load_profile(test::bundled_profile());
    p.gestures.arms.frequency = 1.0;
    const auto clips = schedule_gestures(a, bundled(), p.gestures, 11);
    Schedule s;
    s.duration_s = a.duration_s;
    s.clips = clips;
    CHECK(validate(s).empty());
    std::size_t scratches = 0;
    for (const ClipEvent& arm : clips) {
        if (arm.set != CharacterSet::arms) continue;
        scratches += arm.clip == "arms_head_scratch";
        for (const ClipEvent& head : clips) {
            if (head.set != CharacterSet::head || head.end_s <= arm.start_s || head.start_s >= arm.end_s) continue;
            for (const auto& [h, ar] : p.gestures.exclusions) CHECK_FALSE((h == head.clip && ar == arm.clip));
        }
    }
    CHECK(scratches > 0);  // the exclusion is exercised, not vacuous
}

TEST_CASE("body and leg shift counts follow frequency times vowel count", "[schedule]") {
    const SpeechAnalysis a = synthetic_speech(10);
    Profile p = load_profile(test::bundled_profile());
    p.gestures.emotion = false;  // the slider alone
    for (double f : {0.02, 0.05, 0.1}) {
        p.gestures.body.frequency = f;
        p.gestures.legs.frequency = f / 2;
        const auto clips = schedule_gestures(a, bundled(), p.gestures, 3);
        const auto count = [&](CharacterSet set) {
            return static_cast<double>(std::count_if(clips.begin(), clips.end(), [&](const ClipEvent& c) { return c.set == set; }));
        };
        const double n = static_cast<double>(a.vowels.size());
        const double body = count(CharacterSet::body), legs = count(CharacterSet::legs);
        INFO("frequency " << f << ": body " << body << " legs " << legs << " of " << n << " vowels");
        CHECK(body == Approx(f * n).epsilon(0.10));
        CHECK(legs == Approx(f / 2 * n).epsilon(0.10));
    }
}

TEST_CASE("arm beats alternate sides", "[schedule]") {
    const SpeechAnalysis a = synthetic_speech(10);
    Profile p = load_profile(test::bundled_profile());
    p.gestures.arms.clips = {"arms_beat_left", "arms_beat_right"};
    const auto clips = schedule_gestures(a, bundled(), p.gestures, 5);
    int alternations = 0, repeats = 0;
    std::string previous;
    for (const ClipEvent& c : clips) {
        if (c.set != CharacterSet::arms) continue;
        if (!previous.empty()) (c.clip == previous ? repeats : alternations)++;
        previous = c.clip;
    }
    INFO(alternations << " alternations, " << repeats << " repeats");
    CHECK(alternations > 3 * repeats);
}

TEST_CASE("activation scales gesture amplitude when emotion is on", "[schedule]") {
    const SpeechAnalysis a = synthetic_speech(10);
    Profile p = load_profile(test::bundled_profile());
    const auto clips = schedule_gestures(a, bundled(), p.gestures, 5);
    for (const ClipEvent& c : clips) {
        const double act = a.vowels[static_cast<std::size_t>(c.vowel)].activation;
        CHECK(c.weight == Approx(0.8 + 0.4 * (act + 1) / 2));
    }
    p.gestures.emotion = false;
    for (const ClipEvent& c : schedule_gestures(a, bundled(), p.gestures, 5)) CHECK(c.weight == 1.0);
}

TEST_CASE("gaze spends the configured share of time on the root point", "[schedule]") {
    const SpeechAnalysis a = synthetic_speech(10);
    for (double amount : {0.3, 0.5, 0.8}) {
        GazeParams p;
        p.root_amount = amount;
        p.eyes = {"Eye_L", "Eye_R"};
        const auto shifts = schedule_gaze(a, bundled(), p, 21);
        double on_root = 0.0;
        for (std::size_t i = 0; i < shifts.size(); ++i) {
            const double end = i + 1 < shifts.size() ? shifts[i + 1].start_s : a.duration_s;
            if (shifts[i].point == -1) on_root += end - shifts[i].start_s;
            CHECK(std::abs(shifts[i].yaw_deg) <= p.max_yaw_deg);
            CHECK(std::abs(shifts[i].pitch_deg) <= p.max_pitch_deg);
        }
        INFO("amount " << amount);
        CHECK(on_root / a.duration_s == Approx(amount).margin(0.05));
    }
}

TEST_CASE("gaze points are looked at and large shifts bring the head", "[schedule]") {
    const SpeechAnalysis a = synthetic_speech(2);
    GazeParams p;
    p.eyes = {"Eye_L", "Eye_R"};
    p.head_node = "Head";
    GazePoint left_point;
    left_point.position = glm::vec3(2.0f, 1.6f, 2.0f);  // the character's left (+X), at eye height, 45 deg
    p.points = {left_point};
    p.max_yaw_deg = 60.0;
    const auto shifts = schedule_gaze(a, bundled(), p, 2);
    bool saw_point = false;
    for (const GazeShift& s : shifts) {
        if (s.point != 0) continue;
        saw_point = true;
        CHECK(s.yaw_deg == Approx(45.0).margin(3.0));
        CHECK(std::abs(s.pitch_deg) < 3.0);
        CHECK(s.head_follow == p.head_follow);
    }
    CHECK(saw_point);
}

TEST_CASE("adding a gaze point does not change the blinks or the gestures", "[schedule]") {
    const SpeechAnalysis a = synthetic_speech(3);
    Profile p = load_profile(test::bundled_profile());
    const Schedule s1 = schedule_behaviour(a, bundled(), scheduler_params(p), 4);
    GazePoint extra;
    extra.node = "Hand_L";
    p.gaze.points.push_back(extra);
    const Schedule s2 = schedule_behaviour(a, bundled(), scheduler_params(p), 4);
    REQUIRE(s1.blinks.size() == s2.blinks.size());
    for (std::size_t i = 0; i < s1.blinks.size(); ++i) CHECK(s1.blinks[i].start_s == s2.blinks[i].start_s);
    REQUIRE(s1.clips.size() == s2.clips.size());
    for (std::size_t i = 0; i < s1.clips.size(); ++i) CHECK(s1.clips[i].clip == s2.clips[i].clip);
}

TEST_CASE("brows rise on level 2 and 3 vowels by the same amount and frown on falling pitch", "[schedule]") {
    const SpeechAnalysis a = synthetic_speech(5);
    BrowParams p;
    const auto raises = schedule_brows(a, p);
    REQUIRE_FALSE(raises.empty());
    for (const BrowEvent& b : raises) {
        CHECK(b.amount == p.amount);
        CHECK_FALSE(b.frown);
        CHECK(b.peak_s - b.start_s == Approx(p.rise_s).margin(1e-9));
    }
    for (std::size_t i = 1; i < raises.size(); ++i) CHECK(raises[i].start_s >= raises[i - 1].end_s);
    p.frowns = true;
    p.pitch_driven = true;
    const auto mixed = schedule_brows(a, p);
    const auto frowns = std::count_if(mixed.begin(), mixed.end(), [](const BrowEvent& b) { return b.frown; });
    CHECK(frowns > 0);
    CHECK(frowns < static_cast<std::ptrdiff_t>(mixed.size()));
}

TEST_CASE("brows rise at a human rate: capped, refractory, the top-ranked accents and phrase starts", "[schedule]") {
    // A minute of synthetic speech whose vowels carry distinct accent scores, so the rank is total.
    SpeechAnalysis a = synthetic_speech(1.0, 21);
    Random rng(5, "scores");
    for (Vowel& v : a.vowels) {
        v.prominence_score = rng.uniform(0.0, 4.0);
        v.broadband_db = rng.uniform(-40.0, -20.0);
    }
    const BrowParams p;  // defaults: 12 per minute, 2 s apart
    CHECK(p.max_per_minute == 12.0);
    CHECK(p.refractory_s == 2.0);
    const auto raises = schedule_brows(a, p);

    // Every candidate with its rank key, as the scheduler documents it: level, +1 for the first
    // candidate of a tone unit, then the accent score, then loudness.
    struct Candidate {
        double peak_s;
        int rank;
        double score, loudness;
        bool operator>(const Candidate& o) const {
            if (rank != o.rank) return rank > o.rank;
            if (score != o.score) return score > o.score;
            return loudness > o.loudness;
        }
    };
    std::vector<Candidate> candidates;
    int tone_unit = -1;
    for (const Vowel& v : a.vowels) {
        if (v.prominence < p.min_level) continue;
        candidates.push_back({v.peak_s, v.prominence + (v.tone_unit != tone_unit ? 1 : 0), v.prominence_score, v.broadband_db});
        tone_unit = v.tone_unit;
    }
    REQUIRE(candidates.size() > 30);  // the paper's rule would raise the brows on each of these
    const double speech_s = a.vowels.back().offset_s - a.vowels.front().onset_s;
    REQUIRE(speech_s > 55.0);

    REQUIRE(raises.size() >= 8);
    CHECK(raises.size() <= static_cast<std::size_t>(std::floor(12.0 * speech_s / 60.0)));
    double min_gap = 1e9;
    for (std::size_t i = 1; i < raises.size(); ++i) {
        min_gap = std::min(min_gap, raises[i].peak_s - raises[i - 1].peak_s);
        CHECK(raises[i].start_s >= raises[i - 1].end_s);
    }
    CHECK(min_gap >= p.refractory_s);

    auto candidate_at = [&](double peak) {
        const auto it = std::find_if(candidates.begin(), candidates.end(), [&](const Candidate& c) { return c.peak_s == peak; });
        REQUIRE(it != candidates.end());
        return *it;
    };
    std::vector<Candidate> chosen;
    for (const BrowEvent& b : raises) chosen.push_back(candidate_at(b.peak_s));
    // The best candidate of all is raised.
    const Candidate best = *std::max_element(candidates.begin(), candidates.end(),
                                             [](const Candidate& x, const Candidate& y) { return y > x; });
    CHECK(std::any_of(chosen.begin(), chosen.end(), [&](const Candidate& c) { return c.peak_s == best.peak_s; }));
    // A candidate left out that outranks a chosen raise was blocked by a raise ranked above it,
    // within the refractory time.
    const Candidate weakest = *std::min_element(chosen.begin(), chosen.end(),
                                                [](const Candidate& x, const Candidate& y) { return y > x; });
    std::size_t outranking = 0;
    for (const Candidate& c : candidates) {
        if (std::any_of(chosen.begin(), chosen.end(), [&](const Candidate& x) { return x.peak_s == c.peak_s; })) continue;
        if (!(c > weakest)) continue;
        ++outranking;
        INFO("left out at " << c.peak_s);
        CHECK(std::any_of(chosen.begin(), chosen.end(), [&](const Candidate& x) {
            return x > c && std::abs(x.peak_s - c.peak_s) < p.refractory_s + p.rise_s + p.hold_s + p.fall_s;
        }));
    }
    CHECK(outranking > 0);  // the refractory time did decide something
    // Phrase starts rank a level up: most raises sit on level 3 or on a phrase's first accent.
    std::size_t strong = 0;
    for (const Candidate& c : chosen) strong += c.rank >= 3;
    CHECK(strong == chosen.size());

    // Without the cap and the refractory time, the paper's rate comes back.
    BrowParams paper = p;
    paper.max_per_minute = 0.0;
    paper.refractory_s = 0.0;
    CHECK(schedule_brows(a, paper).size() > 2 * raises.size());
    // A tighter cap is obeyed in any 60 s of a longer file too.
    const SpeechAnalysis ten = synthetic_speech(10.0, 22);
    BrowParams six = p;
    six.max_per_minute = 6.0;
    const auto sparse = schedule_brows(ten, six);
    for (std::size_t i = 0; i + 6 < sparse.size(); ++i) CHECK(sparse[i + 6].peak_s - sparse[i].peak_s >= 60.0);
    CHECK(sparse.size() >= 40);
}

TEST_CASE("mouth shapes sit on every vowel scaled by prominence", "[schedule]") {
    const SpeechAnalysis a = synthetic_speech(1);
    const auto shapes = schedule_mouth(a, MouthParams{}, false);
    REQUIRE(shapes.size() == a.vowels.size());
    for (std::size_t i = 0; i < shapes.size(); ++i) {
        CHECK(shapes[i].shape == "U");
        CHECK(shapes[i].weight == Approx(0.5 * (1.0 + 2.0 * a.vowels[i].prominence / 3.0) / 3.0));
    }
}

TEST_CASE("a schedule survives its JSON form exactly", "[schedule]") {
    const SpeechAnalysis a = synthetic_speech(1);
    const Profile p = load_profile(test::bundled_profile());
    Schedule s = schedule_behaviour(a, bundled(), scheduler_params(p), 8);
    s.jaw_open.values = {0.0f, 0.25f, 0.123456789f};
    const std::string text = schedule_to_json(s);
    const Schedule back = schedule_from_json(text, "s.json");
    CHECK(schedule_to_json(back) == text);
    CHECK(back.clips.size() == s.clips.size());
    CHECK(back.jaw_open.values[2] == s.jaw_open.values[2]);
    CHECK_THROWS_WITH(schedule_from_json(R"({"format": "promanim-schedule", "version": 1, "duration_s": 1,
        "jaw_open": {"start_s": 0, "step_s": 0.01, "values": []}, "clips": [{"set": "hands"}],
        "blinks": [], "brows": [], "mouth": [], "gaze": []})", "s.json"),
                      Catch::Contains("s.json: clips[0].set"));
}

TEST_CASE("the jaw is closed inside pauses and follows the amplitude envelope", "[schedule]") {
    // Bursts of varying loudness and length separated by pauses of 0.25-0.6 s.
    Random rng(1, "jaw-test");
    Audio a;
    a.sample_rate_hz = 16000;
    std::vector<std::pair<double, double>> pauses;
    double t = 0.0;
    for (int b = 0; b < 60; ++b) {
        const double pause = rng.uniform(0.25, 0.6), on = rng.uniform(0.2, 0.8), gain = rng.uniform(0.1, 0.6);
        pauses.emplace_back(t, t + pause);
        t += pause;
        const auto first = static_cast<std::size_t>(t * 16000), n = static_cast<std::size_t>(on * 16000);
        a.samples.resize(first + n, 0.0f);
        for (std::size_t i = 0; i < n; ++i)
            a.samples[first + i] = static_cast<float>(gain * std::sin(2 * std::numbers::pi * 180.0 * double(i) / 16000) *
                                                      (0.6 + 0.4 * std::sin(2 * std::numbers::pi * 5.0 * double(i) / 16000)));
        t += on;
    }
    const SpeechAnalysis analysis = analyse(a);
    const Contour jaw = schedule_jaw(analysis, LipSyncParams{});

    // Closed (below 5 % of the range) inside pauses, with the acoustic source (the default), away from the 50 ms the smoothed jaw takes to
    // close and open at their edges.
    std::size_t inside = 0, closed = 0;
    for (const auto& [start, end] : pauses)
        for (double x = start + 0.05; x < end - 0.05; x += 0.01) {
            ++inside;
            closed += jaw.sample(x) < 0.05f;
        }
    INFO(closed << " of " << inside << " pause frames closed");
    CHECK(static_cast<double>(closed) >= 0.95 * static_cast<double>(inside));

    // The paper's amplitude jaw follows the linear RMS envelope over the whole file (the acoustic one
    // also follows vowel height, which a tone does not have).
    LipSyncParams amplitude;
    amplitude.source = LipSyncSource::Amplitude;
    const Contour paper = schedule_jaw(analysis, amplitude);
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    const auto n = static_cast<double>(paper.values.size());
    for (std::size_t i = 0; i < paper.values.size(); ++i) {
        const double x = std::pow(10.0, analysis.rms_db.values[i] / 20.0), y = paper.values[i];
        sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y;
    }
    const double r = (n * sxy - sx * sy) / std::sqrt((n * sxx - sx * sx) * (n * syy - sy * sy));
    INFO("correlation " << r);
    CHECK(r >= 0.8);
}

TEST_CASE("rigs without head clips get procedural nods tilts and turns in the character's frame", "[schedule]") {
    const Rig source = bundled();
    Profile p = load_profile(test::bundled_profile());
    p.gestures.procedural_head.node = "Head";
    CHECK(make_procedural_head(source, p.gestures, p.gaze.forward).clips.empty());  // the profile lists head clips
    p.gestures.head.clips.clear();
    p.gestures.head.nodes.clear();
    // A pure function: new clips and their names; the rig and the parameters stay as they were.
    const std::size_t clips_before = source.clips.size();
    const GestureLibrary head = make_procedural_head(source, p.gestures, p.gaze.forward);
    CHECK(source.clips.size() == clips_before);
    CHECK(p.gestures.head.clips.empty());
    REQUIRE(head.clips.size() == 5);
    CHECK(head.of(CharacterSet::head).size() == 5);
    for (CharacterSet other : {CharacterSet::body, CharacterSet::arms, CharacterSet::legs}) CHECK(head.of(other).empty());
    for (const RigClip& c : head.clips)
        for (const ClipChannel& ch : c.channels) CHECK(ch.node == source.find_node("Head"));
    Rig rig = source;
    rig.clips.insert(rig.clips.end(), head.clips.begin(), head.clips.end());
    p.gestures = with_library(p.gestures, head, source);
    CHECK(p.gestures.head.clips.size() == 5);
    const RigClip& nod = rig.clips[static_cast<std::size_t>(rig.find_clip("promanim:nod"))];
    REQUIRE(nod.stroke_s);
    // At the stroke the face points down by the nod angle.
    const ClipChannel& ch = nod.channels.at(0);
    const std::size_t apex = 4;  // key 4 of 11 is at 40 %
    CHECK(ch.times[apex] == Approx(*nod.stroke_s));
    const glm::quat q(ch.values[4 * apex + 3], ch.values[4 * apex], ch.values[4 * apex + 1], ch.values[4 * apex + 2]);
    const glm::vec3 face = q * glm::vec3(0, 0, 1);
    CHECK(glm::degrees(std::asin(-face.y)) == Approx(p.gestures.procedural_head.nod_deg).margin(0.1));
    const RigClip& turn = rig.clips[static_cast<std::size_t>(rig.find_clip("promanim:turn_left"))];
    const float* t = &turn.channels.at(0).values[4 * apex];
    CHECK((glm::quat(t[3], t[0], t[1], t[2]) * glm::vec3(0, 0, 1)).x > 0.1f);  // towards the character's left
    // They schedule like authored clips.
    const auto clips = schedule_gestures(synthetic_speech(2), rig, p.gestures, 3);
    CHECK(std::any_of(clips.begin(), clips.end(), [](const ClipEvent& c) { return c.clip.rfind("promanim:", 0) == 0; }));
}

TEST_CASE("the Rhubarb export of the example follows Rhubarb's schema and round-trips", "[schedule][rhubarb]") {
    // Rhubarb Lip Sync's documented JSON: {"metadata": {"soundFile", "duration"}, "mouthCues": [{"start",
    // "end", "value"}]}, values A-H and X, cues contiguous from 0 to the end; its TSV: "start<TAB>value" per
    // cue and a last line "end<TAB>X". Written by the CLI beside -o.
    test::TempDir tmp("rhubarb");
    const auto tags = tmp / "speech.json";
    const auto r = test::run_promanim({"analyze", test::example_speech().string(), "-o", tags.string(), "--format", "rhubarb"});
    REQUIRE(r.exit_code == 0);
    const auto doc = nlohmann::json::parse(test::read_text(tmp / "speech.rhubarb.json"));
    REQUIRE(doc.is_object());
    CHECK(doc.size() == 2);
    CHECK(doc["metadata"]["soundFile"] == "speech.wav");
    const double duration = doc["metadata"]["duration"].get<double>();
    CHECK(duration > 1.0);
    const auto& cues = doc["mouthCues"];
    REQUIRE(cues.is_array());
    REQUIRE(cues.size() > 10);
    std::vector<std::string> tsv_lines;
    {
        std::istringstream in(test::read_text(tmp / "speech.rhubarb.tsv"));
        for (std::string line; std::getline(in, line);) tsv_lines.push_back(line);
    }
    REQUIRE(tsv_lines.size() == cues.size() + 1);
    double previous_end = 0.0;
    std::set<std::string> values;
    for (std::size_t i = 0; i < cues.size(); ++i) {
        const auto& c = cues[i];
        INFO("cue " << i);
        REQUIRE(c.size() == 3);
        const std::string v = c["value"].get<std::string>();
        CHECK(std::string("ABCDEFGHX").find(v) != std::string::npos);
        CHECK(v.size() == 1);
        CHECK(c["start"].get<double>() == Approx(previous_end).margin(1e-9));
        CHECK(c["end"].get<double>() > c["start"].get<double>());
        if (i > 0) CHECK(v != cues[i - 1]["value"].get<std::string>());  // runs are merged
        previous_end = c["end"].get<double>();
        values.insert(v);
        // The TSV line says the same (two decimals, tab).
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.2f\t%s", c["start"].get<double>(), v.c_str());
        CHECK(tsv_lines[i] == buf);
    }
    CHECK(previous_end == Approx(duration).margin(0.011));
    char last[32];
    std::snprintf(last, sizeof last, "%.2f\tX", previous_end);
    CHECK(tsv_lines.back() == last);
    CHECK(values.count("X"));  // the pauses between sentences
    // Speech uses closed, open and in-between shapes, not one.
    CHECK(values.count("A"));
    CHECK(values.size() >= 4);
}

TEST_CASE("Rhubarb cues: a closure is A, silence X, an open vowel D", "[schedule][rhubarb]") {
    const SpeechAnalysis s = analysed_ama();
    const std::vector<MouthCue> cues = rhubarb_cues(s, schedule_lipsync(s, LipSyncParams{}));
    auto at = [&](double t) {
        for (const MouthCue& c : cues)
            if (t >= c.start_s && t < c.end_s) return c.value;
        return '?';
    };
    CHECK(at(0.1) == 'X');
    CHECK(at(0.6) == 'A');
    CHECK(at(0.43) == 'D');
    CHECK(at(s.duration_s - 0.1) == 'X');
    CHECK(cues.front().start_s == 0.0);
    CHECK(cues.back().end_s == Approx(s.duration_s).margin(0.011));
}

// Regression pins, not goals: the five figures of ../shared/corpus-dev/lipsync_score.py (the issue 13
// scorer: mouth openness of the baked bundled character against the truth phones) on the DEV corpus,
// measured when the acoustic lip sync's defaults were chosen, with a small margin. They catch a change
// that makes lip sync worse. The issue's targets (closure >= 0.80, open_in_closure <= 0.12, chatter <=
// 0.10, r >= 0.65, vowel_open >= 0.30) are met on the dev corpus and on its held-out folds
// (scripts/cross_validate_lipsync.py, docs/scheduler.md "Lip sync"); the pins sit a little under them
// where the measurement clears them.
TEST_CASE("lip sync on the dev corpus: regression pins of lipsync_score.py", "[schedule][corpus]") {
    PROMANIM_REQUIRE_SHARED();
    PROMANIM_REQUIRE_TOOL("python3");
    const auto corpus = *test::shared_dir() / "corpus-dev";
    const auto scorer = corpus / "lipsync_score.py";
    if (!std::filesystem::exists(scorer)) PROMANIM_SKIP(test::Absent::shared_data, "corpus-dev/lipsync_score.py", "the scorer is not in ../shared");
    const auto r = test::run_program({"python3", scorer.string(), "promanim", PROMANIM_EXE, test::bundled_rig().string(),
                                      test::bundled_profile().string(), corpus.string()});
    INFO(r.out << r.err);
    REQUIRE(r.exit_code == 0);
    const auto line = r.out.substr(r.out.rfind('{'));
    const auto s = nlohmann::json::parse(line);
    WARN("lipsync_score.py (dev corpus): " << line);
    const double regression_pin_closure = 0.83, regression_pin_open_in_closure = 0.12, regression_pin_chatter = 0.10,
                 regression_pin_r = 0.68, regression_pin_vowel_open = 0.29;
    // Measured with the defaults chosen by scripts/cross_validate_lipsync.py (grid `locus`; before it
    // 0.852, 0.113, 0.084, 0.701, 0.301 with grid `acoustic`; before that:
    // 0.852, 0.124, 0.123, 0.682, 0.268 (grid `speaker`), 0.815, 0.124, 0.120, 0.662, 0.235 and 0.815,
    // 0.123, 0.125, 0.656, 0.208; the paper's amplitude jaw: 0.148, 0.595, 0.003, 0.516, 0.016).
    CHECK(s["closure"].get<double>() >= regression_pin_closure);                  // measured 0.864 (70 of 81)
    CHECK(s["open_in_closure"].get<double>() <= regression_pin_open_in_closure);  // measured 0.109
    CHECK(s["chatter"].get<double>() <= regression_pin_chatter);                  // measured 0.090
    CHECK(s["r"].get<double>() >= regression_pin_r);                              // measured 0.689
    CHECK(s["vowel_open"].get<double>() >= regression_pin_vowel_open);            // measured 0.307
}

TEST_CASE("noise and a hum without speech keep the mouth shut", "[schedule]") {
    // Two seconds of white noise, then of a 50 + 100 Hz mains hum: no voiced vowel anywhere, so the
    // acoustic lip sync keeps at least 95 % of frames below 5 % open; the paper's amplitude jaw, gated
    // against the file's own level, opens on them.
    for (int kind = 0; kind < 2; ++kind) {
        INFO((kind ? "hum" : "noise"));
        Audio a;
        a.sample_rate_hz = kSynthRate;
        std::vector<float> x = noise(2.0, 9);
        if (kind)
            for (std::size_t i = 0; i < x.size(); ++i)
                x[i] = static_cast<float>(std::sin(2 * std::numbers::pi * 50.0 * double(i) / kSynthRate) +
                                          0.5 * std::sin(2 * std::numbers::pi * 100.0 * double(i) / kSynthRate));
        append(a, x, -10.0);
        const SpeechAnalysis s = analyse(a);
        const Contour jaw = schedule_jaw(s, LipSyncParams{});
        const auto shut = std::count_if(jaw.values.begin(), jaw.values.end(), [](float v) { return v < 0.05f; });
        CHECK(static_cast<double>(shut) >= 0.95 * static_cast<double>(jaw.values.size()));
        LipSyncParams paper;
        paper.source = LipSyncSource::Amplitude;
        const Contour open = schedule_jaw(s, paper);
        CHECK(*std::max_element(open.values.begin(), open.values.end()) > 0.5f);
    }
}

TEST_CASE("breaths: inhales in the pauses ending as speech resumes, resting breaths only in silence", "[schedule]") {
    // Tone units with pauses of 0.8 (before the first), 0.5, 0.15 (too short), 1.0 and 0.4 s (too soon
    // after the last inhale at 12 breaths a minute: half a period is 2.5 s), then 16 s of silence.
    SpeechAnalysis a;
    a.duration_s = 30.0;
    const std::pair<double, double> units[] = {{0.8, 3.0}, {3.5, 6.0}, {6.15, 9.0}, {10.0, 11.0}, {11.4, 14.0}};
    for (const auto& [from, to] : units) {
        ToneUnit u;
        u.start_s = from;
        u.end_s = to;
        a.tone_units.push_back(u);
    }
    BaseParams p;
    REQUIRE(p.breath_at_pauses);
    const std::vector<BreathEvent> b = schedule_breaths(a, p);
    Schedule s;
    s.duration_s = a.duration_s;
    s.breaths = b;
    CHECK(validate(s).empty());
    std::vector<double> peaks_at_speech;
    for (const BreathEvent& e : b) {
        INFO("breath " << e.start_s << " " << e.peak_s << " " << e.end_s);
        // No inhale happens while speaking.
        for (const auto& [from, to] : units) CHECK((e.peak_s <= from + 1e-9 || e.start_s >= to - 1e-9));
        for (const auto& [from, to] : units)
            if (std::abs(e.peak_s - from) < 1e-9) peaks_at_speech.push_back(from);
    }
    CHECK(peaks_at_speech == std::vector<double>{0.8, 3.5, 10.0});
    for (const BreathEvent& e : b)
        if (e.peak_s == 3.5) CHECK(e.start_s == Approx(3.5 - p.breath_inhale_s).margin(0.11));  // the pause is 0.5 s
    // After the last phrase (14 s) the lungs empty at the resting pace and resting breaths follow, at
    // about the resting rate.
    const auto resting = std::count_if(b.begin(), b.end(), [](const BreathEvent& e) { return e.start_s >= 14.0; });
    CHECK(resting == 3);  // 16 s of silence / 5 s, whole cycles
    // The exhale after an inhale at a pause runs through the phrase to the next inhale.
    for (std::size_t i = 0; i + 1 < b.size(); ++i)
        if (b[i].peak_s == 3.5) CHECK(b[i].end_s == Approx(b[i + 1].start_s));

    // Without locking no events: the base layer keeps its steady sine.
    p.breath_at_pauses = false;
    CHECK(schedule_breaths(a, p).empty());
    p.breath_at_pauses = true;
    p.breaths_per_min = 0.0;
    CHECK(schedule_breaths(a, p).empty());

    // The schedule file carries them exactly; a file without "breaths" reads as none.
    s.breaths = b;
    const Schedule back = schedule_from_json(schedule_to_json(s), "s.json");
    REQUIRE(back.breaths.size() == b.size());
    for (std::size_t i = 0; i < b.size(); ++i) {
        CHECK(back.breaths[i].start_s == b[i].start_s);
        CHECK(back.breaths[i].peak_s == b[i].peak_s);
        CHECK(back.breaths[i].end_s == b[i].end_s);
    }
    auto old = nlohmann::json::parse(schedule_to_json(s));
    old.erase("breaths");
    CHECK(schedule_from_json(old.dump(), "old.json").breaths.empty());
    // A malformed breath is refused.
    s.breaths.push_back({29.0, 28.0, 29.5});
    CHECK_FALSE(validate(s).empty());
}

namespace {

SpeechAnalysis analyse_file(const std::filesystem::path& wav) {
    DecodeParams decode;
    return analyse_speech(decode_audio(wav, decode), AnalysisParams{});
}

// A truth phone that is silence: ARPAbet/Festival pau, sil, h#, eSpeak's _, _:, _!.
bool is_pause(const std::string& phone) {
    return phone == "pau" || phone == "sil" || phone == "SIL" || phone == "h#" || (!phone.empty() && phone[0] == '_');
}

}  // namespace

TEST_CASE("a noise-only file made by sox keeps the mouth shut", "[schedule]") {
    // Issue 13: openness < 0.05 in at least 95 % of the frames of a noise-only file. Brown noise is
    // loud in the low band, like a voice bar or a murmur, and white noise is loud in the high band,
    // like frication: neither has a voiced vowel, so the mouth stays shut.
    PROMANIM_REQUIRE_TOOL("sox");
    test::TempDir dir("lipsync-noise");
    for (const char* colour : {"brownnoise", "whitenoise", "pinknoise"}) {
        INFO(colour);
        const auto wav = dir / (std::string(colour) + ".wav");
        const auto r = test::run_program({"sox", "-R", "-n", "-r", "16000", "-b", "16", wav.string(), "synth", "5", colour, "vol", "0.3"});
        REQUIRE(r.exit_code == 0);
        const Contour jaw = schedule_jaw(analyse_file(wav), LipSyncParams{});
        REQUIRE(jaw.values.size() >= 490);
        const auto shut = std::count_if(jaw.values.begin(), jaw.values.end(), [](float v) { return v < 0.05f; });
        INFO(shut << " of " << jaw.values.size() << " frames shut");
        CHECK(static_cast<double>(shut) >= 0.95 * static_cast<double>(jaw.values.size()));
    }
}

TEST_CASE("pauses of the dev corpus keep the mouth shut and noise under speech opens it no more often", "[schedule][corpus]") {
    PROMANIM_REQUIRE_SHARED();
    const auto corpus = *test::shared_dir() / "corpus-dev";
    if (!std::filesystem::exists(corpus / "slt_s02__snr10.wav"))
        PROMANIM_SKIP(test::Absent::shared_data, "corpus-dev", "the dev corpus is not in ../shared");
    // Every truth pause longer than 300 ms of every utterance: frames at least 50 ms inside it (the
    // jaw takes that long to close after the voice stops and opens that long before it starts, as a
    // speaker's does; the 25 ms smoothing sigma) must be below 5 % open in at least 95 % of the frames.
    std::size_t inside = 0, shut = 0;
    for (const auto& entry : std::filesystem::directory_iterator(corpus)) {
        const auto path = entry.path();
        if (path.extension() != ".json" || path.string().find(".praat.") != std::string::npos) continue;
        const auto wav = std::filesystem::path(path).replace_extension(".wav");
        if (!std::filesystem::exists(wav)) continue;
        std::ifstream in(path);
        const auto truth = nlohmann::json::parse(in);
        if (!truth.contains("phones")) continue;
        std::vector<std::pair<double, double>> pauses;
        for (const auto& ph : truth["phones"]) {
            const double start = ph["start"].get<double>(), end = ph["end"].get<double>();
            if (is_pause(ph["phone"].get<std::string>()) && end - start > 0.3) pauses.emplace_back(start, end);
        }
        if (pauses.empty()) continue;
        const Contour jaw = schedule_jaw(analyse_file(wav), LipSyncParams{});
        for (const auto& [start, end] : pauses)
            for (double t = start + 0.05; t < end - 0.05; t += 0.01) {
                ++inside;
                shut += jaw.sample(t) < 0.05f;
            }
    }
    INFO(shut << " of " << inside << " pause frames shut");
    REQUIRE(inside >= 50);
    CHECK(static_cast<double>(shut) >= 0.95 * static_cast<double>(inside));

    // White noise at 20 and 10 dB SNR under slt_s02: the mouth opens (above 5 %) on no more frames
    // than on the clean recording.
    auto open_frames = [&](const char* name) {
        const Contour jaw = schedule_jaw(analyse_file(corpus / name), LipSyncParams{});
        return std::count_if(jaw.values.begin(), jaw.values.end(), [](float v) { return v > 0.05f; });
    };
    const auto clean = open_frames("slt_s02.wav");
    CHECK(clean > 100);
    for (const char* noisy : {"slt_s02__snr20.wav", "slt_s02__snr10.wav"}) {
        INFO(noisy << " opens " << open_frames(noisy) << " frames, the clean one " << clean);
        CHECK(open_frames(noisy) <= clean);
    }
}

// Other languages (issue 13: the acoustic source is language independent). French, German and
// Spanish sentences are synthesised by libespeak-ng with the phone truth from its own phoneme events
// (scripts/espeak_phone_truth.py) and scored by lipsync_score.py like the dev corpus, against the
// issue's goals (closure >= 0.80, chatter <= 0.15). These three languages meet them together, and so
// do all six; Spanish (0.74) and Russian (0.73) alone do not yet (docs/scheduler.md "Lip sync"; the
// script makes all six).
TEST_CASE("lip sync in other languages: espeak-ng speech with its phone truth", "[schedule][corpus]") {
    PROMANIM_REQUIRE_SHARED();
    PROMANIM_REQUIRE_TOOL("python3");
    PROMANIM_REQUIRE_TOOL("espeak-ng");
    const auto scorer = *test::shared_dir() / "corpus-dev" / "lipsync_score.py";
    if (!std::filesystem::exists(scorer)) PROMANIM_SKIP(test::Absent::shared_data, "corpus-dev/lipsync_score.py", "the scorer is not in ../shared");
    test::TempDir dir("lipsync-languages");
    const auto made = test::run_program({"python3", (test::source_dir() / "scripts" / "espeak_phone_truth.py").string(),
                                         dir.path().string(), "--voices", "fr,de,es"});
    INFO(made.out << made.err);
    REQUIRE(made.exit_code == 0);
    const auto r = test::run_program({"python3", scorer.string(), "promanim", PROMANIM_EXE, test::bundled_rig().string(),
                                      test::bundled_profile().string(), dir.path().string()});
    INFO(r.out << r.err);
    REQUIRE(r.exit_code == 0);
    const auto s = nlohmann::json::parse(r.out.substr(r.out.rfind('{')));
    WARN("lipsync_score.py (espeak-ng fr, de, es): " << s.dump());
    CHECK(s["files"].get<int>() == 12);
    CHECK(s["closures"].get<int>() >= 40);
    CHECK(s["closure"].get<double>() >= 0.80);  // the issue's goal; measured 0.846 (55 of 65)
    CHECK(s["chatter"].get<double>() <= 0.15);  // the issue's limit; measured 0.067
}
