#include "motion/pose.hpp"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace promanim::motion {

Frame Frame::of(const glm::vec3& forward) {
    Frame f;
    const glm::vec3 flat = forward - f.up * glm::dot(forward, f.up);
    f.forward = direction_or(flat, glm::vec3(0.0f, 0.0f, 1.0f));
    f.left = glm::normalize(glm::cross(f.up, f.forward));
    return f;
}

Pose::Pose(const Rig& rig) : rig_(&rig) {
    local_.reserve(rig.nodes.size());
    for (const RigNode& n : rig.nodes) local_.push_back(n.rotation);
}

glm::mat4 Pose::world_matrix(int node) const {
    glm::mat4 m(1.0f);
    std::vector<int> chain;
    for (int n = node; n >= 0; n = rig_->nodes[static_cast<std::size_t>(n)].parent) chain.push_back(n);
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
        const RigNode& n = rig_->nodes[static_cast<std::size_t>(*it)];
        m = m * glm::translate(glm::mat4(1.0f), n.translation) * glm::mat4_cast(local_[static_cast<std::size_t>(*it)]) *
            glm::scale(glm::mat4(1.0f), n.scale);
    }
    return m;
}

glm::quat Pose::world_rotation(int node) const {
    glm::quat q = local_[static_cast<std::size_t>(node)];
    for (int n = rig_->nodes[static_cast<std::size_t>(node)].parent; n >= 0; n = rig_->nodes[static_cast<std::size_t>(n)].parent)
        q = local_[static_cast<std::size_t>(n)] * q;
    return glm::normalize(q);
}

glm::vec3 Pose::world_position(int node) const { return glm::vec3(world_matrix(node)[3]); }

void Pose::turn(int node, const glm::quat& world) {
    const int parent = rig_->nodes[static_cast<std::size_t>(node)].parent;
    const glm::quat parent_world = parent >= 0 ? world_rotation(parent) : glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
    glm::quat& l = local_[static_cast<std::size_t>(node)];
    l = glm::normalize(glm::inverse(parent_world) * world * parent_world * l);
}

glm::quat Pose::delta_from_rest(int node) const {
    return glm::normalize(glm::inverse(rig_->nodes[static_cast<std::size_t>(node)].rotation) *
                          local_[static_cast<std::size_t>(node)]);
}

float segment_distance(const glm::vec3& a0, const glm::vec3& a1, const glm::vec3& b0, const glm::vec3& b1) {
    // Closest points of two segments (Ericson, Real-Time Collision Detection, 5.1.9).
    const glm::vec3 d1 = a1 - a0, d2 = b1 - b0, r = a0 - b0;
    const float a = glm::dot(d1, d1), e = glm::dot(d2, d2), f = glm::dot(d2, r);
    float s = 0.0f, t = 0.0f;
    if (a <= 1e-12f && e <= 1e-12f) return glm::length(r);
    if (a <= 1e-12f) {
        t = std::clamp(f / e, 0.0f, 1.0f);
    } else {
        const float c = glm::dot(d1, r);
        if (e <= 1e-12f) {
            s = std::clamp(-c / a, 0.0f, 1.0f);
        } else {
            const float b = glm::dot(d1, d2), denom = a * e - b * b;
            s = denom > 1e-12f ? std::clamp((b * f - c * e) / denom, 0.0f, 1.0f) : 0.0f;
            t = (b * s + f) / e;
            if (t < 0.0f) {
                t = 0.0f;
                s = std::clamp(-c / a, 0.0f, 1.0f);
            } else if (t > 1.0f) {
                t = 1.0f;
                s = std::clamp((b - c) / a, 0.0f, 1.0f);
            }
        }
    }
    return glm::length((a0 + d1 * s) - (b0 + d2 * t));
}

int segment_end(const Rig& rig, int joint, int child_role_node) {
    if (child_role_node >= 0) return child_role_node;
    const RigNode& n = rig.nodes[static_cast<std::size_t>(joint)];
    for (int c : n.children)
        if (rig.nodes[static_cast<std::size_t>(c)].is_joint || rig.nodes[static_cast<std::size_t>(c)].mesh < 0) return c;
    return -1;
}

Torso torso_of(const Pose& pose, const RigMap& map) {
    Torso t;
    const int bottom = map.node(Role::Hips) >= 0 ? map.node(Role::Hips) : map.node(Role::Spine);
    const int top = map.node(Role::Neck) >= 0 ? map.node(Role::Neck) : map.node(Role::Head);
    if (bottom < 0 || top < 0 || map.node(Role::UpperArmL) < 0 || map.node(Role::UpperArmR) < 0) return t;
    t.bottom = pose.world_position(bottom);
    t.top = pose.world_position(top);
    t.radius = 0.3f * glm::distance(pose.world_position(map.node(Role::UpperArmL)), pose.world_position(map.node(Role::UpperArmR)));
    if (map.node(Role::UpperLegL) >= 0 && map.node(Role::UpperLegR) >= 0) {
        t.hip_left = pose.world_position(map.node(Role::UpperLegL));
        t.hip_right = pose.world_position(map.node(Role::UpperLegR));
        t.hip_radius = 0.5f * glm::distance(t.hip_left, t.hip_right);
    }
    return t;
}

bool arm_clear_of_torso(const Pose& pose, const RigMap& map, char side, const Torso& torso) {
    if (torso.radius <= 0.0f) return true;
    const bool l = side == 'L';
    const int upper = map.node(l ? Role::UpperArmL : Role::UpperArmR);
    const int lower = map.node(l ? Role::LowerArmL : Role::LowerArmR);
    const int hand = segment_end(pose.rig(), lower, map.node(l ? Role::HandL : Role::HandR));
    if (upper < 0 || lower < 0) return true;
    const glm::vec3 shoulder = pose.world_position(upper), elbow = pose.world_position(lower);
    const glm::vec3 wrist = hand >= 0 ? pose.world_position(hand) : elbow + (elbow - shoulder) * 0.8f;
    // A hand reaches about a third of the forearm beyond the wrist.
    const glm::vec3 fingertips = wrist + (wrist - elbow) * 0.35f;
    const glm::vec3 mid_upper = 0.5f * (shoulder + elbow);
    if (segment_distance(mid_upper, elbow, torso.bottom, torso.top) <= torso.radius ||
        segment_distance(elbow, fingertips, torso.bottom, torso.top) <= torso.radius)
        return false;
    // The pelvis, wider than the spine's capsule (hips and thighs, a skirt or shorts over them): a
    // capsule through the hip joints, reaching the half hip width again beyond each.
    if (torso.hip_radius > 0.0f && segment_distance(wrist, fingertips, torso.hip_left, torso.hip_right) <= torso.hip_radius)
        return false;
    return true;
}

glm::quat turn_deg(double degrees, const glm::vec3& axis) {
    return glm::angleAxis(static_cast<float>(glm::radians(degrees)), glm::normalize(axis));
}

glm::vec3 direction_or(const glm::vec3& v, const glm::vec3& fallback) {
    const float len = glm::length(v);
    return len > 1e-6f ? v / len : fallback;
}

glm::quat rotation_between(glm::vec3 a, glm::vec3 b) {
    a = glm::normalize(a);
    b = glm::normalize(b);
    const float c = glm::dot(a, b);
    if (c > 0.999999f) return glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
    if (c < -0.999999f) {
        // Opposite: any axis perpendicular to a.
        glm::vec3 axis = glm::cross(a, glm::vec3(1.0f, 0.0f, 0.0f));
        if (glm::length(axis) < 1e-3f) axis = glm::cross(a, glm::vec3(0.0f, 1.0f, 0.0f));
        return glm::angleAxis(glm::pi<float>(), glm::normalize(axis));
    }
    return glm::angleAxis(std::acos(c), glm::normalize(glm::cross(a, b)));
}

}  // namespace promanim::motion
