#include "motion_figures.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "motion/pose.hpp"
#include "promanim/motion.hpp"
#include "promanim/rig.hpp"
#include "promanim/rig_map.hpp"

namespace promanim::test {

namespace {

nlohmann::json read_json(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return nlohmann::json::parse(ss.str());
}

// Value of a channel at time t (linear, slerp for rotations; held outside the keys).
void sample(const ClipChannel& ch, double t, float* out) {
    const std::size_t n = ch.components;
    auto it = std::upper_bound(ch.times.begin(), ch.times.end(), static_cast<float>(t));
    if (it == ch.times.begin()) return (void)std::copy_n(ch.values.begin(), n, out);
    const std::size_t k = static_cast<std::size_t>(it - ch.times.begin()) - 1;
    if (k + 1 >= ch.times.size() || ch.step) return (void)std::copy_n(ch.values.begin() + static_cast<std::ptrdiff_t>(k * n), n, out);
    const float u = static_cast<float>((t - ch.times[k]) / (ch.times[k + 1] - ch.times[k]));
    const float* a = &ch.values[k * n];
    const float* b = &ch.values[(k + 1) * n];
    if (ch.path == TrackPath::Rotation) {
        const glm::quat q = glm::slerp(glm::quat(a[3], a[0], a[1], a[2]), glm::quat(b[3], b[0], b[1], b[2]), u);
        out[0] = q.x, out[1] = q.y, out[2] = q.z, out[3] = q.w;
    } else {
        for (std::size_t c = 0; c < n; ++c) out[c] = a[c] + (b[c] - a[c]) * u;
    }
}

struct Posed {
    std::vector<glm::mat4> world;
    glm::vec3 position(int n) const { return glm::vec3(world[static_cast<std::size_t>(n)][3]); }
    glm::quat rotation(int n) const {
        glm::mat3 m(world[static_cast<std::size_t>(n)]);
        for (int c = 0; c < 3; ++c) m[c] = glm::normalize(m[c]);
        return glm::normalize(glm::quat_cast(m));
    }
};

// Forward kinematics of every node with the clip sampled at t (nodes the clip does not key stay at rest).
Posed pose_at(const Rig& rig, const RigClip* clip, double t) {
    std::vector<glm::vec3> tr(rig.nodes.size()), sc(rig.nodes.size());
    std::vector<glm::quat> ro(rig.nodes.size());
    for (std::size_t i = 0; i < rig.nodes.size(); ++i) {
        tr[i] = rig.nodes[i].translation;
        ro[i] = rig.nodes[i].rotation;
        sc[i] = rig.nodes[i].scale;
    }
    if (clip)
        for (const ClipChannel& ch : clip->channels) {
            float v[4];
            if (ch.path == TrackPath::Weights) continue;
            sample(ch, t, v);
            const auto i = static_cast<std::size_t>(ch.node);
            if (ch.path == TrackPath::Rotation) ro[i] = glm::normalize(glm::quat(v[3], v[0], v[1], v[2]));
            else if (ch.path == TrackPath::Translation) tr[i] = glm::vec3(v[0], v[1], v[2]);
            else sc[i] = glm::vec3(v[0], v[1], v[2]);
        }
    Posed p;
    p.world.assign(rig.nodes.size(), glm::mat4(1.0f));
    std::vector<char> done(rig.nodes.size(), 0);
    std::vector<int> stack;
    for (std::size_t i = 0; i < rig.nodes.size(); ++i) {
        for (int n = static_cast<int>(i); n >= 0 && !done[static_cast<std::size_t>(n)]; n = rig.nodes[static_cast<std::size_t>(n)].parent)
            stack.push_back(n);
        while (!stack.empty()) {
            const auto n = static_cast<std::size_t>(stack.back());
            stack.pop_back();
            const int parent = rig.nodes[n].parent;
            const glm::mat4 local = glm::translate(glm::mat4(1.0f), tr[n]) * glm::mat4_cast(ro[n]) * glm::scale(glm::mat4(1.0f), sc[n]);
            p.world[n] = parent >= 0 ? p.world[static_cast<std::size_t>(parent)] * local : local;
            done[n] = 1;
        }
    }
    return p;
}

double angle_deg(const glm::vec3& a, const glm::vec3& b) {
    const float c = glm::dot(glm::normalize(a), glm::normalize(b));
    return glm::degrees(std::acos(std::clamp(c, -1.0f, 1.0f)));
}

double rotation_deg(const glm::quat& q) {
    return glm::degrees(2.0 * std::acos(std::min(1.0f, std::abs(glm::normalize(q).w))));
}

struct Span {
    double start, end;
    bool library = false;  // a clip of the built-in gesture library ("promanim:...")
    std::string clip;
};

bool inside(const std::vector<Span>& spans, double t) {
    return std::any_of(spans.begin(), spans.end(), [t](const Span& s) { return t >= s.start && t <= s.end; });
}

}  // namespace

MotionFigures measure_motion(const std::filesystem::path& output, const std::filesystem::path& tags_path,
                             const std::filesystem::path& schedule_path, const std::string& animation) {
    MotionFigures f;
    const RigDocument doc = read_rig(output, RigLimits{});
    const Rig& rig = doc.rig();
    const RigMap map = map_rig(rig, read_vrm_info(doc));
    f.humanoid = is_humanoid(rig, map);
    const int anim = rig.find_clip(animation);
    const RigClip* clip = anim >= 0 ? &rig.clips[static_cast<std::size_t>(anim)] : nullptr;
    const nlohmann::json tags = read_json(tags_path);
    const nlohmann::json schedule = read_json(schedule_path);

    std::vector<double> level3_peaks;
    double speech_from = 1e300, speech_to = -1e300;
    for (const auto& v : tags.at("vowels")) {
        speech_from = std::min(speech_from, v.at("onset").get<double>());
        speech_to = std::max(speech_to, v.at("offset").get<double>());
        if (v.at("prominence").get<int>() == 3) level3_peaks.push_back(v.at("peak").get<double>());
    }
    f.level3_vowels = static_cast<int>(level3_peaks.size());
    std::vector<Span> arm_spans, head_spans;
    std::vector<int> head_vowels;
    const auto& vowels = tags.at("vowels");
    for (const auto& c : schedule.at("clips")) {
        const std::string set = c.at("set");
        const std::string clip_name = c.at("clip").get<std::string>();
        const Span s{c.at("start_s").get<double>(), c.at("end_s").get<double>(), clip_name.rfind("promanim:", 0) == 0,
                     clip_name};
        if (set == "arms") {
            arm_spans.push_back(s);
            ++f.arm_beats;
        } else if (set == "head") {
            head_spans.push_back(s);
            const int vi = c.at("vowel").get<int>();
            if (vi >= 0 && vi < static_cast<int>(vowels.size()) && vowels[static_cast<std::size_t>(vi)].at("prominence").get<int>() == 3)
                ++f.head_gestures_on_level3;
        } else if (set == "body" || set == "legs") {
            ++f.posture_shifts;
        }
    }
    if (!f.humanoid || speech_to <= speech_from) return f;
    f.speech_s = speech_to - speech_from;
    f.arm_beats_per_min = f.arm_beats * 60.0 / f.speech_s;
    f.posture_shifts_per_min = f.posture_shifts * 60.0 / f.speech_s;

    const double fps = 30.0;
    const int upper[2] = {map.node(Role::UpperArmL), map.node(Role::UpperArmR)};
    const int lower[2] = {map.node(Role::LowerArmL), map.node(Role::LowerArmR)};
    const int head = map.node(Role::Head);
    const int chest = map.node(Role::Chest) >= 0 ? map.node(Role::Chest) : map.node(Role::Spine);
    const Posed bind = pose_at(rig, nullptr, 0.0);
    glm::vec3 bind_dir[2];
    for (int s = 0; s < 2; ++s) bind_dir[s] = bind.position(lower[s]) - bind.position(upper[s]);
    const glm::vec3 down(0.0f, -1.0f, 0.0f);

    // Per frame, the pose from the output's own animation.
    const double duration = clip ? clip->duration_s : 0.0;
    const int frames = static_cast<int>(std::floor(duration * fps + 1e-9)) + 1;
    std::vector<Posed> poses;
    poses.reserve(static_cast<std::size_t>(frames));
    for (int i = 0; i < frames; ++i) poses.push_back(pose_at(rig, clip, i / fps));

    int outside_arm = 0, down_frames = 0, in_arm = 0;
    double down_sum = 0.0, bind_run = 0.0;
    for (int i = 0; i < frames; ++i) {
        const double t = i / fps;
        const Posed& p = poses[static_cast<std::size_t>(i)];
        const bool speech = t >= speech_from && t <= speech_to;
        const bool arm_gesture = inside(arm_spans, t);
        double from_down[2], from_bind[2];
        for (int s = 0; s < 2; ++s) {
            const glm::vec3 d = p.position(lower[s]) - p.position(upper[s]);
            from_down[s] = angle_deg(d, down);
            from_bind[s] = angle_deg(d, bind_dir[s]);
        }
        if (speech) {
            ++f.speech_frames;
            in_arm += arm_gesture;
            if (!arm_gesture) {
                ++outside_arm;
                down_sum += from_down[0] + from_down[1];
                down_frames += from_down[0] <= 20.0 && from_down[1] <= 20.0;
            }
            bind_run = std::min(from_bind[0], from_bind[1]) < 10.0 ? bind_run + 1.0 / fps : 0.0;
            f.longest_bind_hold_s = std::max(f.longest_bind_hold_s, bind_run);
        }
        // The torso capsule of this frame; the arms' segments must stay outside it.
        // The torso and pelvis capsules of this frame (the generators' own check, on the output's pose).
        motion::Pose posed(rig);
        for (std::size_t n = 0; n < rig.nodes.size(); ++n) {
            const int parent = rig.nodes[n].parent;
            const glm::quat parent_world = parent >= 0 ? p.rotation(parent) : glm::quat(1, 0, 0, 0);
            posed.set_local(static_cast<int>(n), glm::normalize(glm::inverse(parent_world) * p.rotation(static_cast<int>(n))));
        }
        const motion::Torso torso = motion::torso_of(posed, map);
        if (!motion::arm_clear_of_torso(posed, map, 'L', torso) || !motion::arm_clear_of_torso(posed, map, 'R', torso))
            ++f.torso_penetration_frames;
    }
    f.arm_down_share = outside_arm ? static_cast<double>(down_frames) / outside_arm : 1.0;
    f.mean_arm_from_down_deg = outside_arm ? down_sum / (2.0 * outside_arm) : 0.0;
    f.arm_gesture_share = f.speech_frames ? static_cast<double>(in_arm) / f.speech_frames : 0.0;

    // Head gestures from the head's own motion: its rotation relative to the chest (which removes the
    // breathing and sway under it), from where it was when the gesture began; the apex is the frame of
    // the largest turn within the gesture.
    if (head >= 0 && chest >= 0)
        for (const Span& s : head_spans) {
            const int first = std::max(0, static_cast<int>(std::ceil(s.start * fps - 1e-9)));
            const int last = std::min(frames - 1, static_cast<int>(std::floor(s.end * fps + 1e-9)));
            if (last <= first) continue;
            auto relative = [&](int i) {
                const Posed& p = poses[static_cast<std::size_t>(i)];
                return glm::inverse(p.rotation(chest)) * p.rotation(head);
            };
            const glm::quat from = relative(first);
            std::vector<double> turn;
            for (int i = first; i <= last; ++i) turn.push_back(rotation_deg(glm::inverse(from) * relative(i)));
            double best = -1.0;
            int apex = first;
            for (int i = first; i <= last; ++i)
                if (turn[static_cast<std::size_t>(i - first)] > best) best = turn[static_cast<std::size_t>(i - first)], apex = i;
            double next_swing = 0.0;
            for (std::size_t k = 1; k + 1 < turn.size(); ++k)
                if (turn[k] >= turn[k - 1] && turn[k] >= turn[k + 1] && std::abs(static_cast<double>(first + static_cast<int>(k) - apex)) > 0.2 * fps)
                    next_swing = std::max(next_swing, turn[k]);
            ++f.head_apexes;
            f.max_head_apex_deg = std::max(f.max_head_apex_deg, best);
            double nearest = 1e300, nearest_peak = 0.0;
            for (double peak : level3_peaks)
                if (std::abs(apex / fps - peak) < nearest) nearest = std::abs(apex / fps - peak), nearest_peak = peak;
            const bool on_peak = best >= 5.0 && nearest <= 0.060;
            f.apexes.push_back({s.clip, s.start, s.end, apex / fps, best, next_swing, nearest_peak, on_peak});
            f.head_apexes_on_peak += on_peak;
            f.library_head_apexes += s.library;
            f.library_head_apexes_on_peak += s.library && on_peak;
        }
    return f;
}

std::string format_figures(const std::string& rig_name, const MotionFigures& f) {
    std::ostringstream o;
    o.setf(std::ios::fixed);
    o.precision(2);
    o << rig_name << (f.humanoid ? "" : " (not a humanoid)") << "\n"
      << "  speech " << f.speech_s << " s, " << f.speech_frames << " frames\n"
      << "  upper arms within 20 deg of down outside arm gestures: " << 100.0 * f.arm_down_share << " % (mean "
      << f.mean_arm_from_down_deg << " deg from down)\n"
      << "  arm gestures cover " << 100.0 * f.arm_gesture_share << " % of speech frames\n"
      << "  longest run of an upper arm within 10 deg of its bind direction: " << f.longest_bind_hold_s << " s\n"
      << "  head gestures on " << f.head_gestures_on_level3 << " of " << f.level3_vowels << " level-3 vowels ("
      << (f.level3_vowels ? 100.0 * f.head_gestures_on_level3 / f.level3_vowels : 0.0) << " %)\n"
      << "  head apexes (from the motion) within 60 ms of a level-3 peak with >= 5 deg: " << f.head_apexes_on_peak
      << " of " << f.head_apexes << " (" << (f.head_apexes ? 100.0 * f.head_apexes_on_peak / f.head_apexes : 0.0)
      << " %), largest " << f.max_head_apex_deg << " deg; of the library's: " << f.library_head_apexes_on_peak
      << " of " << f.library_head_apexes << "\n"
      << "  arm beats " << f.arm_beats << " (" << f.arm_beats_per_min << " /min), posture shifts " << f.posture_shifts
      << " (" << f.posture_shifts_per_min << " /min)\n"
      << "  frames with an arm inside the torso capsule: " << f.torso_penetration_frames << "\n";
    return o.str();
}

std::string format_head_apexes(const MotionFigures& f) {
    std::ostringstream o;
    o.setf(std::ios::fixed);
    o.precision(3);
    for (const HeadApex& a : f.apexes)
        o << "  head " << a.clip << " " << a.start_s << "-" << a.end_s << " s: apex " << a.apex_s << " s, "
          << std::setprecision(1) << a.apex_deg << " deg (next swing " << a.next_swing_deg << ")"
          << std::setprecision(3) << ", nearest level-3 peak "
          << a.nearest_peak_s << " s" << (a.on_peak ? "" : "  (miss)") << "\n";
    return o.str();
}

}  // namespace promanim::test
