// Baker stage: samples the schedule onto integer frames and reduces keys without losing extrema.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "promanim/motion.hpp"
#include "promanim/profile.hpp"
#include "promanim/rig.hpp"
#include "promanim/schedule.hpp"
#include "promanim/tracks.hpp"

namespace promanim {

struct ReduceStats {
    std::size_t keys_before = 0;
    std::size_t keys_after = 0;
};

// What the baker reads of the profile: the rate, the controllers it drives, each character set's mask
// and how gaze turns the eyes. bake_params() is the one place it is taken from a Profile.
struct BakeParams {
    double fps = 30.0;                 // animation.fps (or --fps)
    Controllers controllers;           // each role's channels and bounds (section 3)
    struct SetMask {
        std::vector<std::string> nodes;  // gestures.<set>.nodes; empty = every node the set's clips key
        std::vector<std::string> clips;  // gestures.<set>.clips
        double other_swings = 1.0;       // gestures.<set>.other_swings: a rig clip's other swings, at most this share of its stroke
    };
    std::array<SetMask, kCharacterSetCount> masks;  // at index_of(set)
    struct Gaze {
        glm::vec3 forward{0.0f, 0.0f, 1.0f};
        std::vector<std::string> eyes;   // eye joints; empty = the look_* controllers
        std::string head_node;           // takes each shift's head_follow share
        double max_yaw_deg = 30.0, max_pitch_deg = 20.0;  // look_* morphs reach 1 at these
    } gaze;
};
BakeParams bake_params(const Profile& profile);

// One key per frame from 0 to ceil(duration * fps) for every channel a driven controller touches.
// `base` is the layer under everything (make_base_layer); empty = the rest pose, as for non-humanoids.
Tracks bake(const Schedule& schedule, const Rig& rig, const BakeParams& params, const BaseLayer& base = BaseLayer{});

// The gaze per frame: yaw (to the character's left) and pitch (up) in degrees, and the share of the
// turn the head takes (the eyes take the rest), eased from shift to shift as the bake does.
struct GazeCurves {
    std::vector<double> yaw_deg, pitch_deg, head_follow;
};
GazeCurves gaze_curves(const std::vector<GazeShift>& gaze, double fps, std::int32_t frames);

// The face as the schedule describes it, before any controller maps it onto a rig: per controllers.*
// key ("jaw", "blink_left", "viseme_aa", "brow_raise"...) the role's value per frame (each event's
// envelope in 0..1, summed where events overlap), on the frames bake() uses, and the gaze. What a VRM
// animation stores as expression weights and look-at.
struct FaceCurves {
    double fps = 30.0;
    std::int32_t frames = 0;
    std::map<std::string, std::vector<double>> roles;  // only roles with at least one event
    GazeCurves gaze;
};
FaceCurves bake_face_curves(const Schedule& schedule, const Controllers& controllers, double fps);

// Removes keys that linear interpolation (slerp for rotations) reproduces within the tolerance of the
// channel type, never dropping the first or last key or a local extremum of any component, so peaks
// survive (the paper's section 5.4 asks for reduction "without missing signal peaks"). The tracks are
// reduced on up to `threads` threads, each track on one; the result is the same for every count.
ReduceStats reduce_keys(Tracks& tracks, const ReduceParams& params, unsigned threads = 1);

}  // namespace promanim
