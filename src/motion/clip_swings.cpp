#include "motion/clip_swings.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <glm/gtc/quaternion.hpp>

namespace promanim::motion {

namespace {

// A rise or fall of less than this share of the curve's range (highest less lowest turn) does not end
// a swing: it is keyframe noise or the drift of a hold, not a movement a viewer counts as another nod.
constexpr double kSwingNoise = 0.1;

double smoothstep(double x) {
    x = std::clamp(x, 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
}

}  // namespace

std::vector<double> clip_turn_curve(const RigClip& clip, const Rig& rig, const std::set<int>& mask) {
    auto sample = [](const ClipChannel& ch, double t) {
        float v[4] = {0.0f, 0.0f, 0.0f, 1.0f};  // identity; every channel here has keys
        sample_channel(ch, t, v);
        return glm::quat(v[3], v[0], v[1], v[2]);
    };
    std::map<int, const ClipChannel*> turning;  // node -> its rotation channel, within the mask
    for (const ClipChannel& ch : clip.channels)
        if (ch.path == TrackPath::Rotation && ch.components == 4 && !ch.times.empty() && ch.values.size() >= 4 * ch.times.size() &&
            (mask.empty() || mask.count(ch.node)))
            turning.emplace(ch.node, &ch);
    // Chains: from each turning joint with no turning descendant up to its highest turning ancestor;
    // joints in between that the clip does not key hold their rest rotation. A chain's turn composes its
    // joints (neck then head), so a shake split between the neck and the head peaks where the head
    // itself turns most, which is what a viewer sees; summing each joint's own angle could pick another
    // swing.
    std::set<int> above;
    for (const auto& [node, ch] : turning)
        for (int p = rig.nodes[static_cast<std::size_t>(node)].parent; p >= 0; p = rig.nodes[static_cast<std::size_t>(p)].parent)
            if (turning.count(p)) above.insert(p);
    std::vector<std::vector<int>> chains;  // each from the end joint up
    for (const auto& [node, ch] : turning) {
        if (above.count(node)) continue;
        std::vector<int> chain{node}, pending;
        for (int p = rig.nodes[static_cast<std::size_t>(node)].parent; p >= 0; p = rig.nodes[static_cast<std::size_t>(p)].parent) {
            pending.push_back(p);
            if (turning.count(p)) {
                chain.insert(chain.end(), pending.begin(), pending.end());
                pending.clear();
            }
        }
        chains.push_back(std::move(chain));
    }
    auto chain_turn = [&](const std::vector<int>& chain, double t) {
        glm::quat q(1.0f, 0.0f, 0.0f, 0.0f);
        for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
            const auto found = turning.find(*it);
            q = q * (found != turning.end() ? sample(*found->second, t) : rig.nodes[static_cast<std::size_t>(*it)].rotation);
        }
        return q;
    };
    // From the rest pose, not the clip's first key: a rig's clip fades in from the base, where the head
    // is as bound, so a shake whose first key is already turned one way peaks, for the viewer, at the
    // swing furthest from the rest.
    std::vector<glm::quat> start;
    for (const auto& chain : chains) {
        glm::quat q(1.0f, 0.0f, 0.0f, 0.0f);
        for (auto it = chain.rbegin(); it != chain.rend(); ++it) q = q * rig.nodes[static_cast<std::size_t>(*it)].rotation;
        start.push_back(q);
    }
    std::vector<double> out(kTurnSamples + 1, 0.0);
    for (int i = 0; i <= kTurnSamples; ++i) {
        const double t = clip.duration_s * i / kTurnSamples;
        double angle = 0.0;
        for (std::size_t c = 0; c < chains.size(); ++c) {
            const glm::quat d = glm::inverse(start[c]) * chain_turn(chains[c], t);
            angle += 2.0 * std::acos(std::min(1.0f, std::abs(d.w)));
        }
        out[static_cast<std::size_t>(i)] = angle;
    }
    return out;
}

double apex_time(const std::vector<double>& turn, double duration_s) {
    double best_t = duration_s / 2, best_angle = -1.0;
    for (std::size_t i = 0; i < turn.size(); ++i)
        if (turn[i] > best_angle + 1e-9) {
            best_angle = turn[i];
            best_t = duration_s * static_cast<double>(i) / kTurnSamples;
        }
    return best_t;
}

StrokeSwing stroke_swing(const std::vector<double>& turn, double duration_s, double stroke_s) {
    StrokeSwing whole{0.0, 0.0, duration_s, duration_s};
    const int n = static_cast<int>(turn.size());
    if (n < 2 || duration_s <= 0.0) return whole;
    const double height = *std::max_element(turn.begin(), turn.end()) - *std::min_element(turn.begin(), turn.end());
    if (height <= 0.0) return whole;
    const double noise = kSwingNoise * height;
    auto at = [&turn](int i) { return turn[static_cast<std::size_t>(i)]; };
    // Down from a crest to the lowest point before the curve rises again by more than the noise
    // (through holds: the last sample of a flat bottom, so a hold stays with the swing it follows).
    auto lowest = [&](int from, int step) {
        int low = from;
        for (int i = from + step; i >= 0 && i < n; i += step) {
            if (at(i) <= at(low)) low = i;
            else if (at(i) > at(low) + noise) break;
        }
        return low;
    };
    // Up from a trough to the crest of the neighbouring swing (its first sample at the top).
    auto highest = [&](int from, int step) {
        int high = from;
        for (int i = from + step; i >= 0 && i < n; i += step) {
            if (at(i) > at(high)) high = i;
            else if (at(i) < at(high) - noise) break;
        }
        return high;
    };
    // A stroke given by the profile, the clip's extras or an edited schedule need not sit on a crest:
    // its swing is the one whose crest it climbs to (the higher one, from a trough).
    const int given = std::clamp(static_cast<int>(std::lround(stroke_s / duration_s * kTurnSamples)), 0, n - 1);
    const int ahead = highest(given, +1), behind = highest(given, -1);
    const int s = at(ahead) >= at(behind) ? ahead : behind;
    const int start = lowest(s, -1), end = lowest(s, +1);
    const int rise = highest(start, -1), fall = highest(end, +1);
    double other = 0.0;
    for (int i = 0; i < n; ++i)
        if (i < start || i > end) other = std::max(other, at(i));
    const double dt = duration_s / kTurnSamples;
    return {rise * dt, start * dt, end * dt, fall * dt, at(s), other};
}

double StrokeSwing::weight_at(double tau, double share) const {
    // The weight scales each joint's turn from the rest, so a swing's turn scales with it.
    const double others = largest_other_turn > share * stroke_turn ? share * stroke_turn / largest_other_turn : 1.0;
    if (tau < start_s) {
        if (start_s <= rise_s) return 1.0;  // the stroke's swing begins with the clip
        return tau <= rise_s ? others : others + (1.0 - others) * smoothstep((tau - rise_s) / (start_s - rise_s));
    }
    if (tau <= end_s) return 1.0;
    if (fall_s <= end_s) return 1.0;  // the stroke's swing ends with the clip
    return tau >= fall_s ? others : 1.0 - (1.0 - others) * smoothstep((tau - end_s) / (fall_s - end_s));
}

}  // namespace promanim::motion
