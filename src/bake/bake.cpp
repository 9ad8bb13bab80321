// Bakes the schedule onto integer frames. Layers, in order: the base layer (a humanoid's standing pose,
// breathing and sway, or a looped idle clip), the character sets' clips (body, legs,
// arms, head; each within its mask, cross-faded with the rest pose or the previous clip), then the
// procedural face channels on top (gaze on eye joints and head, the jaw node, blinks, brows, mouth).
// Rotations compose as deltas from the rest pose, translations add as offsets, morph weights add;
// several controllers may share a channel (glTF has one weights channel per node).
#include "promanim/bake.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <glm/gtc/quaternion.hpp>

#include "motion/clip_swings.hpp"

namespace promanim {

namespace {

double smoothstep(double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
}

// Lids close with an ease-in-out over close_s and reopen over open_s (fast close, slow open).
double blink_closure(const std::vector<BlinkEvent>& blinks, double t) {
    auto it = std::upper_bound(blinks.begin(), blinks.end(), t,
                               [](double time, const BlinkEvent& b) { return time < b.start_s; });
    if (it == blinks.begin()) return 0.0;
    const BlinkEvent& b = *(it - 1);
    const double local = t - b.start_s;
    if (local < b.close_s) return smoothstep(local / b.close_s);
    if (local < b.close_s + b.open_s) return smoothstep(1.0 - (local - b.close_s) / b.open_s);
    return 0.0;
}

// Dense per-frame channels, keyed by node so output order is stable.
class ChannelSet {
public:
    ChannelSet(const Rig& rig, std::int32_t frames) : rig_(rig), frames_(frames) {}

    std::int32_t frames() const { return frames_; }

    std::vector<float>& weights(int node) {
        auto [it, inserted] = weights_.try_emplace(node);
        if (inserted) {
            const RigMesh& mesh = rig_.meshes[static_cast<std::size_t>(rig_.nodes[node].mesh)];
            it->second.resize(static_cast<std::size_t>(frames_) * mesh.target_count);
            for (std::int32_t f = 0; f < frames_; ++f)
                std::copy(mesh.default_weights.begin(), mesh.default_weights.end(),
                          it->second.begin() + static_cast<std::ptrdiff_t>(f) * mesh.target_count);
        }
        return it->second;
    }

    // Per-frame rotations relative to the rest pose, in the node's local frame: final = rest * delta.
    std::vector<glm::quat>& rotation(int node) {
        auto [it, inserted] = rotations_.try_emplace(node);
        if (inserted) it->second.assign(static_cast<std::size_t>(frames_), glm::quat(1.0f, 0.0f, 0.0f, 0.0f));
        return it->second;
    }

    // Per-frame offsets from the rest translation, in the parent's frame: final = rest + offset.
    std::vector<glm::vec3>& translation(int node) {
        auto [it, inserted] = translations_.try_emplace(node);
        if (inserted) it->second.assign(static_cast<std::size_t>(frames_), glm::vec3(0.0f));
        return it->second;
    }

    Tracks finish(double fps) {
        Tracks out;
        out.fps = fps;
        out.last_frame = frames_ - 1;
        std::set<int> nodes;
        for (const auto& [n, v] : translations_) nodes.insert(n);
        for (const auto& [n, v] : rotations_) nodes.insert(n);
        for (const auto& [n, v] : weights_) nodes.insert(n);
        auto track = [this](int node, TrackPath path, std::size_t components, std::vector<float> values) {
            Track t = every_frame_track(node, path, components, frames_);
            t.values = std::move(values);
            return t;
        };
        for (int node : nodes) {
            const RigNode& n = rig_.nodes[static_cast<std::size_t>(node)];
            if (auto it = translations_.find(node); it != translations_.end()) {
                std::vector<float> v(3 * it->second.size());  // written in place: an insert per key was a visible cost
                float* out_v = v.data();
                for (const glm::vec3& offset : it->second) {
                    const glm::vec3 t = n.translation + offset;
                    *out_v++ = t.x, *out_v++ = t.y, *out_v++ = t.z;
                }
                out.tracks.push_back(track(node, TrackPath::Translation, 3, std::move(v)));
            }
            if (auto it = rotations_.find(node); it != rotations_.end()) {
                std::vector<float> v(4 * it->second.size());
                float* out_v = v.data();
                glm::quat previous = n.rotation;
                for (const glm::quat& delta : it->second) {
                    glm::quat q = glm::normalize(n.rotation * delta);
                    if (glm::dot(q, previous) < 0.0f) q = -q;  // no sign flips between keys
                    previous = q;
                    *out_v++ = q.x, *out_v++ = q.y, *out_v++ = q.z, *out_v++ = q.w;
                }
                out.tracks.push_back(track(node, TrackPath::Rotation, 4, std::move(v)));
            }
            if (auto it = weights_.find(node); it != weights_.end()) {
                for (float& w : it->second) w = std::clamp(w, 0.0f, 1.0f);
                const std::size_t targets = rig_.meshes[static_cast<std::size_t>(n.mesh)].target_count;
                out.tracks.push_back(track(node, TrackPath::Weights, targets, std::move(it->second)));
            }
        }
        return out;
    }

private:
    const Rig& rig_;
    std::int32_t frames_;
    std::map<int, std::vector<float>> weights_;
    std::map<int, std::vector<glm::quat>> rotations_;
    std::map<int, std::vector<glm::vec3>> translations_;
};

// Adds value(frame) in 0..1 through every controller of a role, over frames [first, last].
template <typename ValueAt>
void drive(ChannelSet& channels, const Rig& rig, const ControllerList& list, std::int32_t first, std::int32_t last,
           ValueAt value_at) {
    first = std::max<std::int32_t>(first, 0);
    last = std::min<std::int32_t>(last, channels.frames() - 1);
    for (const Controller& c : list) {
        auto amount = [&c](double v) { return c.min + (c.max - c.min) * v; };
        switch (c.kind) {
        case Controller::Kind::None: break;
        case Controller::Kind::Morph:
            for (auto [node, target] : rig.morph_target_users(c.target)) {
                std::vector<float>& w = channels.weights(node);
                const std::size_t stride = rig.meshes[static_cast<std::size_t>(rig.nodes[node].mesh)].target_count;
                for (std::int32_t f = first; f <= last; ++f) {
                    const double v = value_at(f);
                    // A controller at rest adds its min; skip exact zeros so overlapping events do not
                    // add the resting offset twice.
                    if (v == 0.0 && c.min == 0.0) continue;
                    w[static_cast<std::size_t>(f) * stride + target] += static_cast<float>(amount(v));
                }
            }
            break;
        case Controller::Kind::NodeRotation: {
            std::vector<glm::quat>& r = channels.rotation(rig.find_node(c.target));
            for (std::int32_t f = first; f <= last; ++f) {
                const auto angle = static_cast<float>(glm::radians(amount(value_at(f))));
                r[static_cast<std::size_t>(f)] = r[static_cast<std::size_t>(f)] * glm::angleAxis(angle, c.axis);
            }
            break;
        }
        case Controller::Kind::NodeTranslation: {
            const int node = rig.find_node(c.target);
            const glm::quat rest = rig.nodes[static_cast<std::size_t>(node)].rotation;
            std::vector<glm::vec3>& t = channels.translation(node);
            for (std::int32_t f = first; f <= last; ++f)
                t[static_cast<std::size_t>(f)] += rest * c.axis * static_cast<float>(amount(value_at(f)));
            break;
        }
        }
    }
}

// ---- Clips ----

// Scales a rotation delta's angle (amplitude above 1 exaggerates the authored motion).
glm::quat scale_rotation(const glm::quat& delta, double weight) {
    glm::quat d = delta.w < 0.0f ? -delta : delta;
    const float angle = glm::angle(d);
    if (angle < 1e-7f) return glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
    return glm::angleAxis(static_cast<float>(angle * weight), glm::axis(d));
}

std::vector<int> mask_of(const BakeParams::SetMask& set, const Rig& rig) {
    std::set<int> nodes;
    if (!set.nodes.empty()) {
        for (const std::string& n : set.nodes)
            if (const int i = rig.find_node(n); i >= 0) nodes.insert(i);
    } else {
        for (const std::string& name : set.clips)
            if (const int c = rig.find_clip(name); c >= 0)
                for (const ClipChannel& ch : rig.clips[static_cast<std::size_t>(c)].channels) nodes.insert(ch.node);
    }
    return {nodes.begin(), nodes.end()};
}

// The base layer goes in first: every other layer composes onto it. A procedural base is the static
// standing pose times its waves per frame; an idle clip loops from t = 0.
// Lung volume 0 (exhaled) .. 1 (full) at each frame from the schedule's breaths.
std::vector<double> lung_volume(const std::vector<BreathEvent>& breaths, std::int32_t frames, double fps) {
    std::vector<double> out(static_cast<std::size_t>(frames), 0.0);
    for (const BreathEvent& b : breaths) {
        const auto first = std::max<std::int32_t>(0, static_cast<std::int32_t>(std::ceil(b.start_s * fps - 1e-9)));
        const auto last = std::min<std::int32_t>(frames - 1, static_cast<std::int32_t>(std::floor(b.end_s * fps + 1e-9)));
        for (std::int32_t f = first; f <= last; ++f) {
            const double t = f / fps;
            out[static_cast<std::size_t>(f)] = t <= b.peak_s ? smoothstep((t - b.start_s) / (b.peak_s - b.start_s))
                                                             : 1.0 - smoothstep((t - b.peak_s) / (b.end_s - b.peak_s));
        }
    }
    return out;
}

void bake_base(ChannelSet& channels, const Rig& rig, const BaseLayer& base, const std::vector<BreathEvent>& breaths,
               double fps) {
    const std::int32_t frames = channels.frames();
    if (base.idle_clip >= 0) {
        const RigClip& clip = rig.clips[static_cast<std::size_t>(base.idle_clip)];
        if (clip.duration_s <= 0.0) return;
        for (const ClipChannel& ch : clip.channels) {
            if (ch.path != TrackPath::Rotation && ch.path != TrackPath::Translation) continue;
            const RigNode& node = rig.nodes[static_cast<std::size_t>(ch.node)];
            const glm::quat rest_inverse = glm::inverse(node.rotation);
            for (std::int32_t f = 0; f < frames; ++f) {
                float v[4];
                motion::sample_channel(ch, std::fmod(f / fps, clip.duration_s), v);
                if (ch.path == TrackPath::Rotation)
                    channels.rotation(ch.node)[static_cast<std::size_t>(f)] = rest_inverse * glm::quat(v[3], v[0], v[1], v[2]);
                else
                    channels.translation(ch.node)[static_cast<std::size_t>(f)] = glm::vec3(v[0], v[1], v[2]) - node.translation;
            }
        }
        return;
    }
    const std::vector<double> lungs = breaths.empty() ? std::vector<double>{} : lung_volume(breaths, frames, fps);
    for (const BaseJoint& j : base.joints) {
        std::vector<glm::quat>& r = channels.rotation(j.node);
        if (j.waves.empty()) {
            std::fill(r.begin(), r.end(), j.pose);
            continue;
        }
        constexpr double kTwoPi = 6.283185307179586;
        for (std::int32_t f = 0; f < frames; ++f) {
            const double t = f / fps;
            glm::quat q = j.pose;
            for (const BaseWave& w : j.waves) {
                const double deg = w.breath && !lungs.empty()
                                       ? w.bias_deg + w.amplitude_deg * (2.0 * lungs[static_cast<std::size_t>(f)] - 1.0)
                                       : w.bias_deg + w.amplitude_deg * std::sin(kTwoPi * w.rate_hz * t + w.phase);
                q = q * glm::angleAxis(static_cast<float>(glm::radians(deg)), w.axis);
            }
            r[static_cast<std::size_t>(f)] = q;
        }
    }
}

// Whether a channel holds its joint near the rest pose for the whole clip: every rotation key within
// max_deg of the rest rotation, every translation key within 1 % of the rest offset.
bool holds_rest(const ClipChannel& ch, const RigNode& node, double max_deg) {
    const std::size_t n = ch.components;
    if (n == 0) return true;
    for (std::size_t k = 0; (k + 1) * n <= ch.values.size(); ++k) {
        const float* v = &ch.values[k * n];
        if (ch.path == TrackPath::Rotation) {
            const float d = std::abs(glm::dot(glm::normalize(node.rotation), glm::normalize(glm::quat(v[3], v[0], v[1], v[2]))));
            if (2.0 * std::acos(std::min(1.0f, d)) > glm::radians(max_deg)) return false;
        } else if (glm::distance(glm::vec3(v[0], v[1], v[2]), node.translation) >
                   0.01f * std::max(glm::length(node.translation), 1e-6f)) {
            return false;
        }
    }
    return true;
}

// The stroke as the accent of a rig's clip (gestures.<set>.other_swings below 1). A clip that nods or
// shakes several times has no one apex a viewer can see on the vowel: RobotExpressive's Yes and No
// swing three or four times, the first and third swings equal to the degree, so the head was as often
// furthest on the swing 0.42 s after the vowel as on the one the scheduler put on its peak. As a
// speaker's repeated nods after the accented one are smaller (the library's own shake decays to half,
// then a fifth), the stroke's swing plays as authored and the others are scaled so that none turns
// further than `other_swings` of it, measured from the base the clip blends in from (a clip whose
// stroke already dominates that much plays as authored). The scale changes over the rising half of
// each neighbouring swing, from the trough where the head passes closest to the base, so it reads as
// a smaller repetition, not as a jump. Library clips are built with one dominant stroke and play as
// generated.
struct SwingShape {
    motion::StrokeSwing swing;
    double share = 1.0;
    bool active = false;
    double weight_at(double tau) const { return active ? swing.weight_at(tau, share) : 1.0; }
};

void bake_clip_set(ChannelSet& channels, const Rig& rig, const std::vector<const ClipEvent*>& events,
                   const std::vector<int>& mask, double other_swings, const BaseLayer& base, double fps) {
    if (events.empty() || mask.empty()) return;
    const std::set<int> in_mask(mask.begin(), mask.end());
    std::map<int, std::vector<double>> turn_of_clip;  // the turn curve of each rig clip the events play
    // Per node in the mask: the running delta, cross-faded from event to event.
    std::map<int, std::vector<glm::quat>> rot;
    std::map<int, std::vector<glm::vec3>> trans;
    // The per-node curve, allocated once (not a fresh vector per frame: that made baking quadratic).
    auto dense = [frames = static_cast<std::size_t>(channels.frames())](auto& map, int node, auto rest) -> auto& {
        auto it = map.find(node);
        if (it == map.end()) it = map.emplace(node, std::vector<decltype(rest)>(frames, rest)).first;
        return it->second;
    };
    for (const ClipEvent* e : events) {
        const int clip_index = rig.find_clip(e->clip);
        const RigClip& clip = rig.clips[static_cast<std::size_t>(clip_index)];
        SwingShape shape;
        if (!clip.layered && other_swings < 1.0 && clip.duration_s > 0.0) {
            auto it = turn_of_clip.find(clip_index);
            if (it == turn_of_clip.end()) it = turn_of_clip.emplace(clip_index, motion::clip_turn_curve(clip, rig, in_mask)).first;
            // The stroke in clip time, from the event (so an edited schedule's stroke is the one kept).
            shape.swing = motion::stroke_swing(it->second, clip.duration_s, (e->stroke_s - e->start_s) * e->speed);
            shape.share = other_swings;
            shape.active = true;
        }
        const auto first = static_cast<std::int32_t>(std::ceil(e->start_s * fps - 1e-9));
        const auto last = std::min<std::int32_t>(static_cast<std::int32_t>(std::floor(e->end_s * fps + 1e-9)),
                                                 channels.frames() - 1);
        for (const ClipChannel& ch : clip.channels) {
            if (!in_mask.count(ch.node)) continue;  // a head clip never moves the arms
            if (ch.path != TrackPath::Rotation && ch.path != TrackPath::Translation) continue;
            // On a base, a rig clip's channel that only holds its joint at the bind pose (the resting arm
            // of a one-handed clip: within 2 deg, or within 10 deg where the base moved the joint more
            // than 20 deg, as it does an A- or T-posed upper arm) leaves the base showing instead of
            // pulling the joint back to the bind pose.
            if (!clip.layered && !base.empty()) {
                const RigNode& n = rig.nodes[static_cast<std::size_t>(ch.node)];
                const glm::quat b = base.pose_of(ch.node);
                const bool moved_far = 2.0 * std::acos(std::min(1.0f, std::abs(b.w))) > glm::radians(20.0);
                if (holds_rest(ch, n, 2.0) || (moved_far && holds_rest(ch, n, 10.0))) continue;
            }
            const RigNode& node = rig.nodes[static_cast<std::size_t>(ch.node)];
            const glm::quat rest_inverse = glm::inverse(node.rotation);
            // A library clip adds its delta on top of the base; a rig's own clip was authored from the
            // rest pose, so it takes the base pose back out and shows as authored (plus the base's waves).
            const glm::quat base_inverse = clip.layered ? glm::quat(1, 0, 0, 0) : glm::inverse(base.pose_of(ch.node));
            for (std::int32_t f = std::max(first, 0); f <= last; ++f) {
                const double t = f / fps;
                const double fade = std::min(e->blend_in_s > 0 ? smoothstep((t - e->start_s) / e->blend_in_s) : 1.0,
                                             e->blend_out_s > 0 ? smoothstep((e->end_s - t) / e->blend_out_s) : 1.0);
                float v[4];
                const double tau = (t - e->start_s) * e->speed;
                motion::sample_channel(ch, tau, v);
                const double weight = e->weight * shape.weight_at(tau);
                if (ch.path == TrackPath::Rotation) {
                    auto& r = dense(rot, ch.node, glm::quat(1, 0, 0, 0));
                    const glm::quat delta =
                        base_inverse * scale_rotation(rest_inverse * glm::quat(v[3], v[0], v[1], v[2]), weight);
                    r[static_cast<std::size_t>(f)] = glm::slerp(r[static_cast<std::size_t>(f)], delta, static_cast<float>(fade));
                } else {
                    auto& tr = dense(trans, ch.node, glm::vec3(0.0f));
                    const glm::vec3 offset = (glm::vec3(v[0], v[1], v[2]) - node.translation) * static_cast<float>(weight);
                    tr[static_cast<std::size_t>(f)] += (offset - tr[static_cast<std::size_t>(f)]) * static_cast<float>(fade);
                }
            }
        }
    }
    for (auto& [node, deltas] : rot) {
        std::vector<glm::quat>& out = channels.rotation(node);
        for (std::size_t f = 0; f < deltas.size(); ++f) out[f] = out[f] * deltas[f];
    }
    for (auto& [node, offsets] : trans) {
        std::vector<glm::vec3>& out = channels.translation(node);
        for (std::size_t f = 0; f < offsets.size(); ++f) out[f] += offsets[f];
    }
}

// ---- Face ----

std::int32_t frame_at_or_after(double t, double fps) { return static_cast<std::int32_t>(std::ceil(t * fps - 1e-9)); }
std::int32_t frame_at_or_before(double t, double fps) { return static_cast<std::int32_t>(std::floor(t * fps + 1e-9)); }

// Shape envelope of an event: eases up to the peak, holds to release, eases down to the end.
double bump(double t, double start, double peak, double release, double end) {
    if (t <= start || t >= end) return 0.0;
    if (t < peak) return smoothstep((t - start) / (peak - start));
    if (t <= release) return 1.0;
    return smoothstep((end - t) / (end - release));
}

void bake_gaze(ChannelSet& channels, const Rig& rig, const BakeParams& params, const std::vector<GazeShift>& gaze,
               double fps) {
    if (gaze.empty()) return;
    const std::int32_t frames = channels.frames();
    const GazeCurves curves = gaze_curves(gaze, fps, frames);
    const std::vector<double>& yaw = curves.yaw_deg;
    const std::vector<double>& pitch = curves.pitch_deg;
    const std::vector<double>& follow = curves.head_follow;
    const BakeParams::Gaze& p = params.gaze;
    // Each driven node's rest rotation in the world, once (walking the parent chain per frame was half
    // of the gaze bake's cost).
    struct Driven {
        int node;
        glm::quat world_rest;
    };
    auto driven_node = [&rig](int node) { return Driven{node, glm::quat_cast(rig.rest_world_matrix(node))}; };
    auto local_delta = [&](const Driven& d, double y, double pi) {
        // A world-frame turn expressed in the node's local frame (rest pose).
        return glm::inverse(d.world_rest) * gaze_rotation(y, pi, p.forward) * d.world_rest;
    };
    const int head_node = p.head_node.empty() ? -1 : rig.find_node(p.head_node);
    const Driven head = head_node >= 0 ? driven_node(head_node) : Driven{-1, glm::quat(1.0f, 0.0f, 0.0f, 0.0f)};
    std::vector<Driven> eyes;
    for (const std::string& eye : p.eyes) eyes.push_back(driven_node(rig.find_node(eye)));
    for (std::int32_t f = 0; f < frames; ++f) {
        const auto i = static_cast<std::size_t>(f);
        const double h = head_node >= 0 ? follow[i] : 0.0;
        if (head_node >= 0 && h > 0.0) channels.rotation(head_node)[i] *= local_delta(head, yaw[i] * h, pitch[i] * h);
        for (const Driven& eye : eyes)
            channels.rotation(eye.node)[i] *= local_delta(eye, yaw[i] * (1.0 - h), pitch[i] * (1.0 - h));
    }
    if (p.eyes.empty()) {
        const Controllers& c = params.controllers;
        const double my = std::max(p.max_yaw_deg, 1e-6), mp = std::max(p.max_pitch_deg, 1e-6);
        drive(channels, rig, c.look_left, 0, frames - 1, [&](std::int32_t f) { return std::clamp(yaw[f] / my, 0.0, 1.0); });
        drive(channels, rig, c.look_right, 0, frames - 1, [&](std::int32_t f) { return std::clamp(-yaw[f] / my, 0.0, 1.0); });
        drive(channels, rig, c.look_up, 0, frames - 1, [&](std::int32_t f) { return std::clamp(pitch[f] / mp, 0.0, 1.0); });
        drive(channels, rig, c.look_down, 0, frames - 1, [&](std::int32_t f) { return std::clamp(-pitch[f] / mp, 0.0, 1.0); });
    }
}

// The controllers.* key a mouth shape drives.
const char* shape_role(const Controllers& c, const std::string& shape) {
    if (shape == "aa") return "viseme_aa";
    if (shape == "E") return "viseme_E";
    if (shape == "I") return "viseme_I";
    if (shape == "O") return "viseme_O";
    if (shape == "PP") return "viseme_PP";
    if (shape == "FF") return "viseme_FF";
    if (shape == "SS") return "viseme_SS";
    if (shape == "nn") return "viseme_nn";
    // The paper's default: the schwa mapped to a simple U shape.
    return driven(c.mouth_shape) ? "mouth_shape" : "viseme_U";
}

// Calls visit(role key, controllers, first frame, last frame, value_at) for every face event of the
// schedule (jaw, blinks, brows, mouth shapes), value_at(frame) in 0..1: the one description of the face
// that both the glTF bake and the face curves of a VRM animation use.
template <typename Visit>
void visit_face_events(const Schedule& schedule, const Controllers& c, double fps, std::int32_t frames, Visit&& visit) {
    auto time_of = [fps](std::int32_t f) { return static_cast<double>(f) / fps; };
    if (!schedule.jaw_open.values.empty())
        visit("jaw", c.jaw, 0, frames - 1,
              [&](std::int32_t f) { return static_cast<double>(schedule.jaw_open.sample(time_of(f))); });
    if (!schedule.blinks.empty()) {
        auto closure = [&](std::int32_t f) { return blink_closure(schedule.blinks, time_of(f)); };
        visit("blink_left", c.blink_left, 0, frames - 1, closure);
        visit("blink_right", c.blink_right, 0, frames - 1, closure);
    }
    for (const BrowEvent& b : schedule.brows) {
        visit(b.frown ? "brow_frown" : "brow_raise", b.frown ? c.brow_frown : c.brow_raise,
              frame_at_or_after(b.start_s, fps), frame_at_or_before(b.end_s, fps), [&](std::int32_t f) {
                  return b.amount * bump(time_of(f), b.start_s, b.peak_s, b.release_s, b.end_s);
              });
    }
    // Mouth shapes: where two vowels' shapes overlap, each keeps its own envelope and the weights add,
    // clamped to [0, 1] at the end.
    auto envelope = [&](const MouthEvent& m, std::int32_t f) {
        return m.weight * bump(time_of(f), m.start_s, m.peak_s, std::max(m.peak_s, m.release_s), m.end_s);
    };
    // Shut lips hide every other shape: the next vowel's shape, anticipated into a /p b m/ (rounding
    // before /ao/), would otherwise part the lips of a rig whose vowel shapes open the mouth (the Rocketbox
    // AO_a), while the jaw and the lip-closing shape say closed. Other shapes are scaled by what the
    // closure leaves open, 1 - PP.
    std::vector<double> lips_shut;
    for (const MouthEvent& m : schedule.mouth) {
        if (m.shape != "PP") continue;
        if (lips_shut.empty()) lips_shut.assign(static_cast<std::size_t>(frames), 0.0);
        for (std::int32_t f = std::max(0, frame_at_or_after(m.start_s, fps)); f <= std::min(frames - 1, frame_at_or_before(m.end_s, fps)); ++f)
            lips_shut[static_cast<std::size_t>(f)] = std::min(1.0, lips_shut[static_cast<std::size_t>(f)] + envelope(m, f));
    }
    for (const MouthEvent& m : schedule.mouth) {
        const char* role = shape_role(c, m.shape);
        const bool hidden_by_closure = m.shape != "PP" && !lips_shut.empty();
        visit(role, *controller_list(c, role), frame_at_or_after(m.start_s, fps), frame_at_or_before(m.end_s, fps),
              [&](std::int32_t f) {
                  const double open = hidden_by_closure && f >= 0 && f < frames ? 1.0 - lips_shut[static_cast<std::size_t>(f)] : 1.0;
                  return envelope(m, f) * open;
              });
    }
}

}  // namespace

BakeParams bake_params(const Profile& profile) {
    BakeParams out;
    out.fps = profile.animation.fps;
    out.controllers = profile.controllers;
    for (const CharacterSetInfo& set : character_sets()) {
        const ClipSetParams& p = profile.gestures[set.set];
        out.masks[index_of(set.set)] = {p.nodes, p.clips, p.other_swings};
    }
    out.gaze.forward = profile.gaze.forward;
    out.gaze.eyes = profile.gaze.eyes;
    out.gaze.head_node = profile.gaze.head_node;
    out.gaze.max_yaw_deg = profile.gaze.max_yaw_deg;
    out.gaze.max_pitch_deg = profile.gaze.max_pitch_deg;
    return out;
}

Tracks bake(const Schedule& schedule, const Rig& rig, const BakeParams& params, const BaseLayer& base) {
    const double fps = params.fps;
    // Frame f is at f / fps seconds; the last frame is the first at or after the end of the audio,
    // so the animation covers all of it (the epsilon keeps an exact multiple from adding a frame).
    const auto last = static_cast<std::int32_t>(std::ceil(schedule.duration_s * fps - 1e-9));
    const std::int32_t frames = std::max<std::int32_t>(last, 1) + 1;
    ChannelSet channels(rig, frames);
    bake_base(channels, rig, base, schedule.breaths, fps);

    // Character sets, each within its mask; sets compose in a fixed order.
    for (const CharacterSet set : {CharacterSet::body, CharacterSet::legs, CharacterSet::arms, CharacterSet::head}) {
        std::vector<const ClipEvent*> events;
        for (const ClipEvent& e : schedule.clips)
            if (e.set == set && rig.find_clip(e.clip) >= 0) events.push_back(&e);
        const BakeParams::SetMask& set_params = params.masks[index_of(set)];
        bake_clip_set(channels, rig, events, mask_of(set_params, rig), set_params.other_swings, base, fps);
    }

    bake_gaze(channels, rig, params, schedule.gaze, fps);

    visit_face_events(schedule, params.controllers, fps, frames,
                      [&](const char*, const ControllerList& list, std::int32_t first, std::int32_t last_frame, auto value_at) {
                          drive(channels, rig, list, first, last_frame, value_at);
                      });
    return channels.finish(fps);
}

GazeCurves gaze_curves(const std::vector<GazeShift>& gaze, double fps, std::int32_t frames) {
    GazeCurves out;
    out.yaw_deg.assign(static_cast<std::size_t>(frames), 0.0);
    out.pitch_deg = out.yaw_deg;
    out.head_follow = out.yaw_deg;
    if (gaze.empty()) return out;
    std::size_t k = 0;
    double from_yaw = 0, from_pitch = 0, from_follow = 0;
    for (std::int32_t f = 0; f < frames; ++f) {
        const double t = f / fps;
        while (k + 1 < gaze.size() && gaze[k + 1].start_s <= t) {
            // The eyes leave from wherever the previous shift had brought them.
            const GazeShift& s = gaze[k];
            const double u = smoothstep((gaze[k + 1].start_s - s.start_s) / s.shift_s);
            from_yaw += (s.yaw_deg - from_yaw) * u;
            from_pitch += (s.pitch_deg - from_pitch) * u;
            from_follow += (s.head_follow - from_follow) * u;
            ++k;
        }
        const GazeShift& s = gaze[k];
        const double u = t < s.start_s ? 0.0 : smoothstep((t - s.start_s) / s.shift_s);
        const auto i = static_cast<std::size_t>(f);
        out.yaw_deg[i] = from_yaw + (s.yaw_deg - from_yaw) * u;
        out.pitch_deg[i] = from_pitch + (s.pitch_deg - from_pitch) * u;
        out.head_follow[i] = from_follow + (s.head_follow - from_follow) * u;
    }
    return out;
}

FaceCurves bake_face_curves(const Schedule& schedule, const Controllers& controllers, double fps) {
    const auto last = static_cast<std::int32_t>(std::ceil(schedule.duration_s * fps - 1e-9));
    FaceCurves out;
    out.fps = fps;
    out.frames = std::max<std::int32_t>(last, 1) + 1;
    visit_face_events(schedule, controllers, fps, out.frames,
                      [&](const char* role, const ControllerList&, std::int32_t first, std::int32_t last_frame,
                          auto value_at) {
                          std::vector<double>& curve = out.roles[role];
                          curve.resize(static_cast<std::size_t>(out.frames), 0.0);
                          first = std::max<std::int32_t>(first, 0);
                          last_frame = std::min<std::int32_t>(last_frame, out.frames - 1);
                          for (std::int32_t f = first; f <= last_frame; ++f) curve[static_cast<std::size_t>(f)] += value_at(f);
                      });
    out.gaze = gaze_curves(schedule.gaze, fps, out.frames);
    return out;
}

}  // namespace promanim
