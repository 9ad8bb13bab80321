// The review page (`--report out.html`): one self-contained HTML file (inline SVG, CSS and a little
// JS, nothing fetched) that shows what promanim heard and what it scheduled, lane by lane, on one
// time axis: waveform, intensity and pitch, vowels coloured by prominence level (the paper's
// Figure 1), tone units, then head, body, arms, legs, brows, blinks, gaze, mouth and the jaw curve.
// The watchable page (`--report-media`) also embeds the audio and the written model: play/pause, a
// playhead across the lanes, click-to-seek, and a three.js panel playing the baked animation in step
// with the audio (docs/batch.md "Review page").
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "promanim/analysis.hpp"
#include "promanim/audio.hpp"
#include "promanim/schedule.hpp"

namespace promanim {

// The model the watchable page's 3D panel plays: the written output as the page embeds it.
struct ReportModel {
    std::string name;             // the output's file name
    std::string bytes;            // binary glTF (.glb, .vrm) or glTF JSON with every buffer inlined
    std::string animation_name;   // the baked animation to play (the profile's animation.name)
    std::array<double, 3> forward{0.0, 0.0, 1.0};  // the character's facing (gaze.forward): the cameras face it
};

struct ReportInfo {
    std::string title;         // usually the output file name
    std::string audio_name;    // shown in the header
    std::string rig_name;
    std::string profile_name;
    double fps = 0.0;
    std::uint64_t seed = 0;
    // Set: the watchable page, with the audio (from render_report's `audio`) and this model embedded.
    // Unset: the lane-only page (the default, also for batches), which embeds neither.
    std::optional<ReportModel> model;
};

// Deterministic (same inputs, same bytes) and locale-independent. Each vowel is exactly one element
// of class "vowel-mark" with data-level="0".."3"; each clip one "clip-mark" with data-set. The
// watchable page adds an <audio id="audio"> with a data: URI, a #playhead line and the #viewer panel.
std::string render_report(const Audio& audio, const SpeechAnalysis& analysis, const Schedule& schedule,
                          const ReportInfo& info);

// The embedded speech: mono Ogg Vorbis at the analysis rate, at most kReportAudioMaxRateHz, written
// by libsndfile at VBR quality kReportVorbisQuality (the lowest: about 18 kbit/s for 16 kHz speech,
// 135 KB a minute). Same samples, same bytes. Throws Error(Output) when libsndfile cannot encode.
inline constexpr int kReportAudioMaxRateHz = 22050;
inline constexpr double kReportVorbisQuality = 0.0;
std::string encode_report_audio(const Audio& audio);

// Reads the written output back for the page (the exact bytes of a .glb/.vrm; a .gltf with its
// side-car buffers inlined as data URIs). Throws Error(Output) when it cannot be read.
ReportModel read_report_model(const std::filesystem::path& output);

// Standard base64 (RFC 4648, with padding).
std::string base64(std::string_view bytes);

// Whether this promanim carries three.js for the 3D panel (built with node_modules/three), and its
// version ("0.187.0"); empty when not.
std::string report_threejs_version();

}  // namespace promanim
