// The whole command as one straight list of stage calls (like Rhubarb's rhubarbLib): decode ->
// analyse -> schedule -> bake -> reduce -> write. The CLI maps its options onto a RunRequest.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "promanim/gltf_writer.hpp"
#include "promanim/profile.hpp"
#include "promanim/rig.hpp"

namespace promanim {

// What the written file holds besides the baked animation; each unset field keeps the profile's value.
struct OutputChoices {
    std::optional<AnimationPlace> place;       // replaces animation.index (--animation-index)
    std::optional<bool> keep_source_clips;     // replaces animation.keep_rig_animations (--no-source-clips)
    bool keep_textures = true;                 // false: no textures, images or samplers (--no-textures)
};

struct RunRequest {
    std::filesystem::path audio;
    std::filesystem::path rig;
    std::filesystem::path profile;
    std::filesystem::path output;
    std::optional<double> fps;             // replaces animation.fps
    std::optional<std::uint64_t> seed;     // replaces animation.seed
    std::optional<double> max_audio_s;     // replaces decode.max_duration_s
    RigLimits rig_limits;
    BufferStorage gltf_buffers = BufferStorage::Sidecar;
    OutputChoices choices;
    std::optional<std::filesystem::path> tags_out;      // the analysis as JSON (docs/analysis.md)
    std::optional<std::filesystem::path> schedule_out;  // the schedule as JSON (docs/schedule.md)
    // A VRM animation (.vrma) beside the output; an output ending in .vrma is written as one instead of
    // a glTF. Either needs a VRM avatar as the rig (Error(Rig) otherwise, before any work is done).
    std::optional<std::filesystem::path> vrma_out;
    std::optional<std::filesystem::path> report_out;    // the HTML review page (docs/batch.md "Review page")
    bool report_media = false;  // the page embeds the audio and the written model to play (--report-media)
    std::optional<LipSyncSource> lipsync;               // replaces lipsync.source (--lipsync)
    std::optional<std::filesystem::path> transcript;    // what was said: the transcript lip sync (--transcript)
    // Threads this run may use (--threads): the analysis stages and the pocketsphinx decoders; 0 = every
    // CPU the process may run on. The output is the same for every count.
    unsigned threads = 0;
    bool verbose = false;                               // pocketsphinx's own log on stderr
};

// `promanim bake`: an (edited) schedule instead of audio.
struct BakeRequest {
    std::filesystem::path schedule;
    std::filesystem::path rig;
    std::filesystem::path profile;
    std::filesystem::path output;
    std::optional<double> fps;
    RigLimits rig_limits;
    BufferStorage gltf_buffers = BufferStorage::Sidecar;
    OutputChoices choices;
    std::optional<std::filesystem::path> vrma_out;  // as RunRequest::vrma_out
    unsigned threads = 0;                           // as RunRequest::threads (the key reduction)
};

struct RunReport {
    double audio_s = 0.0;
    double fps = 0.0;
    std::uint64_t seed = 0;
    std::size_t channels = 0;
    std::size_t keys_before = 0;
    std::size_t keys_after = 0;
    std::size_t blinks = 0;
    std::size_t vowels = 0;
    std::size_t clips = 0;
    std::size_t bytes_written = 0;
    std::size_t vrma_bytes = 0;  // the .vrma written, if any
    std::vector<std::string> warnings;
    std::vector<std::pair<std::string, double>> stage_seconds;  // in pipeline order
};

// Throws Error with the kind of the first thing that went wrong; writes nothing on failure.
RunReport run_pipeline(const RunRequest& request);

// Bakes a schedule file onto the rig. Schedule problems are Error(Profile) naming the file and path.
RunReport run_bake(const BakeRequest& request);

// Refuses an output that is one of the inputs (or that a side-car would overwrite), and an output
// folder that does not exist. Called before any work is done. Throws Error(Output).
void check_output_path(const std::filesystem::path& output, const std::vector<std::filesystem::path>& inputs);

}  // namespace promanim
