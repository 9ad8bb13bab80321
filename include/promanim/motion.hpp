// Motion generators for humanoids (the paper's future work, section 3: "a skeleton biped containing the
// requisite movement libraries is mapped onto a specific rig during the profile construction phase"): the base layer every gesture stands on and the built-in gesture library that
// needs no clips. Both are pure functions of the rig, its role map and the profile: they return new data
// and edit nothing. Everything is built in the character's own frame (Y up, `forward` its facing, left =
// up x forward) from the rest pose's world directions, so a nod turns the face down on every rig
// convention, whatever the joints' local axes or the bind pose (T, A or relaxed).
#pragma once

#include <array>
#include <string>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include "promanim/profile.hpp"
#include "promanim/rig.hpp"
#include "promanim/rig_map.hpp"

namespace promanim {

// The base layer: per joint a static delta from the rest rotation (the standing pose) and slow waves on
// top of it (breathing, sway), baked per frame as rest * pose * wave_1 * wave_2 ...
struct BaseWave {
    glm::vec3 axis{1.0f, 0.0f, 0.0f};  // the joint's local axis (in the posed frame)
    double bias_deg = 0.0;             // angle = bias + amplitude * sin(2 pi rate t + phase)
    double amplitude_deg = 0.0;
    double rate_hz = 0.0;
    double phase = 0.0;
    // A breathing wave: angle = bias + amplitude * (2 b - 1), b the schedule's lung volume (0 exhaled,
    // 1 full; Schedule::breaths), so the inhales land where the scheduler put them. Without breaths in
    // the schedule it follows the sine (exhaled at t = 0).
    bool breath = false;
};

struct BaseJoint {
    int node = -1;
    glm::quat pose{1.0f, 0.0f, 0.0f, 0.0f};
    std::vector<BaseWave> waves;
};

struct BaseLayer {
    std::vector<BaseJoint> joints;     // sorted by node; with an idle clip: its first frame, no waves
    int idle_clip = -1;                // a rig clip looped as the base instead of the computed pose
    std::vector<std::string> notes;    // what could not be done as asked (warnings)
    bool empty() const { return joints.empty() && idle_clip < 0; }
    // The static pose delta of a node, or identity when the base does not move it.
    glm::quat pose_of(int node) const;
};

// Whether the rig is a humanoid the base layer and the library can stand up: a head and both arms
// (upper and lower) mapped, and upright in the rest pose (the head within 45 deg of straight above the
// hips or spine). Fox (named like a biped, but on four legs) and SimpleSkin keep their rest pose.
bool is_humanoid(const Rig& rig, const RigMap& map);

// The relaxed standing pose, breathing and sway; empty when the rig is not a humanoid or the base is off.
// `forward` is the character's facing in scene space (profile gaze.forward).
BaseLayer make_base_layer(const Rig& rig, const RigMap& map, const BaseParams& params, const glm::vec3& forward);

// The built-in gesture library: layered clips (RigClip::layered) named "promanim:...", per character set.
struct GestureLibrary {
    std::vector<RigClip> clips;
    std::array<std::vector<std::string>, kCharacterSetCount> names;  // clip names per set, at index_of(set)
    std::vector<std::string>& of(CharacterSet set) { return names[index_of(set)]; }
    const std::vector<std::string>& of(CharacterSet set) const { return names[index_of(set)]; }
    std::vector<std::string> notes;
};

// Head nods, tilts, turns and shakes (stroke at 40 %), arm beats with McNeill's phases (preparation,
// stroke, hold, retraction; one hand or both, hands kept out of the torso capsule), body posture shifts
// and leg weight shifts, all relative to `base`. Empty for a rig that is not a humanoid.
GestureLibrary make_gesture_library(const Rig& rig, const RigMap& map, const BaseLayer& base,
                                    const LibraryParams& params, const glm::vec3& forward);

// Section 4.1 fallback for a rig that is not a humanoid: procedural head clips ("promanim:nod",
// "promanim:tilt_left", "promanim:tilt_right", "promanim:turn_left", "promanim:turn_right") on
// gestures.procedural_head.node, as the head set's library, when the profile names a node and lists no
// head clips; empty otherwise. Their axes are the character's (`forward`, Y up), whatever the joint's
// own orientation. Like the library, new clips: the rig and the parameters are not edited.
GestureLibrary make_procedural_head(const Rig& rig, const GestureParams& gestures, const glm::vec3& forward);

// The gesture parameters the scheduler runs with: each set's clip list after its `library` choice
// (auto: the library's clips when the set lists no usable clip of the rig; mix: both; only: the
// library's; off: the rig's). `rig` is the scene the library clips were appended to.
GestureParams with_library(const GestureParams& gestures, const GestureLibrary& library, const Rig& rig);

}  // namespace promanim
