// The base layer (issue: "every humanoid moves"): a relaxed standing pose computed from the role map
// and the rest pose's world directions, so a T-pose, an A-pose and a relaxed bind all end up the same
// way: upper arms hanging arm_out_deg from straight down, elbows and wrists slightly bent forward,
// fingers slightly curled, the head as in the bind (level, facing the character's front). On top of it
// slow waves: breathing in the spine, chest and shoulders, and a sway of the upper body, with the neck
// taking the opposite turn so the head stays level. An idle clip of the rig can stand in for all of it.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>

#include "motion/pose.hpp"
#include "promanim/motion.hpp"

namespace promanim {

using motion::Frame;
using motion::Pose;
using motion::turn_deg;

glm::quat BaseLayer::pose_of(int node) const {
    auto it = std::lower_bound(joints.begin(), joints.end(), node, [](const BaseJoint& j, int n) { return j.node < n; });
    return it != joints.end() && it->node == node ? it->pose : glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
}

bool is_humanoid(const Rig& rig, const RigMap& map) {
    for (Role r : {Role::Head, Role::UpperArmL, Role::LowerArmL, Role::UpperArmR, Role::LowerArmR})
        if (map.node(r) < 0) return false;
    const int root = map.node(Role::Hips) >= 0 ? map.node(Role::Hips) : map.node(Role::Spine);
    if (root < 0) return false;
    const glm::vec3 spine = glm::vec3(rig.rest_world_matrix(map.node(Role::Head))[3]) - glm::vec3(rig.rest_world_matrix(root)[3]);
    const float length = glm::length(spine);
    return length > 0.0f && spine.y > 0.7071f * length;
}

namespace {

constexpr double kPi = 3.14159265358979323846;

bool is_thumb(const std::string& name) {
    std::string n = name;
    std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return n.find("thumb") != std::string::npos || n.find("pollex") != std::string::npos;
}

// Hangs one arm: the upper arm swings from its bind direction onto a direction out_deg from straight
// down (shortest arc, so a T-pose's palms-down hand ends palm-in at the thigh), widened until the
// forearm clears the torso; then the elbow, wrist and fingers bend.
void hang_arm(Pose& pose, const RigMap& map, const Frame& fr, const BaseParams& p, char side, const motion::Torso& torso) {
    const bool l = side == 'L';
    const int upper = map.node(l ? Role::UpperArmL : Role::UpperArmR);
    const int lower = map.node(l ? Role::LowerArmL : Role::LowerArmR);
    const int hand = map.node(l ? Role::HandL : Role::HandR);
    const glm::vec3 outward = fr.left * (l ? 1.0f : -1.0f);
    const Pose before = pose;
    for (double out = p.arm_out_deg; out <= 45.0; out += 3.0) {
        pose = before;
        const glm::vec3 target = glm::normalize(-fr.up + outward * static_cast<float>(std::tan(glm::radians(out))) +
                                                fr.forward * static_cast<float>(std::tan(glm::radians(p.arm_forward_deg))));
        pose.turn(upper, motion::rotation_between(pose.world_position(lower) - pose.world_position(upper), target));
        // The elbow bends forward: about the axis across the forearm and the facing.
        const int wrist = motion::segment_end(pose.rig(), lower, hand);
        if (wrist >= 0) {
            const glm::vec3 forearm = pose.world_position(wrist) - pose.world_position(lower);
            const glm::vec3 hinge = motion::direction_or(glm::cross(forearm, fr.forward), -outward);
            pose.turn(lower, turn_deg(p.elbow_bend_deg, hinge));
            if (hand >= 0) pose.turn(hand, turn_deg(p.wrist_bend_deg, hinge));
        }
        if (motion::arm_clear_of_torso(pose, map, side, torso)) break;
    }
    if (hand < 0 || p.finger_curl_deg <= 0.0) return;
    // Fingers: every joint below the hand that has a child curls towards the palm, which faces the body
    // once the arm hangs. Breadth first, so each joint bends in the frame its parent's curl left it.
    const Rig& rig = pose.rig();
    std::vector<int> queue(rig.nodes[static_cast<std::size_t>(hand)].children.begin(),
                           rig.nodes[static_cast<std::size_t>(hand)].children.end());
    for (std::size_t i = 0; i < queue.size(); ++i) {
        const int j = queue[i];
        const RigNode& n = rig.nodes[static_cast<std::size_t>(j)];
        if (!n.is_joint && n.mesh >= 0) continue;
        queue.insert(queue.end(), n.children.begin(), n.children.end());
        const int tip = motion::segment_end(rig, j, -1);
        if (tip < 0) continue;
        const glm::vec3 along = pose.world_position(tip) - pose.world_position(j);
        const glm::vec3 axis = glm::cross(along, -outward);
        if (glm::length(axis) < 1e-6f * std::max(1.0f, glm::length(along))) continue;
        pose.turn(j, turn_deg(p.finger_curl_deg * (is_thumb(n.name) ? 0.5 : 1.0), axis));
    }
}

// A wave about a world axis, expressed in the node's posed local frame.
BaseWave wave(const Pose& pose, int node, const glm::vec3& world_axis, double bias, double amplitude, double rate_hz,
              double phase, bool breath = false) {
    BaseWave w;
    w.breath = breath;
    w.axis = glm::normalize(glm::inverse(pose.world_rotation(node)) * world_axis);
    w.bias_deg = bias;
    w.amplitude_deg = amplitude;
    w.rate_hz = rate_hz;
    w.phase = phase;
    return w;
}

}  // namespace

BaseLayer make_base_layer(const Rig& rig, const RigMap& map, const BaseParams& params, const glm::vec3& forward) {
    BaseLayer out;
    if (!params.enabled || !is_humanoid(rig, map)) return out;
    Pose pose(rig);
    if (!params.idle_clip.empty()) {
        const int clip = rig.find_clip(params.idle_clip);
        if (clip >= 0 && !rig.clips[static_cast<std::size_t>(clip)].unavailable_reason) {
            out.idle_clip = clip;
            // The idle's first frame is the frame the library's gestures and the rig's clips are read in.
            for (const ClipChannel& ch : rig.clips[static_cast<std::size_t>(clip)].channels) {
                if (ch.path != TrackPath::Rotation || ch.values.size() < 4) continue;
                const glm::quat first(ch.values[3], ch.values[0], ch.values[1], ch.values[2]);
                const glm::quat rest = rig.nodes[static_cast<std::size_t>(ch.node)].rotation;
                out.joints.push_back({ch.node, glm::normalize(glm::inverse(rest) * first), {}});
            }
            std::sort(out.joints.begin(), out.joints.end(), [](const BaseJoint& a, const BaseJoint& b) { return a.node < b.node; });
            out.joints.erase(std::unique(out.joints.begin(), out.joints.end(),
                                         [](const BaseJoint& a, const BaseJoint& b) { return a.node == b.node; }),
                             out.joints.end());
            return out;
        }
        out.notes.push_back("base: clip \"" + params.idle_clip + "\" cannot be sampled; the computed pose stands in");
    }
    const Frame fr = Frame::of(forward);
    const motion::Torso torso = motion::torso_of(pose, map);
    hang_arm(pose, map, fr, params, 'L', torso);
    hang_arm(pose, map, fr, params, 'R', torso);

    std::map<int, std::vector<BaseWave>> waves;
    const double breath_hz = params.breaths_per_min / 60.0;
    const int spine = map.node(Role::Spine), chest = map.node(Role::Chest), neck = map.node(Role::Neck);
    const int head = map.node(Role::Head);
    const int counter = neck >= 0 ? neck : head;  // keeps the head level against what the torso does
    if (breath_hz > 0.0) {
        // Breathing: the torso leans back a little on the inhale (a turn about -left lifts the face), the
        // shoulders rise; timed by the schedule's breaths (inhales at pauses), else exhaled at t = 0
        // (bias - amplitude * cos).
        const double torso_deg = params.breath_chest_deg;
        const std::pair<int, double> parts[] = {{spine, chest >= 0 ? 0.4 : 1.0}, {chest, spine >= 0 ? 0.6 : 1.0}};
        double total = 0.0;
        for (const auto& [node, share] : parts) {
            if (node < 0 || torso_deg <= 0.0) continue;
            const double a = 0.5 * torso_deg * share;
            waves[node].push_back(wave(pose, node, -fr.left, a, a, breath_hz, -0.5 * kPi, true));
            total += 2.0 * a;
        }
        if (total > 0.0 && counter >= 0)
            waves[counter].push_back(wave(pose, counter, fr.left, 0.5 * total, 0.5 * total, breath_hz, -0.5 * kPi, true));
        for (const auto& [shoulder, upper] : {std::pair{Role::ShoulderL, Role::UpperArmL}, {Role::ShoulderR, Role::UpperArmR}}) {
            const int s = map.node(shoulder), u = map.node(upper);
            if (s < 0 || u < 0 || params.breath_shoulder_deg <= 0.0) continue;
            const glm::vec3 along = pose.world_position(u) - pose.world_position(s);
            const glm::vec3 axis = glm::cross(along, fr.up);  // turning `along` towards up: the shoulder rises
            if (glm::length(axis) < 1e-6f) continue;
            const double a = 0.5 * params.breath_shoulder_deg;
            waves[s].push_back(wave(pose, s, glm::normalize(axis), a, a, breath_hz, -0.5 * kPi, true));
        }
    }
    if (params.sway_deg > 0.0) {
        // Sway above the hips, so the feet stay planted: side to side, and a slower turn whose period is
        // not a multiple of it, so the pattern does not visibly repeat.
        const int sway = spine >= 0 ? spine : chest;
        const double rate = 1.0 / params.sway_period_s;
        if (sway >= 0) {
            waves[sway].push_back(wave(pose, sway, fr.forward, 0.0, params.sway_deg, rate, 0.0));
            waves[sway].push_back(wave(pose, sway, fr.up, 0.0, 0.7 * params.sway_deg, rate / 1.37, 1.0));
            if (counter >= 0) waves[counter].push_back(wave(pose, counter, fr.forward, 0.0, -params.sway_deg, rate, 0.0));
        }
    }

    std::set<int> nodes;
    for (const auto& [n, w] : waves) nodes.insert(n);
    for (std::size_t n = 0; n < rig.nodes.size(); ++n) {
        const glm::quat d = pose.delta_from_rest(static_cast<int>(n));
        if (std::abs(std::abs(d.w) - 1.0f) > 1e-7f) nodes.insert(static_cast<int>(n));
    }
    for (int n : nodes) {
        BaseJoint j;
        j.node = n;
        j.pose = pose.delta_from_rest(n);
        if (auto it = waves.find(n); it != waves.end()) j.waves = it->second;
        out.joints.push_back(std::move(j));
    }
    return out;
}

}  // namespace promanim
