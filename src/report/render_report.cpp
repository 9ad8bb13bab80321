// The review page: SVG drawn here in C++ (so the page needs no script to show anything and the
// bytes are deterministic), plus a few lines of inline JS for a time cursor and level filters. The
// watchable page's player (audio, playhead, seeking, 3D panel) is in report_player.cpp.
#include "promanim/report.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "report/report_player.hpp"
#include "report/report_text.hpp"

namespace promanim {

namespace {

using report_page::esc;
using report_page::num;

// Prominence levels 0..3, light to strong (the paper's Figure 1 marks stressed vowels darker).
constexpr const char* kLevelColour[4] = {"#c7c7c7", "#8cb8e3", "#f2a541", "#d62728"};

constexpr double kLeft = 96.0;     // lane labels
constexpr double kRight = 16.0;
constexpr double kPxPerSecond = 80.0;
constexpr double kMinPlot = 800.0;
constexpr double kMaxPlot = 40000.0;  // an hour still opens: about 11 px per second then
constexpr double kGap = 6.0;

struct Frame {
    double duration = 1.0;
    double plot_w = kMinPlot;
    double x(double t) const { return kLeft + std::clamp(t, 0.0, duration) / duration * plot_w; }
    double width() const { return kLeft + plot_w + kRight; }
};

struct Lane {
    std::string name;
    double top = 0.0;
    double height = 0.0;
    double bottom() const { return top + height; }
};

class Svg {
public:
    explicit Svg(const Frame& f) : f_(f) {}
    Lane lane(const std::string& name, double height, const std::string& hint) {
        Lane l{name, y_, height};
        body_ += "<g class=\"lane\" data-lane=\"" + esc(name) + "\">";
        body_ += "<rect class=\"lane-bg\" x=\"" + num(kLeft) + "\" y=\"" + num(l.top) + "\" width=\"" + num(f_.plot_w) +
                 "\" height=\"" + num(height) + "\"/>";
        body_ += "<text class=\"lane-label\" x=\"" + num(kLeft - 8) + "\" y=\"" + num(l.top + height / 2 + 4) + "\">" +
                 esc(name) + "<title>" + esc(hint) + "</title></text></g>\n";
        y_ += height + kGap;
        return l;
    }
    void add(const std::string& s) { body_ += s; }
    double height() const { return y_; }
    const std::string& body() const { return body_; }

private:
    const Frame& f_;
    std::string body_;
    double y_ = 24.0;  // room for the time axis on top
};

// Bucketed mean of a contour, one point per ~2 px, skipping values `keep` rejects (unvoiced F0).
template <class Keep>
std::vector<std::pair<double, std::optional<double>>> downsample(const Contour& c, const Frame& f, Keep keep) {
    std::vector<std::pair<double, std::optional<double>>> out;
    if (c.values.empty()) return out;
    const std::size_t buckets = std::max<std::size_t>(1, static_cast<std::size_t>(f.plot_w / 2.0));
    const double bucket_s = f.duration / static_cast<double>(buckets);
    std::size_t i = 0;
    for (std::size_t b = 0; b < buckets && i < c.values.size(); ++b) {
        const double end_t = static_cast<double>(b + 1) * bucket_s;
        double sum = 0.0;
        std::size_t n = 0;
        const double mid_t = (static_cast<double>(b) + 0.5) * bucket_s;
        while (i < c.values.size() && c.time_at(i) < end_t) {
            if (keep(c.values[i])) {
                sum += c.values[i];
                ++n;
            }
            ++i;
        }
        out.emplace_back(mid_t, n ? std::optional<double>(sum / static_cast<double>(n)) : std::nullopt);
    }
    return out;
}

// A polyline broken where the value is missing.
std::string contour_path(const std::vector<std::pair<double, std::optional<double>>>& pts, const Frame& f,
                         const Lane& lane, double lo, double hi) {
    std::string d;
    bool pen = false;
    for (const auto& [t, v] : pts) {
        if (!v) {
            pen = false;
            continue;
        }
        const double u = hi > lo ? std::clamp((*v - lo) / (hi - lo), 0.0, 1.0) : 0.5;
        d += (pen ? "L" : "M") + num(f.x(t)) + " " + num(lane.bottom() - 2 - u * (lane.height - 4)) + " ";
        pen = true;
    }
    return d;
}

std::string rect(double x0, double x1, double y, double h, const std::string& cls, const std::string& extra,
                 const std::string& title) {
    return "<rect class=\"" + cls + "\" x=\"" + num(x0) + "\" y=\"" + num(y) + "\" width=\"" +
           num(std::max(1.0, x1 - x0)) + "\" height=\"" + num(h) + "\"" + extra + "><title>" + esc(title) +
           "</title></rect>\n";
}

std::string span(double a, double b) { return num(a, 3) + "–" + num(b, 3) + " s"; }

void draw_axis(Svg& svg, const Frame& f, double y_top, double y_bottom) {
    // A tick every 1, 2, 5, 10... seconds so labels stay at least ~60 px apart.
    const double steps[] = {0.5, 1, 2, 5, 10, 15, 30, 60, 120, 300, 600};
    double step = 600;
    for (double s : steps)
        if (s / f.duration * f.plot_w >= 60.0) {
            step = s;
            break;
        }
    std::string out = "<g class=\"axis\">";
    for (int k = 0;; ++k) {
        const double t = k * step;
        if (t > f.duration + 1e-9) break;
        const double x = f.x(t);
        out += "<line class=\"tick\" x1=\"" + num(x) + "\" y1=\"" + num(y_top) + "\" x2=\"" + num(x) + "\" y2=\"" +
               num(y_bottom) + "\"/><text class=\"tick-label\" x=\"" + num(x) + "\" y=\"14\">" +
               num(t, step < 1 ? 1 : 0) + " s</text>";
    }
    svg.add(out + "</g>\n");
}

}  // namespace

std::string render_report(const Audio& audio, const SpeechAnalysis& a, const Schedule& s, const ReportInfo& info) {
    Frame f;
    f.duration = std::max({a.duration_s, s.duration_s, audio.duration_s(), 1e-3});
    f.plot_w = std::clamp(f.duration * kPxPerSecond, kMinPlot, kMaxPlot);
    Svg svg(f);

    // Waveform: min/max per ~2 px column, drawn as vertical strokes in one path.
    {
        const Lane lane = svg.lane("waveform", 72, "the decoded audio at the analysis rate, min/max per column");
        const std::size_t columns = std::max<std::size_t>(1, static_cast<std::size_t>(f.plot_w / 2.0));
        const std::size_t n = audio.samples.size();
        std::string d;
        const double mid = lane.top + lane.height / 2, half = lane.height / 2 - 2;
        for (std::size_t c = 0; c < columns && n > 0; ++c) {
            const std::size_t i0 = c * n / columns, i1 = std::max(i0 + 1, (c + 1) * n / columns);
            float lo = 0.0f, hi = 0.0f;
            for (std::size_t i = i0; i < std::min(i1, n); ++i) {
                lo = std::min(lo, audio.samples[i]);
                hi = std::max(hi, audio.samples[i]);
            }
            const double t = (static_cast<double>(i0) + static_cast<double>(i1)) / 2.0 / audio.sample_rate_hz;
            const double x = f.x(t);
            d += "M" + num(x) + " " + num(mid - std::clamp(double(hi), -1.0, 1.0) * half) + "V" +
                 num(mid - std::clamp(double(lo), -1.0, 1.0) * half - 0.5);
        }
        svg.add("<path class=\"wave\" d=\"" + d + "\"/>\n");
    }

    // Intensity of the vowel band (what the detector reads) over the broadband RMS level.
    {
        const Lane lane = svg.lane("intensity", 72, "vowel-band intensity (dark) and broadband RMS (light), dBFS");
        float top = -120.0f;
        for (float v : a.intensity_db.values) top = std::max(top, v);
        for (float v : a.rms_db.values) top = std::max(top, v);
        const double hi = std::ceil(top / 10.0) * 10.0, lo = hi - 60.0;
        auto all = [](float) { return true; };
        svg.add("<path class=\"rms\" d=\"" + contour_path(downsample(a.rms_db, f, all), f, lane, lo, hi) + "\"/>\n");
        svg.add("<path class=\"intensity\" d=\"" + contour_path(downsample(a.intensity_db, f, all), f, lane, lo, hi) +
                "\"/>\n");
        svg.add("<text class=\"scale\" x=\"" + num(kLeft + 4) + "\" y=\"" + num(lane.top + 11) + "\">" + num(hi, 0) +
                " dB</text><text class=\"scale\" x=\"" + num(kLeft + 4) + "\" y=\"" + num(lane.bottom() - 3) + "\">" +
                num(lo, 0) + " dB</text>\n");
    }

    // Pitch, broken where unvoiced.
    {
        const Lane lane = svg.lane("pitch", 72, "F0 (Boersma autocorrelation), Hz; gaps are unvoiced");
        // The 2nd..98th percentile of voiced frames, so one octave error does not flatten the rest.
        std::vector<float> voiced;
        for (float v : a.f0_hz.values)
            if (v > 0) voiced.push_back(v);
        double lo = 75, hi = 300;
        if (!voiced.empty()) {
            std::sort(voiced.begin(), voiced.end());
            lo = voiced[voiced.size() * 2 / 100];
            hi = voiced[std::min(voiced.size() - 1, voiced.size() * 98 / 100)];
        }
        lo = std::floor(lo * 0.9 / 10) * 10;
        hi = std::ceil(hi * 1.1 / 10) * 10;
        svg.add("<path class=\"pitch\" d=\"" +
                contour_path(downsample(a.f0_hz, f, [](float v) { return v > 0; }), f, lane, lo, hi) + "\"/>\n");
        svg.add("<text class=\"scale\" x=\"" + num(kLeft + 4) + "\" y=\"" + num(lane.top + 11) + "\">" + num(hi, 0) +
                " Hz</text><text class=\"scale\" x=\"" + num(kLeft + 4) + "\" y=\"" + num(lane.bottom() - 3) + "\">" +
                num(lo, 0) + " Hz</text>\n");
    }

    // Vowels: one mark each, taller and warmer with the prominence level.
    std::array<int, 4> per_level{};
    {
        const Lane lane = svg.lane("vowels", 48, "detected vowels, height and colour by prominence level 0-3");
        for (std::size_t i = 0; i < a.vowels.size(); ++i) {
            const Vowel& v = a.vowels[i];
            const int level = std::clamp(v.prominence, 0, 3);
            ++per_level[static_cast<std::size_t>(level)];
            const double h = (lane.height - 4) * (level + 1) / 4.0;
            std::string title = "vowel " + std::to_string(i) + ": " + span(v.onset_s, v.offset_s) + ", peak " +
                                num(v.peak_s, 3) + " s, level " + std::to_string(level) + " (score " +
                                num(v.prominence_score, 2) + "), " + num(v.intensity_db, 1) + " dB";
            if (v.f0_mean_hz) title += ", F0 " + num(*v.f0_mean_hz, 0) + " Hz";
            if (const char* cls = vowel_class(v); cls && *cls) title += ", " + std::string(cls);
            title += ", tone unit " + std::to_string(v.tone_unit);
            svg.add(rect(f.x(v.onset_s), f.x(v.offset_s), lane.bottom() - 2 - h, h, "vowel-mark",
                         " data-level=\"" + std::to_string(level) + "\" fill=\"" + kLevelColour[level] + "\"", title));
        }
    }

    {
        const Lane lane = svg.lane("tone units", 26, "tone units (section 2.2), shaded by locution group");
        for (std::size_t i = 0; i < a.tone_units.size(); ++i) {
            const ToneUnit& u = a.tone_units[i];
            svg.add(rect(f.x(u.start_s), f.x(u.end_s), lane.top + 3, lane.height - 6, "tone-unit",
                         " data-group=\"" + std::to_string(u.locution_group % 2) + "\"",
                         "tone unit " + std::to_string(i) + ": " + span(u.start_s, u.end_s) + ", " +
                             std::to_string(u.vowel_count) + " vowels, locution group " +
                             std::to_string(u.locution_group)));
        }
    }

    // Character sets: each clip from start to end, opacity by weight, a tick at its stroke.
    for (const CharacterSetInfo& set_info : character_sets()) {
        const char* set = set_info.name;
        const Lane lane = svg.lane(set, 28, std::string(set) + " gesture clips (section 4); the tick is the stroke");
        for (const ClipEvent& c : s.clips) {
            if (c.set != set_info.set) continue;
            const double x0 = f.x(c.start_s), x1 = f.x(c.end_s);
            std::string title = c.clip + " (" + set + "): " + span(c.start_s, c.end_s) + ", stroke " +
                                num(c.stroke_s, 3) + " s, speed " + num(c.speed, 2) + ", weight " + num(c.weight, 2);
            if (c.vowel >= 0) title += ", vowel " + std::to_string(c.vowel);
            svg.add(rect(x0, x1, lane.top + 3, lane.height - 6, "clip-mark",
                         " data-set=\"" + std::string(set) + "\" fill-opacity=\"" +
                             num(0.35 + 0.65 * std::clamp(c.weight, 0.0, 1.0), 2) + "\"",
                         title));
            svg.add("<line class=\"stroke\" x1=\"" + num(f.x(c.stroke_s)) + "\" y1=\"" + num(lane.top + 1) + "\" x2=\"" +
                    num(f.x(c.stroke_s)) + "\" y2=\"" + num(lane.bottom() - 1) + "\"/>\n");
            if (x1 - x0 > 7.0 * static_cast<double>(c.clip.size()))
                svg.add("<text class=\"clip-label\" x=\"" + num(x0 + 3) + "\" y=\"" + num(lane.top + 18) + "\">" +
                        esc(c.clip) + "</text>\n");
        }
    }

    {
        const Lane lane = svg.lane("brows", 28, "eyebrow raises (section 5.1); red = frown on falling pitch");
        for (const BrowEvent& b : s.brows) {
            const double h = (lane.height - 4) * std::clamp(b.amount, 0.0, 1.0);
            const double base = lane.bottom() - 2;
            svg.add("<polygon class=\"brow-mark" + std::string(b.frown ? " frown" : "") + "\" points=\"" +
                    num(f.x(b.start_s)) + "," + num(base) + " " + num(f.x(b.peak_s)) + "," + num(base - h) + " " +
                    num(f.x(b.release_s)) + "," + num(base - h) + " " + num(f.x(b.end_s)) + "," + num(base) +
                    "\"><title>" + esc(std::string(b.frown ? "frown" : "brow raise") + ": " + span(b.start_s, b.end_s) +
                                       ", amount " + num(b.amount, 2)) +
                    "</title></polygon>\n");
        }
    }

    {
        const Lane lane = svg.lane("blinks", 22, "spontaneous blinks (section 5.2): closing then opening");
        for (const BlinkEvent& b : s.blinks)
            svg.add(rect(f.x(b.start_s), f.x(b.start_s + b.close_s + b.open_s), lane.top + 3, lane.height - 6,
                         "blink-mark", "",
                         "blink at " + num(b.start_s, 3) + " s: closes " + num(b.close_s, 3) + " s, opens " +
                             num(b.open_s, 3) + " s"));
    }

    // Gaze: yaw (solid) and pitch (dashed) as held steps, a dot at each shift.
    {
        const Lane lane = svg.lane("gaze", 44, "gaze (section 5.3): yaw solid, pitch dashed, degrees; dots are shifts");
        double range = 5.0;
        for (const GazeShift& g : s.gaze) range = std::max({range, std::fabs(g.yaw_deg), std::fabs(g.pitch_deg)});
        auto y = [&](double deg) { return lane.top + lane.height / 2 - deg / range * (lane.height / 2 - 3); };
        std::string yaw, pitch, dots;
        for (std::size_t i = 0; i < s.gaze.size(); ++i) {
            const GazeShift& g = s.gaze[i];
            const double end = i + 1 < s.gaze.size() ? s.gaze[i + 1].start_s : f.duration;
            const char* op = i == 0 ? "M" : "L";
            yaw += op + num(f.x(g.start_s)) + " " + num(y(g.yaw_deg)) + "H" + num(f.x(end)) + " ";
            pitch += op + num(f.x(g.start_s)) + " " + num(y(g.pitch_deg)) + "H" + num(f.x(end)) + " ";
            const std::string target = g.point == -1 ? "the root point" : g.point == -2 ? "an aversion"
                                                                                        : "point " + std::to_string(g.point);
            dots += "<circle class=\"gaze-mark\" cx=\"" + num(f.x(g.start_s)) + "\" cy=\"" + num(y(g.yaw_deg)) +
                    "\" r=\"2.5\"><title>" +
                    esc("gaze at " + num(g.start_s, 3) + " s to " + target + ": yaw " + num(g.yaw_deg, 1) + "°, pitch " +
                        num(g.pitch_deg, 1) + "°, head follows " + num(g.head_follow, 2)) +
                    "</title></circle>\n";
        }
        svg.add("<line class=\"zero\" x1=\"" + num(kLeft) + "\" y1=\"" + num(y(0)) + "\" x2=\"" + num(kLeft + f.plot_w) +
                "\" y2=\"" + num(y(0)) + "\"/>\n");
        svg.add("<path class=\"gaze-yaw\" d=\"" + yaw + "\"/><path class=\"gaze-pitch\" d=\"" + pitch + "\"/>\n" + dots);
    }

    {
        const Lane lane = svg.lane("mouth", 24, "mouth shapes and visemes on vowels (section 5.4)");
        for (const MouthEvent& m : s.mouth) {
            const double x0 = f.x(m.start_s), x1 = f.x(m.end_s);
            svg.add(rect(x0, x1, lane.top + 3, lane.height - 6, "mouth-mark",
                         " fill-opacity=\"" + num(0.3 + 0.7 * std::clamp(m.weight, 0.0, 1.0), 2) + "\"",
                         "mouth " + m.shape + ": " + span(m.start_s, m.end_s) + ", weight " + num(m.weight, 2)));
            if (x1 - x0 > 8.0 * static_cast<double>(m.shape.size()))
                svg.add("<text class=\"clip-label\" x=\"" + num(x0 + 2) + "\" y=\"" + num(lane.top + 16) + "\">" +
                        esc(m.shape) + "</text>\n");
        }
    }

    {
        const Lane lane = svg.lane("jaw", 52, "jaw openness 0-1 from the RMS envelope (section 5.4)");
        svg.add("<path class=\"jaw\" d=\"" +
                contour_path(downsample(s.jaw_open, f, [](float) { return true; }), f, lane, 0.0, 1.0) + "\"/>\n");
    }

    const double height = svg.height() + 4;
    Svg axis_svg(f);
    draw_axis(axis_svg, f, 18, height - 4);

    std::size_t sets[kCharacterSetCount] = {0, 0, 0, 0};
    for (const ClipEvent& c : s.clips) ++sets[index_of(c.set)];

    std::string html;
    html.reserve(svg.body().size() + 8192);
    html += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
    html += "<meta name=\"generator\" content=\"promanim " PROMANIM_VERSION "\">\n";
    html += "<title>promanim review: " + esc(info.title) + "</title>\n";
    html += R"(<style>
body{font:13px/1.4 system-ui,-apple-system,"Segoe UI",sans-serif;margin:16px;color:#222;background:#fafafa}
h1{font-size:17px;margin:0 0 4px}
.meta{color:#555;margin:0 0 8px}
.note{color:#777;font-size:12px}
.legend span{display:inline-block;margin-right:12px}
.legend i{display:inline-block;width:12px;height:12px;vertical-align:-2px;margin-right:4px;border-radius:2px}
.scroll{overflow-x:auto;border:1px solid #ddd;background:#fff}
svg{display:block}
.lane-bg{fill:#f6f7f9}
.lane-label{font-size:12px;text-anchor:end;fill:#333}
.tick{stroke:#e3e3e3;stroke-width:1}
.tick-label{font-size:11px;fill:#666;text-anchor:middle}
.scale{font-size:10px;fill:#888}
.wave{stroke:#4a6fa5;stroke-width:1.2;fill:none}
.rms{stroke:#b9c7da;stroke-width:1;fill:none}
.intensity{stroke:#2b4c7e;stroke-width:1.3;fill:none}
.pitch{stroke:#2e8b57;stroke-width:1.5;fill:none}
.vowel-mark{stroke:#555;stroke-width:.4}
.tone-unit{fill:#d9d2e9;stroke:#8e7cc3;stroke-width:.6}
.tone-unit[data-group="1"]{fill:#ead1dc;stroke:#c27ba0}
.clip-mark{fill:#6aa84f;stroke:#38761d;stroke-width:.6}
.clip-mark[data-set="body"]{fill:#e69138;stroke:#b45f06}
.clip-mark[data-set="arms"]{fill:#3d85c6;stroke:#0b5394}
.clip-mark[data-set="legs"]{fill:#a64d79;stroke:#741b47}
.stroke{stroke:#111;stroke-width:1}
.clip-label{font-size:10px;fill:#fff;pointer-events:none}
.brow-mark{fill:#8e7cc3;stroke:#674ea7;stroke-width:.6}
.brow-mark.frown{fill:#e06666;stroke:#990000}
.blink-mark{fill:#444}
.gaze-yaw{stroke:#0b5394;stroke-width:1.3;fill:none}
.gaze-pitch{stroke:#0b5394;stroke-width:1;stroke-dasharray:3 2;fill:none}
.gaze-mark{fill:#0b5394}
.zero{stroke:#ccc;stroke-width:.6}
.mouth-mark{fill:#c27ba0;stroke:#741b47;stroke-width:.5}
.jaw{stroke:#cc4125;stroke-width:1.4;fill:none}
#cursor{stroke:#000;stroke-width:.8;stroke-dasharray:2 2;pointer-events:none}
#readout{font-variant-numeric:tabular-nums}
.hidden{display:none}
)";
    if (info.model) html += report_page::player_css();
    html += "</style>\n</head>\n<body>\n";
    html += "<h1>promanim review: " + esc(info.title) + "</h1>\n";
    html += "<p class=\"meta\">audio <b>" + esc(info.audio_name) + "</b> (" + num(f.duration, 3) + " s) · rig <b>" +
            esc(info.rig_name) + "</b> · profile <b>" + esc(info.profile_name) + "</b> · fps " + num(info.fps, 2) +
            " · seed " + std::to_string(info.seed) + " · promanim " PROMANIM_VERSION "</p>\n";
    html += "<p class=\"meta\" id=\"counts\">" + std::to_string(a.vowels.size()) + " vowels (level 0: " +
            std::to_string(per_level[0]) + ", 1: " + std::to_string(per_level[1]) + ", 2: " +
            std::to_string(per_level[2]) + ", 3: " + std::to_string(per_level[3]) + ") · " +
            std::to_string(a.tone_units.size()) + " tone units · clips: head " + std::to_string(sets[0]) + ", body " +
            std::to_string(sets[1]) + ", arms " + std::to_string(sets[2]) + ", legs " + std::to_string(sets[3]) + " · " +
            std::to_string(s.brows.size()) + " brow events · " + std::to_string(s.blinks.size()) + " blinks · " +
            std::to_string(s.gaze.size()) + " gaze shifts</p>\n";
    html += "<p class=\"legend\">prominence: ";
    for (int l = 0; l < 4; ++l)
        html += "<span><label><input type=\"checkbox\" class=\"level-toggle\" data-level=\"" + std::to_string(l) +
                "\" checked><i style=\"background:" + kLevelColour[l] + "\"></i>level " + std::to_string(l) +
                "</label></span>";
    html += " <span id=\"readout\">t = –</span></p>\n";
    if (info.model) {
        html += "<p class=\"note\">Hover a mark for its details. Press play (or the space bar) to hear the speech and "
                "watch " + esc(info.model->name) + " move with it; click the lanes to go to that moment.</p>\n";
        html += report_page::player_panel(f.duration);
    } else {
        html += "<p class=\"note\">Hover a mark for its details. The audio itself is not embedded in this page (it "
                "would make it too big; --report-media embeds it with the animated character); open " +
                esc(info.audio_name) + " beside it to listen.</p>\n";
    }
    html += "<div class=\"scroll\"><svg id=\"timeline\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" + num(f.width(), 0) +
            "\" height=\"" + num(height, 0) + "\" viewBox=\"0 0 " + num(f.width(), 0) + " " + num(height, 0) +
            "\" data-duration=\"" + num(f.duration, 6) + "\" data-left=\"" + num(kLeft, 1) + "\" data-plot-width=\"" +
            num(f.plot_w, 1) + "\">\n";
    html += axis_svg.body();
    html += svg.body();
    html += "<line id=\"cursor\" class=\"hidden\" x1=\"0\" y1=\"18\" x2=\"0\" y2=\"" + num(height - 4) + "\"/>\n";
    if (info.model)
        html += "<line id=\"playhead\" x1=\"" + num(kLeft) + "\" y1=\"18\" x2=\"" + num(kLeft) + "\" y2=\"" +
                num(height - 4) + "\"/>\n";
    html += "</svg></div>\n";
    if (info.model) html += "</div>\n" + report_page::player_media(audio, *info.model);
    html += R"(<script>
"use strict";
(function () {
  const svg = document.getElementById("timeline");
  const cursor = document.getElementById("cursor");
  const readout = document.getElementById("readout");
  const duration = Number(svg.dataset.duration), left = Number(svg.dataset.left), plot = Number(svg.dataset.plotWidth);
  svg.addEventListener("mousemove", function (event) {
    const box = svg.getBoundingClientRect();
    const x = (event.clientX - box.left) * (svg.viewBox.baseVal.width / box.width);
    if (x < left || x > left + plot) { cursor.classList.add("hidden"); return; }
    cursor.setAttribute("x1", x); cursor.setAttribute("x2", x);
    cursor.classList.remove("hidden");
    readout.textContent = "t = " + ((x - left) / plot * duration).toFixed(3) + " s";
  });
  svg.addEventListener("mouseleave", function () { cursor.classList.add("hidden"); });
  for (const box of document.querySelectorAll(".level-toggle")) {
    box.addEventListener("change", function () {
      for (const mark of document.querySelectorAll('.vowel-mark[data-level="' + box.dataset.level + '"]'))
        mark.classList.toggle("hidden", !box.checked);
    });
  }
})();
</script>
)";
    if (info.model) html += report_page::player_script();
    html += "</body>\n</html>\n";
    return html;
}

}  // namespace promanim
