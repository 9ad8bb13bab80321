// A posable copy of a rig's local rotations, turned by world-space rotations about joint pivots, so the
// generators can say "swing the upper arm down" or "turn the head about the character's left axis" and
// read back local deltas, world directions and positions, whatever the joints' own axes.
#pragma once

#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "promanim/rig.hpp"
#include "promanim/rig_map.hpp"

namespace promanim::motion {

// The character's frame: Y up, `forward` its facing made horizontal, left = up x forward.
struct Frame {
    glm::vec3 up{0.0f, 1.0f, 0.0f};
    glm::vec3 forward{0.0f, 0.0f, 1.0f};
    glm::vec3 left{1.0f, 0.0f, 0.0f};
    static Frame of(const glm::vec3& forward);
};

class Pose {
public:
    explicit Pose(const Rig& rig);
    // Sets a node's local rotation (e.g. from an idle clip's first frame).
    void set_local(int node, const glm::quat& local) { local_[static_cast<std::size_t>(node)] = local; }
    const glm::quat& local(int node) const { return local_[static_cast<std::size_t>(node)]; }
    // Turns the node and everything below it by `world` (a scene-space rotation) about its pivot.
    void turn(int node, const glm::quat& world);
    glm::quat world_rotation(int node) const;
    glm::vec3 world_position(int node) const;
    // Local rotation relative to the rest rotation: local = rest * delta.
    glm::quat delta_from_rest(int node) const;
    const Rig& rig() const { return *rig_; }

private:
    glm::mat4 world_matrix(int node) const;
    const Rig* rig_;
    std::vector<glm::quat> local_;
};

// The torso as a capsule from the hips (or spine) to the neck (or head), its radius from the rig's
// proportions: 0.3 of the distance between the shoulders (the upper arms' roots), which leaves the
// shoulder joints themselves outside it on every human build.
struct Torso {
    glm::vec3 bottom{0.0f}, top{0.0f};
    float radius = 0.0f;
    glm::vec3 hip_left{0.0f}, hip_right{0.0f};  // the upper legs' roots
    float hip_radius = 0.0f;                    // 0 = no legs mapped
};
Torso torso_of(const Pose& pose, const RigMap& map);
// Whether the forearm (elbow to hand, or to the forearm's end when there is no hand joint) and the
// upper arm's lower half stay outside the torso capsule. side: 'L' or 'R'.
bool arm_clear_of_torso(const Pose& pose, const RigMap& map, char side, const Torso& torso);
// Shortest distance between segments [a0, a1] and [b0, b1].
float segment_distance(const glm::vec3& a0, const glm::vec3& a1, const glm::vec3& b0, const glm::vec3& b1);
// The end of a limb segment: the child role's joint, else the joint's first child, else none (-1).
int segment_end(const Rig& rig, int joint, int child_role_node);

// The shortest rotation taking direction a onto direction b (both non-zero).
glm::quat rotation_between(glm::vec3 a, glm::vec3 b);
// A unit vector along v, or `fallback` when v is (nearly) zero.
glm::vec3 direction_or(const glm::vec3& v, const glm::vec3& fallback);
// A rotation of `degrees` about `axis` (any non-zero length): profiles give amplitudes in degrees.
glm::quat turn_deg(double degrees, const glm::vec3& axis);

}  // namespace promanim::motion
