// Section 2.1, Figure 1: the whole front end as one straight list of calls.
//   samples -> decimate to ~8 kHz (pitch) -> decimate to ~4 kHz -> Hann band (vowel filter)
//   -> Gaussian intensity -> vowel events -> tags -> voice quality -> emotion -> prominence -> groups.
// Working at reduced rates keeps memory and time proportional to the audio's duration only.
#include <algorithm>
#include <cmath>

#include "analysis/analysis_internal.hpp"

namespace promanim {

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
    p.vowels.min_voiced_fraction = 0.0;
    p.prominence.pitch_k = 1.0;
    p.prominence.intensity_k = 1.0;
    p.prominence.duration_k = 1.0;
    p.prominence.robust = false;  // "deviation from the mean"
    p.prominence.pitch_detrend = false;
    p.prominence.combined = false;  // the per-feature count of section 2.1
    return p;
}

SpeechAnalysis analyse_speech(const Audio& audio, const AnalysisParams& params) {
    using namespace analysis;
    SpeechAnalysis out;
    out.duration_s = audio.duration_s();
    out.sample_rate_hz = audio.sample_rate_hz;
    out.rms_db = rms_envelope_db(audio, params.envelope);
    if (audio.samples.empty() || audio.sample_rate_hz <= 0) {
        out.warnings.push_back("no audio samples: no vowels");
        return out;
    }
    const double rate = audio.sample_rate_hz;
    // ~8 kHz for the formants (F2 < 3 kHz), then ~4 kHz (3.5x the band's upper edge) for the vowel
    // band; the pitch tracker takes whichever of the two matches pitch.analysis_rate_hz (else its own).
    const int d1 = std::max(1, static_cast<int>(std::floor(rate / std::max(1000, params.formants.analysis_rate_hz))));
    const std::vector<float> x1 = decimate(audio.samples, d1);
    const double rate1 = rate / d1;
    // The vowel band needs about 3.5x its upper edge (decimation filter transition included).
    const double band_top = params.filter.high_hz + 0.5 * params.filter.smoothing_hz;
    const int d2 = std::max(1, static_cast<int>(std::floor(rate1 / (3.5 * band_top))));
    const double rate2 = rate1 / d2;
    const std::vector<float> x2 = d2 > 1 ? decimate(x1, d2) : std::vector<float>{};
    const std::vector<float>& low = d2 > 1 ? x2 : x1;
    const std::vector<float> band = vowel_band_filter(low, rate2, params.filter);

    out.intensity_db = gaussian_intensity_db(band, rate2, params.intensity);
    PitchTrack pitch;
    const double want = std::max(1000, params.pitch.analysis_rate_hz);
    if (want <= rate2 * 1.05) {
        pitch = track_pitch(low, rate2, params.pitch);
    } else if (want <= rate1 * 1.05) {
        const int dp = std::max(1, static_cast<int>(std::floor(rate1 / want)));
        pitch = dp > 1 ? track_pitch(decimate(x1, dp), rate1 / dp, params.pitch) : track_pitch(x1, rate1, params.pitch);
    } else {
        const int dp = std::max(1, static_cast<int>(std::floor(rate / want)));
        pitch = track_pitch(decimate(audio.samples, dp), rate / dp, params.pitch);
    }
    out.vowels = detect_vowels(out.intensity_db, pitch, params.vowels);
    tag_vowels(out.vowels, out.intensity_db, pitch);
    measure_broadband(out.vowels, x1, rate1);
    measure_voice_quality(out.vowels, audio.samples, rate, pitch, params.voice);
    measure_formants(out.vowels, x1, rate1, params.formants);
    tag_emotion(out.vowels);
    tag_prominence(out.vowels, params.prominence);
    group_vowels(out, params.groups);
    out.f0_hz = std::move(pitch.f0_hz);
    if (out.vowels.empty()) out.warnings.push_back("no vowels found (silence, noise or unvoiced audio?)");
    return out;
}

}  // namespace promanim
