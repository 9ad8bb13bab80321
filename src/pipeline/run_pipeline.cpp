#include "promanim/pipeline.hpp"

#include <unistd.h>

#include <chrono>

#include "promanim/analysis.hpp"
#include "promanim/audio.hpp"
#include "promanim/bake.hpp"
#include "promanim/error.hpp"
#include "promanim/profile.hpp"
#include "promanim/schedule.hpp"

namespace promanim {

namespace {

bool same_file(const std::filesystem::path& a, const std::filesystem::path& b) {
    std::error_code ec;
    if (std::filesystem::exists(a, ec) && std::filesystem::exists(b, ec))
        return std::filesystem::equivalent(a, b, ec);
    return std::filesystem::weakly_canonical(a, ec) == std::filesystem::weakly_canonical(b, ec);
}

void check_invariants(const std::vector<std::string>& problems, const std::string& what) {
    if (problems.empty()) return;
    std::string message = what + " failed its invariant check:";
    for (const std::string& p : problems) message += "\n  " + p;
    throw Error(ErrorKind::Internal, message);
}

class StageClock {
public:
    explicit StageClock(RunReport& report) : report_(report), last_(std::chrono::steady_clock::now()) {}
    void lap(const char* stage) {
        const auto now = std::chrono::steady_clock::now();
        report_.stage_seconds.emplace_back(stage, std::chrono::duration<double>(now - last_).count());
        last_ = now;
    }

private:
    RunReport& report_;
    std::chrono::steady_clock::time_point last_;
};

}  // namespace

void check_output_path(const std::filesystem::path& output, const std::vector<std::filesystem::path>& inputs) {
    for (const std::filesystem::path& input : inputs)
        if (same_file(output, input))
            throw Error(ErrorKind::Output, output.string() + ": the output is one of the inputs (" + input.string() +
                                               "); promanim never overwrites an input, choose another -o");
    std::filesystem::path folder = output.parent_path();
    if (folder.empty()) folder = ".";
    std::error_code ec;
    if (!std::filesystem::is_directory(folder, ec))
        throw Error(ErrorKind::Output, output.string() + ": output folder " + folder.string() + " does not exist");
    if (::access(folder.c_str(), W_OK) != 0)
        throw Error(ErrorKind::Output, output.string() + ": output folder " + folder.string() + " is not writable");
    if (std::filesystem::is_directory(output, ec))
        throw Error(ErrorKind::Output, output.string() + ": is a directory; -o needs a file name ending in .glb, .gltf or .vrm");
}

RunReport run_pipeline(const RunRequest& request) {
    RunReport report;
    StageClock clock(report);
    const std::vector<std::filesystem::path> inputs{request.audio, request.rig, request.profile};
    check_output_path(request.output, inputs);
    if (request.output.extension() == ".gltf" && request.gltf_buffers == BufferStorage::Sidecar)
        check_output_path(request.output.parent_path() / (request.output.stem().string() + ".bin"), inputs);

    Profile profile = load_profile(request.profile);
    if (request.fps) profile.animation.fps = *request.fps;
    if (request.seed) profile.animation.seed = *request.seed;
    if (request.max_audio_s) profile.decode.max_duration_s = *request.max_audio_s;
    report.fps = profile.animation.fps;
    report.seed = profile.animation.seed;

    const RigDocument rig = read_rig(request.rig, request.rig_limits);
    report.warnings = rig.rig().warnings;
    check_profile_against_rig(profile, rig.rig());
    if (!profile.controllers.jaw.driven())
        report.warnings.push_back("the profile drives no jaw (controllers.jaw is null): no lip sync");
    if (!profile.controllers.blink_left.driven() && !profile.controllers.blink_right.driven())
        report.warnings.push_back("the profile drives no eyelids (controllers.blink_left/right are null): no blinks");
    clock.lap("read profile and rig");

    const Audio audio = decode_audio(request.audio, profile.decode);
    report.audio_s = audio.duration_s();
    clock.lap("decode");

    const SpeechAnalysis analysis = analyse_speech(audio, profile.analysis);
    clock.lap("analyse");

    const Schedule schedule = schedule_behaviour(analysis, profile, profile.animation.seed);
    check_invariants(validate(schedule), "the schedule");
    report.blinks = schedule.blinks.size();
    clock.lap("schedule");

    Tracks tracks = bake(schedule, rig.rig(), profile, profile.animation.fps);
    check_invariants(validate(tracks), "the baked tracks");
    const ReduceStats reduced = reduce_keys(tracks, profile.bake);
    check_invariants(validate(tracks), "the reduced tracks");
    report.keys_before = reduced.keys_before;
    report.keys_after = reduced.keys_after;
    clock.lap("bake");

    WriteOptions options;
    options.animation_name = profile.animation.name;
    options.keep_rig_animations = profile.animation.keep_rig_animations;
    options.gltf_buffers = request.gltf_buffers;
    const WriteStats written = write_animated_gltf(rig, tracks, options, request.output);
    report.channels = written.channels;
    report.bytes_written = written.bytes_written;
    if (written.channels == 0)
        report.warnings.push_back("nothing was animated: the output has no promanim animation");
    clock.lap("write");
    return report;
}

}  // namespace promanim
