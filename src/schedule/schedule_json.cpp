// The schedule as a versioned JSON file (docs/schedule.md): what `--schedule-out` writes and
// `promanim bake --schedule` reads back, so an animator can adjust the first pass and re-bake.
// Numbers are written in the shortest form that reads back as the same double (nlohmann's dump), so
// baking a schedule that was written and read back gives byte-identical output.
#include <cmath>

#include <nlohmann/json.hpp>

#include "profile/json_reader.hpp"
#include "promanim/schedule.hpp"

namespace promanim {

namespace {

using json = nlohmann::ordered_json;

}  // namespace

std::string schedule_to_json(const Schedule& s) {
    json root{{"format", "promanim-schedule"}, {"version", 1}, {"duration_s", s.duration_s}};
    json jaw{{"start_s", s.jaw_open.start_s}, {"step_s", s.jaw_open.step_s}, {"values", json::array()}};
    for (float v : s.jaw_open.values) jaw["values"].push_back(static_cast<double>(v));
    root["jaw_open"] = std::move(jaw);
    json clips = json::array();
    for (const ClipEvent& c : s.clips)
        clips.push_back(json{{"set", to_string(c.set)}, {"clip", c.clip}, {"start_s", c.start_s}, {"stroke_s", c.stroke_s},
                             {"end_s", c.end_s}, {"speed", c.speed}, {"weight", c.weight},
                             {"blend_in_s", c.blend_in_s}, {"blend_out_s", c.blend_out_s}, {"vowel", c.vowel}});
    root["clips"] = std::move(clips);
    json blinks = json::array();
    for (const BlinkEvent& b : s.blinks)
        blinks.push_back(json{{"start_s", b.start_s}, {"close_s", b.close_s}, {"open_s", b.open_s}});
    root["blinks"] = std::move(blinks);
    json brows = json::array();
    for (const BrowEvent& b : s.brows)
        brows.push_back(json{{"start_s", b.start_s}, {"peak_s", b.peak_s}, {"release_s", b.release_s},
                             {"end_s", b.end_s}, {"amount", b.amount}, {"frown", b.frown}});
    root["brows"] = std::move(brows);
    json mouth = json::array();
    for (const MouthEvent& m : s.mouth)
    {
        json e{{"start_s", m.start_s}, {"peak_s", m.peak_s}, {"end_s", m.end_s}, {"shape", m.shape}, {"weight", m.weight}};
        if (m.release_s > m.peak_s) e["release_s"] = m.release_s;  // held shapes only
        mouth.push_back(std::move(e));
    }
    root["mouth"] = std::move(mouth);
    json gaze = json::array();
    for (const GazeShift& g : s.gaze)
        gaze.push_back(json{{"start_s", g.start_s}, {"shift_s", g.shift_s}, {"yaw_deg", g.yaw_deg},
                            {"pitch_deg", g.pitch_deg}, {"point", g.point}, {"head_follow", g.head_follow}});
    root["gaze"] = std::move(gaze);
    json breaths = json::array();
    for (const BreathEvent& b : s.breaths)
        breaths.push_back(json{{"start_s", b.start_s}, {"peak_s", b.peak_s}, {"end_s", b.end_s}});
    root["breaths"] = std::move(breaths);
    return root.dump(1) + "\n";
}

Schedule schedule_from_json(const std::string& text, const std::string& source_name) {
    const JsonDocument doc = JsonDocument::parse(text, source_name, ErrorKind::Profile);
    JsonObject root = doc.root().object();
    if (root.get("format").string() != "promanim-schedule")
        root.get("format").fail("expected \"promanim-schedule\"");
    root.get("version").integer(1, 1);
    Schedule s;
    std::vector<std::string> set_names;
    for (const CharacterSetInfo& set : character_sets()) set_names.push_back(set.name);
    constexpr double kMaxTime = 86400.0 * 2;
    s.duration_s = root.get("duration_s").number(0, kMaxTime);
    auto times = [&](JsonObject& o, const char* key) { return o.get(key).number(0, kMaxTime); };
    {
        JsonObject jaw = root.get("jaw_open").object();
        s.jaw_open.start_s = jaw.get("start_s").number(0, kMaxTime);
        s.jaw_open.step_s = jaw.get("step_s").number(1e-4, 1);
        for (const JsonValue& v : jaw.get("values").array()) s.jaw_open.values.push_back(static_cast<float>(v.number(0, 1)));
        jaw.finish();
    }
    for (const JsonValue& item : root.get("clips").array()) {
        JsonObject o = item.object();
        ClipEvent c;
        c.set = *character_set_named(o.get("set").choice(set_names));
        c.clip = o.string("clip");
        c.start_s = times(o, "start_s");
        c.stroke_s = times(o, "stroke_s");
        c.end_s = times(o, "end_s");
        c.speed = o.get("speed").number(0.01, 100);
        c.weight = o.get("weight").number(0, 4);
        c.blend_in_s = o.number("blend_in_s", 0.2, 0, 10);
        c.blend_out_s = o.number("blend_out_s", 0.2, 0, 10);
        c.vowel = static_cast<int>(o.number("vowel", -1, -1, 1e9));
        o.finish();
        s.clips.push_back(c);
    }
    for (const JsonValue& item : root.get("blinks").array()) {
        JsonObject o = item.object();
        s.blinks.push_back(BlinkEvent{times(o, "start_s"), o.get("close_s").number(0.001, 10), o.get("open_s").number(0.001, 10)});
        o.finish();
    }
    for (const JsonValue& item : root.get("brows").array()) {
        JsonObject o = item.object();
        BrowEvent b;
        b.start_s = times(o, "start_s");
        b.peak_s = times(o, "peak_s");
        b.release_s = times(o, "release_s");
        b.end_s = times(o, "end_s");
        b.amount = o.get("amount").number(0, 1);
        b.frown = o.has("frown") && o.get("frown").boolean();
        o.finish();
        s.brows.push_back(b);
    }
    for (const JsonValue& item : root.get("mouth").array()) {
        JsonObject o = item.object();
        MouthEvent m;
        m.start_s = times(o, "start_s");
        m.peak_s = times(o, "peak_s");
        m.end_s = times(o, "end_s");
        m.shape = o.get("shape").choice({"U", "aa", "E", "I", "O", "PP", "FF", "SS", "nn"});
        m.weight = o.get("weight").number(0, 1);
        m.release_s = o.number("release_s", 0, 0, kMaxTime);
        o.finish();
        s.mouth.push_back(m);
    }
    for (const JsonValue& item : root.get("gaze").array()) {
        JsonObject o = item.object();
        GazeShift g;
        g.start_s = times(o, "start_s");
        g.shift_s = o.get("shift_s").number(0.001, 10);
        g.yaw_deg = o.get("yaw_deg").number(-180, 180);
        g.pitch_deg = o.get("pitch_deg").number(-90, 90);
        g.point = static_cast<int>(o.number("point", -1, -2, 1e6));
        g.head_follow = o.number("head_follow", 0, 0, 1);
        o.finish();
        s.gaze.push_back(g);
    }
    // Optional: a schedule written before breaths were scheduled breathes at the steady rhythm.
    if (root.has("breaths"))
        for (const JsonValue& item : root.get("breaths").array()) {
            JsonObject o = item.object();
            s.breaths.push_back(BreathEvent{times(o, "start_s"), times(o, "peak_s"), times(o, "end_s")});
            o.finish();
        }
    root.finish();
    return s;
}

}  // namespace promanim
