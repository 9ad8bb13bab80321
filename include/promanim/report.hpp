// The review page (`--report out.html`): one self-contained HTML file (inline SVG, CSS and a little
// JS, nothing fetched) that shows what promanim heard and what it scheduled, lane by lane, on one
// time axis: waveform, intensity and pitch, vowels coloured by prominence level (the paper's
// Figure 1), tone units, then head, body, arms, legs, brows, blinks, gaze, mouth and the jaw curve.
#pragma once

#include <cstdint>
#include <string>

#include "promanim/analysis.hpp"
#include "promanim/audio.hpp"
#include "promanim/schedule.hpp"

namespace promanim {

struct ReportInfo {
    std::string title;         // usually the output file name
    std::string audio_name;    // shown in the header; the audio itself is not embedded
    std::string rig_name;
    std::string profile_name;
    double fps = 0.0;
    std::uint64_t seed = 0;
};

// Deterministic (same inputs, same bytes) and locale-independent. Each vowel is exactly one element
// of class "vowel-mark" with data-level="0".."3"; each clip one "clip-mark" with data-set.
std::string render_report(const Audio& audio, const SpeechAnalysis& analysis, const Schedule& schedule,
                          const ReportInfo& info);

}  // namespace promanim
