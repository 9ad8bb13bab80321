// Decode stage: any file libsndfile reads, to mono float samples at the analysis rate.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace promanim {

struct DecodeParams {
    int analysis_rate_hz = 16000;       // rate every analysis runs at; [8000, 48000] Hz
    double max_duration_s = 12.0 * 3600; // longest accepted input (a cap, not a crop); (0, 86400] s.
                                        // 12 h: a day of recording fits; peak memory ~0.35 GB per hour of audio
};

// What the file was before it was mixed and resampled (reported by `inspect`, kept in manifests).
struct AudioSourceInfo {
    std::string format;        // libsndfile's major format name, e.g. "WAV (Microsoft)"
    std::string subtype;       // e.g. "Signed 24 bit PCM"
    int sample_rate_hz = 0;
    int channels = 0;
    std::int64_t frames = 0;   // sample frames in the file
};

// Mono speech at the analysis rate. Sample index i is at time i / sample_rate_hz seconds.
struct Audio {
    int sample_rate_hz = 0;
    std::vector<float> samples;  // finite, nominally within [-1, 1]
    AudioSourceInfo source;
    std::vector<std::string> warnings;  // accepted but worth telling the user (e.g. a truncated file)

    double duration_s() const {
        return sample_rate_hz > 0 ? static_cast<double>(samples.size()) / sample_rate_hz : 0.0;
    }
};

// Throws Error(Audio) naming the file when it is missing, empty, truncated, not audio, has a rate
// outside 8-192 kHz, holds NaN/Inf samples or is longer than params.max_duration_s. `threads`: how many
// threads may commit the output's memory (the samples are the same for every count).
Audio decode_audio(const std::filesystem::path& path, const DecodeParams& params, unsigned threads = 1);

// Mixes interleaved frames to mono (mean of channels) and resamples with libsamplerate's fastest band-limited
// sinc converter. Exposed for tests and for callers that already hold samples.
std::vector<float> mix_to_mono(const std::vector<float>& interleaved, int channels);
std::vector<float> resample(const std::vector<float>& mono, int from_hz, int to_hz);

}  // namespace promanim
