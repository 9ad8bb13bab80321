// The parts of the review page that only the watchable page (--report-media) has: its CSS, the
// viewer and transport panel, the embedded audio, model and three.js, and the player script.
#pragma once

#include <string>

#include "promanim/audio.hpp"
#include "promanim/report.hpp"

namespace promanim::report_page {

// Extra CSS rules, appended to the lane page's style sheet.
const char* player_css();

// The 3D panel and the transport (play/pause, clock, follow), placed before the lanes.
std::string player_panel(double duration_s);

// <audio id="audio"> with the speech as an Ogg Vorbis data URI, the model zlib-compressed as base64
// in a <script type="application/octet-stream" id="model" data-encoding="deflate"> and, when this promanim carries it, three.js as
// a JSON table of gzip+base64 modules in <script type="application/json" id="three-modules">.
std::string player_media(const Audio& audio, const ReportModel& model);

// The script that plays the audio, moves the playhead, seeks on a click and drives the 3D panel.
const char* player_script();

}  // namespace promanim::report_page
