// promanim init-profile --rig char.glb -o p.json: a starting profile mapped onto the rig, with notes
// for what could not be mapped. The profile is checked against the rig before it is written.
#include <iostream>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "promanim/error.hpp"
#include "promanim/gltf_writer.hpp"
#include "promanim/pipeline.hpp"
#include "promanim/profile.hpp"
#include "promanim/rig.hpp"
#include "promanim/rig_map.hpp"

namespace promanim::cli {

namespace {

struct InitProfileOptions {
    std::string rig, output;
    bool quiet = false;
    RigLimits limits;
};

int init_profile(const InitProfileOptions& o) {
    const std::filesystem::path rig_path(o.rig), out_path(o.output);
    check_output_path(out_path, {rig_path});
    const RigDocument doc = read_rig(rig_path, o.limits);
    const VrmInfo vrm = read_vrm_info(doc);
    const RigMap map = map_rig(doc.rig(), vrm);
    const std::string text = make_profile_json(doc.rig(), map, rig_path.filename().string());
    try {
        check_profile_against_rig(parse_profile(text, out_path.string()), doc.rig());
    } catch (const Error&) {
        std::throw_with_nested(Error(ErrorKind::Internal, "the generated profile does not fit the rig"));
    }
    write_file_atomically(out_path, text);
    if (!o.quiet) {
        std::size_t roles = 0, face = 0;
        for (int n : map.roles) roles += n >= 0;
        for (const FaceRole& f : map.face) face += !f.channels.empty();
        const auto notes = nlohmann::ordered_json::parse(text)["$notes"];
        for (const auto& n : notes) std::cerr << "promanim: note: " << n.get<std::string>() << "\n";
        std::cout << "wrote " << out_path.string() << " (" << roles << " of " << kRoleCount << " roles, " << face << " of "
                  << map.face.size() << " face controllers mapped, " << notes.size() << " notes)\n";
    }
    return 0;
}

}  // namespace

Command add_init_profile_command(CLI::App& root) {
    auto* app = root.add_subcommand("init-profile", "write a starting profile mapped onto a rig (docs/rigs.md)");
    auto o = std::make_shared<InitProfileOptions>();
    app->add_option("--rig", o->rig, "character (.glb, .gltf or .vrm)")->required();
    app->add_flag("--allow-links-outside-rig", o->limits.allow_links_outside_folder, "read buffers and images that symbolic links in the rig's folder lead outside it (refused by default)");
    app->add_option("-o,--output", o->output, "profile to write (JSON)")->required();
    app->add_flag("-q,--quiet", o->quiet, "print nothing but errors");
    return {app, [o] { return init_profile(*o); }};
}

}  // namespace promanim::cli
