// promanim analyze speech.wav -o tags.json [--format csv,textgrid,audacity,rhubarb] [--profile p.json]
// Writes the stress-tagging framework (section 2.1) in the formats speech people open, and the lip
// sync as Rhubarb Lip Sync's mouth cues.
#include <algorithm>
#include <iostream>

#include "cli/commands.hpp"
#include "common/parallel.hpp"
#include "promanim/analysis.hpp"
#include "promanim/audio.hpp"
#include "promanim/error.hpp"
#include "promanim/gltf_writer.hpp"
#include "promanim/phones.hpp"
#include "promanim/pipeline.hpp"
#include "promanim/profile.hpp"
#include "promanim/schedule.hpp"

namespace promanim::cli {

namespace {

struct AnalyzeOptions {
    std::string audio, output, profile;
    std::vector<std::string> formats;
    LipSyncOptions lipsync;
    bool quiet = false, verbose = false;
    unsigned threads = 0;
};

struct FormatInfo {
    const char* name;
    TagFormat format;
    const char* extension;
};

constexpr FormatInfo kFormats[] = {
    {"json", TagFormat::Json, ".json"},
    {"csv", TagFormat::Csv, ".csv"},
    {"textgrid", TagFormat::TextGrid, ".TextGrid"},
    {"audacity", TagFormat::Audacity, ".labels.txt"},
};

int analyze(const AnalyzeOptions& o) {
    const std::filesystem::path audio_path(o.audio);
    const std::filesystem::path json_path(o.output);
    std::vector<std::pair<std::filesystem::path, TagFormat>> outputs{{json_path, TagFormat::Json}};
    for (const std::string& f : o.formats)
        for (const FormatInfo& info : kFormats)
            if (f == info.name && info.format != TagFormat::Json)
                outputs.emplace_back(json_path.parent_path() / (json_path.stem().string() + info.extension), info.format);

    // Rhubarb's two formats, NAME.rhubarb.json and NAME.rhubarb.tsv beside the tags.
    const bool rhubarb = std::find(o.formats.begin(), o.formats.end(), "rhubarb") != o.formats.end();
    const std::filesystem::path rhubarb_json_path = json_path.parent_path() / (json_path.stem().string() + ".rhubarb.json");
    const std::filesystem::path rhubarb_tsv_path = json_path.parent_path() / (json_path.stem().string() + ".rhubarb.tsv");

    std::vector<std::filesystem::path> inputs{audio_path};
    if (!o.profile.empty()) inputs.emplace_back(o.profile);
    if (!o.lipsync.transcript.empty()) inputs.emplace_back(o.lipsync.transcript);
    for (const auto& out : outputs) check_output_path(out.first, inputs);
    if (rhubarb) {
        check_output_path(rhubarb_json_path, inputs);
        check_output_path(rhubarb_tsv_path, inputs);
    }

    Profile profile = o.profile.empty() ? Profile{} : load_profile(o.profile);
    profile.lipsync.source = resolve_lipsync_source(profile.lipsync.source, lipsync_choice(o.lipsync), !o.lipsync.transcript.empty());
    const std::string transcript = o.lipsync.transcript.empty() ? std::string() : read_transcript(o.lipsync.transcript);
    const bool phones = profile.lipsync.source == LipSyncSource::Phonetic || profile.lipsync.source == LipSyncSource::Transcript;
    if (phones) find_phone_models();
    const unsigned threads = resolve_threads(o.threads);
    const Audio audio = decode_audio(audio_path, profile.decode, threads);
    // The onsets' F2 is read by the lip sync alone, which only Rhubarb's cues need here.
    profile.analysis.formants.onset_f2 = rhubarb && needs_onset_f2(profile.lipsync);
    SpeechAnalysis analysis = analyse_speech(audio, profile.analysis, threads);
    std::vector<std::string> phone_warnings;
    // The tags carry the phones (docs/analysis.md), so they are found whether or not Rhubarb's cues are asked for.
    if (phones) analysis.phones = timed_phones(audio, analysis, profile.lipsync, transcript, {threads, o.verbose}, phone_warnings);
    for (const auto& [path, format] : outputs)
        write_file_atomically(path, export_tags(analysis, format, audio_path.filename().string(), threads));
    if (rhubarb) {
        const std::vector<MouthCue> cues = rhubarb_cues(analysis, schedule_lipsync(analysis, profile.lipsync));
        write_file_atomically(rhubarb_json_path, rhubarb_json(cues, analysis.duration_s, audio_path.filename().string()));
        write_file_atomically(rhubarb_tsv_path, rhubarb_tsv(cues, analysis.duration_s));
    }
    if (!o.quiet) {
        for (const std::string& w : audio.warnings) std::cerr << "promanim: warning: " << w << "\n";
        for (const std::string& w : analysis.warnings) std::cerr << "promanim: warning: " << w << "\n";
        for (const std::string& w : phone_warnings) std::cerr << "promanim: warning: " << w << "\n";
        std::size_t level3 = 0;
        for (const Vowel& v : analysis.vowels) level3 += v.prominence == 3;
        std::cout << "wrote " << json_path.string() << " (" << analysis.vowels.size() << " vowels, " << level3
                  << " at level 3, " << analysis.tone_units.size() << " tone units, " << analysis.locution_groups.size()
                  << " locution groups)\n";
        for (std::size_t i = 1; i < outputs.size(); ++i) std::cout << "wrote " << outputs[i].first.string() << "\n";
        if (rhubarb) std::cout << "wrote " << rhubarb_json_path.string() << "\nwrote " << rhubarb_tsv_path.string() << "\n";
    }
    return 0;
}

}  // namespace

Command add_analyze_command(CLI::App& root) {
    auto* app = root.add_subcommand("analyze", "write the vowel stress tags (section 2.1) of a speech file");
    auto o = std::make_shared<AnalyzeOptions>();
    app->add_option("audio", o->audio, "speech recording")->required();
    app->add_option("-o,--output", o->output, "tags as JSON (schema in docs/analysis.md)")->required();
    app->add_option("--format", o->formats,
                    "also write csv, textgrid (Praat), audacity (label track) and/or rhubarb (Rhubarb Lip Sync mouth cues: "
                    "NAME.rhubarb.json and NAME.rhubarb.tsv) beside the JSON, e.g. --format csv,textgrid")
        ->delimiter(',')
        ->check(CLI::IsMember({"json", "csv", "textgrid", "audacity", "rhubarb"}));
    app->add_option("--profile", o->profile, "profile whose decode.*, analysis.* and lipsync.* keys to use (default: defaults)");
    add_lipsync_options(*app, o->lipsync);
    add_threads_option(*app, o->threads);
    app->add_flag("-q,--quiet", o->quiet, "print nothing but errors");
    app->add_flag("-v,--verbose", o->verbose, "also print pocketsphinx's log (phonetic and transcript lip sync)");
    return {app, [o] { return analyze(*o); }};
}

}  // namespace promanim::cli
