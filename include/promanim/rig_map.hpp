// Rig mapping (the paper's planned "skeleton biped ... mapped onto a specific rig during the profile
// construction phase"): recognises a rig's naming conventions, maps its joints onto humanoid roles and
// its morph targets onto face roles, and writes a starting profile from that. Pure functions of a Rig
// (plus the VRM extension data, read once from the original JSON).
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "promanim/rig.hpp"

namespace promanim {

// The humanoid roles the scheduler's character sets and face controllers rely on.
enum class Role {
    Hips, Spine, Chest, Neck, Head, Jaw, EyeL, EyeR,
    ShoulderL, UpperArmL, LowerArmL, HandL, ShoulderR, UpperArmR, LowerArmR, HandR,
    UpperLegL, LowerLegL, FootL, UpperLegR, LowerLegR, FootR,
    EyelidL, EyelidR,
    Count
};
constexpr std::size_t kRoleCount = static_cast<std::size_t>(Role::Count);
const char* to_string(Role role);  // "hips", "upper_arm_l", ...

// A joint name split into what matters for recognition: "mixamorig:LeftForeArm" -> side 'L', stem
// "forearm"; "Bip01 L UpperArm" -> 'L', "upperarm"; "b_Spine01_02" -> stem "spine", number 1.
struct JointName {
    char side = 0;          // 'L', 'R' or 0
    std::string stem;       // lower case, words joined, no side, prefix or numbers
    int number = -1;        // a trailing index ("Spine2" -> 2), -1 when none
    bool end_bone = false;  // "Head_end", "Foot.L_end": a leaf marker, never a role
    std::string convention; // "Mixamo", "Rocketbox/Biped", "VRoid", "Blender .L/.R", ... or empty
};
JointName parse_joint_name(const std::string& name);
// The role a parsed joint name denotes on its own, or Role::Count. Ambiguous stems ("leg", "arm",
// numbered spines) are resolved by map_rig against the rest of the skeleton.
Role role_of_joint_name(const JointName& name);

// A morph target name in canonical form: lower case, separators dropped, a side suffix written "_l"
// or "_r" ("eyeBlink_L", "EyeBlinkLeft", "eyeBlinkL" -> "eyeblink_l"; "viseme_aa" -> "visemeaa").
std::string face_key(const std::string& target_name);

// The morph target names of one mesh in canonical form, read together: affixes every name of the
// mesh carries are dropped first ("h_expressions." and "_h" of "h_expressions.LeyeClose_h"), and a
// leading L/R that has a twin on the mesh is a side ("LeyeClose" + "ReyeClose" -> "eyeclose_l").
struct MeshFaceNames {
    std::string prefix, suffix;              // the affixes dropped, or empty
    std::vector<std::string> keys;           // face_key of each name (empty for an unnamed target)
    std::vector<std::string> follower_keys;  // the key behind a 1-2 lower-case letter tag ("t_MouthOpen" ->
                                             // "mouthopen"): what a teeth or tongue shape follows; or empty
};
MeshFaceNames mesh_face_names(const std::vector<std::string>& target_names);

// VRM data (extensions.VRM for 0.x, extensions.VRMC_vrm for 1.0), resolved to node indices and morph
// target names. Empty when the rig is not VRM.
struct VrmExpression {
    std::string name;    // the group's name ("Blink_L") or the 1.0 expression key
    std::string preset;  // lower case preset ("a", "blink_l", "aa", "blinkleft", "lookup"), or empty
    std::vector<std::pair<std::string, double>> binds;  // morph target name, weight 0..1 (0.x: weight/100)
    std::vector<std::string> unresolved;                // binds whose target has no name
};
struct VrmInfo {
    int version = -1;  // -1 not VRM, 0 for VRM 0.x, 1 for VRM 1.0
    std::vector<std::pair<std::string, int>> human_bones;  // VRM bone name -> node
    std::vector<VrmExpression> expressions;
};
VrmInfo read_vrm_info(const RigDocument& doc);

// One channel a face role is mapped onto.
struct FaceChannel {
    enum class Kind { Morph, NodeRotation };
    Kind kind = Kind::Morph;
    std::string target;                   // morph target or node name
    std::array<float, 3> axis{1, 0, 0};   // node rotations: local axis
    double max = 1.0;                     // morph weight or degrees
};

struct FaceRole {
    std::string key;                    // profile key under controllers ("jaw", "viseme_aa", ...)
    std::vector<FaceChannel> channels;  // empty = not mapped
    std::string source;                 // how it was found ("ARKit jawOpen", "VRM 0.x preset a", ...)
    bool fallback = false;              // a stand-in (jaw joint, expression shape), named in the notes
};

struct RigMap {
    std::array<int, kRoleCount> roles{};           // node per role, -1 = not mapped
    std::array<std::string, kRoleCount> how{};     // "VRM 0.x humanoid", "name", "structure"
    std::vector<FaceRole> face;                    // every controllers.* key, in profile order
    std::vector<std::string> conventions;          // what was recognised, for inspect and the profile
    std::vector<std::string> notes;                // what could not be mapped and what fell back
    int vrm_version = -1;
    RigMap() { roles.fill(-1); }
    int node(Role r) const { return roles[static_cast<std::size_t>(r)]; }
};

// Whether map.face maps controllers.<key> onto anything.
bool driven_face(const RigMap& map, const std::string& key);

// Maps joints (VRM humanoid bones, then names, then the skeleton's structure) and face roles.
RigMap map_rig(const Rig& rig, const VrmInfo& vrm);

// A starting profile for the rig as JSON text: passes load_profile and check_profile_against_rig,
// with "$notes" saying what could not be mapped. `rig_file` is named in the comment.
std::string make_profile_json(const Rig& rig, const RigMap& map, const std::string& rig_file);

// What the rig offers (joint tree, skins' joints, meshes and morph targets, VRM expressions, clips
// with durations and the nodes they move, conventions, the role map), as text or JSON.
std::string describe_rig_text(const RigDocument& doc, const VrmInfo& vrm, const RigMap& map);
std::string describe_rig_json(const RigDocument& doc, const VrmInfo& vrm, const RigMap& map);

}  // namespace promanim
