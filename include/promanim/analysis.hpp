// Speech analysis stage (paper section 2.1): the vowel stress-tagging framework.
#pragma once

#include <optional>
#include <vector>

#include "promanim/audio.hpp"

namespace promanim {

// A regularly sampled curve: value i is at start_s + i * step_s seconds. Index arithmetic, never
// accumulated t += dt, so long files do not drift.
struct Contour {
    double start_s = 0.0;
    double step_s = 0.01;
    std::vector<float> values;

    double time_at(std::size_t i) const { return start_s + static_cast<double>(i) * step_s; }
    // Linear interpolation, clamped to the first/last value outside the covered span.
    float sample(double t) const;
};

struct EnvelopeParams {
    double hop_ms = 10.0;     // envelope frame step; [1, 50] ms
    double window_ms = 30.0;  // RMS window length; [5, 200] ms
};

// One detected vowel with its stress tags. Times are seconds from the start of the audio.
struct Vowel {
    double onset_s = 0.0;
    double offset_s = 0.0;
    double peak_s = 0.0;                 // intensity maximum inside the vowel
    std::optional<double> f0_mean_hz;    // empty when the vowel is unvoiced
    double intensity_db = 0.0;           // peak intensity of the filtered signal
    int prominence = 0;                  // 0..3 from the promoter (section 2.1, ref [22])
    int tone_unit = 0;                   // index into SpeechAnalysis::tone_units
    int locution_group = 0;              // index of the locution group (section 2.2, Table 1)
};

// What every later stage may read about the speech.
struct SpeechAnalysis {
    double duration_s = 0.0;
    Contour rms_db;               // broadband RMS level, dBFS, for lip sync (section 5.4)
    std::vector<Vowel> vowels;    // sorted by onset, non-overlapping
};

// Broadband RMS envelope in dBFS (floor -120 dB), the "audio float" the paper drives the jaw with.
Contour rms_envelope_db(const Audio& audio, const EnvelopeParams& params);

struct AnalysisParams {
    EnvelopeParams envelope;
};

SpeechAnalysis analyse_speech(const Audio& audio, const AnalysisParams& params);

}  // namespace promanim
