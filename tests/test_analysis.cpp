// Analysis stage (section 2.1): synthetic signals with known truth, the exports, and the dev corpus
// (../shared/corpus-dev, skipped when absent) scored by its own score.py.
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>
#include <unsupported/Eigen/FFT>

#include "analysis/analysis_internal.hpp"
#include "analysis/lane_fft.hpp"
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

TEST_CASE("voicing check: a stop burst tracked near the pitch ceiling is not voicing with max_f0_deviation_st", "[analysis]") {
    // Three intensity peaks (5 ms frames): two vowels voiced at ~110 Hz and, between them, a weak burst
    // (14.5 dB under the reference level) the tracker "voices" at 520 Hz (27 semitones above the
    // speaker; human /t/ and /k/ of the dev corpus).
    Contour in;
    in.step_s = 0.005;
    const double peaks[] = {0.3, 0.6, 0.9};
    double heights[] = {30.0, 12.0, 30.0};
    auto contour = [&] {
        in.values.assign(240, -70.0f);
        for (std::size_t i = 0; i < in.values.size(); ++i)
            for (int k = 0; k < 3; ++k) {
                const double z = (in.time_at(i) - peaks[k]) / 0.03;
                in.values[i] = std::max(in.values[i], static_cast<float>(-70.0 + heights[k] * std::exp(-0.5 * z * z)));
            }
    };
    contour();
    analysis::PitchTrack pitch;
    pitch.f0_hz.step_s = 0.01;
    pitch.f0_hz.values.assign(120, 0.0f);
    for (std::size_t i = 0; i < pitch.f0_hz.values.size(); ++i) {
        const double t = pitch.f0_hz.time_at(i);
        if (std::abs(t - 0.3) < 0.08) pitch.f0_hz.values[i] = static_cast<float>(105.0 + 30.0 * (t - 0.22));  // a slight rise
        if (std::abs(t - 0.9) < 0.08) pitch.f0_hz.values[i] = 115.0f;
        if (std::abs(t - 0.6) < 0.04) pitch.f0_hz.values[i] = 520.0f;
    }
    pitch.strength.assign(pitch.f0_hz.values.size(), 0.7f);
    VowelDetectParams p;
    p.max_f0_deviation_st = 0.0;  // off: every voiced frame counts
    const auto all = analysis::detect_vowels(in, pitch, p);
    REQUIRE(all.size() == 3);
    CHECK(std::abs(all[1].peak_s - 0.6) < 0.01);
    for (double st : {12.0, 18.0, 24.0}) {
        p.max_f0_deviation_st = st;
        const auto kept = analysis::detect_vowels(in, pitch, p);
        REQUIRE(kept.size() == 2);
        CHECK(std::abs(kept[0].peak_s - 0.3) < 0.01);
        CHECK(std::abs(kept[1].peak_s - 0.9) < 0.01);
    }
    p.max_f0_deviation_st = 30.0;  // 520 Hz is within 30 semitones of the median (~110 Hz): kept
    CHECK(analysis::detect_vowels(in, pitch, p).size() == 3);
    // As loud as the vowels, the same event is a vowel whose F0 the tracker got wrong (a clipped vowel
    // tracked at 4 F0): not checked, unless f0_band_below_db is 0.
    p.max_f0_deviation_st = 18.0;
    heights[1] = 30.0;
    contour();
    CHECK(analysis::detect_vowels(in, pitch, p).size() == 3);
    p.f0_band_below_db = 0.0;
    CHECK(analysis::detect_vowels(in, pitch, p).size() == 2);
}

TEST_CASE("the streamed vowel-band intensity is the whole-file computation to the last bit", "[analysis]") {
    // analyse_speech never holds the ~4 kHz signal or its vowel band whole (docs/analysis.md "Speed");
    // the contour it streams must equal the straightforward chain, frame for frame and bit for bit, at
    // a length that is not a multiple of any block and at rates that change both decimation factors.
    using namespace analysis;
    std::mt19937 rng(7);
    std::normal_distribution<float> noise(0.0f, 0.002f);
    for (int rate : {16000, 44100, 8000}) {
        std::vector<float> x(static_cast<std::size_t>(40.0 * rate) + 1237, 0.0f);
        for (float& v : x) v = noise(rng);
        Audio audio;
        audio.sample_rate_hz = rate;
        audio.samples = std::move(x);
        // Vowels every 0.4 s, written at 16 kHz and stretched to the file's rate by linear interpolation.
        std::vector<float> voice;
        for (double t = 0.2; t < 39.5; t += 0.4) add_vowel(voice, t, 0.12 + 0.1 * std::fmod(t, 1.0), 100.0 + 20.0 * std::fmod(t, 3.0), 0.1);
        for (std::size_t i = 0; i < audio.samples.size(); ++i) {
            const double u = static_cast<double>(i) * kRate / rate;
            const auto j = static_cast<std::size_t>(u);
            if (j + 1 < voice.size()) audio.samples[i] += static_cast<float>(voice[j] + (u - static_cast<double>(j)) * (voice[j + 1] - voice[j]));
        }
        const AnalysisParams params{};
        const SpeechAnalysis s = analyse_speech(audio, params);
        // The same decimation factors analyse_speech chooses.
        const int d1 = std::max(1, static_cast<int>(std::floor(rate / std::max(1000, params.formants.analysis_rate_hz))));
        const double rate1 = static_cast<double>(rate) / d1;
        const double band_top = params.filter.high_hz + 0.5 * params.filter.smoothing_hz;
        const int d2 = std::max(1, static_cast<int>(std::floor(rate1 / (3.5 * band_top))));
        const std::vector<float> x2 = decimate(decimate(audio.samples, d1), d2);
        const Contour whole = gaussian_intensity_db(vowel_band_filter(x2, rate1 / d2, params.filter), rate1 / d2, params.intensity);
        INFO("rate " << rate << " d1 " << d1 << " d2 " << d2);
        CHECK(whole.step_s == s.intensity_db.step_s);
        CHECK(whole.start_s == s.intensity_db.start_s);
        REQUIRE(whole.values.size() == s.intensity_db.values.size());
        std::size_t differing = 0;
        for (std::size_t f = 0; f < whole.values.size(); ++f) differing += whole.values[f] != s.intensity_db.values[f];
        CHECK(differing == 0);
        CHECK(s.vowels.size() > 50);
    }
}

TEST_CASE("LaneFft gives each lane Eigen's FFT bits: autocorrelation and filtering", "[analysis]") {
    // The pitch tracker and the vowel band filter rely on four transforms in vector lanes being the
    // very bits of Eigen::FFT<float> on each signal alone; signals of different lengths per slot.
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (std::size_t nfft : {std::size_t{512}, std::size_t{4096}}) {
        Eigen::FFT<float> fft;
        std::vector<float> hp(nfft, 0.0f);
        for (std::size_t i = 0; i < nfft / 8; ++i) hp[i] = u(rng);
        std::vector<std::complex<float>> H;
        fft.fwd(H, hp);
        std::vector<std::complex<float>> half(H.begin(), H.begin() + static_cast<std::ptrdiff_t>(nfft / 2 + 1));
        for (int mode = 0; mode < 2; ++mode) {
            analysis::LaneFft lanes(nfft);
            std::vector<std::vector<float>> signals;
            for (int s = 0; s < analysis::LaneFft::kSlots; ++s) {
                std::vector<float> v(nfft / 2 + static_cast<std::size_t>(s) * 7);
                for (float& x : v) x = u(rng);
                lanes.set(s, v.data(), v.size());
                signals.push_back(v);
            }
            lanes.forward();
            if (mode == 0) lanes.square_magnitudes();
            else lanes.multiply(half);
            lanes.inverse();
            for (int s = 0; s < analysis::LaneFft::kSlots; ++s) {
                std::vector<float> padded(nfft, 0.0f), y;
                std::copy(signals[s].begin(), signals[s].end(), padded.begin());
                std::vector<std::complex<float>> X;
                fft.fwd(X, padded);
                for (std::size_t k = 0; k < X.size(); ++k) X[k] = mode == 0 ? std::complex<float>(std::norm(X[k]), 0.0f) : X[k] * H[k];
                fft.inv(y, X);
                std::size_t differing = 0;
                for (std::size_t i = 0; i < nfft; ++i) differing += y[i] != lanes.at(s, i);
                INFO("nfft " << nfft << " mode " << mode << " slot " << s);
                CHECK(differing == 0);
            }
        }
    }
}

TEST_CASE("decimation equals the plain filter-and-keep in every position and in pieces", "[analysis]") {
    // The decimator reads vector lanes from a polyphase copy; this is the definition it must match:
    // a 24-taps-per-factor Hann-windowed sinc, zero outside the signal, every factor-th output kept.
    // Lengths around the 8-output vector and 4096-output chunk sizes, factors 2 to 5.
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (int factor : {2, 3, 5}) {
        for (std::size_t n : {std::size_t{7}, std::size_t{100}, std::size_t{8 * 4096 + 13}, std::size_t{3 * 4096 * 5 + 1}}) {
            std::vector<float> x(n);
            for (float& v : x) v = u(rng);
            const analysis::Decimator d(factor);
            const std::vector<float> y = analysis::decimate(x, factor);
            REQUIRE(y.size() == static_cast<std::size_t>(d.outputs(static_cast<std::ptrdiff_t>(n))));
            const int half = 12 * factor;
            const double fc = 0.45 / factor;
            std::vector<double> h(static_cast<std::size_t>(2 * half + 1));
            double sum = 0.0;
            for (int k = -half; k <= half; ++k) {
                const double t = k, sinc = k == 0 ? 2.0 * fc : std::sin(2.0 * std::numbers::pi * fc * t) / (std::numbers::pi * t);
                h[static_cast<std::size_t>(k + half)] = sinc * (0.5 + 0.5 * std::cos(std::numbers::pi * t / (half + 1)));
                sum += h[static_cast<std::size_t>(k + half)];
            }
            double worst = 0.0;
            for (std::size_t o = 0; o < y.size(); ++o) {
                double ref = 0.0;
                for (int k = -half; k <= half; ++k) {
                    const auto i = static_cast<std::ptrdiff_t>(o) * factor + k;
                    if (i >= 0 && i < static_cast<std::ptrdiff_t>(n)) ref += h[static_cast<std::size_t>(k + half)] / sum * x[static_cast<std::size_t>(i)];
                }
                worst = std::max(worst, std::abs(ref - y[o]));
            }
            INFO("factor " << factor << " n " << n);
            CHECK(worst < 1e-5);
            // In pieces, from a buffer holding only what each piece needs: the same bits.
            std::vector<float> pieces(y.size());
            const auto outs = static_cast<std::ptrdiff_t>(y.size());
            for (std::ptrdiff_t b = 0; b < outs; b += 1000) {
                const std::ptrdiff_t e = std::min(outs, b + 1000);
                const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(0, b * factor - half);
                const std::ptrdiff_t hi = std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(n), (e - 1) * factor + half + 1);
                const std::vector<float> window(x.begin() + lo, x.begin() + hi);
                d.run(window.data(), lo, static_cast<std::ptrdiff_t>(n), b, e, pieces.data() + b);
            }
            CHECK(pieces == y);
        }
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
    CHECK_FALSE(s.warnings.empty());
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
                            "tone_unit", "locution_group", "broadband_db", "nucleus_db", "emphasis_db"})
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
// and checks regression pins: the dev corpus's own figures less a margin (docs/analysis.md, "Measured
// scores"), not the product's accuracy, which is lower on held-out speech.
TEST_CASE("dev corpus scores (score.py) and F0 against Praat", "[analysis][corpus]") {
    PROMANIM_REQUIRE_SHARED();
    PROMANIM_REQUIRE_TOOL("python3");
    const auto shared = test::shared_dir();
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

    const auto score_json = tmp / "score.json";
    const auto r = test::run_program({"python3", (corpus / "score.py").string(), out.string(), corpus.string(), "--json", score_json.string()});
    REQUIRE(r.exit_code == 0);
    const auto tot = nlohmann::json::parse(test::read_text(score_json))["total"];
    WARN(r.out);
    if (paper) return;
    // Regression pins, not accuracy claims: each is the dev corpus's own figure (the corpus the
    // defaults were tuned on) less a small margin, so a change that loses accuracy here fails. On
    // speech the defaults were not tuned on the figures are lower. Beside each pin: the dev figure, the
    // cross-validated one (held-out folds of corpus-dev plus scripts/make_dev_data.py's data, with the
    // grid re-fitted on each training fold: scripts/cross_validate.py) and the review's held-out
    // corpus (issue 15); docs/analysis.md has the tables.
    struct Pin {
        const char* metric;
        double pin;
        bool at_least;
        double dev, cross_validated, review_held_out;
    };
    const Pin pins[] = {
        {"f1", 0.96, true, 0.969, 0.967, 0.948},
        {"onset_mae_ms", 16.8, false, 16.1, 16.7, 18.0},
        {"f0_median_cents", 10.0, false, 9.4, 9.7, 9.0},
        {"f0_gross_rate", 0.01, false, 0.0, 0.007, 0.005},
        {"p3_accented", 0.70, true, 0.73, 0.669, 0.658},
        {"r3_accented", 0.45, true, 0.51, 0.458, 0.476},
        {"prom_spearman", 0.64, true, 0.667, 0.599, 0.643},
    };
    for (const Pin& p : pins) {
        const double value = tot[p.metric].get<double>();
        INFO("regression pin " << p.metric << ": " << value << (p.at_least ? " >= " : " <= ") << p.pin << " (dev "
                               << p.dev << ", cross-validated " << p.cross_validated << ", review's held-out "
                               << p.review_held_out << ")");
        CHECK((p.at_least ? value >= p.pin : value <= p.pin));
    }
    const auto by = nlohmann::json::parse(test::read_text(score_json))["by_source"];
    // regression pins: dev 0.982 / 0.99, cross-validated 0.971 / 0.965, review's held-out 0.858 / 0.853
    // (the review's figures are from before max_f0_deviation_st)
    CHECK(by["human"]["f1"].get<double>() >= 0.97);
    CHECK(by["degraded"]["f1"].get<double>() >= 0.97);
}

namespace {
// A pulse train at f0 through two second-order resonators (F1, F2 with 80/100 Hz bandwidths), the
// classic source-filter vowel with known formants.
std::vector<float> formant_vowel(double f1, double f2, double f0, double dur) {
    const auto n = static_cast<std::size_t>(dur * kRate);
    std::vector<float> src(n, 0.0f), y(n, 0.0f);
    for (double t = 0.0; t < dur; t += 1.0 / f0) src[std::min(n - 1, static_cast<std::size_t>(t * kRate))] = 1.0f;
    src = test::resonated(std::move(src), {{f1, 80.0}, {f2, 100.0}}, kRate);
    double peak = 0.0;
    for (float v : src) peak = std::max(peak, static_cast<double>(std::abs(v)));
    for (std::size_t i = 0; i < n; ++i) {
        const double ramp = std::min({1.0, static_cast<double>(i) / (0.02 * kRate), static_cast<double>(n - i) / (0.02 * kRate)});
        y[i] = static_cast<float>(0.3 * ramp * src[i] / peak);
    }
    return y;
}
}  // namespace

TEST_CASE("polynomial roots: LPC-like polynomials give back the roots they were built from", "[analysis]") {
    // Resonances as LPC gives them (conjugate pairs inside the unit circle, formant-like frequencies
    // and bandwidths at 8 kHz), real roots, a close pair and a repeated pair; order 2 to 16.
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> freq(100.0, 3900.0), bw(30.0, 900.0), real_root(-0.95, 0.95);
    for (int trial = 0; trial < 300; ++trial) {
        std::vector<std::complex<double>> truth;
        const int pairs = 1 + trial % 7, reals = trial % 3;
        for (int k = 0; k < pairs; ++k) {
            const double f = trial % 10 == 9 && k == 1 ? std::arg(truth[0]) * 8000.0 / (2 * std::numbers::pi) + (trial % 20 == 19 ? 0.0 : 20.0) : freq(rng);
            const std::complex<double> z = std::polar(std::exp(-std::numbers::pi * bw(rng) / 8000.0), 2 * std::numbers::pi * f / 8000.0);
            truth.push_back(z);
            truth.push_back(std::conj(z));
        }
        for (int k = 0; k < reals; ++k) truth.emplace_back(real_root(rng), 0.0);
        // Coefficients of prod (z - r), leading 1: real up to rounding.
        std::vector<std::complex<double>> c{1.0};
        for (const auto r : truth) {
            c.push_back(0.0);
            for (std::size_t i = c.size() - 1; i > 0; --i) c[i] -= r * c[i - 1];
        }
        std::vector<double> a;
        for (const auto v : c) a.push_back(v.real());
        std::vector<std::complex<double>> found = analysis::polynomial_roots(a);
        INFO("trial " << trial << " order " << truth.size());
        REQUIRE(found.size() == truth.size());
        // Each true root has a found root near it (a repeated root is only determined to ~sqrt(eps)).
        const double tol = trial % 20 == 19 ? 1e-6 : 1e-8;
        for (const auto r : truth) {
            double nearest = 1e9;
            for (const auto z : found) nearest = std::min(nearest, std::abs(z - r));
            CHECK(nearest < tol);
        }
    }
    CHECK(analysis::polynomial_roots({1.0}).empty());
    const auto linear = analysis::polynomial_roots({2.0, -1.0});  // 2z - 1
    REQUIRE(linear.size() == 1);
    CHECK(std::abs(linear[0] - 0.5) < 1e-15);
}

TEST_CASE("formants by LPC and the five vowel classes", "[analysis]") {
    struct Case { double f1, f2; const char* cls; };
    for (const Case c : {Case{750, 1250, "aa"}, Case{300, 2300, "I"}, Case{330, 850, "U"}, Case{520, 1900, "E"}, Case{540, 950, "O"}}) {
        for (double f0 : {110.0, 200.0}) {
            std::vector<float> x(static_cast<std::size_t>(0.3 * kRate), 0.0f);
            const auto v = formant_vowel(c.f1, c.f2, f0, 0.25);
            x.insert(x.end(), v.begin(), v.end());
            x.resize(x.size() + static_cast<std::size_t>(0.3 * kRate), 0.0f);
            const SpeechAnalysis s = analyse_speech(make_audio(x), AnalysisParams{});
            INFO("F1 " << c.f1 << " F2 " << c.f2 << " f0 " << f0);
            REQUIRE(s.vowels.size() == 1);
            REQUIRE(s.vowels[0].f1_hz);
            REQUIRE(s.vowels[0].f2_hz);
            CHECK(std::abs(*s.vowels[0].f1_hz / c.f1 - 1.0) < 0.25);  // LPC F1 is pulled to a harmonic at high f0
            CHECK(std::abs(*s.vowels[0].f2_hz / c.f2 - 1.0) < 0.15);
            CHECK(std::string(vowel_class(s.vowels[0])) == c.cls);
        }
    }
    CHECK(std::string(vowel_class(Vowel{})) == "");
}

TEST_CASE("the onset's F2 is measured only when asked for, and nothing else moves", "[analysis]") {
    // The lip sync's formant-transition cue reads onset_f2_hz; a tags-only analyze does not measure it
    // (three LPC frames a vowel, ~20 % of its CPU on 60 min: docs/performance.md).
    std::vector<float> x(static_cast<std::size_t>(0.3 * kRate), 0.0f);
    const auto v = formant_vowel(750, 1250, 120.0, 0.25);
    x.insert(x.end(), v.begin(), v.end());
    x.resize(x.size() + static_cast<std::size_t>(0.3 * kRate), 0.0f);
    AnalysisParams with, without;
    without.formants.onset_f2 = false;
    const SpeechAnalysis a = analyse_speech(make_audio(x), with), b = analyse_speech(make_audio(x), without);
    REQUIRE(a.vowels.size() == 1);
    REQUIRE(b.vowels.size() == 1);
    CHECK(a.vowels[0].onset_f2_hz);
    CHECK_FALSE(b.vowels[0].onset_f2_hz);
    CHECK(a.vowels[0].f2_hz == b.vowels[0].f2_hz);
    CHECK(export_tags(a, TagFormat::Json, "x.wav") == export_tags(b, TagFormat::Json, "x.wav"));
}

TEST_CASE("combined promoter: a louder, longer, higher vowel gets level 3 and the paper preset still counts", "[analysis]") {
    std::vector<Vowel> vs;
    for (int i = 0; i < 9; ++i) {
        Vowel v;
        v.onset_s = 0.3 * i;
        v.offset_s = v.onset_s + (i == 4 ? 0.2 : 0.08 + 0.005 * (i % 3));
        v.peak_s = v.onset_s + 0.04;
        v.intensity_db = i == 4 ? -10.0 : -20.0 - 0.5 * (i % 3);
        v.intensity_mean_db = v.intensity_db - 2.0;
        v.broadband_db = v.intensity_db + 4.0 + 0.3 * (i % 2);
        v.f0_max_hz = i == 4 ? 260.0 : 180.0 + 3.0 * (i % 3);
        v.hnr_db = 15.0 + (i % 3);
        vs.push_back(v);
    }
    auto a = vs;
    analysis::tag_prominence(a, ProminenceParams{});
    CHECK(a[4].prominence == 3);
    for (std::size_t i = 0; i < a.size(); ++i) CHECK((i == 4 || a[i].prominence_score < a[4].prominence_score));
    auto b = vs;
    analysis::tag_prominence(b, paper_analysis_params().prominence);
    CHECK(b[4].prominence == 3);
    CHECK(b[4].prominence_score == 0.0);
}

TEST_CASE("two scores: the rise over the previous vowel sets levels 0-2 and only the accent score gives 3", "[analysis]") {
    // Broadband levels go -30, -20, -10, -20, ... dB with one vowel far above all. Each -20 dB vowel
    // has the same accent score, but half of them rise from -30 and half fall from -10: the stress
    // score ranks the risers above the fallers. Only the outlier passes the accent threshold.
    const double pattern[] = {-30.0, -20.0, -10.0, -20.0};
    std::vector<Vowel> vs(17);
    for (std::size_t i = 0; i < vs.size(); ++i) {
        vs[i].onset_s = 0.3 * static_cast<double>(i), vs[i].offset_s = vs[i].onset_s + 0.1;
        vs[i].peak_s = vs[i].onset_s + 0.05;
        vs[i].intensity_db = vs[i].intensity_mean_db = -25.0;
        vs[i].broadband_db = i == 16 ? 10.0 : pattern[i % 4];
    }
    ProminenceParams p;
    auto a = vs;
    analysis::tag_prominence(a, p);
    CHECK(a[16].prominence == 3);
    for (std::size_t i = 0; i + 1 < a.size(); ++i) {
        INFO("vowel " << i << " score " << a[i].prominence_score);
        CHECK(a[i].prominence < 3);
        if (i % 4 == 1) CHECK(a[i].prominence > a[i + 2].prominence);  // riser above the faller two later
        if (i % 4 == 1) CHECK(a[i].prominence_score == a[i + 2].prominence_score);  // same accent score
    }
    // Without the stress-only terms both scores are one and the levels count the thresholds passed.
    p.previous_contrast_weight = p.nucleus_weight = p.emphasis_weight = 0.0;
    auto b = vs;
    analysis::tag_prominence(b, p);
    for (const Vowel& v : b) {
        const double s = v.prominence_score;
        CHECK(v.prominence == (s > p.level1_k) + (s > p.level2_k) + (s > p.level3_k));
    }
    CHECK(b[1].prominence == b[3].prominence);
}

TEST_CASE("broadband energy is the Hann-windowed vowel's energy with its DC offset removed", "[analysis]") {
    const double rate = 8000.0;
    std::vector<float> x(8000);
    for (std::size_t i = 0; i < x.size(); ++i)
        x[i] = static_cast<float>(0.3 + 0.1 * std::sin(2.0 * 3.14159265358979 * 440.0 * static_cast<double>(i) / rate));
    std::vector<Vowel> vs(2);
    vs[0].onset_s = 0.1, vs[0].offset_s = 0.3;
    vs[1].onset_s = 1.1, vs[1].offset_s = 1.2;  // after the end of the signal: nothing to measure
    analysis::measure_broadband(vs, x, rate, 1000.0);
    // A^2/2 power times the Hann window's energy (3/8 of the 0.2 s) = 0.005 * 0.075 FS^2 s.
    CHECK(vs[0].broadband_db == Approx(10.0 * std::log10(0.005 * 0.075)).margin(0.05));
    CHECK(vs[1].broadband_db == -150.0);
    CHECK_FALSE(vs[1].emphasis_db);
}

TEST_CASE("spectral emphasis is the vowel's energy above emphasis_hz relative to its whole band", "[analysis]") {
    // Three vowels of the same level: a 300 Hz tone, the same with a 2.5 kHz partial a quarter of its
    // amplitude, and a 2.5 kHz tone alone. Above 1 kHz the first has almost nothing (a 4th-order
    // high-pass 1.7 octaves below its edge: ~ -40 dB), the second 1/17 of its energy (-12.3 dB), the
    // third all of it (0 dB). The whole-band energy is the same for all three within 0.3 dB.
    const double rate = 8000.0, pi = 3.14159265358979;
    std::vector<float> x(24000);
    for (std::size_t i = 0; i < x.size(); ++i) {
        const double t = static_cast<double>(i) / rate;
        const double lo = std::sin(2.0 * pi * 300.0 * t), hi = std::sin(2.0 * pi * 2500.0 * t);
        x[i] = static_cast<float>(i < 8000 ? 0.1 * lo : i < 16000 ? 0.1 * (lo + 0.25 * hi) / std::sqrt(1.0625) : 0.1 * hi);
    }
    std::vector<Vowel> vs(3);
    for (std::size_t k = 0; k < 3; ++k) vs[k].onset_s = 0.3 + static_cast<double>(k), vs[k].offset_s = vs[k].onset_s + 0.2;
    analysis::measure_broadband(vs, x, rate, 1000.0);
    for (const Vowel& v : vs) REQUIRE(v.emphasis_db);
    CHECK(*vs[0].emphasis_db < -30.0);
    CHECK(*vs[1].emphasis_db == Approx(-10.0 * std::log10(17.0)).margin(0.5));
    CHECK(*vs[2].emphasis_db == Approx(0.0).margin(0.3));
    CHECK(vs[0].broadband_db == Approx(vs[2].broadband_db).margin(0.3));
    // An edge above 0.45 of the rate cannot be measured: no emphasis rather than a wrong one.
    analysis::measure_broadband(vs, x, rate, 3700.0);
    CHECK_FALSE(vs[0].emphasis_db);
    CHECK(vs[0].broadband_db == Approx(vs[2].broadband_db).margin(0.3));
}

TEST_CASE("nucleus energy covers the loud stretch around the vowel, up to the neighbouring vowels' peaks", "[analysis]") {
    // A 400 Hz tone at 0.1 FS from 0.2 to 0.5 s, 1e-4 FS (-60 dB under it) elsewhere. The vowel interval
    // is the middle 0.1 s only; its nucleus is the loud stretch: the 30 ms frames (10 ms hop) centred
    // 0.19 to 0.51 s (the outermost hold 5 ms of tone, -7.8 dB, within 10 dB of the top), i.e. the
    // samples from 0.185 to 0.515 s, about 10 log10(3.3) = 5.2 dB more energy than the vowel's own.
    const double rate = 8000.0, pi = 3.14159265358979;
    std::vector<float> x(8000);
    for (std::size_t i = 0; i < x.size(); ++i) {
        const double t = static_cast<double>(i) / rate;
        x[i] = static_cast<float>((t >= 0.2 && t < 0.5 ? 0.1 : 1e-4) * std::sin(2.0 * pi * 400.0 * t));
    }
    // broadband_db of an interval: the energy the nucleus must equal when it spans those samples.
    const auto energy_of = [&](double a, double b) {
        std::vector<Vowel> v(1);
        v[0].onset_s = a, v[0].offset_s = b;
        analysis::measure_broadband(v, x, rate, 0.0);
        return v[0].broadband_db;
    };
    std::vector<Vowel> vs(1);
    vs[0].onset_s = 0.3, vs[0].offset_s = 0.4, vs[0].peak_s = 0.35;
    analysis::measure_broadband(vs, x, rate, 1000.0);
    const EnvelopeParams frames;  // 10 ms hop, 30 ms window
    analysis::measure_nucleus(vs, 0, 1, x, rate, frames, 10.0);
    CHECK(vs[0].nucleus_db == Approx(energy_of(0.185, 0.515)).margin(1e-9));
    CHECK(vs[0].nucleus_db - vs[0].broadband_db > 4.0);
    CHECK(vs[0].nucleus_db - vs[0].broadband_db < 6.0);
    // A 70 dB drop takes in the quiet surroundings too: the whole second.
    auto wide = vs;
    analysis::measure_nucleus(wide, 0, 1, x, rate, frames, 70.0);
    CHECK(wide[0].nucleus_db == Approx(energy_of(0.0, 1.0)).margin(1e-9));
    // A neighbour whose peak is at 0.45 s stops it at the last frame before that peak (0.44 s).
    std::vector<Vowel> two(2);
    two[0] = vs[0];
    two[1].onset_s = 0.42, two[1].offset_s = 0.48, two[1].peak_s = 0.45;
    analysis::measure_nucleus(two, 0, 1, x, rate, frames, 10.0);
    CHECK(two[0].nucleus_db == Approx(energy_of(0.185, 0.445)).margin(1e-9));
    CHECK(two[0].nucleus_db < vs[0].nucleus_db - 0.5);
    // The span is kept (nucleus_onset_s / nucleus_offset_s, for the nucleus duration and F0).
    CHECK(vs[0].nucleus_onset_s == Approx(0.185).margin(1.0 / rate));
    CHECK(vs[0].nucleus_offset_s == Approx(0.515).margin(1.0 / rate));
    CHECK(two[0].nucleus_offset_s == Approx(0.445).margin(1.0 / rate));
    // Its F0 maximum: the largest voiced pitch frame whose centre is inside the span; none when unvoiced.
    analysis::PitchTrack pitch;
    pitch.f0_hz.step_s = 0.01;
    pitch.f0_hz.values.assign(100, 0.0f);
    for (std::size_t f = 0; f < 100; ++f) pitch.f0_hz.values[f] = static_cast<float>(100.0 + static_cast<double>(f));
    pitch.f0_hz.values[50] = 300.0f;  // 0.50 s: inside 0.185-0.515 s, not inside 0.185-0.445 s
    analysis::measure_nucleus_f0(two, pitch);
    REQUIRE(two[0].nucleus_f0_max_hz);
    CHECK(*two[0].nucleus_f0_max_hz == Approx(144.0));  // the frame at 0.44 s
    analysis::measure_nucleus_f0(vs, pitch);
    CHECK(*vs[0].nucleus_f0_max_hz == Approx(300.0));
    for (float& f : pitch.f0_hz.values) f = 0.0f;
    analysis::measure_nucleus_f0(vs, pitch);
    CHECK_FALSE(vs[0].nucleus_f0_max_hz);
}

TEST_CASE("accent-score options: nucleus energy, nucleus duration and F0 above the declination line", "[analysis]") {
    // Twelve vowels alike in every default feature, in one tone unit, their F0 minima falling 1 semitone
    // per vowel (declination); nucleus level, nucleus length and F0 peak above the minimum alternate a
    // little between odd and even vowels (a spread at rounding level would count as none). Every third
    // vowel is marked by a much louder nucleus, a longer nucleus or a higher F0 peak over its nucleus.
    // Each option (off by default, cross-validated: docs/analysis.md) raises the accent score of the
    // vowels it marks above all others; off, the accent scores are all alike.
    std::vector<Vowel> vs(12);
    for (std::size_t i = 0; i < vs.size(); ++i) {
        const double odd = static_cast<double>(i % 2);
        vs[i].onset_s = 0.3 * static_cast<double>(i), vs[i].offset_s = vs[i].onset_s + 0.1;
        vs[i].peak_s = vs[i].onset_s + 0.05;
        vs[i].nucleus_onset_s = vs[i].onset_s - 0.02, vs[i].nucleus_offset_s = vs[i].offset_s + 0.02 + 0.01 * odd;
        vs[i].intensity_db = vs[i].intensity_mean_db = -25.0;
        vs[i].broadband_db = -20.0;
        vs[i].nucleus_db = -20.0 + 0.5 * odd;
        const double lo = 200.0 * std::exp2(-static_cast<double>(i) / 12.0);
        vs[i].f0_min_hz = lo;
        vs[i].f0_max_hz = vs[i].nucleus_f0_max_hz = lo * std::exp2((1.5 + odd) / 12.0);
    }
    for (int option = 0; option < 3; ++option) {
        INFO("option " << option);
        auto marked = vs;
        for (std::size_t i = 0; i < marked.size(); i += 3) {
            if (option == 0) marked[i].nucleus_db = -14.0;
            if (option == 1) marked[i].nucleus_offset_s += 0.1;
            if (option == 2) marked[i].nucleus_f0_max_hz = *marked[i].f0_min_hz * std::exp2(6.0 / 12.0);
        }
        ProminenceParams off;
        off.pitch_weight = 0.0;  // the default pitch feature (F0 max of the vowel) is not marked
        ProminenceParams on = off;
        if (option == 0) on.nucleus_accent_weight = 2.0;
        if (option == 1) on.nucleus_duration = true, on.duration_weight = 2.0;
        if (option == 2) on.pitch_declination = true, on.pitch_weight = 2.0;
        auto a = marked, b = marked;
        analysis::tag_prominence(a, on);
        analysis::tag_prominence(b, off);
        double lowest_marked = 1e9, highest_other = -1e9;
        for (std::size_t i = 0; i < a.size(); ++i) {
            INFO("vowel " << i << " on " << a[i].prominence_score << " off " << b[i].prominence_score);
            CHECK(b[i].prominence_score == Approx(b[0].prominence_score).margin(1e-9));
            if (i % 3 == 0) lowest_marked = std::min(lowest_marked, a[i].prominence_score);
            else highest_other = std::max(highest_other, a[i].prominence_score);
        }
        CHECK(lowest_marked > highest_other + 0.3);
    }
    // The declination line removes the fall: with F0 peaks a constant 2 semitones above the falling
    // minima, F0 above the line is the same for every vowel (no promotion), while F0 against the
    // neighbours (the default pitch feature) favours the early vowels.
    auto flat = vs;
    for (Vowel& v : flat) v.f0_max_hz = v.nucleus_f0_max_hz = *v.f0_min_hz * std::exp2(2.0 / 12.0);
    ProminenceParams decl;
    decl.pitch_declination = true;
    decl.pitch_weight = 2.0;
    auto c = flat;
    analysis::tag_prominence(c, decl);
    for (const Vowel& v : c) CHECK(v.prominence_score == Approx(c[0].prominence_score).margin(1e-9));
    ProminenceParams nb;
    nb.pitch_weight = 2.0;
    auto d = flat;
    analysis::tag_prominence(d, nb);
    CHECK(d[1].prominence_score > d[10].prominence_score + 0.1);
}

TEST_CASE("stress-score features: nucleus energy and spectral emphasis order levels 0-2, not the accent score", "[analysis]") {
    // Twelve vowels alike in every accent feature; every third has a louder nucleus (or more emphasis).
    // With the feature's weight those vowels get a higher level than the others, the accent score
    // (prominence_score) stays the same for all, and none reaches level 3; with the weight 0 all levels are equal.
    std::vector<Vowel> vs(12);
    for (std::size_t i = 0; i < vs.size(); ++i) {
        vs[i].onset_s = 0.3 * static_cast<double>(i), vs[i].offset_s = vs[i].onset_s + 0.1;
        vs[i].peak_s = vs[i].onset_s + 0.05;
        vs[i].intensity_db = vs[i].intensity_mean_db = -25.0;
        vs[i].broadband_db = -20.0;
        vs[i].nucleus_db = -20.0;
        vs[i].emphasis_db = -12.0;
    }
    for (const bool nucleus : {true, false}) {
        INFO((nucleus ? "nucleus" : "emphasis"));
        auto marked = vs;
        for (std::size_t i = 0; i < marked.size(); i += 3) {
            if (nucleus) marked[i].nucleus_db = -14.0;
            else marked[i].emphasis_db = -6.0;
        }
        ProminenceParams p;
        p.previous_contrast_weight = 0.0;
        p.nucleus_weight = nucleus ? 2.0 : 0.0;  // stress score 2 z / (4.75 + 2): ~0.6 for the marked, 0 for the rest
        p.emphasis_weight = nucleus ? 0.0 : 2.0;
        auto a = marked;
        analysis::tag_prominence(a, p);
        for (std::size_t i = 0; i < a.size(); ++i) {
            INFO("vowel " << i);
            CHECK(a[i].prominence < 3);
            CHECK(a[i].prominence_score == a[0].prominence_score);
            if (i % 3 != 0) CHECK(a[i].prominence < a[0].prominence);
        }
        p.nucleus_weight = p.emphasis_weight = 0.0;
        auto b = marked;
        analysis::tag_prominence(b, p);
        for (const Vowel& v : b) CHECK(v.prominence == b[0].prominence);
    }
}

TEST_CASE("combined promoter: a vowel louder than the next one is promoted by next_contrast", "[analysis]") {
    std::vector<Vowel> vs(8);
    for (int i = 0; i < 8; ++i) {
        vs[i].onset_s = 0.3 * i, vs[i].offset_s = vs[i].onset_s + 0.1, vs[i].peak_s = vs[i].onset_s + 0.05;
        // a rising staircase then one step down after vowel 5: only vowel 5 stands above its successor
        vs[i].intensity_mean_db = i <= 5 ? -30.0 + i : -40.0;
    }
    ProminenceParams only_next;
    only_next.intensity_weight = only_next.intensity_mean_weight = only_next.broadband_weight = 0.0;
    only_next.duration_weight = only_next.pitch_weight = only_next.voice_weight = 0.0;
    only_next.next_contrast_weight = 1.0;
    analysis::tag_prominence(vs, only_next);
    for (int i = 0; i < 8; ++i) CHECK((i == 5 || vs[i].prominence_score < vs[5].prominence_score));
    CHECK(vs[5].prominence == 3);
    CHECK(vs[7].prominence_score == Approx(0.0).margin(1e-12));  // no successor: missing, the centre
}

TEST_CASE("same audio at other rates and bit depths gives the same vowels", "[analysis]") {
    PROMANIM_REQUIRE_TOOL("sox");
    test::TempDir tmp("analysis-rates");
    const auto src = tmp / "src.wav";
    test::write_wav_pcm16(src, three_vowels(150.0), kRate);
    const SpeechAnalysis ref = analyse_speech(decode_audio(src, DecodeParams{}), AnalysisParams{});
    REQUIRE(ref.vowels.size() == 3);
    const std::vector<std::vector<std::string>> variants = {
        {"-r", "8000"}, {"-r", "44100", "-b", "24"}, {"-r", "48000"}, {"-r", "96000", "-b", "24"}, {"-b", "24"}};
    for (const auto& opts : variants) {
        const auto out = tmp / ("v" + opts[1] + (opts.size() > 2 ? "_24" : "") + ".wav");
        std::vector<std::string> cmd = {"sox", src.string()};
        for (std::size_t i = 0; i < opts.size(); i += 2) {
            if (opts[i] == "-b") { cmd.push_back("-b"); cmd.push_back(opts[i + 1]); }
        }
        cmd.push_back(out.string());
        for (std::size_t i = 0; i < opts.size(); i += 2)
            if (opts[i] == "-r") { cmd.push_back("rate"); cmd.push_back(opts[i + 1]); }
        REQUIRE(test::run_program(cmd).exit_code == 0);
        const SpeechAnalysis s = analyse_speech(decode_audio(out, DecodeParams{}), AnalysisParams{});
        INFO(out.filename().string());
        REQUIRE(s.vowels.size() == ref.vowels.size());
        for (std::size_t i = 0; i < s.vowels.size(); ++i) {
            CHECK(std::abs(s.vowels[i].onset_s - ref.vowels[i].onset_s) < 0.01);
            CHECK(std::abs(s.vowels[i].offset_s - ref.vowels[i].offset_s) < 0.015);
            REQUIRE(s.vowels[i].f0_mean_hz);
            CHECK(std::abs(*s.vowels[i].f0_mean_hz / *ref.vowels[i].f0_mean_hz - 1.0) < 0.01);
            CHECK(std::abs(s.vowels[i].intensity_db - ref.vowels[i].intensity_db) < 1.0);
        }
    }
}

TEST_CASE("Praat as an oracle for pitch and intensity", "[analysis]") {
    PROMANIM_REQUIRE_TOOL("praat");
    test::TempDir tmp("analysis-praat");
    const auto wav = tmp / "x.wav";
    std::vector<float> x = three_vowels(140.0);
    test::write_wav_pcm16(wav, x, kRate);
    const auto script = tmp / "oracle.praat";
    // Mean F0 over each vowel (To Pitch ac, 75-600 Hz) and the time of the intensity maximum.
    test::write_text(script,
                     "form args\n  sentence wav\nendform\n"
                     "s = Read from file: wav$\np = To Pitch: 0, 75, 600\n"
                     "selectObject: s\ni = To Intensity: 100, 0, \"yes\"\n"
                     "selectObject: p\nf1 = Get mean: 0.30, 0.45, \"Hertz\"\nf2 = Get mean: 0.80, 1.00, \"Hertz\"\n"
                     "f3 = Get mean: 1.40, 1.52, \"Hertz\"\n"
                     "selectObject: i\nt1 = Get time of maximum: 0.25, 0.55, \"Parabolic\"\n"
                     "t2 = Get time of maximum: 0.75, 1.10, \"Parabolic\"\nt3 = Get time of maximum: 1.35, 1.60, \"Parabolic\"\n"
                     "writeInfoLine: f1, \" \", f2, \" \", f3, \" \", t1, \" \", t2, \" \", t3\n");
    const auto r = test::run_program({"praat", "--run", script.string(), wav.string()});
    REQUIRE(r.exit_code == 0);
    std::istringstream in(r.out);
    double f[3], t[3];
    in >> f[0] >> f[1] >> f[2] >> t[0] >> t[1] >> t[2];
    REQUIRE(in);
    const SpeechAnalysis s = analyse_speech(make_audio(x), AnalysisParams{});
    REQUIRE(s.vowels.size() == 3);
    const double on[3] = {0.30, 0.80, 1.40}, off[3] = {0.45, 1.00, 1.52};
    for (int k = 0; k < 3; ++k) {
        double sum = 0.0;
        int n = 0;
        for (std::size_t i = 0; i < s.f0_hz.values.size(); ++i) {
            const double tt = s.f0_hz.time_at(i);
            if (tt >= on[k] && tt <= off[k] && s.f0_hz.values[i] > 0.0f) sum += s.f0_hz.values[i], ++n;
        }
        REQUIRE(n > 0);
        CHECK(1200.0 * std::abs(std::log2(sum / n / f[k])) < 10.0);  // cents
        CHECK(std::abs(s.vowels[k].peak_s - t[k]) < 0.03);           // intensity maximum
    }
}

TEST_CASE("band levels: each band hears its own frequencies, frame by frame on the rms_db grid", "[analysis]") {
    // Tones at 200 Hz (low band), 1000 Hz (mid), 2500 Hz (upper and high), each 0.3 s, then 0.3 s of
    // silence: the band that holds the tone is the loudest by a wide margin, and silence is at the floor.
    std::vector<float> x;
    for (double f : {200.0, 1000.0, 2500.0})
        for (int i = 0; i < static_cast<int>(0.3 * kRate); ++i) x.push_back(static_cast<float>(0.3 * std::sin(2 * std::numbers::pi * f * i / kRate)));
    x.resize(x.size() + static_cast<std::size_t>(0.3 * kRate), 0.0f);
    const SpeechAnalysis s = analyse_speech(make_audio(x), AnalysisParams{});
    const BandLevels& b = s.bands;
    REQUIRE(b.low_db.values.size() == s.rms_db.values.size());
    REQUIRE(b.high_db.values.size() == s.rms_db.values.size());
    auto at = [](const Contour& c, double t) { return c.values[static_cast<std::size_t>(std::llround(t / c.step_s))]; };
    // Mid-tone frames, away from the filters' ringing at the edges.
    CHECK(at(b.low_db, 0.15) > at(b.mid_db, 0.15) + 30.0f);
    CHECK(at(b.low_db, 0.15) > at(b.upper_db, 0.15) + 30.0f);
    CHECK(at(b.mid_db, 0.45) > at(b.low_db, 0.45) + 20.0f);
    CHECK(at(b.mid_db, 0.45) > at(b.upper_db, 0.45) + 20.0f);
    CHECK(at(b.upper_db, 0.75) > at(b.mid_db, 0.75) + 20.0f);
    CHECK(at(b.high_db, 0.75) > at(b.mid_db, 0.75) + 20.0f);
    // A band holding a 0.3-amplitude sine gives its power, 10 log10(0.045) = -13.5 dBFS, less the
    // Butterworth gains: 200 Hz in the low band -0.6 dB; 1 kHz in the narrow mid band -4.4 dB (two
    // second-order sections at 700 Hz and two at 1300 Hz, each |H| = 1/sqrt(1 + (fc/f or f/fc)^4)).
    CHECK(at(b.low_db, 0.15) == Approx(-14.1).margin(1.0));
    CHECK(at(b.mid_db, 0.45) == Approx(-17.9).margin(1.0));
    for (const Contour* c : {&b.low_db, &b.mid_db, &b.upper_db, &b.high_db}) CHECK(at(*c, 1.1) <= -100.0f);
}

TEST_CASE("per_locution_group: each group's features are z-scored against that group only", "[analysis]") {
    // Two locution groups of 9 vowels: the second is 12 dB louder throughout, and each has one vowel
    // 6 dB above the rest of its group. Against the whole file every vowel of the loud group is far
    // above the centre; per group only the two stand-outs are, with the same score.
    std::vector<Vowel> vs(18);
    for (std::size_t i = 0; i < vs.size(); ++i) {
        const bool loud = i >= 9;
        vs[i].onset_s = 0.3 * static_cast<double>(i), vs[i].offset_s = vs[i].onset_s + 0.1;
        vs[i].peak_s = vs[i].onset_s + 0.05;
        vs[i].intensity_db = vs[i].intensity_mean_db = -25.0;
        vs[i].broadband_db = (loud ? -8.0 : -20.0) + (i % 9 == 4 ? 6.0 : 0.3 * static_cast<double>(i % 2));
        vs[i].locution_group = loud ? 1 : 0;
    }
    ProminenceParams p;
    p.next_contrast_weight = p.duration_weight = p.pitch_weight = p.previous_contrast_weight = 0.0;
    auto whole = vs;
    analysis::tag_prominence(whole, p);
    CHECK(whole[11].prominence > whole[2].prominence);  // ordinary vowels: the loud group's rank higher
    CHECK(whole[11].prominence_score > whole[4].prominence_score);  // even above the quiet group's stand-out
    p.per_locution_group = true;
    auto grouped = vs;
    analysis::tag_prominence(grouped, p);
    for (std::size_t i = 0; i < grouped.size(); ++i) {
        INFO("vowel " << i << " score " << grouped[i].prominence_score);
        CHECK((grouped[i].prominence == 3) == (i % 9 == 4));
    }
    CHECK(grouped[4].prominence_score == Approx(grouped[13].prominence_score));
    // One group: the same as the whole file, to the bit.
    for (Vowel& v : vs) v.locution_group = 0;
    auto one = vs, file = vs;
    analysis::tag_prominence(one, p);
    p.per_locution_group = false;
    analysis::tag_prominence(file, p);
    for (std::size_t i = 0; i < vs.size(); ++i) CHECK(one[i].prominence_score == file[i].prominence_score);
}

TEST_CASE("the analysis is the same on one thread and on several", "[analysis]") {
    // Four copies of the example (3.4 min, over 600 vowels): enough for the decimation and the per-vowel
    // measures (at least 256 vowels a range) to be cut into ranges on every thread count below.
    const Audio once = decode_audio(test::example_speech(), DecodeParams{});
    Audio audio = once;
    for (int copy = 1; copy < 4; ++copy) audio.samples.insert(audio.samples.end(), once.samples.begin(), once.samples.end());
    const SpeechAnalysis one = analyse_speech(audio, AnalysisParams{}, 1);
    REQUIRE(one.vowels.size() >= 512);
    const std::string expected = export_tags(one, TagFormat::Json, "speech.wav");
    for (unsigned threads : {2u, 3u, 8u}) {
        INFO(threads << " threads");
        const SpeechAnalysis many = analyse_speech(audio, AnalysisParams{}, threads);
        CHECK(export_tags(many, TagFormat::Json, "speech.wav") == expected);
        // What the tags leave out: the whole-file contours, to the bit.
        CHECK(many.rms_db.values == one.rms_db.values);
        CHECK(many.intensity_db.values == one.intensity_db.values);
        CHECK(many.f0_hz.values == one.f0_hz.values);
        CHECK(many.bands.low_db.values == one.bands.low_db.values);
        CHECK(many.bands.high_db.values == one.bands.high_db.values);
    }
}

TEST_CASE("the pitch track is the same bits with helpers taking frames from the end", "[analysis]") {
    const Audio audio = decode_audio(test::example_speech(), DecodeParams{});
    const std::vector<float> x = analysis::decimate(audio.samples, 2);
    const PitchParams p;
    const analysis::PitchTrack alone = analysis::track_pitch(x, audio.sample_rate_hz / 2.0, p);
    REQUIRE(alone.f0_hz.values.size() > 1000);  // many chunks of 128 frames
    for (int helpers : {1, 3}) {
        INFO(helpers << " helpers, started before the tracker");
        analysis::PitchHelp help;
        std::vector<std::thread> pool;
        for (int h = 0; h < helpers; ++h) pool.emplace_back([&] { help.help(); });
        const analysis::PitchTrack shared = analysis::track_pitch(x, audio.sample_rate_hz / 2.0, p, &help);
        for (std::thread& t : pool) t.join();
        CHECK(shared.f0_hz.values == alone.f0_hz.values);
        CHECK(shared.strength == alone.strength);
        help.help();  // after the tracker: returns at once
    }
    // A signal of one chunk, and none: the helpers return when the tracker does.
    for (std::size_t n : {std::size_t{800}, std::size_t{0}}) {
        const std::vector<float> part(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n));
        analysis::PitchHelp help;
        std::thread helper([&] { help.help(); });
        const analysis::PitchTrack shared = analysis::track_pitch(part, audio.sample_rate_hz / 2.0, p, &help);
        helper.join();
        CHECK(shared.f0_hz.values == analysis::track_pitch(part, audio.sample_rate_hz / 2.0, p).f0_hz.values);
    }
}

TEST_CASE("the tags JSON is the same bytes formatted on one thread and on several", "[analysis]") {
    const SpeechAnalysis one = analyse_speech(decode_audio(test::example_speech(), DecodeParams{}), AnalysisParams{}, 1);
    REQUIRE(!one.vowels.empty());
    SpeechAnalysis many = one;  // enough vowels for several ranges of 1024
    while (many.vowels.size() < 5000) many.vowels.insert(many.vowels.end(), one.vowels.begin(), one.vowels.end());
    const std::string expected = export_tags(many, TagFormat::Json, "speech.wav", 1);
    CHECK(expected.find("\"index\": 4999,") != std::string::npos);
    for (unsigned threads : {2u, 3u, 7u}) {
        INFO(threads << " threads");
        CHECK(export_tags(many, TagFormat::Json, "speech.wav", threads) == expected);
    }
}
