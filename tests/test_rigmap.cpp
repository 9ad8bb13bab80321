// Rig mapping: naming conventions (each with a test), role mapping by VRM bones, names and structure,
// face roles with their fallbacks, and init-profile + the main command on every shared rig.
#include <catch2/catch.hpp>

#include <set>

#include <nlohmann/json.hpp>

#include "promanim/profile.hpp"
#include "promanim/rig.hpp"
#include "promanim/rig_map.hpp"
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

TEST_CASE("the profiles in tests/profiles load and fit their shared rigs", "[rigmap]") {
    PROMANIM_REQUIRE_SHARED();
    const auto shared = test::shared_dir();
    for (const auto& [profile, rig] : {std::pair{"RobotExpressive.json", "RobotExpressive.glb"},
                                       {"RobotExpressive_meshopt.json", "RobotExpressive_meshopt.glb"},
                                       {"Godette_vrm_v4.json", "Godette_vrm_v4.vrm"},
                                       {"Fox.json", "Fox.glb"},
                                       {"SimpleSkin.json", "SimpleSkin.gltf"}}) {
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
        const auto before = test::validate_gltf(rig);
        const auto after = test::validate_gltf(out);
        REQUIRE(before);
        REQUIRE(after);
        // The output adds no validator issue to those of its input (test_gltf.cpp's rule).
        const std::set<std::string> known(before->codes_and_pointers.begin(), before->codes_and_pointers.end());
        for (const std::string& issue : after->codes_and_pointers) {
            INFO("validator: " << issue);
            CHECK(known.count(issue) == 1);
        }
    }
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
