// Baker output: animation channels keyed on integer frame indices at the profile's fps.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "promanim/rig.hpp"

namespace promanim {

struct Track {
    int node = -1;
    TrackPath path = TrackPath::Rotation;
    std::size_t components = 0;         // 3 (T, S), 4 (R as x,y,z,w) or the mesh's target count (weights)
    std::vector<std::int32_t> frames;   // strictly increasing, first is 0
    std::vector<float> values;          // frames.size() * components
};

// A track keyed on every frame 0..frame_count-1, its values still to be filled: what the baker and the
// VRM animation writer both start from before key reduction.
Track every_frame_track(int node, TrackPath path, std::size_t components, std::int32_t frame_count);

struct Tracks {
    double fps = 30.0;
    std::int32_t last_frame = 0;        // the frame at or after the end of the audio
    std::vector<Track> tracks;          // at most one per (node, path), sorted by (node, path)

    std::size_t key_count() const;
};

// Invariant check: frames sorted from 0 to last_frame, quaternions unit and sign-continuous,
// weights within [0, 1]. One line per violation; empty when sound.
std::vector<std::string> validate(const Tracks& tracks);

}  // namespace promanim
