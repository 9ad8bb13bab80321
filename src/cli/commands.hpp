// Each subcommand lives in its own file and registers itself on the root CLI11 app; main() parses,
// runs the command that was chosen, and maps errors to exit codes.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "promanim/pipeline.hpp"

namespace promanim::cli {

struct Command {
    CLI::App* app = nullptr;     // the subcommand (or the root app for the main command)
    std::function<int()> run;    // called after a successful parse when this command was chosen
};

// The main command, on the root app: promanim speech.wav --rig char.glb --profile p.json -o out.glb
Command add_animate_command(CLI::App& root);
// promanim analyze speech.wav -o tags.json [--format csv,textgrid,audacity]
Command add_analyze_command(CLI::App& root);
// promanim reference-profile [--markdown]
Command add_reference_profile_command(CLI::App& root);

// promanim inspect char.glb [--json]
Command add_inspect_command(CLI::App& root);
// promanim init-profile --rig char.glb -o p.json
Command add_init_profile_command(CLI::App& root);

// promanim bake --schedule s.json --rig char.glb --profile p.json -o out.glb
Command add_bake_command(CLI::App& root);

// promanim batch jobs.csv|jobs.jsonl | a.wav b.wav ... --rig char.glb --profile p.json -o out/ (docs/batch.md)
Command add_batch_command(CLI::App& root);

// Warnings, the verbose key counts and timings, and the one-line summary of a finished run.
// `vrma`: the VRM animation written beside the output (--vrma), or empty.
void print_report(const std::string& output, const RunReport& report, bool quiet, bool verbose,
                  const std::string& vrma = {});

// --gltf-buffers sidecar|embed, shared by the commands that write glTF; the string is read back with
// buffer_storage() after parsing.
void add_gltf_buffers_option(CLI::App& app, std::string& value);
BufferStorage buffer_storage(const std::string& value);

// --animation-index first|last, --no-source-clips, --no-textures, shared by the commands that write
// glTF; read back with output_choices() after parsing.
struct OutputChoiceOptions {
    std::string animation_index;
    bool no_source_clips = false;
    bool no_textures = false;
};
void add_output_choice_options(CLI::App& app, OutputChoiceOptions& options);
OutputChoices output_choices(const OutputChoiceOptions& options);
// --vrma FILE (the main command and bake; batch writes one output per job).
void add_vrma_option(CLI::App& app, std::string& path);

// --lipsync acoustic|phonetic and --transcript FILE, shared by animate and analyze; read back with
// lipsync_choice() after parsing.
struct LipSyncOptions {
    std::string source;
    std::string transcript;
};
void add_lipsync_options(CLI::App& app, LipSyncOptions& options);
std::optional<LipSyncSource> lipsync_choice(const LipSyncOptions& options);

// --threads N (animate, analyze, bake): threads one run may use; 0, the default, is every CPU the process may
// run on (taskset and cpusets count). The output is the same for every N.
void add_threads_option(CLI::App& app, unsigned& threads);

// Locale-independent seconds with millisecond precision for messages.
std::string format_seconds(double s);

}  // namespace promanim::cli
