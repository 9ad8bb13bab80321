// Section 4.1 for rigs without head clips: procedural head movements on one joint, built as clips
// with an extras-style stroke so the head scheduler treats them exactly like authored ones.
#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "promanim/motion.hpp"

namespace promanim {

namespace {

// A there-and-back movement: eases to the full turn at 40 % of the clip, back to rest at the end.
RigClip movement(const std::string& name, int node, const Rig& rig, const glm::vec3& world_axis, double degrees,
                 double duration) {
    const RigNode& n = rig.nodes[static_cast<std::size_t>(node)];
    const glm::quat world_rest = glm::quat_cast(rig.rest_world_matrix(node));
    // The character-frame axis in the joint's local frame, so "nod" means nod on any joint orientation.
    const glm::vec3 local_axis = glm::normalize(glm::inverse(world_rest) * world_axis);
    RigClip clip;
    clip.name = name;
    clip.duration_s = duration;
    clip.stroke_s = 0.4 * duration;
    ClipChannel ch;
    ch.node = node;
    ch.path = TrackPath::Rotation;
    ch.components = 4;
    constexpr int kKeys = 11;  // every 10 %, so the stroke at 40 % is a key
    for (int k = 0; k < kKeys; ++k) {
        const double u = static_cast<double>(k) / (kKeys - 1);
        const double x = u < 0.4 ? u / 0.4 : (1.0 - u) / 0.6;
        const double amount = x * x * (3.0 - 2.0 * x);
        const glm::quat q = glm::normalize(
            n.rotation * glm::angleAxis(static_cast<float>(glm::radians(degrees * amount)), local_axis));
        ch.times.push_back(static_cast<float>(u * duration));
        ch.values.insert(ch.values.end(), {q.x, q.y, q.z, q.w});
    }
    clip.channels.push_back(std::move(ch));
    return clip;
}

}  // namespace

GestureLibrary make_procedural_head(const Rig& rig, const GestureParams& gestures, const glm::vec3& forward) {
    GestureLibrary out;
    const ProceduralHeadParams& p = gestures.procedural_head;
    if (p.node.empty() || !gestures.head.clips.empty()) return out;
    const int node = rig.find_node(p.node);
    if (node < 0) return out;
    const glm::vec3 up(0.0f, 1.0f, 0.0f);
    const glm::vec3 f = glm::normalize(forward - up * glm::dot(forward, up));
    const glm::vec3 left = glm::cross(up, f);
    // Right-hand rule in the character's frame: a positive turn about +left takes the face down (a nod),
    // about +forward takes the top of the head to the character's right, about +up turns it to the left.
    const struct {
        const char* name;
        glm::vec3 axis;
        double degrees;
    } moves[] = {{"promanim:nod", left, p.nod_deg},
                 {"promanim:tilt_left", f, -p.tilt_deg},
                 {"promanim:tilt_right", f, p.tilt_deg},
                 {"promanim:turn_left", up, p.turn_deg},
                 {"promanim:turn_right", up, -p.turn_deg}};
    for (const auto& m : moves) {
        if (m.degrees == 0.0) continue;
        out.clips.push_back(movement(m.name, node, rig, m.axis, m.degrees, p.duration_s));
        out.of(CharacterSet::head).push_back(m.name);
    }
    return out;
}

}  // namespace promanim
