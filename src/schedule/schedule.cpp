#include "promanim/schedule.hpp"

#include <sstream>

namespace promanim {

Schedule schedule_behaviour(const SpeechAnalysis& analysis, const Profile& profile, std::uint64_t seed) {
    Schedule schedule;
    schedule.duration_s = analysis.duration_s;
    if (profile.lipsync.enabled && profile.controllers.jaw.driven())
        schedule.jaw_open = schedule_jaw(analysis, profile.lipsync);
    if (profile.blinks.enabled && (profile.controllers.blink_left.driven() || profile.controllers.blink_right.driven()))
        schedule.blinks = schedule_blinks(analysis.duration_s, profile.blinks, seed);
    return schedule;
}

std::vector<std::string> validate(const Schedule& schedule) {
    std::vector<std::string> problems;
    auto report = [&problems](auto&&... parts) {
        std::ostringstream out;
        out.imbue(std::locale::classic());
        (out << ... << parts);
        problems.push_back(out.str());
    };
    for (std::size_t i = 0; i < schedule.jaw_open.values.size(); ++i) {
        const float v = schedule.jaw_open.values[i];
        if (!(v >= 0.0f && v <= 1.0f)) report("jaw_open[", i, "] = ", v, " is outside [0, 1]");
    }
    double previous_end = 0.0;
    for (std::size_t i = 0; i < schedule.blinks.size(); ++i) {
        const BlinkEvent& b = schedule.blinks[i];
        const double end = b.start_s + b.close_s + b.open_s;
        if (b.start_s < previous_end) report("blink ", i, " starts at ", b.start_s, " s before the previous one ends");
        if (end > schedule.duration_s + 1e-9) report("blink ", i, " ends at ", end, " s, after the audio");
        if (b.close_s <= 0.0 || b.open_s <= 0.0) report("blink ", i, " has a non-positive phase");
        previous_end = end;
    }
    return problems;
}

}  // namespace promanim
