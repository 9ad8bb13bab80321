// glTF reader and writer: every shared rig and the bundled one round-trip with everything preserved,
// outputs add no validator issue, and unsafe or broken files are refused with a clear message.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <glm/gtc/quaternion.hpp>
#include <fstream>
#include <cctype>
#include <map>
#include <set>

#include <meshoptimizer.h>
#include <nlohmann/json.hpp>

#include "gltf/glb_container.hpp"
#include "gltf/gltf_source.hpp"
#include "promanim/error.hpp"
#include "promanim/gltf_writer.hpp"
#include "promanim/rig.hpp"
#include "promanim/rig_map.hpp"
#include "test_support.hpp"

using namespace promanim;
using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

namespace {

std::vector<fs::path> all_rigs() {
    std::vector<fs::path> rigs{test::bundled_rig()};
    if (auto shared = test::shared_dir()) {
        for (const char* name : {"RobotExpressive.glb", "RobotExpressive_meshopt.glb", "Godette_vrm_v4.vrm", "Fox.glb",
                                 "SimpleSkin.gltf"})
            rigs.push_back(*shared / "rigs" / name);
    } else {
        WARN("../shared is absent: only the bundled rig is round-tripped");
    }
    return rigs;
}

// A small animation touching a node rotation and, where the rig has morph targets, a weights channel.
Tracks sample_tracks(const Rig& rig) {
    Tracks t;
    t.fps = 30.0;
    t.last_frame = 30;
    // A joint if the rig has one (animating a skinned mesh node is a validator error), else node 0.
    int node = 0;
    for (std::size_t n = 0; n < rig.nodes.size(); ++n)
        if (rig.nodes[n].is_joint) {
            node = static_cast<int>(n);
            break;
        }
    Track r;
    r.node = node;
    r.path = TrackPath::Rotation;
    r.components = 4;
    r.frames = {0, 15, 30};
    r.values = {0, 0, 0, 1, 0.0998f, 0, 0, 0.995f, 0, 0, 0, 1};
    for (int i = 0; i < 3; ++i) {
        float* q = &r.values[static_cast<std::size_t>(4 * i)];
        const float len = std::sqrt(q[0] * q[0] + q[3] * q[3]);
        q[0] /= len;
        q[3] /= len;
    }
    t.tracks.push_back(r);
    for (std::size_t n = 0; n < rig.nodes.size(); ++n) {
        if (rig.nodes[n].mesh < 0) continue;
        const std::size_t targets = rig.meshes[static_cast<std::size_t>(rig.nodes[n].mesh)].target_count;
        if (targets == 0) continue;
        Track w;
        w.node = static_cast<int>(n);
        w.path = TrackPath::Weights;
        w.components = targets;
        w.frames = {0, 30};
        w.values.assign(2 * targets, 0.0f);
        w.values[targets] = 1.0f;
        t.tracks.push_back(w);
        break;
    }
    return t;
}

// Bytes of buffer view `v` of a document, resolved through the reader (BIN chunk, data URI or file).
std::vector<std::uint8_t> view_bytes(const RigDocument& doc, std::size_t v) {
    const json& view = doc.source().json["bufferViews"][v];
    const auto& buffer = doc.source().buffers[view["buffer"].get<std::size_t>()];
    if (!buffer) return {};
    const std::size_t offset = view.value("byteOffset", std::size_t{0});
    const std::size_t length = view["byteLength"].get<std::size_t>();
    return {buffer->begin() + static_cast<std::ptrdiff_t>(offset),
            buffer->begin() + static_cast<std::ptrdiff_t>(offset + length)};
}

// "CODE /animations/3/samplers/0" -> "CODE /animations/4/samplers/0" for by = 1: the rig's clips move
// one place up when ours goes first.
std::string shift_animation_pointer(const std::string& issue, std::size_t by) {
    const std::string prefix = "/animations/";
    const std::size_t at = issue.find(prefix);
    if (at == std::string::npos) return issue;
    const std::size_t digits = at + prefix.size();
    std::size_t end = digits;
    while (end < issue.size() && std::isdigit(static_cast<unsigned char>(issue[end]))) ++end;
    if (end == digits) return issue;
    const std::size_t index = std::stoul(issue.substr(digits, end - digits));
    return issue.substr(0, digits) + std::to_string(index + by) + issue.substr(end);
}

bool points_into_animation(const std::string& issue, std::size_t index) {
    const std::string pointer = "/animations/" + std::to_string(index);
    const std::size_t at = issue.find(pointer);
    return at != std::string::npos && (at + pointer.size() == issue.size() || issue[at + pointer.size()] == '/');
}

// Validator codes (errors and warnings) with their counts, pointers left out: leaving data out renumbers
// accessors and buffer views, so only "no new kind of issue, and no more of one" can be compared.
std::map<std::string, int> validator_code_counts(const test::ValidatorReport& report) {
    test::require_validator_report(report);
    std::map<std::string, int> counts;
    for (const std::string& issue : report.codes_and_pointers) ++counts[issue.substr(0, issue.find(' '))];
    return counts;
}

std::set<std::string> validator_issues(const fs::path& file) {
    const auto report = test::validate_gltf(file);
    REQUIRE(report);
    return {report->codes_and_pointers.begin(), report->codes_and_pointers.end()};
}

void check_round_trip(const fs::path& rig_path, const std::string& extension, BufferStorage storage) {
    INFO("rig " << rig_path << " -> " << extension);
    const RigDocument in = read_rig(rig_path, RigLimits{});
    test::TempDir dir("roundtrip");
    const fs::path out = dir / ("out" + extension);
    WriteOptions options;
    options.gltf_buffers = storage;
    const WriteStats stats = write_animated_gltf(in, sample_tracks(in.rig()), options, out);
    CHECK(stats.channels >= 1);

    const RigDocument back = read_rig(out, RigLimits{});
    const json& a = in.source().json;
    const json& b = back.source().json;
    // Everything but the arrays the writer appends to is identical, key order included.
    for (const auto& item : a.items()) {
        const std::string& key = item.key();
        if (key == "accessors" || key == "bufferViews" || key == "animations" || key == "buffers" || key == "images")
            continue;
        INFO("top-level key " << key);
        CHECK(b.at(key) == item.value());
    }
    // Accessors and buffer views are kept, in order; new ones are appended. A GLB output may rebase
    // views onto its single BIN chunk (buffer and byteOffset change, the bytes do not, see below).
    const bool merged = b["buffers"].size() < a["buffers"].size() || (extension == ".glb" && a["buffers"].size() > 0 &&
                                                                      a["buffers"][0].contains("uri"));
    for (const char* key : {"accessors", "bufferViews"}) {
        if (!a.contains(key)) continue;
        INFO(key);
        REQUIRE(b[key].size() > a[key].size());
        for (std::size_t i = 0; i < a[key].size(); ++i) {
            json ai = a[key][i], bi = b[key][i];
            if (merged && std::string(key) == "bufferViews")
                for (json* j : {&ai, &bi}) {
                    j->erase("buffer");
                    j->erase("byteOffset");
                }
            CHECK(ai == bi);
        }
    }
    // Ours is animation 0 (what Blender makes active and viewers autoplay); the rig's own follow, in order.
    const std::size_t own = a.contains("animations") ? a["animations"].size() : 0;
    REQUIRE(b["animations"].size() == own + 1);
    CHECK(b["animations"][0]["name"] == "promanim");
    for (std::size_t i = 0; i < own; ++i) CHECK(b["animations"][i + 1] == a["animations"][i]);
    // Buffers keep their index and every extension (e.g. meshopt's fallback flag), unless a GLB output
    // merged them into its BIN chunk.
    if (!merged) {
        REQUIRE(b["buffers"].size() >= a["buffers"].size());
        for (std::size_t i = 0; i < a["buffers"].size(); ++i) {
            json ai = a["buffers"][i], bi = b["buffers"][i];
            for (json* j : {&ai, &bi}) {
                j->erase("uri");
                j->erase("byteLength");
            }
            CHECK(ai == bi);
        }
    } else {
        CHECK(b["buffers"].size() == 1);
        CHECK_FALSE(b["buffers"][0].contains("uri"));
    }
    // Every buffer view of the input keeps its bytes.
    for (std::size_t v = 0; v < a["bufferViews"].size(); ++v) {
        INFO("buffer view " << v);
        CHECK(view_bytes(back, v) == view_bytes(in, v));
    }
    // Images: same objects except that external files become data URIs with the same bytes.
    if (a.contains("images")) {
        for (std::size_t i = 0; i < a["images"].size(); ++i) {
            json ai = a["images"][i], bi = b["images"][i];
            ai.erase("uri");
            bi.erase("uri");
            CHECK(ai == bi);
        }
    }
    // Morph target names survive for three.js and Blender.
    REQUIRE(back.rig().meshes.size() == in.rig().meshes.size());
    for (std::size_t m = 0; m < in.rig().meshes.size(); ++m)
        CHECK(back.rig().meshes[m].target_names == in.rig().meshes[m].target_names);

    // The validator reports nothing for the output that it did not report for the input, and nothing
    // inside the added animation.
    const auto reports = test::validate_gltf_files({rig_path, out});  // one validator process for both
    REQUIRE(reports);  // the test cases require the tool before they start
    const test::ValidatorReport& input_report = (*reports)[0];
    const test::ValidatorReport& report = (*reports)[1];
    test::require_validator_report(input_report);
    test::require_validator_report(report);
    std::set<std::string> before;
    for (const std::string& issue : input_report.codes_and_pointers) before.insert(shift_animation_pointer(issue, 1));
    for (const std::string& issue : report.codes_and_pointers) {
        INFO("validator: " << issue);
        CHECK(before.count(issue) == 1);
        CHECK_FALSE(points_into_animation(issue, 0));
    }
}

}  // namespace

TEST_CASE("every rig round-trips through GLB with everything preserved", "[gltf]") {
    PROMANIM_REQUIRE_TOOL("gltf-validator");
    for (const fs::path& rig : all_rigs()) check_round_trip(rig, ".glb", BufferStorage::Sidecar);
}

TEST_CASE("rigs round-trip to .gltf with embedded and side-car buffers", "[gltf]") {
    PROMANIM_REQUIRE_TOOL("gltf-validator");
    for (const fs::path& rig : all_rigs()) {
        check_round_trip(rig, ".gltf", BufferStorage::Embedded);
        check_round_trip(rig, ".gltf", BufferStorage::Sidecar);
    }
}

TEST_CASE("the bundled rig has the skeleton morph targets and clips the profile relies on", "[gltf]") {
    PROMANIM_REQUIRE_TOOL("gltf-validator");
    const RigDocument doc = read_rig(test::bundled_rig(), RigLimits{});
    const Rig& rig = doc.rig();
    for (const char* joint : {"Hips", "Spine", "Chest", "Neck", "Head", "Jaw", "Eye_L", "Eye_R", "Shoulder_L",
                              "UpperArm_L", "ForeArm_L", "Hand_L", "UpperLeg_L", "LowerLeg_L", "Foot_L", "Foot_R"}) {
        INFO(joint);
        REQUIRE(rig.find_node(joint) >= 0);
        CHECK(rig.nodes[static_cast<std::size_t>(rig.find_node(joint))].is_joint);
    }
    for (const char* target : {"jawOpen", "mouthFunnel", "mouthPucker", "mouthClose", "eyeBlinkLeft", "eyeBlinkRight",
                               "browInnerUp", "browOuterUpLeft", "browOuterUpRight", "browDownLeft", "browDownRight",
                               "eyeLookUpLeft", "eyeLookOutRight", "viseme_aa", "viseme_E", "viseme_I", "viseme_O",
                               "viseme_U"}) {
        INFO(target);
        CHECK(rig.morph_target_users(target).size() == 1);
    }
    for (const char* clip : {"head_nod", "head_tilt_left", "head_tilt_right", "head_turn", "head_shake",
                             "body_shift_left", "body_shift_right", "body_lean", "arms_initial_pose", "arms_hands_lift",
                             "arms_head_scratch", "arms_right_hand_close", "arms_chin_scratch", "arms_beat_left",
                             "arms_beat_right", "legs_foot_shift", "legs_step"}) {
        INFO(clip);
        REQUIRE(rig.find_clip(clip) >= 0);
        const RigClip& c = rig.clips[static_cast<std::size_t>(rig.find_clip(clip))];
        CHECK(c.duration_s > 0.3);
        CHECK_FALSE(c.channels.empty());
        CHECK_FALSE(c.unavailable_reason.has_value());
    }
    const auto report = test::validate_gltf(test::bundled_rig());
    REQUIRE(report);
    INFO(report->raw);
    CHECK(report->errors == 0);
    CHECK(report->warnings == 0);
}

TEST_CASE("the bundled rig is reproducible from its generator", "[gltf]") {
    test::TempDir dir("makerig");
    const fs::path out = dir / "pim.glb";
    const auto r = test::run_program({PROMANIM_MAKE_RIG_EXE, out.string()});
    REQUIRE(r.exit_code == 0);
    CHECK(test::read_text(out) == test::read_text(test::bundled_rig()));
}

TEST_CASE("third-party rigs are read with their conventions", "[gltf]") {
    PROMANIM_REQUIRE_SHARED();
    const auto shared = test::shared_dir();
    const Rig robot = read_rig(*shared / "rigs" / "RobotExpressive.glb", RigLimits{}).rig();
    CHECK(robot.find_clip("Yes") >= 0);
    CHECK(robot.morph_target_users("Surprised").size() == 1);
    CHECK(robot.nodes[static_cast<std::size_t>(robot.find_node("Head"))].is_joint);

    // Godette keeps its morph names in primitive extras.
    const Rig godette = read_rig(*shared / "rigs" / "Godette_vrm_v4.vrm", RigLimits{}).rig();
    CHECK(godette.morph_target_users("blink_left").size() == 1);


    const Rig simple = read_rig(*shared / "rigs" / "SimpleSkin.gltf", RigLimits{}).rig();
    CHECK(simple.clips.size() == 1);
    CHECK(simple.nodes.size() == 3);
}

namespace {


std::string triangle_data_uri() {
    const std::vector<float> v{0, 0, 0, 1, 0, 0, 0, 1, 0};
    Bytes b(36);
    std::memcpy(b.data(), v.data(), 36);
    return encode_data_uri(b, "application/octet-stream");
}

void expect_rig_error(const fs::path& file, const std::string& phrase) {
    try {
        read_rig(file, RigLimits{});
        FAIL("no error for " << file);
    } catch (const Error& e) {
        INFO(e.what());
        CHECK(e.kind() == ErrorKind::Rig);
        CHECK_THAT(e.what(), Catch::Contains(file.string()));
        CHECK_THAT(e.what(), Catch::Contains(phrase));
    }
}

}  // namespace

TEST_CASE("unsafe and broken rigs are refused with a message naming the file", "[gltf]") {
    test::TempDir dir("badrig");
    auto write = [&](const std::string& name, const json& j) {
        test::write_text(dir / name, j.dump());
        return dir / name;
    };
    REQUIRE_NOTHROW(read_rig(write("ok.gltf", test::minimal_gltf(triangle_data_uri())), RigLimits{}));

    expect_rig_error(write("parent.gltf", test::minimal_gltf("../secret.bin")), "outside the rig's folder");
    expect_rig_error(write("encoded.gltf", test::minimal_gltf("%2e%2e/secret.bin")), "outside the rig's folder");
    expect_rig_error(write("absolute.gltf", test::minimal_gltf("/etc/passwd")), "absolute path");
    expect_rig_error(write("remote.gltf", test::minimal_gltf("http://example.invalid/a.bin")), "scheme");
    expect_rig_error(write("missing.gltf", test::minimal_gltf("nothere.bin")), "not found");
    expect_rig_error(write("notbase64.gltf", test::minimal_gltf("data:application/octet-stream;base64,@@@@")), "base64");
    expect_rig_error(write("plain.gltf", test::minimal_gltf("data:application/octet-stream,abc")), "not base64");

    json short_buffer = test::minimal_gltf(triangle_data_uri());
    short_buffer["buffers"][0]["byteLength"] = 72;
    short_buffer["bufferViews"][0]["byteLength"] = 72;
    expect_rig_error(write("short.gltf", short_buffer), "only 36 are present");

    json past = test::minimal_gltf(triangle_data_uri());
    past["accessors"][0]["count"] = 4;
    expect_rig_error(write("past.gltf", past), "points past its buffer view");

    json cyclic = test::minimal_gltf(triangle_data_uri());
    cyclic["nodes"] = json::array({json{{"children", {1}}}, json{{"children", {0}}}});
    expect_rig_error(write("cyclic.gltf", cyclic), "cycle");

    json self = test::minimal_gltf(triangle_data_uri());
    self["nodes"] = json::array({json{{"children", {0}}}});
    expect_rig_error(write("self.gltf", self), "own child");

    json mismatch = test::minimal_gltf(triangle_data_uri());
    mismatch["meshes"][0]["primitives"] = json::array(
        {json{{"attributes", {{"POSITION", 0}}}, {"targets", json::array({json{{"POSITION", 0}}})}},
         json{{"attributes", {{"POSITION", 0}}}}});
    expect_rig_error(write("targets.gltf", mismatch), "morph targets");

    test::write_text(dir / "notjson.gltf", "{ this is not json");
    expect_rig_error(dir / "notjson.gltf", "not valid glTF JSON");
    test::write_text(dir / "empty.glb", "");
    expect_rig_error(dir / "empty.glb", "empty");
    expect_rig_error(dir / "nothere.glb", "not found");
    expect_rig_error(dir.path(), "is a directory");

    json no_version = test::minimal_gltf(triangle_data_uri());
    no_version.erase("asset");
    expect_rig_error(write("noasset.gltf", no_version), "asset.version");

    // A GLB whose length field disagrees with the file.
    const std::string json_text = test::minimal_gltf(triangle_data_uri()).dump();
    std::vector<std::uint8_t> glb = make_glb(json_text, nullptr);
    glb[8] = static_cast<std::uint8_t>(glb[8] + 4);
    std::ofstream(dir / "length.glb", std::ios::binary).write(reinterpret_cast<const char*>(glb.data()),
                                                              static_cast<std::streamsize>(glb.size()));
    expect_rig_error(dir / "length.glb", "length field");

    RigLimits tight;
    tight.max_nodes = 0;
    try {
        read_rig(write("limit.gltf", test::minimal_gltf(triangle_data_uri())), tight);
        FAIL("node limit not enforced");
    } catch (const Error& e) {
        CHECK_THAT(e.what(), Catch::Contains("--max-nodes"));
    }
}

TEST_CASE("external buffers and images beside a .gltf are carried into a GLB output", "[gltf]") {
    test::TempDir dir("external");
    const std::vector<float> v{0, 0, 0, 1, 0, 0, 0, 1, 0};
    std::ofstream(dir / "tri angle.bin", std::ios::binary).write(reinterpret_cast<const char*>(v.data()), 36);
    const std::string png("\x89PNG\r\n\x1a\n-not-decoded-", 21);
    test::write_text(dir / "tex.png", png);
    json doc = test::minimal_gltf("tri%20angle.bin");
    doc["images"] = json::array({json{{"uri", "tex.png"}}});
    test::write_text(dir / "in.gltf", doc.dump());

    const RigDocument in = read_rig(dir / "in.gltf", RigLimits{});
    const fs::path out = dir / "out.glb";
    write_animated_gltf(in, sample_tracks(in.rig()), WriteOptions{}, out);
    const RigDocument back = read_rig(out, RigLimits{});
    CHECK(view_bytes(back, 0) == view_bytes(in, 0));
    // The image moved into the BIN chunk as a buffer view, bytes unchanged, never decoded.
    const auto& image = back.source().json["images"][0];
    CHECK_FALSE(image.contains("uri"));
    CHECK(image["mimeType"] == "image/png");
    const std::vector<std::uint8_t> bytes = view_bytes(back, image["bufferView"].get<std::size_t>());
    CHECK(std::string(bytes.begin(), bytes.end()) == png);
    CHECK(back.source().json["buffers"].size() == 1);

    // A .gltf output embeds it as a data URI instead.
    const fs::path out_gltf = dir / "out.gltf";
    WriteOptions embedded;
    embedded.gltf_buffers = BufferStorage::Embedded;
    write_animated_gltf(in, sample_tracks(in.rig()), embedded, out_gltf);
    const std::string uri = read_rig(out_gltf, RigLimits{}).source().json["images"][0]["uri"].get<std::string>();
    CHECK(uri.rfind("data:image/png;base64,", 0) == 0);
    const auto decoded = decode_data_uri(uri, "image", out_gltf);
    REQUIRE(decoded);
    CHECK(std::string(decoded->begin(), decoded->end()) == png);
}

TEST_CASE("a failed write leaves no file behind", "[gltf]") {
    const RigDocument in = read_rig(test::bundled_rig(), RigLimits{});
    test::TempDir dir("failwrite");
    CHECK_THROWS_AS(write_animated_gltf(in, sample_tracks(in.rig()), WriteOptions{}, dir / "nofolder" / "out.glb"),
                    Error);
    CHECK_THROWS_AS(write_animated_gltf(in, sample_tracks(in.rig()), WriteOptions{}, dir / "out.fbx"), Error);
    CHECK(fs::is_empty(dir.path()));
}

namespace {

std::size_t count_of(const json& doc, const char* key) { return doc.contains(key) ? doc[key].size() : 0; }

// Every primitive attribute, index and morph target accessor of `a` has the same description and the
// same bytes in `b` (found through the renumbered index at the same place in the mesh).
void check_same_geometry(const RigDocument& in, const RigDocument& out) {
    const json& a = in.source().json;
    const json& b = out.source().json;
    REQUIRE(count_of(b, "meshes") == count_of(a, "meshes"));
    auto same_accessor = [&](const json& ia, const json& ib) {
        json da = a["accessors"][ia.get<std::size_t>()], db = b["accessors"][ib.get<std::size_t>()];
        const auto va = da.value("bufferView", std::size_t{0}), vb = db.value("bufferView", std::size_t{0});
        CHECK(view_bytes(out, vb) == view_bytes(in, va));
        if (da.contains("bufferView")) {
            // Compressed views keep their meshopt description (offsets into the packed buffer may change).
            json ea = a["bufferViews"][va], eb = b["bufferViews"][vb];
            for (json* e : {&ea, &eb}) {
                e->erase("buffer");
                e->erase("byteOffset");
                if (e->contains("extensions") && (*e)["extensions"].contains("EXT_meshopt_compression")) {
                    (*e)["extensions"]["EXT_meshopt_compression"].erase("byteOffset");
                    (*e)["extensions"]["EXT_meshopt_compression"].erase("buffer");
                }
            }
            CHECK(ea == eb);
        }
        da.erase("bufferView");
        db.erase("bufferView");
        CHECK(da == db);
    };
    for (std::size_t m = 0; m < count_of(a, "meshes"); ++m)
        for (std::size_t p = 0; p < a["meshes"][m]["primitives"].size(); ++p) {
            INFO("mesh " << m << " primitive " << p);
            const json& pa = a["meshes"][m]["primitives"][p];
            const json& pb = b["meshes"][m]["primitives"][p];
            for (const auto& attr : pa["attributes"].items()) same_accessor(attr.value(), pb["attributes"][attr.key()]);
            if (pa.contains("indices")) same_accessor(pa["indices"], pb["indices"]);
            for (std::size_t t = 0; t < count_of(pa, "targets"); ++t)
                for (const auto& attr : pa["targets"][t].items()) same_accessor(attr.value(), pb["targets"][t][attr.key()]);
        }
}

bool has_texture_reference(const json& value) {
    if (value.is_array()) {
        for (const json& item : value)
            if (has_texture_reference(item)) return true;
    }
    if (!value.is_object()) return false;
    for (const auto& item : value.items()) {
        const std::string& key = item.key();
        if (key.size() >= 7 && key.compare(key.size() - 7, 7, "Texture") == 0 && item.value().is_object()) return true;
        if (has_texture_reference(item.value())) return true;
    }
    return false;
}

}  // namespace

TEST_CASE("the baked animation can keep the old place after the rig's clips", "[gltf]") {
    const RigDocument in = read_rig(test::bundled_rig(), RigLimits{});
    test::TempDir dir("place");
    WriteOptions last;
    last.place = AnimationPlace::Last;
    write_animated_gltf(in, sample_tracks(in.rig()), last, dir / "last.glb");
    const json& a = in.source().json;
    const json b = read_rig(dir / "last.glb", RigLimits{}).source().json;
    const std::size_t own = a["animations"].size();
    REQUIRE(own > 1);
    REQUIRE(b["animations"].size() == own + 1);
    for (std::size_t i = 0; i < own; ++i) CHECK(b["animations"][i] == a["animations"][i]);
    CHECK(b["animations"][own]["name"] == "promanim");
}

TEST_CASE("outputs without the rig's clips or without textures drop the data only those used, validator-clean",
          "[gltf]") {
    PROMANIM_REQUIRE_TOOL("gltf-validator");
    std::vector<fs::path> rigs = all_rigs();
    if (auto shared = test::shared_dir()) rigs.push_back(*shared / "rigs" / "VALID_Asian_M_1_Casual.glb");
    test::TempDir dir("leaveout");
    // Each output next to the rig it came from, validated together at the end (one validator process).
    std::vector<std::pair<fs::path, fs::path>> rig_and_output;
    for (const fs::path& rig_path : rigs) {
        INFO("rig " << rig_path);
        const RigDocument in = read_rig(rig_path, RigLimits{});
        const json& a = in.source().json;
        const fs::path full = dir / (rig_path.stem().string() + ".full.glb");
        const WriteStats full_stats = write_animated_gltf(in, sample_tracks(in.rig()), WriteOptions{}, full);
        for (const bool clips : {true, false})
            for (const bool textures : {true, false}) {
                if (clips && textures) continue;
                INFO("source clips " << clips << ", textures " << textures);
                WriteOptions options;
                options.keep_rig_animations = clips;
                options.keep_textures = textures;
                for (const char* ext : {".glb", ".gltf"}) {
                    const fs::path out = dir / (rig_path.stem().string() + (clips ? "" : ".noclips") +
                                                (textures ? "" : ".notex") + ext);
                    options.gltf_buffers = BufferStorage::Embedded;
                    const WriteStats stats = write_animated_gltf(in, sample_tracks(in.rig()), options, out);
                    const RigDocument back = read_rig(out, RigLimits{});  // bounds of every accessor checked again
                    const json& b = back.source().json;
                    REQUIRE(count_of(b, "animations") >= 1);
                    CHECK(b["animations"][0]["name"] == "promanim");
                    CHECK(count_of(b, "animations") == 1 + (clips ? count_of(a, "animations") : 0));
                    if (!textures) {
                        for (const char* key : {"images", "textures", "samplers"}) CHECK_FALSE(b.contains(key));
                        CHECK(count_of(b, "materials") == count_of(a, "materials"));
                        if (b.contains("materials")) CHECK_FALSE(has_texture_reference(b["materials"]));
                        if (b.contains("extensionsRequired"))
                            for (const json& e : b["extensionsRequired"]) CHECK(e != "EXT_texture_webp");
                    }
                    // Only data the removed parts used went: every mesh keeps its accessors and bytes,
                    // and morph target names survive for the face.
                    check_same_geometry(in, back);
                    REQUIRE(back.rig().meshes.size() == in.rig().meshes.size());
                    for (std::size_t m = 0; m < in.rig().meshes.size(); ++m)
                        CHECK(back.rig().meshes[m].target_names == in.rig().meshes[m].target_names);
                    // Something was left out, so the GLB is smaller than the full one.
                    const bool had = (!clips && count_of(a, "animations") > 0) || (!textures && count_of(a, "images") > 0);
                    if (std::string(ext) == ".glb" && had) CHECK(stats.bytes_written < full_stats.bytes_written);
                    rig_and_output.emplace_back(rig_path, out);
                }
            }
    }
    // No new kind of validator issue and no more of an old one (removed clips take theirs).
    std::vector<fs::path> files(rigs.begin(), rigs.end());
    for (const auto& [rig, out] : rig_and_output) files.push_back(out);
    const auto reports = test::validate_gltf_files(files);
    REQUIRE(reports);
    std::map<fs::path, std::map<std::string, int>> before;
    for (std::size_t r = 0; r < rigs.size(); ++r) before[rigs[r]] = validator_code_counts((*reports)[r]);
    for (std::size_t i = 0; i < rig_and_output.size(); ++i) {
        const auto& [rig, out] = rig_and_output[i];
        INFO("output " << out << " of " << rig);
        const auto& had = before.at(rig);
        for (const auto& [code, n] : validator_code_counts((*reports)[rigs.size() + i])) {
            INFO("validator code " << code);
            CHECK(n <= (had.count(code) ? had.at(code) : 0));
        }
    }
}

TEST_CASE("a rig whose KHR_interactivity graphs may index animations keeps its clips' indices", "[gltf]") {
    test::TempDir dir("interactivity");
    // The bundled rig as .gltf with embedded buffers (no animation added: empty tracks), then declaring
    // KHR_interactivity.
    const RigDocument bundled = read_rig(test::bundled_rig(), RigLimits{});
    WriteOptions embedded;
    embedded.gltf_buffers = BufferStorage::Embedded;
    write_animated_gltf(bundled, Tracks{}, embedded, dir / "plain.gltf");
    json doc = json::parse(test::read_text(dir / "plain.gltf"));
    REQUIRE(doc["animations"].size() == bundled.source().json["animations"].size());
    doc["extensionsUsed"] = json::array({"KHR_interactivity"});
    test::write_text(dir / "in.gltf", doc.dump());
    const RigDocument in = read_rig(dir / "in.gltf", RigLimits{});
    const WriteStats stats = write_animated_gltf(in, sample_tracks(in.rig()), WriteOptions{}, dir / "out.glb");
    const json out = read_rig(dir / "out.glb", RigLimits{}).source().json;
    REQUIRE(out["animations"].size() == doc["animations"].size() + 1);
    CHECK(out["animations"].back()["name"] == "promanim");
    CHECK(out["animations"][0] == doc["animations"][0]);
    REQUIRE(stats.warnings.size() == 1);
    CHECK_THAT(stats.warnings[0], Catch::Contains("KHR_interactivity"));
}

TEST_CASE("symbolic links that lead out of the rig's folder are refused, links inside it are followed", "[gltf]") {
    // Rigs arrive as unpacked archives: a link named like a texture or buffer must not hand any
    // readable file of the machine to the output (docs/security.md, "Rig confinement").
    test::TempDir outside("confine-outside");
    test::TempDir dir("confine");
    const std::vector<float> v{0, 0, 0, 1, 0, 0, 0, 1, 0};
    const std::string secret = "root:x:0:0:secret-line-that-must-not-leak\n";
    test::write_text(outside / "secret.txt", secret);
    std::ofstream(outside / "tri.bin", std::ios::binary).write(reinterpret_cast<const char*>(v.data()), 36);
    std::ofstream(dir / "tri.bin", std::ios::binary).write(reinterpret_cast<const char*>(v.data()), 36);
    fs::create_directories(dir / "sub");
    std::ofstream(dir / "sub" / "real.bin", std::ios::binary).write(reinterpret_cast<const char*>(v.data()), 36);

    fs::create_symlink(outside / "secret.txt", dir / "leak.png");          // an image link to a file outside
    fs::create_symlink(outside / "tri.bin", dir / "buffer-link.bin");     // a buffer link to a file outside
    fs::create_directory_symlink(outside.path(), dir / "textures");       // a folder link
    fs::create_symlink("sub/real.bin", dir / "inside.bin");               // relative, stays inside
    fs::create_symlink("/etc/passwd", dir / "passwd.png");                // absolute, to a system file

    auto with_image = [&](const std::string& name, const std::string& image_uri) {
        json doc = test::minimal_gltf("tri.bin");
        doc["images"] = json::array({json{{"uri", image_uri}}});
        test::write_text(dir / name, doc.dump());
        return dir / name;
    };
    auto with_buffer = [&](const std::string& name, const std::string& buffer_uri) {
        test::write_text(dir / name, test::minimal_gltf(buffer_uri).dump());
        return dir / name;
    };
    auto refused = [&](const fs::path& rig, const std::string& uri, const std::string& destination) {
        INFO(rig.filename().string());
        try {
            (void)read_rig(rig, RigLimits{});
            FAIL("a link out of the folder was read");
        } catch (const Error& e) {
            CHECK(e.kind() == ErrorKind::Rig);
            CHECK_THAT(e.what(), Catch::Contains("\"" + uri + "\"") && Catch::Contains("leads outside the rig's folder") &&
                                     Catch::Contains(destination));
        }
    };
    refused(with_image("image.gltf", "leak.png"), "leak.png", (outside / "secret.txt").string());
    refused(with_image("system.gltf", "passwd.png"), "passwd.png", "/etc/passwd");
    refused(with_image("folder.gltf", "textures/secret.txt"), "textures/secret.txt", (outside / "secret.txt").string());
    refused(with_buffer("buffer.gltf", "buffer-link.bin"), "buffer-link.bin", (outside / "tri.bin").string());

    // A link that stays inside the folder is an ordinary file.
    const RigDocument inside = read_rig(with_buffer("inside.gltf", "inside.bin"), RigLimits{});
    CHECK(inside.source().buffers.at(0)->size() == 36);

    // The documented escape hatch reads the link's target.
    RigLimits allow;
    allow.allow_links_outside_folder = true;
    const RigDocument allowed = read_rig(dir / "image.gltf", allow);
    const auto& image = allowed.source().external_images.at(0);
    REQUIRE(image);
    CHECK(std::string(image->begin(), image->end()) == secret);
}

namespace {

// A one-bone glTF whose rotation clip is stored as EXT_meshopt_compression does it for animations:
// key times in a plain view, rotations as 16-bit normalised quaternions through the QUATERNION filter
// and translations through the EXPONENTIAL filter, both attribute-coded into buffer 0, with a fallback
// buffer 1 that holds no data. Returns the JSON and the exact values that were encoded.
struct PackedClip {
    json doc;
    std::vector<float> times, rotations, translations;
};

constexpr std::size_t keys = 40;

PackedClip packed_clip() {
    PackedClip p;
    for (std::size_t k = 0; k < keys; ++k) {
        const float t = static_cast<float>(k) / 30.0f;
        p.times.push_back(t);
        const glm::quat q = glm::angleAxis(0.8f * std::sin(3.0f * t), glm::normalize(glm::vec3(0.3f, 1.0f, 0.2f)));
        p.rotations.insert(p.rotations.end(), {q.x, q.y, q.z, q.w});
        p.translations.insert(p.translations.end(), {0.1f * t, 1.5f + 0.02f * std::cos(t), -0.003f * t});
    }
    Bytes bin(keys * 4);
    std::memcpy(bin.data(), p.times.data(), bin.size());
    auto append_compressed = [&](const std::vector<std::uint8_t>& filtered, std::size_t stride) {
        std::vector<unsigned char> encoded(meshopt_encodeVertexBufferBound(keys, stride));
        encoded.resize(meshopt_encodeVertexBuffer(encoded.data(), encoded.size(), filtered.data(), keys, stride));
        while (bin.size() % 4) bin.push_back(0);
        const std::size_t offset = bin.size();
        bin.insert(bin.end(), encoded.begin(), encoded.end());
        return std::pair{offset, encoded.size()};
    };
    std::vector<std::uint8_t> quats(keys * 8), exps(keys * 12);
    meshopt_encodeFilterQuat(quats.data(), keys, 8, 12, p.rotations.data());
    meshopt_encodeFilterExp(exps.data(), keys, 12, 15, p.translations.data());
    const auto [q_offset, q_length] = append_compressed(quats, 8);
    const auto [t_offset, t_length] = append_compressed(exps, 12);
    auto compressed = [](std::size_t offset, std::size_t length, std::size_t stride, const char* filter) {
        return json{{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}, {"byteStride", stride},
                    {"count", keys}, {"mode", "ATTRIBUTES"}, {"filter", filter}};
    };
    p.doc = {
        {"asset", {{"version", "2.0"}}},
        {"extensionsUsed", {"EXT_meshopt_compression"}},
        {"extensionsRequired", {"EXT_meshopt_compression"}},
        {"scene", 0},
        {"scenes", json::array({json{{"nodes", {0}}}})},
        {"nodes", json::array({json{{"name", "Bone"}}})},
        {"buffers", json::array({json{{"byteLength", bin.size()}, {"uri", encode_data_uri(bin, "application/octet-stream")}},
                                 json{{"byteLength", keys * 20},
                                      {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}}})},
        {"bufferViews",
         json::array({json{{"buffer", 0}, {"byteLength", keys * 4}},
                      json{{"buffer", 1}, {"byteLength", keys * 8},
                           {"extensions", {{"EXT_meshopt_compression", compressed(q_offset, q_length, 8, "QUATERNION")}}}},
                      json{{"buffer", 1}, {"byteOffset", keys * 8}, {"byteLength", keys * 12},
                           {"extensions", {{"EXT_meshopt_compression", compressed(t_offset, t_length, 12, "EXPONENTIAL")}}}}})},
        {"accessors",
         json::array({json{{"bufferView", 0}, {"componentType", 5126}, {"count", keys}, {"type", "SCALAR"},
                           {"min", {p.times.front()}}, {"max", {p.times.back()}}},
                      json{{"bufferView", 1}, {"componentType", 5122}, {"normalized", true}, {"count", keys}, {"type", "VEC4"}},
                      json{{"bufferView", 2}, {"componentType", 5126}, {"count", keys}, {"type", "VEC3"}}})},
        {"animations", json::array({json{{"name", "Turn"},
                                         {"samplers", json::array({json{{"input", 0}, {"output", 1}}, json{{"input", 0}, {"output", 2}}})},
                                         {"channels", json::array({json{{"sampler", 0}, {"target", {{"node", 0}, {"path", "rotation"}}}},
                                                                   json{{"sampler", 1}, {"target", {{"node", 0}, {"path", "translation"}}}}})}}})},
    };
    return p;
}

// Angle between two rotations, degrees, whatever their sign (q and -q are the same rotation) and
// length (quantised quaternions are unit only to their precision, and a dot product of 1 - 1e-4
// would read as 0.8 deg).
double angle_deg(const float* a, const float* b) {
    double dot = 0.0, aa = 0.0, bb = 0.0;
    for (int i = 0; i < 4; ++i) {
        dot += double(a[i]) * b[i];
        aa += double(a[i]) * a[i];
        bb += double(b[i]) * b[i];
    }
    return 2.0 * std::acos(std::min(1.0, std::abs(dot) / std::sqrt(aa * bb))) * 180.0 / 3.14159265358979;
}

}  // namespace

TEST_CASE("EXT_meshopt_compression animation data is decoded within its filters' quantisation", "[gltf]") {
    test::TempDir dir("meshopt");
    const PackedClip packed = packed_clip();
    test::write_text(dir / "packed.gltf", packed.doc.dump());
    const Rig rig = read_rig(dir / "packed.gltf", RigLimits{}).rig();
    REQUIRE(rig.clips.size() == 1);
    const RigClip& clip = rig.clips[0];
    CHECK_FALSE(clip.unavailable_reason);
    REQUIRE(clip.channels.size() == 2);
    const ClipChannel& rotation = clip.channels[0];
    const ClipChannel& translation = clip.channels[1];
    CHECK(rotation.times == packed.times);  // a plain view: exact
    REQUIRE(rotation.values.size() == packed.rotations.size());
    // 12-bit quaternion components: about 1/(2^11 sqrt 2) per component, well under 0.1 deg.
    for (std::size_t k = 0; k < packed.times.size(); ++k)
        CHECK(angle_deg(&rotation.values[4 * k], &packed.rotations[4 * k]) < 0.1);
    REQUIRE(translation.values.size() == packed.translations.size());
    // A 15-bit mantissa with one exponent per vector: error below 2^-14 of the vector's largest component.
    for (std::size_t k = 0; k < packed.times.size(); ++k) {
        const float* want = &packed.translations[3 * k];
        const double scale = std::max({std::abs(want[0]), std::abs(want[1]), std::abs(want[2])});
        for (std::size_t c = 0; c < 3; ++c)
            CHECK(std::abs(translation.values[3 * k + c] - want[c]) <= scale / 16384.0);
    }
}

TEST_CASE("hostile EXT_meshopt_compression views are refused naming the file and the view", "[gltf]") {
    test::TempDir dir("meshopt-bad");
    int n = 0;
    auto expect = [&](auto&& edit, const std::string& phrase) {
        json doc = packed_clip().doc;
        edit(doc["bufferViews"][1]["extensions"]["EXT_meshopt_compression"], doc);
        const fs::path file = dir / ("bad" + std::to_string(n++) + ".gltf");
        test::write_text(file, doc.dump());
        INFO(phrase);
        expect_rig_error(file, "buffer view 1 (EXT_meshopt_compression)");
        expect_rig_error(file, phrase);
    };
    expect([](json& e, json&) { e["byteStride"] = 6; }, "byteStride 6 is not a multiple of 4");
    expect([](json& e, json&) { e["byteStride"] = 12; }, "byteStride 12 is not 8, as filter QUATERNION requires");
    expect([](json& e, json&) { e["byteStride"] = 260; e["filter"] = "NONE"; }, "byteStride 260 is not a multiple of 4");
    expect([](json& e, json&) { e["byteStride"] = 0; e["filter"] = "NONE"; }, "byteStride 0");
    expect([](json& e, json&) { e["count"] = 41; }, "count 41 times byteStride 8 is not the view's byteLength 320");
    expect([](json& e, json&) { e["count"] = 18446744073709551615ull; }, "is not the view's byteLength");
    expect([](json& e, json&) { e["count"] = -1; }, "\"count\" is not a non-negative integer");
    expect([](json& e, json&) { e.erase("count"); }, "has no \"count\"");
    expect([](json& e, json&) { e["mode"] = "PACKED"; }, "mode \"PACKED\" is not ATTRIBUTES");
    expect([](json& e, json&) { e["mode"] = 0; }, "\"mode\" is not a string");
    expect([](json& e, json&) { e["filter"] = "WAVELET"; }, "filter \"WAVELET\" is not NONE");
    expect([](json& e, json&) { e["mode"] = "TRIANGLES"; e["byteStride"] = 4; }, "filter QUATERNION is only allowed with mode ATTRIBUTES");
    expect([](json& e, json&) { e["filter"] = "OCTAHEDRAL"; e["byteStride"] = 12; }, "byteStride 12 is not 4 or 8");
    expect([](json&, json& doc) { doc["bufferViews"][1]["byteStride"] = 16; }, "differs from the view's own byteStride 16");
    expect([](json& e, json&) { e["byteLength"] = 1000000; }, "points past the end of buffer 0");
    expect([](json& e, json&) { e["buffer"] = 1; }, "names buffer 1, which holds no data");
    // A bitstream meshoptimizer rejects: the right length, but not its header.
    expect([](json& e, json&) { e["byteOffset"] = 0; }, "not a valid meshopt bitstream");
    expect([](json& e, json&) { e["byteLength"] = 20; }, "not a valid meshopt bitstream");

    // The decoded bytes count against the rig size limit.
    test::write_text(dir / "ok.gltf", packed_clip().doc.dump());
    RigLimits tight;
    // The file and its fallback buffer's declared 800 bytes fit; the 800 decoded bytes on top do not.
    tight.max_file_bytes = fs::file_size(dir / "ok.gltf") + 800 + 400;
    REQUIRE_NOTHROW(read_rig(dir / "ok.gltf", RigLimits{}));
    try {
        read_rig(dir / "ok.gltf", tight);
        FAIL("the decoded size was not capped");
    } catch (const Error& e) {
        CHECK_THAT(e.what(), Catch::Contains("--max-rig-bytes"));
    }
    // From the command line: exit 4 and the message.
    json doc = packed_clip().doc;
    doc["bufferViews"][1]["extensions"]["EXT_meshopt_compression"]["filter"] = "WAVELET";
    test::write_text(dir / "cli.gltf", doc.dump());
    const auto run = test::run_promanim({"inspect", (dir / "cli.gltf").string()});
    CHECK(run.exit_code == 4);
    CHECK_THAT(run.err, Catch::Contains("cli.gltf: buffer view 1 (EXT_meshopt_compression): filter \"WAVELET\""));
}

TEST_CASE("RobotExpressive_meshopt's clips decode to its uncompressed twin's keys", "[gltf]") {
    PROMANIM_REQUIRE_SHARED();
    const auto shared = test::shared_dir();
    const Rig robot = read_rig(*shared / "rigs" / "RobotExpressive.glb", RigLimits{}).rig();
    const Rig packed = read_rig(*shared / "rigs" / "RobotExpressive_meshopt.glb", RigLimits{}).rig();
    REQUIRE(packed.clips.size() == 14);
    REQUIRE(packed.clips.size() == robot.clips.size());
    double worst_angle = 0.0, worst_offset = 0.0, worst_weight = 0.0;
    for (std::size_t c = 0; c < robot.clips.size(); ++c) {
        const RigClip& a = robot.clips[c];
        const RigClip& b = packed.clips[c];
        INFO("clip " << a.name);
        CHECK_FALSE(b.unavailable_reason);
        CHECK(b.name == a.name);
        CHECK(b.duration_s == a.duration_s);
        REQUIRE(b.channels.size() == a.channels.size());
        for (std::size_t i = 0; i < a.channels.size(); ++i) {
            const ClipChannel& x = a.channels[i];
            const ClipChannel& y = b.channels[i];
            CHECK(y.node == x.node);
            CHECK(y.path == x.path);
            CHECK(y.step == x.step);
            CHECK(y.times == x.times);  // key times are stored unfiltered: exact
            REQUIRE(y.values.size() == x.values.size());
            for (std::size_t k = 0; k < x.times.size(); ++k) {
                const float* p = &x.values[k * x.components];
                const float* q = &y.values[k * y.components];
                if (x.path == TrackPath::Rotation) {
                    worst_angle = std::max(worst_angle, angle_deg(p, q));
                } else {
                    // The EXPONENTIAL filter gives a vector one exponent: its error scales with the
                    // vector's largest component.
                    double scale = 1e-6;
                    for (std::size_t j = 0; j < x.components; ++j) scale = std::max(scale, double(std::abs(p[j])));
                    for (std::size_t j = 0; j < x.components; ++j) {
                        const double d = std::abs(double(p[j]) - q[j]);
                        if (x.path == TrackPath::Weights) worst_weight = std::max(worst_weight, d);
                        else worst_offset = std::max(worst_offset, d / scale);
                    }
                }
            }
        }
    }
    INFO("worst rotation " << worst_angle << " deg, translation/scale " << worst_offset << " relative, weight " << worst_weight);
    // glTF-Transform stored the rotations as 16-bit normalised quaternions through the QUATERNION filter
    // (a component step of 1/32767: measured worst 0.0048 deg), translations and scales through the
    // EXPONENTIAL filter with a 12-bit mantissa per vector (rounding: 2^-11 of the largest component,
    // measured 4.8e-4) and the morph weights as plain floats (exact).
    CHECK(worst_angle < 0.01);
    CHECK(worst_offset < 1.0 / 1024.0);
    CHECK(worst_weight == 0.0);
}

TEST_CASE("RobotExpressive_meshopt schedules and animates exactly like RobotExpressive", "[gltf][slow]") {
    PROMANIM_REQUIRE_SHARED();
    PROMANIM_REQUIRE_TOOL("gltf-validator");
    const auto shared = test::shared_dir();
    test::TempDir dir("meshopt-twin");
    std::string schedules[2];
    int i = 0;
    for (const char* name : {"RobotExpressive", "RobotExpressive_meshopt"}) {
        const fs::path rig = *shared / "rigs" / (std::string(name) + ".glb");
        const fs::path out = dir / (std::string(name) + ".glb");
        const fs::path schedule = dir / (std::string(name) + ".schedule.json");
        const auto run = test::run_promanim({test::example_speech().string(), "--rig", rig.string(), "--profile",
                                             (test::source_dir() / "tests" / "profiles" / (std::string(name) + ".json")).string(),
                                             "-o", out.string(), "--schedule-out", schedule.string()});
        INFO(run.err);
        REQUIRE(run.exit_code == 0);
        schedules[i++] = test::read_text(schedule);
        if (std::string(name) == "RobotExpressive_meshopt") {
            // The compressed twin's output adds no validator issue to its input's.
            const std::set<std::string> before = validator_issues(rig);
            for (const std::string& issue : validator_issues(out)) {
                INFO("validator: " << issue);
                CHECK(before.count(issue) == 1);
            }
        }
    }
    CHECK_FALSE(schedules[0].empty());
    CHECK(schedules[0] == schedules[1]);
    // The schedule plays the rig's own clips (the compressed ones are no longer skipped).
    const json parsed = json::parse(schedules[1]);
    CHECK_FALSE(parsed["clips"].empty());
}

// ---- VRM animation output (.vrma) and the bundled VRM 1.0 avatar --------------------------------------

namespace {

struct GlbFile {
    json doc;
    std::vector<std::uint8_t> bin;
};

GlbFile read_glb_file(const fs::path& path) {
    const std::string text = test::read_text(path);
    const GlbChunks chunks = parse_glb(std::vector<std::uint8_t>(text.begin(), text.end()), path.string());
    return {json::parse(chunks.json), chunks.bin.value_or(std::vector<std::uint8_t>{})};
}

std::vector<float> accessor_floats(const GlbFile& g, std::size_t accessor) {
    const json& a = g.doc["accessors"][accessor];
    const json& v = g.doc["bufferViews"][a["bufferView"].get<std::size_t>()];
    const std::size_t components = a["type"] == "VEC4" ? 4 : a["type"] == "VEC3" ? 3 : 1;
    std::vector<float> out(a["count"].get<std::size_t>() * components);
    const std::size_t offset = v.value("byteOffset", std::size_t{0}) + a.value("byteOffset", std::size_t{0});
    REQUIRE(offset + out.size() * 4 <= g.bin.size());
    std::memcpy(out.data(), g.bin.data() + offset, out.size() * 4);
    return out;
}

// One channel of the file's animation: key times and values.
struct VrmaChannel {
    std::vector<float> times, values;
    std::size_t components = 0;
    // Linear interpolation of component c at time t (clamped to the keys).
    double at(double t, std::size_t c) const {
        if (t <= times.front()) return values[c];
        for (std::size_t k = 0; k + 1 < times.size(); ++k)
            if (t <= times[k + 1]) {
                const double u = (t - times[k]) / (times[k + 1] - times[k]);
                return values[k * components + c] + u * (values[(k + 1) * components + c] - values[k * components + c]);
            }
        return values[(times.size() - 1) * components + c];
    }
};

// Checks the VRMC_vrm_animation structure and returns every channel by (node, path).
std::map<std::pair<std::size_t, std::string>, VrmaChannel> check_vrma(const GlbFile& g) {
    const json& doc = g.doc;
    std::map<std::pair<std::size_t, std::string>, VrmaChannel> channels;
    REQUIRE(doc.contains("extensionsUsed"));
    CHECK(std::find(doc["extensionsUsed"].begin(), doc["extensionsUsed"].end(), "VRMC_vrm_animation") !=
          doc["extensionsUsed"].end());
    REQUIRE(doc["extensions"].contains("VRMC_vrm_animation"));
    const json& ext = doc["extensions"]["VRMC_vrm_animation"];
    CHECK(ext["specVersion"] == "1.0");
    const std::size_t nodes = doc["nodes"].size();
    REQUIRE(doc["animations"].size() == 1);
    for (const json& ch : doc["animations"][0]["channels"]) {
        const json& s = doc["animations"][0]["samplers"][ch["sampler"].get<std::size_t>()];
        CHECK(s["interpolation"] == "LINEAR");
        VrmaChannel c;
        c.times = accessor_floats(g, s["input"].get<std::size_t>());
        c.values = accessor_floats(g, s["output"].get<std::size_t>());
        c.components = c.values.size() / c.times.size();
        channels[{ch["target"]["node"].get<std::size_t>(), ch["target"]["path"].get<std::string>()}] = std::move(c);
    }
    // Humanoid bones refer to nodes named after them, with identity rest rotations; only the hips translate.
    const json& bones = ext["humanoid"]["humanBones"];
    for (const char* required : {"hips", "spine", "head", "leftUpperArm", "leftLowerArm", "leftHand", "rightUpperArm",
                                 "rightLowerArm", "rightHand", "leftUpperLeg", "rightFoot"})
        CHECK(bones.contains(required));
    for (const auto& [name, bone] : bones.items()) {
        const std::size_t n = bone["node"].get<std::size_t>();
        REQUIRE(n < nodes);
        CHECK(doc["nodes"][n]["name"] == name);
        CHECK_FALSE(doc["nodes"][n].contains("rotation"));
        if (name != "leftEye" && name != "rightEye") CHECK(channels.count({n, "rotation"}) == 1);
        CHECK(channels.count({n, "translation"}) == (name == "hips" ? 1u : 0u));
    }
    const std::size_t hips = bones["hips"]["node"].get<std::size_t>();
    CHECK(doc["nodes"][hips]["translation"][1].get<double>() > 0.5);  // standing: VRM's T-pose has the hips up
    // Expressions: the eight presets at least, each a node animated on translation x within 0..1.
    const json& presets = ext["expressions"]["preset"];
    for (const char* e : {"aa", "ih", "ou", "ee", "oh", "blink", "blinkLeft", "blinkRight"}) CHECK(presets.contains(e));
    for (const char* group : {"preset", "custom"}) {
        if (!ext["expressions"].contains(group)) continue;
        for (const auto& [name, e] : ext["expressions"][group].items()) {
            INFO("expression " << name);
            const std::size_t n = e["node"].get<std::size_t>();
            REQUIRE(n < nodes);
            REQUIRE(channels.count({n, "translation"}) == 1);
            CHECK(channels.count({n, "rotation"}) == 0);
            const VrmaChannel& c = channels.at({n, "translation"});
            for (std::size_t k = 0; k < c.times.size(); ++k) {
                CHECK(c.values[3 * k] >= 0.0f);
                CHECK(c.values[3 * k] <= 1.0f);
                CHECK(c.values[3 * k + 1] == 0.0f);
                CHECK(c.values[3 * k + 2] == 0.0f);
            }
        }
    }
    const std::size_t look_at = ext["lookAt"]["node"].get<std::size_t>();
    REQUIRE(look_at < nodes);
    CHECK(channels.count({look_at, "rotation"}) == 1);
    return channels;
}

double largest_turn_deg(const VrmaChannel& c) {
    double worst = 0.0;
    for (std::size_t k = 0; k < c.times.size(); ++k)
        worst = std::max(worst, 2.0 * std::acos(std::min(1.0, std::abs(static_cast<double>(c.values[4 * k + 3])))) * 180.0 / 3.14159265358979);
    return worst;
}

}  // namespace

TEST_CASE("the bundled VRM 1.0 avatar is reproducible, validator-clean and bound in a T-pose", "[gltf][vrma]") {
    const fs::path vrm = test::source_dir() / "rigs" / "pim.vrm";
    test::TempDir dir("makevrm");
    const auto r = test::run_program({PROMANIM_MAKE_RIG_EXE, (dir / "pim.vrm").string()});
    REQUIRE(r.exit_code == 0);
    CHECK(test::read_text(dir / "pim.vrm") == test::read_text(vrm));
    const RigDocument doc = read_rig(vrm, RigLimits{});
    const json& ext = doc.source().json["extensions"]["VRMC_vrm"];
    CHECK(ext["specVersion"] == "1.0");
    CHECK(ext["meta"]["licenseUrl"] == "https://vrm.dev/licenses/1.0/");
    CHECK(ext["humanoid"]["humanBones"]["hips"]["node"] == doc.rig().find_node("Hips"));
    CHECK(ext["lookAt"]["type"] == "bone");
    const json& aa = ext["expressions"]["preset"]["aa"]["morphTargetBinds"][0];
    const Rig& rig = doc.rig();
    CHECK(rig.meshes[static_cast<std::size_t>(rig.nodes[aa["node"].get<std::size_t>()].mesh)].target_names[aa["index"].get<std::size_t>()] ==
          "viseme_aa");
    // T-pose: each arm's shoulder-to-wrist chain is horizontal and straight out to its side.
    for (const char* side : {"_L", "_R"}) {
        const glm::vec3 upper(rig.rest_world_matrix(rig.find_node(std::string("UpperArm") + side))[3]);
        const glm::vec3 hand(rig.rest_world_matrix(rig.find_node(std::string("Hand") + side))[3]);
        CHECK(std::abs(hand.y - upper.y) < 1e-4f);
        CHECK(std::abs(std::abs(hand.x - upper.x) - 0.53f) < 1e-4f);
    }
    const auto report = test::validate_gltf(vrm);
    REQUIRE(report);
    INFO(report->raw);
    CHECK(report->errors == 0);
    CHECK(report->warnings == 0);
}

TEST_CASE("a .vrma of the bundled VRM avatar: VRMC_vrm_animation 1.0 baked from the schedule, deterministic",
          "[gltf][vrma]") {
    const fs::path vrm = test::source_dir() / "rigs" / "pim.vrm";
    test::TempDir dir("vrma");
    const std::string profile = (dir / "p.json").string();
    REQUIRE(test::run_promanim({"init-profile", "--rig", vrm.string(), "-o", profile}).exit_code == 0);
    const std::string speech = test::example_speech().string();
    const auto first = test::run_promanim({speech, "--rig", vrm.string(), "--profile", profile, "-o", (dir / "a.vrma").string(),
                                           "--schedule-out", (dir / "s.json").string(), "--quiet"});
    REQUIRE(first.exit_code == 0);
    // Beside a glTF output (--vrma) and from the schedule (bake): the same bytes.
    const auto second = test::run_promanim({speech, "--rig", vrm.string(), "--profile", profile, "-o",
                                            (dir / "out.vrm").string(), "--vrma", (dir / "b.vrma").string(), "--quiet"});
    REQUIRE(second.exit_code == 0);
    CHECK(fs::exists(dir / "out.vrm"));
    CHECK(test::read_text(dir / "a.vrma") == test::read_text(dir / "b.vrma"));
    const auto baked = test::run_promanim({"bake", "--schedule", (dir / "s.json").string(), "--rig", vrm.string(), "--profile",
                                           profile, "-o", (dir / "c.vrma").string(), "--quiet"});
    REQUIRE(baked.exit_code == 0);
    CHECK(test::read_text(dir / "a.vrma") == test::read_text(dir / "c.vrma"));

    const GlbFile g = read_glb_file(dir / "a.vrma");
    const auto channels = check_vrma(g);
    const json& ext = g.doc["extensions"]["VRMC_vrm_animation"];
    auto channel = [&](const json& ref, const char* path) -> const VrmaChannel& {
        return channels.at({ref["node"].get<std::size_t>(), path});
    };
    const json schedule = json::parse(test::read_text(dir / "s.json"));
    // The lids are shut at the end of each blink's closing and open half a second before it.
    // Both-eye blinks go to the both-eye expression.
    const VrmaChannel& blink = channel(ext["expressions"]["preset"]["blink"], "translation");
    REQUIRE(schedule["blinks"].size() > 3);
    for (const json& b : schedule["blinks"]) {
        const double shut = b["start_s"].get<double>() + b["close_s"].get<double>();
        INFO("blink at " << b["start_s"].get<double>());
        CHECK(blink.at(shut, 0) > 0.9);
    }
    const double first_blink = schedule["blinks"][0]["start_s"].get<double>();
    if (first_blink > 0.3) CHECK(blink.at(first_blink - 0.2, 0) < 0.01);
    // The mouth opens with the jaw curve; the head and an arm move; the eyes look around.
    const VrmaChannel& aa = channel(ext["expressions"]["preset"]["aa"], "translation");
    double aa_peak = 0.0;
    for (std::size_t k = 0; k < aa.times.size(); ++k) aa_peak = std::max(aa_peak, static_cast<double>(aa.values[3 * k]));
    CHECK(aa_peak > 0.3);
    const json& jaw = schedule["jaw_open"];
    for (std::size_t i = 0; i < jaw["values"].size(); i += 50)
        if (jaw["values"][i].get<double>() < 1e-6) {
            const double t = jaw["start_s"].get<double>() + static_cast<double>(i) * jaw["step_s"].get<double>();
            bool vowel = false;
            for (const json& m : schedule["mouth"]) vowel = vowel || (t >= m["start_s"].get<double>() && t <= m["end_s"].get<double>());
            if (!vowel) CHECK(aa.at(t, 0) < 0.02);
        }
    CHECK(largest_turn_deg(channel(ext["humanoid"]["humanBones"]["head"], "rotation")) > 2.0);
    CHECK(largest_turn_deg(channel(ext["humanoid"]["humanBones"]["leftLowerArm"], "rotation")) > 2.0);
    CHECK(largest_turn_deg(channel(ext["lookAt"], "rotation")) > 1.0);

    const auto report = test::validate_gltf(dir / "a.vrma");
    REQUIRE(report);
    INFO(report->raw);
    CHECK(report->errors == 0);
    CHECK(report->warnings == 0);
}

TEST_CASE("a .vrma of Godette (VRM 0.x) names its bones in VRM 1.0 and is validator-clean", "[gltf][vrma]") {
    PROMANIM_REQUIRE_SHARED();
    const fs::path rig = *test::shared_dir() / "rigs" / "Godette_vrm_v4.vrm";
    const fs::path profile = test::source_dir() / "tests" / "profiles" / "Godette_vrm_v4.json";
    test::TempDir dir("vrma0");
    const auto run = test::run_promanim({test::example_speech().string(), "--rig", rig.string(), "--profile", profile.string(),
                                         "-o", (dir / "g.vrma").string(), "--quiet"});
    REQUIRE(run.exit_code == 0);
    const GlbFile g = read_glb_file(dir / "g.vrma");
    check_vrma(g);
    const json& bones = g.doc["extensions"]["VRMC_vrm_animation"]["humanoid"]["humanBones"];
    const RigDocument godette = read_rig(rig, RigLimits{});
    const VrmInfo info = read_vrm_info(godette);
    REQUIRE(info.version == 0);
    for (const auto& [name, node] : info.human_bones) {
        // VRM 0.x's thumb proximal is VRM 1.0's metacarpal, its intermediate 1.0's proximal.
        if (name == "leftThumbProximal") CHECK(bones.contains("leftThumbMetacarpal"));
        if (name == "leftThumbIntermediate") CHECK(bones.contains("leftThumbProximal"));
        if (name == "leftThumbIntermediate") CHECK_FALSE(bones.contains("leftThumbIntermediate"));
    }
    CHECK(bones.size() == info.human_bones.size());
    // Turned into VRM 1.0's +Z facing: the left hand is on +X.
    const glm::vec3 left(godette.rig().rest_world_matrix(godette.rig().find_node("hand.l_Armature"))[3]);
    CHECK(left.x < 0.0f);  // VRM 0.x faces -Z, its left is -X
    double x = 0.0;
    for (std::size_t n = bones["leftHand"]["node"].get<std::size_t>(); ;) {
        x += g.doc["nodes"][n]["translation"][0].get<double>();
        bool found = false;
        for (std::size_t p = 0; p < g.doc["nodes"].size(); ++p)
            if (g.doc["nodes"][p].contains("children"))
                for (const json& c : g.doc["nodes"][p]["children"])
                    if (c.get<std::size_t>() == n) {
                        n = p;
                        found = true;
                    }
        if (!found) break;
    }
    CHECK(x > 0.1);
    const auto report = test::validate_gltf(dir / "g.vrma");
    REQUIRE(report);
    INFO(report->raw);
    CHECK(report->errors == 0);
    CHECK(report->warnings == 0);
}

TEST_CASE("a VRM animation of a rig that is not a VRM is refused before anything is written", "[gltf][vrma]") {
    test::TempDir dir("vrmarefuse");
    const std::string speech = test::example_speech().string();
    const auto only = test::run_promanim({speech, "--rig", test::bundled_rig().string(), "--profile",
                                          test::bundled_profile().string(), "-o", (dir / "x.vrma").string()});
    CHECK(only.exit_code == 4);
    CHECK(only.err.find("pim.glb") != std::string::npos);
    CHECK(only.err.find("needs a VRM avatar") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "x.vrma"));
    const auto beside = test::run_promanim({speech, "--rig", test::bundled_rig().string(), "--profile",
                                            test::bundled_profile().string(), "-o", (dir / "x.glb").string(), "--vrma",
                                            (dir / "x.vrma").string()});
    CHECK(beside.exit_code == 4);
    CHECK_FALSE(fs::exists(dir / "x.glb"));
    CHECK_FALSE(fs::exists(dir / "x.vrma"));
    const auto wrong = test::run_promanim({speech, "--rig", test::bundled_rig().string(), "--profile",
                                           test::bundled_profile().string(), "-o", (dir / "x.glb").string(), "--vrma",
                                           (dir / "x.glb2").string()});
    CHECK(wrong.exit_code == 2);
    CHECK(fs::is_empty(dir.path()));
}
