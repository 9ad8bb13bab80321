// Rhubarb Lip Sync's mouth cues from our lip sync, so the tools built for Rhubarb (Blender, Spine,
// After Effects, Godot importers) take our timing unchanged. Rhubarb's shapes
// (github.com/DanielSWolf/rhubarb-lip-sync, README "Mouth shapes"): A closed (P B M), B slightly open,
// clenched teeth (most consonants, EE), C open (EH AE), D wide open (AA), E slightly rounded (AO ER),
// F puckered (UW OW W), G upper teeth on the lower lip (F V), H tongue raised (L), X idle (silence).
// Its JSON: {"metadata": {"soundFile", "duration"}, "mouthCues": [{"start", "end", "value"}]}, times in
// seconds with two decimals; its TSV: one "start<TAB>value" line per cue and a last line with the end
// time and X.
#include <charconv>
#include <cmath>

#include <nlohmann/json.hpp>

#include "promanim/schedule.hpp"

namespace promanim {

namespace {

std::string seconds(double x) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, std::max(0.0, x), std::chars_format::fixed, 2);
    return std::string(buf, r.ptr);
}

// A JSON string literal, escaped the way the rest of the JSON promanim writes is (nlohmann).
std::string quoted(const std::string& s) { return nlohmann::json(s).dump(); }

char vowel_shape(const std::string& viseme, double open) {
    if (viseme == "aa") return 'D';
    if (viseme == "E") return 'C';
    if (viseme == "I") return 'B';
    if (viseme == "O") return 'E';
    if (viseme == "U") return 'F';
    return open >= 0.7 ? 'D' : open >= 0.3 ? 'C' : 'B';
}

}  // namespace

std::vector<MouthCue> rhubarb_cues(const SpeechAnalysis& analysis, const LipSync& lips) {
    // One shape per 10 ms frame, then runs; a run shorter than two frames joins the one before it
    // (Rhubarb's own cues are never shorter than a frame of its 100 Hz analysis either).
    const Contour& jaw = lips.jaw_open;
    const double step = 0.01;
    const auto frames = static_cast<std::size_t>(std::ceil(analysis.duration_s / step - 1e-9));
    std::vector<char> shape(frames, 'X');
    std::size_t v = 0;
    for (std::size_t i = 0; i < frames; ++i) {
        const double t = (static_cast<double>(i) + 0.5) * step;
        const double open = jaw.values.empty() ? 0.0 : jaw.sample(t);
        char s = 0;
        for (const MouthEvent& c : lips.consonants)
            if (t >= c.peak_s && t <= std::max(c.peak_s, c.release_s)) {
                s = c.shape == "PP" ? 'A' : c.shape == "FF" ? 'G' : 'B';
                break;
            }
        if (!s && open <= 0.0) s = 'X';
        if (!s) {
            while (v < analysis.vowels.size() && analysis.vowels[v].offset_s < t) ++v;
            const bool in_vowel = v < analysis.vowels.size() && analysis.vowels[v].onset_s <= t;
            s = in_vowel ? vowel_shape(vowel_viseme(analysis.vowels[v]), open) : vowel_shape("", open);
        }
        shape[i] = s;
    }
    std::vector<MouthCue> cues;
    for (std::size_t i = 0; i < frames;) {
        std::size_t j = i + 1;
        while (j < frames && shape[j] == shape[i]) ++j;
        const double start = static_cast<double>(i) * step, end = std::min(analysis.duration_s, static_cast<double>(j) * step);
        if (!cues.empty() && (j - i < 2 || cues.back().value == shape[i])) cues.back().end_s = end;
        else cues.push_back(MouthCue{start, end, shape[i]});
        i = j;
    }
    return cues;
}

std::string rhubarb_json(const std::vector<MouthCue>& cues, double duration_s, const std::string& sound_file) {
    std::string o = "{\n  \"metadata\": {\n    \"soundFile\": " + quoted(sound_file) + ",\n    \"duration\": " +
                    seconds(duration_s) + "\n  },\n  \"mouthCues\": [\n";
    for (std::size_t i = 0; i < cues.size(); ++i)
        o += "    { \"start\": " + seconds(cues[i].start_s) + ", \"end\": " + seconds(cues[i].end_s) +
             ", \"value\": \"" + std::string(1, cues[i].value) + "\" }" + (i + 1 < cues.size() ? ",\n" : "\n");
    return o + "  ]\n}\n";
}

std::string rhubarb_tsv(const std::vector<MouthCue>& cues, double duration_s) {
    std::string o;
    for (const MouthCue& c : cues) o += seconds(c.start_s) + "\t" + std::string(1, c.value) + "\n";
    // Rhubarb ends the track with the end time and the idle shape.
    o += seconds(cues.empty() ? duration_s : cues.back().end_s) + "\tX\n";
    return o;
}

}  // namespace promanim
