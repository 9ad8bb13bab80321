// Profile parsing: strict, with JSON paths in every message, and the reference profile generated from
// the same key table the parser uses.
#include <catch2/catch.hpp>

#include <cmath>

#include <nlohmann/json.hpp>

#include "promanim/error.hpp"
#include "promanim/profile.hpp"
#include "promanim/rig.hpp"
#include "test_support.hpp"

using namespace promanim;
using json = nlohmann::json;

namespace {

void expect_profile_error(const std::string& json_text, const std::vector<std::string>& phrases) {
    try {
        parse_profile(json_text, "p.json");
        FAIL("accepted: " << json_text);
    } catch (const Error& e) {
        INFO(e.what());
        CHECK(e.kind() == ErrorKind::Profile);
        CHECK_THAT(e.what(), Catch::StartsWith("p.json"));
        for (const std::string& p : phrases) CHECK_THAT(e.what(), Catch::Contains(p));
    }
}

}  // namespace

TEST_CASE("an empty profile gives the documented defaults", "[profile]") {
    const Profile p = parse_profile("{}", "p.json");
    CHECK(p.animation.fps == 30.0);
    CHECK(p.animation.name == "promanim");
    CHECK(p.blinks.rate_per_min == 21.5);
    CHECK(p.blinks.duration_s == 0.5);
    CHECK(p.blinks.interval == BlinkInterval::IType);
    CHECK(p.decode.analysis_rate_hz == 16000);
    CHECK_FALSE(driven(p.controllers.jaw));
}

TEST_CASE("profile values and controllers are read", "[profile]") {
    const Profile p = parse_profile(R"({
        "$comment": "comments are allowed anywhere",
        "animation": {"fps": 24, "seed": 7, "$fps": "film"},
        "controllers": {
            "jaw": {"node": "Jaw", "channel": "rotation", "axis": [2, 0, 0], "min": 0, "max": 20},
            "blink_left": {"morph": "eyeBlinkLeft"},
            "blink_right": null
        },
        "blinks": {"interval": "jtype"},
        "gestures": {"head": {"clips": ["head_nod"], "strokes": {"head_nod": 0.3}},
                     "exclusions": [{"head": "head_nod", "arms": "arms_head_scratch"}]},
        "gaze": {"points": [{"node": "Head"}, {"position": [0, 1, 2]}], "forward": [0, 0, -1]}
    })",
                                    "p.json");
    CHECK(p.animation.fps == 24.0);
    CHECK(p.animation.seed == 7);
    REQUIRE(p.controllers.jaw.size() == 1);
    CHECK(p.controllers.jaw[0].kind == Controller::Kind::NodeRotation);
    CHECK(p.controllers.jaw[0].axis.x == Approx(1.0f));  // normalised
    CHECK(p.controllers.jaw[0].max == 20.0);
    CHECK(p.controllers.jaw[0].json_path == "controllers.jaw");
    REQUIRE(p.controllers.blink_left.size() == 1);
    CHECK(p.controllers.blink_left[0].kind == Controller::Kind::Morph);
    CHECK(p.controllers.blink_left[0].max == 1.0);
    CHECK_FALSE(driven(p.controllers.blink_right));
    CHECK(p.blinks.interval == BlinkInterval::JType);
    CHECK(p.gestures.head.clips == std::vector<std::string>{"head_nod"});
    CHECK(p.gestures.head.strokes.at(0).second == 0.3);
    CHECK(p.gestures.exclusions.at(0).second == "arms_head_scratch");
    REQUIRE(p.gaze.points.size() == 2);
    CHECK(p.gaze.points[0].node == "Head");
    CHECK(p.gaze.points[1].position.z == 2.0f);
    CHECK(p.gaze.forward.z == -1.0f);
}

TEST_CASE("a role may list several controllers", "[profile]") {
    const Profile p = parse_profile(R"({"controllers": {"brow_raise": [
        {"morph": "browInnerUp"}, {"morph": "browOuterUpLeft", "max": 0.5}]}})",
                                    "p.json");
    REQUIRE(p.controllers.brow_raise.size() == 2);
    CHECK(p.controllers.brow_raise[1].json_path == "controllers.brow_raise[1]");
    CHECK(p.controllers.brow_raise[1].max == 0.5);
}

TEST_CASE("bad profiles are refused with the JSON path of the problem", "[profile]") {
    expect_profile_error(R"({"animation": {"fsp": 30}})", {"animation.fsp", "unknown key", "did you mean \"fps\""});
    expect_profile_error(R"({"blinkz": {}})", {"blinkz", "unknown key", "did you mean \"blinks\""});
    expect_profile_error(R"({"animation": {"fps": "30"}})", {"animation.fps", "expected a number, got a string"});
    expect_profile_error(R"({"animation": {"fps": 1000}})", {"animation.fps", "out of range [1, 240]"});
    expect_profile_error(R"({"decode": {"analysis_rate_hz": 16000.5}})", {"decode.analysis_rate_hz", "whole number"});
    expect_profile_error(R"({"blinks": {"interval": "sometimes"}})", {"blinks.interval", "\"itype\""});
    expect_profile_error(R"({"blinks": []})", {"blinks", "expected an object, got an array"});
    expect_profile_error(R"({"controllers": {"jaw": {"morph": "jawOpen", "nod": "Jaw"}}})",
                         {"controllers.jaw.nod", "unknown key"});
    expect_profile_error(R"({"controllers": {"jaw": {"min": 0}}})", {"controllers.jaw", "exactly one of"});
    expect_profile_error(R"({"controllers": {"jaw": {"node": "Jaw", "axis": [0, 0]}}})",
                         {"controllers.jaw.axis", "3 numbers"});
    expect_profile_error(R"({"controllers": {"jaw": {"node": "Jaw", "axis": [0, 0, 0]}}})",
                         {"controllers.jaw.axis", "must not be zero"});
    expect_profile_error(R"({"controllers": {"jaw": {"morph": "jawOpen", "max": 2}}})",
                         {"controllers.jaw.max", "out of range"});
    expect_profile_error(R"({"version": 2})", {"version", "out of range"});
    expect_profile_error(R"({"gestures": {"head": {"clips": "head_nod"}}})", {"gestures.head.clips", "expected an array"});
    expect_profile_error(R"({"gestures": {"head": {"clips": ["head_nod", 3]}}})", {"gestures.head.clips[1]", "expected a string"});
    expect_profile_error(R"({"gestures": {"arms": {"frequency": 1.5}}})", {"gestures.arms.frequency", "out of range"});
    expect_profile_error(R"({"gaze": {"points": [{"node": "Head", "position": [0, 0, 0]}]}})", {"gaze.points[0]", "exactly one"});
    expect_profile_error(R"({"gaze": {"min_hold_s": 5, "max_hold_s": 2}})", {"gaze.max_hold_s", "min_hold_s"});
    expect_profile_error(R"({"analysis": {"pitch": {"floor_hz": 200, "ceiling_hz": 300}}})", {"analysis.pitch.ceiling_hz", "twice"});
    expect_profile_error("{\"animation\": {\n  \"fps\": 30,\n}", {"p.json:3:1", "not valid JSON"});
    expect_profile_error("[1, 2]", {"(top level)", "expected an object"});
}

TEST_CASE("a profile naming what the rig lacks is refused naming it", "[profile]") {
    const Rig rig = read_rig(test::bundled_rig(), RigLimits{}).rig();
    Profile ok = parse_profile(R"({"controllers": {"jaw": {"morph": "jawOpen"}}})", "p.json");
    CHECK_NOTHROW(check_profile_against_rig(ok, rig));
    Profile bad = parse_profile(R"({"controllers": {"jaw": {"morph": "jawOpn"},
                                                    "blink_left": {"node": "EyeLid_L"}},
                                    "gestures": {"head": {"clips": ["head_nodd"]}},
                                    "gaze": {"eyes": ["Eye_X"]}})",
                                "p.json");
    try {
        check_profile_against_rig(bad, rig);
        FAIL("accepted");
    } catch (const Error& e) {
        CHECK(e.kind() == ErrorKind::Profile);
        CHECK_THAT(e.what(), Catch::Contains("controllers.jaw.morph"));
        CHECK_THAT(e.what(), Catch::Contains("did you mean \"jawOpen\""));
        CHECK_THAT(e.what(), Catch::Contains("controllers.blink_left.node"));
        CHECK_THAT(e.what(), Catch::Contains("EyeLid_L"));
        CHECK_THAT(e.what(), Catch::Contains("gestures.head.clips[0]: the rig has no clip \"head_nodd\" (did you mean \"head_nod\"?)"));
        CHECK_THAT(e.what(), Catch::Contains("gaze.eyes[0]"));
    }
}

TEST_CASE("the committed reference profile and docs match the key table", "[profile]") {
    const std::string reference = reference_profile_json();
    CHECK(test::read_text(test::source_dir() / "profiles" / "reference.json") == reference);
    // The reference parses as a profile and gives the defaults back.
    const Profile p = parse_profile(reference, "reference.json");
    CHECK(p.animation.fps == Profile{}.animation.fps);
    CHECK(p.lipsync.smoothing_ms == Profile{}.lipsync.smoothing_ms);
    const std::string docs = test::read_text(test::source_dir() / "docs" / "profile.md");
    CHECK_THAT(docs, Catch::Contains(reference_profile_markdown()));
}

TEST_CASE("every key of the reference profile is read into its own field and written back", "[profile]") {
    // For each key: a profile that sets only that key to a value other than its default must come
    // back (profile_to_json) with that value there and every other key at its default. This catches
    // a key wired to the wrong field, a key that is parsed but ignored, and a getter that lies.
    const json defaults = json::parse(profile_to_json(Profile{}));
    CHECK(json::parse(profile_to_json(parse_profile(defaults.dump(), "defaults.json"))) == defaults);
    const auto at = [](json& root, const std::string& path) -> json& {
        json* node = &root;
        std::string rest = path;
        for (std::size_t dot; (dot = rest.find('.')) != std::string::npos; rest = rest.substr(dot + 1))
            node = &(*node)[rest.substr(0, dot)];
        return (*node)[rest];
    };
    int scalar_keys = 0;
    for (const ProfileKey& key : profile_keys()) {
        INFO("key " << key.path);
        json base = defaults;
        const json def = at(base, key.path);
        std::vector<json> candidates;
        const double fractions[] = {0.37, 0.81, 0.0, 1.0, 0.05, 0.13, 0.25, 0.5, 0.63, 0.95};
        if (key.type == "number" || key.type == "integer") {
            if (key.min == key.max) continue;  // a fixed value ("version"): nothing else to set
            // Values near the default first (rules between keys, such as low < high, hold there),
            // then points across the range.
            std::vector<double> values;
            if (def.is_number())
                for (const double f : {1.1, 0.9, 1.5, 0.5})
                    if (def.get<double>() * f >= key.min && def.get<double>() * f <= key.max) values.push_back(def.get<double>() * f);
            for (const double f : fractions) values.push_back(key.min + f * (key.max - key.min));
            for (const double v : values) {
                if (key.type == "integer") candidates.push_back(std::llround(v));
                else candidates.push_back(v);
            }
        } else if (key.type == "bool") {
            candidates.push_back(!def.get<bool>());
        } else if (key.type == "string") {
            candidates.push_back("round_trip_value");
        } else if (key.type == "choice") {
            for (const std::string& c : key.choices) candidates.push_back(c);
        } else if (key.type == "names") {
            candidates.push_back(json::array({"NodeA", "NodeB"}));
        } else if (key.type == "vector") {
            candidates.push_back(json::array({0.0, 0.6, 0.8}));
        } else {
            continue;  // structured keys (controllers, strokes, gaze points): test cases above read them
        }
        if (key.path == "analysis.preset") {
            // A starting point, not a stored value: "paper" must change analysis keys, nothing else.
            json paper = json::object();
            at(paper, key.path) = "paper";
            const json back = json::parse(profile_to_json(parse_profile(paper.dump(), "p.json")));
            CHECK(back["analysis"] != defaults["analysis"]);
            json rest = back;
            rest.erase("analysis");
            json rest_defaults = defaults;
            rest_defaults.erase("analysis");
            CHECK(rest == rest_defaults);
            continue;
        }
        ++scalar_keys;
        bool tested = false;
        for (const json& value : candidates) {
            if (value == def) continue;
            json one = json::object();
            at(one, key.path) = value;
            Profile p;
            try {
                p = parse_profile(one.dump(), "p.json");
            } catch (const Error&) {
                continue;  // a rule between keys (low < high): try the next value
            }
            json back = json::parse(profile_to_json(p));
            const json got = at(back, key.path);
            INFO("set " << value.dump() << ", read back " << got.dump());
            if (value.is_number() && got.is_number()) {
                CHECK(got.get<double>() == Approx(value.get<double>()).epsilon(1e-9));
            } else if (value.is_array() && got.is_array() && key.type == "vector") {
                REQUIRE(got.size() == value.size());
                for (std::size_t i = 0; i < got.size(); ++i) CHECK(got[i].get<double>() == Approx(value[i].get<double>()).margin(1e-6));
            } else {
                CHECK(got == value);
            }
            at(back, key.path) = def;
            CHECK(back == defaults);
            tested = true;
            break;
        }
        CHECK(tested);
    }
    CHECK(scalar_keys > 100);
}

TEST_CASE("structured keys (controllers, clip lists, strokes, exclusions, gaze points) round-trip", "[profile]") {
    // The scalar test above skips the structured keys; the shipped profile sets them. Written back
    // and read again it must give the same profile, and each structured key it sets must come back
    // different from the default (read into its own field, not dropped).
    const std::string text = test::read_text(test::bundled_profile());
    const json given = json::parse(text);
    const Profile p = parse_profile(text, "pim.json");
    const json once = json::parse(profile_to_json(p));
    CHECK(json::parse(profile_to_json(parse_profile(once.dump(), "once.json"))) == once);
    const json defaults = json::parse(profile_to_json(Profile{}));
    int structured = 0;
    for (const ProfileKey& key : profile_keys()) {
        if (key.type == "number" || key.type == "integer" || key.type == "bool" || key.type == "string" || key.type == "choice")
            continue;
        const json::json_pointer ptr("/" + [&] {
            std::string path = key.path;
            for (char& c : path)
                if (c == '.') c = '/';
            return path;
        }());
        if (!given.contains(ptr)) continue;
        INFO("key " << key.path);
        ++structured;
        CHECK(once.at(ptr) != defaults.at(ptr));
    }
    CHECK(structured >= 8);
}

TEST_CASE("shipped profiles load and fit the bundled rig", "[profile]") {
    const Profile p = load_profile(test::bundled_profile());
    CHECK_NOTHROW(check_profile_against_rig(p, read_rig(test::bundled_rig(), RigLimits{}).rig()));
    CHECK_THROWS_AS(load_profile(test::source_dir() / "profiles" / "missing.json"), Error);
    CHECK_THROWS_AS(load_profile(test::source_dir() / "profiles"), Error);
}
