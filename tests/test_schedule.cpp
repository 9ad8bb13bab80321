// Scheduler: lip sync from the amplitude envelope (section 5.4) and spontaneous blinks (section 5.2).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/random.hpp"
#include "promanim/analysis.hpp"
#include "promanim/profile.hpp"
#include "promanim/rig.hpp"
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
        if (c.set != "head") continue;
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
        if (arm.set != "arms") continue;
        scratches += arm.clip == "arms_head_scratch";
        for (const ClipEvent& head : clips) {
            if (head.set != "head" || head.end_s <= arm.start_s || head.start_s >= arm.end_s) continue;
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
        const auto count = [&](const char* set) {
            return static_cast<double>(std::count_if(clips.begin(), clips.end(), [&](const ClipEvent& c) { return c.set == set; }));
        };
        const double n = static_cast<double>(a.vowels.size());
        INFO("frequency " << f << ": body " << count("body") << " legs " << count("legs") << " of " << n << " vowels");
        CHECK(count("body") == Approx(f * n).epsilon(0.10));
        CHECK(count("legs") == Approx(f / 2 * n).epsilon(0.10));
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
        if (c.set != "arms") continue;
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
    const Schedule s1 = schedule_behaviour(a, bundled(), p, 4);
    GazePoint extra;
    extra.node = "Hand_L";
    p.gaze.points.push_back(extra);
    const Schedule s2 = schedule_behaviour(a, bundled(), p, 4);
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
    Schedule s = schedule_behaviour(a, bundled(), p, 8);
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

    // Closed (below 5 % of the range) inside pauses, away from the 50 ms the smoothed jaw takes to
    // close and open at their edges.
    std::size_t inside = 0, closed = 0;
    for (const auto& [start, end] : pauses)
        for (double x = start + 0.05; x < end - 0.05; x += 0.01) {
            ++inside;
            closed += jaw.sample(x) < 0.05f;
        }
    INFO(closed << " of " << inside << " pause frames closed");
    CHECK(static_cast<double>(closed) >= 0.95 * static_cast<double>(inside));

    // Correlation with the linear RMS envelope over the whole file.
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    const auto n = static_cast<double>(jaw.values.size());
    for (std::size_t i = 0; i < jaw.values.size(); ++i) {
        const double x = std::pow(10.0, analysis.rms_db.values[i] / 20.0), y = jaw.values[i];
        sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y;
    }
    const double r = (n * sxy - sx * sy) / std::sqrt((n * sxx - sx * sx) * (n * syy - sy * sy));
    INFO("correlation " << r);
    CHECK(r >= 0.8);
}

TEST_CASE("rigs without head clips get procedural nods tilts and turns in the character's frame", "[schedule]") {
    Rig rig = bundled();
    Profile p = load_profile(test::bundled_profile());
    CHECK_FALSE(add_procedural_head(rig, p.gestures, p.gaze.forward));  // the profile lists head clips
    p.gestures.head.clips.clear();
    p.gestures.head.nodes.clear();
    p.gestures.procedural_head.node = "Head";
    REQUIRE(add_procedural_head(rig, p.gestures, p.gaze.forward));
    CHECK(p.gestures.head.clips.size() == 5);
    CHECK(p.gestures.head.nodes == std::vector<std::string>{"Head"});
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
