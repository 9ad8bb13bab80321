// How a rig's clip moves, as a viewer sees it: the turn of the joints at the ends of its chains (the
// head; the hands) away from the rest pose, over the clip's time. The scheduler puts the apex of this
// curve, the clip's stroke, on a vowel peak (schedule/gestures.cpp); the baker finds the swing that
// stroke belongs to, so the other swings of a clip that nods or shakes several times can play smaller
// and the stroke reads as the accent (bake/bake.cpp, gestures.<set>.other_swings). One function for
// both, so the swing the baker keeps is the one the scheduler placed.
#pragma once

#include <set>
#include <vector>

#include "promanim/rig.hpp"

namespace promanim::motion {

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
