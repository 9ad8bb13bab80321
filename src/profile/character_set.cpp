#include "promanim/character_set.hpp"

#include "promanim/profile.hpp"

namespace promanim {

const std::array<CharacterSetInfo, kCharacterSetCount>& character_sets() {
    static const std::array<CharacterSetInfo, kCharacterSetCount> kSets{{
        {CharacterSet::head, "head", &GestureParams::head, "4.1", "head (upper gesture space, section 4.1)"},
        {CharacterSet::body, "body", &GestureParams::body, "4.2", "body posture and weight shifts (centre, 4.2)"},
        {CharacterSet::arms, "arms", &GestureParams::arms, "4.3", "beat gestures and non-gestures (left/right, 4.3)"},
        {CharacterSet::legs, "legs", &GestureParams::legs, "4.4", "leg and foot shifts (lower, 4.4)"},
    }};
    return kSets;
}

const CharacterSetInfo& info(CharacterSet set) { return character_sets()[index_of(set)]; }

const char* to_string(CharacterSet set) { return info(set).name; }

std::optional<CharacterSet> character_set_named(std::string_view name) {
    for (const CharacterSetInfo& s : character_sets())
        if (name == s.name) return s.set;
    return std::nullopt;
}

}  // namespace promanim
