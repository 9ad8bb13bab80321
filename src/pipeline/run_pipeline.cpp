#include "promanim/pipeline.hpp"

#include <unistd.h>

#include <chrono>

#include "promanim/analysis.hpp"
#include "promanim/audio.hpp"
#include "promanim/bake.hpp"
#include "promanim/error.hpp"
#include "promanim/motion.hpp"
#include "promanim/phones.hpp"
#include "promanim/profile.hpp"
#include "promanim/report.hpp"
#include "promanim/rig_map.hpp"
#include "promanim/schedule.hpp"
#include "promanim/vrma.hpp"
#include "common/parallel.hpp"
#include "common/test_hooks.hpp"
#include "profile/json_reader.hpp"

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
        test_stop_point(stage);  // tests only (common/test_hooks.hpp); not counted in the next stage
        last_ = std::chrono::steady_clock::now();
    }

private:
    RunReport& report_;
    std::chrono::steady_clock::time_point last_;
};

// What the profile asks for that this rig and profile cannot show, each named (no silent fallbacks).
std::vector<std::string> unmet_behaviours(const Profile& p, const Rig& rig) {
    std::vector<std::string> out;
    const Controllers& c = p.controllers;
    if (p.lipsync.enabled && !driven(c.jaw)) out.push_back("no lip sync: controllers.jaw is null");
    if (p.blinks.enabled && !driven(c.blink_left) && !driven(c.blink_right))
        out.push_back("no blinks: controllers.blink_left and blink_right are null");
    if (p.brows.enabled && !driven(c.brow_raise)) out.push_back("no eyebrow raises: controllers.brow_raise is null");
    if (p.mouth.enabled && !driven(c.mouth_shape) && !driven(c.viseme_U))
        out.push_back("no mouth shapes: controllers.mouth_shape (or the viseme_* set) is null");
    if (p.gaze.enabled && p.gaze.eyes.empty() && !driven(c.look_left) && !driven(c.look_right) && !driven(c.look_up) &&
        !driven(c.look_down))
        out.push_back("no gaze: gaze.eyes is empty and controllers.look_* are null");
    for (const CharacterSetInfo& info : character_sets()) {
        const ClipSetParams* set = &(p.gestures.*info.params);
        const std::string name = info.name;
        if (!set->enabled) continue;
        const bool procedural = set == &p.gestures.head && !p.gestures.procedural_head.node.empty();
        if (set->clips.empty() && !procedural) out.push_back("no " + name + " gestures: gestures." + name + ".clips is empty");
        for (const std::string& clip : set->clips) {
            const int i = rig.find_clip(clip);
            if (i >= 0 && rig.clips[static_cast<std::size_t>(i)].unavailable_reason)
                out.push_back("gestures." + name + ": clip \"" + clip + "\" is skipped: " +
                              *rig.clips[static_cast<std::size_t>(i)].unavailable_reason);
        }
    }
    return out;
}

// What a run animates with beyond the profile: for a humanoid, the base layer and the gesture library
// (pure functions of the rig, its role map and the profile), joined to a working copy of the rig view
// and to the effective gesture parameters. The written file is the untouched source document.
struct Scene {
    Rig rig;
    Profile profile;  // the loaded profile with each set's clip list after its library choice
    BaseLayer base;
    std::vector<std::string> warnings;
};

Scene make_scene(const RigDocument& doc, const Profile& profile) {
    const Rig& source = doc.rig();
    const RigMap map = map_rig(source, read_vrm_info(doc));
    Scene scene{source, profile, make_base_layer(source, map, profile.base, profile.gaze.forward), {}};
    const GestureLibrary library = make_gesture_library(source, map, scene.base, profile.gestures.library, profile.gaze.forward);
    scene.profile.gestures = with_library(profile.gestures, library, source);
    // Procedural head clips on a named joint, for a rig that is not a humanoid and has no head clips.
    const GestureLibrary head = make_procedural_head(source, scene.profile.gestures, profile.gaze.forward);
    scene.profile.gestures = with_library(scene.profile.gestures, head, source);
    scene.warnings = scene.base.notes;
    scene.warnings.insert(scene.warnings.end(), library.notes.begin(), library.notes.end());
    if (!head.clips.empty())
        scene.warnings.push_back("no head clips: procedural nods, tilts and turns on \"" +
                                 profile.gestures.procedural_head.node + "\" stand in");
    // The one working copy of the rig view: the generated clips beside the rig's own, so the scheduler
    // and the baker find them by name. The written file is the untouched source document.
    for (const GestureLibrary* generated : {&library, &head})
        scene.rig.clips.insert(scene.rig.clips.end(), generated->clips.begin(), generated->clips.end());
    return scene;
}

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

namespace {

Profile load_profile_with(const std::filesystem::path& path, std::optional<double> fps) {
    Profile profile = load_profile(path);
    if (fps) profile.animation.fps = *fps;
    return profile;
}

// Where a run writes: the glTF (unless -o names a .vrma) and the VRM animation (when asked for), and the
// avatar's VRM data for the latter (checked before any work is done).
struct Outputs {
    std::optional<std::filesystem::path> gltf;
    std::optional<std::filesystem::path> vrma;
    VrmInfo vrm;
};

Outputs plan_outputs(const std::filesystem::path& output, const std::optional<std::filesystem::path>& vrma_out) {
    Outputs out;
    if (is_vrma_path(output)) out.vrma = output;
    else out.gltf = output;
    if (vrma_out) {
        if (out.vrma)
            throw Error(ErrorKind::Usage, vrma_out->string() + ": --vrma is given with an -o that is already a .vrma (" +
                                              output.string() + "); give one of them");
        if (!is_vrma_path(*vrma_out))
            throw Error(ErrorKind::Usage, vrma_out->string() + ": --vrma needs a file name ending in .vrma");
        if (*vrma_out == output) throw Error(ErrorKind::Usage, vrma_out->string() + ": the same path is given for two outputs");
        out.vrma = vrma_out;
    }
    return out;
}

// The stages after scheduling, shared by the main command and `bake`.
void bake_and_write(const Schedule& schedule, const RigDocument& rig, const Scene& scene, const Outputs& outputs,
                    BufferStorage buffers, const OutputChoices& choices, unsigned threads, RunReport& report,
                    StageClock& clock) {
    const Profile& profile = scene.profile;
    check_invariants(validate(schedule), "the schedule");
    report.blinks = schedule.blinks.size();
    report.clips = schedule.clips.size();
    Tracks tracks = bake(schedule, scene.rig, bake_params(profile), scene.base);
    check_invariants(validate(tracks), "the baked tracks");
    // The VRM animation is retargeted from every baked frame, not from the reduced keys.
    std::optional<Tracks> per_frame;
    if (outputs.vrma) per_frame = tracks;
    const ReduceStats reduced = reduce_keys(tracks, profile.bake, threads);
    check_invariants(validate(tracks), "the reduced tracks");
    report.keys_before = reduced.keys_before;
    report.keys_after = reduced.keys_after;
    clock.lap("bake");

    if (outputs.gltf) {
        WriteOptions options;
        options.animation_name = profile.animation.name;
        options.place = choices.place.value_or(profile.animation.first ? AnimationPlace::First : AnimationPlace::Last);
        options.keep_rig_animations = choices.keep_source_clips.value_or(profile.animation.keep_rig_animations);
        options.keep_textures = choices.keep_textures;
        options.gltf_buffers = buffers;
        const WriteStats written = write_animated_gltf(rig, tracks, options, *outputs.gltf);
        for (const std::string& w : written.warnings) report.warnings.push_back(w);
        report.channels = written.channels;
        report.bytes_written = written.bytes_written;
        if (written.channels == 0) report.warnings.push_back("nothing was animated: the output has no promanim animation");
    }
    if (outputs.vrma) {
        const FaceCurves face = bake_face_curves(schedule, profile.controllers, profile.animation.fps);
        const VrmaStats written = write_vrma(rig, outputs.vrm, *per_frame, face, profile, *outputs.vrma);
        report.vrma_bytes = written.bytes_written;
        if (!outputs.gltf) {
            // -o out.vrma: the counts printed are the VRM animation's.
            report.channels = written.bones + written.expressions + 1;
            report.keys_after = written.keys;
            report.bytes_written = written.bytes_written;
        }
    }
    clock.lap("write");
}

void check_outputs(const Outputs& outputs, BufferStorage buffers, const std::vector<std::filesystem::path>& inputs) {
    if (outputs.vrma) check_output_path(*outputs.vrma, inputs);
    if (!outputs.gltf) return;
    const std::filesystem::path& output = *outputs.gltf;
    check_output_path(output, inputs);
    if (output.extension() == ".gltf" && buffers == BufferStorage::Sidecar)
        check_output_path(output.parent_path() / (output.stem().string() + ".bin"), inputs);
}

}  // namespace

RunReport run_pipeline(const RunRequest& request) {
    RunReport report;
    StageClock clock(report);
    std::vector<std::filesystem::path> inputs{request.audio, request.rig, request.profile};
    if (request.transcript) inputs.push_back(*request.transcript);
    Outputs outputs = plan_outputs(request.output, request.vrma_out);
    check_outputs(outputs, request.gltf_buffers, inputs);
    for (const auto* extra : {&request.tags_out, &request.schedule_out, &request.report_out})
        if (*extra) {
            check_output_path(**extra, inputs);
            if (**extra == request.output || (request.vrma_out && **extra == *request.vrma_out))
                throw Error(ErrorKind::Usage, (*extra)->string() + ": the same path is given for two outputs");
        }

    Profile profile = load_profile_with(request.profile, request.fps);
    if (request.seed) profile.animation.seed = *request.seed;
    if (request.max_audio_s) profile.decode.max_duration_s = *request.max_audio_s;
    report.fps = profile.animation.fps;
    report.seed = profile.animation.seed;
    // The lip-sync source and its inputs are checked before any work: a bad transcript or missing
    // models fail in milliseconds, with no output.
    profile.lipsync.source = resolve_lipsync_source(profile.lipsync.source, request.lipsync, request.transcript.has_value());
    const std::string transcript = request.transcript ? read_transcript(*request.transcript) : std::string();
    if (profile.lipsync.source == LipSyncSource::Phonetic || profile.lipsync.source == LipSyncSource::Transcript)
        find_phone_models();

    const RigDocument rig = read_rig(request.rig, request.rig_limits);
    report.warnings = rig.rig().warnings;
    if (outputs.vrma) outputs.vrm = require_vrm_avatar(rig);
    check_profile_against_rig(profile, rig.rig());
    const Scene scene = make_scene(rig, profile);
    for (const std::string& w : scene.warnings) report.warnings.push_back(w);
    for (const std::string& w : unmet_behaviours(scene.profile, scene.rig)) report.warnings.push_back(w);
    clock.lap("read profile and rig");

    const unsigned threads = resolve_threads(request.threads);
    const Audio audio = decode_audio(request.audio, profile.decode, threads);
    report.audio_s = audio.duration_s();
    for (const std::string& w : audio.warnings) report.warnings.push_back(w);
    clock.lap("decode");

    // The onsets' F2 is read by the lip sync alone (its formant-transition cue).
    const bool lip_sync = profile.lipsync.enabled && driven(profile.controllers.jaw);
    AnalysisParams analysis_params = profile.analysis;
    analysis_params.formants.onset_f2 = lip_sync && needs_onset_f2(profile.lipsync);
    SpeechAnalysis analysis = analyse_speech(audio, analysis_params, threads);
    report.vowels = analysis.vowels.size();
    for (const std::string& w : analysis.warnings) report.warnings.push_back(w);
    clock.lap("analyse");

    if (lip_sync) {
        analysis.phones = timed_phones(audio, analysis, profile.lipsync, transcript,
                                       {threads, request.verbose}, report.warnings);
        clock.lap("phones");
    }

    const Schedule schedule = schedule_behaviour(analysis, scene.rig, scheduler_params(scene.profile), profile.animation.seed);
    clock.lap("schedule");

    bake_and_write(schedule, rig, scene, outputs, request.gltf_buffers, request.choices, threads, report, clock);
    if (request.tags_out)
        write_file_atomically(*request.tags_out, export_tags(analysis, TagFormat::Json, request.audio.filename().string(), threads));
    if (request.schedule_out) write_file_atomically(*request.schedule_out, schedule_to_json(schedule));
    if (request.report_out) {
        ReportInfo info{request.output.filename().string(), request.audio.filename().string(),
                        request.rig.filename().string(), request.profile.filename().string(),
                        profile.animation.fps, profile.animation.seed, std::nullopt};
        if (request.report_media) {
            // The page plays the file as written, read back (a .gltf with its buffers inlined).
            info.model = read_report_model(request.output);
            info.model->animation_name = profile.animation.name;
            const glm::vec3 forward = profile.gaze.forward;
            info.model->forward = {forward.x, forward.y, forward.z};
        }
        write_file_atomically(*request.report_out, render_report(audio, analysis, schedule, info));
    }
    return report;
}

RunReport run_bake(const BakeRequest& request) {
    RunReport report;
    StageClock clock(report);
    Outputs outputs = plan_outputs(request.output, request.vrma_out);
    check_outputs(outputs, request.gltf_buffers, {request.schedule, request.rig, request.profile});
    Profile profile = load_profile_with(request.profile, request.fps);
    report.fps = profile.animation.fps;
    report.seed = profile.animation.seed;
    const RigDocument rig = read_rig(request.rig, request.rig_limits);
    report.warnings = rig.rig().warnings;
    if (outputs.vrma) outputs.vrm = require_vrm_avatar(rig);
    check_profile_against_rig(profile, rig.rig());
    const Scene scene = make_scene(rig, profile);
    const std::string name = request.schedule.string();
    const Schedule schedule = schedule_from_json(read_text_file(request.schedule, ErrorKind::Profile, "schedule"), name);
    // An edited schedule is user input: its problems are the user's to fix, not internal errors.
    if (const auto problems = validate(schedule); !problems.empty()) {
        std::string message = name + ": the schedule is not consistent:";
        for (const std::string& p : problems) message += "\n  " + p;
        throw Error(ErrorKind::Profile, message);
    }
    for (const ClipEvent& c : schedule.clips)
        if (scene.rig.find_clip(c.clip) < 0)
            throw Error(ErrorKind::Profile, name + ": clip \"" + c.clip + "\" is not in rig " + request.rig.string());
    report.audio_s = schedule.duration_s;
    clock.lap("read");
    bake_and_write(schedule, rig, scene, outputs, request.gltf_buffers, request.choices, resolve_threads(request.threads),
                   report, clock);
    return report;
}

}  // namespace promanim
