// How a rig's clip moves, as a viewer sees it: the turn of the joints at the ends of its chains (the
// head; the hands) away from the rest pose, over the clip's time. The scheduler puts the apex of this
// curve, the clip's stroke, on a vowel peak (schedule/gestures.cpp); the baker finds the swing that
// stroke belongs to, so the other swings of a clip that nods or shakes several times can play smaller
// and the stroke reads as the accent (bake/bake.cpp, gestures.<set>.other_swings). One function for
// both, so the swing the baker keeps is the one the scheduler placed.
#pragma once

#include <algorithm>
#include <set>
#include <vector>

#include <glm/gtc/quaternion.hpp>

#include "promanim/rig.hpp"

namespace promanim::motion {

// The value of a clip channel at clip time tau as the glTF sampler plays it: clamped to the first and
// last keys, held for STEP, slerp between rotation keys and lerp between others. The baker plays
// clips with it and clip_turn_curve measures them with it, so the swing measured is the swing baked.
// Inline: it is the inner loop of baking a clip.
inline void sample_channel(const ClipChannel& ch, double tau, float* out) {
    const std::size_t n = ch.components;
    if (ch.times.empty()) return;
    auto it = std::upper_bound(ch.times.begin(), ch.times.end(), static_cast<float>(tau));
    if (it == ch.times.begin()) {
        std::copy_n(ch.values.begin(), n, out);
        return;
    }
    const std::size_t k = static_cast<std::size_t>(it - ch.times.begin()) - 1;
    if (k + 1 >= ch.times.size() || ch.step) {
        std::copy_n(ch.values.begin() + static_cast<std::ptrdiff_t>(k * n), n, out);
        return;
    }
    const double span = ch.times[k + 1] - ch.times[k];
    const auto u = static_cast<float>(span > 0 ? (tau - ch.times[k]) / span : 0.0);
    const float* a = &ch.values[k * n];
    const float* b = &ch.values[(k + 1) * n];
    if (ch.path == TrackPath::Rotation) {
        const glm::quat q = glm::slerp(glm::quat(a[3], a[0], a[1], a[2]), glm::quat(b[3], b[0], b[1], b[2]), u);
        out[0] = q.x;
        out[1] = q.y;
        out[2] = q.z;
        out[3] = q.w;
    } else {
        for (std::size_t c = 0; c < n; ++c) out[c] = a[c] + (b[c] - a[c]) * u;
    }
}

// The clip's turn at kTurnSamples + 1 evenly spaced times over its duration (sample i at
// duration * i / kTurnSamples): per chain of turning joints within `mask` (empty = every rotation
// channel), the angle in radians of the chain's composed rotation (neck then head) from its rest
// rotation, summed over the chains, sampled as the glTF sampler plays the clip (slerp between keys),
// so sparse keys still give the troughs between swings where they are. A clip without rotation
// channels in the mask gives a curve of zeros.
inline constexpr int kTurnSamples = 120;
std::vector<double> clip_turn_curve(const RigClip& clip, const Rig& rig, const std::set<int>& mask);

// The time of the curve's maximum (the earliest of equal maxima), in clip seconds.
double apex_time(const std::vector<double>& turn, double duration_s);

// The swing a stroke belongs to and the rises of its neighbours, in clip seconds:
// before rise_s and after fall_s the clip's other swings, [start_s, end_s] the stroke's own swing (from
// the lowest point before it to the lowest point after it), and over [rise_s, start_s] and
// [end_s, fall_s] the rising half of the neighbouring swing, where a change of scale is made.
struct StrokeSwing {
    double rise_s = 0.0, start_s = 0.0, end_s = 0.0, fall_s = 0.0;
    double stroke_turn = 0.0;         // the curve at the stroke
    double largest_other_turn = 0.0;  // the curve's largest value outside the stroke's swing
    // The scale of the clip's motion at clip time tau so that no other swing turns further than
    // `share` of the stroke: 1 on the stroke's swing, and on the others the scale that brings the
    // largest of them down to that share (1 where they already are within it), eased (smoothstep)
    // in between.
    double weight_at(double tau, double share) const;
};
StrokeSwing stroke_swing(const std::vector<double>& turn, double duration_s, double stroke_s);

}  // namespace promanim::motion
