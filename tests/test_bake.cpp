// Baker: frames cover the audio, channels follow the controllers, and key reduction keeps every peak
// within tolerance.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/gtc/quaternion.hpp>

#include <nlohmann/json.hpp>

#include "promanim/bake.hpp"
#include "promanim/motion.hpp"
#include "promanim/profile.hpp"
#include "promanim/rig_map.hpp"
#include "promanim/schedule.hpp"
#include "test_support.hpp"

using namespace promanim;

namespace {

Track scalar_weights(const std::vector<float>& values) {
    Track t;
    t.node = 0;
    t.path = TrackPath::Weights;
    t.components = 1;
    for (std::size_t i = 0; i < values.size(); ++i) t.frames.push_back(static_cast<std::int32_t>(i));
    t.values = values;
    return t;
}

float interpolate(const Track& t, std::int32_t frame, std::size_t c) {
    for (std::size_t k = 0; k + 1 < t.frames.size(); ++k) {
        if (frame >= t.frames[k] && frame <= t.frames[k + 1]) {
            const float u = float(frame - t.frames[k]) / float(t.frames[k + 1] - t.frames[k]);
            return t.values[k * t.components + c] + u * (t.values[(k + 1) * t.components + c] - t.values[k * t.components + c]);
        }
    }
    return t.values.back();
}

}  // namespace

TEST_CASE("key reduction keeps every local extremum and stays within tolerance", "[bake]") {
    std::vector<float> v;
    for (int f = 0; f <= 300; ++f) {
        const double t = f / 30.0;
        v.push_back(static_cast<float>(0.5 + 0.4 * std::sin(2 * std::numbers::pi * 0.7 * t) * std::sin(2 * std::numbers::pi * 0.13 * t)));
    }
    Tracks tracks;
    tracks.last_frame = 300;
    tracks.tracks.push_back(scalar_weights(v));
    const Track dense = tracks.tracks[0];
    ReduceParams p;
    p.weight_tolerance = 0.01;
    const ReduceStats stats = reduce_keys(tracks, p);
    const Track& reduced = tracks.tracks[0];
    CHECK(stats.keys_before == 301);
    CHECK(stats.keys_after < 100);
    CHECK(validate(tracks).empty());
    for (std::int32_t f = 1; f < 300; ++f) {
        const float a = dense.values[f - 1], b = dense.values[f], c = dense.values[f + 1];
        if ((b > a && b > c) || (b < a && b < c)) {
            INFO("extremum at frame " << f);
            CHECK(std::find(reduced.frames.begin(), reduced.frames.end(), f) != reduced.frames.end());
        }
        CHECK(std::abs(interpolate(reduced, f, 0) - b) <= 0.01f + 1e-6f);
    }
}

TEST_CASE("plateaus keep both ends so a closed jaw stays closed", "[bake]") {
    std::vector<float> v(100, 0.0f);
    for (int f = 40; f < 60; ++f) v[static_cast<std::size_t>(f)] = 0.05f * static_cast<float>(f - 40);
    Tracks tracks;
    tracks.last_frame = 99;
    tracks.tracks.push_back(scalar_weights(v));
    reduce_keys(tracks, ReduceParams{});
    for (std::int32_t f = 0; f <= 40; ++f) CHECK(interpolate(tracks.tracks[0], f, 0) == 0.0f);
}

TEST_CASE("rotation reduction measures the slerp angle", "[bake]") {
    Track t;
    t.node = 0;
    t.path = TrackPath::Rotation;
    t.components = 4;
    for (int f = 0; f <= 60; ++f) {
        // A constant-speed turn is exactly reproduced by slerp between its ends.
        const glm::quat q = glm::angleAxis(glm::radians(float(f)), glm::vec3(0, 1, 0));
        t.frames.push_back(f);
        t.values.insert(t.values.end(), {q.x, q.y, q.z, q.w});
    }
    Tracks tracks;
    tracks.last_frame = 60;
    tracks.tracks.push_back(t);
    reduce_keys(tracks, ReduceParams{});
    CHECK(tracks.tracks[0].frames == std::vector<std::int32_t>{0, 60});
}

TEST_CASE("baking covers the whole audio and maps controllers onto their bounds", "[bake]") {
    const RigDocument doc = read_rig(test::bundled_rig(), RigLimits{});
    Profile profile = parse_profile(R"({"controllers": {
        "jaw": {"morph": "jawOpen", "min": 0.1, "max": 0.6},
        "blink_left": {"node": "Head", "channel": "rotation", "axis": [1, 0, 0], "min": 0, "max": 90}}})",
                                    "p.json");
    Schedule s;
    s.duration_s = 2.01;
    s.jaw_open.step_s = 0.01;
    s.jaw_open.values.assign(202, 1.0f);
    s.blinks = {{1.0, 0.15, 0.35}};
    Tracks tracks = bake(s, doc.rig(), bake_params(profile));
    CHECK(tracks.last_frame == 61);  // ceil(2.01 * 30): the last frame is at or after the end
    CHECK(validate(tracks).empty());
    REQUIRE(tracks.tracks.size() == 2);  // the face mesh's weights and the head rotation

    const auto users = doc.rig().morph_target_users("jawOpen");
    REQUIRE(users.size() == 1);
    const Track* weights = nullptr;
    const Track* rotation = nullptr;
    for (const Track& t : tracks.tracks) (t.path == TrackPath::Weights ? weights : rotation) = &t;
    REQUIRE(weights);
    REQUIRE(rotation);
    CHECK(weights->node == users[0].first);
    CHECK(weights->values[users[0].second] == Approx(0.6f));  // jaw value 1 maps to max
    // At the blink's apex (1.15 s, frame 34.5) the head is turned by nearly 90 degrees.
    const Rig& rig = doc.rig();
    const glm::quat rest = rig.nodes[static_cast<std::size_t>(rig.find_node("Head"))].rotation;
    const float* q = &rotation->values[4 * 34];
    const float angle = glm::degrees(glm::angle(glm::inverse(rest) * glm::quat(q[3], q[0], q[1], q[2])));
    CHECK(angle > 80.0f);
    const float* q0 = &rotation->values[0];
    CHECK(glm::angle(glm::inverse(rest) * glm::quat(q0[3], q0[0], q0[1], q0[2])) == Approx(0.0f).margin(1e-3));
}

TEST_CASE("shut lips hide the other mouth shapes: a vowel anticipated into a closure does not part them", "[bake]") {
    // A /p b m/ closure (PP, shut from 1.05 to 1.25 s) and the next vowel's rounded shape (O) fading in
    // from 1.1 s, as the scheduler anticipates it. O's weight is scaled by what the closure leaves open.
    const RigDocument doc = read_rig(test::bundled_rig(), RigLimits{});
    const Profile profile = parse_profile(R"({"controllers": {"viseme_O": {"morph": "viseme_O", "max": 1}}})", "p.json");
    Schedule s;
    s.duration_s = 2.0;
    MouthEvent closure;
    closure.shape = "PP";
    closure.start_s = 0.95, closure.peak_s = 1.05, closure.release_s = 1.25, closure.end_s = 1.35;
    MouthEvent vowel;
    vowel.shape = "O";
    vowel.start_s = 1.1, vowel.peak_s = 1.4, vowel.release_s = 1.5, vowel.end_s = 1.7;
    s.mouth = {closure, vowel};
    const Tracks tracks = bake(s, doc.rig(), bake_params(profile));
    const auto users = doc.rig().morph_target_users("viseme_O");
    REQUIRE(users.size() == 1);
    const Track* weights = nullptr;
    for (const Track& t : tracks.tracks)
        if (t.path == TrackPath::Weights && t.node == users[0].first) weights = &t;
    REQUIRE(weights);
    const auto o_at = [&](std::int32_t frame) { return interpolate(*weights, frame, users[0].second); };
    // 30 fps: frames 35-37 (1.167-1.233 s) are inside the shut stretch, where O has begun (weight > 0
    // without the closure) but must not show.
    for (std::int32_t f = 35; f <= 37; ++f) CHECK(o_at(f) == Approx(0.0f).margin(1e-4));
    // Opening (1.25-1.35 s) the shape comes back in proportion; after the closure it is O's own envelope.
    CHECK(o_at(39) > 0.0f);
    CHECK(o_at(42) == Approx(1.0f).margin(1e-3));  // 1.4 s: O's peak, the closure over
}

TEST_CASE("the tracks' invariant check catches what glTF forbids", "[bake]") {
    Tracks tracks;
    tracks.last_frame = 2;
    Track t;
    t.node = 0;
    t.path = TrackPath::Rotation;
    t.components = 4;
    t.frames = {0, 2, 2};
    t.values = {0, 0, 0, 1, 0, 0, 0, -1, 0, 0, 0, 2};
    tracks.tracks.push_back(t);
    tracks.tracks.push_back(scalar_weights({0.0f, 1.5f, 0.0f}));
    const auto problems = validate(tracks);
    auto mentions = [&](const std::string& what) {
        return std::any_of(problems.begin(), problems.end(), [&](const std::string& p) { return p.find(what) != std::string::npos; });
    };
    CHECK(mentions("not strictly increasing"));
    CHECK(mentions("flips quaternion sign"));
    CHECK(mentions("quaternion length"));
    CHECK(mentions("outside [0, 1]"));
}

namespace {

// Rotation of `node` at each frame 0..last_frame of baked (unreduced) tracks; the rest pose where the
// node has no rotation track.
std::vector<glm::quat> rotation_curve(const Tracks& tracks, const Rig& rig, int node) {
    const glm::quat rest = rig.nodes[static_cast<std::size_t>(node)].rotation;
    std::vector<glm::quat> curve(static_cast<std::size_t>(tracks.last_frame) + 1, rest);
    for (const Track& t : tracks.tracks) {
        if (t.node != node || t.path != TrackPath::Rotation) continue;
        for (std::size_t k = 0; k < t.frames.size(); ++k) {
            const float* q = &t.values[4 * k];
            curve[static_cast<std::size_t>(t.frames[k])] = glm::quat(q[3], q[0], q[1], q[2]);
        }
    }
    return curve;
}

float largest_step_degrees(const std::vector<glm::quat>& curve) {
    float largest = 0.0f;
    for (std::size_t f = 1; f < curve.size(); ++f) {
        const float dot = std::min(1.0f, std::abs(glm::dot(curve[f - 1], curve[f])));
        largest = std::max(largest, glm::degrees(2.0f * std::acos(dot)));
    }
    return largest;
}

}  // namespace

TEST_CASE("a clip moves only its set's nodes (masks)", "[bake]") {
    // Bake with and without one clip event: every node whose curve differs belongs to the event's
    // set (profiles/pim.json lists them), whatever else (base pose, breathing) the bake adds.
    const RigDocument doc = read_rig(test::bundled_rig(), RigLimits{});
    const Rig& rig = doc.rig();
    const Profile profile = load_profile(test::bundled_profile());
    Schedule empty;
    empty.duration_s = 3.0;
    const Tracks base = bake(empty, rig, bake_params(profile));
    for (const CharacterSetInfo& info : character_sets()) {
        const CharacterSet set = info.set;
        const ClipSetParams* params = &profile.gestures[set];
        for (const std::string& clip : params->clips) {
            INFO("set " << info.name << ", clip " << clip);
            REQUIRE(rig.find_clip(clip) >= 0);
            Schedule s = empty;
            ClipEvent e;
            e.set = set;
            e.clip = clip;
            e.start_s = 0.5;
            e.end_s = 0.5 + std::min(2.0, rig.clips[static_cast<std::size_t>(rig.find_clip(clip))].duration_s);
            e.stroke_s = (e.start_s + e.end_s) / 2;
            s.clips.push_back(e);
            const Tracks with = bake(s, rig, bake_params(profile));
            int moved = 0;
            for (std::size_t n = 0; n < rig.nodes.size(); ++n) {
                const auto a = rotation_curve(base, rig, static_cast<int>(n));
                const auto b = rotation_curve(with, rig, static_cast<int>(n));
                bool differs = false;
                for (std::size_t f = 0; f < a.size(); ++f)
                    differs = differs || std::abs(std::abs(glm::dot(a[f], b[f])) - 1.0f) > 1e-6f;
                if (!differs) continue;
                ++moved;
                INFO("node " << rig.nodes[n].name);
                CHECK(std::find(params->nodes.begin(), params->nodes.end(), rig.nodes[n].name) != params->nodes.end());
            }
            CHECK(moved > 0);  // the clip does something
        }
    }
}

TEST_CASE("cross-fades are continuous at every frame, and without them the cut shows", "[bake]") {
    // A clip cut off in the middle of its motion, and two clips of one set back to back: with the
    // blends, no frame-to-frame step is much larger than the clip's own motion; with the blends set
    // to zero the same cut jumps (which shows the measure can fail).
    const RigDocument doc = read_rig(test::bundled_rig(), RigLimits{});
    const Rig& rig = doc.rig();
    const Profile profile = load_profile(test::bundled_profile());
    const int head = rig.find_node("Head");
    REQUIRE(head >= 0);
    const int nod = rig.find_clip("head_nod");
    const int shake = rig.find_clip("head_shake");
    REQUIRE(nod >= 0);
    REQUIRE(shake >= 0);

    // The clip's own largest step at 30 fps, played whole with long blends.
    auto event = [&](const std::string& clip, double start, double end, double blend) {
        ClipEvent e;
        e.set = CharacterSet::head;
        e.clip = clip;
        e.start_s = start;
        e.end_s = end;
        e.stroke_s = (start + end) / 2;
        e.blend_in_s = e.blend_out_s = blend;
        return e;
    };
    Schedule whole;
    whole.duration_s = 6.0;
    const double nod_length = rig.clips[static_cast<std::size_t>(nod)].duration_s;
    whole.clips = {event("head_nod", 0.5, 0.5 + nod_length, 0.3)};
    const float own_step = largest_step_degrees(rotation_curve(bake(whole, rig, bake_params(profile)), rig, head));
    REQUIRE(own_step > 0.05f);

    // Cut the nod where it is furthest from the rest pose, so a cut without blending must jump.
    const auto played = rotation_curve(bake(whole, rig, bake_params(profile)), rig, head);
    const glm::quat rest = rig.nodes[static_cast<std::size_t>(head)].rotation;
    std::size_t apex = 0;
    float apex_angle = 0.0f;
    for (std::size_t f = 0; f < played.size(); ++f) {
        const float a = glm::degrees(2.0f * std::acos(std::min(1.0f, std::abs(glm::dot(played[f], rest)))));
        if (a > apex_angle) apex_angle = a, apex = f;
    }
    REQUIRE(apex_angle > 3.0f);
    const double cut_s = static_cast<double>(apex) / 30.0 + 0.01;
    Schedule cut = whole;
    cut.clips = {event("head_nod", 0.5, cut_s, 0.2), event("head_shake", cut_s + 1.0, cut_s + 2.2, 0.25),
                 event("head_nod", cut_s + 2.1, cut_s + 2.1 + nod_length, 0.25)};
    const float blended = largest_step_degrees(rotation_curve(bake(cut, rig, bake_params(profile)), rig, head));
    INFO("own step " << own_step << " deg, apex " << apex_angle << " deg, blended cut " << blended << " deg");
    CHECK(blended < 2.5f * own_step + 0.5f);

    Schedule hard = cut;
    for (ClipEvent& e : hard.clips) e.blend_in_s = e.blend_out_s = 0.0;
    const float jumped = largest_step_degrees(rotation_curve(bake(hard, rig, bake_params(profile)), rig, head));
    INFO("unblended cut " << jumped << " deg");
    CHECK(jumped > 0.8f * apex_angle);
    CHECK(jumped > blended * 1.5f);
}

namespace {

// A rig clip's rotation at clip time t, as the glTF LINEAR sampler gives it (slerp between keys).
glm::quat clip_rotation(const RigClip& clip, int node, double t, const glm::quat& otherwise) {
    for (const ClipChannel& ch : clip.channels) {
        if (ch.node != node || ch.path != TrackPath::Rotation || ch.times.empty()) continue;
        auto it = std::upper_bound(ch.times.begin(), ch.times.end(), static_cast<float>(t));
        const auto at = [&](std::size_t k) { return glm::quat(ch.values[4 * k + 3], ch.values[4 * k], ch.values[4 * k + 1], ch.values[4 * k + 2]); };
        if (it == ch.times.begin()) return at(0);
        const std::size_t k = static_cast<std::size_t>(it - ch.times.begin()) - 1;
        if (k + 1 >= ch.times.size() || ch.step) return at(k);
        const float u = static_cast<float>((t - ch.times[k]) / (ch.times[k + 1] - ch.times[k]));
        return glm::slerp(at(k), at(k + 1), u);
    }
    return otherwise;
}

float degrees_apart(const glm::quat& a, const glm::quat& b) {
    return glm::degrees(2.0f * std::acos(std::min(1.0f, std::abs(glm::dot(glm::normalize(a), glm::normalize(b))))));
}

}  // namespace

TEST_CASE("an idle clip as the base: library gestures layer on it, it plays where none is, the output validates", "[bake][slow]") {
    PROMANIM_REQUIRE_SHARED();
    PROMANIM_REQUIRE_TOOL("gltf-validator");
    const std::filesystem::path rig_path = *test::shared_dir() / "rigs" / "RobotExpressive.glb";
    const RigDocument doc = read_rig(rig_path, RigLimits{});
    const Rig& rig = doc.rig();
    const RigMap map = map_rig(rig, read_vrm_info(doc));
    // init-profile's profile, told to loop the rig's Idle (its arms are 27 deg out, so init-profile
    // does not propose it) and to beat with the library's arm gestures on top.
    auto init = nlohmann::ordered_json::parse(make_profile_json(rig, map, rig_path.string()));
    init["base"]["idle_clip"] = "Idle";
    init["gestures"]["arms"]["library"] = "only";
    Profile profile = parse_profile(init.dump(), "idle.json");
    const BaseLayer base = make_base_layer(rig, map, profile.base, profile.gaze.forward);
    const int idle = rig.find_clip("Idle");
    REQUIRE(idle >= 0);
    REQUIRE(base.idle_clip == idle);
    const RigClip& idle_clip = rig.clips[static_cast<std::size_t>(idle)];
    const GestureLibrary library = make_gesture_library(rig, map, base, profile.gestures.library, profile.gaze.forward);
    profile.gestures = with_library(profile.gestures, library, rig);
    Rig scene = rig;
    scene.clips.insert(scene.clips.end(), library.clips.begin(), library.clips.end());
    const int beat_index = scene.find_clip("promanim:beat_left");
    REQUIRE(beat_index >= 0);
    const RigClip& beat = scene.clips[static_cast<std::size_t>(beat_index)];
    REQUIRE(beat.stroke_s);

    // Longer than one loop of the idle, one beat in the middle.
    Schedule s;
    s.duration_s = 2.5 * idle_clip.duration_s + 2.0;
    ClipEvent e;
    e.set = CharacterSet::arms;
    e.clip = beat.name;
    e.start_s = 2.0;
    e.end_s = e.start_s + beat.duration_s;
    e.stroke_s = e.start_s + *beat.stroke_s;
    e.blend_in_s = e.blend_out_s = 0.1;
    s.clips.push_back(e);
    const BakeParams params = bake_params(profile);
    const Tracks tracks = bake(s, scene, params, base);
    REQUIRE(validate(tracks).empty());

    const int upper = map.node(Role::UpperArmL);
    REQUIRE(upper >= 0);
    const glm::quat rest = rig.nodes[static_cast<std::size_t>(upper)].rotation;
    const auto curve = rotation_curve(tracks, rig, upper);
    int idle_frames = 0, wrapped = 0;
    for (std::size_t f = 0; f < curve.size(); ++f) {
        const double t = static_cast<double>(f) / params.fps;
        if (t >= e.start_s - 1e-9 && t <= e.end_s + 1e-9) continue;
        // No gesture: the idle plays, looping.
        const glm::quat expected = clip_rotation(idle_clip, upper, std::fmod(t, idle_clip.duration_s), rest);
        INFO("frame " << f);
        CHECK(degrees_apart(curve[f], expected) < 0.05f);
        ++idle_frames;
        wrapped += t > idle_clip.duration_s;
    }
    CHECK(idle_frames > 0);
    CHECK(wrapped > 0);
    // The idle moves the arm (so the check above can fail), and at the beat's stroke the arm is the
    // idle's pose turned by the beat's delta: the gesture layers on the idle, not on the bind pose.
    float idle_motion = 0.0f;
    for (std::size_t f = 1; f < curve.size(); ++f) idle_motion = std::max(idle_motion, degrees_apart(curve[f], curve[0]));
    CHECK(idle_motion > 0.5f);
    const auto stroke_frame = static_cast<std::size_t>(std::lround(e.stroke_s * params.fps));
    const double ts = static_cast<double>(stroke_frame) / params.fps;
    const glm::quat idle_now = clip_rotation(idle_clip, upper, std::fmod(ts, idle_clip.duration_s), rest);
    const glm::quat beat_delta = glm::inverse(rest) * clip_rotation(beat, upper, ts - e.start_s, rest);
    CHECK(degrees_apart(beat_delta, glm::quat(1, 0, 0, 0)) > 3.0f);
    CHECK(degrees_apart(curve[stroke_frame], idle_now * beat_delta) < 0.05f);
    CHECK(degrees_apart(curve[stroke_frame], idle_now) > 3.0f);

    // The whole command with that profile: the schedule has library arm beats, the output validates
    // with no issue the rig itself does not have.
    test::TempDir dir("idle-base");
    const auto profile_path = dir / "idle.json", out = dir / "idle.glb", schedule = dir / "idle.schedule.json";
    test::write_text(profile_path, init.dump(2));
    const auto run = test::run_promanim({test::example_speech().string(), "--rig", rig_path.string(), "--profile",
                                         profile_path.string(), "-o", out.string(), "--schedule-out", schedule.string()});
    INFO(run.err);
    REQUIRE(run.exit_code == 0);
    const auto written = nlohmann::json::parse(test::read_text(schedule));
    int beats = 0;
    for (const auto& c : written["clips"])
        beats += c["set"] == "arms" && c["clip"].get<std::string>().rfind("promanim:beat", 0) == 0;
    CHECK(beats >= 3);
    const auto before = test::validate_gltf(rig_path);
    const auto after = test::validate_gltf(out);
    REQUIRE(before);
    REQUIRE(after);
    CHECK(after->errors <= before->errors);  // RobotExpressive carries validator errors of its own
    for (const std::string& issue : after->codes_and_pointers) {
        INFO("validator: " << issue);
        CHECK(std::count(before->codes_and_pointers.begin(), before->codes_and_pointers.end(), issue) >= 1);
    }
}

TEST_CASE("breathing follows the schedule's breaths: full at the peak, exhaled outside them", "[bake]") {
    const RigDocument doc = read_rig(test::bundled_rig(), RigLimits{});
    const Rig& rig = doc.rig();
    const RigMap map = map_rig(rig, read_vrm_info(doc));
    const Profile profile = load_profile(test::bundled_profile());
    const BaseLayer base = make_base_layer(rig, map, profile.base, profile.gaze.forward);
    const int chest = map.node(Role::Chest) >= 0 ? map.node(Role::Chest) : map.node(Role::Spine);
    REQUIRE(chest >= 0);
    Schedule s;
    s.duration_s = 6.0;
    s.breaths.push_back({1.0, 1.5, 4.0});
    BakeParams params = bake_params(profile);
    params.fps = 30.0;
    const auto curve = rotation_curve(bake(s, rig, params, base), rig, chest);
    std::vector<float> turn;
    for (const glm::quat& q : curve) turn.push_back(degrees_apart(q, curve[0]));
    const auto peak = static_cast<std::size_t>(std::max_element(turn.begin(), turn.end()) - turn.begin());
    CHECK(peak == 45);  // 1.5 s
    CHECK(turn[peak] > 0.3f);
    for (std::size_t f = 0; f < turn.size(); ++f)
        if (f <= 30 || f >= 120) CHECK(turn[f] < 1e-3f);  // exhaled before 1 s and after 4 s
    // Without breaths in the schedule the steady sine breathes (the chest moves before 1 s too).
    s.breaths.clear();
    const auto steady = rotation_curve(bake(s, rig, params, base), rig, chest);
    CHECK(degrees_apart(steady[30], steady[0]) > 0.05f);
}

namespace {

// A head clip that nods twice, both swings `first_deg` and `second_deg` down about the head's local X
// (crests at 0.3 s and 0.7 s, back near the rest at 0.5 s and at the end), as RobotExpressive's Yes does.
RigClip double_nod(int head, const glm::quat& rest, float first_deg, float second_deg) {
    RigClip clip;
    clip.name = "double_nod";
    clip.duration_s = 1.0;
    ClipChannel ch;
    ch.node = head;
    ch.path = TrackPath::Rotation;
    ch.components = 4;
    const std::pair<float, float> keys[] = {{0.0f, 0.0f}, {0.3f, first_deg}, {0.5f, 1.0f}, {0.7f, second_deg}, {1.0f, 0.0f}};
    for (auto [t, deg] : keys) {
        const glm::quat q = rest * glm::angleAxis(glm::radians(deg), glm::vec3(1.0f, 0.0f, 0.0f));
        ch.times.push_back(t);
        ch.values.insert(ch.values.end(), {q.x, q.y, q.z, q.w});
    }
    clip.channels.push_back(ch);
    return clip;
}

}  // namespace

TEST_CASE("a rig clip's stroke is its accent: the other swings turn at most other_swings of it", "[bake]") {
    const RigDocument doc = read_rig(test::bundled_rig(), RigLimits{});
    Rig rig = doc.rig();
    const Profile profile = load_profile(test::bundled_profile());
    const int head = rig.find_node("Head");
    REQUIRE(head >= 0);
    const glm::quat rest = rig.nodes[static_cast<std::size_t>(head)].rotation;
    REQUIRE(profile.gestures.head.other_swings == Approx(0.6));  // the documented default
    BakeParams params = bake_params(profile);
    params.fps = 100.0;  // frames on the keys' hundredths
    params.masks[index_of(CharacterSet::head)].nodes = {"Head"};
    auto turn_at = [&](const Rig& r, double stroke_clip_s, double share) {
        BakeParams p = params;
        p.masks[index_of(CharacterSet::head)].other_swings = share;
        Schedule s;
        s.duration_s = 3.0;
        ClipEvent e;
        e.set = CharacterSet::head;
        e.clip = "double_nod";
        e.start_s = 1.0;
        e.stroke_s = 1.0 + stroke_clip_s;
        e.end_s = 2.0;
        e.blend_in_s = e.blend_out_s = 0.1;
        s.clips.push_back(e);
        const auto curve = rotation_curve(bake(s, r, p), r, head);
        std::vector<float> out;
        for (const glm::quat& q : curve) out.push_back(degrees_apart(q, rest));
        return out;
    };
    // Two equal swings: as authored, both crests turn 20 deg, so the apex is either; with the default
    // the stroke's swing keeps its 20 deg and the other crest is at 0.6 of it.
    rig.clips.push_back(double_nod(head, rest, 20.0f, 20.0f));
    const auto authored = turn_at(rig, 0.3, 1.0);
    CHECK(authored[130] == Approx(20.0f).margin(0.01));
    CHECK(authored[170] == Approx(20.0f).margin(0.01));
    const auto first = turn_at(rig, 0.3, 0.6);
    CHECK(first[130] == Approx(20.0f).margin(0.01));
    CHECK(first[170] == Approx(12.0f).margin(0.05));
    CHECK(std::max_element(first.begin(), first.end()) - first.begin() == 130);
    // A stroke on the second swing (an edited schedule, or a profile's strokes) keeps that one.
    const auto second = turn_at(rig, 0.7, 0.6);
    CHECK(second[170] == Approx(20.0f).margin(0.01));
    CHECK(second[130] == Approx(12.0f).margin(0.05));
    // The scale changes smoothly: no frame-to-frame step larger than the authored clip's own.
    float authored_step = 0.0f, shaped_step = 0.0f;
    for (std::size_t f = 1; f < first.size(); ++f) {
        authored_step = std::max(authored_step, std::abs(authored[f] - authored[f - 1]));
        shaped_step = std::max(shaped_step, std::abs(first[f] - first[f - 1]));
    }
    CHECK(shaped_step <= authored_step + 1e-3f);
    // A clip whose stroke already dominates (a second nod at half the first) plays as authored.
    rig.clips.back() = double_nod(head, rest, 20.0f, 10.0f);
    const auto dominant = turn_at(rig, 0.3, 0.6);
    const auto dominant_authored = turn_at(rig, 0.3, 1.0);
    for (std::size_t f = 0; f < dominant.size(); ++f) CHECK(dominant[f] == Approx(dominant_authored[f]).margin(1e-4));
}
