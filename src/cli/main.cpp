// promanim's command line. Maps options onto a RunRequest and calls the pipeline; no algorithm lives
// here. Only this file catches errors: it prints the chain to stderr and exits with the code of the
// error's kind (README, "Exit codes").
#include <cstdio>
#include <iostream>
#include <locale>
#include <sstream>

#include <CLI/CLI.hpp>

#include "promanim/error.hpp"
#include "promanim/pipeline.hpp"
#include "promanim/profile.hpp"

namespace {

using promanim::Error;
using promanim::ErrorKind;

void print_error_chain(const std::exception& e, int depth = 0) {
    std::cerr << (depth == 0 ? "promanim: error: " : "  because: ") << e.what() << "\n";
    try {
        std::rethrow_if_nested(e);
    } catch (const std::exception& inner) {
        print_error_chain(inner, depth + 1);
    } catch (...) {
    }
}

std::string format_seconds(double s) {
    std::ostringstream out;
    out.imbue(std::locale::classic());
    out.setf(std::ios::fixed);
    out.precision(s < 10 ? 3 : 1);
    out << s;
    return out.str();
}

int run(int argc, char** argv) {
    CLI::App app{"promanim: bakes prominence-driven speech animation (head, body, arms, legs, brows, blinks, gaze, "
                 "lip sync) into a rigged glTF character.",
                 "promanim"};
    app.set_version_flag("--version", std::string("promanim ") + PROMANIM_VERSION);
    app.footer(
        "Exit codes: 0 ok, 2 usage, 3 audio, 4 rig, 5 profile, 6 output, 70 internal error.\n"
        "Example: promanim speech.wav --rig char.glb --profile p.json -o out.glb");

    promanim::RunRequest request;
    std::string audio, rig, profile, output, buffers = "sidecar";
    double fps = 0.0;
    std::uint64_t seed = 0;
    double max_audio = 0.0;
    bool quiet = false, verbose = false;

    app.add_option("audio", audio, "speech recording (any format libsndfile reads: WAV, FLAC, OGG, AIFF...)");
    app.add_option("--rig", rig, "rigged character: .glb, .gltf or .vrm");
    app.add_option("--profile", profile, "animation profile (JSON); see profiles/reference.json");
    app.add_option("-o,--output", output, "output file: .glb or .vrm (binary) or .gltf (JSON)");
    auto* fps_opt = app.add_option("--fps", fps, "bake rate in frames/s (default: the profile's animation.fps, 30)")
                        ->check(CLI::Range(1.0, 240.0));
    auto* seed_opt = app.add_option("--seed", seed, "seed for blinks, gaze and clip choice (default: the profile's)");
    app.add_option("--gltf-buffers", buffers, "for .gltf output: 'sidecar' .bin files (default) or 'embed' as data URIs")
        ->check(CLI::IsMember({"sidecar", "embed"}));
    auto* max_audio_opt =
        app.add_option("--max-audio-seconds", max_audio, "longest accepted audio (default 14400)")->check(CLI::PositiveNumber);
    app.add_option("--max-rig-bytes", request.rig_limits.max_file_bytes, "largest accepted rig incl. buffers (default 2 GiB)");
    app.add_option("--max-nodes", request.rig_limits.max_nodes, "most nodes accepted in a rig (default 100000)");
    app.add_flag("-q,--quiet", quiet, "print nothing but errors");
    app.add_flag("-v,--verbose", verbose, "print warnings, key counts before/after reduction and stage timings");

    auto* reference = app.add_subcommand("reference-profile", "print the reference profile (every key and default)");
    bool markdown = false;
    reference->add_flag("--markdown", markdown, "print the key table as Markdown instead (docs/profile.md)");

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // CLI11's own exit codes (100-127) never reach users: every parse problem is a usage error.
        std::cerr << "promanim: error: " << e.what() << "\nRun 'promanim --help' for usage.\n";
        return promanim::exit_code(ErrorKind::Usage);
    }

    if (reference->parsed()) {
        std::cout << (markdown ? promanim::reference_profile_markdown() : promanim::reference_profile_json());
        return 0;
    }

    std::vector<std::string> missing;
    if (audio.empty()) missing.emplace_back("the audio file (first argument)");
    if (rig.empty()) missing.emplace_back("--rig");
    if (profile.empty()) missing.emplace_back("--profile");
    if (output.empty()) missing.emplace_back("-o/--output");
    if (!missing.empty()) {
        std::string list;
        for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
        std::cerr << "promanim: error: missing " << list
                  << "\nUsage: promanim speech.wav --rig char.glb --profile p.json -o out.glb (see --help)\n";
        return promanim::exit_code(ErrorKind::Usage);
    }

    request.audio = audio;
    request.rig = rig;
    request.profile = profile;
    request.output = output;
    if (fps_opt->count()) request.fps = fps;
    if (seed_opt->count()) request.seed = seed;
    if (max_audio_opt->count()) request.max_audio_s = max_audio;
    request.gltf_buffers = buffers == "embed" ? promanim::BufferStorage::Embedded : promanim::BufferStorage::Sidecar;

    const promanim::RunReport report = promanim::run_pipeline(request);
    if (!quiet) {
        for (const std::string& w : report.warnings) std::cerr << "promanim: warning: " << w << "\n";
        if (verbose) {
            std::cerr << "promanim: keys " << report.keys_before << " baked, " << report.keys_after
                      << " after reduction (" << report.channels << " channels, " << report.blinks << " blinks, fps "
                      << report.fps << ", seed " << report.seed << ")\n";
            for (const auto& [stage, seconds] : report.stage_seconds)
                std::cerr << "promanim:   " << stage << ": " << format_seconds(seconds) << " s\n";
        }
        std::cout << "wrote " << output << " (" << format_seconds(report.audio_s) << " s of audio, " << report.channels
                  << " channels, " << report.keys_after << " keys)\n";
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        return run(argc, argv);
    } catch (const Error& e) {
        print_error_chain(e);
        return promanim::exit_code(e.kind());
    } catch (const std::bad_alloc&) {
        std::cerr << "promanim: error: out of memory\n";
        return promanim::exit_code(ErrorKind::Internal);
    } catch (const std::exception& e) {
        std::cerr << "promanim: internal error: " << e.what() << "\n";
        return promanim::exit_code(ErrorKind::Internal);
    }
}
