// Bakes the schedule onto integer frames. Each controller's 0..1 value is mapped onto its bounds
// (section 3) and written into per-node channels; several controllers may share a channel (the jaw
// and both blinks on one face mesh write one weights channel, as glTF has one per node).
#include "promanim/bake.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <glm/gtc/quaternion.hpp>

namespace promanim {

namespace {

// Lids close with an ease-in-out over close_s and reopen over open_s (fast close, slow open).
double blink_closure(const std::vector<BlinkEvent>& blinks, double t) {
    // Blinks are sorted and disjoint: find the one that started last at or before t.
    auto it = std::upper_bound(blinks.begin(), blinks.end(), t,
                               [](double time, const BlinkEvent& b) { return time < b.start_s; });
    if (it == blinks.begin()) return 0.0;
    const BlinkEvent& b = *(it - 1);
    const double local = t - b.start_s;
    auto smooth = [](double x) { return x * x * (3.0 - 2.0 * x); };
    if (local < b.close_s) return smooth(local / b.close_s);
    if (local < b.close_s + b.open_s) return smooth(1.0 - (local - b.close_s) / b.open_s);
    return 0.0;
}

// Dense per-frame channels, keyed by (node, path) so output order is stable.
class ChannelSet {
public:
    ChannelSet(const Rig& rig, std::int32_t frames) : rig_(rig), frames_(frames) {}

    std::vector<float>& weights(int node) {
        auto [it, inserted] = channels_.try_emplace({node, TrackPath::Weights});
        if (inserted) {
            const RigMesh& mesh = rig_.meshes[static_cast<std::size_t>(rig_.nodes[node].mesh)];
            it->second.components = mesh.target_count;
            it->second.values.resize(static_cast<std::size_t>(frames_) * mesh.target_count);
            for (std::int32_t f = 0; f < frames_; ++f)
                std::copy(mesh.default_weights.begin(), mesh.default_weights.end(),
                          it->second.values.begin() + static_cast<std::ptrdiff_t>(f) * mesh.target_count);
        }
        return it->second.values;
    }

    // Per-frame delta rotations about local axes, composed onto the rest rotation at the end.
    std::vector<glm::quat>& rotation(int node) {
        auto [it, inserted] = rotations_.try_emplace(node);
        if (inserted) it->second.assign(static_cast<std::size_t>(frames_), glm::quat(1.0f, 0.0f, 0.0f, 0.0f));
        return it->second;
    }

    std::vector<glm::vec3>& translation(int node) {
        auto [it, inserted] = translations_.try_emplace(node);
        if (inserted) it->second.assign(static_cast<std::size_t>(frames_), glm::vec3(0.0f));
        return it->second;
    }

    Tracks finish(double fps) {
        Tracks out;
        out.fps = fps;
        out.last_frame = frames_ - 1;
        for (auto& [node, deltas] : translations_) {
            Dense& d = channels_[{node, TrackPath::Translation}];
            d.components = 3;
            const RigNode& n = rig_.nodes[node];
            for (const glm::vec3& delta : deltas) {
                const glm::vec3 t = n.translation + n.rotation * delta;
                d.values.insert(d.values.end(), {t.x, t.y, t.z});
            }
        }
        for (auto& [node, deltas] : rotations_) {
            Dense& d = channels_[{node, TrackPath::Rotation}];
            d.components = 4;
            glm::quat previous = rig_.nodes[node].rotation;
            for (const glm::quat& delta : deltas) {
                glm::quat q = glm::normalize(rig_.nodes[node].rotation * delta);
                if (glm::dot(q, previous) < 0.0f) q = -q;  // glTF slerps the short way only if signs agree
                previous = q;
                d.values.insert(d.values.end(), {q.x, q.y, q.z, q.w});
            }
        }
        for (auto& [key, dense] : channels_) {
            Track track;
            track.node = key.first;
            track.path = key.second;
            track.components = dense.components;
            track.frames.resize(static_cast<std::size_t>(frames_));
            for (std::int32_t f = 0; f < frames_; ++f) track.frames[static_cast<std::size_t>(f)] = f;
            track.values = std::move(dense.values);
            if (track.path == TrackPath::Weights)
                for (float& v : track.values) v = std::clamp(v, 0.0f, 1.0f);
            out.tracks.push_back(std::move(track));
        }
        return out;
    }

private:
    struct Dense {
        std::size_t components = 0;
        std::vector<float> values;
    };
    const Rig& rig_;
    std::int32_t frames_;
    std::map<std::pair<int, TrackPath>, Dense> channels_;
    std::map<int, std::vector<glm::quat>> rotations_;
    std::map<int, std::vector<glm::vec3>> translations_;
};

// Writes value(frame) in 0..1 through one controller.
template <typename ValueAt>
void drive(ChannelSet& channels, const Rig& rig, const Controller& c, std::int32_t frames, ValueAt value_at) {
    auto amount = [&c](double v) { return c.min + (c.max - c.min) * v; };
    switch (c.kind) {
    case Controller::Kind::None: return;
    case Controller::Kind::Morph:
        for (auto [node, target] : rig.morph_target_users(c.target)) {
            std::vector<float>& w = channels.weights(node);
            const std::size_t stride = rig.meshes[static_cast<std::size_t>(rig.nodes[node].mesh)].target_count;
            for (std::int32_t f = 0; f < frames; ++f) {
                float& slot = w[static_cast<std::size_t>(f) * stride + target];
                slot = static_cast<float>(slot + amount(value_at(f)));
            }
        }
        return;
    case Controller::Kind::NodeRotation: {
        std::vector<glm::quat>& r = channels.rotation(rig.find_node(c.target));
        for (std::int32_t f = 0; f < frames; ++f) {
            const auto angle = static_cast<float>(glm::radians(amount(value_at(f))));
            r[static_cast<std::size_t>(f)] = r[static_cast<std::size_t>(f)] * glm::angleAxis(angle, c.axis);
        }
        return;
    }
    case Controller::Kind::NodeTranslation: {
        std::vector<glm::vec3>& t = channels.translation(rig.find_node(c.target));
        for (std::int32_t f = 0; f < frames; ++f)
            t[static_cast<std::size_t>(f)] += c.axis * static_cast<float>(amount(value_at(f)));
        return;
    }
    }
}

}  // namespace

Tracks bake(const Schedule& schedule, const Rig& rig, const Profile& profile, double fps) {
    // Frame f is at f / fps seconds; the last frame is the first at or after the end of the audio,
    // so the animation covers all of it (the epsilon keeps an exact multiple from adding a frame).
    const auto last = static_cast<std::int32_t>(std::ceil(schedule.duration_s * fps - 1e-9));
    const std::int32_t frames = std::max<std::int32_t>(last, 1) + 1;
    auto time_of = [fps](std::int32_t f) { return static_cast<double>(f) / fps; };
    ChannelSet channels(rig, frames);

    if (!schedule.jaw_open.values.empty())
        drive(channels, rig, profile.controllers.jaw, frames,
              [&](std::int32_t f) { return static_cast<double>(schedule.jaw_open.sample(time_of(f))); });
    if (!schedule.blinks.empty()) {
        auto closure = [&](std::int32_t f) { return blink_closure(schedule.blinks, time_of(f)); };
        drive(channels, rig, profile.controllers.blink_left, frames, closure);
        drive(channels, rig, profile.controllers.blink_right, frames, closure);
    }
    return channels.finish(fps);
}

}  // namespace promanim
