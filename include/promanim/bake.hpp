// Baker stage: samples the schedule onto integer frames and reduces keys without losing extrema.
#pragma once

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

// One key per frame from 0 to ceil(duration * fps) for every channel a driven controller touches.
// `base` is the layer under everything (make_base_layer); empty = the rest pose, as for non-humanoids.
Tracks bake(const Schedule& schedule, const Rig& rig, const Profile& profile, double fps,
            const BaseLayer& base = BaseLayer{});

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
FaceCurves bake_face_curves(const Schedule& schedule, const Profile& profile, double fps);

// Removes keys that linear interpolation (slerp for rotations) reproduces within the tolerance of the
// channel type, never dropping the first or last key or a local extremum of any component, so peaks
// survive (the paper's section 5.4 asks for reduction "without missing signal peaks").
ReduceStats reduce_keys(Tracks& tracks, const BakeParams& params);

}  // namespace promanim
