// Section 5.3: a root gaze point (straight ahead to the viewer) held for a share of the time (the
// gaze amount of Fukayama et al., 50 %) and focus points (or, without any, small aversions around the
// root), with shifts at random intervals that snap to vowel onsets.
#include <algorithm>
#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "common/random.hpp"
#include "promanim/schedule.hpp"

namespace promanim {

namespace {

glm::vec3 eye_centre(const Rig& rig, const GazeParams& p) {
    glm::vec3 sum(0.0f);
    int count = 0;
    for (const std::string& eye : p.eyes)
        if (const int n = rig.find_node(eye); n >= 0) {
            sum += glm::vec3(rig.rest_world_matrix(n)[3]);
            ++count;
        }
    if (count > 0) return sum / static_cast<float>(count);
    if (const int head = rig.find_node(p.head_node); head >= 0) return glm::vec3(rig.rest_world_matrix(head)[3]);
    return glm::vec3(0.0f, 1.6f, 0.0f);
}

}  // namespace

glm::quat gaze_rotation(double yaw_deg, double pitch_deg, glm::vec3 forward) {
    const glm::vec3 up(0.0f, 1.0f, 0.0f);
    const glm::vec3 f = glm::normalize(forward - up * glm::dot(forward, up));
    const glm::vec3 left = glm::cross(up, f);
    // Turning about +left by a positive angle takes forward down; looking up is the negative turn.
    return glm::angleAxis(static_cast<float>(glm::radians(yaw_deg)), up) *
           glm::angleAxis(static_cast<float>(glm::radians(-pitch_deg)), left);
}

std::vector<GazeShift> schedule_gaze(const SpeechAnalysis& analysis, const Rig& rig, const GazeParams& p,
                                     std::uint64_t seed) {
    std::vector<GazeShift> out;
    if (!p.enabled || analysis.duration_s <= 0.0) return out;
    Random rng(seed, "gaze");

    // Directions of the focus points from the eyes, in the character's frame (rest pose).
    const glm::vec3 up(0.0f, 1.0f, 0.0f);
    const glm::vec3 forward = glm::normalize(p.forward - up * glm::dot(p.forward, up));
    const glm::vec3 left = glm::cross(up, forward);
    const glm::vec3 eyes = eye_centre(rig, p);
    std::vector<std::pair<double, double>> point_dirs;
    for (const GazePoint& g : p.points) {
        const glm::vec3 target = g.node.empty() ? g.position : glm::vec3(rig.rest_world_matrix(rig.find_node(g.node))[3]);
        const glm::vec3 d = target - eyes;
        const double yaw = glm::degrees(std::atan2(glm::dot(d, left), glm::dot(d, forward)));
        const double flat = std::hypot(glm::dot(d, left), glm::dot(d, forward));
        const double pitch = glm::degrees(std::atan2(glm::dot(d, up), flat));
        point_dirs.emplace_back(yaw, pitch);
    }

    std::vector<double> onsets;
    for (const Vowel& v : analysis.vowels) onsets.push_back(v.onset_s);
    auto snap = [&](double t) {
        auto it = std::lower_bound(onsets.begin(), onsets.end(), t);
        double best = t, best_d = p.snap_to_vowel_s;
        for (auto c : {it, it == onsets.begin() ? it : it - 1})
            if (c != onsets.end() && std::abs(*c - t) <= best_d) {
                best_d = std::abs(*c - t);
                best = *c;
            }
        return best;
    };

    out.push_back(GazeShift{0.0, p.shift_s, 0.0, 0.0, -1, 0.0});
    double time_on_root = 0.0, t = 0.0;
    bool on_root = true;
    while (true) {
        const double hold = rng.uniform(p.min_hold_s, p.max_hold_s);
        const double next = snap(t + hold);
        if (next + p.shift_s >= analysis.duration_s || next <= t + p.shift_s) {
            if (on_root) time_on_root += analysis.duration_s - t;
            break;
        }
        if (on_root) time_on_root += next - t;
        // Steer towards the configured amount: the further the running share is from it, the more
        // likely the next hold goes the other way, so the share converges instead of drifting.
        const double share = time_on_root / next;
        const double p_root = std::clamp(p.root_amount + 2.0 * (p.root_amount - share), 0.0, 1.0);
        const double choose = rng.uniform();
        const double a = rng.uniform(), b = rng.uniform();
        const auto pick = p.points.empty() ? 0 : static_cast<int>(rng.below(p.points.size()));
        t = next;
        const bool to_root = choose < p_root;
        if (to_root && on_root) continue;
        // Staying on the same focus point is a longer hold, not a shift.
        if (!to_root && !on_root && !point_dirs.empty() && pick == out.back().point) continue;
        GazeShift s;
        s.start_s = t;
        s.shift_s = p.shift_s;
        if (to_root) {
            s.point = -1;
        } else if (!point_dirs.empty()) {
            s.point = pick;
            s.yaw_deg = point_dirs[static_cast<std::size_t>(pick)].first;
            s.pitch_deg = point_dirs[static_cast<std::size_t>(pick)].second;
        } else {
            // An aversion: away from the viewer by at least a third of the spread, more often down
            // (Fukayama: downward gaze reads as warm) than up.
            const double yaw_mag = p.aversion_yaw_deg * (1.0 + 2.0 * a) / 3.0;
            s.point = -2;
            s.yaw_deg = (b < 0.5 ? -1.0 : 1.0) * yaw_mag;
            s.pitch_deg = p.aversion_pitch_deg * (b < 0.5 ? 2.0 * b - 0.7 : 2.0 * (b - 0.5) - 0.7);
        }
        s.yaw_deg = std::clamp(s.yaw_deg, -p.max_yaw_deg, p.max_yaw_deg);
        s.pitch_deg = std::clamp(s.pitch_deg, -p.max_pitch_deg, p.max_pitch_deg);
        const GazeShift& prev = out.back();
        const double jump = std::hypot(s.yaw_deg - prev.yaw_deg, s.pitch_deg - prev.pitch_deg);
        s.head_follow = jump > p.head_follow_above_deg ? p.head_follow : 0.0;
        out.push_back(s);
        on_root = to_root;
    }
    return out;
}

}  // namespace promanim
