// Scheduler: lip sync from the amplitude envelope (section 5.4) and spontaneous blinks (section 5.2).
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "promanim/analysis.hpp"
#include "promanim/schedule.hpp"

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

}  // namespace

TEST_CASE("the jaw opens on sound and is exactly closed in silence", "[schedule]") {
    const Audio a = bursts(0.3, 0.5, 4);
    const Contour jaw = schedule_jaw(analyse(a), LipSyncParams{});
    REQUIRE_FALSE(jaw.values.empty());
    for (int b = 0; b < 4; ++b) {
        const double start = 0.5 + b * 0.8;
        INFO("burst " << b);
        CHECK(jaw.sample(start + 0.15) > 0.8f);   // mid-burst: wide open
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
    const double minutes = 30.0;
    for (BlinkInterval mode : {BlinkInterval::IType, BlinkInterval::Normal, BlinkInterval::JType}) {
        BlinkParams p;
        p.interval = mode;
        const auto blinks = schedule_blinks(minutes * 60.0, p, 42);
        const double rate = static_cast<double>(blinks.size()) / minutes;
        INFO("mode " << static_cast<int>(mode) << " rate " << rate);
        CHECK(rate == Approx(21.5).epsilon(0.08));
        for (std::size_t i = 0; i < blinks.size(); ++i) {
            CHECK(blinks[i].close_s + blinks[i].open_s == Approx(0.5));
            CHECK(blinks[i].close_s < blinks[i].open_s);  // fast close, slow open
            if (i > 0) CHECK(blinks[i].start_s >= blinks[i - 1].start_s + 0.5);
        }
        CHECK(blinks.back().start_s + 0.5 <= minutes * 60.0);
    }
}

TEST_CASE("itype intervals stay between one blink and twice the mean; jtype is skewed", "[schedule]") {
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
