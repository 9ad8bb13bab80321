// Analysis-stage driver for bench/bench_analysis.sh and scripts/score_corpus.sh: decodes each file,
// runs analyse_speech RUNS times, prints the median wall time of the analysis alone, and optionally
// writes the tags JSON per file into OUT_DIR (NAME.json, the shape ../shared/corpus-dev/score.py reads).
// usage: promanim_analysis_bench [--preset default|paper] [--profile P.json] [--runs N] [--out OUT_DIR] [--pitch-rate HZ] FILE...
// --profile uses the analysis.* keys of a profile instead (they have their own analysis.preset): for sweeps.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "promanim/analysis.hpp"
#include "promanim/audio.hpp"
#include "promanim/profile.hpp"

int main(int argc, char** argv) {
    using namespace promanim;
    std::string preset = "default", out_dir, profile_path;
    int runs = 1;
    std::vector<std::string> files;
    int pitch_rate = 0;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--preset" && i + 1 < argc) preset = argv[++i];
        else if (a == "--profile" && i + 1 < argc) profile_path = argv[++i];
        else if (a == "--runs" && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
        else if (a == "--out" && i + 1 < argc) out_dir = argv[++i];
        else if (a == "--pitch-rate" && i + 1 < argc) pitch_rate = std::atoi(argv[++i]);
        else if (a == "-h" || a == "--help") {
            std::puts("usage: promanim_analysis_bench [--preset default|paper] [--profile P.json] [--runs N] [--out OUT_DIR] [--pitch-rate HZ] FILE...");
            return 0;
        } else files.push_back(a);
    }
    if (preset != "default" && preset != "paper") {
        std::fprintf(stderr, "unknown preset %s\n", preset.c_str());
        return 2;
    }
    AnalysisParams params = preset == "paper" ? paper_analysis_params() : AnalysisParams{};
    if (!profile_path.empty()) params = load_profile(profile_path).analysis;
    if (pitch_rate > 0) params.pitch.analysis_rate_hz = pitch_rate;
    int status = 0;
    for (const auto& f : files) {
        try {
            const Audio audio = decode_audio(f, DecodeParams{});
            std::vector<double> times;
            SpeechAnalysis s;
            for (int r = 0; r < runs; ++r) {
                const auto t0 = std::chrono::steady_clock::now();
                s = analyse_speech(audio, params);
                times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            }
            std::sort(times.begin(), times.end());
            std::printf("%s\t%.1f s audio\t%zu vowels\tanalysis median %.3f s (%d runs)\n", f.c_str(), audio.duration_s(),
                        s.vowels.size(), times[times.size() / 2], runs);
            if (!out_dir.empty()) {
                const std::filesystem::path p(f);
                std::filesystem::create_directories(out_dir);
                std::ofstream(std::filesystem::path(out_dir) / (p.stem().string() + ".json"))
                    << export_tags(s, TagFormat::Json, p.filename().string());
            }
        } catch (const std::exception& e) {
            std::fprintf(stderr, "%s: %s\n", f.c_str(), e.what());
            status = 1;
        }
    }
    return status;
}
