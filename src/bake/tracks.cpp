#include "promanim/tracks.hpp"

#include <cmath>
#include "common/problems.hpp"

namespace promanim {

const char* to_string(TrackPath path) {
    switch (path) {
    case TrackPath::Translation: return "translation";
    case TrackPath::Rotation: return "rotation";
    case TrackPath::Scale: return "scale";
    case TrackPath::Weights: return "weights";
    }
    return "?";
}

Track every_frame_track(int node, TrackPath path, std::size_t components, std::int32_t frame_count) {
    Track t;
    t.node = node;
    t.path = path;
    t.components = components;
    t.frames.resize(static_cast<std::size_t>(frame_count));
    for (std::int32_t f = 0; f < frame_count; ++f) t.frames[static_cast<std::size_t>(f)] = f;
    return t;
}

std::size_t Tracks::key_count() const {
    std::size_t n = 0;
    for (const Track& t : tracks) n += t.frames.size();
    return n;
}

std::vector<std::string> validate(const Tracks& tracks) {
    Problems problems;
    auto report = [&problems](auto&&... parts) { problems.add(parts...); };
    for (std::size_t t = 0; t < tracks.tracks.size(); ++t) {
        const Track& track = tracks.tracks[t];
        const std::string name = "track " + std::to_string(t) + " (node " + std::to_string(track.node) + " " +
                                 to_string(track.path) + ")";
        if (track.frames.empty()) {
            report(name, ": no keys");
            continue;
        }
        if (track.values.size() != track.frames.size() * track.components)
            report(name, ": ", track.values.size(), " values for ", track.frames.size(), " keys of ",
                   track.components, " components");
        if (track.frames.front() != 0) report(name, ": first key at frame ", track.frames.front(), ", not 0");
        if (track.frames.back() != tracks.last_frame)
            report(name, ": last key at frame ", track.frames.back(), ", not ", tracks.last_frame);
        for (std::size_t i = 1; i < track.frames.size(); ++i)
            if (track.frames[i] <= track.frames[i - 1]) report(name, ": frames not strictly increasing at key ", i);
        for (float v : track.values)
            if (!std::isfinite(v)) {
                report(name, ": non-finite value");
                break;
            }
        if (track.path == TrackPath::Rotation && track.components == 4) {
            for (std::size_t k = 0; k < track.frames.size() && 4 * k + 3 < track.values.size(); ++k) {
                const float* q = &track.values[4 * k];
                const double len = std::sqrt(double(q[0]) * q[0] + double(q[1]) * q[1] + double(q[2]) * q[2] +
                                             double(q[3]) * q[3]);
                if (std::abs(len - 1.0) > 1e-5) report(name, ": key ", k, " quaternion length ", len);
                if (k > 0) {
                    const float* p = q - 4;
                    if (p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3] < 0.0f)
                        report(name, ": key ", k, " flips quaternion sign");
                }
            }
        }
        if (track.path == TrackPath::Weights) {
            for (float v : track.values)
                if (!(v >= 0.0f && v <= 1.0f)) {
                    report(name, ": weight ", v, " outside [0, 1]");
                    break;
                }
        }
    }
    return problems.take();
}

}  // namespace promanim
