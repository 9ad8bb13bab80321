// Measures a baked animation the way the "done when" states it: from world joint positions of
// the output (read back with the project's own rig reader and posed by forward kinematics per frame),
// against the vowel tags and the schedule of the same run. Used by the [rigmap] motion test and by
// scripts/motion_figures.sh (through the promanim-motion-figures tool).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace promanim::test {

// One head gesture as measured from the head's motion (the figures' apex criterion, per gesture).
struct HeadApex {
    std::string clip;
    double start_s = 0.0, end_s = 0.0;
    double apex_s = 0.0;           // the frame of the largest turn from where the head was at the start
    double apex_deg = 0.0;
    double next_swing_deg = 0.0;   // the largest other swing: a local maximum more than 0.2 s from the apex
    double nearest_peak_s = 0.0;   // the level-3 vowel peak nearest the apex
    bool on_peak = false;          // within 60 ms of it, with >= 5 deg
};

struct MotionFigures {
    bool humanoid = false;
    double speech_s = 0.0;                // first vowel onset to last vowel offset
    int speech_frames = 0;
    double arm_down_share = 0.0;          // frames outside arm gestures with both upper arms within 20 deg of down
    double mean_arm_from_down_deg = 0.0;  // over those frames, both arms
    double arm_gesture_share = 0.0;       // speech frames inside an arm gesture
    double longest_bind_hold_s = 0.0;     // during speech, an upper arm within 10 deg of its bind direction
    int level3_vowels = 0;
    int head_gestures_on_level3 = 0;      // level-3 vowels with a head gesture placed on them
    int head_apexes = 0;                  // head gestures measured (from the head's motion)
    int head_apexes_on_peak = 0;          // apex within 60 ms of a level-3 peak with >= 5 deg of rotation
    int library_head_apexes = 0;          // the same for the built-in library's head gestures only
    int library_head_apexes_on_peak = 0;
    double max_head_apex_deg = 0.0;
    std::vector<HeadApex> apexes;         // every head gesture measured, in schedule order
    int arm_beats = 0;
    int posture_shifts = 0;               // body and legs
    double arm_beats_per_min = 0.0;
    double posture_shifts_per_min = 0.0;
    int torso_penetration_frames = 0;     // a forearm or upper arm inside the torso capsule
};

// `output` the animated glTF (animation "promanim"), `tags` the --tags-out JSON, `schedule` the
// --schedule-out JSON.
MotionFigures measure_motion(const std::filesystem::path& output, const std::filesystem::path& tags,
                             const std::filesystem::path& schedule, const std::string& animation = "promanim");

std::string format_figures(const std::string& rig_name, const MotionFigures& f);
// One line per head gesture: clip, span, apex, degrees, nearest level-3 peak (for finding misses).
std::string format_head_apexes(const MotionFigures& f);

}  // namespace promanim::test
