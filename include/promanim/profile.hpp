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

    bool driven() const { return kind != Kind::None; }
};

struct Controllers {
    Controller jaw;          // section 5.4
    Controller blink_left;   // section 5.2
    Controller blink_right;
};

struct AnimationParams {
    std::string name = "promanim";      // name of the added glTF animation
    double fps = 30.0;                  // bake rate; [1, 240] frames/s
    std::uint64_t seed = 1;             // --seed replaces it; [0, 2^53]
    bool keep_rig_animations = true;    // keep the rig's own clips in the output
};

struct LipSyncParams {
    bool enabled = true;
    double smoothing_ms = 25.0;   // Gaussian sigma of the zero-phase smoother (the paper's curve filter); [0, 500] ms
    double gate_db = -40.0;       // level, relative to the file's loud speech, below which the jaw is closed; [-90, 0] dB
    double silence_floor_db = -80.0;  // absolute level (dBFS) below which the jaw is closed whatever the file's level; [-120, -20] dB
    double range_db = 30.0;       // level span above the gate that maps onto 0..1 openness; [1, 90] dB
    double min_open = 0.03;       // openness that counts as closed after mapping (deadband); [0, 0.5]
};

enum class BlinkInterval { IType, Normal, JType };

struct BlinkParams {
    bool enabled = true;
    double rate_per_min = 21.5;       // Doughty's conversation median (section 5.2); [1, 60] /min
    double duration_s = 0.5;          // full close+open cycle; [0.1, 2] s
    double close_fraction = 0.3;      // share of the cycle spent closing (fast close, slow open); [0.05, 0.95]
    BlinkInterval interval = BlinkInterval::IType;
};

struct BakeParams {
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
    BakeParams bake;
};

// Parses and range-checks a profile. `source_name` (usually the file path) prefixes every message.
Profile parse_profile(const std::string& json_text, const std::string& source_name);
// Reads the file, then parse_profile. Throws Error(Profile).
Profile load_profile(const std::filesystem::path& path);
// Every node and morph target the profile names must exist in the rig; throws Error(Profile) listing
// each missing one with its JSON path and, where close, the rig's name it probably meant.
void check_profile_against_rig(const Profile& profile, const Rig& rig);

// The reference profile: every key with its default, and a "$key" comment with unit, range and meaning.
std::string reference_profile_json();
// The same as a Markdown table for docs/profile.md.
std::string reference_profile_markdown();

}  // namespace promanim
