// Each subcommand lives in its own file and registers itself on the root CLI11 app; main() parses,
// runs the command that was chosen, and maps errors to exit codes.
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

namespace promanim::cli {

struct Command {
    CLI::App* app = nullptr;     // the subcommand (or the root app for the main command)
    std::function<int()> run;    // called after a successful parse when this command was chosen
};

// The main command, on the root app: promanim speech.wav --rig char.glb --profile p.json -o out.glb
Command add_animate_command(CLI::App& root);
// promanim reference-profile [--markdown]
Command add_reference_profile_command(CLI::App& root);

// Locale-independent seconds with millisecond precision for messages.
std::string format_seconds(double s);

}  // namespace promanim::cli
