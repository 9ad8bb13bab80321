// Analysis stage (section 2.1): synthetic signals with known truth, the exports, and the dev corpus
// (../shared/corpus-dev, skipped when absent) scored by its own score.py.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "analysis/analysis_internal.hpp"
#include "promanim/analysis.hpp"
#include "test_support.hpp"

using namespace promanim;

namespace {
constexpr int kRate = 16000;

// A vowel-like tone: harmonics of f0 shaped by formant peaks at 600 and 1200 Hz (an /a/-ish vowel),
// Hann-ramped over 15 ms at both ends.
void add_vowel(std::vector<float>& x, double onset, double dur, double f0, double amp) {
    const auto a = static_cast<std::size_t>(onset * kRate), n = static_cast<std::size_t>(dur * kRate);
    if (x.size() < a + n) x.resize(a + n, 0.0f);
    const double ramp = 0.015 * kRate;
    for (std::size_t i = 0; i < n; ++i) {
        const double t = static_cast<double>(i) / kRate;
        double s = 0.0;
        for (int h = 1; h * f0 < 4000.0; ++h) {
            const double f = h * f0;
            const double g = 1.0 / (1.0 + std::pow((f - 600.0) / 150.0, 2)) + 0.5 / (1.0 + std::pow((f - 1200.0) / 200.0, 2));
            s += g * std::sin(2.0 * std::numbers::pi * f * t);
        }
        double env = 1.0;
        const double di = static_cast<double>(i), dn = static_cast<double>(n);
        if (di < ramp) env = 0.5 - 0.5 * std::cos(std::numbers::pi * di / ramp);
        if (dn - di < ramp) env = 0.5 - 0.5 * std::cos(std::numbers::pi * (dn - di) / ramp);
        x[a + i] += static_cast<float>(amp * env * s);
    }
}

Audio make_audio(std::vector<float> x) {
    Audio a;
    a.sample_rate_hz = kRate;
    a.samples = std::move(x);
    return a;
}

std::vector<float> three_vowels(double f0) {
    std::vector<float> x(static_cast<std::size_t>(2.0 * kRate), 0.0f);
    add_vowel(x, 0.30, 0.15, f0, 0.1);
    add_vowel(x, 0.80, 0.20, f0, 0.15);
    add_vowel(x, 1.40, 0.12, f0, 0.1);
    return x;
}
}  // namespace

TEST_CASE("synthetic vowels are found with their onsets and F0", "[analysis]") {
    for (double f0 : {110.0, 220.0}) {
        const SpeechAnalysis s = analyse_speech(make_audio(three_vowels(f0)), AnalysisParams{});
        REQUIRE(s.vowels.size() == 3);
        const double onsets[] = {0.30, 0.80, 1.40};
        for (std::size_t i = 0; i < 3; ++i) {
            CHECK(std::abs(s.vowels[i].onset_s - onsets[i]) < 0.03);
            REQUIRE(s.vowels[i].f0_mean_hz);
            CHECK(std::abs(*s.vowels[i].f0_mean_hz / f0 - 1.0) < 0.01);
            CHECK(s.vowels[i].onset_s < s.vowels[i].peak_s);
            CHECK(s.vowels[i].peak_s < s.vowels[i].offset_s);
        }
        CHECK(s.vowels[1].prominence >= s.vowels[0].prominence);  // louder and longer
        // A steady synthetic voice: tiny jitter and shimmer, high HNR.
        REQUIRE(s.vowels[1].jitter_local);
        CHECK(*s.vowels[1].jitter_local < 0.01);
        REQUIRE(s.vowels[1].hnr_db);
        CHECK(*s.vowels[1].hnr_db > 15.0);
    }
}

TEST_CASE("silence and noise give no vowels and a warning", "[analysis]") {
    SpeechAnalysis s = analyse_speech(make_audio(std::vector<float>(kRate, 0.0f)), AnalysisParams{});
    CHECK(s.vowels.empty());
    CHECK_FALSE(s.warnings.empty());
    std::mt19937 rng(7);
    std::normal_distribution<float> g(0.0f, 0.05f);
    std::vector<float> noise(2 * kRate, 0.0f);
    for (std::size_t i = kRate / 4; i < noise.size(); i += static_cast<std::size_t>(kRate) / 2)  // 150 ms bursts
        for (std::size_t k = 0; k < static_cast<std::size_t>(0.15 * kRate) && i + k < noise.size(); ++k) noise[i + k] = g(rng);
    s = analyse_speech(make_audio(noise), AnalysisParams{});
    CHECK(s.vowels.empty());
    // Very short input works.
    s = analyse_speech(make_audio(std::vector<float>(800, 0.01f)), AnalysisParams{});
    CHECK(s.vowels.empty());
}

TEST_CASE("DC offset, clipping and a quiet level do not change the vowels", "[analysis]") {
    const std::vector<float> clean = three_vowels(150.0);
    auto dc = clean, clip = clean, quiet = clean;
    for (auto& v : dc) v += 0.2f;
    for (auto& v : clip) v = std::clamp(v * 4.0f, -0.3f, 0.3f);
    for (auto& v : quiet) v *= 0.01f;
    for (const auto* x : {&dc, &clip, &quiet}) {
        const SpeechAnalysis s = analyse_speech(make_audio(*x), AnalysisParams{});
        REQUIRE(s.vowels.size() == 3);
        CHECK(std::abs(s.vowels[1].onset_s - 0.80) < 0.03);
    }
}

TEST_CASE("the Hann band filter passes the band and stops the rest", "[analysis]") {
    const VowelFilterParams p;
    auto gain = [&](double f) {
        std::vector<float> x(8000);
        for (std::size_t i = 0; i < x.size(); ++i) x[i] = static_cast<float>(std::sin(2.0 * std::numbers::pi * f * static_cast<double>(i) / 4000.0));
        const auto y = analysis::vowel_band_filter(x, 4000.0, p);
        double ex = 0, ey = 0;
        for (std::size_t i = 1000; i < 7000; ++i) ex += x[i] * x[i], ey += y[i] * y[i];
        return std::sqrt(ey / ex);
    };
    CHECK(gain(600.0) == Approx(1.0).margin(0.02));
    CHECK(gain(100.0) < 0.02);
    CHECK(gain(1500.0) < 0.02);
}

TEST_CASE("exports: JSON schema, CSV rows, TextGrid tiling, Audacity labels", "[analysis]") {
    const SpeechAnalysis s = analyse_speech(make_audio(three_vowels(150.0)), AnalysisParams{});
    const auto j = nlohmann::json::parse(export_tags(s, TagFormat::Json, "x.wav"));
    CHECK(j["version"] == 1);
    CHECK(j["sample_rate"] == kRate);
    REQUIRE(j["vowels"].size() == 3);
    for (const char* key : {"onset", "offset", "peak", "f0_hz", "intensity_db", "prominence", "f0_min_hz", "f0_max_hz",
                            "f0_slope_st_per_s", "duration", "jitter", "shimmer", "hnr_db", "activation", "evaluation",
                            "tone_unit", "locution_group"})
        CHECK(j["vowels"][0].contains(key));
    CHECK(j["tone_units"].size() >= 1);
    CHECK(j["locution_groups"].size() >= 1);
    CHECK(export_tags(s, TagFormat::Json, "x.wav") == export_tags(s, TagFormat::Json, "x.wav"));

    const std::string csv = export_tags(s, TagFormat::Csv, "x.wav");
    CHECK(std::count(csv.begin(), csv.end(), '\n') == 4);

    const std::string tg = export_tags(s, TagFormat::TextGrid, "x.wav");
    CHECK(tg.rfind("File type = \"ooTextFile\"", 0) == 0);
    // every tier tiles 0..xmax: each interval's xmin is the previous xmax
    std::istringstream in(tg);
    std::string line, last_max = "0";
    int intervals = 0;
    bool in_tier = false;
    while (std::getline(in, line)) {
        if (line.find("item [") != std::string::npos) { in_tier = false; continue; }
        if (line.find("intervals: size") != std::string::npos) { in_tier = true; last_max.assign(1, '0'); continue; }
        if (!in_tier) continue;
        const auto p = line.find("xmin = ");
        if (p != std::string::npos) { CHECK(std::stod(line.substr(p + 7)) == Approx(std::stod(last_max))); ++intervals; }
        const auto q = line.find("xmax = ");
        if (q != std::string::npos) last_max = line.substr(q + 7);
    }
    CHECK(intervals >= 7);  // 3 vowels + 4 gaps on the first tier alone

    const std::string aud = export_tags(s, TagFormat::Audacity, "x.wav");
    CHECK(std::count(aud.begin(), aud.end(), '\n') == 3);
    CHECK(std::count(aud.begin(), aud.end(), '\t') == 6);
}

TEST_CASE("grouping: pauses split tone units and locution groups", "[analysis]") {
    SpeechAnalysis s;
    for (double t : {0.0, 0.2, 0.4, 1.0, 1.2, 3.0}) {
        Vowel v;
        v.onset_s = t;
        v.offset_s = t + 0.1;
        v.peak_s = t + 0.05;
        s.vowels.push_back(v);
    }
    analysis::group_vowels(s, GroupParams{});
    CHECK(s.tone_units.size() == 3);
    CHECK(s.locution_groups.size() == 2);
    CHECK(s.vowels[3].tone_unit == 1);
    CHECK(s.vowels[5].locution_group == 1);
}

// The dev corpus: writes candidate JSONs (to $PROMANIM_CORPUS_OUT when set, for scripts/score_corpus.sh)
// and asserts the floors measured when the defaults were chosen (docs/analysis.md).
TEST_CASE("dev corpus scores (score.py) and F0 against Praat", "[analysis][corpus]") {
    const auto shared = test::shared_dir();
    if (!shared || !std::filesystem::exists(*shared / "corpus-dev" / "score.py")) {
        WARN("../shared/corpus-dev absent: corpus test skipped");
        return;
    }
    const auto corpus = *shared / "corpus-dev";
    test::TempDir tmp("analysis-corpus");
    std::filesystem::path out = tmp.path();
    if (const char* env = std::getenv("PROMANIM_CORPUS_OUT")) out = env;
    std::filesystem::create_directories(out);
    const char* preset = std::getenv("PROMANIM_ANALYSIS_PRESET");
    const bool paper = preset && std::string(preset) == "paper";
    const AnalysisParams params = paper ? paper_analysis_params() : AnalysisParams{};

    std::vector<double> cents;
    for (const auto& e : std::filesystem::directory_iterator(corpus)) {
        if (e.path().extension() != ".wav") continue;
        const Audio audio = decode_audio(e.path(), DecodeParams{});
        const SpeechAnalysis s = analyse_speech(audio, params);
        test::write_text(out / (e.path().stem().string() + ".json"), export_tags(s, TagFormat::Json, e.path().filename().string()));
        // Our F0 track over Praat's per-vowel intervals (the true vowels), as Praat's Get mean does.
        const auto praat_path = corpus / (e.path().stem().string() + ".praat.json");
        if (!std::filesystem::exists(praat_path)) continue;
        const auto pr = nlohmann::json::parse(test::read_text(praat_path));
        for (const auto& v : pr["vowels"]) {
            if (v["f0_mean_hz"].is_null()) continue;
            double sum = 0.0;
            int n = 0;
            for (std::size_t i = 0; i < s.f0_hz.values.size(); ++i) {
                const double t = s.f0_hz.time_at(i);
                if (t >= v["start"].get<double>() && t <= v["end"].get<double>() && s.f0_hz.values[i] > 0.0f) sum += s.f0_hz.values[i], ++n;
            }
            if (n > 0) cents.push_back(1200.0 * std::abs(std::log2(sum / n / v["f0_mean_hz"].get<double>())));
        }
    }
    REQUIRE(cents.size() > 300);
    std::sort(cents.begin(), cents.end());
    const double median = cents[cents.size() / 2];
    const double gross = static_cast<double>(std::count_if(cents.begin(), cents.end(), [](double c) { return c > 315.6; })) / static_cast<double>(cents.size());  // 20 %
    WARN("F0 vs Praat over the true vowels: median " << median << " cents, gross " << gross << " of " << cents.size());
    if (!paper) {
        CHECK(median <= 6.0);
        CHECK(gross <= 0.03);
    }

    if (!test::program_available("python3")) {
        WARN("python3 absent: score.py skipped");
        return;
    }
    const auto score_json = tmp / "score.json";
    const auto r = test::run_program({"python3", (corpus / "score.py").string(), out.string(), corpus.string(), "--json", score_json.string()});
    REQUIRE(r.exit_code == 0);
    const auto tot = nlohmann::json::parse(test::read_text(score_json))["total"];
    WARN(r.out);
    if (paper) return;
    // Floors: measured value minus a small margin (docs/analysis.md).
    CHECK(tot["f1"].get<double>() >= 0.95);
    CHECK(tot["onset_mae_ms"].get<double>() <= 19.0);
    CHECK(tot["f0_median_cents"].get<double>() <= 14.0);
    CHECK(tot["f0_gross_rate"].get<double>() <= 0.01);
    CHECK(tot["p3_accented"].get<double>() >= 0.33);
    CHECK(tot["prom_spearman"].get<double>() >= 0.42);
    const auto by = nlohmann::json::parse(test::read_text(score_json))["by_source"];
    CHECK(by["human"]["f1"].get<double>() >= 0.94);
    CHECK(by["degraded"]["f1"].get<double>() >= 0.96);
}
