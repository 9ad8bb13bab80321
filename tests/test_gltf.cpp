// glTF reader and writer: every shared rig and the bundled one round-trip with everything preserved,
// outputs add no validator issue, and unsafe or broken files are refused with a clear message.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <fstream>
#include <cctype>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "gltf/glb_container.hpp"
#include "gltf/gltf_source.hpp"
#include "promanim/error.hpp"
#include "promanim/gltf_writer.hpp"
#include "promanim/rig.hpp"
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
std::map<std::string, int> validator_code_counts(const fs::path& file) {
    const auto report = test::validate_gltf(file);
    REQUIRE(report);
    REQUIRE(report->errors >= 0);
    std::map<std::string, int> counts;
    for (const std::string& issue : report->codes_and_pointers) ++counts[issue.substr(0, issue.find(' '))];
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
    const auto report = test::validate_gltf(out);
    REQUIRE(report);  // the test cases require the tool before they start
    std::set<std::string> before;
    for (const std::string& issue : validator_issues(rig_path)) before.insert(shift_animation_pointer(issue, 1));
    for (const std::string& issue : report->codes_and_pointers) {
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

    // Meshopt-compressed clips cannot be sampled; the reader says so instead of failing.
    const Rig packed = read_rig(*shared / "rigs" / "RobotExpressive_meshopt.glb", RigLimits{}).rig();
    REQUIRE(packed.clips.size() == robot.clips.size());
    bool any_unavailable = false;
    for (const RigClip& c : packed.clips) any_unavailable |= c.unavailable_reason.has_value();
    CHECK(any_unavailable);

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
    for (const fs::path& rig_path : rigs) {
        INFO("rig " << rig_path);
        const RigDocument in = read_rig(rig_path, RigLimits{});
        const json& a = in.source().json;
        const std::map<std::string, int> before = validator_code_counts(rig_path);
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
                    // No new kind of validator issue and no more of an old one (removed clips take theirs).
                    for (const auto& [code, n] : validator_code_counts(out)) {
                        INFO("validator code " << code);
                        CHECK(n <= (before.count(code) ? before.at(code) : 0));
                    }
                }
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
