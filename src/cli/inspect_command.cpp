// promanim inspect char.glb [--json]: what the rig offers and how init-profile would map it.
#include <iostream>

#include "cli/commands.hpp"
#include "promanim/rig.hpp"
#include "promanim/rig_map.hpp"

namespace promanim::cli {

namespace {

struct InspectOptions {
    std::string rig;
    bool json = false;
    RigLimits limits;
};

int inspect(const InspectOptions& o) {
    const RigDocument doc = read_rig(o.rig, o.limits);
    const VrmInfo vrm = read_vrm_info(doc);
    const RigMap map = map_rig(doc.rig(), vrm);
    std::cout << (o.json ? describe_rig_json(doc, vrm, map) : describe_rig_text(doc, vrm, map));
    return 0;
}

}  // namespace

Command add_inspect_command(CLI::App& root) {
    auto* app = root.add_subcommand(
        "inspect", "print a rig's joints, skins, meshes and morph targets, clips, conventions and role map");
    auto o = std::make_shared<InspectOptions>();
    app->add_option("rig", o->rig, "character (.glb, .gltf or .vrm)")->required();
    app->add_flag("--allow-links-outside-rig", o->limits.allow_links_outside_folder, "read buffers and images that symbolic links in the rig's folder lead outside it (refused by default)");
    app->add_flag("--json", o->json, "print the same as JSON");
    return {app, [o] { return inspect(*o); }};
}

}  // namespace promanim::cli
