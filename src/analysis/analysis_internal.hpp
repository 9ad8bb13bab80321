// Internal interfaces of the analysis stage (one algorithm per .cpp). Eigen stays in the .cpp files.
#pragma once

#include <complex>
#include <cstddef>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "promanim/analysis.hpp"

namespace promanim {
// vowel_class boundaries (docs/analysis.md "Formants").
inline constexpr double kVowelOpenF1Hz = 620.0;   // F1 at or above: open "aa"
inline constexpr double kVowelCloseF1Hz = 460.0;  // F1 below: close "I"/"U"
inline constexpr double kVowelFrontF2Hz = 1500.0; // F2 at or above: front "I"/"E"
// band_levels_db edges (docs/analysis.md "Band levels"): voicing and nasal murmur, the first formant
// of open vowels (gone in a murmur), the band that tells /m/ from /n/, frication.
inline constexpr double kBandLowHz[2] = {60.0, 400.0};
inline constexpr double kBandMidHz[2] = {700.0, 1300.0};
inline constexpr double kBandUpperHz[2] = {2000.0, 3000.0};
inline constexpr double kBandHighHz = 2500.0;
}  // namespace promanim

namespace promanim::analysis {

// --- dsp.cpp: shared signal helpers
// Low-pass (Hann-windowed sinc, cutoff 0.45 of the new rate) and keep every factor-th sample.
std::vector<float> decimate(const std::vector<float>& x, int factor, unsigned threads = 1);
// decimate() in pieces: run() computes outputs [o_begin, o_end) of decimating a signal of n samples,
// bit-identical to the whole-file call, from x[i - x_base] = sample i, which must hold the samples
// [o * factor - half, o * factor + half] within [0, n) of those outputs.
class Decimator {
public:
    explicit Decimator(int factor);
    int factor() const { return factor_; }
    std::ptrdiff_t half() const { return half_; }
    std::ptrdiff_t outputs(std::ptrdiff_t n) const { return (n + factor_ - 1) / factor_; }
    void run(const float* x, std::ptrdiff_t x_base, std::ptrdiff_t n, std::ptrdiff_t o_begin, std::ptrdiff_t o_end, float* out) const;

private:
    int factor_;
    int half_;
    std::vector<float> h_;
};
// Linear convolution cropped to x's length and centred on h (zero phase for a symmetric h); FFT
// overlap-add, so cost is O(n log m).
std::vector<float> convolve_same(const std::vector<float>& x, const std::vector<float>& h);
// convolve_same of an x of n samples that is never whole in memory: source(start, len, dst) writes
// x[start, start + len) to dst, block by block in order; sink(y, count) takes the next count outputs,
// in order, as soon as they are final (same bits as convolve_same, which is this with a vector).
using BlockSource = std::function<void(std::size_t start, std::size_t len, float* dst)>;
using BlockSink = std::function<void(const float* y, std::size_t count)>;
void convolve_same_streamed(std::size_t n, const std::vector<float>& h, const BlockSource& source, const BlockSink& sink);
// Location of the vertex of the parabola through (-1, a), (0, b), (1, c), in [-1, 1].
double parabolic_offset(double a, double b, double c);
// Centre and spread: median and 1.4826 * MAD (robust) or mean and SD. Spread 0 when fewer than 2 values.
struct Spread {
    double centre = 0.0;
    double deviation = 0.0;
};
Spread spread_of(std::vector<double> values, bool robust);

// --- vowel_filter.cpp (section 2.1): Hann band-pass FIR for the vowel (first-formant) band.
std::vector<float> design_hann_band(double rate, const VowelFilterParams& p);
std::vector<float> vowel_band_filter(const std::vector<float>& x, double rate, const VowelFilterParams& p);

// --- intensity.cpp (section 2.1): Gaussian-windowed mean power in dB (Praat "To Intensity", dBFS).
Contour gaussian_intensity_db(const std::vector<float>& x, double rate, const IntensityParams& p);
// The same in pieces, for a signal of n samples: run() computes frames [f_begin, f_end) from
// x[i - x_base] = sample i, which must hold samples [centre(f) - half(), centre(f) + half()] within [0, n).
class GaussianIntensity {
public:
    GaussianIntensity(double rate, std::size_t n, const IntensityParams& p);
    std::size_t frames() const { return frames_; }
    double step_s() const { return step_s_; }
    std::ptrdiff_t half() const { return half_; }
    std::ptrdiff_t centre(std::size_t f) const;  // sample index of frame f's centre
    void run(const float* x, std::ptrdiff_t x_base, std::size_t f_begin, std::size_t f_end, float* out) const;

private:
    double rate_;
    std::ptrdiff_t n_;
    double step_s_;
    std::ptrdiff_t half_ = 0;
    std::size_t frames_ = 0;
    std::vector<double> w_;
    double ws_full_ = 0.0;
};

// --- track_pitch.cpp: Boersma (1993).
struct PitchTrack {
    Contour f0_hz;                // 0 where unvoiced
    std::vector<float> strength;  // normalised autocorrelation r of the chosen candidate (0 when unvoiced)
};
// Threads that have finished their own tasks compute the tracker's frame candidates (the
// autocorrelations, most of its time) a chunk of frames at a time from the end of the file, while the
// tracker works from the start and runs the Viterbi over both in order; they meet where their work
// balances. A frame's candidates depend only on the signal and the parameters, so the track is the
// same bits however the chunks were shared (docs/performance.md "Threads").
class PitchHelp {
public:
    PitchHelp();
    ~PitchHelp();
    PitchHelp(const PitchHelp&) = delete;
    PitchHelp& operator=(const PitchHelp&) = delete;
    // Takes chunks from the end until none is left; returns at once when the tracker has finished
    // (or has not started and then finishes). Waits for the tracker's set-up when it comes first.
    void help();
    // The tracker is done (or will not run): help() returns, and close() waits for chunks in hand.
    // Called by track_pitch on every exit; the caller calls it too, in case track_pitch never ran.
    void close();

    struct State;
    State& state() { return *s_; }

private:
    std::unique_ptr<State> s_;
};
PitchTrack track_pitch(const std::vector<float>& x, double rate, const PitchParams& p, PitchHelp* help = nullptr);

// --- detect_vowels.cpp (section 2.1, Equation 1).
std::vector<Vowel> detect_vowels(const Contour& intensity_db, const PitchTrack& pitch, const VowelDetectParams& p);

// --- tag_vowels.cpp: duration, F0 and intensity statistics and contours per vowel.
void tag_vowels(std::vector<Vowel>& vowels, const Contour& intensity_db, const PitchTrack& pitch);
// Vowel::broadband_db and Vowel::emphasis_db (energy above emphasis_hz minus the whole band) from the
// signal at `rate` (the ~8 kHz formant rate, so every input rate gives the same band).
void measure_broadband(std::span<Vowel> vowels, const std::vector<float>& x, double rate, double emphasis_hz);
// Vowel::nucleus_db of vowels [begin, end) from the same signal: frames of `frames` (the RMS envelope's hop
// and window) between the neighbouring vowels' peaks, the stretch around the vowel's loudest frame within
// drop_db of it, its Hann-windowed energy as broadband_db's. Reads the neighbours' peak_s only.
void measure_nucleus(std::vector<Vowel>& vowels, std::size_t begin, std::size_t end, const std::vector<float>& x,
                     double rate, const EnvelopeParams& frames, double drop_db);
// Vowel::nucleus_f0_max_hz: the F0 maximum over the pitch frames whose centre lies in the nucleus span.
void measure_nucleus_f0(std::vector<Vowel>& vowels, const PitchTrack& pitch);

// --- voice_quality.cpp: local jitter, local shimmer, HNR.
void measure_voice_quality(std::span<Vowel> vowels, const std::vector<float>& x, double rate,
                           const PitchTrack& pitch, const VoiceQualityParams& p);

// --- tag_emotion.cpp: activation and evaluation.
void tag_emotion(std::vector<Vowel>& vowels);

// --- tag_prominence.cpp: the promoter (levels 0..3).
void tag_prominence(std::vector<Vowel>& vowels, const ProminenceParams& p);

// --- formants.cpp: F1/F2 by LPC at each vowel's peak (x at the pitch-analysis rate).
void measure_formants(std::span<Vowel> vowels, const std::vector<float>& x, double rate, const FormantParams& p);
// All complex roots of a[0] z^n + a[1] z^(n-1) + ... + a[n] (a[0] != 0), in no particular order.
std::vector<std::complex<double>> polynomial_roots(const std::vector<double>& a);

// --- group_vowels.cpp (section 2.2): tone units and locution groups.
void group_vowels(SpeechAnalysis& analysis, const GroupParams& p);

}  // namespace promanim::analysis
