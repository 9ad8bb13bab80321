// Scheduler stage (paper sections 4-5): what happens when, in seconds, before anything is baked.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "promanim/analysis.hpp"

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

// Invariant check (ozz's Validate()): returns one line per violation, empty when the schedule is sound.
std::vector<std::string> validate(const Schedule& schedule);

}  // namespace promanim
