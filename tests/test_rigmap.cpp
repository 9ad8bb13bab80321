// Rig mapping: naming conventions (each with a test), role mapping by VRM bones, names and structure,
// face roles with their fallbacks, and init-profile + the main command on every shared rig.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>

#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "motion/pose.hpp"
#include "promanim/error.hpp"
#include "promanim/motion.hpp"
#include "promanim/profile.hpp"
#include "promanim/rig.hpp"
#include "promanim/rig_map.hpp"
#include "motion_figures.hpp"
#include "test_support.hpp"

using namespace promanim;
using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

namespace {

struct RigBuilder {
    Rig rig;
    int add(const std::string& name, int parent, glm::vec3 t) {
        RigNode n;
        n.name = name;
        n.parent = parent;
        n.translation = t;
        n.is_joint = true;
        rig.nodes.push_back(n);
        const int i = static_cast<int>(rig.nodes.size()) - 1;
        if (parent >= 0) rig.nodes[static_cast<std::size_t>(parent)].children.push_back(i);
        return i;
    }
    void face(const std::vector<std::string>& targets) {
        RigMesh m;
        m.name = "Face";
        m.target_count = targets.size();
        m.target_names = targets;
        m.default_weights.assign(targets.size(), 0.0f);
        rig.meshes.push_back(m);
        RigNode n;
        n.name = "FaceMesh";
        n.mesh = static_cast<int>(rig.meshes.size()) - 1;
        rig.nodes.push_back(n);
    }
};

// A humanoid whose joint names are `names[i]` (in the order hips, spine, chest, neck, head, then
// left shoulder, upper arm, lower arm, hand, right ..., left upper leg, lower leg, foot, right ...).
Rig humanoid(const std::vector<std::string>& names) {
    RigBuilder b;
    const int hips = b.add(names[0], -1, {0, 1, 0});
    const int spine = b.add(names[1], hips, {0, 0.1f, 0});
    const int chest = b.add(names[2], spine, {0, 0.15f, 0});
    const int neck = b.add(names[3], chest, {0, 0.2f, 0});
    b.add(names[4], neck, {0, 0.1f, 0});
    for (int side = 0; side < 2; ++side) {
        const float x = side == 0 ? 1.0f : -1.0f;
        const std::size_t o = 5 + static_cast<std::size_t>(side) * 4;
        const int sh = b.add(names[o], chest, {0.05f * x, 0.18f, 0});
        const int up = b.add(names[o + 1], sh, {0.1f * x, 0, 0});
        const int lo = b.add(names[o + 2], up, {0.25f * x, 0, 0});
        b.add(names[o + 3], lo, {0.25f * x, 0, 0});
    }
    for (int side = 0; side < 2; ++side) {
        const float x = side == 0 ? 1.0f : -1.0f;
        const std::size_t o = 13 + static_cast<std::size_t>(side) * 3;
        const int up = b.add(names[o], hips, {0.1f * x, -0.05f, 0});
        const int lo = b.add(names[o + 1], up, {0, -0.45f, 0});
        b.add(names[o + 2], lo, {0, -0.45f, 0});
    }
    return b.rig;
}

const Role kOrder[] = {Role::Hips, Role::Spine, Role::Chest, Role::Neck, Role::Head, Role::ShoulderL, Role::UpperArmL,
                       Role::LowerArmL, Role::HandL, Role::ShoulderR, Role::UpperArmR, Role::LowerArmR, Role::HandR,
                       Role::UpperLegL, Role::LowerLegL, Role::FootL, Role::UpperLegR, Role::LowerLegR, Role::FootR};

void check_all_roles(const Rig& rig, const RigMap& map, const std::string& how) {
    for (std::size_t i = 0; i < std::size(kOrder); ++i) {
        INFO(to_string(kOrder[i]));
        CHECK(map.node(kOrder[i]) == static_cast<int>(i));
        CHECK(map.how[static_cast<std::size_t>(kOrder[i])] == how);
    }
    (void)rig;
}

const FaceRole& face(const RigMap& map, const std::string& key) {
    for (const FaceRole& f : map.face)
        if (f.key == key) return f;
    FAIL("no face role " << key);
    return map.face.front();
}

std::string morph_of(const RigMap& map, const std::string& key, std::size_t i = 0) {
    const FaceRole& f = face(map, key);
    return i < f.channels.size() ? f.channels[i].target : std::string();
}

bool has_note(const RigMap& map, const std::string& part) {
    for (const std::string& n : map.notes)
        if (n.find(part) != std::string::npos) return true;
    return false;
}

}  // namespace

TEST_CASE("joint names: Mixamo with and without the mixamorig: prefix", "[rigmap]") {
    const std::vector<std::string> base{"Hips", "Spine", "Spine2", "Neck", "Head", "LeftShoulder", "LeftArm",
                                        "LeftForeArm", "LeftHand", "RightShoulder", "RightArm", "RightForeArm",
                                        "RightHand", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg",
                                        "RightFoot"};
    std::vector<std::string> prefixed;
    for (const std::string& n : base) prefixed.push_back("mixamorig:" + n);
    for (const auto& names : {base, prefixed}) {
        const Rig rig = humanoid(names);
        const RigMap map = map_rig(rig, VrmInfo{});
        check_all_roles(rig, map, "name");
    }
    CHECK(parse_joint_name("mixamorig:LeftForeArm").convention.find("Mixamo") != std::string::npos);
    CHECK(parse_joint_name("mixamorig:LeftForeArm").side == 'L');
    CHECK(parse_joint_name("mixamorig:LeftForeArm").stem == "forearm");
}

TEST_CASE("joint names: Blender .L/.R, _L/_R and .l/.r", "[rigmap]") {
    for (const std::string sep : {".L", "_L", ".l"}) {
        const std::string r = sep == ".l" ? ".r" : sep == "_L" ? "_R" : ".R";
        const Rig rig = humanoid({"Hips", "Spine", "Chest", "Neck", "Head", "Shoulder" + sep, "UpperArm" + sep,
                                  "LowerArm" + sep, "Hand" + sep, "Shoulder" + r, "UpperArm" + r, "LowerArm" + r,
                                  "Hand" + r, "Thigh" + sep, "Shin" + sep, "Foot" + sep, "Thigh" + r, "Shin" + r,
                                  "Foot" + r});
        INFO(sep);
        const RigMap map = map_rig(rig, VrmInfo{});
        check_all_roles(rig, map, "name");
        bool blender = false;
        for (const std::string& c : map.conventions) blender = blender || c.find("Blender " + sep) != std::string::npos;
        CHECK(blender);
    }
    CHECK(parse_joint_name("upper_arm.l_Armature").stem == "upperarm");
    CHECK(parse_joint_name("Foot.L_end").end_bone);
}

TEST_CASE("joint names: words with spaces and Rocketbox/Biped names", "[rigmap]") {
    const Rig words = humanoid({"Hips", "Spine", "Chest", "Neck", "Head", "Left shoulder", "Left upper arm",
                                "Left elbow", "Left wrist", "Right shoulder", "Right upper arm", "Right elbow",
                                "Right wrist", "Left thigh", "Left knee", "Left ankle", "Right thigh", "Right knee",
                                "Right ankle"});
    check_all_roles(words, map_rig(words, VrmInfo{}), "name");
    const Rig biped = humanoid({"Bip01 Pelvis", "Bip01 Spine", "Bip01 Spine2", "Bip01 Neck", "Bip01 Head",
                                "Bip01 L Clavicle", "Bip01 L UpperArm", "Bip01 L Forearm", "Bip01 L Hand",
                                "Bip01 R Clavicle", "Bip01 R UpperArm", "Bip01 R Forearm", "Bip01 R Hand",
                                "Bip01 L Thigh", "Bip01 L Calf", "Bip01 L Foot", "Bip01 R Thigh", "Bip01 R Calf",
                                "Bip01 R Foot"});
    const RigMap map = map_rig(biped, VrmInfo{});
    check_all_roles(biped, map, "name");
    CHECK(std::find(map.conventions.begin(), map.conventions.end(), "joint names: 3ds Max Biped / Rocketbox (Bip01 ...)") !=
          map.conventions.end());
}

TEST_CASE("unnamed joints are mapped by the skeleton's structure, or a note says why not", "[rigmap]") {
    std::vector<std::string> names;
    for (int i = 0; i < 19; ++i) names.push_back("Bone" + std::string(i < 10 ? "00" : "0") + std::to_string(i));
    const Rig rig = humanoid(names);
    const RigMap map = map_rig(rig, VrmInfo{});
    CHECK(map.node(Role::Hips) == 0);
    CHECK(map.node(Role::Chest) == 2);
    CHECK(map.node(Role::Neck) == 3);
    CHECK(map.node(Role::Head) == 4);
    CHECK(map.node(Role::UpperArmL) == 6);  // +X is the character's left (glTF faces +Z)
    CHECK(map.node(Role::HandR) == 12);
    CHECK(map.node(Role::FootL) == 15);
    CHECK(map.how[static_cast<std::size_t>(Role::Hips)] == "structure");

    RigBuilder two;
    two.add("", -1, {0, 1, 0});
    two.add("", 0, {0, 1, 0});
    const RigMap none = map_rig(two.rig, VrmInfo{});
    CHECK(none.node(Role::Hips) < 0);
    CHECK(has_note(none, "too few for a humanoid"));
}

TEST_CASE("an unnamed humanoid facing +X is mapped by structure, sides from its toes, named by index", "[rigmap]") {
    Rig rig = humanoid(std::vector<std::string>(19, ""));
    // Toes forward (+Z in the skeleton's frame), then the whole character turned to face world +X:
    // world x no longer tells left from right, the toes do.
    for (const int foot : {15, 18}) {
        RigNode toe;
        toe.parent = foot;
        toe.translation = {0, -0.05f, 0.12f};
        toe.is_joint = true;
        rig.nodes.push_back(toe);
        rig.nodes[static_cast<std::size_t>(foot)].children.push_back(static_cast<int>(rig.nodes.size()) - 1);
    }
    rig.nodes[0].rotation = glm::angleAxis(glm::radians(90.0f), glm::vec3(0, 1, 0));
    const RigMap map = map_rig(rig, VrmInfo{});
    check_all_roles(rig, map, "structure");
    CHECK(has_note(map, "left and right follow the toes"));
    CHECK(has_note(map, "which has no name: the profile names it \"#6\""));

    // The profile names every mapped node by index, and fits the rig.
    const json profile = json::parse(make_profile_json(rig, map, "unnamed"));
    CHECK(profile.at("gestures").at("head").at("nodes") == json::array({"#3", "#4"}));
    CHECK(profile.at("gaze").at("head_node") == "#4");
    CHECK(profile.at("gestures").at("arms").at("nodes").at(1) == "#6");
    CHECK_NOTHROW(check_profile_against_rig(parse_profile(profile.dump(), "unnamed.json"), rig));
}

TEST_CASE("a profile names a node by index, and one out of range is a profile error naming the JSON path", "[rigmap]") {
    const RigDocument doc = read_rig(test::bundled_rig(), RigLimits{});
    const Rig& rig = doc.rig();
    const int head = rig.find_node("Head");
    REQUIRE(head >= 0);
    CHECK(rig.find_node("#" + std::to_string(head)) == head);
    CHECK(rig.node_reference(head) == "Head");
    CHECK(rig.find_node("#" + std::to_string(rig.nodes.size())) == -1);
    CHECK(rig.find_node("#") == -1);
    CHECK(rig.find_node("#1x") == -1);
    json p = json::parse(test::read_text(test::bundled_profile()));
    p["gaze"]["head_node"] = "#" + std::to_string(head);
    CHECK_NOTHROW(check_profile_against_rig(parse_profile(p.dump(), "p.json"), rig));
    p["gaze"]["head_node"] = "#99999";
    try {
        check_profile_against_rig(parse_profile(p.dump(), "p.json"), rig);
        FAIL("an out-of-range node index was accepted");
    } catch (const Error& e) {
        CHECK(e.kind() == ErrorKind::Profile);
        CHECK_THAT(e.what(), Catch::Contains("gaze.head_node: node index #99999 is out of range (the rig has " +
                                             std::to_string(rig.nodes.size()) + " nodes"));
    }
    // From the command line: exit 5, no output.
    test::TempDir dir("nodeindex");
    test::write_text(dir / "p.json", p.dump());
    const auto run = test::run_promanim({test::example_speech().string(), "--rig", test::bundled_rig().string(),
                                         "--profile", (dir / "p.json").string(), "-o", (dir / "out.glb").string()});
    CHECK(run.exit_code == 5);
    CHECK_THAT(run.err, Catch::Contains("gaze.head_node: node index #99999 is out of range"));
    CHECK_FALSE(fs::exists(dir / "out.glb"));
}

TEST_CASE("face names: mesh affixes and Rocketbox side letters are read per mesh", "[rigmap]") {
    const MeshFaceNames face = mesh_face_names({"h_expressions.LeyeClose_h", "h_expressions.ReyeClose_h",
                                                "h_expressions.MouthOpen_h", "h_expressions.LLbrowUp_h",
                                                "h_expressions.Lips_h"});
    CHECK(face.prefix == "h_expressions.");
    CHECK(face.suffix == "_h");
    CHECK(face.keys == std::vector<std::string>{"eyeclose_l", "eyeclose_r", "mouthopen", "llbrowup", "lips"});
    const MeshFaceNames teeth = mesh_face_names({"h_teeth.t_MouthOpen_h", "h_teeth.t_AE_AA_h", "h_teeth.Up_tg_h"});
    CHECK(teeth.follower_keys == std::vector<std::string>{"mouthopen", "aeaa", ""});
    // Not stripped: a shared word before '_' (not a namespace), a shared side, a single name.
    CHECK(mesh_face_names({"Brow_Up", "Brow_Down", "Brow_Angry"}).keys ==
          std::vector<std::string>{"browup", "browdown", "browangry"});
    CHECK(mesh_face_names({"blink_L", "squint_L", "wide_L"}).keys ==
          std::vector<std::string>{"blink_l", "squint_l", "wide_l"});
    CHECK(mesh_face_names({"Face.jawOpen"}).keys == std::vector<std::string>{"facejawopen"});
    // ARKit names are unchanged by the per-mesh reading.
    CHECK(mesh_face_names({"eyeBlinkLeft", "eyeBlinkRight", "jawOpen"}).keys ==
          std::vector<std::string>{"eyeblink_l", "eyeblink_r", "jawopen"});
}

TEST_CASE("face: VALID's Rocketbox shapes map to blinks, brows, jaw and vowels, the teeth following", "[rigmap]") {
    PROMANIM_REQUIRE_SHARED();
    const RigDocument doc = read_rig(*test::shared_dir() / "rigs" / "VALID_Asian_M_1_Casual.glb", RigLimits{});
    const RigMap map = map_rig(doc.rig(), read_vrm_info(doc));
    auto channels = [&](const std::string& key) {
        std::vector<std::pair<std::string, double>> out;
        for (const FaceChannel& c : face(map, key).channels) {
            CHECK(c.kind == FaceChannel::Kind::Morph);
            out.emplace_back(c.target, c.max);
        }
        return out;
    };
    using Channels = std::vector<std::pair<std::string, double>>;
    CHECK(channels("blink_left") == Channels{{"h_expressions.LeyeClose_h", 1.0}});
    CHECK(channels("blink_right") == Channels{{"h_expressions.ReyeClose_h", 1.0}});
    CHECK(channels("brow_raise") == Channels{{"h_expressions.LbrowUp_h", 0.8}, {"h_expressions.RbrowUp_h", 0.8}});
    CHECK(channels("brow_frown") == Channels{{"h_expressions.LbrowDown_h", 0.7}, {"h_expressions.RbrowDown_h", 0.7}});
    CHECK(channels("jaw") == Channels{{"h_expressions.MouthOpen_h", 0.7}, {"h_teeth.t_MouthOpen_h", 0.7}});
    CHECK(channels("viseme_aa") == Channels{{"h_expressions.AE_AA_h", 0.7}, {"h_teeth.t_AE_AA_h", 0.7}});
    CHECK(channels("viseme_E") == Channels{{"h_expressions.Ax_E_h", 0.7}, {"h_teeth.t_Ax_E_h", 0.7}});
    CHECK(channels("viseme_I") == Channels{{"h_expressions.TD_I_h", 0.7}, {"h_teeth.t_TD_I_h", 0.7}});
    CHECK(channels("viseme_O") == Channels{{"h_expressions.AO_a_h", 0.7}, {"h_teeth.t_AO_a_h", 0.7}});
    CHECK(channels("viseme_U") == Channels{{"h_expressions.UW_U_h", 0.7}, {"h_teeth.t_UW_U_h", 0.7}});
    CHECK_FALSE(face(map, "jaw").fallback);
    CHECK_THAT(face(map, "jaw").source, Catch::Contains("moving with it: h_teeth.t_MouthOpen_h on mesh \"h_TeethDown\""));
    bool rocketbox = false, affixes = false;
    for (const std::string& c : map.conventions) {
        rocketbox |= c.find("Microsoft Rocketbox") != std::string::npos;
        affixes |= c.find("prefix \"h_expressions.\", suffix \"_h\"") != std::string::npos;
    }
    CHECK(rocketbox);
    CHECK(affixes);
    // The skeleton maps by its (Mixamo-like) names.
    for (const auto& [role, name] : {std::pair{Role::Hips, "Hips"}, {Role::Head, "Head"}, {Role::Neck, "Neck"},
                                     {Role::UpperArmL, "LeftArm"}, {Role::HandR, "RightHand"}, {Role::EyeL, "LeftEye"}})
        CHECK(map.node(role) == doc.rig().find_node(name));
}

TEST_CASE("the example animates VALID's face: blinks, brows, jaw and the teeth with it", "[rigmap][slow]") {
    PROMANIM_REQUIRE_SHARED();
    const fs::path rig = *test::shared_dir() / "rigs" / "VALID_Asian_M_1_Casual.glb";
    test::TempDir dir("valid");
    const auto init = test::run_promanim({"init-profile", "--rig", rig.string(), "-o", (dir / "p.json").string()});
    INFO(init.err);
    REQUIRE(init.exit_code == 0);
    const auto run = test::run_promanim({test::example_speech().string(), "--rig", rig.string(), "--profile",
                                         (dir / "p.json").string(), "-o", (dir / "out.glb").string()});
    INFO(run.err);
    REQUIRE(run.exit_code == 0);
    const RigDocument out = read_rig(dir / "out.glb", RigLimits{});
    const Rig& r = out.rig();
    const int clip = r.find_clip("promanim");
    REQUIRE(clip >= 0);
    // The range over time of one target's weight in the baked clip.
    auto range = [&](const std::string& node, const std::string& target) {
        const int n = r.find_node(node);
        REQUIRE(n >= 0);
        const RigMesh& mesh = r.meshes[static_cast<std::size_t>(r.nodes[static_cast<std::size_t>(n)].mesh)];
        const auto t = static_cast<std::size_t>(
            std::find(mesh.target_names.begin(), mesh.target_names.end(), target) - mesh.target_names.begin());
        REQUIRE(t < mesh.target_count);
        float lo = 1.0f, hi = 0.0f;
        for (const ClipChannel& ch : r.clips[static_cast<std::size_t>(clip)].channels)
            if (ch.node == n && ch.path == TrackPath::Weights)
                for (std::size_t k = 0; k < ch.times.size(); ++k) {
                    lo = std::min(lo, ch.values[k * ch.components + t]);
                    hi = std::max(hi, ch.values[k * ch.components + t]);
                }
        return hi - lo;
    };
    CHECK(range("H_DDS_HighRes", "h_expressions.LeyeClose_h") > 0.9f);
    CHECK(range("H_DDS_HighRes", "h_expressions.ReyeClose_h") > 0.9f);
    CHECK(range("H_DDS_HighRes", "h_expressions.LbrowUp_h") > 0.5f);
    CHECK(range("H_DDS_HighRes", "h_expressions.MouthOpen_h") > 0.3f);
    CHECK(range("h_TeethDown", "h_teeth.t_MouthOpen_h") > 0.3f);
    CHECK(range("H_DDS_HighRes", "h_expressions.AE_AA_h") > 0.1f);
}

TEST_CASE("face: ARKit names and their _L/_R spellings", "[rigmap]") {
    CHECK(face_key("eyeBlinkLeft") == "eyeblink_l");
    CHECK(face_key("eyeBlink_L") == "eyeblink_l");
    CHECK(face_key("EyeBlink.L") == "eyeblink_l");
    CHECK(face_key("eyeBlinkL") == "eyeblink_l");
    CHECK(face_key("viseme_aa") == "visemeaa");
    CHECK(face_key("blendShape1.jawOpen") == "jawopen");
    for (const std::vector<std::string>& names :
         {std::vector<std::string>{"jawOpen", "eyeBlinkLeft", "eyeBlinkRight", "browInnerUp", "browOuterUpLeft",
                                   "browOuterUpRight", "browDownLeft", "browDownRight", "mouthFunnel", "eyeLookUpLeft",
                                   "eyeLookUpRight", "eyeLookOutLeft", "eyeLookInRight"},
          std::vector<std::string>{"jawOpen", "eyeBlink_L", "eyeBlink_R", "browInnerUp", "browOuterUp_L",
                                   "browOuterUp_R", "browDown_L", "browDown_R", "mouthFunnel", "eyeLookUp_L",
                                   "eyeLookUp_R", "eyeLookOut_L", "eyeLookIn_R"}}) {
        RigBuilder b;
        b.add("Head", -1, {0, 1.6f, 0});
        b.face(names);
        const RigMap map = map_rig(b.rig, VrmInfo{});
        CHECK(morph_of(map, "jaw") == "jawOpen");
        CHECK(morph_of(map, "blink_left") == names[1]);
        CHECK(morph_of(map, "blink_right") == names[2]);
        CHECK(face(map, "brow_raise").channels.size() == 3);
        CHECK(face(map, "brow_frown").channels.size() == 2);
        CHECK(morph_of(map, "mouth_shape") == "mouthFunnel");
        CHECK(face(map, "look_up").channels.size() == 2);
        CHECK(morph_of(map, "look_left", 0) == names[11]);  // the left eye looks out
        CHECK(morph_of(map, "look_left", 1) == names[12]);  // the right eye looks in
        CHECK(map.conventions.front().find("ARKit") != std::string::npos);
    }
}

TEST_CASE("face: Oculus/Meta and Ready Player Me visemes", "[rigmap]") {
    RigBuilder b;
    b.add("Head", -1, {0, 1.6f, 0});
    b.face({"viseme_sil", "viseme_PP", "viseme_FF", "viseme_TH", "viseme_DD", "viseme_kk", "viseme_CH", "viseme_SS",
            "viseme_nn", "viseme_RR", "viseme_aa", "viseme_E", "viseme_I", "viseme_O", "viseme_U", "eyeBlinkLeft",
            "eyeBlinkRight"});
    const RigMap map = map_rig(b.rig, VrmInfo{});
    CHECK(morph_of(map, "viseme_aa") == "viseme_aa");
    CHECK(morph_of(map, "viseme_E") == "viseme_E");
    CHECK(morph_of(map, "viseme_I") == "viseme_I");
    CHECK(morph_of(map, "viseme_O") == "viseme_O");
    CHECK(morph_of(map, "viseme_U") == "viseme_U");
    // No jawOpen: the open vowel opens the mouth, named as a fallback.
    CHECK(morph_of(map, "jaw") == "viseme_aa");
    CHECK(face(map, "jaw").fallback);
    CHECK(has_note(map, "controllers.jaw: no jawOpen shape"));
    CHECK(morph_of(map, "mouth_shape") == "viseme_U");
    bool oculus = false;
    for (const std::string& c : map.conventions) oculus = oculus || c.find("Oculus/Meta visemes (15 of 15)") != std::string::npos;
    CHECK(oculus);
}

TEST_CASE("face: VRM 1.0 expressions aa ih ou ee oh, blinkLeft/Right, look*", "[rigmap]") {
    RigBuilder b;
    b.add("Head", -1, {0, 1.6f, 0});
    b.face({"Fcl_A", "Fcl_I", "Fcl_U", "Fcl_E", "Fcl_O", "Fcl_BlinkL", "Fcl_BlinkR", "Fcl_LookUp"});
    VrmInfo vrm;
    vrm.version = 1;
    auto ex = [&vrm](const char* preset, const char* target, double w) {
        vrm.expressions.push_back({preset, preset, {{target, w}}, {}});
    };
    ex("aa", "Fcl_A", 1.0);
    ex("ih", "Fcl_I", 1.0);
    ex("ou", "Fcl_U", 1.0);
    ex("ee", "Fcl_E", 1.0);
    ex("oh", "Fcl_O", 0.8);
    ex("blinkleft", "Fcl_BlinkL", 1.0);
    ex("blinkright", "Fcl_BlinkR", 1.0);
    ex("lookup", "Fcl_LookUp", 1.0);
    const RigMap map = map_rig(b.rig, vrm);
    CHECK(morph_of(map, "viseme_aa") == "Fcl_A");
    CHECK(morph_of(map, "viseme_I") == "Fcl_I");
    CHECK(morph_of(map, "viseme_U") == "Fcl_U");
    CHECK(morph_of(map, "viseme_E") == "Fcl_E");
    CHECK(morph_of(map, "viseme_O") == "Fcl_O");
    CHECK(face(map, "viseme_O").channels[0].max == Approx(0.8));
    CHECK(morph_of(map, "blink_left") == "Fcl_BlinkL");
    CHECK(morph_of(map, "blink_right") == "Fcl_BlinkR");
    CHECK(morph_of(map, "look_up") == "Fcl_LookUp");
    CHECK(morph_of(map, "jaw") == "Fcl_A");
}

TEST_CASE("face: VRM 0.x presets a i u e o and blink, weights on 0-100 (Godette)", "[rigmap]") {
    PROMANIM_REQUIRE_SHARED();
    const auto shared = test::shared_dir();
    const RigDocument doc = read_rig(*shared / "rigs" / "Godette_vrm_v4.vrm", RigLimits{});
    const VrmInfo vrm = read_vrm_info(doc);
    REQUIRE(vrm.version == 0);
    CHECK(vrm.human_bones.size() == 45);
    const RigMap map = map_rig(doc.rig(), vrm);
    CHECK(map.how[static_cast<std::size_t>(Role::Hips)] == "VRM 0.x humanoid");
    CHECK(doc.rig().nodes[static_cast<std::size_t>(map.node(Role::UpperArmL))].name == "upper_arm.l_Armature");
    CHECK(morph_of(map, "viseme_aa") == "ah");
    CHECK(morph_of(map, "viseme_E") == "ee");
    CHECK(morph_of(map, "viseme_I") == "ih");
    CHECK(morph_of(map, "viseme_O") == "oh");
    CHECK(morph_of(map, "viseme_U") == "uu");
    CHECK(face(map, "viseme_aa").channels[0].max == Approx(1.0));  // weight 100 of 100
    CHECK(morph_of(map, "blink_left") == "blink_left");
    CHECK(morph_of(map, "blink_right") == "blink_right");
    CHECK(morph_of(map, "look_left") == "look_left");
    // The Joy group binds oh at 50 (of 100).
    for (const VrmExpression& e : vrm.expressions)
        if (e.preset == "joy") CHECK(e.binds.at(0).second == Approx(0.5));
    const json p = json::parse(make_profile_json(doc.rig(), map, "Godette_vrm_v4.vrm"));
    CHECK(p["gaze"]["forward"] == json::array({0.0, 0.0, -1.0}));
}

TEST_CASE("face fallbacks: jaw joint rotation, eyelid joints, nothing with a note", "[rigmap]") {
    RigBuilder b;
    const int head = b.add("Head", -1, {0, 1.6f, 0});
    b.add("Jaw", head, {0, -0.05f, 0.02f});
    b.add("Eyelid_L", head, {0.03f, 0.05f, 0.08f});
    const RigMap map = map_rig(b.rig, VrmInfo{});
    const FaceRole& jaw = face(map, "jaw");
    REQUIRE(jaw.channels.size() == 1);
    CHECK(jaw.channels[0].kind == FaceChannel::Kind::NodeRotation);
    CHECK(jaw.channels[0].target == "Jaw");
    CHECK(jaw.channels[0].axis == std::array<float, 3>{1, 0, 0});  // +X takes +Z (forward) down
    CHECK(jaw.channels[0].max == 15.0);
    CHECK(has_note(map, "falls back to rotating the jaw joint"));
    CHECK(face(map, "blink_left").channels.at(0).target == "Eyelid_L");
    CHECK(face(map, "blink_right").channels.empty());
    CHECK(has_note(map, "controllers.blink_right: no blink shape and no eyelid joint"));
    // The profile parses and fits the rig.
    const std::string text = make_profile_json(b.rig, map, "synthetic");
    CHECK_NOTHROW(check_profile_against_rig(parse_profile(text, "generated"), b.rig));
}

TEST_CASE("each shared rig maps to the roles its skeleton has", "[rigmap]") {
    PROMANIM_REQUIRE_SHARED();
    const fs::path rigs = *test::shared_dir() / "rigs";
    auto name_of = [](const RigDocument& doc, const RigMap& map, Role role) -> std::string {
        const int n = map.node(role);
        return n < 0 ? "" : doc.rig().nodes[static_cast<std::size_t>(n)].name;
    };
    auto no_face = [](const RigMap& map) {
        for (const char* key : {"jaw", "blink_left", "blink_right", "brow_raise", "viseme_aa"}) {
            INFO(key);
            CHECK(face(map, key).channels.empty());
        }
    };
    {
        // Fox: a quadruped whose bone names read as a body, front legs as arms, no face at all.
        const RigDocument doc = read_rig(rigs / "Fox.glb", RigLimits{});
        const RigMap map = map_rig(doc.rig(), read_vrm_info(doc));
        CHECK(name_of(doc, map, Role::Hips) == "b_Hip_01");
        CHECK(name_of(doc, map, Role::Chest) == "b_Spine02_03");
        CHECK(name_of(doc, map, Role::Neck) == "b_Neck_04");
        CHECK(name_of(doc, map, Role::Head) == "b_Head_05");
        CHECK(name_of(doc, map, Role::UpperArmL) == "b_LeftUpperArm_09");
        CHECK(name_of(doc, map, Role::UpperArmR) == "b_RightUpperArm_06");
        CHECK(name_of(doc, map, Role::FootR) == "b_RightFoot01_021");
        CHECK(name_of(doc, map, Role::Jaw).empty());
        CHECK(name_of(doc, map, Role::EyeL).empty());
        no_face(map);
        CHECK(has_note(map, "no eye joints and no look shapes"));
        // Its clips (Survey, Walk, Run) are locomotion or whole-body: none is assigned to a set.
        const json p = json::parse(make_profile_json(doc.rig(), map, "Fox.glb"));
        for (const char* set : {"head", "body", "arms", "legs"}) CHECK(p["gestures"][set]["clips"].empty());
        CHECK(p["gestures"]["head"]["nodes"] == json::array({"b_Neck_04", "b_Head_05"}));
    }
    {
        // SimpleSkin: two joints, too few for any role; nothing in the face.
        const RigDocument doc = read_rig(rigs / "SimpleSkin.gltf", RigLimits{});
        const RigMap map = map_rig(doc.rig(), read_vrm_info(doc));
        for (std::size_t r = 0; r < kRoleCount; ++r) {
            INFO(to_string(static_cast<Role>(r)));
            CHECK(map.node(static_cast<Role>(r)) < 0);
        }
        no_face(map);
        CHECK(has_note(map, "2 joints are too few for a humanoid"));
    }
    {
        // RobotExpressive: Blender .L/.R names; its chest is the first of its two "Torso" nodes.
        const RigDocument doc = read_rig(rigs / "RobotExpressive.glb", RigLimits{});
        const RigMap map = map_rig(doc.rig(), read_vrm_info(doc));
        CHECK(name_of(doc, map, Role::Hips) == "Hips");
        CHECK(name_of(doc, map, Role::Spine) == "Abdomen");
        CHECK(name_of(doc, map, Role::Chest) == "Torso");
        CHECK(name_of(doc, map, Role::Head) == "Head");
        CHECK(name_of(doc, map, Role::UpperArmL) == "UpperArm.L");
        CHECK(name_of(doc, map, Role::LowerArmR) == "LowerArm.R");
        CHECK(name_of(doc, map, Role::UpperLegL) == "UpperLeg.L");
        CHECK(name_of(doc, map, Role::FootR) == "Foot.R");
        CHECK(morph_of(map, "brow_raise") == "Surprised");
    }
}

TEST_CASE("the profiles in tests/profiles load and fit their shared rigs", "[rigmap]") {
    PROMANIM_REQUIRE_SHARED();
    const auto shared = test::shared_dir();
    for (const auto& [profile, rig] : {std::pair{"RobotExpressive.json", "RobotExpressive.glb"},
                                       {"RobotExpressive_meshopt.json", "RobotExpressive_meshopt.glb"},
                                       {"Godette_vrm_v4.json", "Godette_vrm_v4.vrm"},
                                       {"Fox.json", "Fox.glb"},
                                       {"SimpleSkin.json", "SimpleSkin.gltf"},
                                       {"VALID_Asian_M_1_Casual.json", "VALID_Asian_M_1_Casual.glb"}}) {
        INFO(profile);
        const RigDocument doc = read_rig(*shared / "rigs" / rig, RigLimits{});
        CHECK_NOTHROW(check_profile_against_rig(load_profile(test::source_dir() / "tests" / "profiles" / profile), doc.rig()));
    }
}

TEST_CASE("init-profile then the main command works on every shared rig and the bundled one", "[rigmap][slow]") {
    PROMANIM_REQUIRE_TOOL("gltf-validator");
    std::vector<std::pair<fs::path, bool>> rigs{{test::bundled_rig(), true}};  // rig, should visibly move
    if (const auto shared = test::shared_dir()) {
        rigs.emplace_back(*shared / "rigs" / "RobotExpressive.glb", true);
        rigs.emplace_back(*shared / "rigs" / "RobotExpressive_meshopt.glb", true);
        rigs.emplace_back(*shared / "rigs" / "Godette_vrm_v4.vrm", true);
        rigs.emplace_back(*shared / "rigs" / "Fox.glb", false);
        rigs.emplace_back(*shared / "rigs" / "SimpleSkin.gltf", false);
        rigs.emplace_back(*shared / "rigs" / "VALID_Asian_M_1_Casual.glb", true);
    } else {
        WARN("../shared is absent: only the bundled rig is tested");
    }
    test::TempDir dir("rigmap");
    for (const auto& [rig, moves] : rigs) {
        INFO(rig);
        const fs::path profile = dir / (rig.stem().string() + ".json");
        const fs::path out = dir / (rig.stem().string() + ".glb");
        const auto init = test::run_promanim({"init-profile", "--rig", rig.string(), "-o", profile.string()});
        INFO(init.err);
        REQUIRE(init.exit_code == 0);
        const auto inspect = test::run_promanim({"inspect", rig.string(), "--json"});
        REQUIRE(inspect.exit_code == 0);
        CHECK(json::parse(inspect.out).contains("roles"));
        const auto run = test::run_promanim(
            {test::example_speech().string(), "--rig", rig.string(), "--profile", profile.string(), "-o", out.string()});
        INFO(run.err);
        REQUIRE(run.exit_code == 0);
        const RigDocument back = read_rig(out, RigLimits{});
        const int clip = back.rig().find_clip("promanim");
        if (moves) {
            REQUIRE(clip >= 0);
            CHECK(!back.rig().clips[static_cast<std::size_t>(clip)].channels.empty());
        }
        const auto reports = test::validate_gltf_files({rig, out});  // one validator process for both
        REQUIRE(reports);
        const test::ValidatorReport& before = (*reports)[0];
        const test::ValidatorReport& after = (*reports)[1];
        test::require_validator_report(before);
        test::require_validator_report(after);
        // The output adds no validator issue to those of its input (test_gltf.cpp's rule).
        const std::set<std::string> known(before.codes_and_pointers.begin(), before.codes_and_pointers.end());
        for (const std::string& issue : after.codes_and_pointers) {
            INFO("validator: " << issue);
            CHECK(known.count(issue) == 1);
        }
    }
}

// The issue's "every humanoid moves" measures, from world joint positions of the output (read back
// with read_rig, posed per frame; tests/motion_figures.cpp), with init-profile defaults and the
// example speech. scripts/motion_figures.sh prints the same figures.
TEST_CASE("every humanoid stands relaxed and gestures on the speech with init-profile defaults", "[rigmap][slow]") {
    PROMANIM_REQUIRE_SHARED();
    PROMANIM_REQUIRE_TOOL("gltf-validator");
    const auto shared = test::shared_dir();
    const std::vector<fs::path> rigs{test::bundled_rig(), *shared / "rigs" / "RobotExpressive.glb",
                                     *shared / "rigs" / "RobotExpressive_meshopt.glb",
                                     *shared / "rigs" / "Godette_vrm_v4.vrm",
                                     *shared / "rigs" / "VALID_Asian_M_1_Casual.glb"};
    test::TempDir dir("motion");
    for (const fs::path& rig : rigs) {
        INFO(rig);
        const std::string stem = rig.stem().string();
        const fs::path profile = dir / (stem + ".json"), out = dir / (stem + ".glb");
        const fs::path tags = dir / (stem + ".tags.json"), schedule = dir / (stem + ".schedule.json");
        const auto init = test::run_promanim({"init-profile", "--rig", rig.string(), "-o", profile.string()});
        INFO(init.err);
        REQUIRE(init.exit_code == 0);
        const auto run = test::run_promanim({test::example_speech().string(), "--rig", rig.string(), "--profile",
                                             profile.string(), "-o", out.string(), "--tags-out", tags.string(),
                                             "--schedule-out", schedule.string()});
        INFO(run.err);
        REQUIRE(run.exit_code == 0);
        const test::MotionFigures f = test::measure_motion(out, tags, schedule);
        INFO(test::format_figures(stem, f));
        REQUIRE(f.humanoid);
        CHECK(f.arm_down_share >= 0.90);
        CHECK(f.arm_gesture_share <= 0.40);
        CHECK(f.longest_bind_hold_s <= 1.0);
        CHECK(f.head_gestures_on_level3 >= 0.30 * f.level3_vowels);
        REQUIRE(f.head_apexes > 0);
        // Every head gesture's apex, measured from the head's motion, on a level-3 peak: the library's,
        // and a rig's own clips that nod or shake several times (RobotExpressive's Yes and No), whose
        // other swings the baker keeps below the stroke (gestures.head.other_swings).
        INFO(test::format_head_apexes(f));
        if (f.library_head_apexes > 0) CHECK(f.library_head_apexes_on_peak >= 0.80 * f.library_head_apexes);
        CHECK(f.head_apexes_on_peak >= 0.80 * f.head_apexes);
        CHECK(f.arm_beats_per_min >= 4.0);
        CHECK(f.posture_shifts_per_min >= 1.0);
        CHECK(f.torso_penetration_frames == 0);
        const auto before = test::validate_gltf(rig);
        const auto after = test::validate_gltf(out);
        REQUIRE(before);
        REQUIRE(after);
        const std::set<std::string> known(before->codes_and_pointers.begin(), before->codes_and_pointers.end());
        for (const std::string& issue : after->codes_and_pointers) {
            INFO("validator: " << issue);
            CHECK(known.count(issue) == 1);
        }
    }
}

namespace {

// The same skeleton with other local axes: every joint's rest rotation gains a twist of its own,
// its children's offsets and rotations compensate, so every world position is unchanged (what a
// Blender, Mixamo or VRM export of one character differ by).
Rig with_other_local_axes(Rig rig) {
    std::vector<glm::quat> extra(rig.nodes.size());
    for (std::size_t i = 0; i < rig.nodes.size(); ++i)
        extra[i] = glm::angleAxis(0.7f + 0.37f * static_cast<float>(i), glm::normalize(glm::vec3(0.3f + static_cast<float>(i % 3), 1.0f, -0.5f)));
    for (std::size_t i = 0; i < rig.nodes.size(); ++i) {
        RigNode& n = rig.nodes[i];
        const glm::quat parent = n.parent >= 0 ? extra[static_cast<std::size_t>(n.parent)] : glm::quat(1, 0, 0, 0);
        n.translation = glm::inverse(parent) * n.translation;
        n.rotation = glm::normalize(glm::inverse(parent) * n.rotation * extra[i]);
    }
    return rig;
}

motion::Pose posed_with(const Rig& rig, const BaseLayer& base, const RigClip* clip = nullptr, double t = 0.0) {
    motion::Pose pose(rig);
    for (const BaseJoint& j : base.joints) pose.set_local(j.node, rig.nodes[static_cast<std::size_t>(j.node)].rotation * j.pose);
    if (clip)
        for (const ClipChannel& ch : clip->channels) {
            // Library keys are every 5 % of the clip: take the key at t.
            std::size_t k = 0;
            while (k + 1 < ch.times.size() && ch.times[k + 1] <= t + 1e-6) ++k;
            const float* v = &ch.values[k * 4];
            const glm::quat delta = glm::inverse(rig.nodes[static_cast<std::size_t>(ch.node)].rotation) * glm::quat(v[3], v[0], v[1], v[2]);
            pose.set_local(ch.node, pose.local(ch.node) * delta);
        }
    return pose;
}

double degrees_between(glm::vec3 a, glm::vec3 b) {
    return glm::degrees(std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0f, 1.0f)));
}

}  // namespace

TEST_CASE("base layer: arms hang at the sides from a T-pose, an A-pose and any local axes, and the library nods forward", "[rigmap]") {
    const Rig t_pose = humanoid({"mixamorig:Hips", "mixamorig:Spine", "mixamorig:Spine2", "mixamorig:Neck", "mixamorig:Head",
                                 "mixamorig:LeftShoulder", "mixamorig:LeftArm", "mixamorig:LeftForeArm", "mixamorig:LeftHand",
                                 "mixamorig:RightShoulder", "mixamorig:RightArm", "mixamorig:RightForeArm",
                                 "mixamorig:RightHand", "mixamorig:LeftUpLeg", "mixamorig:LeftLeg", "mixamorig:LeftFoot",
                                 "mixamorig:RightUpLeg", "mixamorig:RightLeg", "mixamorig:RightFoot"});
    Rig a_pose = t_pose;  // arms 40 deg below the horizontal in the bind
    a_pose.nodes[6].rotation = glm::angleAxis(glm::radians(-50.0f), glm::vec3(0, 0, 1));
    a_pose.nodes[10].rotation = glm::angleAxis(glm::radians(50.0f), glm::vec3(0, 0, 1));
    const Profile defaults;
    const glm::vec3 forward(0, 0, 1);
    std::vector<glm::vec3> left_arm_dirs;
    for (const Rig* base_rig : {&t_pose, static_cast<const Rig*>(&a_pose)}) {
        for (const Rig& rig : {*base_rig, with_other_local_axes(*base_rig)}) {
            const RigMap map = map_rig(rig, VrmInfo{});
            REQUIRE(is_humanoid(rig, map));
            const BaseLayer base = make_base_layer(rig, map, defaults.base, forward);
            REQUIRE(!base.joints.empty());
            const motion::Pose pose = posed_with(rig, base);
            for (auto [upper, lower, hand, outward] : {std::tuple{Role::UpperArmL, Role::LowerArmL, Role::HandL, 1.0f},
                                                       {Role::UpperArmR, Role::LowerArmR, Role::HandR, -1.0f}}) {
                const glm::vec3 arm = pose.world_position(map.node(lower)) - pose.world_position(map.node(upper));
                const double from_down = degrees_between(arm, {0, -1, 0});
                CHECK(from_down == Approx(std::hypot(defaults.base.arm_out_deg, defaults.base.arm_forward_deg)).margin(1.0));
                CHECK(arm.x * outward > 0.0f);  // out to its own side
                // The elbow bends forward: the hand is in front of the upper arm's line.
                const glm::vec3 fore = pose.world_position(map.node(hand)) - pose.world_position(map.node(lower));
                CHECK(degrees_between(fore, arm) == Approx(defaults.base.elbow_bend_deg).margin(0.5));
                CHECK(fore.z > 0.0f);
                if (outward > 0) left_arm_dirs.push_back(glm::normalize(arm));
            }
            // The head stays as bound: level, facing the front.
            const glm::quat head_rest = motion::Pose(rig).world_rotation(map.node(Role::Head));
            const glm::quat head_change = glm::inverse(head_rest) * pose.world_rotation(map.node(Role::Head));
            CHECK(glm::degrees(2.0 * std::acos(std::min(1.0f, std::abs(head_change.w)))) < 0.05);

            // The library's nod turns the face down by head_nod_deg at the stroke, on every convention.
            const GestureLibrary lib = make_gesture_library(rig, map, base, defaults.gestures.library, forward);
            const auto nod = std::find_if(lib.clips.begin(), lib.clips.end(), [](const RigClip& c) { return c.name == "promanim:head_nod"; });
            REQUIRE(nod != lib.clips.end());
            REQUIRE(nod->stroke_s);
            const motion::Pose at_stroke = posed_with(rig, base, &*nod, *nod->stroke_s);
            const glm::quat head_turn = at_stroke.world_rotation(map.node(Role::Head)) * glm::inverse(pose.world_rotation(map.node(Role::Head)));
            const glm::vec3 face = head_turn * forward;
            CHECK(glm::degrees(std::asin(-face.y)) == Approx(defaults.gestures.library.head_nod_deg).margin(0.1));
            CHECK(std::abs(face.x) < 1e-3f);
            // Every beat key keeps the forearms out of the torso.
            const motion::Torso torso = motion::torso_of(pose, map);
            for (const RigClip& clip : lib.clips) {
                if (clip.name.find("beat") == std::string::npos) continue;
                for (float t : clip.channels.front().times) {
                    const motion::Pose p = posed_with(rig, base, &clip, t);
                    CHECK(motion::arm_clear_of_torso(p, map, 'L', torso));
                    CHECK(motion::arm_clear_of_torso(p, map, 'R', torso));
                }
            }
        }
    }
    // Same world directions whatever the bind pose and the local axes.
    for (const glm::vec3& d : left_arm_dirs) CHECK(degrees_between(d, left_arm_dirs.front()) < 0.5);

    // A non-humanoid gets nothing.
    RigBuilder tail;
    tail.add("root", -1, {0, 0, 0});
    tail.add("tail", 0, {0, 0, -1});
    const RigMap none = map_rig(tail.rig, VrmInfo{});
    CHECK(make_base_layer(tail.rig, none, defaults.base, forward).empty());
    CHECK(make_gesture_library(tail.rig, none, BaseLayer{}, defaults.gestures.library, forward).clips.empty());
}

TEST_CASE("face: consonant shapes from Oculus, Rocketbox and ARKit vocabularies, none for VRM vowels", "[rigmap]") {
    struct Case {
        std::vector<std::string> names;
        std::vector<std::string> pp, ff, ss, nn;
    };
    const Case cases[] = {
        {{"viseme_sil", "viseme_PP", "viseme_FF", "viseme_SS", "viseme_nn", "viseme_aa"}, {"viseme_PP"}, {"viseme_FF"}, {"viseme_SS"}, {"viseme_nn"}},
        {{"AE_AA", "MPB_Up", "MPB_Down", "FV", "S", "TD_I"}, {"MPB_Up", "MPB_Down"}, {"FV"}, {"S"}, {"TD_I"}},
        {{"jawOpen", "mouthClose", "mouthPressLeft", "mouthPressRight", "mouthRollLower", "mouthStretchLeft", "mouthStretchRight"},
         {"mouthPressLeft", "mouthPressRight"}, {"mouthRollLower"}, {"mouthStretchLeft", "mouthStretchRight"}, {}},
        {{"aa", "ih", "ou", "ee", "oh"}, {}, {}, {}, {}},
    };
    for (const Case& c : cases) {
        INFO(c.names.front());
        RigBuilder b;
        b.add("Head", -1, {0, 1.6f, 0});
        b.face(c.names);
        const RigMap map = map_rig(b.rig, VrmInfo{});
        for (const auto& [key, want] : {std::pair{"viseme_PP", &c.pp}, {"viseme_FF", &c.ff}, {"viseme_SS", &c.ss}, {"viseme_nn", &c.nn}}) {
            INFO(key);
            const FaceRole& r = face(map, key);
            REQUIRE(r.channels.size() == want->size());
            for (std::size_t i = 0; i < want->size(); ++i) CHECK(r.channels[i].target == (*want)[i]);
        }
        // ARKit's mouthClose is never the closure (it seals the lips over an open jaw).
        for (const FaceChannel& ch : face(map, "viseme_PP").channels) CHECK(ch.target != "mouthClose");
        CHECK(has_note(map, "controllers.viseme_PP: no lip-closing shape") == c.pp.empty());
    }
}

namespace {

// A clip on the synthetic humanoid (humanoid(): nodes in kOrder) that holds the arms down (the T-pose's
// upper arms turned by `arm_deg` about the facing) and moves every mapped joint by a small wave of
// `wave_deg` over `seconds`, back where it started when `loops`; `legs_deg` bends the thighs forward
// (a sitting loop), `head_only` keys the head and nothing else.
RigClip idle_like(const Rig& rig, const std::string& name, double wave_deg, bool loops, double arm_deg = 80.0,
                  double legs_deg = 0.0, bool head_only = false) {
    RigClip clip;
    clip.name = name;
    clip.duration_s = 3.0;
    for (std::size_t i = 0; i < std::size(kOrder); ++i) {
        if (head_only && kOrder[i] != Role::Head) continue;
        ClipChannel ch;
        ch.node = static_cast<int>(i);
        ch.path = TrackPath::Rotation;
        ch.components = 4;
        glm::quat hold = rig.nodes[i].rotation;
        if (kOrder[i] == Role::UpperArmL) hold = hold * glm::angleAxis(glm::radians(static_cast<float>(-arm_deg)), glm::vec3(0, 0, 1));
        if (kOrder[i] == Role::UpperArmR) hold = hold * glm::angleAxis(glm::radians(static_cast<float>(arm_deg)), glm::vec3(0, 0, 1));
        if (kOrder[i] == Role::UpperLegL || kOrder[i] == Role::UpperLegR)
            hold = hold * glm::angleAxis(glm::radians(static_cast<float>(-legs_deg)), glm::vec3(1, 0, 0));
        for (int k = 0; k <= 12; ++k) {
            const double u = k / 12.0;
            const double wave = wave_deg * std::sin(2.0 * 3.14159265358979 * u) + (loops ? 0.0 : 10.0 * u);
            const glm::quat q = hold * glm::angleAxis(glm::radians(static_cast<float>(wave)), glm::vec3(1, 0, 0));
            ch.times.push_back(static_cast<float>(u * clip.duration_s));
            ch.values.insert(ch.values.end(), {q.x, q.y, q.z, q.w});
        }
        clip.channels.push_back(std::move(ch));
    }
    return clip;
}

const std::vector<std::string> kPlainNames{"Hips", "Spine", "Chest", "Neck", "Head", "LeftShoulder", "LeftArm",
                                           "LeftForeArm", "LeftHand", "RightShoulder", "RightArm", "RightForeArm",
                                           "RightHand", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg",
                                           "RightFoot"};

}  // namespace

TEST_CASE("init-profile recognises an idle clip by its motion, whatever its name", "[rigmap]") {
    struct Case {
        RigClip clip;
        bool proposed;
        const char* why;
    };
    const Rig bare = humanoid(kPlainNames);
    const std::vector<Case> cases{
        {idle_like(bare, "Loop_A", 2.0, true), true, "loops, moves 2 deg, holds the whole standing body"},
        {idle_like(bare, "Loop_A", 30.0, true), false, "moves 30 deg: a gesture, not an idle"},
        {idle_like(bare, "Loop_A", 2.0, false), false, "ends 10 deg from where it starts: does not loop"},
        {idle_like(bare, "Loop_A", 0.0, true), false, "does not move: a held pose"},
        {idle_like(bare, "Loop_A", 2.0, true, 80.0, 80.0), false, "thighs forward 80 deg: a sitting loop"},
        {idle_like(bare, "Loop_A", 2.0, true, 63.0), false, "arms 27 deg from down (as RobotExpressive's Idle)"},
        {idle_like(bare, "Loop_A", 2.0, true, 80.0, 0.0, true), false, "keys the head only: a head clip"},
    };
    for (const Case& c : cases) {
        INFO(c.why);
        Rig rig = bare;
        rig.clips.push_back(c.clip);
        const RigMap map = map_rig(rig, VrmInfo{});
        REQUIRE(is_humanoid(rig, map));
        const json p = json::parse(make_profile_json(rig, map, "synthetic.glb"));
        CHECK((p["base"]["idle_clip"] == "Loop_A") == c.proposed);
        // An idle is never a gesture of a set; the head-only clip is the head's.
        for (const char* set : {"head", "body", "arms", "legs"}) {
            const auto& clips = p["gestures"][set]["clips"];
            const bool listed = std::find(clips.begin(), clips.end(), "Loop_A") != clips.end();
            if (c.proposed) CHECK_FALSE(listed);
        }
        if (c.proposed) {
            CHECK(p["base"]["$idle_clip"].get<std::string>().find("by its motion") != std::string::npos);
            // The profile it writes loads and loops the clip as the base.
            const Profile profile = parse_profile(p.dump(), "synthetic.json");
            const BaseLayer base = make_base_layer(rig, map, profile.base, profile.gaze.forward);
            CHECK(base.idle_clip == rig.find_clip("Loop_A"));
        }
    }
    // The arms-out idle says why it is not the base.
    Rig rig = bare;
    rig.clips.push_back(idle_like(bare, "Loop_A", 2.0, true, 63.0));
    const json p = json::parse(make_profile_json(rig, map_rig(rig, VrmInfo{}), "synthetic.glb"));
    CHECK(p["base"]["$idle_clip"].get<std::string>().find("27 deg from hanging down") != std::string::npos);
    // A name that says idle is enough when the arms hang, even for a clip that moves a lot.
    Rig named = bare;
    named.clips.push_back(idle_like(bare, "Idle_Look_Around", 30.0, true));
    const json q = json::parse(make_profile_json(named, map_rig(named, VrmInfo{}), "synthetic.glb"));
    CHECK(q["base"]["idle_clip"] == "Idle_Look_Around");
    CHECK(q["base"]["$idle_clip"].get<std::string>().find("by its name") != std::string::npos);
}
