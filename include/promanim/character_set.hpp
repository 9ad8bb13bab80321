// The four character sets of the gesture space (paper section 4): head (upper), body (centre), arms
// (left/right) and legs (lower). One table names them for every stage that needs to: the profile's
// `gestures.<set>` sections, the scheduler, the baker's masks, the schedule file's "set", the review
// page's lanes and init-profile's assignment of the rig's clips.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

namespace promanim {

struct ClipSetParams;
struct GestureParams;

enum class CharacterSet { head, body, arms, legs };

struct CharacterSetInfo {
    CharacterSet set;
    const char* name;                      // "head": the profile's gestures.head, the schedule's "set"
    ClipSetParams GestureParams::*params;  // the set's section of the profile
    const char* section;                   // where the paper describes it
    const char* description;               // for the reference profile and messages
};

inline constexpr std::size_t kCharacterSetCount = 4;

// In the enum's order (head, body, arms, legs).
const std::array<CharacterSetInfo, kCharacterSetCount>& character_sets();
const CharacterSetInfo& info(CharacterSet set);
const char* to_string(CharacterSet set);
inline std::size_t index_of(CharacterSet set) { return static_cast<std::size_t>(set); }
// The set a name spells ("head"), or nothing.
std::optional<CharacterSet> character_set_named(std::string_view name);

}  // namespace promanim
