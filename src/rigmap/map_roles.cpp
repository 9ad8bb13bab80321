// Maps a rig onto the humanoid roles (VRM humanoid bones, then joint names, then the skeleton's
// structure) and onto the face roles the profile's controllers name (ARKit, Oculus/Meta and Ready
// Player Me visemes, VRM expressions, plain names), with named fallbacks.
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <tuple>

#include <glm/gtc/quaternion.hpp>

#include "promanim/rig_map.hpp"

namespace promanim {

namespace {

constexpr const char* kArkit52[] = {
    "eyeBlinkLeft", "eyeLookDownLeft", "eyeLookInLeft", "eyeLookOutLeft", "eyeLookUpLeft", "eyeSquintLeft",
    "eyeWideLeft", "eyeBlinkRight", "eyeLookDownRight", "eyeLookInRight", "eyeLookOutRight", "eyeLookUpRight",
    "eyeSquintRight", "eyeWideRight", "jawForward", "jawLeft", "jawRight", "jawOpen", "mouthClose", "mouthFunnel",
    "mouthPucker", "mouthLeft", "mouthRight", "mouthSmileLeft", "mouthSmileRight", "mouthFrownLeft",
    "mouthFrownRight", "mouthDimpleLeft", "mouthDimpleRight", "mouthStretchLeft", "mouthStretchRight",
    "mouthRollLower", "mouthRollUpper", "mouthShrugLower", "mouthShrugUpper", "mouthPressLeft", "mouthPressRight",
    "mouthLowerDownLeft", "mouthLowerDownRight", "mouthUpperUpLeft", "mouthUpperUpRight", "browDownLeft",
    "browDownRight", "browInnerUp", "browOuterUpLeft", "browOuterUpRight", "cheekPuff", "cheekSquintLeft",
    "cheekSquintRight", "noseSneerLeft", "noseSneerRight", "tongueOut"};
constexpr const char* kOculusVisemes[] = {"viseme_sil", "viseme_PP", "viseme_FF", "viseme_TH", "viseme_DD",
                                          "viseme_kk",  "viseme_CH", "viseme_SS", "viseme_nn", "viseme_RR",
                                          "viseme_aa",  "viseme_E",  "viseme_I",  "viseme_O",  "viseme_U"};

// Distinctive Microsoft Rocketbox face shapes, as canonical keys (mesh_face_names: mesh affixes
// dropped, "LeyeClose" -> "eyeclose_l"): its visemes AE_AA ... KG, eyes, brows and mouth.
constexpr const char* kRocketboxKeys[] = {"aeaa", "aoa", "axe", "tdi", "uhoo", "uwu", "hest", "fv", "shch",
                                          "mpbup", "mpbdown", "kg", "eyeclose_l", "eyeclose_r", "browup_l",
                                          "browup_r", "browdown_l", "browdown_r", "mouthopen", "jawcompress"};

std::size_t idx(Role r) { return static_cast<std::size_t>(r); }

int depth_of(const Rig& rig, int n) {
    int d = 0;
    for (int p = rig.nodes[static_cast<std::size_t>(n)].parent; p >= 0; p = rig.nodes[static_cast<std::size_t>(p)].parent)
        ++d;
    return d;
}

glm::vec3 world_position(const Rig& rig, int n) { return glm::vec3(rig.rest_world_matrix(n)[3]); }

glm::quat world_rotation(const Rig& rig, int n) {
    glm::mat3 m(rig.rest_world_matrix(n));
    for (int c = 0; c < 3; ++c) {
        const float len = glm::length(m[c]);
        if (len > 1e-12f) m[c] /= len;
    }
    return glm::normalize(glm::quat_cast(m));
}

bool is_ancestor(const Rig& rig, int ancestor, int n) {
    for (int p = rig.nodes[static_cast<std::size_t>(n)].parent; p >= 0; p = rig.nodes[static_cast<std::size_t>(p)].parent)
        if (p == ancestor) return true;
    return false;
}

void map_vrm_bones(const VrmInfo& vrm, const Rig& rig, RigMap& map) {
    static const std::pair<const char*, Role> kBones[] = {
        {"hips", Role::Hips}, {"spine", Role::Spine}, {"chest", Role::Chest}, {"neck", Role::Neck},
        {"head", Role::Head}, {"jaw", Role::Jaw}, {"leftEye", Role::EyeL}, {"rightEye", Role::EyeR},
        {"leftShoulder", Role::ShoulderL}, {"leftUpperArm", Role::UpperArmL}, {"leftLowerArm", Role::LowerArmL},
        {"leftHand", Role::HandL}, {"rightShoulder", Role::ShoulderR}, {"rightUpperArm", Role::UpperArmR},
        {"rightLowerArm", Role::LowerArmR}, {"rightHand", Role::HandR}, {"leftUpperLeg", Role::UpperLegL},
        {"leftLowerLeg", Role::LowerLegL}, {"leftFoot", Role::FootL}, {"rightUpperLeg", Role::UpperLegR},
        {"rightLowerLeg", Role::LowerLegR}, {"rightFoot", Role::FootR}};
    const std::string how = vrm.version == 0 ? "VRM 0.x humanoid" : "VRM 1.0 humanoid";
    for (const auto& [bone, node] : vrm.human_bones) {
        if (node < 0 || static_cast<std::size_t>(node) >= rig.nodes.size()) continue;
        for (const auto& [name, role] : kBones)
            if (bone == name) {
                map.roles[idx(role)] = node;
                map.how[idx(role)] = how;
            }
        // A rig with upperChest but no chest: the upper chest carries the shoulders.
        if (bone == "upperChest" && map.roles[idx(Role::Chest)] < 0) {
            map.roles[idx(Role::Chest)] = node;
            map.how[idx(Role::Chest)] = how + " (upperChest)";
        }
    }
}

void map_by_names(const Rig& rig, RigMap& map) {
    const bool has_joints = std::any_of(rig.nodes.begin(), rig.nodes.end(), [](const RigNode& n) { return n.is_joint; });
    struct Candidate {
        int node;
        JointName name;
    };
    std::map<Role, std::vector<Candidate>> found;
    std::set<std::string> conventions;
    std::vector<Candidate> spines;
    for (std::size_t i = 0; i < rig.nodes.size(); ++i) {
        const RigNode& n = rig.nodes[i];
        if (n.name.empty() || (has_joints && !n.is_joint)) continue;
        JointName jn = parse_joint_name(n.name);
        const Role role = role_of_joint_name(jn);
        if (role == Role::Count) continue;
        if (!jn.convention.empty()) conventions.insert(jn.convention);
        if (role == Role::Spine && jn.stem == "spine") spines.push_back({static_cast<int>(i), jn});
        else found[role].push_back({static_cast<int>(i), jn});
    }
    for (const std::string& c : conventions) map.conventions.push_back("joint names: " + c);

    auto shallowest = [&rig](std::vector<Candidate>& list) {
        std::stable_sort(list.begin(), list.end(), [&rig](const Candidate& a, const Candidate& b) {
            if (a.name.number != b.name.number) return a.name.number < b.name.number;
            return depth_of(rig, a.node) < depth_of(rig, b.node);
        });
    };
    auto set = [&map](Role r, int node, const std::string& how) {
        if (map.roles[idx(r)] >= 0 || node < 0) return;
        map.roles[idx(r)] = node;
        map.how[idx(r)] = how;
    };
    // "Leg" alone: Fox's LeftLeg01/LeftLeg02 (numbered: upper, lower) or Mixamo's LeftUpLeg/LeftLeg
    // (with a thigh beside it, "Leg" is the lower leg).
    for (const auto& [upper, lower] : {std::pair{Role::UpperLegL, Role::LowerLegL}, {Role::UpperLegR, Role::LowerLegR}}) {
        auto& ups = found[upper];
        std::vector<Candidate> legs, others;
        for (const Candidate& c : ups) (c.name.stem == "leg" ? legs : others).push_back(c);
        if (legs.empty()) continue;
        shallowest(legs);
        if (!others.empty()) {
            ups = others;
            for (const Candidate& c : legs) found[lower].push_back(c);
        } else {
            ups = {legs.front()};
            if (legs.size() >= 2) found[lower].push_back(legs[1]);
        }
    }
    // Spines: "Spine", "Spine1", "Spine2" (Mixamo, Biped) or "Spine01", "Spine02" (Fox): the lowest is
    // the spine, the highest the chest when no chest is named.
    shallowest(spines);
    if (!spines.empty()) {
        found[Role::Spine].insert(found[Role::Spine].begin(), spines.front());
        if (spines.size() >= 2 && found[Role::Chest].empty()) found[Role::Chest].push_back(spines.back());
    }
    for (auto& [role, list] : found) {
        if (list.empty()) continue;
        std::stable_sort(list.begin(), list.end(), [&rig](const Candidate& a, const Candidate& b) {
            return depth_of(rig, a.node) < depth_of(rig, b.node);
        });
        set(role, list.front().node, "name");
    }
}

// The chain of a joint's descendants, following at each step the child with the deepest subtree.
std::vector<int> chain_from(const Rig& rig, int n, const std::set<int>& joints) {
    std::vector<int> chain{n};
    std::map<int, int> height;
    std::function<int(int)> h = [&](int x) {
        int best = 0;
        for (int c : rig.nodes[static_cast<std::size_t>(x)].children)
            if (joints.count(c)) best = std::max(best, 1 + h(c));
        return best;
    };
    for (int cur = n;;) {
        int next = -1, best = -1;
        for (int c : rig.nodes[static_cast<std::size_t>(cur)].children)
            if (joints.count(c) && h(c) > best) {
                best = h(c);
                next = c;
            }
        if (next < 0) break;
        chain.push_back(next);
        cur = next;
    }
    return chain;
}

// Unnamed or unrecognised joints: the chain from the root (legs go down, the spine goes up to the
// neck and head; arms go sideways), sides from the character's facing: the way its toes point from
// the ankles when the legs have toe joints, else the convention's front (glTF +Z, VRM 0.x -Z); its
// left is up x forward (+X for a glTF character). Maps only when each step is unambiguous.
void map_by_structure(const Rig& rig, RigMap& map, int vrm_version) {
    std::set<int> joints;
    for (std::size_t i = 0; i < rig.nodes.size(); ++i)
        if (rig.nodes[i].is_joint) joints.insert(static_cast<int>(i));
    if (joints.size() < 8) {
        map.notes.push_back("skeleton structure: " + std::to_string(joints.size()) +
                            " joints are too few for a humanoid; no role mapped by structure");
        return;
    }
    int root = -1;
    std::size_t best = 0;
    for (int j : joints) {
        const int p = rig.nodes[static_cast<std::size_t>(j)].parent;
        if (p >= 0 && joints.count(p)) continue;
        std::size_t count = 0;
        for (int k : joints) count += k == j || is_ancestor(rig, j, k);
        if (count > best) {
            best = count;
            root = j;
        }
    }
    auto joint_children = [&](int n) {
        std::vector<int> out;
        for (int c : rig.nodes[static_cast<std::size_t>(n)].children)
            if (joints.count(c)) out.push_back(c);
        return out;
    };
    int hips = root;
    while (joint_children(hips).size() == 1) hips = joint_children(hips)[0];
    const glm::vec3 hp = world_position(rig, hips);
    int up = -1;
    std::vector<int> down;
    for (int c : joint_children(hips)) {
        const std::vector<int> ch = chain_from(rig, c, joints);
        const glm::vec3 tip = world_position(rig, ch.back());
        if (tip.y > hp.y) {
            if (up >= 0 && world_position(rig, chain_from(rig, up, joints).back()).y >= tip.y) continue;
            up = c;
        } else {
            down.push_back(c);
        }
    }
    glm::vec3 toes(0.0f);
    for (int leg : down) {
        const std::vector<int> ch = chain_from(rig, leg, joints);
        if (ch.size() >= 4) toes += world_position(rig, ch[3]) - world_position(rig, ch[2]);
    }
    toes.y = 0.0f;
    glm::vec3 forward(0.0f, 0.0f, vrm_version == 0 ? -1.0f : 1.0f);
    if (glm::length(toes) > 1e-6f) {
        forward = glm::normalize(toes);
        if (std::abs(forward.z) < 0.9f)
            map.notes.push_back("skeleton structure: the toes point along (" + std::to_string(forward.x) + ", 0, " +
                                std::to_string(forward.z) + "), not the glTF front +Z; left and right follow the toes");
    }
    const glm::vec3 leftward = glm::cross(glm::vec3(0.0f, 1.0f, 0.0f), forward);
    auto side_of = [&rig, &leftward, hp](int n) {
        return glm::dot(world_position(rig, n) - hp, leftward) > 0.0f ? 'L' : 'R';
    };
    auto set = [&map](Role r, int node) {
        if (map.roles[idx(r)] >= 0 || node < 0) return;
        map.roles[idx(r)] = node;
        map.how[idx(r)] = "structure";
    };
    if (up < 0 || down.size() != 2 || side_of(down[0]) == side_of(down[1])) {
        map.notes.push_back("skeleton structure: no unambiguous hips (one chain up, a left/right pair down) below the root joint; no role mapped by structure");
        return;
    }
    set(Role::Hips, hips);
    for (int leg : down) {
        const std::vector<int> ch = chain_from(rig, leg, joints);
        const bool left = side_of(leg) == 'L';
        if (ch.size() >= 1) set(left ? Role::UpperLegL : Role::UpperLegR, ch[0]);
        if (ch.size() >= 2) set(left ? Role::LowerLegL : Role::LowerLegR, ch[1]);
        if (ch.size() >= 3) set(left ? Role::FootL : Role::FootR, ch[2]);
    }
    // Up the spine to the node where a sideways pair (the arms) branches off.
    std::vector<int> spine;
    int cur = up, chest = -1;
    std::vector<int> arms;
    for (int guard = 0; cur >= 0 && guard < 64; ++guard) {
        spine.push_back(cur);
        const std::vector<int> kids = joint_children(cur);
        if (kids.size() >= 3) {
            chest = cur;
            // Sideways: further out horizontally than up or down (whichever way the character faces).
            for (int k : kids) {
                const glm::vec3 d = world_position(rig, chain_from(rig, k, joints).back()) - world_position(rig, cur);
                if (std::hypot(d.x, d.z) > 0.5f * std::abs(d.y)) arms.push_back(k);
            }
            break;
        }
        cur = kids.size() == 1 ? kids[0] : -1;
    }
    if (chest < 0 || arms.size() != 2 || side_of(arms[0]) == side_of(arms[1])) {
        map.notes.push_back("skeleton structure: no unambiguous shoulder branch (a left/right pair going sideways) up the spine; spine, arms and head not mapped by structure");
        return;
    }
    set(Role::Chest, chest);
    if (spine.size() >= 2) set(Role::Spine, spine.front());
    int neck = -1;
    float neck_top = 0.0f;
    for (int k : joint_children(chest))
        if (std::find(arms.begin(), arms.end(), k) == arms.end()) {
            const float top = world_position(rig, chain_from(rig, k, joints).back()).y;
            if (neck < 0 || top > neck_top) {
                neck = k;
                neck_top = top;
            }
        }
    if (neck >= 0) {
        const std::vector<int> ch = chain_from(rig, neck, joints);
        if (ch.size() >= 2) {
            set(Role::Neck, ch[0]);
            set(Role::Head, ch[1]);
        } else {
            set(Role::Head, ch[0]);
        }
    }
    for (int arm : arms) {
        const std::vector<int> ch = chain_from(rig, arm, joints);
        const bool left = side_of(arm) == 'L';
        const std::size_t o = ch.size() >= 4 ? 1 : 0;
        if (o == 1) set(left ? Role::ShoulderL : Role::ShoulderR, ch[0]);
        if (ch.size() > o) set(left ? Role::UpperArmL : Role::UpperArmR, ch[o]);
        if (ch.size() > o + 1) set(left ? Role::LowerArmL : Role::LowerArmR, ch[o + 1]);
        if (ch.size() > o + 2) set(left ? Role::HandL : Role::HandR, ch[o + 2]);
    }
}

// ---- face ---------------------------------------------------------------------------------------

// A named morph target with its mesh and canonical keys (mesh_face_names).
struct NamedTarget {
    std::size_t mesh = 0;
    std::string name, key, follower_key;
};

struct FaceSources {
    std::vector<std::string> targets;                 // every named morph target, first occurrence order
    std::map<std::string, std::string> by_key;        // face_key -> first target with it
    std::vector<NamedTarget> all;                     // every named target of every mesh, in mesh order
    const VrmInfo* vrm = nullptr;

    const std::string* morph(std::initializer_list<const char*> keys) const {
        for (const char* k : keys)
            if (auto it = by_key.find(k); it != by_key.end()) return &it->second;
        return nullptr;
    }
    const VrmExpression* expression(std::initializer_list<const char*> presets) const {
        if (!vrm) return nullptr;
        for (const char* p : presets)
            for (const VrmExpression& e : vrm->expressions)
                if (!e.binds.empty() && (e.preset == p || (e.preset.empty() && face_key(e.name) == face_key(p))))
                    return &e;
        return nullptr;
    }
};

FaceChannel morph_channel(const std::string& target, double max) {
    FaceChannel c;
    c.kind = FaceChannel::Kind::Morph;
    c.target = target;
    c.max = max;
    return c;
}

bool from_expression(const FaceSources& s, FaceRole& role, std::initializer_list<const char*> presets, double scale,
                     const char* vrm_label) {
    const VrmExpression* e = s.expression(presets);
    if (!e) return false;
    for (const auto& [target, weight] : e->binds) role.channels.push_back(morph_channel(target, weight * scale));
    role.source = std::string(vrm_label) + " expression \"" + e->name + "\"";
    return true;
}

bool from_morphs(const FaceSources& s, FaceRole& role, std::initializer_list<std::initializer_list<const char*>> groups,
                 double max, const char* what) {
    std::vector<FaceChannel> out;
    for (const auto& g : groups)
        if (const std::string* t = s.morph(g)) out.push_back(morph_channel(*t, max));
    if (out.empty()) return false;
    role.channels = out;
    std::string names;
    for (const FaceChannel& c : out) names += (names.empty() ? "" : ", ") + c.target;
    role.source = std::string(what) + " (" + names + ")";
    return true;
}

std::array<float, 3> local_axis(const Rig& rig, int node, glm::vec3 world_axis) {
    const glm::vec3 a = glm::normalize(glm::inverse(world_rotation(rig, node)) * world_axis);
    std::array<float, 3> out{};
    for (int i = 0; i < 3; ++i) {
        float v = std::round(a[i] * 1000.0f) / 1000.0f;
        if (std::abs(v) < 0.01f) v = 0.0f;
        out[static_cast<std::size_t>(i)] = v;
    }
    return out;
}

std::string node_label(const Rig& rig, int n) {
    const std::string& name = rig.nodes[static_cast<std::size_t>(n)].name;
    return name.empty() ? "node " + std::to_string(n) : "\"" + name + "\"";
}

// Secondary meshes (teeth, tongue, lashes) carry shapes that must move with the face's: the same
// canonical key, or the key behind a short tag of their own (Rocketbox "h_teeth.t_MouthOpen_h" with
// "h_expressions.MouthOpen_h"). Each becomes one more channel of the role, at the same weight, so the
// lower teeth open with the jaw. Shapes of the same name are driven already (a controller moves
// every mesh with that target).
void add_followers(const FaceSources& s, const Rig& rig, RigMap& map) {
    for (FaceRole& role : map.face) {
        std::vector<FaceChannel> followers;
        std::string names;
        for (const FaceChannel& c : role.channels) {
            if (c.kind != FaceChannel::Kind::Morph) continue;
            const auto primary = std::find_if(s.all.begin(), s.all.end(), [&](const NamedTarget& t) { return t.name == c.target; });
            if (primary == s.all.end()) continue;
            for (const NamedTarget& t : s.all) {
                if (t.mesh == primary->mesh || t.name == c.target) continue;
                if (t.key != primary->key && t.follower_key != primary->key) continue;
                const bool listed = std::any_of(role.channels.begin(), role.channels.end(), [&](const FaceChannel& o) { return o.target == t.name; }) ||
                                    std::any_of(followers.begin(), followers.end(), [&](const FaceChannel& o) { return o.target == t.name; });
                if (listed) continue;
                followers.push_back(morph_channel(t.name, c.max));
                names += (names.empty() ? "" : ", ") + t.name + " on mesh \"" + rig.meshes[t.mesh].name + "\"";
            }
        }
        if (followers.empty()) continue;
        role.channels.insert(role.channels.end(), followers.begin(), followers.end());
        role.source += "; moving with it: " + names;
    }
}

void map_face(const Rig& rig, const VrmInfo& vrm, RigMap& map) {
    FaceSources s;
    s.vrm = vrm.version >= 0 ? &vrm : nullptr;
    for (std::size_t m = 0; m < rig.meshes.size(); ++m) {
        const std::vector<std::string>& names = rig.meshes[m].target_names;
        const MeshFaceNames canonical = mesh_face_names(names);
        if (!canonical.prefix.empty() || !canonical.suffix.empty())
            map.conventions.push_back("morph target names of mesh \"" + rig.meshes[m].name + "\": the affixes every name carries are dropped (" +
                                      (canonical.prefix.empty() ? "" : "prefix \"" + canonical.prefix + "\"") +
                                      (!canonical.prefix.empty() && !canonical.suffix.empty() ? ", " : "") +
                                      (canonical.suffix.empty() ? "" : "suffix \"" + canonical.suffix + "\"") + ")");
        for (std::size_t t = 0; t < names.size(); ++t) {
            if (names[t].empty()) continue;
            s.all.push_back({m, names[t], canonical.keys[t], canonical.follower_keys[t]});
            if (std::find(s.targets.begin(), s.targets.end(), names[t]) == s.targets.end()) {
                s.targets.push_back(names[t]);
                s.by_key.try_emplace(canonical.keys[t], names[t]);
            }
        }
    }
    const char* vrm_label = vrm.version == 0 ? "VRM 0.x" : "VRM 1.0";
    std::size_t unnamed = 0;
    for (const RigMesh& m : rig.meshes)
        if (m.target_count > 0 && m.target_names.empty()) unnamed += m.target_count;
    if (unnamed > 0)
        map.notes.push_back(std::to_string(unnamed) +
                            " morph targets have no names (no mesh.extras.targetNames): a profile cannot name them");

    std::size_t arkit = 0, oculus = 0;
    for (const char* n : kArkit52) arkit += s.morph({face_key(n).c_str()}) != nullptr;
    for (const char* n : kOculusVisemes) oculus += s.by_key.count(face_key(n)) > 0;
    if (arkit > 0) map.conventions.push_back("morph targets: ARKit blendshapes (" + std::to_string(arkit) + " of 52)");
    if (oculus > 0)
        map.conventions.push_back("morph targets: Oculus/Meta visemes (" + std::to_string(oculus) + " of 15)");
    if (arkit >= 40 && oculus >= 10) map.conventions.push_back("morph targets: Ready Player Me (ARKit + Oculus visemes)");
    std::size_t rocketbox = 0;
    for (const char* k : kRocketboxKeys) rocketbox += s.by_key.count(k) > 0;
    if (rocketbox >= 4)
        map.conventions.push_back("morph targets: Microsoft Rocketbox (" + std::to_string(rocketbox) + " of " +
                                  std::to_string(std::size(kRocketboxKeys)) + " names)");
    if (vrm.version >= 0) {
        map.conventions.push_back(std::string(vrm_label) + " (" + std::to_string(vrm.human_bones.size()) +
                                  " humanoid bones, " + std::to_string(vrm.expressions.size()) + " expressions)");
        for (const VrmExpression& e : vrm.expressions)
            if (!e.unresolved.empty())
                map.notes.push_back(std::string(vrm_label) + " expression \"" + e.name + "\" binds " +
                                    std::to_string(e.unresolved.size()) + " unnamed morph target(s): left out");
    }
    const bool eyes = map.node(Role::EyeL) >= 0 || map.node(Role::EyeR) >= 0;

    auto add = [&map](FaceRole role) { map.face.push_back(std::move(role)); };
    const glm::vec3 up(0.0f, 1.0f, 0.0f);
    const glm::vec3 forward(0.0f, 0.0f, vrm.version == 0 ? -1.0f : 1.0f);
    // Positive turns about up x forward take the forward direction down: a jaw opens, a lid closes.
    const glm::vec3 open_axis = glm::cross(up, forward);

    FaceRole jaw;
    jaw.key = "jaw";
    if (from_morphs(s, jaw, {{"jawopen", "mouthopen", "jawdown", "openjaw", "mouthwide"}}, 0.7, "jaw open shape")) {
    } else if (from_expression(s, jaw, {"aa", "a"}, 0.8, vrm_label) ||
               from_morphs(s, jaw, {{"visemeaa", "aa", "ah", "a"}}, 0.6, "open vowel shape")) {
        jaw.fallback = true;
        map.notes.push_back("controllers.jaw: no jawOpen shape; the open vowel shape " + jaw.source + " opens the mouth");
    } else if (const int j = map.node(Role::Jaw); j >= 0) {
        FaceChannel c;
        c.kind = FaceChannel::Kind::NodeRotation;
        c.target = rig.node_reference(j);
        c.axis = local_axis(rig, j, open_axis);
        c.max = 15.0;
        jaw.channels.push_back(c);
        jaw.source = "jaw joint " + node_label(rig, j) + " rotation, 15 deg";
        jaw.fallback = true;
        map.notes.push_back("controllers.jaw: no jawOpen shape; falls back to rotating the jaw joint " + node_label(rig, j) +
                            " up to 15 deg (check the axis opens, not closes, the mouth)");
    } else {
        map.notes.push_back("controllers.jaw: no jawOpen/aa shape and no jaw joint: no lip sync (null)");
    }
    add(jaw);

    bool both_eyes = false;
    for (const auto& [key, side, vrm_side, joint] :
         {std::tuple{"blink_left", "_l", "blink_l", Role::EyelidL}, std::tuple{"blink_right", "_r", "blink_r", Role::EyelidR}}) {
        FaceRole b;
    b.key = key;
        const std::string k1 = std::string("eyeblink") + side, k2 = std::string("blink") + side,
                          k3 = std::string("eyeclose") + side, k4 = std::string("eyeclosed") + side,
                          k5 = std::string("blinkeye") + side;
        const char* vrm1 = std::string(side) == "_l" ? "blinkleft" : "blinkright";
        if (from_morphs(s, b, {{k1.c_str(), k2.c_str(), k3.c_str(), k4.c_str(), k5.c_str()}}, 1.0, "blink shape") ||
            from_expression(s, b, {vrm_side, vrm1}, 1.0, vrm_label)) {
        } else if (std::string(key) == "blink_left" &&
                   (from_morphs(s, b, {{"eyeblink", "blink", "eyesclosed", "eyesclose", "blinkeyes"}}, 1.0,
                                "both-eye blink shape") ||
                    from_expression(s, b, {"blink"}, 1.0, vrm_label))) {
            both_eyes = true;
            map.notes.push_back("controllers.blink_left: one shape closes both eyes (" + b.source +
                                "); blink_right is left null so the shape is not driven twice");
        } else if (const int lid = map.node(joint); lid >= 0) {
            FaceChannel c;
            c.kind = FaceChannel::Kind::NodeRotation;
            c.target = rig.node_reference(lid);
            c.axis = local_axis(rig, lid, open_axis);
            c.max = 30.0;
            b.channels.push_back(c);
            b.source = "eyelid joint " + node_label(rig, lid) + " rotation, 30 deg";
            b.fallback = true;
            map.notes.push_back(std::string("controllers.") + key + ": no blink shape; falls back to rotating the eyelid joint " +
                                node_label(rig, lid) + " up to 30 deg (check the direction)");
        } else if (!both_eyes) {
            map.notes.push_back(std::string("controllers.") + key + ": no blink shape and no eyelid joint: no blinks (null)");
        }
        add(b);
    }

    FaceRole raise;
    raise.key = "brow_raise";
    if (s.morph({"browinnerup", "browouterup_l", "browouterup_r"})) {
        if (const std::string* t = s.morph({"browinnerup"})) raise.channels.push_back(morph_channel(*t, 0.8));
        if (const std::string* t = s.morph({"browouterup_l"})) raise.channels.push_back(morph_channel(*t, 0.6));
        if (const std::string* t = s.morph({"browouterup_r"})) raise.channels.push_back(morph_channel(*t, 0.6));
        raise.source = "ARKit brow shapes";
    } else if (from_morphs(s, raise, {{"browup", "browsup", "browraise", "browsraise", "eyebrowsup", "eyebrowup", "browup_l"},
                                      {"browup_r", "eyebrowup_r"}},
                           0.8, "brow raise shape")) {
    } else if (from_morphs(s, raise, {{"surprised", "surprise"}}, 0.5, "expression shape") ||
               from_expression(s, raise, {"surprised"}, 0.5, vrm_label)) {
        raise.fallback = true;
        map.notes.push_back("controllers.brow_raise: no brow raise shape; the " + raise.source +
                            " stands in at half weight (it may move more than the brows)");
    } else {
        map.notes.push_back("controllers.brow_raise: no brow raise shape: no eyebrow raises (null)");
    }
    add(raise);

    FaceRole frown;
    frown.key = "brow_frown";
    if (from_morphs(s, frown, {{"browdown_l"}, {"browdown_r"}}, 0.7, "brow down shapes") ||
        from_morphs(s, frown, {{"browdown", "browsdown", "frown", "browfrown", "browlower", "browslower"}}, 0.7,
                    "brow frown shape")) {
    } else if (from_morphs(s, frown, {{"angry", "anger"}}, 0.5, "expression shape")) {
        frown.fallback = true;
        map.notes.push_back("controllers.brow_frown: no brow down shape; the " + frown.source +
                            " stands in at half weight (used only when brows.frowns is true)");
    } else {
        map.notes.push_back("controllers.brow_frown: no brow down shape (null; only used when brows.frowns is true)");
    }
    add(frown);

    FaceRole mouth;
    mouth.key = "mouth_shape";
    if (from_morphs(s, mouth, {{"mouthfunnel", "mouthpucker", "mouthround", "mouthoo"}}, 0.8, "rounded mouth shape")) {
    } else if (from_expression(s, mouth, {"ou", "u"}, 0.8, vrm_label) ||
               from_morphs(s, mouth, {{"visemeu", "ou", "uu", "oo", "u", "uwu"}}, 0.6, "U vowel shape")) {
        mouth.fallback = true;
        map.notes.push_back("controllers.mouth_shape: no mouthFunnel shape; the U vowel " + mouth.source + " stands in");
    } else {
        map.notes.push_back("controllers.mouth_shape: no mouthFunnel/U shape (null)");
    }
    add(mouth);

    struct Vis {
        const char* key;
        std::initializer_list<const char*> presets;
        std::initializer_list<const char*> oculus;
        std::initializer_list<const char*> raw;
        std::initializer_list<const char*> rocketbox;
    };
    // VRM 1.0 presets aa ih ou ee oh, VRM 0.x a i u e o; raw names follow VRM 1.0 ("ee" is E).
    // Rocketbox pairs an ARPAbet class with the vowel: AE_AA, Ax_E, TD_I, AO_a (open O), UW_U.
    const Vis visemes[] = {{"viseme_aa", {"aa", "a"}, {"visemeaa"}, {"aa", "ah", "a"}, {"aeaa"}},
                           {"viseme_E", {"ee", "e"}, {"visemee"}, {"e", "eh", "ee"}, {"axe"}},
                           {"viseme_I", {"ih", "i"}, {"visemei"}, {"i", "ih", "iy"}, {"tdi"}},
                           {"viseme_O", {"oh", "o"}, {"visemeo"}, {"o", "oh"}, {"aoa"}},
                           {"viseme_U", {"ou", "u"}, {"visemeu"}, {"u", "ou", "uu", "oo"}, {"uwu", "uhoo"}}};
    std::vector<std::string> missing_visemes;
    std::size_t viseme_count = 0;
    for (const Vis& v : visemes) {
        FaceRole r;
    r.key = v.key;
        bool ok = from_expression(s, r, v.presets, 1.0, vrm_label) ||
                  from_morphs(s, r, {v.oculus}, 0.7, "Oculus/Meta viseme") || from_morphs(s, r, {v.raw}, 0.7, "vowel shape") ||
                  from_morphs(s, r, {v.rocketbox}, 0.7, "Rocketbox viseme");
        if (!ok) missing_visemes.push_back(v.key);
        viseme_count += ok;
        add(r);
    }
    if (viseme_count > 0 && !missing_visemes.empty()) {
        std::string m;
        for (const std::string& k : missing_visemes) m += " " + k;
        map.notes.push_back("controllers.viseme_*: the rig lacks" + m +
                            "; visemes are chosen only when all five are set, so the rest have no effect");
    } else if (viseme_count == 0) {
        map.notes.push_back("controllers.viseme_*: no vowel shapes (aa/E/I/O/U, VRM aa ih ou ee oh or a i u e o, viseme_aa...): null");
    }

    // Consonant shapes of the acoustic lip sync. Each rig vocabulary says "lips shut" its own way:
    // Oculus/RPM viseme_PP; Rocketbox MPB_Up + MPB_Down; ARKit mouthPress (lips pressed together; its
    // mouthClose is a corrective that seals the lips over an OPEN jaw, and the jaw is closed at a
    // closure, so it is not used). A rig with none of them (VRM's five vowels, a jaw joint alone) shows a
    // closure by the jaw alone, which the lip sync shuts.
    struct Consonant {
        const char* key;
        std::initializer_list<const char*> oculus;
        std::initializer_list<std::initializer_list<const char*>> rocketbox;
        std::initializer_list<std::initializer_list<const char*>> arkit;
        double max;
    };
    const Consonant consonants[] = {
        {"viseme_PP", {"visemepp"}, {{"mpbup"}, {"mpbdown"}}, {{"mouthpress_l"}, {"mouthpress_r"}}, 1.0},
        {"viseme_FF", {"visemeff"}, {{"fv"}}, {{"mouthrolllower"}}, 0.7},
        {"viseme_SS", {"visemess"}, {{"s", "shch"}}, {{"mouthstretch_l"}, {"mouthstretch_r"}}, 0.5},
        {"viseme_nn", {"visemenn"}, {{"tdi"}}, {}, 0.6}};
    for (const Consonant& k : consonants) {
        FaceRole r;
        r.key = k.key;
        const bool ok = from_morphs(s, r, {k.oculus}, k.max, "Oculus/Meta viseme") ||
                        from_morphs(s, r, k.rocketbox, k.max, "Rocketbox viseme") ||
                        (k.arkit.size() > 0 && from_morphs(s, r, k.arkit, k.max, "ARKit shapes"));
        if (!ok && r.key == std::string("viseme_PP"))
            map.notes.push_back("controllers.viseme_PP: no lip-closing shape (viseme_PP, MPB_Up/MPB_Down, mouthPress): "
                                "the jaw alone closes the mouth at p, b, m");
        add(r);
    }

    struct Look {
        const char* key;
        std::initializer_list<std::initializer_list<const char*>> arkit;
        std::initializer_list<const char*> plain;
        const char* preset;
    };
    // The character's left: the left eye looks out, the right eye looks in (ARKit names eyes by side).
    const Look looks[] = {{"look_up", {{"eyelookup_l"}, {"eyelookup_r"}}, {"lookup", "eyesup", "eyeslookup", "eyelookup"}, "lookup"},
                          {"look_down", {{"eyelookdown_l"}, {"eyelookdown_r"}}, {"lookdown", "eyesdown", "eyeslookdown", "eyelookdown"}, "lookdown"},
                          {"look_left", {{"eyelookout_l"}, {"eyelookin_r"}}, {"look_l", "eyeslook_l", "eyelook_l", "eyes_l"}, "lookleft"},
                          {"look_right", {{"eyelookin_l"}, {"eyelookout_r"}}, {"look_r", "eyeslook_r", "eyelook_r", "eyes_r"}, "lookright"}};
    bool any_look = false;
    for (const Look& l : looks) {
        FaceRole r;
    r.key = l.key;
        if (eyes) {
            add(r);
            continue;
        }
        const bool ok = from_morphs(s, r, l.arkit, 1.0, "ARKit eye look shapes") ||
                        from_expression(s, r, {l.preset}, 1.0, vrm_label) || from_morphs(s, r, {l.plain}, 1.0, "look shape");
        any_look = any_look || ok;
        add(r);
    }
    add_followers(s, rig, map);
    if (eyes) map.notes.push_back("controllers.look_*: null because gaze.eyes turns the eye joints");
    else if (!any_look) map.notes.push_back("no eye joints and no look shapes: no gaze (gaze.eyes empty, controllers.look_* null)");
    else map.notes.push_back("gaze by look shapes (no eye joints); check look_left turns the eyes to the character's left");
}

}  // namespace

bool driven_face(const RigMap& map, const std::string& key) {
    for (const FaceRole& r : map.face)
        if (r.key == key) return !r.channels.empty();
    return false;
}

RigMap map_rig(const Rig& rig, const VrmInfo& vrm) {
    RigMap map;
    map.vrm_version = vrm.version;
    if (vrm.version >= 0 && !vrm.human_bones.empty()) map_vrm_bones(vrm, rig, map);
    map_by_names(rig, map);
    if (map.node(Role::Hips) < 0 && map.node(Role::Head) < 0) map_by_structure(rig, map, vrm.version);
    // A role whose node has no name, or a name an earlier node also has, cannot be named by a profile
    // (nodes are found by name, first match wins).
    for (std::size_t r = 0; r < kRoleCount; ++r) {
        const int n = map.roles[r];
        if (n < 0) continue;
        const std::string& name = rig.nodes[static_cast<std::size_t>(n)].name;
        if (name.empty())
            map.notes.push_back(std::string("role ") + to_string(static_cast<Role>(r)) + " is node " + std::to_string(n) +
                                ", which has no name: the profile names it \"#" + std::to_string(n) + "\"");
        else if (rig.find_node(name) != n)
            map.notes.push_back(std::string("role ") + to_string(static_cast<Role>(r)) + " is node " + std::to_string(n) +
                                " \"" + name + "\", but node " + std::to_string(rig.find_node(name)) +
                                " has the same name and comes first: the profile names it \"#" + std::to_string(n) + "\"");
    }
    map_face(rig, vrm, map);
    return map;
}

}  // namespace promanim
