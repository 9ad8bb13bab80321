// promanim's command line. Each command maps its options onto the library and calls it; no algorithm
// lives here. Only main catches errors: it prints the chain to stderr and exits with the code of the
// error's kind (README, "Exit codes").
#include <iostream>

#include "cli/commands.hpp"
#include "common/temp_files.hpp"
#include "promanim/error.hpp"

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

int run(int argc, char** argv) {
    CLI::App app{"promanim: bakes prominence-driven speech animation (head, body, arms, legs, brows, blinks, gaze, "
                 "lip sync) into a rigged glTF character.",
                 "promanim"};
    app.set_version_flag("--version", std::string("promanim ") + PROMANIM_VERSION);
    app.footer(
        "Exit codes: 0 ok, 2 usage, 3 audio, 4 rig, 5 profile, 6 output, 70 internal error.\n"
        "Example: promanim speech.wav --rig char.glb --profile p.json -o out.glb");

    std::vector<promanim::cli::Command> commands{
        promanim::cli::add_analyze_command(app),
        promanim::cli::add_bake_command(app),
        promanim::cli::add_batch_command(app),
        promanim::cli::add_reference_profile_command(app),
        promanim::cli::add_inspect_command(app),
        promanim::cli::add_init_profile_command(app),
    };
    const promanim::cli::Command animate = promanim::cli::add_animate_command(app);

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
    for (const auto& command : commands)
        if (command.app->parsed()) return command.run();
    return animate.run();
}

}  // namespace

int main(int argc, char** argv) {
    promanim::install_interrupt_cleanup();  // SIGINT/SIGTERM remove unfinished outputs (docs/security.md)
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
