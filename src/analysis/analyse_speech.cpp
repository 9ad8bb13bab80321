// Section 2.1, Figure 1: the whole front end as one straight list of calls.
//   samples -> decimate to ~8 kHz (pitch) -> decimate to ~4 kHz -> Hann band (vowel filter)
//   -> Gaussian intensity -> vowel events -> tags -> voice quality -> emotion -> prominence -> groups.
// Working at reduced rates keeps memory and time proportional to the audio's duration only.
// The ~4 kHz signal and its vowel band are streamed a block at a time (vowel_band_intensity): only the
// 5 ms intensity contour of them is kept. The ~8 kHz signal x1 is kept whole: the pitch tracker needs
// its global mean and peak before its first frame (so x1 would otherwise be decimated twice), and the
// formants and broadband energy read it around each vowel.
#include <algorithm>
#include <cmath>
#include <functional>
#include <span>

#include "analysis/analysis_internal.hpp"
#include "common/parallel.hpp"

namespace promanim {

namespace {
// gaussian_intensity_db(vowel_band_filter(decimate(x1, d2), rate2)) to the last bit, without any of
// the whole-file intermediates: the vowel filter's overlap-add blocks pull their ~4 kHz input from the
// decimator, and each final stretch of band signal is turned into the intensity frames whose Gaussian
// windows it completes; band samples no later frame needs are dropped.
Contour vowel_band_intensity(const std::vector<float>& x1, int d2, double rate2, const AnalysisParams& params) {
    using namespace analysis;
    const Decimator dec(d2);
    const auto n1 = static_cast<std::ptrdiff_t>(x1.size());
    const auto n2 = static_cast<std::size_t>(d2 > 1 ? dec.outputs(n1) : n1);
    const GaussianIntensity intensity(rate2, n2, params.intensity);
    Contour out;
    out.step_s = intensity.step_s();
    out.values.resize(intensity.frames());
    std::vector<float> band;  // band samples band_base.. (what the next frames' windows need)
    std::ptrdiff_t band_base = 0;
    std::size_t next_frame = 0;
    const std::ptrdiff_t last = static_cast<std::ptrdiff_t>(n2) - 1;
    auto source = [&](std::size_t start, std::size_t len, float* dst) {
        const auto o = static_cast<std::ptrdiff_t>(start);
        if (d2 > 1) dec.run(x1.data(), 0, n1, o, o + static_cast<std::ptrdiff_t>(len), dst);
        else std::copy_n(x1.data() + start, len, dst);
    };
    auto sink = [&](const float* y, std::size_t count) {
        band.insert(band.end(), y, y + count);
        const std::ptrdiff_t band_end = band_base + static_cast<std::ptrdiff_t>(band.size());
        std::size_t f = next_frame;
        while (f < intensity.frames() && std::min(last, intensity.centre(f) + intensity.half()) < band_end) ++f;
        intensity.run(band.data(), band_base, next_frame, f, out.values.data() + next_frame);
        next_frame = f;
        if (next_frame < intensity.frames()) {
            const std::ptrdiff_t keep = std::clamp<std::ptrdiff_t>(intensity.centre(next_frame) - intensity.half(), band_base, band_end);
            band.erase(band.begin(), band.begin() + (keep - band_base));
            band_base = keep;
        }
    };
    convolve_same_streamed(n2, design_hann_band(rate2, params.filter), source, sink);
    return out;
}
}  // namespace

AnalysisParams paper_analysis_params() {
    AnalysisParams p;
    p.filter.low_hz = 500.0;   // "a Hann bandpass filter centred around 750Hz"
    p.filter.high_hz = 1000.0;
    p.intensity.sigma_ms = 17.8;  // the "80 ms" window read as Praat's 3.2 / 40 Hz Gaussian window
    p.vowels.min_slope_db_per_s = 0.0;  // every positive maximum / negative minimum is a candidate
    p.vowels.min_rise_db = 0.0;
    p.vowels.min_dip_db = 0.0;
    p.vowels.onset_drop_db = 0.0;  // boundaries at the derivative extrema, as written
    p.vowels.offset_drop_db = 0.0;
    p.vowels.min_voiced_fraction = 0.0;  // no voicing check (so max_f0_deviation_st does nothing either)
    p.vowels.max_f0_deviation_st = 0.0;
    p.prominence.pitch_k = 1.0;
    p.prominence.intensity_k = 1.0;
    p.prominence.duration_k = 1.0;
    p.prominence.robust = false;  // "deviation from the mean"
    p.prominence.pitch_detrend = false;
    p.prominence.combined = false;  // the per-feature count of section 2.1
    return p;
}

SpeechAnalysis analyse_speech(const Audio& audio, const AnalysisParams& params, unsigned threads) {
    using namespace analysis;
    threads = std::max(1u, threads);
    SpeechAnalysis out;
    out.duration_s = audio.duration_s();
    out.sample_rate_hz = audio.sample_rate_hz;
    out.rms_window_s = params.envelope.window_ms / 1000.0;
    if (audio.samples.empty() || audio.sample_rate_hz <= 0) {
        out.rms_db = rms_envelope_db(audio, params.envelope);
        out.warnings.push_back("no audio samples: no vowels");
        return out;
    }
    const double rate = audio.sample_rate_hz;
    // ~8 kHz for the formants (F2 < 3 kHz), then ~4 kHz (3.5x the band's upper edge) for the vowel
    // band; the pitch tracker takes whichever of the two matches pitch.analysis_rate_hz (else its own).
    const int d1 = std::max(1, static_cast<int>(std::floor(rate / std::max(1000, params.formants.analysis_rate_hz))));
    const std::vector<float> x1 = decimate(audio.samples, d1, threads);
    const double rate1 = rate / d1;
    // The vowel band needs about 3.5x its upper edge (decimation filter transition included).
    const double band_top = params.filter.high_hz + 0.5 * params.filter.smoothing_hz;
    const int d2 = std::max(1, static_cast<int>(std::floor(rate1 / (3.5 * band_top))));
    const double rate2 = rate1 / d2;
    // The four whole-file features read only the signals and write only their own contour, so they run
    // side by side (docs/performance.md "Threads"), longest first. The pitch track is longer than the
    // other three together: a thread that has finished them computes pitch frames from the end of the
    // file (PitchHelp) until it meets the tracker, so two threads finish at about the same time.
    PitchTrack pitch;
    PitchHelp pitch_help;
    const double want = std::max(1000, params.pitch.analysis_rate_hz);
    std::vector<std::function<void()>> tasks{
        [&] {
            struct Closer {  // also when the pitch signal's decimation throws
                PitchHelp& help;
                ~Closer() { help.close(); }
            } closer{pitch_help};
            if (want <= rate2 * 1.05) {  // a pitch rate near the vowel band's (not the default)
                pitch = d2 > 1 ? track_pitch(decimate(x1, d2), rate2, params.pitch, &pitch_help)
                               : track_pitch(x1, rate2, params.pitch, &pitch_help);
            } else if (want <= rate1 * 1.05) {
                const int dp = std::max(1, static_cast<int>(std::floor(rate1 / want)));
                pitch = dp > 1 ? track_pitch(decimate(x1, dp), rate1 / dp, params.pitch, &pitch_help)
                               : track_pitch(x1, rate1, params.pitch, &pitch_help);
            } else {
                const int dp = std::max(1, static_cast<int>(std::floor(rate / want)));
                pitch = track_pitch(decimate(audio.samples, dp), rate / dp, params.pitch, &pitch_help);
            }
        },
        [&] { out.bands = band_levels_db(x1, rate1, params.envelope.hop_ms / 1000.0, out.duration_s); },
        [&] { out.intensity_db = vowel_band_intensity(x1, d2, rate2, params); },
        [&] { out.rms_db = rms_envelope_db(audio, params.envelope); },
    };
    // Last in the list, so a thread helps only when no task of its own is left; at most one helper
    // per thread beside the tracker, and no more than the few a chunk-sized share leaves worth it.
    constexpr unsigned kMaxPitchHelpers = 15;
    for (unsigned t = 1; t < std::min(threads, kMaxPitchHelpers + 1); ++t) tasks.emplace_back([&] { pitch_help.help(); });
    run_tasks(threads, tasks);
    out.vowels = detect_vowels(out.intensity_db, pitch, params.vowels);
    tag_vowels(out.vowels, out.intensity_db, pitch);
    // Each vowel's own measures read the signals around it and write only that vowel.
    constexpr std::size_t kMinVowelsPerThread = 256;
    run_ranges(threads, out.vowels.size(), kMinVowelsPerThread, [&](std::size_t begin, std::size_t end) {
        const std::span<Vowel> part(out.vowels.data() + begin, end - begin);
        // The emphasis costs a high-pass over every vowel: measured only when the promoter reads it.
        measure_broadband(part, x1, rate1, params.prominence.emphasis_weight > 0.0 ? params.prominence.emphasis_hz : 0.0);
        measure_nucleus(out.vowels, begin, end, x1, rate1, params.envelope, params.prominence.nucleus_drop_db);
        measure_voice_quality(part, audio.samples, rate, pitch, params.voice);
        measure_formants(part, x1, rate1, params.formants);
    });
    measure_nucleus_f0(out.vowels, pitch);
    tag_emotion(out.vowels);
    group_vowels(out, params.groups);  // first: prominence may normalise per locution group
    tag_prominence(out.vowels, params.prominence);
    out.f0_hz = std::move(pitch.f0_hz);
    if (out.vowels.empty()) out.warnings.push_back("no vowels found (silence, noise or unvoiced audio?)");
    return out;
}

}  // namespace promanim
