// The built-in gesture library: procedural clips for every character set, generated in the character's
// frame on top of the base pose, so no rig needs clips of its own to move with the speech.
//   head (4.1): nod, tilts, turns and a shake, split between neck and head, apex at the stroke (40 %);
//   arms (4.3): beats with McNeill's phases: preparation (the hand rises into gesture space), stroke (a
//               short downward beat ending on the vowel peak), post-stroke hold, retraction to the base;
//               left, right or both hands; widened until the forearm clears the torso capsule;
//   body (4.2): posture shifts (lean or turn of the spine and chest, held, then back);
//   legs (4.4): weight shifts (the free leg's knee bends with the foot kept flat, held, then back).
// Clips are chosen procedurally rather than retargeted from the bundled character's clips: they need
// only the role map, their amplitudes are degrees in the character's frame, and each is a few keys.
#include <algorithm>
#include <cmath>
#include <functional>

#include "motion/pose.hpp"
#include "promanim/motion.hpp"

namespace promanim {

using motion::Frame;
using motion::Pose;
using motion::turn_deg;

namespace {

double smooth(double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
}

// The base pose as a Pose: the rest pose with every base joint's static delta applied.
Pose base_pose(const Rig& rig, const BaseLayer& base) {
    Pose pose(rig);
    for (const BaseJoint& j : base.joints) pose.set_local(j.node, rig.nodes[static_cast<std::size_t>(j.node)].rotation * j.pose);
    return pose;
}

// Builds a layered clip: `move(pose, u)` turns joints of a copy of the base pose at clip phase u in
// [0, 1]; every node in `nodes` gets a key per step holding its delta from the base pose.
RigClip layered_clip(const std::string& name, const Rig& rig, const Pose& base, const std::vector<int>& nodes,
                     double duration, double stroke_u, int steps, const std::function<void(Pose&, double)>& move) {
    RigClip clip;
    clip.name = name;
    clip.duration_s = duration;
    clip.stroke_s = stroke_u * duration;
    clip.layered = true;
    for (int n : nodes) {
        ClipChannel ch;
        ch.node = n;
        ch.path = TrackPath::Rotation;
        ch.components = 4;
        clip.channels.push_back(std::move(ch));
    }
    for (int k = 0; k <= steps; ++k) {
        const double u = static_cast<double>(k) / steps;
        Pose pose = base;
        move(pose, u);
        for (ClipChannel& ch : clip.channels) {
            const glm::quat delta = glm::normalize(glm::inverse(base.local(ch.node)) * pose.local(ch.node));
            const glm::quat value = glm::normalize(rig.nodes[static_cast<std::size_t>(ch.node)].rotation * delta);
            ch.times.push_back(static_cast<float>(u * duration));
            ch.values.insert(ch.values.end(), {value.x, value.y, value.z, value.w});
        }
    }
    // Keep consecutive keys in one hemisphere so the sampler's slerp takes the short way.
    for (ClipChannel& ch : clip.channels)
        for (std::size_t k = 1; k < ch.times.size(); ++k) {
            float* a = &ch.values[(k - 1) * 4];
            float* b = &ch.values[k * 4];
            if (a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0.0f)
                for (int c = 0; c < 4; ++c) b[c] = -b[c];
        }
    return clip;
}

// There and back with the apex at the stroke (u = 0.4).
double there_and_back(double u) { return u < 0.4 ? smooth(u / 0.4) : smooth((1.0 - u) / 0.6); }

// A shake: to the apex at the stroke, then two decaying swings back through the middle (the second and
// third swings are about 0.6 and 0.27 of the first, so only the first is an apex).
double shake(double u) {
    if (u < 0.4) return smooth(u / 0.4);
    const double v = (u - 0.4) / 0.6;
    return std::cos(3.0 * 3.14159265358979323846 * v) * std::pow(1.0 - v, 1.2);
}

void add_head(GestureLibrary& lib, const Rig& rig, const RigMap& map, const Pose& base, const LibraryParams& p,
              const Frame& fr) {
    const int neck = map.node(Role::Neck), head = map.node(Role::Head);
    std::vector<int> nodes;
    if (neck >= 0) nodes.push_back(neck);
    nodes.push_back(head);
    const double head_share = neck >= 0 ? 0.6 : 1.0;
    // Right-hand rule in the character's frame: +left takes the face down (a nod), +forward takes the
    // top of the head to the character's right, +up turns the face to the character's left.
    const struct {
        const char* name;
        glm::vec3 axis;
        double degrees;
        double (*shape)(double);
    } moves[] = {{"promanim:head_nod", fr.left, p.head_nod_deg, there_and_back},
                 {"promanim:head_tilt_left", fr.forward, -p.head_tilt_deg, there_and_back},
                 {"promanim:head_tilt_right", fr.forward, p.head_tilt_deg, there_and_back},
                 {"promanim:head_turn_left", fr.up, p.head_turn_deg, there_and_back},
                 {"promanim:head_turn_right", fr.up, -p.head_turn_deg, there_and_back},
                 {"promanim:head_shake", fr.up, p.head_shake_deg, shake}};
    for (const auto& m : moves) {
        if (m.degrees == 0.0) continue;
        lib.clips.push_back(layered_clip(m.name, rig, base, nodes, p.head_duration_s, 0.4, 20, [&](Pose& pose, double u) {
            const double a = m.degrees * m.shape(u);
            if (neck >= 0) pose.turn(neck, turn_deg(a * (1.0 - head_share), m.axis));
            pose.turn(head, turn_deg(a * head_share, m.axis));
        }));
        lib.of(CharacterSet::head).push_back(m.name);
    }
}

// McNeill's phases of a beat over clip phase u: preparation to 0.35, stroke to 0.45 (on the peak),
// post-stroke hold to 0.6, retraction to the base at 1.
constexpr double kBeatStroke = 0.45;
double beat_lift(double u) { return u < 0.35 ? smooth(u / 0.35) : u <= 0.6 ? 1.0 : smooth((1.0 - u) / 0.4); }
double beat_stroke(double u) { return u < 0.35 ? 0.0 : u < kBeatStroke ? smooth((u - 0.35) / 0.1) : u <= 0.6 ? 1.0 : smooth((1.0 - u) / 0.4); }

struct ArmJoints {
    int upper, lower, hand;
    glm::vec3 outward;
};

void beat_arm(Pose& pose, const ArmJoints& arm, const Frame& fr, const LibraryParams& p, double widen_deg, double u) {
    const double lift = beat_lift(u), stroke = beat_stroke(u);
    const glm::vec3 upper_dir = pose.world_position(arm.lower) - pose.world_position(arm.upper);
    // Upper arm forward (and out by widen_deg when the plain beat would cross the torso).
    pose.turn(arm.upper, turn_deg(p.beat_raise_deg * lift, motion::direction_or(glm::cross(upper_dir, fr.forward), fr.left)));
    if (widen_deg > 0.0)
        pose.turn(arm.upper, turn_deg(widen_deg * lift, motion::direction_or(glm::cross(-fr.up, arm.outward), fr.forward)));
    const int wrist = motion::segment_end(pose.rig(), arm.lower, arm.hand);
    if (wrist < 0) return;
    const glm::vec3 forearm = pose.world_position(wrist) - pose.world_position(arm.lower);
    const glm::vec3 hinge = motion::direction_or(glm::cross(forearm, fr.forward), -arm.outward);
    // Elbow flexes to raise the hand, then beats down by beat_deg on the stroke; the wrist follows through.
    pose.turn(arm.lower, turn_deg(p.beat_lift_deg * lift - p.beat_deg * stroke, hinge));
    if (arm.hand >= 0) pose.turn(arm.hand, turn_deg(-0.5 * p.beat_deg * stroke, hinge));
}

void add_arms(GestureLibrary& lib, const Rig& rig, const RigMap& map, const Pose& base, const LibraryParams& p,
              const Frame& fr) {
    const ArmJoints left{map.node(Role::UpperArmL), map.node(Role::LowerArmL), map.node(Role::HandL), fr.left};
    const ArmJoints right{map.node(Role::UpperArmR), map.node(Role::LowerArmR), map.node(Role::HandR), -fr.left};
    const motion::Torso torso = motion::torso_of(base, map);
    // The outward widening each side needs so every key keeps the forearm out of the torso.
    auto widen_for = [&](const ArmJoints& arm, char side) {
        for (double widen = 0.0; widen <= 30.0; widen += 3.0) {
            bool clear = true;
            for (int k = 0; k <= 20 && clear; ++k) {
                Pose pose = base;
                beat_arm(pose, arm, fr, p, widen, k / 20.0);
                clear = motion::arm_clear_of_torso(pose, map, side, torso);
            }
            if (clear) return widen;
        }
        lib.notes.push_back(std::string("library: the ") + (side == 'L' ? "left" : "right") +
                            " beat crosses the torso even widened by 30 deg");
        return 30.0;
    };
    const double widen_l = widen_for(left, 'L'), widen_r = widen_for(right, 'R');
    auto nodes_of = [](std::initializer_list<const ArmJoints*> arms) {
        std::vector<int> out;
        for (const ArmJoints* a : arms)
            for (int n : {a->upper, a->lower, a->hand})
                if (n >= 0) out.push_back(n);
        return out;
    };
    lib.clips.push_back(layered_clip("promanim:beat_left", rig, base, nodes_of({&left}), p.beat_duration_s, kBeatStroke, 20,
                                     [&](Pose& pose, double u) { beat_arm(pose, left, fr, p, widen_l, u); }));
    lib.clips.push_back(layered_clip("promanim:beat_right", rig, base, nodes_of({&right}), p.beat_duration_s, kBeatStroke, 20,
                                     [&](Pose& pose, double u) { beat_arm(pose, right, fr, p, widen_r, u); }));
    lib.clips.push_back(layered_clip("promanim:beat_both", rig, base, nodes_of({&left, &right}), p.beat_duration_s,
                                     kBeatStroke, 20, [&](Pose& pose, double u) {
                                         beat_arm(pose, left, fr, p, widen_l, u);
                                         beat_arm(pose, right, fr, p, widen_r, u);
                                     }));
    lib.of(CharacterSet::arms).insert(lib.of(CharacterSet::arms).end(), {"promanim:beat_left", "promanim:beat_right", "promanim:beat_both"});
}

// Into a posture by 25 %, held to 70 %, back by the end; the stroke is when the new posture is reached.
double posture(double u) { return u < 0.25 ? smooth(u / 0.25) : u <= 0.7 ? 1.0 : smooth((1.0 - u) / 0.3); }

void add_body(GestureLibrary& lib, const Rig& rig, const RigMap& map, const Pose& base, const LibraryParams& p,
              const Frame& fr) {
    std::vector<int> nodes;
    for (Role r : {Role::Spine, Role::Chest})
        if (map.node(r) >= 0) nodes.push_back(map.node(r));
    if (nodes.empty()) return;
    const double share = 1.0 / static_cast<double>(nodes.size());
    const struct {
        const char* name;
        glm::vec3 axis;
        double degrees;
    } moves[] = {{"promanim:posture_lean_left", fr.forward, -p.posture_lean_deg},
                 {"promanim:posture_lean_right", fr.forward, p.posture_lean_deg},
                 {"promanim:posture_turn_left", fr.up, p.posture_twist_deg},
                 {"promanim:posture_turn_right", fr.up, -p.posture_twist_deg}};
    for (const auto& m : moves) {
        if (m.degrees == 0.0) continue;
        lib.clips.push_back(layered_clip(m.name, rig, base, nodes, p.posture_duration_s, 0.25, 20, [&](Pose& pose, double u) {
            for (int n : nodes) pose.turn(n, turn_deg(m.degrees * share * posture(u), m.axis));
        }));
        lib.of(CharacterSet::body).push_back(m.name);
    }
}

void add_legs(GestureLibrary& lib, const Rig& rig, const RigMap& map, const Pose& base, const LibraryParams& p,
              const Frame& fr) {
    if (p.weight_knee_deg <= 0.0) return;
    const struct {
        const char* name;
        Role upper, lower, foot;  // the free leg
    } shifts[] = {{"promanim:weight_left", Role::UpperLegR, Role::LowerLegR, Role::FootR},
                  {"promanim:weight_right", Role::UpperLegL, Role::LowerLegL, Role::FootL}};
    for (const auto& s : shifts) {
        const int upper = map.node(s.upper), lower = map.node(s.lower), foot = map.node(s.foot);
        if (upper < 0 || lower < 0) continue;
        std::vector<int> nodes{upper, lower};
        if (foot >= 0) nodes.push_back(foot);
        const glm::vec3 thigh = base.world_position(lower) - base.world_position(upper);
        // Knee forward: the thigh turns forward by half the bend, the shin back by the whole, the foot
        // forward by half again, so it stays flat and nearly where it was.
        const glm::vec3 hinge = motion::direction_or(glm::cross(thigh, fr.forward), fr.left);
        lib.clips.push_back(layered_clip(s.name, rig, base, nodes, p.weight_duration_s, 0.25, 20, [&](Pose& pose, double u) {
            const double k = p.weight_knee_deg * posture(u);
            pose.turn(upper, turn_deg(0.5 * k, hinge));
            pose.turn(lower, turn_deg(-k, hinge));
            if (foot >= 0) pose.turn(foot, turn_deg(0.5 * k, hinge));
        }));
        lib.of(CharacterSet::legs).push_back(s.name);
    }
}

bool usable(const Rig& rig, const std::string& name) {
    const int i = rig.find_clip(name);
    return i >= 0 && !rig.clips[static_cast<std::size_t>(i)].unavailable_reason &&
           rig.clips[static_cast<std::size_t>(i)].duration_s > 0.0;
}

}  // namespace

GestureLibrary make_gesture_library(const Rig& rig, const RigMap& map, const BaseLayer& base, const LibraryParams& params,
                                    const glm::vec3& forward) {
    GestureLibrary lib;
    if (!is_humanoid(rig, map)) return lib;
    const Frame fr = Frame::of(forward);
    const Pose pose = base_pose(rig, base);
    add_head(lib, rig, map, pose, params, fr);
    add_arms(lib, rig, map, pose, params, fr);
    add_body(lib, rig, map, pose, params, fr);
    add_legs(lib, rig, map, pose, params, fr);
    return lib;
}

GestureParams with_library(const GestureParams& gestures, const GestureLibrary& library, const Rig& rig) {
    GestureParams out = gestures;
    for (const CharacterSetInfo& info : character_sets()) {
        ClipSetParams* set = &out[info.set];
        const std::vector<std::string>* names = &library.of(info.set);
        if (names->empty()) continue;
        const bool has_rig_clips = std::any_of(set->clips.begin(), set->clips.end(),
                                               [&](const std::string& c) { return usable(rig, c); });
        bool used = true;
        switch (set->library) {
        case LibraryUse::Off: used = false; break;
        case LibraryUse::Auto:
            used = !has_rig_clips;
            if (used) set->clips = *names;
            break;
        case LibraryUse::Mix: set->clips.insert(set->clips.end(), names->begin(), names->end()); break;
        case LibraryUse::Only: set->clips = *names; break;
        }
        // A mask that lists nodes must let the library's clips through (the mask from the role map does).
        if (used && !set->nodes.empty())
            for (const RigClip& clip : library.clips)
                if (std::find(names->begin(), names->end(), clip.name) != names->end())
                    for (const ClipChannel& ch : clip.channels) {
                        const std::string& n = rig.nodes[static_cast<std::size_t>(ch.node)].name;
                        if (!n.empty() && rig.find_node(n) == ch.node &&
                            std::find(set->nodes.begin(), set->nodes.end(), n) == set->nodes.end())
                            set->nodes.push_back(n);
                    }
    }
    return out;
}

}  // namespace promanim
