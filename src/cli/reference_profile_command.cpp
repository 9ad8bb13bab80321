#include <iostream>

#include "cli/commands.hpp"
#include "promanim/profile.hpp"

namespace promanim::cli {

Command add_reference_profile_command(CLI::App& root) {
    auto* app = root.add_subcommand("reference-profile", "print the reference profile (every key with its default)");
    auto markdown = std::make_shared<bool>(false);
    app->add_flag("--markdown", *markdown, "print the key table as Markdown instead (docs/profile.md)");
    return {app, [markdown] {
                std::cout << (*markdown ? reference_profile_markdown() : reference_profile_json());
                return 0;
            }};
}

}  // namespace promanim::cli
