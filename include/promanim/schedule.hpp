// Scheduler stage (paper sections 4-5): what happens when, in seconds, before anything is baked.
// A Schedule is the editable intermediate: `--schedule-out` writes it as JSON, `promanim bake
// --schedule` bakes an edited one.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "promanim/analysis.hpp"
#include "promanim/profile.hpp"

#include <glm/gtc/quaternion.hpp>

namespace promanim {

// One spontaneous blink (section 5.2): lids close over close_s, then reopen over open_s.
struct BlinkEvent {
    double start_s = 0.0;
    double close_s = 0.15;
    double open_s = 0.35;
};

// One clip of a character set (section 4), retimed so its stroke lands on a vowel peak.
// Clip time tau = (t - start_s) * speed; the stroke is at clip time stroke_clip_s, i.e. at
// start_s + stroke_clip_s / speed = stroke_s.
struct ClipEvent {
    CharacterSet set = CharacterSet::head;
    std::string clip;           // the rig's clip name
    double start_s = 0.0;
    double stroke_s = 0.0;
    double end_s = 0.0;
    double speed = 1.0;         // > 1 plays faster (shorter)
    double weight = 1.0;        // amplitude: 1 = as authored, scaled by activation when enabled
    double blend_in_s = 0.2;
    double blend_out_s = 0.2;
    int vowel = -1;             // the vowel it is allocated to
};

// Eyebrow raise (section 5.1) or, with pitch-driven brows, a frown on falling pitch.
struct BrowEvent {
    double start_s = 0.0;
    double peak_s = 0.0;     // fully raised
    double release_s = 0.0;  // starts coming down
    double end_s = 0.0;
    double amount = 1.0;  // 0..1 of the controller's range
    bool frown = false;
};

// Mouth shape overlaid on the jaw at a vowel (section 5.4) or a consonant (acoustic lip sync): eases
// in from start_s to peak_s, holds to release_s (no hold when release_s <= peak_s), eases out to end_s.
struct MouthEvent {
    double start_s = 0.0;
    double peak_s = 0.0;
    double end_s = 0.0;
    std::string shape = "U";  // "U" (the paper's schwa/U default), a vowel viseme (aa, E, I, O, U) or a
                              // consonant viseme (PP lips shut, FF, SS, nn)
    double weight = 1.0;
    double release_s = 0.0;
};

// What the lip sync gives the schedule: the jaw and the consonant shapes, which agree (the jaw is
// closed wherever a PP closure is).
struct LipSync {
    Contour jaw_open;
    std::vector<MouthEvent> consonants;  // sorted by start (the phone sources add U and O lip rounding)
    std::vector<MouthEvent> vowel_visemes;  // phone sources: each vowel's viseme by its identity (aa E I O U),
                                            // which replaces the formant-chosen shape of the vowel it covers
};

// Gaze (section 5.3): from start_s the eyes move over shift_s to look yaw/pitch degrees away from
// straight ahead (positive yaw = the character's left, positive pitch = up) and hold until the next shift.
struct GazeShift {
    double start_s = 0.0;
    double shift_s = 0.08;
    double yaw_deg = 0.0;
    double pitch_deg = 0.0;
    int point = -1;            // -1 = the root gaze point, -2 = an aversion, else index of gaze.points
    double head_follow = 0.0;  // share of the eye rotation the head joins in with
};

// One breath of the base layer: the lungs fill from start_s to peak_s and empty to end_s. At pauses of
// the speech the inhale ends as speech resumes and the exhale runs through the phrase.
struct BreathEvent {
    double start_s = 0.0;
    double peak_s = 0.0;
    double end_s = 0.0;
};

struct Schedule {
    double duration_s = 0.0;
    Contour jaw_open;                // controller value 0..1 over time (section 5.4)
    std::vector<BlinkEvent> blinks;  // sorted by start, non-overlapping
    std::vector<ClipEvent> clips;    // sorted by start; no overlap within a set
    std::vector<BrowEvent> brows;
    std::vector<MouthEvent> mouth;
    std::vector<GazeShift> gaze;     // sorted by start
    std::vector<BreathEvent> breaths;  // sorted, non-overlapping; empty = the base layer's steady rhythm
};

// Section 5.4: jaw openness from the RMS envelope, gated against the file's own level, smoothed
// with a zero-phase Gaussian (the paper's curve filter), fully closed in silence; with the acoustic
// source also vowel height from F1 and the lips shut on closures (docs/scheduler.md "Lip sync").
LipSync schedule_lipsync(const SpeechAnalysis& analysis, const LipSyncParams& params);
// Whether schedule_lipsync reads the vowels' onset_f2_hz (the formant-transition place cue): what the
// commands set FormantParams::onset_f2 from when they schedule a lip sync.
bool needs_onset_f2(const LipSyncParams& params);
// The phonetic and transcript sources' lip sync, from analysis.phones (src/schedule/lipsync_phones.cpp).
LipSync schedule_lipsync_phones(const SpeechAnalysis& analysis, const LipSyncParams& params);
// One Rhubarb Lip Sync mouth cue: shape A-H or X (src/schedule/rhubarb.cpp lists them) over [start, end).
struct MouthCue {
    double start_s = 0.0;
    double end_s = 0.0;
    char value = 'X';
};
// The lip sync as Rhubarb's cues (contiguous, covering the audio) and in Rhubarb's JSON and TSV formats
// (docs/analysis.md "Rhubarb export").
std::vector<MouthCue> rhubarb_cues(const SpeechAnalysis& analysis, const LipSync& lips);
std::string rhubarb_json(const std::vector<MouthCue>& cues, double duration_s, const std::string& sound_file);
std::string rhubarb_tsv(const std::vector<MouthCue>& cues, double duration_s);

// schedule_lipsync's jaw alone.
Contour schedule_jaw(const SpeechAnalysis& analysis, const LipSyncParams& params);

// Breathing (beyond the paper): inhales at the speech's pauses (gaps between tone units of at least
// base.breath_pause_s, at most one per half breath period), resting breaths at base.breaths_per_min in
// long silences. Empty when the base, its breathing or base.breath_at_pauses is off (the base layer
// then breathes at its steady sine).
std::vector<BreathEvent> schedule_breaths(const SpeechAnalysis& analysis, const BaseParams& params);

// Section 5.2: spontaneous blinks over [0, duration_s) with the chosen inter-blink interval model.
std::vector<BlinkEvent> schedule_blinks(double duration_s, const BlinkParams& params, std::uint64_t seed);

// Section 4: clips of every character set on the vowels that call for them.
std::vector<ClipEvent> schedule_gestures(const SpeechAnalysis& analysis, const Rig& rig, const GestureParams& params,
                                         std::uint64_t seed);

// Section 5.1, 5.3, 5.4.
std::vector<BrowEvent> schedule_brows(const SpeechAnalysis& analysis, const BrowParams& params);
std::vector<MouthEvent> schedule_mouth(const SpeechAnalysis& analysis, const MouthParams& params, bool have_visemes);
std::vector<GazeShift> schedule_gaze(const SpeechAnalysis& analysis, const Rig& rig, const GazeParams& params,
                                     std::uint64_t seed);

// The rotation, in the character's frame, that turns a look straight ahead (`forward`, Y up) by yaw
// degrees to the character's left and pitch degrees up.
glm::quat gaze_rotation(double yaw_deg, double pitch_deg, glm::vec3 forward);

// The viseme (aa, E, I, O, U) a vowel's formants call for, or "" when they are unknown.
std::string vowel_viseme(const Vowel& vowel);

// What the scheduler reads of the profile: each behaviour's parameters and which face roles the profile
// drives (a behaviour nothing would show is not scheduled). scheduler_params() is the one place it is
// taken from a Profile.
struct SchedulerParams {
    LipSyncParams lipsync;
    BlinkParams blinks;
    GestureParams gestures;
    BrowParams brows;
    MouthParams mouth;
    GazeParams gaze;
    BaseParams base;   // its breathing keys
    struct Shows {
        bool jaw = false, blinks = false, brow_raise = false, brow_frown = false, mouth_shape = false;
        bool vowel_visemes = false;  // all five of viseme_aa, E, I, O, U
        bool viseme_PP = false, viseme_FF = false, viseme_SS = false, viseme_nn = false;
        bool viseme_U = false, viseme_O = false;  // rounding events of the phone sources
        bool look_morphs = false;    // any of look_up, look_down, look_left, look_right
    } shows;
};
SchedulerParams scheduler_params(const Profile& profile);

// Every behaviour the profile enables and the rig can show. `seed` is the run's seed.
Schedule schedule_behaviour(const SpeechAnalysis& analysis, const Rig& rig, const SchedulerParams& params,
                            std::uint64_t seed);

// Invariant check (ozz's Validate()): returns one line per violation, empty when the schedule is sound.
std::vector<std::string> validate(const Schedule& schedule);

// Versioned JSON form (docs/schedule.md). read_schedule throws Error(Profile) naming the file and the
// JSON path of a problem.
std::string schedule_to_json(const Schedule& schedule);
Schedule schedule_from_json(const std::string& text, const std::string& source_name);

}  // namespace promanim
