// The profile is described once, as a table of keys (profile_schema()): parsing, range checks, the
// reference profile and its Markdown documentation are all generated from that table, so they cannot
// drift apart.
#include "promanim/profile.hpp"

#include <algorithm>
#include <charconv>
#include <functional>
#include <locale>
#include <sstream>

#include <nlohmann/json.hpp>

#include "profile/json_reader.hpp"
#include "promanim/error.hpp"

namespace promanim {

namespace {

using json = nlohmann::ordered_json;

const char* to_string(BlinkInterval mode) {
    switch (mode) {
    case BlinkInterval::IType: return "itype";
    case BlinkInterval::Normal: return "normal";
    case BlinkInterval::JType: return "jtype";
    }
    return "itype";
}

json controller_to_json(const Controller& c) {
    switch (c.kind) {
    case Controller::Kind::None: return nullptr;
    case Controller::Kind::Morph: return json{{"morph", c.target}, {"min", c.min}, {"max", c.max}};
    case Controller::Kind::NodeRotation:
    case Controller::Kind::NodeTranslation:
        return json{{"node", c.target},
                    {"channel", c.kind == Controller::Kind::NodeRotation ? "rotation" : "translation"},
                    {"axis", {c.axis.x, c.axis.y, c.axis.z}},
                    {"min", c.min},
                    {"max", c.max}};
    }
    return nullptr;
}

// A controller is null (not driven), {"morph": name, "min", "max"} or
// {"node": name, "channel": "rotation"|"translation", "axis": [x,y,z], "min", "max"}.
Controller parse_controller(const JsonValue& value) {
    Controller c;
    c.json_path = value.path();
    if (value.is_null()) return c;
    JsonObject obj = value.object();
    if (obj.has("morph") == obj.has("node"))
        value.fail("a controller needs exactly one of \"morph\" (a morph target name) or \"node\" (a node name)");
    if (obj.has("morph")) {
        c.kind = Controller::Kind::Morph;
        c.target = obj.string("morph");
        c.min = obj.number("min", 0.0, 0.0, 1.0);
        c.max = obj.number("max", 1.0, 0.0, 1.0);
    } else {
        c.target = obj.string("node");
        const std::string channel = obj.choice("channel", "rotation", {"rotation", "translation"});
        c.kind = channel == "rotation" ? Controller::Kind::NodeRotation : Controller::Kind::NodeTranslation;
        c.axis = obj.unit_vec3("axis", glm::vec3(1.0f, 0.0f, 0.0f));
        const double bound = c.kind == Controller::Kind::NodeRotation ? 180.0 : 1000.0;
        c.min = obj.number("min", 0.0, -bound, bound);
        c.max = obj.number("max", c.kind == Controller::Kind::NodeRotation ? 15.0 : 0.01, -bound, bound);
    }
    obj.finish();
    return c;
}

enum class Type { Bool, Number, Integer, String, Choice, Controller };

struct KeySpec {
    std::string path;  // dotted, e.g. "lipsync.smoothing_ms"
    Type type;
    std::string unit;
    double min = 0.0;
    double max = 0.0;
    std::vector<std::string> choices;
    std::string doc;
    std::function<json(const Profile&)> get;
    std::function<void(Profile&, const JsonValue&)> set;
};

std::vector<KeySpec> make_schema() {
    std::vector<KeySpec> s;
    // Helpers that bind a key to a field through a lambda returning a reference to it.
    auto num = [&s](std::string path, auto field, std::string unit, double lo, double hi, std::string doc) {
        s.push_back({std::move(path), Type::Number, std::move(unit), lo, hi, {}, std::move(doc),
                     [field](const Profile& p) { return json(field(const_cast<Profile&>(p))); },
                     [field, lo, hi](Profile& p, const JsonValue& v) { field(p) = v.number(lo, hi); }});
    };
    auto integer = [&s](std::string path, auto field, std::string unit, double lo, double hi, std::string doc) {
        s.push_back({std::move(path), Type::Integer, std::move(unit), lo, hi, {}, std::move(doc),
                     [field](const Profile& p) { return json(field(const_cast<Profile&>(p))); },
                     [field, lo, hi](Profile& p, const JsonValue& v) {
                         using T = std::remove_reference_t<decltype(field(p))>;
                         field(p) = static_cast<T>(v.integer(lo, hi));
                     }});
    };
    auto boolean = [&s](std::string path, auto field, std::string doc) {
        s.push_back({std::move(path), Type::Bool, "", 0, 0, {}, std::move(doc),
                     [field](const Profile& p) { return json(field(const_cast<Profile&>(p))); },
                     [field](Profile& p, const JsonValue& v) { field(p) = v.boolean(); }});
    };
    auto text = [&s](std::string path, auto field, std::string doc) {
        s.push_back({std::move(path), Type::String, "", 0, 0, {}, std::move(doc),
                     [field](const Profile& p) { return json(field(const_cast<Profile&>(p))); },
                     [field](Profile& p, const JsonValue& v) { field(p) = v.non_empty_string(); }});
    };
    auto controller = [&s](std::string path, auto field, std::string doc) {
        s.push_back({std::move(path), Type::Controller, "", 0, 0, {}, std::move(doc),
                     [field](const Profile& p) { return controller_to_json(field(const_cast<Profile&>(p))); },
                     [field](Profile& p, const JsonValue& v) { field(p) = parse_controller(v); }});
    };

    integer("version", [](Profile& p) -> int& { return p.version; }, "", 1, 1,
            "profile format version; this build reads version 1");

    text("animation.name", [](Profile& p) -> std::string& { return p.animation.name; },
         "name of the glTF animation promanim adds");
    num("animation.fps", [](Profile& p) -> double& { return p.animation.fps; }, "frames/s", 1, 240,
        "bake rate: keys sit on integer frames at this rate (--fps overrides)");
    integer("animation.seed", [](Profile& p) -> std::uint64_t& { return p.animation.seed; }, "", 0, 9007199254740992.0,
            "seed of every random choice (blinks, gaze, clip choice); --seed replaces it");
    boolean("animation.keep_rig_animations", [](Profile& p) -> bool& { return p.animation.keep_rig_animations; },
            "keep the rig's own animations in the output (false drops them)");

    integer("decode.analysis_rate_hz", [](Profile& p) -> int& { return p.decode.analysis_rate_hz; }, "Hz", 8000,
            48000, "rate the audio is resampled to before analysis");
    num("decode.max_duration_s", [](Profile& p) -> double& { return p.decode.max_duration_s; }, "s", 1, 86400,
        "longest accepted audio; longer files are refused before they are read (--max-audio-seconds overrides)");

    num("analysis.envelope.hop_ms", [](Profile& p) -> double& { return p.analysis.envelope.hop_ms; }, "ms", 1, 50,
        "frame step of the RMS envelope that drives the jaw");
    num("analysis.envelope.window_ms", [](Profile& p) -> double& { return p.analysis.envelope.window_ms; }, "ms", 5,
        200, "window length of the RMS envelope");

    controller("controllers.jaw", [](Profile& p) -> Controller& { return p.controllers.jaw; },
               "what opens the mouth (section 5.4): null, {\"morph\": name, \"min\", \"max\"} or "
               "{\"node\": name, \"channel\": \"rotation\"|\"translation\", \"axis\": [x,y,z], \"min\", \"max\"} "
               "(degrees or rig units)");
    controller("controllers.blink_left", [](Profile& p) -> Controller& { return p.controllers.blink_left; },
               "what closes the left eyelid (section 5.2); same forms as controllers.jaw");
    controller("controllers.blink_right", [](Profile& p) -> Controller& { return p.controllers.blink_right; },
               "what closes the right eyelid; same forms as controllers.jaw");

    boolean("lipsync.enabled", [](Profile& p) -> bool& { return p.lipsync.enabled; },
            "drive the jaw from the audio amplitude");
    num("lipsync.smoothing_ms", [](Profile& p) -> double& { return p.lipsync.smoothing_ms; }, "ms", 0, 500,
        "sigma of the zero-phase Gaussian smoother (the paper smooths the jaw curve against jitter)");
    num("lipsync.gate_db", [](Profile& p) -> double& { return p.lipsync.gate_db; }, "dB", -90, 0,
        "level relative to the file's loud speech (95th percentile) below which the jaw is fully closed");
    num("lipsync.silence_floor_db", [](Profile& p) -> double& { return p.lipsync.silence_floor_db; }, "dBFS", -120,
        -20, "absolute level below which the jaw stays closed, so digital silence or a near-silent file never opens it");
    num("lipsync.range_db", [](Profile& p) -> double& { return p.lipsync.range_db; }, "dB", 1, 90,
        "level span above the gate mapped onto jaw openness 0..1");
    num("lipsync.min_open", [](Profile& p) -> double& { return p.lipsync.min_open; }, "", 0, 0.5,
        "openness below which the jaw snaps closed (deadband against flutter)");

    boolean("blinks.enabled", [](Profile& p) -> bool& { return p.blinks.enabled; }, "add spontaneous blinks");
    num("blinks.rate_per_min", [](Profile& p) -> double& { return p.blinks.rate_per_min; }, "blinks/min", 1, 60,
        "spontaneous blink rate; 21.5 is Doughty's conversation median (section 5.2)");
    num("blinks.duration_s", [](Profile& p) -> double& { return p.blinks.duration_s; }, "s", 0.1, 2,
        "one full close and open cycle (the paper's 0.5 s)");
    num("blinks.close_fraction", [](Profile& p) -> double& { return p.blinks.close_fraction; }, "", 0.05, 0.95,
        "share of the cycle spent closing: lids close fast and open slowly");
    s.push_back({"blinks.interval", Type::Choice, "", 0, 0, {"itype", "normal", "jtype"},
                 "inter-blink interval model (Doughty, Table 2): itype = uniform from one blink length, mean "
                 "60/rate (the paper's default), normal = Gaussian, jtype = mostly short with occasional long gaps",
                 [](const Profile& p) { return json(to_string(p.blinks.interval)); },
                 [](Profile& p, const JsonValue& v) {
                     const std::string mode = v.choice({"itype", "normal", "jtype"});
                     p.blinks.interval = mode == "itype"    ? BlinkInterval::IType
                                         : mode == "normal" ? BlinkInterval::Normal
                                                            : BlinkInterval::JType;
                 }});

    num("bake.rotation_tolerance_deg", [](Profile& p) -> double& { return p.bake.rotation_tolerance_deg; }, "deg",
        0, 10, "largest rotation error key reduction may introduce (local extrema are always kept)");
    num("bake.translation_tolerance", [](Profile& p) -> double& { return p.bake.translation_tolerance; },
        "rig units", 0, 1, "largest translation error key reduction may introduce");
    num("bake.weight_tolerance", [](Profile& p) -> double& { return p.bake.weight_tolerance; }, "weight", 0, 0.5,
        "largest morph weight error key reduction may introduce");
    return s;
}

const std::vector<KeySpec>& profile_schema() {
    static const std::vector<KeySpec> schema = make_schema();
    return schema;
}

bool is_section(const std::string& path) {
    const std::string prefix = path + ".";
    return std::any_of(profile_schema().begin(), profile_schema().end(),
                       [&](const KeySpec& k) { return k.path.rfind(prefix, 0) == 0; });
}

const KeySpec* find_key(const std::string& path) {
    for (const KeySpec& k : profile_schema())
        if (k.path == path) return &k;
    return nullptr;
}

// Names of the keys allowed directly inside a section, for "did you mean" messages.
std::vector<std::string> keys_in_section(const std::string& section) {
    std::vector<std::string> out;
    const std::string prefix = section.empty() ? "" : section + ".";
    for (const KeySpec& k : profile_schema()) {
        if (k.path.rfind(prefix, 0) != 0) continue;
        std::string rest = k.path.substr(prefix.size());
        rest = rest.substr(0, rest.find('.'));
        if (std::find(out.begin(), out.end(), rest) == out.end()) out.push_back(rest);
    }
    return out;
}

void parse_section(Profile& profile, const JsonValue& value, const std::string& section) {
    JsonObject obj = value.object();
    for (const std::string& key : obj.keys()) {
        const std::string path = section.empty() ? key : section + "." + key;
        const JsonValue child = obj.get(key);
        if (const KeySpec* spec = find_key(path)) {
            spec->set(profile, child);
        } else if (is_section(path)) {
            parse_section(profile, child, path);
        } else {
            child.fail("unknown key" + suggestion(key, keys_in_section(section)));
        }
    }
}

// Shortest text that reads back as the same double, independent of the locale.
std::string shortest(double v) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
    return std::string(buffer, result.ptr);
}

std::string describe_range(const KeySpec& k) {
    std::ostringstream out;
    out.imbue(std::locale::classic());
    switch (k.type) {
    case Type::Number:
    case Type::Integer: out << "[" << shortest(k.min) << ", " << shortest(k.max) << "]"; break;
    case Type::Choice:
        for (std::size_t i = 0; i < k.choices.size(); ++i) out << (i ? " | " : "") << k.choices[i];
        break;
    case Type::Bool: out << "true | false"; break;
    case Type::String: out << "non-empty text"; break;
    case Type::Controller: out << "null | morph | node"; break;
    }
    return out.str();
}

const char* type_name(Type t) {
    switch (t) {
    case Type::Bool: return "bool";
    case Type::Number: return "number";
    case Type::Integer: return "integer";
    case Type::String: return "string";
    case Type::Choice: return "choice";
    case Type::Controller: return "controller";
    }
    return "";
}

}  // namespace

Profile parse_profile(const std::string& json_text, const std::string& source_name) {
    const JsonDocument doc = JsonDocument::parse(json_text, source_name, ErrorKind::Profile);
    Profile profile;
    parse_section(profile, doc.root(), "");
    return profile;
}

Profile load_profile(const std::filesystem::path& path) {
    return parse_profile(read_text_file(path, ErrorKind::Profile, "profile"), path.string());
}

void check_profile_against_rig(const Profile& profile, const Rig& rig) {
    std::vector<std::string> problems;
    std::vector<std::string> node_names, morph_names;
    for (const RigNode& n : rig.nodes)
        if (!n.name.empty()) node_names.push_back(n.name);
    for (const RigMesh& m : rig.meshes)
        for (const std::string& t : m.target_names)
            if (std::find(morph_names.begin(), morph_names.end(), t) == morph_names.end()) morph_names.push_back(t);

    for (const Controller* c : {&profile.controllers.jaw, &profile.controllers.blink_left,
                                &profile.controllers.blink_right}) {
        if (c->kind == Controller::Kind::Morph && rig.morph_target_users(c->target).empty())
            problems.push_back(c->json_path + ".morph: the rig has no morph target \"" + c->target + "\"" +
                               suggestion(c->target, morph_names));
        if ((c->kind == Controller::Kind::NodeRotation || c->kind == Controller::Kind::NodeTranslation) &&
            rig.find_node(c->target) < 0)
            problems.push_back(c->json_path + ".node: the rig has no node \"" + c->target + "\"" +
                               suggestion(c->target, node_names));
    }
    if (problems.empty()) return;
    std::string message = "profile does not fit rig " + rig.source.string() + ":";
    for (const std::string& p : problems) message += "\n  " + p;
    throw Error(ErrorKind::Profile, message);
}

std::string reference_profile_json() {
    const Profile defaults;
    json root = json::object();
    root["$comment"] =
        "promanim reference profile: every key with its default. Keys starting with '$' are comments. "
        "Generated by `promanim reference-profile`; docs/profile.md explains each key.";
    for (const KeySpec& k : profile_schema()) {
        json* node = &root;
        std::string rest = k.path;
        for (std::size_t dot; (dot = rest.find('.')) != std::string::npos; rest = rest.substr(dot + 1)) {
            node = &(*node)[rest.substr(0, dot)];
        }
        std::string comment = k.doc;
        if (!k.unit.empty()) comment += "; unit: " + k.unit;
        comment += "; range: " + describe_range(k);
        (*node)["$" + rest] = comment;
        (*node)[rest] = k.get(defaults);
    }
    return root.dump(2) + "\n";
}

std::string reference_profile_markdown() {
    const Profile defaults;
    std::string out = "| key | type | default | unit | range | meaning |\n|---|---|---|---|---|---|\n";
    for (const KeySpec& k : profile_schema()) {
        std::string doc = k.doc;
        std::string range = describe_range(k);
        for (std::string* cell : {&doc, &range}) {
            for (std::size_t pos = 0; (pos = cell->find('|', pos)) != std::string::npos; pos += 2)
                cell->replace(pos, 1, "\\|");
        }
        out += "| `" + k.path + "` | " + type_name(k.type) + " | `" + k.get(defaults).dump() + "` | " + k.unit +
               " | " + range + " | " + doc + " |\n";
    }
    return out;
}

}  // namespace promanim
