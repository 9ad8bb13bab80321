// Fuzzes the schedule reader (`promanim bake --schedule`): an edited schedule is user input, so
// schedule_from_json must return a Schedule or throw promanim::Error naming the JSON path. Three
// properties are checked on every input it accepts:
//   - the round trip is exact: writing the schedule and reading it back gives the same text again
//     (what makes a re-bake byte-identical);
//   - validate() is the only gate the bake command puts in front of the baker, so a schedule that
//     passes it must bake onto the bundled rig without tripping the baker's or the key reducer's own
//     invariant checks;
//   - nothing it accepts makes the baker allocate without bound (schedules longer than a minute are
//     parsed and validated but not baked, so each input stays fast).
#include <cstdint>
#include <cstdlib>
#include <string>

#include "promanim/bake.hpp"
#include "promanim/error.hpp"
#include "promanim/motion.hpp"
#include "promanim/profile.hpp"
#include "promanim/rig.hpp"
#include "promanim/schedule.hpp"
#include "promanim/tracks.hpp"

namespace {

// The bundled character and its profile, read once: every clip name the fuzzer may hit is one of its
// clips (the dictionary lists them).
struct Character {
    promanim::RigDocument document;
    promanim::Rig scene;
    promanim::Profile profile;
};

const Character& character() {
    static const Character c = [] {
        const std::string root = PROMANIM_SOURCE_DIR;
        Character ch{promanim::read_rig(root + "/rigs/pim.glb", promanim::RigLimits{}), {},
                     promanim::load_profile(root + "/profiles/pim.json")};
        ch.scene = ch.document.rig();
        const promanim::GestureLibrary head =
            promanim::make_procedural_head(ch.scene, ch.profile.gestures, ch.profile.gaze.forward);
        ch.scene.clips.insert(ch.scene.clips.end(), head.clips.begin(), head.clips.end());
        ch.profile.gestures = promanim::with_library(ch.profile.gestures, head, ch.document.rig());
        return ch;
    }();
    return c;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const Character& ch = character();
    const std::string text(reinterpret_cast<const char*>(data), size);
    promanim::Schedule schedule;
    try {
        schedule = promanim::schedule_from_json(text, "fuzz.json");
    } catch (const promanim::Error&) {
        return 0;
    }
    const std::string written = promanim::schedule_to_json(schedule);
    try {
        if (promanim::schedule_to_json(promanim::schedule_from_json(written, "written.json")) != written) std::abort();
    } catch (const promanim::Error&) {
        std::abort();  // what we write, we must read
    }
    if (!promanim::validate(schedule).empty() || schedule.duration_s > 60.0) return 0;
    for (const promanim::ClipEvent& c : schedule.clips)
        if (ch.scene.find_clip(c.clip) < 0) return 0;  // the bake command refuses these with a message
    promanim::Tracks tracks = promanim::bake(schedule, ch.scene, promanim::bake_params(ch.profile));
    if (!promanim::validate(tracks).empty()) std::abort();
    (void)promanim::reduce_keys(tracks, ch.profile.bake);
    if (!promanim::validate(tracks).empty()) std::abort();
    return 0;
}
