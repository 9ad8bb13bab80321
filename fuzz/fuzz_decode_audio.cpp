// Fuzzes the decode stage through its public entry point: bytes -> file -> decode_audio. Every
// input must either decode to finite samples or throw promanim::Error; anything else (a crash, a
// sanitizer report, another exception type, a hang) is a bug.
#include <cmath>
#include <cstdlib>

#include "fuzz_support.hpp"
#include "promanim/audio.hpp"
#include "promanim/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::filesystem::path path = promanim::fuzz::write_input("input.wav", data, size);
    promanim::DecodeParams params;
    // A lower cap than the default 4 h keeps each run's memory small; the cap logic is the same.
    params.max_duration_s = 600.0;
    try {
        const promanim::Audio audio = promanim::decode_audio(path, params);
        if (audio.samples.empty() || audio.sample_rate_hz != params.analysis_rate_hz) std::abort();
        for (float s : audio.samples)
            if (!std::isfinite(s)) std::abort();
    } catch (const promanim::Error&) {
    }
    return 0;
}
