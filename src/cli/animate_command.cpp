// The main command: maps options onto a RunRequest and calls the pipeline.
#include <iostream>
#include <locale>
#include <sstream>

#include "cli/commands.hpp"
#include "promanim/error.hpp"
#include "promanim/pipeline.hpp"

namespace promanim::cli {

std::string format_seconds(double s) {
    std::ostringstream out;
    out.imbue(std::locale::classic());
    out.setf(std::ios::fixed);
    out.precision(3);
    out << s;
    return out.str();
}

void print_report(const std::string& output, const RunReport& report, bool quiet, bool verbose,
                  const std::string& vrma) {
    if (quiet) return;
    for (const std::string& w : report.warnings) std::cerr << "promanim: warning: " << w << "\n";
    if (verbose) {
        std::cerr << "promanim: keys " << report.keys_before << " baked, " << report.keys_after << " after reduction ("
                  << report.channels << " channels, fps " << report.fps << ", seed " << report.seed << ")\n";
        for (const auto& [stage, seconds] : report.stage_seconds)
            std::cerr << "promanim:   " << stage << ": " << format_seconds(seconds) << " s\n";
    }
    std::cout << "wrote " << output << " (" << format_seconds(report.audio_s) << " s, " << report.vowels << " vowels, "
              << report.clips << " clips, " << report.blinks << " blinks, " << report.channels << " channels, "
              << report.keys_after << " keys)\n";
    if (!vrma.empty()) std::cout << "wrote " << vrma << " (VRM animation, " << report.vrma_bytes << " bytes)\n";
}

void add_gltf_buffers_option(CLI::App& app, std::string& value) {
    app.add_option("--gltf-buffers", value, "for .gltf output: 'sidecar' .bin files (default) or 'embed' as data URIs")
        ->check(CLI::IsMember({"sidecar", "embed"}));
}

BufferStorage buffer_storage(const std::string& value) {
    return value == "embed" ? BufferStorage::Embedded : BufferStorage::Sidecar;
}

void add_output_choice_options(CLI::App& app, OutputChoiceOptions& options) {
    app.add_option("--animation-index", options.animation_index,
                   "where the baked animation goes: 'first' = animation 0, the rig's clips follow (default: the "
                   "profile's animation.index, first), 'last' = after the rig's clips")
        ->check(CLI::IsMember({"first", "last"}));
    app.add_flag("--no-source-clips", options.no_source_clips,
                 "leave the rig's own clips (and the data only they used) out of the output");
    app.add_flag("--no-textures", options.no_textures,
                 "leave textures, images and samplers out (small review files; geometry and morph targets stay)");
}

void add_vrma_option(CLI::App& app, std::string& path) {
    app.add_option("--vrma", path,
                   "also write the animation as a VRM animation (.vrma, VRMC_vrm_animation 1.0) that plays on any VRM "
                   "avatar; the rig must be a VRM (0.x or 1.0), else exit 4. -o out.vrma writes only that");
}

void add_threads_option(CLI::App& app, unsigned& threads) {
    app.add_option("--threads", threads,
                   "threads for this run's analysis, phone decoding and key reduction (default 0: every CPU this process may use; "
                   "the output is the same for any number)")
        ->check(CLI::Range(0u, 1024u));
}

OutputChoices output_choices(const OutputChoiceOptions& options) {
    OutputChoices choices;
    if (!options.animation_index.empty())
        choices.place = options.animation_index == "first" ? AnimationPlace::First : AnimationPlace::Last;
    if (options.no_source_clips) choices.keep_source_clips = false;
    choices.keep_textures = !options.no_textures;
    return choices;
}

void add_lipsync_options(CLI::App& app, LipSyncOptions& options) {
    app.add_option("--lipsync", options.source,
                   "lip-sync source: 'acoustic' (from the signal, any language) or 'phonetic' (phones recognised by "
                   "pocketsphinx, US English); default: the profile's lipsync.source, acoustic")
        ->check(CLI::IsMember({"acoustic", "phonetic"}));
    app.add_option("--transcript", options.transcript,
                   "UTF-8 text of what is said: its phones are aligned to the audio for the lip sync (source 'transcript')");
}

std::optional<LipSyncSource> lipsync_choice(const LipSyncOptions& options) {
    if (options.source.empty()) return std::nullopt;
    return options.source == "phonetic" ? LipSyncSource::Phonetic : LipSyncSource::Acoustic;
}

namespace {

struct AnimateOptions {
    std::string audio, rig, profile, output, buffers = "sidecar", tags_out, schedule_out, report, vrma;
    double fps = 0.0;
    std::uint64_t seed = 0;
    double max_audio = 0.0;
    RigLimits rig_limits;
    OutputChoiceOptions choices;
    bool quiet = false, verbose = false, report_media = false;
    unsigned threads = 0;
    LipSyncOptions lipsync;
    CLI::Option* fps_opt = nullptr;
    CLI::Option* seed_opt = nullptr;
    CLI::Option* max_audio_opt = nullptr;
};

int animate(const AnimateOptions& o) {
    std::vector<std::string> missing;
    if (o.audio.empty()) missing.emplace_back("the audio file (first argument)");
    if (o.rig.empty()) missing.emplace_back("--rig");
    if (o.profile.empty()) missing.emplace_back("--profile");
    if (o.output.empty()) missing.emplace_back("-o/--output");
    if (!missing.empty()) {
        std::string list;
        for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
        throw Error(ErrorKind::Usage, "missing " + list +
                                          "\nUsage: promanim speech.wav --rig char.glb --profile p.json -o out.glb (see --help)");
    }
    RunRequest request;
    request.audio = o.audio;
    request.rig = o.rig;
    request.profile = o.profile;
    request.output = o.output;
    request.rig_limits = o.rig_limits;
    if (o.fps_opt->count()) request.fps = o.fps;
    if (o.seed_opt->count()) request.seed = o.seed;
    if (o.max_audio_opt->count()) request.max_audio_s = o.max_audio;
    request.gltf_buffers = buffer_storage(o.buffers);
    request.choices = output_choices(o.choices);
    if (!o.tags_out.empty()) request.tags_out = o.tags_out;
    if (!o.schedule_out.empty()) request.schedule_out = o.schedule_out;
    if (!o.report.empty()) request.report_out = o.report;
    if (!o.vrma.empty()) request.vrma_out = o.vrma;
    if (o.report_media && o.report.empty())
        throw Error(ErrorKind::Usage, "--report-media makes the review page watchable: it needs --report PAGE.html");
    request.report_media = o.report_media;
    request.lipsync = lipsync_choice(o.lipsync);
    if (!o.lipsync.transcript.empty()) request.transcript = o.lipsync.transcript;
    request.verbose = o.verbose && !o.quiet;
    request.threads = o.threads;

    print_report(o.output, run_pipeline(request), o.quiet, o.verbose, o.vrma);
    return 0;
}

}  // namespace

Command add_animate_command(CLI::App& root) {
    auto o = std::make_shared<AnimateOptions>();
    root.add_option("audio", o->audio, "speech recording (any format libsndfile reads: WAV, FLAC, OGG, AIFF...)");
    root.add_option("--rig", o->rig, "rigged character: .glb, .gltf or .vrm");
    root.add_option("--profile", o->profile, "animation profile (JSON); see profiles/reference.json");
    root.add_option("-o,--output", o->output, "output file: .glb or .vrm (binary), .gltf (JSON) or .vrma (VRM animation)");
    o->fps_opt = root.add_option("--fps", o->fps, "bake rate in frames/s (default: the profile's animation.fps, 30)")
                     ->check(CLI::Range(1.0, 240.0));
    o->seed_opt = root.add_option("--seed", o->seed, "seed for blinks, gaze and clip choice (default: the profile's)");
    add_gltf_buffers_option(root, o->buffers);
    add_output_choice_options(root, o->choices);
    add_vrma_option(root, o->vrma);
    o->max_audio_opt = root.add_option("--max-audio-seconds", o->max_audio, "longest accepted audio (default 43200)")
                           ->check(CLI::Range(0.001, 86400.0));
    root.add_option("--max-rig-bytes", o->rig_limits.max_file_bytes, "largest accepted rig incl. buffers (default 2 GiB)");
    root.add_option("--max-nodes", o->rig_limits.max_nodes, "most nodes accepted in a rig (default 100000)");
    root.add_flag("--allow-links-outside-rig", o->rig_limits.allow_links_outside_folder,
                  "read buffers and images that symbolic links in the rig's folder lead outside it (refused by default)");
    add_lipsync_options(root, o->lipsync);
    add_threads_option(root, o->threads);
    root.add_option("--tags-out", o->tags_out, "also write the analysis (vowel stress tags) as JSON");
    root.add_option("--schedule-out", o->schedule_out, "also write the schedule as JSON, to edit and re-bake with `promanim bake`");
    root.add_option("--report", o->report, "also write a self-contained HTML review page of the analysis and schedule");
    root.add_flag("--report-media", o->report_media,
                  "make the review page watchable: embed the audio and the written model (play, seek, a 3D panel)");
    root.add_flag("-q,--quiet", o->quiet, "print nothing but errors");
    root.add_flag("-v,--verbose", o->verbose, "print warnings, key counts before/after reduction and stage timings");
    return {&root, [o] { return animate(*o); }};
}

}  // namespace promanim::cli
