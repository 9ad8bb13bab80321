// Phones stage (src/phones/) and the lip sync it drives (src/schedule/lipsync_phones.cpp): phone
// recognition with pocketsphinx, forced alignment of a transcript, the transcript's errors, and
// determinism whatever the number of decoder threads.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <regex>

#include <nlohmann/json.hpp>

#include "promanim/analysis.hpp"
#include "promanim/audio.hpp"
#include "promanim/error.hpp"
#include "promanim/phones.hpp"
#include "promanim/profile.hpp"
#include "promanim/schedule.hpp"
#include "test_support.hpp"

using namespace promanim;

namespace {

// Speech of `duration_s` on the 10 ms envelope grid with the given phones: a steady -20 dB over the
// phones, a near-silent -80 dB over their silences (SIL) and outside them.
SpeechAnalysis phone_speech(double duration_s, std::vector<TimedPhone> phones) {
    SpeechAnalysis a;
    a.duration_s = duration_s;
    a.rms_db.start_s = 0.0;
    a.rms_db.step_s = 0.01;
    a.rms_db.values.assign(static_cast<std::size_t>(std::lround(duration_s / 0.01)), -80.0f);
    for (std::size_t i = 0; i < a.rms_db.values.size(); ++i) {
        const double t = a.rms_db.time_at(i);
        for (const TimedPhone& p : phones)
            if (p.phone != "SIL" && p.start_s <= t && t < p.end_s) a.rms_db.values[i] = -20.0f;
    }
    a.phones = std::move(phones);
    return a;
}

bool have_models() {
    try {
        find_phone_models();
        return true;
    } catch (const Error&) {
        return false;
    }
}

#define REQUIRE_PHONE_MODELS()                                                                                     \
    do {                                                                                                           \
        if (!have_models())                                                                                        \
            PROMANIM_SKIP(test::Absent::tool, "pocketsphinx-en-us", "its models are not installed (scripts/setup.sh)"); \
    } while (false)

std::size_t count_bilabials(const std::vector<TimedPhone>& phones) {
    return static_cast<std::size_t>(std::count_if(phones.begin(), phones.end(), [](const TimedPhone& p) {
        return p.phone == "P" || p.phone == "B" || p.phone == "M";
    }));
}

Audio speak(const test::TempDir& dir, const std::string& name, const std::string& text) {
    const std::filesystem::path wav = dir / (name + ".wav");
    const auto r = test::run_program({"espeak-ng", "-v", "en-us", "-s", "160", "-w", wav.string(), text});
    REQUIRE(r.exit_code == 0);
    return decode_audio(wav, DecodeParams{});
}

std::string read_bytes(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST_CASE("eSpeak mnemonics map onto ARPAbet, stress marks dropped", "[phones]") {
    CHECK(espeak_to_arpabet("p_r_'oU_m_a_n_I2_m") == std::vector<std::string>{"P", "R", "OW", "M", "AE", "N", "IH", "M"});
    CHECK(espeak_to_arpabet("f_'o@_t#_i t_'u:") == std::vector<std::string>{"F", "AO", "R", "T", "IY", "T", "UW"});
    CHECK(espeak_to_arpabet("S_m_'I_t") == std::vector<std::string>{"SH", "M", "IH", "T"});
    CHECK(is_vowel_phone("AA"));
    CHECK_FALSE(is_vowel_phone("M"));
    CHECK(is_arpabet_phone("ZH"));
    CHECK_FALSE(is_arpabet_phone("Q"));
}

TEST_CASE("Utterance spans cover the recording and cut only in long pauses", "[phones]") {
    SpeechAnalysis a;
    a.duration_s = 10.0;
    a.tone_units = {{0.3, 2.0, 0, 3, 0}, {2.2, 4.0, 3, 3, 0}, {5.0, 9.5, 6, 5, 1}};
    const auto spans = utterance_spans(a, 0.5);
    REQUIRE(spans.size() == 2);  // the 0.2 s gap is not a pause, the 1 s gap is
    CHECK(spans.front().first == 0.0);
    CHECK(spans[0].second == Approx(4.5));
    CHECK(spans[1].first == spans[0].second);
    CHECK(spans.back().second == 10.0);
}

TEST_CASE("Phone lip sync: bilabials shut the jaw, vowels open it by height, /h/ takes the next vowel", "[phones]") {
    // "ma he bee" with pauses around it: SIL M AA HH IY B IY SIL
    const SpeechAnalysis a = phone_speech(1.2, {{"SIL", 0.0, 0.2}, {"M", 0.2, 0.3}, {"AA", 0.3, 0.5}, {"HH", 0.5, 0.58},
                                                {"IY", 0.58, 0.75}, {"B", 0.75, 0.83}, {"IY", 0.83, 1.0}, {"SIL", 1.0, 1.2}});
    LipSyncParams params;
    params.source = LipSyncSource::Transcript;  // the phone rules (the phonetic source mixes in only their vowels)
    const LipSync lips = schedule_lipsync(a, params);
    auto jaw = [&](double t) { return lips.jaw_open.values[static_cast<std::size_t>(std::lround(t / 0.01))]; };
    CHECK(jaw(0.1) == 0.0f);                 // pause
    for (double t = 0.21; t < 0.29; t += 0.01) CHECK(jaw(t) == 0.0f);  // /m/ shut the whole phone
    for (double t = 0.76; t < 0.81; t += 0.01) CHECK(jaw(t) == 0.0f);  // /b/ shut until its burst
    CHECK(jaw(0.4) > 0.8f);                  // open /a/
    CHECK(jaw(0.66) < jaw(0.4) - 0.3f);      // close /i/ well below it
    CHECK(jaw(0.66) > 0.2f);                 // but open
    CHECK(jaw(1.15) == 0.0f);
    const auto pp = std::count_if(lips.consonants.begin(), lips.consonants.end(), [](const MouthEvent& e) { return e.shape == "PP"; });
    CHECK(pp == 2);
    REQUIRE(lips.vowel_visemes.size() == 3);
    CHECK(lips.vowel_visemes[0].shape == "aa");
    CHECK(lips.vowel_visemes[1].shape == "I");
    // /h/ before a close vowel is no wider than that vowel.
    CHECK(jaw(0.54) <= jaw(0.4));
}

TEST_CASE("Phone lip sync: a diphthong's jaw moves diphthong_glide of the way to its second element", "[phones]") {
    // "eye" between pauses: /ay/ from open /a/ towards close /i/. By default (diphthong_glide 0) the jaw
    // holds the first element's height over the vowel; at 1 it closes to close_vowel_open by its last quarter.
    const SpeechAnalysis a = phone_speech(1.0, {{"SIL", 0.0, 0.2}, {"AY", 0.2, 0.5}, {"SIL", 0.5, 1.0}});
    LipSyncParams params;
    params.source = LipSyncSource::Transcript;
    CHECK(params.diphthong_glide == 0.0);
    auto jaw_at = [&](const LipSyncParams& p, double t) {
        return schedule_lipsync(a, p).jaw_open.values[static_cast<std::size_t>(std::lround(t / 0.01))];
    };
    CHECK(jaw_at(params, 0.3) > 0.8f);
    CHECK(jaw_at(params, 0.42) > 0.8f);
    params.diphthong_glide = 1.0;
    CHECK(jaw_at(params, 0.3) > 0.8f);
    CHECK(jaw_at(params, 0.42) < 0.5f);
    params.diphthong_glide = 0.5;
    CHECK(jaw_at(params, 0.42) > 0.5f);
    CHECK(jaw_at(params, 0.42) < 0.8f);
}

TEST_CASE("Phone lip sync: a consonant holds the teeth together over its middle, not only at its midpoint", "[phones]") {
    // "asa": a 120 ms /s/ between two open vowels. Its middle half (0.43-0.49 s) is held at
    // consonant_open before smoothing, so after the Gaussian (phone_smoothing_ms) it stays low across
    // that stretch; a single knot at the midpoint gave only a dip there, half way to the vowels 30 ms off it.
    const SpeechAnalysis a = phone_speech(1.0, {{"SIL", 0.0, 0.2}, {"AA", 0.2, 0.4}, {"S", 0.4, 0.52}, {"AA", 0.52, 0.72}, {"SIL", 0.72, 1.0}});
    LipSyncParams params;
    params.source = LipSyncSource::Transcript;  // the phone rules (the phonetic source mixes in only their vowels)
    const LipSync lips = schedule_lipsync(a, params);
    auto jaw = [&](double t) { return lips.jaw_open.values[static_cast<std::size_t>(std::lround(t / 0.01))]; };
    INFO("jaw at 0.43 " << jaw(0.43) << ", 0.46 " << jaw(0.46) << ", 0.49 " << jaw(0.49) << ", 0.3 " << jaw(0.3));
    CHECK(jaw(0.3) > 0.8f);
    // Measured 0.32 at 0.43 and 0.49 s, 0.25 at 0.46 s (one midpoint knot: 0.46 and 0.36).
    for (double t : {0.43, 0.49}) CHECK(jaw(t) < 0.4f);
    CHECK(jaw(0.46) < 0.3f);
    CHECK(jaw(0.46) >= 0.15f);  // teeth together, lips apart: never shut
}

TEST_CASE("Phone lip sync: a vowel aligned over the quiet after it closes there, a silent stop closure does not", "[phones]") {
    // An aligner stretches a phrase's last vowel over the pause after it: /a/ aligned 0.2-0.6 s, but
    // the signal is speech only to 0.4 s. Then "a t a" whose /t/ closure (0.8-0.87 s) is silent.
    SpeechAnalysis a = phone_speech(1.4, {{"SIL", 0.0, 0.2}, {"AA", 0.2, 0.6}, {"SIL", 0.6, 0.65}, {"AA", 0.65, 0.8},
                                          {"T", 0.8, 0.9}, {"AA", 0.9, 1.1}, {"SIL", 1.1, 1.4}});
    for (std::size_t i = 0; i < a.rms_db.values.size(); ++i) {
        const double t = a.rms_db.time_at(i);
        if ((t >= 0.4 && t < 0.6) || (t >= 0.8 && t < 0.87)) a.rms_db.values[i] = -80.0f;
    }
    LipSyncParams params;
    params.source = LipSyncSource::Transcript;
    const LipSync lips = schedule_lipsync(a, params);
    auto jaw = [&](double t) { return lips.jaw_open.values[static_cast<std::size_t>(std::lround(t / 0.01))]; };
    CHECK(jaw(0.3) > 0.8f);
    for (double t = 0.45; t < 0.6; t += 0.01) CHECK(jaw(t) == 0.0f);  // the pause inside the aligned vowel
    CHECK(jaw(0.72) > 0.8f);
    for (double t = 0.82; t < 0.87; t += 0.01) {  // the /t/ closure: teeth together, lips apart
        CHECK(jaw(t) >= 0.15f);
        CHECK(jaw(t) < 0.5f);
    }
}

TEST_CASE("Phone lip sync: /k g ng y r/ hold the teeth-together jaw between open vowels", "[phones]") {
    const SpeechAnalysis a = phone_speech(1.0, {{"SIL", 0.0, 0.2}, {"AA", 0.2, 0.4}, {"K", 0.4, 0.52}, {"AA", 0.52, 0.72}, {"SIL", 0.72, 1.0}});
    LipSyncParams params;
    params.source = LipSyncSource::Transcript;  // the phone rules (the phonetic source mixes in only their vowels)
    const LipSync lips = schedule_lipsync(a, params);
    auto jaw = [&](double t) { return lips.jaw_open.values[static_cast<std::size_t>(std::lround(t / 0.01))]; };
    CHECK(jaw(0.3) > 0.8f);
    CHECK(jaw(0.46) < 0.35f);   // consonant_open (0.25), not half way to the next /a/ (0.62)
    CHECK(jaw(0.46) >= 0.15f);  // lips apart
}

TEST_CASE("Profile lipsync.source takes phonetic and transcript, --transcript wins and conflicts are usage errors", "[phones]") {
    CHECK(parse_profile(R"({"version": 1, "lipsync": {"source": "phonetic"}})", "p.json").lipsync.source == LipSyncSource::Phonetic);
    CHECK(resolve_lipsync_source(LipSyncSource::Acoustic, LipSyncSource::Phonetic, false) == LipSyncSource::Phonetic);
    CHECK(resolve_lipsync_source(LipSyncSource::Phonetic, std::nullopt, true) == LipSyncSource::Transcript);
    CHECK(resolve_lipsync_source(LipSyncSource::Phonetic, std::nullopt, false) == LipSyncSource::Phonetic);
    CHECK_THROWS_AS(resolve_lipsync_source(LipSyncSource::Transcript, std::nullopt, false), Error);
    CHECK_THROWS_AS(resolve_lipsync_source(LipSyncSource::Acoustic, LipSyncSource::Acoustic, true), Error);
}

TEST_CASE("Phonetic: pocketsphinx hears the bilabials of an espeak-ng utterance, and none where there are none", "[phones]") {
    PROMANIM_REQUIRE_TOOL("espeak-ng");
    REQUIRE_PHONE_MODELS();
    test::TempDir dir("phones-bilabial");
    // 12 bilabials (b b p m b b p m b p m b) against a sentence with none.
    const Audio with = speak(dir, "with", "Bob put my baby's pram by the pub, mum.");
    const Audio without = speak(dir, "without", "The cat sat on the dirt at the dark lake.");
    const SpeechAnalysis aw = analyse_speech(with, AnalysisParams{}), ao = analyse_speech(without, AnalysisParams{});
    const auto pw = recognise_phones(with, aw, {});
    const auto po = recognise_phones(without, ao, {});
    INFO("recognised bilabials: " << count_bilabials(pw) << " of 12, " << count_bilabials(po) << " in the control");
    // allphone recognition misses most of them on espeak-ng's fast synthetic speech (2 of 12 here, the
    // same phones pocketsphinx_continuous prints; docs/scheduler.md "Lip-sync sources"): the test pins
    // that it hears some and invents none, not the issue's target.
    CHECK(count_bilabials(pw) >= 2);
    CHECK(count_bilabials(po) == 0);
    // In time order, inside the audio, not overlapping.
    for (std::size_t i = 0; i < pw.size(); ++i) {
        CHECK(pw[i].start_s < pw[i].end_s);
        CHECK(pw[i].end_s <= aw.duration_s + 1e-9);
        if (i) CHECK(pw[i].start_s >= pw[i - 1].end_s - 1e-9);
    }
}

TEST_CASE("Transcript: forced alignment places the phones near the truth of a corpus utterance", "[phones]") {
    PROMANIM_REQUIRE_SHARED();
    REQUIRE_PHONE_MODELS();
    const std::filesystem::path base = *test::shared_dir() / "corpus-dev" / "slt_s01";
    const nlohmann::json truth = nlohmann::json::parse(test::read_text(base.string() + ".json"));
    const Audio audio = decode_audio(base.string() + ".wav", DecodeParams{});
    const auto words = transcript_phones(truth.at("text").get<std::string>(), find_phone_models());
    const auto aligned = align_transcript(audio, words, {});
    REQUIRE_FALSE(aligned.empty());
    // Each true phone (Festival's times, a different synthesiser and lexicon) against the aligned phone of
    // the same name nearest to it: onsets within 30 ms in the median, and for nearly all.
    std::vector<double> errors;
    for (const auto& t : truth.at("phones")) {
        std::string name = t.at("phone").get<std::string>();
        std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
        if (!is_arpabet_phone(name) || name == "SIL") continue;
        double best = 1e9;
        for (const TimedPhone& p : aligned)
            if (p.phone == name) best = std::min(best, std::abs(p.start_s - t.at("start").get<double>()));
        if (best < 1e9) errors.push_back(best);
    }
    REQUIRE(errors.size() >= 25);
    std::sort(errors.begin(), errors.end());
    const double median = errors[errors.size() / 2];
    const double p90 = errors[errors.size() * 9 / 10];
    INFO("onset error median " << median * 1000 << " ms, 90th percentile " << p90 * 1000 << " ms over " << errors.size());
    CHECK(median <= 0.030);
    CHECK(p90 <= 0.060);
}

LipSyncParams transcript_source() {
    LipSyncParams p;
    p.source = LipSyncSource::Transcript;
    return p;
}

// A text far longer than the recording is refused before any decoding (its phones cannot fit), so the
// run falls back at once. This test was hidden because it hung: libespeak-ng deadlocked when the
// process initialised it a second time (src/phones/align_transcript.cpp, espeak_pronounce).
TEST_CASE("Transcript that is not this recording's falls back to recognition with a warning", "[phones]") {
    PROMANIM_REQUIRE_TOOL("espeak-ng");
    REQUIRE_PHONE_MODELS();
    test::TempDir dir("phones-fallback");
    const Audio audio = speak(dir, "short", "Bob put my baby's pram by the pub.");
    const SpeechAnalysis a = analyse_speech(audio, AnalysisParams{});
    std::vector<std::string> warnings;
    const auto long_text = "This is an entirely different and much longer text that was never spoken in the recording at all, "
                           "with many more words than the audio could possibly hold in its short duration of speech.";
    const auto phones = timed_phones(audio, a, transcript_source(), long_text, {}, warnings);
    CHECK_FALSE(phones.empty());
    REQUIRE(warnings.size() == 1);
    INFO(warnings[0]);
    CHECK(warnings[0].find("could not be aligned") != std::string::npos);
    CHECK(warnings[0].find(" phones cannot fit in 2.50 s") != std::string::npos);
    // The recording's own text aligns, with no warning.
    warnings.clear();
    const auto own = timed_phones(audio, a, transcript_source(), "Bob put my baby's pram by the pub.", {}, warnings);
    CHECK(warnings.empty());
    CHECK(std::count_if(own.begin(), own.end(), [](const TimedPhone& p) { return p.phone != "SIL"; }) >= 20);
}

// The search always reaches an end: a transcript of the first two of three sentences aligned with the
// third sentence inside its last pause before this check.
TEST_CASE("Transcript of part of the recording falls back: heard vowels inside its pauses", "[phones]") {
    PROMANIM_REQUIRE_TOOL("espeak-ng");
    REQUIRE_PHONE_MODELS();
    test::TempDir dir("phones-part");
    const std::string first = "Bob put my baby's pram by the pub. The cat sat on the mat at the dark lake.";
    const Audio audio = speak(dir, "three", first + " Then we all went home for a very long supper.");
    const SpeechAnalysis a = analyse_speech(audio, AnalysisParams{});
    std::vector<std::string> warnings;
    const auto phones = timed_phones(audio, a, transcript_source(), first, {}, warnings);
    CHECK_FALSE(phones.empty());
    REQUIRE(warnings.size() == 1);
    INFO(warnings[0]);
    CHECK(warnings[0].find("fall in its pauses") != std::string::npos);
}

// libespeak-ng 1.51 hangs in espeak_Terminate on a process's second initialise/terminate cycle, so a
// batch worker froze on its second transcript with a word CMUdict lacks ("pram"): eSpeak is now
// started once per process.
TEST_CASE("A batch of transcript jobs in one worker finishes (eSpeak started once per process)", "[phones][batch]") {
    PROMANIM_REQUIRE_TOOL("espeak-ng");
    REQUIRE_PHONE_MODELS();
    test::TempDir dir("phones-batch");
    const std::string text = "Bob put my baby's pram by the pub.";
    speak(dir, "a", text);
    test::write_text(dir / "a.txt", text + "\n");
    std::string manifest = "audio,output,transcript\n";
    for (const char* name : {"one", "two", "three"})
        manifest += (dir / "a.wav").string() + "," + (dir / (std::string(name) + ".glb")).string() + "," + (dir / "a.txt").string() + "\n";
    test::write_text(dir / "jobs.csv", manifest);
    const auto r = test::run_promanim({"batch", (dir / "jobs.csv").string(), "--rig", test::bundled_rig().string(), "--profile",
                                       test::bundled_profile().string(), "--jobs", "1"});
    INFO(r.out << r.err);
    CHECK(r.exit_code == 0);
    for (const char* name : {"one", "two", "three"}) CHECK(std::filesystem::exists(dir / (std::string(name) + ".glb")));
    CHECK(r.err.find("could not be aligned") == std::string::npos);
}

TEST_CASE("Transcript checks: phones that cannot fit, vowel counts, vowels in the aligned pauses", "[phones]") {
    SpeechAnalysis a;
    a.duration_s = 3.0;
    for (int i = 0; i < 10; ++i) {
        Vowel v;
        v.onset_s = 0.1 + 0.18 * i;
        v.peak_s = v.onset_s + 0.05;
        v.offset_s = v.onset_s + 0.1;
        a.vowels.push_back(v);
    }
    const LipSyncParams p = transcript_source();
    auto words = [](std::size_t n_words, std::vector<std::string> word) { return std::vector<std::vector<std::string>>(n_words, word); };
    CHECK(implausible_transcript(words(5, {"B", "AA", "B"}), a, p).empty());            // 5 vowels of 10: (5+2)/(10+2) within 2
    CHECK(implausible_transcript(words(20, {"B", "AA", "B"}), a, p).empty());           // 20 of 10: 22/12 within 2
    CHECK_FALSE(implausible_transcript(words(23, {"B", "AA", "B"}), a, p).empty());     // 25/12 > 2
    CHECK_FALSE(implausible_transcript(words(3, {"B", "AA", "B"}), a, p).empty());      // 12/5 > 2
    CHECK(implausible_transcript(words(101, {"S"}), a, p).find("cannot fit") != std::string::npos);  // 101 x 30 ms > 3 s
    // An alignment covering the vowels, and one that puts the last three of ten in a pause.
    std::vector<TimedPhone> covered{{"SIL", 0.0, 0.1}};
    for (const Vowel& v : a.vowels) covered.push_back({"AA", v.onset_s, v.onset_s + 0.18});
    CHECK(misaligned_transcript(covered, a, p).empty());
    std::vector<TimedPhone> part(covered.begin(), covered.begin() + 8);
    part.push_back({"SIL", part.back().end_s, 3.0});
    CHECK(misaligned_transcript(part, a, p) == "3 of the 10 vowels heard fall in its pauses");
    LipSyncParams lenient = p;
    lenient.transcript_vowels_in_pauses = 0.3;
    CHECK(misaligned_transcript(part, a, lenient).empty());
}

TEST_CASE("Bad transcripts exit 3 naming the file, with no output", "[phones][cli]") {
    test::TempDir dir("phones-bad");
    const std::filesystem::path out = dir / "out.glb";
    const std::filesystem::path empty = dir / "empty.txt", latin1 = dir / "latin1.txt", blank = dir / "blank.txt";
    test::write_text(empty, "");
    test::write_text(latin1, "caf\xe9 au lait\n");  // ISO-8859-1, not UTF-8
    test::write_text(blank, " \n\t .,;\n");
    for (const auto& [file, what] : {std::pair{dir / "missing.txt", std::string("not found")},
                                     {empty, std::string("empty")}, {latin1, std::string("not UTF-8")},
                                     {blank, std::string("empty")}}) {
        for (const bool analyze : {false, true}) {
            std::vector<std::string> args = analyze ? std::vector<std::string>{"analyze", test::example_speech().string(), "-o",
                                                                              (dir / "tags.json").string()}
                                                    : std::vector<std::string>{test::example_speech().string(), "--rig",
                                                                              test::bundled_rig().string(), "--profile",
                                                                              test::bundled_profile().string(), "-o", out.string()};
            args.insert(args.end(), {"--transcript", file.string()});
            const auto r = test::run_promanim(args);
            INFO(r.err);
            CHECK(r.exit_code == 3);
            CHECK(r.err.find(file.string()) != std::string::npos);
            CHECK(r.err.find(what) != std::string::npos);
            CHECK_FALSE(std::filesystem::exists(out));
            CHECK_FALSE(std::filesystem::exists(dir / "tags.json"));
        }
    }
    // --transcript with --lipsync acoustic is a contradiction: a usage error.
    const auto r = test::run_promanim({test::example_speech().string(), "--rig", test::bundled_rig().string(), "--profile",
                                       test::bundled_profile().string(), "-o", out.string(), "--transcript",
                                       (dir / "missing.txt").string(), "--lipsync", "acoustic"});
    CHECK(r.exit_code == 2);
    CHECK_FALSE(std::filesystem::exists(out));
}

TEST_CASE("Missing pocketsphinx models exit 7 naming the package, with no output", "[phones][cli]") {
    test::TempDir dir("phones-models");
    ::setenv("PROMANIM_POCKETSPHINX_MODEL", (dir / "nowhere").c_str(), 1);
    const auto r = test::run_promanim({test::example_speech().string(), "--rig", test::bundled_rig().string(), "--profile",
                                       test::bundled_profile().string(), "-o", (dir / "out.glb").string(), "--lipsync", "phonetic"});
    ::unsetenv("PROMANIM_POCKETSPHINX_MODEL");
    INFO(r.err);
    CHECK(r.exit_code == 7);
    CHECK(r.err.find("pocketsphinx-en-us") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(dir / "out.glb"));
}

TEST_CASE("Phonetic and transcript runs are byte-identical, whatever the thread count", "[phones][determinism]") {
    REQUIRE_PHONE_MODELS();
    const Audio audio = decode_audio(test::example_speech(), DecodeParams{});
    const SpeechAnalysis a = analyse_speech(audio, AnalysisParams{});
    REQUIRE(utterance_spans(a, 0.5).size() >= 2);  // several utterances, so threads share them out
    const auto one = recognise_phones(audio, a, {1, false});
    const auto four = recognise_phones(audio, a, {4, false});
    REQUIRE(one.size() == four.size());
    for (std::size_t i = 0; i < one.size(); ++i) {
        CHECK(one[i].phone == four[i].phone);
        CHECK(one[i].start_s == four[i].start_s);
        CHECK(one[i].end_s == four[i].end_s);
    }
    test::TempDir dir("phones-determinism");
    const std::filesystem::path transcript = dir / "speech.txt";
    // The example's words: its SSML source without the markup.
    test::write_text(transcript, std::regex_replace(test::read_text(test::source_dir() / "examples" / "speech.ssml"),
                                                    std::regex("<[^>]*>"), " "));
    for (const std::vector<std::string>& mode : {std::vector<std::string>{"--lipsync", "phonetic"},
                                                 std::vector<std::string>{"--transcript", transcript.string()}}) {
        std::string first;
        for (int run = 0; run < 2; ++run) {
            std::vector<std::string> args{test::example_speech().string(), "--rig", test::bundled_rig().string(), "--profile",
                                          test::bundled_profile().string(), "-o", (dir / "out.glb").string(),
                                          "--tags-out", (dir / "tags.json").string(), "-q"};
            args.insert(args.end(), mode.begin(), mode.end());
            const auto r = test::run_promanim(args);
            INFO(r.err);
            REQUIRE(r.exit_code == 0);
            const std::string bytes = read_bytes(dir / "out.glb") + read_bytes(dir / "tags.json");
            if (run == 0) first = bytes;
            else CHECK(bytes == first);
        }
        CHECK(test::read_text(dir / "tags.json").find("\"phones\"") != std::string::npos);
    }
}

// Regression pins, not goals: lipsync_score.py's five figures for the two phone sources on the DEV
// corpus (the transcript with each file's own text, as `--text` passes it), measured when
// phone_smoothing_ms and the silent-vowel rule were chosen (scripts/cross_validate_lipsync.py
// --source transcript|phonetic --grid phones; the transcript re-measured after --grid glide and --grid
// silence), with a small margin. The transcript source meets the
// issue 13 targets (closure >= 0.95, open_in_closure <= 0.08, chatter <= 0.03, r >= 0.75, vowel_open
// >= 0.40); the phonetic source does not (docs/scheduler.md "Lip-sync sources"). The phonetic pins
// are those of the acoustic closures with the recognised vowels mixed in (recognised_vowel_weight,
// --grid recognised).
TEST_CASE("Phone lip sync on the dev corpus: regression pins of lipsync_score.py", "[phones][corpus]") {
    PROMANIM_REQUIRE_SHARED();
    PROMANIM_REQUIRE_TOOL("python3");
    REQUIRE_PHONE_MODELS();
    const auto corpus = *test::shared_dir() / "corpus-dev";
    const auto scorer = corpus / "lipsync_score.py";
    if (!std::filesystem::exists(scorer)) PROMANIM_SKIP(test::Absent::shared_data, "corpus-dev/lipsync_score.py", "the scorer is not in ../shared");
    struct Pin {
        const char* mode;
        std::vector<std::string> args;
        double closure, open_in_closure, chatter, r, vowel_open;
    };
    // Measured: transcript 0.988 / 0.033 / 0.016 / 0.793 / 0.458 (one-to-one closure claims, closure_snap_ms 30;
    // at 150 ms 1.000 / 0.026 / 0.019 / 0.792 / 0.447); phonetic 0.864 / 0.115 / 0.095 / 0.685 / 0.357 (the
    // formant-transition cue labial_f2_rise_hz 25 and recognised_vowel_weight 0.75; at 0.5 0.864 / 0.113 /
    // 0.093 / 0.693 / 0.341; without the cue 0.852 / 0.117 / 0.087 / 0.705 / 0.335)
    // (issue 13's fifth round: diphthong_glide 0, heard_in_silence 1, closure_snap_ms 30; before it
    // 0.951 / 0.053 / 0.014 / 0.776 / 0.433 and 0.852 / 0.115 / 0.090 / 0.698 / 0.326; the recogniser's own phones: 0.580 / 0.197 / 0.065 / 0.617 / 0.352; before the transcript's rule
    // set: 0.951 / 0.052 / 0.008 / 0.716 / 0.425 and 0.556 / 0.206 / 0.063 / 0.579 / 0.315).
    for (const Pin& pin : {Pin{"transcript", {"--text"}, 0.98, 0.04, 0.025, 0.78, 0.43},
                           Pin{"phonetic", {"--args", "--lipsync phonetic"}, 0.83, 0.125, 0.10, 0.68, 0.31}}) {
        std::vector<std::string> cmd{"python3", scorer.string(), "promanim", PROMANIM_EXE, test::bundled_rig().string(),
                                     test::bundled_profile().string(), corpus.string()};
        cmd.insert(cmd.end(), pin.args.begin(), pin.args.end());
        const auto r = test::run_program(cmd);
        INFO(pin.mode << ": " << r.out << r.err);
        REQUIRE(r.exit_code == 0);
        const auto s = nlohmann::json::parse(r.out.substr(r.out.rfind('{')));
        WARN("lipsync_score.py (dev corpus, " << pin.mode << "): " << s.dump());
        CHECK(s["closure"].get<double>() >= pin.closure);
        CHECK(s["open_in_closure"].get<double>() <= pin.open_in_closure);
        CHECK(s["chatter"].get<double>() <= pin.chatter);
        CHECK(s["r"].get<double>() >= pin.r);
        CHECK(s["vowel_open"].get<double>() >= pin.vowel_open);
    }
}
