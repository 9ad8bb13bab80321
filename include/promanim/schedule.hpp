// Scheduler stage (paper sections 4-5): what happens when, in seconds, before anything is baked.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "promanim/analysis.hpp"
#include "promanim/profile.hpp"

namespace promanim {

// One spontaneous blink (section 5.2): lids close over close_s, then reopen over open_s.
struct BlinkEvent {
    double start_s = 0.0;
    double close_s = 0.15;
    double open_s = 0.35;
};

struct Schedule {
    double duration_s = 0.0;
    Contour jaw_open;                // controller value 0..1 over time (section 5.4)
    std::vector<BlinkEvent> blinks;  // sorted by start, non-overlapping
};

// Section 5.4: jaw openness from the RMS envelope, gated against the file's own level, smoothed
// with a zero-phase Gaussian (the paper's curve filter), fully closed in silence.
Contour schedule_jaw(const SpeechAnalysis& analysis, const LipSyncParams& params);

// Section 5.2: spontaneous blinks over [0, duration_s) with the chosen inter-blink interval model.
std::vector<BlinkEvent> schedule_blinks(double duration_s, const BlinkParams& params, std::uint64_t seed);

// Every behaviour the profile enables. `seed` is the run's seed (profile seed combined with --seed).
Schedule schedule_behaviour(const SpeechAnalysis& analysis, const Profile& profile, std::uint64_t seed);

// Invariant check (ozz's Validate()): returns one line per violation, empty when the schedule is sound.
std::vector<std::string> validate(const Schedule& schedule);

}  // namespace promanim
