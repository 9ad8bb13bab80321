// promanim bake --schedule s.json --rig char.glb --profile p.json -o out.glb
// Re-bakes a schedule written by --schedule-out, after an animator adjusted it.
#include "cli/commands.hpp"
#include "promanim/pipeline.hpp"

namespace promanim::cli {

namespace {

struct BakeOptions {
    std::string schedule, rig, profile, output, buffers = "sidecar", vrma;
    double fps = 0.0;
    OutputChoiceOptions choices;
    bool quiet = false, verbose = false, allow_links_outside_rig = false;
    unsigned threads = 0;
    CLI::Option* fps_opt = nullptr;
};

}  // namespace

Command add_bake_command(CLI::App& root) {
    auto* app = root.add_subcommand("bake", "bake an (edited) schedule from --schedule-out onto the rig");
    auto o = std::make_shared<BakeOptions>();
    app->add_option("--schedule", o->schedule, "schedule JSON (docs/schedule.md)")->required();
    app->add_option("--rig", o->rig, "rigged character: .glb, .gltf or .vrm")->required();
    app->add_option("--profile", o->profile, "the profile the schedule was made with (controllers, bake tolerances)")
        ->required();
    app->add_option("-o,--output", o->output, "output file: .glb, .vrm, .gltf or .vrma (VRM animation)")->required();
    o->fps_opt = app->add_option("--fps", o->fps, "bake rate in frames/s (default: the profile's)")->check(CLI::Range(1.0, 240.0));
    add_gltf_buffers_option(*app, o->buffers);
    add_output_choice_options(*app, o->choices);
    add_vrma_option(*app, o->vrma);
    add_threads_option(*app, o->threads);
    app->add_flag("--allow-links-outside-rig", o->allow_links_outside_rig, "read buffers and images that symbolic links in the rig's folder lead outside it (refused by default)");
    app->add_flag("-q,--quiet", o->quiet, "print nothing but errors");
    app->add_flag("-v,--verbose", o->verbose, "print warnings, key counts and timings");
    return {app, [o] {
                BakeRequest request;
                request.schedule = o->schedule;
                request.rig = o->rig;
                request.profile = o->profile;
                request.output = o->output;
                if (o->fps_opt->count()) request.fps = o->fps;
                request.gltf_buffers = buffer_storage(o->buffers);
                request.choices = output_choices(o->choices);
                request.rig_limits.allow_links_outside_folder = o->allow_links_outside_rig;
                if (!o->vrma.empty()) request.vrma_out = o->vrma;
                request.threads = o->threads;
                print_report(o->output, run_bake(request), o->quiet, o->verbose, o->vrma);
                return 0;
            }};
}

}  // namespace promanim::cli
