// Speech analysis stage (paper section 2.1): the vowel stress-tagging framework.
// docs/analysis.md describes every algorithm, default and measured score.
#pragma once

#include <optional>
#include <string>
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

// Section 2.1: the Hann band-pass that keeps first-formant (vowel) energy and removes fricatives.
struct VowelFilterParams {
    double low_hz = 250.0;        // lower pass edge; [50, 1000] Hz (paper: 500, band "centred around 750")
    double high_hz = 1000.0;      // upper pass edge; [low_hz + 100, 1900] Hz (paper: 1000)
    double smoothing_hz = 100.0;  // width of the Hann-shaped edges (Praat "Filter (pass Hann band)"); [20, 500] Hz
};

// Section 2.1: intensity contour of the filtered signal with a Gaussian window.
struct IntensityParams {
    double sigma_ms = 16.0;  // Gaussian sigma; [5, 100] ms. The paper's "80 ms" window is Praat's
                             // 3.2/(40 Hz) window, whose effective sigma is ~17.8 ms (issue 3; paper
                             // preset 17.8); 16 measured best (onset 16.1 ms vs 17.2 at 18; 15 loses F1)
    double hop_ms = 5.0;     // contour step; [1, 20] ms
};

// Section 2.1, Equation (1): onsets at positive maxima and offsets at negative minima of d/dt intensity.
struct VowelDetectParams {
    double min_slope_db_per_s = 30.0;  // |derivative| a candidate onset/offset must exceed; [0, 500] dB/s
    double min_rise_db = 3.0;          // peak minus the lower of the valleys around it; [0, 30] dB
    double min_dip_db = 0.5;           // a valley this deep between two peaks separates two vowels, else
                                       // the peaks merge into one; [0, 20] dB (paper: 0, every extremum pair)
    double min_duration_ms = 30.0;     // shorter events are dropped; [5, 200] ms
    double max_duration_ms = 450.0;    // longer events are cut to this around the peak; [100, 2000] ms
    double silence_gate_db = 30.0;     // peak must be within this of the file's reference level; [5, 80] dB
    double reference_percentile = 0.95;  // which frame level is "the file's level"; [0.5, 1]
    double onset_drop_db = 4.5;        // boundary refinement: onset/offset where the contour is this far
    double offset_drop_db = 4.5;       // below the peak (inside the derivative extrema); [0, 30] dB, 0 = off
    double min_voiced_fraction = 0.4;  // share of pitch frames in the vowel that must be voiced; [0, 1]
    double max_f0_deviation_st = 18.0; // in that check a frame counts as voiced only with F0 within this many
                                       // semitones of the median F0 of the file's voiced frames (a stop burst
                                       // or aspiration tracked near the pitch ceiling is not voicing); [0, 48], 0 = off
    double f0_band_below_db = 12.0;    // ... for events whose peak is more than this below the reference level
                                       // only: a louder one is a vowel whose F0 the tracker got wrong (octave or
                                       // harmonic jump, clipping); [0, 80] dB, 0 = every event
};

// Boersma (1993) autocorrelation pitch tracker; the same knobs as Praat's "To Pitch (ac)".
struct PitchParams {
    double floor_hz = 75.0;              // lowest F0; [30, 300] Hz
    double ceiling_hz = 600.0;           // highest F0; [floor_hz * 2, 1200] Hz
    double hop_ms = 10.0;                // frame step; [2, 50] ms
    double periods_per_window = 3.0;     // Hann window length in periods of floor_hz; [2, 8]
    int max_candidates = 15;             // per frame; [2, 30]
    double silence_threshold = 0.03;     // relative to the global peak; [0, 1]
    double voicing_threshold = 0.45;     // [0, 1]
    double octave_cost = 0.01;           // per octave, favours high candidates; [0, 1]
    double octave_jump_cost = 0.35;      // [0, 2]
    double voiced_unvoiced_cost = 0.14;  // [0, 2]
    int analysis_rate_hz = 8000;         // the signal is decimated to about this rate first; [4000, 48000] Hz
};

// Local jitter/shimmer from pulses found period by period; HNR from the autocorrelation peak.
struct VoiceQualityParams {
    double max_period_factor = 1.3;  // consecutive periods differing more than this are skipped (Praat); [1.05, 3]
};

// The promoter of section 2.1 (ref [22]): each feature more than k deviations above the utterance
// centre promotes the vowel one level (0..3).
struct ProminenceParams {
    double pitch_k = 0.5;      // F0 max in semitones; [0, 4] deviations (paper preset: 1)
    double intensity_k = 0.5;  // peak intensity in dB; [0, 4] deviations (paper preset: 1)
    double duration_k = 0.5;   // vowel duration; [0, 4] deviations (paper preset: 1)
    bool robust = true;        // median and 1.4826*MAD instead of mean and SD (outliers); paper: false
    bool pitch_detrend = false; // measure F0 against a straight declination line fitted to the
                               // utterance instead of its mean (measured worse here); paper: false
    // Combined promoter (default; paper: false = the per-feature count above). Each feature is first
    // a local contrast (the vowel minus the mean of its `*_context_vowels` neighbours on each side),
    // then a robust z-score against the utterance; the score is the weighted mean of the z-scores and
    // each level_k it exceeds promotes the vowel one level (docs/analysis.md "Prominence").
    bool combined = true;
    int context_vowels = 1;           // neighbours each side for peak intensity and duration; [0, 5], 0 = utterance only
    int broadband_context_vowels = 0; // neighbours each side for broadband energy; [0, 5], 0 = utterance only
    int pitch_context_vowels = 3;     // neighbours each side for F0 max; [0, 8]
    // z-score each feature against its locution group (section 2.2: vowels between pauses of
    // groups.locution_pause_ms) instead of the whole file, so a long recording or a monologue of
    // several utterances is normalised phrase by phrase (chosen by cross-validation, docs/analysis.md).
    bool per_locution_group = false;
    // Default weights and thresholds were chosen on the development corpus (docs/analysis.md
    // "Prominence": a search over broad grids, then the flattest region around the best joint score of
    // level-3 precision and rank correlation, not the single best point).
    double intensity_weight = 0.0;    // peak dB of the vowel band (local contrast); [0, 4]
    double intensity_mean_weight = 0.0;  // mean dB over the vowel (utterance z only); [0, 4]
    double broadband_weight = 2.0;    // whole-band energy of the vowel (against broadband_context_vowels); [0, 4]
    double next_contrast_weight = 1.0;  // mean dB minus the next vowel's (a stressed vowel is usually
                                      // followed by a weaker one; the last vowel has none: centre); [0, 4]
    double duration_weight = 0.25;    // log duration (local contrast); [0, 4]
    double pitch_weight = 0.5;        // F0 max in semitones (local contrast), unvoiced counts 0; [0, 4]
    double voice_weight = 0.0;        // HNR dB (clear, modal voice), missing counts 0; [0, 4]
    double previous_contrast_weight = 1.0;  // broadband level minus the previous vowel's, in the stress
                                      // score only (levels 0-2; level 3 comes from the accent score); [0, 4]
    // Stress-score-only features (levels 0-2), chosen by cross-validation (docs/analysis.md "Prominence"):
    double nucleus_weight = 1.0;      // syllable-nucleus energy (Vowel::nucleus_db, utterance z); [0, 4]
    double nucleus_drop_db = 10.0;    // the nucleus is the stretch around the vowel's loudest frame within
                                      // this many dB of it (~8 kHz broadband level); [3, 30] dB
    // Accent-score features (level 3), off unless cross-validation chooses them (docs/analysis.md):
    double nucleus_accent_weight = 0.0;  // syllable-nucleus energy in the accent score too; [0, 4]
    bool nucleus_duration = false;    // duration = the nucleus span's length instead of the vowel's
    bool pitch_declination = false;   // pitch = F0 max over the nucleus minus the tone unit's declination
                                      // line (least squares through its vowels' F0 minima) instead of F0
                                      // max over the vowel minus its pitch_context_vowels neighbours'
    double emphasis_weight = 0.0;     // spectral emphasis (Vowel::emphasis_db, contrast with context_vowels
                                      // neighbours; Sluijter & van Heuven 1996), off: cross-validated
                                      // figures did not hold on human speech; [0, 4]
    double emphasis_hz = 1000.0;      // emphasis = energy above this frequency minus the whole band; [250, 3000] Hz
    double level1_k = -0.2;           // stress-score thresholds for levels 1 and 2, accent-score threshold
                                      // for level 3, ascending; [-3, 3]
    double level2_k = 0.3;
    double level3_k = 0.55;
};

// Section 2.2, Table 1: vowels -> tone units -> locution groups.
struct GroupParams {
    double tone_unit_pause_ms = 250.0;  // a gap this long between vowels starts a tone unit; [50, 2000] ms
    double f0_reset_st = 5.0;           // an F0 jump up of this many semitones starts one too; [1, 24] st, 0 = off
    double locution_pause_ms = 600.0;   // a gap this long starts a locution group; [tone_unit_pause_ms, 5000] ms
};

// One detected vowel with its stress tags. Times are seconds from the start of the audio.
struct Vowel {
    double onset_s = 0.0;
    double offset_s = 0.0;
    double peak_s = 0.0;                 // intensity maximum inside the vowel
    std::optional<double> f0_mean_hz;    // empty when the vowel is unvoiced
    std::optional<double> f0_min_hz;
    std::optional<double> f0_max_hz;
    std::optional<double> f0_slope_st_per_s;  // least-squares slope of F0 in semitones per second
    double intensity_db = 0.0;           // peak intensity of the filtered signal, dBFS
    double intensity_mean_db = 0.0;      // mean of the intensity contour over the vowel, dBFS
    double broadband_db = 0.0;           // whole-band (to ~4 kHz) energy of the Hann-windowed vowel,
                                         // dB re 1 FS^2 s: level and duration together (loudness)
    double nucleus_db = 0.0;             // the same energy over the syllable nucleus: the stretch around the
                                         // vowel whose ~8 kHz broadband level stays within
                                         // prominence.nucleus_drop_db of its loudest frame, dB re 1 FS^2 s
    double nucleus_onset_s = 0.0;        // the span nucleus_db covers (the vowel's own when not measured)
    double nucleus_offset_s = 0.0;
    std::optional<double> nucleus_f0_max_hz;  // F0 max over the pitch frames inside that span; empty if unvoiced
    std::optional<double> emphasis_db;   // spectral emphasis: energy above prominence.emphasis_hz minus
                                         // broadband_db over the same window, dB (<= 0); measured only when
                                         // prominence.emphasis_weight > 0 (a high-pass over every vowel), empty
                                         // otherwise and when the vowel is too short or the edge is above 0.45
                                         // of the ~8 kHz rate
    std::optional<double> jitter_local;  // mean |T(i) - T(i-1)| / mean T, fraction
    std::optional<double> shimmer_local; // mean |A(i) - A(i-1)| / mean A, fraction
    std::optional<double> hnr_db;        // from the autocorrelation peak r: 10 log10(r / (1 - r))
    double activation = 0.0;             // arousal proxy in [-1, 1] (docs/analysis.md)
    double evaluation = 0.0;             // valence proxy in [-1, 1] (docs/analysis.md)
    int prominence = 0;                  // 0..3 from the promoter (section 2.1, ref [22])
    double prominence_score = 0.0;       // accent score of the combined promoter (deviations; level 3 above level3_k; 0 with the paper preset)
    std::optional<double> f1_hz;         // first formant at the peak (LPC), empty when not measurable
    std::optional<double> f2_hz;         // second formant at the peak (LPC)
    std::optional<double> onset_f2_hz;   // second formant at the onset (median of onset - 10 ms, onset, onset + 10 ms):
                                         // with f2_hz, the transition out of the consonant before (lip sync's place cue)
    int tone_unit = 0;                   // index into SpeechAnalysis::tone_units
    int locution_group = 0;              // index of the locution group (section 2.2, Table 1)
    Contour f0_contour;                  // 10 ms F0 in Hz over the vowel, 0 where unvoiced
    Contour intensity_contour;           // dBFS over the vowel

    double duration_s() const { return offset_s - onset_s; }
};

struct ToneUnit {
    double start_s = 0.0;
    double end_s = 0.0;
    int first_vowel = 0;
    int vowel_count = 0;
    int locution_group = 0;
};

struct LocutionGroup {
    double start_s = 0.0;
    double end_s = 0.0;
    int first_tone_unit = 0;
    int tone_unit_count = 0;
};

// Levels of four bands per envelope hop, dBFS (docs/analysis.md "Band levels"), for the acoustic lip
// sync: where the energy sits tells a stop closure (a gap in all bands), a nasal murmur or voice bar
// (low band, mid band gone), a fricative (high band) and /m/ from /n/ (weak upper band) apart.
struct BandLevels {
    Contour low_db;    // 60-400 Hz: voicing, nasal murmur
    Contour mid_db;    // 700-1300 Hz: first formant of open vowels
    Contour upper_db;  // 2-3 kHz: weak in /m/'s murmur, present in /n/'s
    Contour high_db;   // above 2.5 kHz (to the analysis rate's Nyquist): frication
};

// One phone of the phonetic and transcript lip sync (src/phones/): ARPAbet without stress, upper
// case (CMUdict's 39 phones), or "SIL" for silence and noise. Sorted by start, not overlapping.
struct TimedPhone {
    std::string phone;
    double start_s = 0.0;
    double end_s = 0.0;
};
// A silence phone at least this long is a pause: the phone lip sync closes the mouth on it, and the
// transcript check counts the detected vowels inside it. Shorter silences are stop closures or gaps
// between phones.
constexpr double kPhonePauseS = 0.15;

// What every later stage may read about the speech.
struct SpeechAnalysis {
    double duration_s = 0.0;
    int sample_rate_hz = 0;
    Contour rms_db;               // broadband RMS level, dBFS, for lip sync (section 5.4)
    double rms_window_s = 0.03;   // rms_db's centred window (analysis.envelope.window_ms)
    Contour intensity_db;         // Gaussian intensity of the vowel band, dBFS
    Contour f0_hz;                // pitch track, 0 where unvoiced
    BandLevels bands;             // on the rms_db hop, for the consonants of lip sync
    std::vector<Vowel> vowels;    // sorted by onset, non-overlapping
    std::vector<ToneUnit> tone_units;
    std::vector<LocutionGroup> locution_groups;
    std::vector<std::string> warnings;  // e.g. "no vowels found"; the caller decides how to report
    std::vector<TimedPhone> phones;     // the phones stage's, for lip-sync sources phonetic and transcript; else empty
};

// Broadband RMS envelope in dBFS (floor -120 dB), the "audio float" the paper drives the jaw with.
Contour rms_envelope_db(const Audio& audio, const EnvelopeParams& params);

// band_levels_db of x (at `rate`, usually the ~8 kHz formant signal) on frames every hop_s seconds from 0
// to duration_s, the frames of rms_db.
BandLevels band_levels_db(const std::vector<float>& x, double rate, double hop_s, double duration_s);

// LPC formant measurement at each vowel's peak (issue 4: the viseme follows the vowel's F1/F2).
struct FormantParams {
    bool enabled = true;
    double window_ms = 25.0;       // Hann window; [10, 50] ms
    double preemphasis_hz = 50.0;  // first-order pre-emphasis from this frequency; [0, 200] Hz
    int lpc_order = 10;            // at the ~8 kHz analysis rate (2 + kHz); [6, 16]
    double max_bandwidth_hz = 500.0;  // wider resonances are not formants; [100, 1000] Hz
    double min_f1_hz = 180.0;      // resonances below are the voice source, not F1; [50, 400] Hz
    int analysis_rate_hz = 8000;   // the signal is decimated to about this rate first; [6000, 16000] Hz
    // Not a profile key: whether each vowel's onset_f2_hz is measured (three more LPC frames a vowel,
    // ~20 % of `analyze`'s CPU on 60 min). Only the lip sync reads it (needs_onset_f2 in
    // promanim/schedule.hpp), so the commands turn it off when they schedule no lip sync (analyze
    // without --format rhubarb).
    bool onset_f2 = true;
};

struct AnalysisParams {
    EnvelopeParams envelope;
    VowelFilterParams filter;
    IntensityParams intensity;
    VowelDetectParams vowels;
    PitchParams pitch;
    VoiceQualityParams voice;
    ProminenceParams prominence;
    GroupParams groups;
    FormantParams formants;
};

// Five mouth classes from F1/F2 (docs/analysis.md "Formants"): "aa" (open), "E" (mid front), "I"
// (close front), "O" (mid back / rounded), "U" (close back); "" when the vowel has no formants.
const char* vowel_class(const Vowel& v);

// The constants of the paper as written (profile `analysis.preset: "paper"`); the defaults above are
// the best values measured on the development corpus.
AnalysisParams paper_analysis_params();

// The whole front end. `threads`: how many threads its stages may use (1 = this thread only); the
// result is the same for every thread count.
SpeechAnalysis analyse_speech(const Audio& audio, const AnalysisParams& params, unsigned threads = 1);

enum class TagFormat { Json, Csv, TextGrid, Audacity };

// The framework as text (schema in docs/analysis.md). Locale-independent, deterministic; `threads`
// may format the JSON's vowels side by side (the same bytes for every count).
std::string export_tags(const SpeechAnalysis& analysis, TagFormat format, const std::string& audio_name, unsigned threads = 1);

}  // namespace promanim
