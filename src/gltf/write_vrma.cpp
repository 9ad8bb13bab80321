// Writes a VRMC_vrm_animation 1.0 file from the bake of a VRM avatar.
//
// The convention (the spec, and @pixiv/three-vrm-animation, which reads it): the file's humanoid nodes
// have identity rest rotations, so a rotation key is directly the bone's rotation in VRM's normalized
// humanoid: the T-pose rest with every bone's frame aligned to the world, the character facing +Z.
// three-vrm-animation multiplies a key by the file's parent world rest rotation on the left and the
// bone's inverse world rest rotation on the right (identities here), and the avatar's normalized rig
// turns that into its own bones; for a VRM 0.x avatar (facing -Z) it negates x and z of every key.
//
// From a bake: with A_b the bone's animated world rotation and W_b its rest world rotation, the world
// delta G_b = A_b W_b^-1 is what the bone did since the T-pose rest, and the normalized local rotation is
// G_parent^-1 G_b (parent = the nearest humanoid ancestor, whose node is the bone's parent here). Both
// hold whatever the avatar's local bone frames are, because VRM (0.x and 1.0) requires the T-pose rest.
// A VRM 0.x avatar faces -Z: its motion is turned 180 degrees about Y into the +Z convention.
#include "promanim/vrma.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include "gltf/glb_container.hpp"
#include "gltf/gltf_source.hpp"
#include "promanim/error.hpp"
#include "promanim/gltf_writer.hpp"
#include "promanim/schedule.hpp"

namespace promanim {

namespace {

using json = nlohmann::ordered_json;

// VRM 1.0 humanoid bones, parents before children (the spec's order).
const char* const kHumanBones[] = {
    "hips", "spine", "chest", "upperChest", "neck", "head", "leftEye", "rightEye", "jaw",
    "leftUpperLeg", "leftLowerLeg", "leftFoot", "leftToes", "rightUpperLeg", "rightLowerLeg", "rightFoot", "rightToes",
    "leftShoulder", "leftUpperArm", "leftLowerArm", "leftHand", "rightShoulder", "rightUpperArm", "rightLowerArm",
    "rightHand", "leftThumbMetacarpal", "leftThumbProximal", "leftThumbDistal", "leftIndexProximal",
    "leftIndexIntermediate", "leftIndexDistal", "leftMiddleProximal", "leftMiddleIntermediate", "leftMiddleDistal",
    "leftRingProximal", "leftRingIntermediate", "leftRingDistal", "leftLittleProximal", "leftLittleIntermediate",
    "leftLittleDistal", "rightThumbMetacarpal", "rightThumbProximal", "rightThumbDistal", "rightIndexProximal",
    "rightIndexIntermediate", "rightIndexDistal", "rightMiddleProximal", "rightMiddleIntermediate",
    "rightMiddleDistal", "rightRingProximal", "rightRingIntermediate", "rightRingDistal", "rightLittleProximal",
    "rightLittleIntermediate", "rightLittleDistal"};

// VRM 1.0 preset expressions, in the spec's order. The first eight are always written.
const char* const kPresets[] = {"aa", "ih", "ou", "ee", "oh", "blink", "blinkLeft", "blinkRight",
                                "happy", "angry", "sad", "relaxed", "surprised", "neutral"};
constexpr std::size_t kAlwaysWrittenPresets = 8;

// VRM 0.x names its thumb one joint further out than 1.0 (0.x proximal = 1.0 metacarpal).
std::string vrm1_bone_name(const std::string& bone, int version) {
    if (version != 0) return bone;
    for (const char* side : {"left", "right"}) {
        const std::string s = side;
        if (bone == s + "ThumbProximal") return s + "ThumbMetacarpal";
        if (bone == s + "ThumbIntermediate") return s + "ThumbProximal";
    }
    return bone;
}

// The expression's VRM 1.0 name and whether it is a preset. VRM 0.x presets are renamed as three-vrm
// and UniVRM do (a -> aa, joy -> happy, blink_l -> blinkLeft...); other 0.x groups are custom by name.
std::pair<std::string, bool> vrm1_expression_name(const VrmExpression& e, int version) {
    if (version != 0) return {e.name, !e.preset.empty()};
    static const std::map<std::string, std::string> v0 = {
        {"a", "aa"},       {"i", "ih"},         {"u", "ou"},        {"e", "ee"},          {"o", "oh"},
        {"blink", "blink"}, {"blink_l", "blinkLeft"}, {"blink_r", "blinkRight"}, {"joy", "happy"},
        {"angry", "angry"}, {"sorrow", "sad"},   {"fun", "relaxed"}, {"neutral", "neutral"}, {"lookup", "lookUp"},
        {"lookdown", "lookDown"}, {"lookleft", "lookLeft"}, {"lookright", "lookRight"}};
    if (const auto it = v0.find(e.preset); it != v0.end()) return {it->second, true};
    return {e.name, false};
}

// The expression a face role stands for. The schedule's blinks close both eyes at once (blink_left and
// blink_right carry the same closure), so both go to the both-eye `blink` that players blend with
// (avatars often make blinkLeft/Right binary, for winks); blinkLeft/Right are the fallback.
std::string preferred_expression(const std::string& role) {
    static const std::map<std::string, std::string> table = {
        {"jaw", "aa"},         {"viseme_aa", "aa"},        {"viseme_I", "ih"},        {"viseme_U", "ou"},
        {"viseme_E", "ee"},    {"viseme_O", "oh"},         {"mouth_shape", "ou"},     {"blink_left", "blink"},
        {"blink_right", "blink"}, {"brow_raise", "surprised"}, {"brow_frown", "angry"}};
    const auto it = table.find(role);
    return it == table.end() ? std::string() : it->second;
}

struct ExpressionCurve {
    bool preset = true;
    std::vector<double> sum;    // roles that add (the mouth: jaw + vowel shape, as morph weights add)
    std::vector<double> blink;  // blink_left and blink_right on one expression: the same lids, so the larger
};

// Expression weights per frame from the face roles, through the controllers that map each role onto the
// avatar's shapes (docs/rigs.md "VRM animation output").
std::map<std::string, ExpressionCurve> expression_curves(const VrmInfo& vrm, const FaceCurves& face,
                                                         const Profile& profile) {
    std::map<std::string, ExpressionCurve> out;
    const auto frames = static_cast<std::size_t>(face.frames);
    auto curve_of = [&](const std::string& name, bool preset) -> ExpressionCurve& {
        ExpressionCurve& c = out[name];
        if (c.sum.empty()) {
            c.preset = preset;
            c.sum.assign(frames, 0.0);
            c.blink.assign(frames, 0.0);
        }
        return c;
    };
    for (std::size_t i = 0; i < kAlwaysWrittenPresets; ++i) curve_of(kPresets[i], true);
    for (const auto& [role, values] : face.roles) {
        if (role.rfind("look_", 0) == 0) continue;  // the gaze is the look-at node's
        const ControllerList* list = controller_list(profile.controllers, role);
        if (list == nullptr || list->empty()) continue;
        const std::string preferred = preferred_expression(role);
        std::string name;
        bool preset = true;
        double scale = 0.0, offset = 0.0;
        const Controller* morph = nullptr;
        for (const Controller& c : *list) {
            if (c.kind != Controller::Kind::Morph) continue;  // a joint controller moves a bone: in the bone tracks
            if (morph == nullptr) morph = &c;
            // The avatar's expressions that bind this shape: the role's own preset first, else the one
            // with the fewest binds (the most specific).
            const VrmExpression* best = nullptr;
            double bind_weight = 0.0;
            for (const VrmExpression& e : vrm.expressions)
                for (const auto& [target, weight] : e.binds) {
                    if (target != c.target || weight <= 0.0) continue;
                    const bool is_preferred = vrm1_expression_name(e, vrm.version).first == preferred;
                    const bool best_preferred = best && vrm1_expression_name(*best, vrm.version).first == preferred;
                    if (!best || (is_preferred && !best_preferred) ||
                        (is_preferred == best_preferred && e.binds.size() < best->binds.size())) {
                        best = &e;
                        bind_weight = weight;
                    }
                }
            if (best) {
                std::tie(name, preset) = vrm1_expression_name(*best, vrm.version);
                scale = c.max / bind_weight;
                offset = c.min / bind_weight;
                break;
            }
        }
        if (name.empty()) {
            // A shape no expression binds (an ARKit jawOpen beside VRM's vowels): the role's preset at the
            // controller's weight.
            if (morph == nullptr || preferred.empty()) continue;
            name = preferred;
            scale = morph->max;
            offset = morph->min;
        }
        ExpressionCurve& curve = curve_of(name, preset);
        const bool blink = role == "blink_left" || role == "blink_right";
        for (std::size_t f = 0; f < frames && f < values.size(); ++f) {
            const double v = values[f];
            if (v == 0.0 && offset == 0.0) continue;
            const double w = offset + (scale - offset) * v;
            if (blink) curve.blink[f] = std::max(curve.blink[f], w);
            else curve.sum[f] += w;
        }
    }
    return out;
}

// The rig's tracks sampled on every frame: LINEAR between keys, slerp for rotations.
struct DenseTracks {
    std::map<int, std::vector<glm::quat>> rotation;
    std::map<int, std::vector<glm::vec3>> translation;
};

DenseTracks densify(const Tracks& tracks, std::int32_t frames) {
    DenseTracks out;
    for (const Track& t : tracks.tracks) {
        if (t.path != TrackPath::Rotation && t.path != TrackPath::Translation) continue;
        if (t.frames.empty()) continue;
        const std::size_t n = t.components;
        auto value = [&](std::size_t k) { return &t.values[k * n]; };
        std::vector<glm::quat> rot;
        std::vector<glm::vec3> trans;
        std::size_t k = 0;
        for (std::int32_t f = 0; f < frames; ++f) {
            while (k + 1 < t.frames.size() && t.frames[k + 1] <= f) ++k;
            const float* a = value(k);
            const float* b = k + 1 < t.frames.size() ? value(k + 1) : a;
            const float u = k + 1 < t.frames.size() && f > t.frames[k]
                                ? static_cast<float>(f - t.frames[k]) / static_cast<float>(t.frames[k + 1] - t.frames[k])
                                : 0.0f;
            if (t.path == TrackPath::Rotation)
                rot.push_back(glm::normalize(glm::slerp(glm::quat(a[3], a[0], a[1], a[2]), glm::quat(b[3], b[0], b[1], b[2]), u)));
            else
                trans.push_back(glm::mix(glm::vec3(a[0], a[1], a[2]), glm::vec3(b[0], b[1], b[2]), u));
        }
        if (t.path == TrackPath::Rotation) out.rotation[t.node] = std::move(rot);
        else out.translation[t.node] = std::move(trans);
    }
    return out;
}

// VRM 0.x faces -Z: a half turn about Y takes its motion into VRM 1.0's +Z convention.
glm::quat to_plus_z(const glm::quat& q, bool flip) { return flip ? glm::quat(q.w, -q.x, q.y, -q.z) : q; }
glm::vec3 to_plus_z(const glm::vec3& v, bool flip) { return flip ? glm::vec3(-v.x, v.y, -v.z) : v; }

void append_floats(Bytes& out, const std::vector<float>& data) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(data.data());
    out.insert(out.end(), p, p + data.size() * sizeof(float));
}

json vec_json(const glm::vec3& v) {
    return json::array({static_cast<double>(v.x), static_cast<double>(v.y), static_cast<double>(v.z)});
}

}  // namespace

bool is_vrma_path(const std::filesystem::path& path) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext == ".vrma";
}

VrmInfo require_vrm_avatar(const RigDocument& doc) {
    VrmInfo vrm = read_vrm_info(doc);
    const std::string file = doc.rig().source.string();
    if (vrm.version < 0)
        throw Error(ErrorKind::Rig,
                    file + ": a VRM animation (.vrma) needs a VRM avatar (a .vrm with VRMC_vrm 1.0 or VRM 0.x "
                           "extensions); this rig has neither. VRM animations store rotations in VRM's normalized "
                           "T-pose space, which only a VRM's required T-pose rest gives: write .glb for this rig");
    const bool has_hips = std::any_of(vrm.human_bones.begin(), vrm.human_bones.end(), [&](const auto& b) {
        return b.first == "hips" && b.second >= 0 && static_cast<std::size_t>(b.second) < doc.rig().nodes.size();
    });
    if (!has_hips)
        throw Error(ErrorKind::Rig, file + ": the VRM humanoid has no hips bone (required by VRM), so no VRM "
                                           "animation can be made from it");
    return vrm;
}

VrmaStats write_vrma(const RigDocument& doc, const VrmInfo& vrm, const Tracks& tracks, const FaceCurves& face,
                     const Profile& profile, const std::filesystem::path& output) {
    const Rig& rig = doc.rig();
    const bool flip = vrm.version == 0;
    const std::int32_t frames = std::max<std::int32_t>(tracks.last_frame + 1, face.frames);
    const double fps = tracks.fps;

    // The humanoid bones the avatar has, by VRM 1.0 name, in the spec's order.
    std::map<std::string, int> node_of_bone;
    for (const auto& [bone, node] : vrm.human_bones)
        if (node >= 0 && static_cast<std::size_t>(node) < rig.nodes.size())
            node_of_bone.emplace(vrm1_bone_name(bone, vrm.version), node);
    struct Bone {
        std::string name;
        int rig_node = -1;
        int parent = -1;  // index into bones
    };
    std::vector<Bone> bones;
    std::map<int, std::size_t> bone_of_node;
    for (const char* name : kHumanBones)
        if (const auto it = node_of_bone.find(name); it != node_of_bone.end() && !bone_of_node.count(it->second)) {
            bone_of_node.emplace(it->second, bones.size());
            bones.push_back({name, it->second, -1});
        }
    if (bones.empty() || bones[0].name != "hips")
        throw Error(ErrorKind::Rig, rig.source.string() + ": the VRM humanoid has no hips bone, so no VRM animation can be made from it");
    for (Bone& b : bones)
        for (int n = rig.nodes[static_cast<std::size_t>(b.rig_node)].parent; n >= 0; n = rig.nodes[static_cast<std::size_t>(n)].parent)
            if (const auto it = bone_of_node.find(n); it != bone_of_node.end()) {
                b.parent = static_cast<int>(it->second);
                break;
            }

    // Forward kinematics over the bones and their ancestors, parents first.
    std::vector<int> chain;
    {
        std::set<int> needed;
        for (const Bone& b : bones)
            for (int n = b.rig_node; n >= 0 && needed.insert(n).second; n = rig.nodes[static_cast<std::size_t>(n)].parent) {}
        std::vector<std::pair<int, int>> by_depth;
        for (int n : needed) {
            int depth = 0;
            for (int p = rig.nodes[static_cast<std::size_t>(n)].parent; p >= 0; p = rig.nodes[static_cast<std::size_t>(p)].parent) ++depth;
            by_depth.emplace_back(depth, n);
        }
        std::sort(by_depth.begin(), by_depth.end());
        for (const auto& [depth, n] : by_depth) chain.push_back(n);
    }
    const DenseTracks dense = densify(tracks, frames);
    std::map<int, glm::quat> world_rotation;
    std::map<int, glm::mat4> world_matrix;
    auto pose = [&](std::int32_t f) {  // f < 0: the rest pose
        for (int n : chain) {
            const RigNode& node = rig.nodes[static_cast<std::size_t>(n)];
            glm::quat q = node.rotation;
            glm::vec3 t = node.translation;
            if (f >= 0) {
                if (const auto it = dense.rotation.find(n); it != dense.rotation.end()) q = it->second[static_cast<std::size_t>(f)];
                if (const auto it = dense.translation.find(n); it != dense.translation.end()) t = it->second[static_cast<std::size_t>(f)];
            }
            const glm::mat4 local = glm::translate(glm::mat4(1.0f), t) * glm::mat4_cast(q) * glm::scale(glm::mat4(1.0f), node.scale);
            if (node.parent >= 0) {
                world_rotation[n] = world_rotation.at(node.parent) * q;
                world_matrix[n] = world_matrix.at(node.parent) * local;
            } else {
                world_rotation[n] = q;
                world_matrix[n] = local;
            }
        }
    };
    pose(-1);
    std::vector<glm::quat> rest_inverse(bones.size());
    std::vector<glm::vec3> rest_position(bones.size());
    for (std::size_t i = 0; i < bones.size(); ++i) {
        rest_inverse[i] = glm::inverse(glm::normalize(world_rotation.at(bones[i].rig_node)));
        rest_position[i] = to_plus_z(glm::vec3(world_matrix.at(bones[i].rig_node)[3]), flip);
    }

    // The file's nodes: bones, then one node per expression, then the look-at (a child of the head).
    const std::map<std::string, ExpressionCurve> expressions = expression_curves(vrm, face, profile);
    json nodes = json::array();
    std::vector<int> roots;
    for (std::size_t i = 0; i < bones.size(); ++i) {
        const glm::vec3 offset = bones[i].parent < 0 ? rest_position[i] : rest_position[i] - rest_position[static_cast<std::size_t>(bones[i].parent)];
        nodes.push_back(json{{"name", bones[i].name}, {"translation", vec_json(offset)}});
        if (bones[i].parent < 0) roots.push_back(static_cast<int>(i));
    }
    for (std::size_t i = 0; i < bones.size(); ++i)
        if (bones[i].parent >= 0) {
            json& parent = nodes[static_cast<std::size_t>(bones[i].parent)];
            if (!parent.contains("children")) parent["children"] = json::array();
            parent["children"].push_back(i);
        }
    std::vector<std::pair<std::string, const ExpressionCurve*>> expression_order;
    for (const char* p : kPresets)
        if (const auto it = expressions.find(p); it != expressions.end() && it->second.preset) expression_order.emplace_back(p, &it->second);
    for (const auto& [name, curve] : expressions)
        if (!curve.preset) expression_order.emplace_back(name, &curve);
    const std::size_t first_expression = bones.size();
    for (const auto& [name, curve] : expression_order) {
        roots.push_back(static_cast<int>(nodes.size()));
        nodes.push_back(json{{"name", "Expression_" + name}});
    }
    const int look_at = static_cast<int>(nodes.size());
    {
        int head = -1;
        glm::vec3 eyes(0.0f);
        int eye_count = 0;
        for (std::size_t i = 0; i < bones.size(); ++i) {
            if (bones[i].name == "head") head = static_cast<int>(i);
            if (bones[i].name == "leftEye" || bones[i].name == "rightEye") {
                eyes += rest_position[i];
                ++eye_count;
            }
        }
        // Between the eyes, else a typical eye height above the head bone.
        glm::vec3 offset(0.0f, 0.06f, 0.0f);
        if (head >= 0 && eye_count > 0) offset = eyes / static_cast<float>(eye_count) - rest_position[static_cast<std::size_t>(head)];
        json node{{"name", "LookAt"}, {"translation", vec_json(head >= 0 ? offset : rest_position[0] + offset)}};
        nodes.push_back(std::move(node));
        if (head >= 0) {
            json& h = nodes[static_cast<std::size_t>(head)];
            if (!h.contains("children")) h["children"] = json::array();
            h["children"].push_back(look_at);
        } else {
            roots.push_back(look_at);
        }
    }

    // Channels, one key per frame, then reduced like the glTF bake.
    Tracks out;
    out.fps = fps;
    out.last_frame = frames - 1;
    auto new_track = [&](int node, TrackPath path, std::size_t components) {
        Track t = every_frame_track(node, path, components, frames);
        t.values.reserve(static_cast<std::size_t>(frames) * components);
        return t;
    };
    std::vector<Track> bone_rotations, hips_translation;
    for (std::size_t i = 0; i < bones.size(); ++i) {
        // The eyes follow the look-at: a player aims them from it, so their own rotations would fight it.
        if (bones[i].name == "leftEye" || bones[i].name == "rightEye") continue;
        bone_rotations.push_back(new_track(static_cast<int>(i), TrackPath::Rotation, 4));
    }
    hips_translation.push_back(new_track(0, TrackPath::Translation, 3));
    std::vector<glm::quat> previous(bones.size(), glm::quat(1, 0, 0, 0));
    std::vector<glm::quat> delta(bones.size());
    for (std::int32_t f = 0; f < frames; ++f) {
        pose(f);
        for (std::size_t i = 0; i < bones.size(); ++i) delta[i] = glm::normalize(world_rotation.at(bones[i].rig_node)) * rest_inverse[i];
        for (Track& t : bone_rotations) {
            const auto i = static_cast<std::size_t>(t.node);
            const glm::quat parent = bones[i].parent < 0 ? glm::quat(1, 0, 0, 0) : delta[static_cast<std::size_t>(bones[i].parent)];
            glm::quat q = glm::normalize(to_plus_z(glm::inverse(parent) * delta[i], flip));
            if (glm::dot(q, previous[i]) < 0.0f) q = -q;  // no sign flips between keys
            previous[i] = q;
            t.values.insert(t.values.end(), {q.x, q.y, q.z, q.w});
        }
        const glm::vec3 hips = to_plus_z(glm::vec3(world_matrix.at(bones[0].rig_node)[3]), flip);
        hips_translation[0].values.insert(hips_translation[0].values.end(), {hips.x, hips.y, hips.z});
    }
    out.tracks.push_back(std::move(hips_translation[0]));
    for (Track& t : bone_rotations) out.tracks.push_back(std::move(t));
    for (std::size_t e = 0; e < expression_order.size(); ++e) {
        Track t = new_track(static_cast<int>(first_expression + e), TrackPath::Translation, 3);
        const ExpressionCurve& curve = *expression_order[e].second;
        for (std::int32_t f = 0; f < frames; ++f) {
            const auto i = static_cast<std::size_t>(f);
            const double w = i < curve.sum.size() ? std::clamp(curve.sum[i] + curve.blink[i], 0.0, 1.0) : 0.0;
            t.values.insert(t.values.end(), {static_cast<float>(w), 0.0f, 0.0f});
        }
        out.tracks.push_back(std::move(t));
    }
    {
        Track t = new_track(look_at, TrackPath::Rotation, 4);
        const GazeCurves& g = face.gaze;
        for (std::int32_t f = 0; f < frames; ++f) {
            const auto i = static_cast<std::size_t>(f);
            // The eyes take what the head does not (as bake() splits a gaze shift), in the head's frame:
            // three-vrm reads the rotation as yaw (to the character's left) and pitch (down) in YXZ order,
            // which is gaze_rotation's convention for a character facing +Z.
            const double eyes = i < g.head_follow.size() ? 1.0 - g.head_follow[i] : 1.0;
            const double yaw = i < g.yaw_deg.size() ? g.yaw_deg[i] * eyes : 0.0;
            const double pitch = i < g.pitch_deg.size() ? g.pitch_deg[i] * eyes : 0.0;
            const glm::quat q = glm::normalize(gaze_rotation(yaw, pitch, glm::vec3(0.0f, 0.0f, 1.0f)));
            t.values.insert(t.values.end(), {q.x, q.y, q.z, q.w});
        }
        out.tracks.push_back(std::move(t));
    }
    if (const auto problems = validate(out); !problems.empty()) {
        std::string message = "the VRM animation tracks failed their invariant check:";
        for (const std::string& p : problems) message += "\n  " + p;
        throw Error(ErrorKind::Internal, message);
    }
    reduce_keys(out, profile.bake);

    // glTF: accessors, buffer views and one animation in the BIN chunk.
    Bytes bin;
    json accessors = json::array(), views = json::array(), samplers = json::array(), channels = json::array();
    auto add_accessor = [&](const std::vector<float>& data, std::size_t count, const char* type, bool bounds) {
        bin.resize((bin.size() + 3) / 4 * 4, 0);
        views.push_back(json{{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", data.size() * sizeof(float)}});
        append_floats(bin, data);
        json accessor{{"bufferView", views.size() - 1}, {"componentType", 5126}, {"count", count}, {"type", type}};
        if (bounds) {
            accessor["min"] = json::array({static_cast<double>(data.front())});
            accessor["max"] = json::array({static_cast<double>(data.back())});
        }
        accessors.push_back(std::move(accessor));
        return accessors.size() - 1;
    };
    std::map<std::vector<std::int32_t>, std::size_t> inputs;  // tracks with the same keys share their times
    VrmaStats stats;
    for (const Track& t : out.tracks) {
        auto [it, inserted] = inputs.try_emplace(t.frames, 0);
        if (inserted) {
            std::vector<float> times(t.frames.size());
            for (std::size_t i = 0; i < times.size(); ++i) times[i] = static_cast<float>(static_cast<double>(t.frames[i]) / fps);
            it->second = add_accessor(times, times.size(), "SCALAR", true);
        }
        const std::size_t values = add_accessor(t.values, t.frames.size(), t.components == 4 ? "VEC4" : "VEC3", false);
        samplers.push_back(json{{"input", it->second}, {"interpolation", "LINEAR"}, {"output", values}});
        channels.push_back(json{{"sampler", samplers.size() - 1}, {"target", json{{"node", t.node}, {"path", to_string(t.path)}}}});
        stats.keys += t.frames.size();
    }

    json human_bones = json::object();
    for (std::size_t i = 0; i < bones.size(); ++i) human_bones[bones[i].name] = json{{"node", i}};
    json preset = json::object(), custom = json::object();
    for (std::size_t e = 0; e < expression_order.size(); ++e)
        (expression_order[e].second->preset ? preset : custom)[expression_order[e].first] = json{{"node", first_expression + e}};
    json extension{{"specVersion", "1.0"}, {"humanoid", json{{"humanBones", std::move(human_bones)}}}};
    extension["expressions"] = json{{"preset", std::move(preset)}};
    if (!custom.empty()) extension["expressions"]["custom"] = std::move(custom);
    extension["lookAt"] = json{{"node", look_at}};

    json gltf;
    gltf["asset"] = json{{"version", "2.0"}, {"generator", std::string("promanim ") + PROMANIM_VERSION}};
    gltf["extensionsUsed"] = json::array({"VRMC_vrm_animation"});
    gltf["extensions"] = json{{"VRMC_vrm_animation", std::move(extension)}};
    gltf["scene"] = 0;
    gltf["scenes"] = json::array({json{{"nodes", roots}}});
    gltf["nodes"] = std::move(nodes);
    gltf["animations"] = json::array({json{{"name", profile.animation.name}, {"channels", std::move(channels)}, {"samplers", std::move(samplers)}}});
    gltf["accessors"] = std::move(accessors);
    gltf["bufferViews"] = std::move(views);
    bin.resize((bin.size() + 3) / 4 * 4, 0);
    gltf["buffers"] = json::array({json{{"byteLength", bin.size()}}});

    const Bytes file = make_glb(gltf.dump(), &bin);
    write_file_atomically(output, std::string(file.begin(), file.end()));
    stats.bytes_written = file.size();
    stats.bones = bones.size();
    stats.expressions = expression_order.size();
    return stats;
}

}  // namespace promanim
