// Baker stage: samples the schedule onto integer frames and reduces keys without losing extrema.
#pragma once

#include <cstddef>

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

// Removes keys that linear interpolation (slerp for rotations) reproduces within the tolerance of the
// channel type, never dropping the first or last key or a local extremum of any component, so peaks
// survive (the paper's section 5.4 asks for reduction "without missing signal peaks").
ReduceStats reduce_keys(Tracks& tracks, const BakeParams& params);

}  // namespace promanim
