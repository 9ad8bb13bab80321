// Section 4: each character set (head, body, arms, legs) is scheduled on its own, clips landing their
// stroke (apex) on a vowel peak, never overlapping within a set.
//   head (4.1): vowels at or above min_level (3); within a locution group the previous clip tends to
//               repeat (Kendon, section 2.2: the same head movement recurs within a kinesic unit).
//   body (4.2), legs (4.4): the frequency slider over all vowels, allocated systematically so the
//               count is frequency x vowels even when a placement has to wait for a free slot.
//   arms (4.3): beats and non-gestures on prominent vowels, alternating sides, never overlapping a
//               head clip the profile excludes them with.
// Beyond the paper: a vowel's activation scales amplitude and frequency (its planned emotion model).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <set>

#include "common/random.hpp"
#include "motion/clip_swings.hpp"
#include "promanim/schedule.hpp"

namespace promanim {

namespace {

constexpr double kNever = -std::numeric_limits<double>::infinity();

enum class Side { Left, Right, Both };

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

Side side_of_name(const std::string& name) {
    const std::string n = lower(name);
    const bool left = n.find("left") != std::string::npos || n.ends_with("_l") || n.ends_with(".l");
    const bool right = n.find("right") != std::string::npos || n.ends_with("_r") || n.ends_with(".r");
    if (left && !right) return Side::Left;
    if (right && !left) return Side::Right;
    return Side::Both;
}

// A clip's side: from its name, else from the side of the nodes it moves most.
Side side_of_clip(const RigClip& clip, const Rig& rig) {
    if (const Side s = side_of_name(clip.name); s != Side::Both) return s;
    int left = 0, right = 0;
    for (const ClipChannel& ch : clip.channels) {
        const Side s = side_of_name(rig.nodes[static_cast<std::size_t>(ch.node)].name);
        left += s == Side::Left;
        right += s == Side::Right;
    }
    return left > 2 * right ? Side::Left : right > 2 * left ? Side::Right : Side::Both;
}

// The stroke: the profile's value, else the clip's extras.stroke_s, else its apex: the time at which
// the joints at the ends of the set's chains (the head, the hands) are, summed, turned furthest from
// the rest pose relative to the chain's root (where a nod is lowest, a wave highest;
// motion::clip_turn_curve). The apex rather than the moment of fastest motion, so what lands on the
// vowel peak is the extreme of the movement, and what the measurement of the output finds.
double stroke_of(const RigClip& clip, const ClipSetParams& set, const Rig& rig) {
    for (const auto& [name, t] : set.strokes)
        if (name == clip.name) return std::min(t, clip.duration_s);
    if (clip.stroke_s) return std::clamp(*clip.stroke_s, 0.0, clip.duration_s);
    // Only the joints the set may move count (a head clip's apex is the head's, not the arms').
    std::set<int> mask;
    for (const std::string& n : set.nodes)
        if (const int i = rig.find_node(n); i >= 0) mask.insert(i);
    return motion::apex_time(motion::clip_turn_curve(clip, rig, mask), clip.duration_s);
}

struct Placer {
    const SpeechAnalysis& analysis;
    const Rig& rig;
    const GestureParams& params;

    double amplitude_factor(const Vowel& v) const {
        if (!params.emotion) return 1.0;
        const double a = std::clamp((v.activation + 1.0) / 2.0, 0.0, 1.0);
        return params.emotion_amplitude_min + (params.emotion_amplitude_max - params.emotion_amplitude_min) * a;
    }
    double frequency_factor(const Vowel& v) const {
        if (!params.emotion) return 1.0;
        const double a = std::clamp((v.activation + 1.0) / 2.0, 0.0, 1.0);
        return params.emotion_frequency_min + (params.emotion_frequency_max - params.emotion_frequency_min) * a;
    }

    // Places `clip` with its stroke on vowel `vi` after `free_from`, speeding it up if needed;
    // returns false when it cannot fit.
    bool place(CharacterSet set_name, const ClipSetParams& set, int clip_index, int vi, double free_from,
               ClipEvent& out) const {
        const RigClip& clip = rig.clips[static_cast<std::size_t>(clip_index)];
        const Vowel& v = analysis.vowels[static_cast<std::size_t>(vi)];
        const double stroke = stroke_of(clip, set, rig);
        const double earliest = std::max(0.0, free_from);
        double speed = 1.0;
        // The preparation before the stroke must fit after the previous clip (and after t = 0).
        if (v.peak_s - stroke < earliest) {
            if (v.peak_s <= earliest) return false;
            speed = stroke / (v.peak_s - earliest);
        }
        // The retraction after the stroke must end with the audio.
        const double after = clip.duration_s - stroke;
        if (v.peak_s + after / speed > analysis.duration_s) {
            if (v.peak_s >= analysis.duration_s) return false;
            speed = std::max(speed, after / (analysis.duration_s - v.peak_s));
        }
        if (speed > set.max_speedup) return false;
        out.set = set_name;
        out.clip = clip.name;
        out.speed = speed;
        out.stroke_s = v.peak_s;
        out.start_s = v.peak_s - stroke / speed;
        out.end_s = out.start_s + clip.duration_s / speed;
        out.weight = set.amplitude * amplitude_factor(v);
        // The library's gestures are smaller on weaker vowels (a rig's clips play as authored).
        if (clip.layered)
            out.weight *= std::max(0.0, 1.0 - params.library.prominence_amplitude * (3 - std::clamp(v.prominence, 0, 3)));
        out.blend_in_s = std::min(set.blend_s, stroke / speed);
        out.blend_out_s = std::min(set.blend_s, after / speed);
        out.vowel = vi;
        return true;
    }
};

std::vector<int> usable_clips(const ClipSetParams& set, const Rig& rig) {
    std::vector<int> out;
    for (const std::string& name : set.clips) {
        const int i = rig.find_clip(name);
        if (i >= 0 && !rig.clips[static_cast<std::size_t>(i)].unavailable_reason &&
            rig.clips[static_cast<std::size_t>(i)].duration_s > 0.0)
            out.push_back(i);
    }
    return out;
}

bool excluded(const std::vector<ClipEvent>& head, const GestureParams& p, const ClipEvent& arm) {
    for (const ClipEvent& h : head) {
        if (h.end_s <= arm.start_s || h.start_s >= arm.end_s) continue;
        for (const auto& [head_clip, arm_clip] : p.exclusions)
            if (head_clip == h.clip && arm_clip == arm.clip) return true;
    }
    return false;
}

void schedule_head(const Placer& placer, std::uint64_t seed, std::vector<ClipEvent>& out) {
    const ClipSetParams& set = placer.params.head;
    const std::vector<int> clips = usable_clips(set, placer.rig);
    if (!set.enabled || clips.empty()) return;
    Random rng(seed, std::string("gestures.") + to_string(CharacterSet::head));
    double free_from = kNever;
    int previous_clip = -1, previous_group = -1;
    const auto& vowels = placer.analysis.vowels;
    for (std::size_t vi = 0; vi < vowels.size(); ++vi) {
        const Vowel& v = vowels[vi];
        if (v.prominence < set.min_level) continue;
        // Every draw is made whether or not it is used, so one choice never shifts the next.
        const double accept = rng.uniform();
        const double repeat = rng.uniform();
        const auto pick = static_cast<std::size_t>(rng.below(clips.size()));
        if (accept >= set.frequency * placer.frequency_factor(v)) continue;
        const bool same_unit = previous_clip >= 0 && v.locution_group == previous_group;
        const int clip = same_unit && repeat < placer.params.head_repeat ? previous_clip : clips[pick];
        ClipEvent e;
        if (!placer.place(CharacterSet::head, set, clip, static_cast<int>(vi), free_from, e)) continue;
        out.push_back(e);
        free_from = e.end_s + set.min_gap_s;
        previous_clip = clip;
        previous_group = v.locution_group;
    }
}

// Body and legs: the paper's frequency slider over all vowels. An accumulator with a random phase
// triggers every 1/frequency vowels; a trigger that cannot be placed stays owed to the next vowel.
void schedule_by_frequency(const Placer& placer, CharacterSet name, std::uint64_t seed, std::vector<ClipEvent>& out) {
    const ClipSetParams& set = placer.params[name];
    const std::vector<int> clips = usable_clips(set, placer.rig);
    if (!set.enabled || clips.empty() || set.frequency <= 0.0) return;
    Random rng(seed, std::string("gestures.") + to_string(name));
    double owed = rng.uniform();
    double free_from = kNever;
    int previous_clip = -1;
    const auto& vowels = placer.analysis.vowels;
    for (std::size_t vi = 0; vi < vowels.size(); ++vi) {
        const Vowel& v = vowels[vi];
        const auto pick = static_cast<std::size_t>(rng.below(clips.size()));
        if (v.prominence < set.min_level) continue;
        owed += set.frequency * placer.frequency_factor(v);
        if (owed < 1.0) continue;
        // Avoid playing the same posture shift twice in a row when there is a choice.
        int clip = clips[pick];
        if (clip == previous_clip && clips.size() > 1) clip = clips[(pick + 1) % clips.size()];
        ClipEvent e;
        if (!placer.place(name, set, clip, static_cast<int>(vi), free_from, e)) continue;
        out.push_back(e);
        owed -= 1.0;
        free_from = e.end_s + set.min_gap_s;
        previous_clip = clip;
    }
}

void schedule_arms(const Placer& placer, const std::vector<ClipEvent>& head, std::uint64_t seed,
                   std::vector<ClipEvent>& out) {
    const ClipSetParams& set = placer.params.arms;
    const std::vector<int> clips = usable_clips(set, placer.rig);
    if (!set.enabled || clips.empty()) return;
    Random rng(seed, std::string("gestures.") + to_string(CharacterSet::arms));
    std::vector<Side> sides;
    for (int c : clips) sides.push_back(side_of_clip(placer.rig.clips[static_cast<std::size_t>(c)], placer.rig));
    double free_from = kNever;
    Side previous = Side::Both;
    const auto& vowels = placer.analysis.vowels;
    for (std::size_t vi = 0; vi < vowels.size(); ++vi) {
        const Vowel& v = vowels[vi];
        if (v.prominence < set.min_level) continue;
        const double accept = rng.uniform();
        const double alternate = rng.uniform();
        const auto pick = static_cast<std::size_t>(rng.below(clips.size()));
        if (accept >= set.frequency * placer.frequency_factor(v)) continue;
        // Beats alternate sides (a speaker's beat hand changes): prefer the other side 80 % of the time.
        std::vector<std::size_t> candidates;
        const Side wanted = previous == Side::Left ? Side::Right : previous == Side::Right ? Side::Left : Side::Both;
        if (wanted != Side::Both && alternate < 0.8)
            for (std::size_t i = 0; i < clips.size(); ++i)
                if (sides[i] == wanted) candidates.push_back(i);
        const std::size_t chosen = candidates.empty() ? pick : candidates[pick % candidates.size()];
        ClipEvent e;
        if (!placer.place(CharacterSet::arms, set, clips[chosen], static_cast<int>(vi), free_from, e)) continue;
        if (excluded(head, placer.params, e)) continue;
        out.push_back(e);
        free_from = e.end_s + set.min_gap_s;
        previous = sides[chosen];
    }
}

}  // namespace

std::vector<ClipEvent> schedule_gestures(const SpeechAnalysis& analysis, const Rig& rig, const GestureParams& params,
                                         std::uint64_t seed) {
    const Placer placer{analysis, rig, params};
    std::vector<ClipEvent> head, arms, body, legs;
    schedule_head(placer, seed, head);
    schedule_arms(placer, head, seed, arms);
    schedule_by_frequency(placer, CharacterSet::body, seed, body);
    schedule_by_frequency(placer, CharacterSet::legs, seed, legs);
    std::vector<ClipEvent> all;
    for (auto* list : {&head, &body, &arms, &legs}) all.insert(all.end(), list->begin(), list->end());
    std::stable_sort(all.begin(), all.end(), [](const ClipEvent& a, const ClipEvent& b) { return a.start_s < b.start_s; });
    return all;
}

}  // namespace promanim
