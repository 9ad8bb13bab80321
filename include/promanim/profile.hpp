// The animation profile (paper section 3): which controllers of a rig the system drives, with what
// bounds, and every tunable number of every stage. JSON, strict: unknown keys, wrong types and out of
// range values are errors naming their JSON path. Keys starting with '$' are comments.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "promanim/analysis.hpp"
#include "promanim/audio.hpp"
#include "promanim/character_set.hpp"
#include "promanim/rig.hpp"

namespace promanim {

// A controller and its variable (section 3): the value the scheduler computes, 0..1, is mapped
// linearly onto [min, max] of what it drives: a morph weight, a rotation in degrees about a local
// axis, or a translation along a local axis in rig units.
struct Controller {
    enum class Kind { None, Morph, NodeRotation, NodeTranslation };
    Kind kind = Kind::None;
    std::string target;             // morph target name (every mesh that has it) or node name
    glm::vec3 axis{1.0f, 0.0f, 0.0f};  // node controllers only; normalised when parsed
    double min = 0.0;
    double max = 1.0;
    std::string json_path;          // where it was defined, for messages
};

// A role may be driven by several channels at once (a brow raise = inner + both outer shapes).
using ControllerList = std::vector<Controller>;
inline bool driven(const ControllerList& list) { return !list.empty(); }

struct Controllers {
    ControllerList jaw;            // section 5.4
    ControllerList blink_left;     // section 5.2
    ControllerList blink_right;
    ControllerList brow_raise;     // section 5.1
    ControllerList brow_frown;     // section 5.1 future work: frowns on falling pitch
    ControllerList mouth_shape;    // section 5.4: the schwa/U shape laid over the jaw at each vowel
    ControllerList viseme_aa, viseme_E, viseme_I, viseme_O, viseme_U;  // vowel shapes chosen by formants
    // Consonant shapes of the acoustic lip sync (Oculus viseme names): PP lips pressed shut (stop
    // closures, bilabial murmur), FF lower lip to the teeth (weak frication), SS teeth together, lips
    // apart (sibilants), nn tongue up, lips apart (alveolar murmur).
    ControllerList viseme_PP, viseme_FF, viseme_SS, viseme_nn;
    ControllerList look_up, look_down, look_left, look_right;            // gaze by morphs when no eye joints
};

// The list of controllers.<key> ("jaw", "viseme_aa", "look_left"...), or nullptr for an unknown key.
const ControllerList* controller_list(const Controllers& controllers, const std::string& key);

// Where a character set's clips come from: the built-in gesture library (src/motion/), the rig's own
// clips, or both. Auto = the library only when the set lists no clip of the rig.
enum class LibraryUse { Auto, Mix, Only, Off };
const char* to_string(LibraryUse use);

// One character set of the gesture space (section 4): its clips, its mask and how often it moves.
struct ClipSetParams {
    bool enabled = true;
    LibraryUse library = LibraryUse::Auto;
    std::vector<std::string> clips;   // the rig's clips this set may play (the profile's subset, 4.3)
    std::vector<std::string> nodes;   // mask: nodes the set may move; empty = every node its clips key
    int min_level = 0;                // vowels of lower prominence never get a clip; [0, 3]
    double frequency = 1.0;           // share of eligible vowels that get a clip (the paper's slider); [0, 1]
    double min_gap_s = 0.2;           // rest between two clips of the set; [0, 10] s
    double blend_s = 0.2;             // cross-fade in and out; [0, 5] s
    double amplitude = 1.0;           // 1 = as authored; [0, 2]
    double max_speedup = 1.5;         // a clip may play this much faster to fit before the next; [1, 4]
    std::vector<std::pair<std::string, double>> strokes;  // clip -> stroke time in s (else extras.stroke_s,
                                                          // else the clip's apex, docs/scheduler.md)
    double other_swings = 1.0;        // a rig clip's other swings are scaled to turn at most this share of its
                                      // stroke (1 = as authored; the head's default 0.6); [0, 1]
};

inline ClipSetParams clip_set(int min_level, double frequency, double min_gap_s, double blend_s) {
    ClipSetParams p;
    p.min_level = min_level;
    p.frequency = frequency;
    p.min_gap_s = min_gap_s;
    p.blend_s = blend_s;
    return p;
}

// The head's defaults: level 3 only, every such vowel, and the stroke as the accent of a rig's clip
// that nods or shakes several times: no other swing above 0.6 of it (docs/scheduler.md).
inline ClipSetParams head_set() {
    ClipSetParams p = clip_set(3, 1.0, 0.3, 0.25);
    p.other_swings = 0.6;
    return p;
}

// When the rig has no head clips (section 4.1 needs some), procedural nods, tilts and turns of one joint
// stand in, built as clips so they are scheduled like the rig's own.
struct ProceduralHeadParams {
    std::string node;            // the joint to move; "" = off
    double nod_deg = 7.0;        // [0, 45] deg, down then back
    double tilt_deg = 5.0;       // [0, 45] deg, to either side
    double turn_deg = 8.0;       // [0, 60] deg, to either side
    double duration_s = 0.9;     // [0.2, 3] s, stroke at 40 %
};

// The built-in gesture library (src/motion/gesture_library.cpp): clips generated in the character's own
// frame from the role map and the rest pose, layered on the base pose. Degrees are world-space turns.
struct LibraryParams {
    double head_nod_deg = 8.0;        // nod: down by this much at the stroke and back; [0, 30] deg
    double head_tilt_deg = 7.0;       // tilt to either side; [0, 30] deg
    double head_turn_deg = 8.0;       // turn to either side; [0, 45] deg
    double head_shake_deg = 7.0;      // first swing of a shake (the next ones decay); [0, 30] deg
    double head_duration_s = 0.8;     // one head movement, stroke at 40 %; [0.3, 3] s
    double beat_lift_deg = 30.0;      // preparation: elbow flex that raises the hand into gesture space; [0, 90] deg
    double beat_raise_deg = 10.0;     // preparation: upper arm forward; [0, 60] deg
    double beat_deg = 12.0;           // stroke: the forearm's downward beat; [0, 45] deg
    double beat_duration_s = 0.75;    // preparation + stroke + hold + retraction; [0.3, 3] s
    double posture_lean_deg = 3.0;    // body posture shift: spine and chest lean; [0, 20] deg
    double posture_twist_deg = 3.0;   // body posture shift: twist about the vertical; [0, 30] deg
    double posture_duration_s = 3.5;  // one posture shift, in and out; [1, 20] s
    double weight_knee_deg = 8.0;     // weight shift: the free leg's knee bends this much; [0, 30] deg
    double weight_duration_s = 4.0;   // one weight shift; [1, 20] s
    double prominence_amplitude = 0.3;  // a level-2 vowel's gesture is this much smaller than a level-3 one; [0, 1]
};

struct GestureParams {
    // Head on level-3 vowels (the paper's default); body and legs by the frequency slider over all
    // vowels with long blends; arms on level 2 and 3.
    ClipSetParams head = head_set();
    ClipSetParams body = clip_set(0, 0.05, 2.0, 0.6);
    ClipSetParams arms = clip_set(2, 0.6, 0.4, 0.25);
    ClipSetParams legs = clip_set(0, 0.03, 3.0, 0.6);
    ProceduralHeadParams procedural_head;
    LibraryParams library;
    double head_repeat = 0.6;         // chance the previous head clip repeats within a locution group (Kendon); [0, 1]
    std::vector<std::pair<std::string, std::string>> exclusions;  // (head clip, arm clip) never overlap
    bool emotion = true;              // activation scales amplitude and frequency (beyond the paper)
    double emotion_amplitude_min = 0.8, emotion_amplitude_max = 1.2;  // at activation -1 / +1; [0, 2]
    double emotion_frequency_min = 0.6, emotion_frequency_max = 1.0;  // [0, 1]

    ClipSetParams& operator[](CharacterSet set) { return this->*info(set).params; }
    const ClipSetParams& operator[](CharacterSet set) const { return this->*info(set).params; }
};

// The base layer under every gesture of a humanoid (src/motion/base_layer.cpp): a relaxed standing
// pose computed from the role map and the rest pose (whatever the bind pose), breathing and a slow sway.
struct BaseParams {
    bool enabled = true;              // humanoids only: a rig without mapped arms and head keeps its rest pose
    std::string idle_clip;            // a rig clip looped as the base instead of the computed pose; "" = computed
    double arm_out_deg = 9.0;         // upper arm from straight down, out to the side; [0, 45] deg
    double arm_forward_deg = 4.0;     // upper arm from straight down, forward; [-20, 30] deg
    double elbow_bend_deg = 14.0;     // [0, 60] deg
    double wrist_bend_deg = 6.0;      // [0, 40] deg
    double finger_curl_deg = 10.0;    // per finger joint below the hand (thumbs half); [0, 40] deg
    double breaths_per_min = 12.0;    // [0, 40] /min; 0 = no breathing
    double breath_chest_deg = 1.2;    // chest and spine pitch at full inhale; [0, 10] deg
    double breath_shoulder_deg = 1.5; // shoulders rise at full inhale; [0, 10] deg
    // Speakers inhale in the pauses of their speech and exhale through the phrase (docs/scheduler.md):
    bool breath_at_pauses = true;     // inhale at the pauses of the speech; false = a steady rhythm
    double breath_pause_s = 0.3;      // a pause between tone units at least this long takes an inhale; [0.1, 5] s
    double breath_inhale_s = 0.6;     // an inhale at a pause lasts at most this, ending as speech resumes; [0.2, 3] s
    double sway_period_s = 11.0;      // slow sway and weight shift of the upper body; [2, 60] s
    double sway_deg = 1.0;            // [0, 10] deg
};

struct BrowParams {
    bool enabled = true;
    int min_level = 2;                // section 5.1: level 2 and 3 vowels raise the brows; [0, 3]
    double amount = 1.0;              // of the controller's range, the same every time by default; [0, 1]
    bool pitch_driven = false;        // amount from the vowel's F0 excursion instead (future work)
    bool frowns = false;              // falling pitch frowns instead of raising (future work)
    double frown_slope_st_per_s = -15.0;  // F0 slope at or below which a vowel frowns; [-200, 0] st/s
    double rise_s = 0.12, hold_s = 0.15, fall_s = 0.35;  // [0.01, 2] s each
    // People raise their brows occasionally, not on every accent (issue 12: 55 raises in 59 s before):
    double max_per_minute = 12.0;     // raises per minute of speech, and in any 60 s; 0 = no cap; [0, 120]
    double refractory_s = 2.0;        // least time from one raise's peak to the next; [0, 30] s
    bool phrase_starts = true;        // a tone unit's first candidate ranks one level higher
};

struct MouthParams {
    bool enabled = true;
    double amount = 0.5;              // shape weight at a level-3 vowel; [0, 1]
    bool scale_by_prominence = true;  // level 0 gets a third of it, level 3 all of it
    bool visemes = true;              // pick aa/E/I/O/U from the formants when the rig has them
    double anticipation_ms = 100.0;   // a vowel's shape starts forming this long before its onset (across the
                                      // consonants before it), never before the previous vowel's peak; [0, 400] ms
};

struct GazePoint {
    std::string node;                 // a node of the rig's scene, or empty for a position
    glm::vec3 position{0.0f};         // rig units, scene space
};

struct GazeParams {
    bool enabled = true;
    double root_amount = 0.5;         // share of time on the root point (Fukayama's 50 % gaze amount); [0, 1]
    std::vector<GazePoint> points;    // focus objects; none = small aversions around the root point
    std::vector<std::string> eyes;    // eye joints driven by look-at; empty = look_* morph controllers
    glm::vec3 forward{0.0f, 0.0f, 1.0f};  // the character's facing in scene space (glTF +Z; VRM 0.x -Z)
    std::string head_node;            // joins in for large shifts; empty = no head follow
    double min_hold_s = 0.8, max_hold_s = 3.0;  // hold on a point; [0.1, 30] s
    double shift_s = 0.07;            // saccade duration; [0.01, 0.5] s
    double max_yaw_deg = 30.0, max_pitch_deg = 20.0;  // eye rotation limits; [0, 60] deg
    double aversion_yaw_deg = 12.0, aversion_pitch_deg = 8.0;  // spread of gaze aversions; [0, 60] deg
    double head_follow = 0.3;         // share of a large shift the head takes; [0, 1]
    double head_follow_above_deg = 10.0;  // shifts larger than this move the head; [0, 90] deg
    double snap_to_vowel_s = 0.3;     // shifts move to a vowel onset this close (relative to vowels); [0, 2] s
};

struct AnimationParams {
    std::string name = "promanim";      // name of the added glTF animation
    double fps = 30.0;                  // bake rate; [1, 240] frames/s
    std::uint64_t seed = 1;             // --seed replaces it; [0, 2^53]
    bool first = true;                  // the added animation is animation 0 ("first"), else after the rig's clips
    bool keep_rig_animations = true;    // keep the rig's own clips in the output
};

// Phonetic and Transcript time the mouth from phones (src/phones/, pocketsphinx; docs/scheduler.md
// "Lip-sync sources"); the command line's --lipsync and --transcript override the profile's choice.
enum class LipSyncSource { Acoustic, Amplitude, Phonetic, Transcript };
const char* to_string(LipSyncSource source);

struct LipSyncParams {
    bool enabled = true;
    double smoothing_ms = 25.0;   // Gaussian sigma of the zero-phase smoother (the paper's curve filter); [0, 500] ms
    double acoustic_smoothing_ms = 5.0;  // the same for the acoustic source, whose jaw speed limit already
                                          // bounds jitter; [0, 500] ms
    double gate_db = -30.0;       // level, relative to the file's loud speech, below which the jaw is closed; [-90, 0] dB
    double silence_floor_db = -80.0;  // absolute level (dBFS) below which the jaw is closed whatever the file's level; [-120, -20] dB
    double range_db = 30.0;       // level span above the gate that maps onto 0..1 openness; [1, 90] dB
    double min_open = 0.03;       // openness that counts as closed after mapping (deadband); [0, 0.5]
    // Consonants and vowel height from the signal alone (docs/scheduler.md "Lip sync"); "amplitude" is
    // the paper's jaw from the RMS envelope only.
    LipSyncSource source = LipSyncSource::Acoustic;
    double vowel_reach_ms = 300.0;    // sound farther than this from every detected vowel keeps the mouth shut
                                      // (noise, breath, hum); [50, 2000] ms
    double local_ms = 150.0;          // half-width of the window whose loudest frame is "the nearby vowel"; [30, 500] ms
    double stop_gap_db = 22.0;        // broadband level this far below the nearby vowel: a stop closure (lips shut); [5, 60] dB
    double consonant_db = 10.0;       // first-formant band this far below the nearby vowel's: a consonant; [3, 40] dB
    double murmur_db = 8.0;           // low-over-mid balance this far above the nearby vowel's: a nasal murmur or voice bar; [0, 40] dB
    double labial_upper_db = -12.0;   // a murmur whose 2-3 kHz band is at most this over the first-formant band
                                      // is bilabial (/m/, /b/: lips shut), else alveolar (/n/); [-40, 20] dB
    double labial_f2_rise_hz = 25.0;  // a murmur read as alveolar is bilabial after all when the next vowel's F2 rises at
                                      // least this from its onset to its middle (out of the low labial locus); [0, 2000] Hz, 0 = off
    double fricative_db = 0.0;        // high band over the first-formant band at or above this: frication; [-30, 40] dB
    double lingual_burst_db = -5.0;   // a closure released into a burst whose high band is at least this over its energy
                                      // below 1.3 kHz (low and first-formant bands) is /t d k g/: no lip closure; [-40, 40] dB
    double inside_burst_db = 4.0;     // the same for a burst still inside the closure run (its last RMS window, where the
                                      // sound has come back but stays under the gate); [-40, 40] dB
    double sibilant_db = 12.0;        // frication at least this far over it is a sibilant (SS), weaker is FF; [-30, 60] dB
    double consonant_open = 0.25;     // openness of the jaw on frication and alveolar murmur (teeth apart); [0.15, 1]
    double min_closure_ms = 40.0;     // a closure is held at least this long, ending at its release; [10, 300] ms
    double close_ms = 30.0;           // the lips start closing this long before a closure (anticipation); [0, 200] ms
    double release_ms = 15.0;         // and are open again this long after its release; [0, 200] ms
    double close_vowel_f1_hz = 300.0; // F1 of a close vowel (/i/, /u/), opened close_vowel_open; [150, 600] Hz
    double open_vowel_f1_hz = 800.0;  // F1 of an open vowel (/a/), opened fully; [close_vowel_f1_hz + 100, 1200] Hz
    double close_vowel_open = 0.3;    // jaw openness of a close vowel relative to an open one; [0.1, 1]
    double vowel_range_quantile = 0.1;  // the speaker's own close and open vowels: the F1 of the vowels at this rank
                                      // quantile from the bottom and from the top replace the two anchors; [0, 0.45], 0 = off
    double vowel_range_prior = 8.0;   // the fixed anchors weigh as this many vowels against the file's (a file of a
                                      // few vowels keeps about the fixed anchors); [0, 1000] vowels
    double noise_percentile = 0.02;   // each band's steady noise floor is its level at this quantile of the
                                      // file's frames, subtracted (in power) before consonants are read; [0, 0.5], 0 = off
    double noise_gate_db = 3.0;       // the jaw stays shut below the level noise floor (same quantile) plus this; [0, 40] dB
    double vowel_core_db = 9.0;       // a frame inside a detected vowel within this of the nearby vowel's level is
                                      // vowel, never a consonant or a burst (/i/'s weak F1 band); [0, 40] dB, 0 = off
    double min_shape_ms = 60.0;       // consonant shapes (FF, SS, nn) are held at least this long; [0, 300] ms
    double max_jaw_speed = 40.0;      // openness per second the jaw can change by: larger jumps pass through
                                      // in-between heights; [2, 1000] /s
    double lip_consonant_open = 0.1;  // phone sources: jaw openness on /f v/ (lip to teeth) and /w/ (rounded); [0, 0.5]
    double phone_smoothing_ms = 8.0;  // phone sources: Gaussian sigma over the phone targets (articulator inertia only:
                                      // the targets have no measurement jitter to smooth); [0, 500] ms
    double diphthong_glide = 0.0;  // phone sources: share of the way from a diphthong's first jaw height to its
                                   // second element's that the jaw moves (offglides undershoot); [0, 1]
    double heard_in_silence = 1.0;  // transcript source: on aligned silence, the jaw is at least this share of
                                    // the acoustic source's (speech aligned as silence); [0, 1], 0 = off
    double closure_snap_ms = 30.0;  // transcript source: an acoustic lip closure within this of an aligned /p b m/
                                   // shuts the lips over its span too; [0, 200] ms, 0 = off (30 raises closure)
    double recognised_vowel_weight = 0.75; // phonetic source: share of the recognised vowel's height in the jaw over
                                           // the acoustic one, on frames both hold open; [0, 1]
    // Transcript source: checks that the transcript is the recording's text, so another text falls back to
    // the phonetic source with a warning instead of moving the mouth to words that were not spoken.
    double transcript_vowel_ratio = 2.0;      // before aligning: the transcript's vowels and the detected ones (each + 2)
                                              // differ by at most this factor; [1.1, 10]
    double transcript_vowels_in_pauses = 0.25;  // after aligning: at most this share of the detected vowels inside the
                                                // alignment's pauses (>= 150 ms); [0, 1]
};

enum class BlinkInterval { IType, Normal, JType };

struct BlinkParams {
    bool enabled = true;
    double rate_per_min = 21.5;       // Doughty's conversation median (section 5.2); [1, 60] /min
    double duration_s = 0.5;          // full close+open cycle; [0.1, 2] s
    double close_fraction = 0.3;      // share of the cycle spent closing (fast close, slow open); [0.05, 0.95]
    BlinkInterval interval = BlinkInterval::IType;
};

// Key reduction after the bake (the profile's "bake" section).
struct ReduceParams {
    double rotation_tolerance_deg = 0.05;   // largest angle a dropped key may cost; [0, 10] deg
    double translation_tolerance = 0.0002;  // largest distance, rig units; [0, 1]
    double weight_tolerance = 0.002;        // largest morph weight error; [0, 0.5]
};

struct Profile {
    int version = 1;
    AnimationParams animation;
    DecodeParams decode;
    AnalysisParams analysis;
    Controllers controllers;
    LipSyncParams lipsync;
    BlinkParams blinks;
    BaseParams base;
    GestureParams gestures;
    BrowParams brows;
    MouthParams mouth;
    GazeParams gaze;
    ReduceParams bake;
};

// Parses and range-checks a profile. `source_name` (usually the file path) prefixes every message.
Profile parse_profile(const std::string& json_text, const std::string& source_name);
// Reads the file, then parse_profile. Throws Error(Profile).
Profile load_profile(const std::filesystem::path& path);
// Every node and morph target the profile names must exist in the rig; throws Error(Profile) listing
// each missing one with its JSON path and, where close, the rig's name it probably meant.
void check_profile_against_rig(const Profile& profile, const Rig& rig);

// A profile as JSON with every key (no comments): what a run actually used, defaults filled in.
// parse_profile(profile_to_json(p)) gives p back.
std::string profile_to_json(const Profile& profile);

// The key table, for tools and tests: each key's dotted path, type and range.
struct ProfileKey {
    std::string path;  // "lipsync.smoothing_ms"
    std::string type;  // "number", "integer", "bool", "string", "choice", or a structured type's name
    double min = 0.0, max = 0.0;       // number and integer keys
    std::vector<std::string> choices;  // choice keys
};
std::vector<ProfileKey> profile_keys();

// The reference profile: every key with its default, and a "$key" comment with unit, range and meaning.
std::string reference_profile_json();
// The same as a Markdown table for docs/profile.md.
std::string reference_profile_markdown();

}  // namespace promanim
