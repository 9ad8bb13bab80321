// Breathing phase-locked to the pauses of the speech. A speaker takes a quick inhale in a pause, just
// before the next phrase, and lets the air out slowly while speaking; between phrases, and where there
// is no speech, the rhythm is the resting one (breaths_per_min, inhale 40 % of the cycle). So the chest
// and shoulders rise in the pauses, where a viewer expects it, instead of at arbitrary phases.
#include <algorithm>
#include <cmath>

#include "promanim/schedule.hpp"

namespace promanim {

namespace {

constexpr double kInhaleShare = 0.4;  // of a resting breath cycle

// Resting breaths over [from, to): as many whole cycles as fit, stretched evenly to fill it.
void steady_breaths(double from, double to, double period, std::vector<BreathEvent>& out) {
    const double n = std::floor((to - from) / period);
    if (n < 1.0) return;
    const double cycle = (to - from) / n;
    for (int i = 0; i < static_cast<int>(n); ++i) {
        const double start = from + cycle * i;
        out.push_back({start, start + kInhaleShare * cycle, start + cycle});
    }
}

}  // namespace

std::vector<BreathEvent> schedule_breaths(const SpeechAnalysis& analysis, const BaseParams& params) {
    std::vector<BreathEvent> out;
    // Not locked: no events, and the base layer breathes at its steady sine.
    if (!params.enabled || !params.breath_at_pauses || params.breaths_per_min <= 0.0 || analysis.duration_s <= 0.0)
        return out;
    const double period = 60.0 / params.breaths_per_min;
    const double exhale = (1.0 - kInhaleShare) * period;  // a resting exhale; through a phrase it runs longer

    // Inhales at pauses: each one ends where a tone unit starts after a gap of breath_pause_s, and
    // lasts at most breath_inhale_s. At most one per half period (people do not breathe at every
    // comma), and never closer than that to the last one.
    std::vector<BreathEvent> locked;
    double silent_from = 0.0;
    for (const ToneUnit& u : analysis.tone_units) {
        const double pause = u.start_s - silent_from;
        const double last_peak = locked.empty() ? -1e300 : locked.back().peak_s;
        if (pause >= params.breath_pause_s && u.start_s - last_peak >= 0.5 * period) {
            const double start = std::max({silent_from, u.start_s - params.breath_inhale_s,
                                           locked.empty() ? 0.0 : locked.back().peak_s + 0.1});
            if (u.start_s - start >= 0.1) locked.push_back({start, u.start_s, u.start_s});
        }
        silent_from = std::max(silent_from, u.end_s);
    }

    // Silences: before the first tone unit, between tone units, after the last.
    std::vector<std::pair<double, double>> silences;
    double speech_to = 0.0;
    for (const ToneUnit& u : analysis.tone_units) {
        if (u.start_s > speech_to) silences.emplace_back(speech_to, u.start_s);
        speech_to = std::max(speech_to, u.end_s);
    }
    if (analysis.duration_s > speech_to) silences.emplace_back(speech_to, analysis.duration_s);

    // Each breath exhales until the next inhale: through the phrase after a locked one. Where a
    // silence leaves room for whole resting cycles after a resting exhale (before the first phrase,
    // after the last, long silences), resting breaths fill it; they never start inside speech.
    for (std::size_t i = 0; i <= locked.size(); ++i) {
        const double next = i < locked.size() ? locked[i].start_s : analysis.duration_s;
        const double rest_from = out.empty() ? 0.0 : out.back().peak_s + exhale;
        std::vector<BreathEvent> resting;
        for (const auto& [from, to] : silences) {
            const double a = std::max(from, rest_from), b = std::min(to, next);
            if (b - a >= period) steady_breaths(a, b, period, resting);
        }
        if (!out.empty()) out.back().end_s = resting.empty() ? std::min(next, analysis.duration_s) : resting.front().start_s;
        out.insert(out.end(), resting.begin(), resting.end());
        if (i < locked.size()) out.push_back(locked[i]);
    }
    // The audio may end inside the last breath: it stops where the audio does.
    while (!out.empty() && out.back().peak_s >= analysis.duration_s) out.pop_back();
    if (!out.empty()) out.back().end_s = std::min(out.back().end_s, analysis.duration_s);
    return out;
}

}  // namespace promanim
