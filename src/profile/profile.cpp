// The profile is described once, as a table of keys (profile_schema()): parsing, range checks, the
// reference profile and its Markdown documentation are all generated from that table, so they cannot
// drift apart.
#include "promanim/profile.hpp"

#include <algorithm>
#include <charconv>
#include <functional>
#include <locale>
#include <sstream>

#include <nlohmann/json.hpp>

#include "profile/json_reader.hpp"
#include "promanim/error.hpp"

namespace promanim {

const ControllerList* controller_list(const Controllers& c, const std::string& key) {
    const std::pair<const char*, const ControllerList*> lists[] = {
        {"jaw", &c.jaw},           {"blink_left", &c.blink_left}, {"blink_right", &c.blink_right},
        {"brow_raise", &c.brow_raise}, {"brow_frown", &c.brow_frown}, {"mouth_shape", &c.mouth_shape},
        {"viseme_aa", &c.viseme_aa}, {"viseme_E", &c.viseme_E},   {"viseme_I", &c.viseme_I},
        {"viseme_O", &c.viseme_O},   {"viseme_U", &c.viseme_U},   {"viseme_PP", &c.viseme_PP},
        {"viseme_FF", &c.viseme_FF}, {"viseme_SS", &c.viseme_SS}, {"viseme_nn", &c.viseme_nn},
        {"look_up", &c.look_up},     {"look_down", &c.look_down}, {"look_left", &c.look_left},
        {"look_right", &c.look_right}};
    for (const auto& [name, list] : lists)
        if (key == name) return list;
    return nullptr;
}

const char* to_string(LibraryUse use) {
    switch (use) {
    case LibraryUse::Auto: return "auto";
    case LibraryUse::Mix: return "mix";
    case LibraryUse::Only: return "only";
    case LibraryUse::Off: return "off";
    }
    return "auto";
}

const char* to_string(LipSyncSource source) {
    switch (source) {
    case LipSyncSource::Acoustic: return "acoustic";
    case LipSyncSource::Amplitude: return "amplitude";
    case LipSyncSource::Phonetic: return "phonetic";
    case LipSyncSource::Transcript: return "transcript";
    }
    return "acoustic";
}

namespace {

using json = nlohmann::ordered_json;

const char* to_string(BlinkInterval mode) {
    switch (mode) {
    case BlinkInterval::IType: return "itype";
    case BlinkInterval::Normal: return "normal";
    case BlinkInterval::JType: return "jtype";
    }
    return "itype";
}

const LibraryUse kLibraryUses[] = {LibraryUse::Auto, LibraryUse::Mix, LibraryUse::Only, LibraryUse::Off};

json controller_to_json(const Controller& c) {
    switch (c.kind) {
    case Controller::Kind::None: return nullptr;
    case Controller::Kind::Morph: return json{{"morph", c.target}, {"min", c.min}, {"max", c.max}};
    case Controller::Kind::NodeRotation:
    case Controller::Kind::NodeTranslation:
        return json{{"node", c.target},
                    {"channel", c.kind == Controller::Kind::NodeRotation ? "rotation" : "translation"},
                    {"axis", {c.axis.x, c.axis.y, c.axis.z}},
                    {"min", c.min},
                    {"max", c.max}};
    }
    return nullptr;
}

// A controller is null (not driven), {"morph": name, "min", "max"} or
// {"node": name, "channel": "rotation"|"translation", "axis": [x,y,z], "min", "max"}.
Controller parse_controller(const JsonValue& value) {
    Controller c;
    c.json_path = value.path();
    if (value.is_null()) return c;
    JsonObject obj = value.object();
    if (obj.has("morph") == obj.has("node"))
        value.fail("a controller needs exactly one of \"morph\" (a morph target name) or \"node\" (a node name)");
    if (obj.has("morph")) {
        c.kind = Controller::Kind::Morph;
        c.target = obj.string("morph");
        c.min = obj.number("min", 0.0, 0.0, 1.0);
        c.max = obj.number("max", 1.0, 0.0, 1.0);
    } else {
        c.target = obj.string("node");
        const std::string channel = obj.choice("channel", "rotation", {"rotation", "translation"});
        c.kind = channel == "rotation" ? Controller::Kind::NodeRotation : Controller::Kind::NodeTranslation;
        c.axis = obj.unit_vec3("axis", glm::vec3(1.0f, 0.0f, 0.0f));
        const double bound = c.kind == Controller::Kind::NodeRotation ? 180.0 : 1000.0;
        c.min = obj.number("min", 0.0, -bound, bound);
        c.max = obj.number("max", c.kind == Controller::Kind::NodeRotation ? 15.0 : 0.01, -bound, bound);
    }
    obj.finish();
    return c;
}

// A role is null (not driven), one controller, or a list of controllers driven together.
ControllerList parse_controller_list(const JsonValue& value) {
    ControllerList list;
    if (value.is_null()) return list;
    if (value.raw().is_array()) {
        for (const JsonValue& item : value.array()) {
            if (item.is_null()) item.fail("a controller in a list cannot be null");
            list.push_back(parse_controller(item));
        }
    } else {
        list.push_back(parse_controller(value));
    }
    return list;
}

json controller_list_to_json(const ControllerList& list) {
    if (list.empty()) return nullptr;
    if (list.size() == 1) return controller_to_json(list[0]);
    json out = json::array();
    for (const Controller& c : list) out.push_back(controller_to_json(c));
    return out;
}

std::vector<std::string> parse_names(const JsonValue& value) {
    std::vector<std::string> names;
    for (const JsonValue& item : value.array()) names.push_back(item.non_empty_string());
    return names;
}

enum class Type { Bool, Number, Integer, String, Choice, Controller, Names, Strokes, Exclusions, GazePoints, Vec3 };

struct KeySpec {
    std::string path;  // dotted, e.g. "lipsync.smoothing_ms"
    Type type;
    std::string unit;
    double min = 0.0;
    double max = 0.0;
    std::vector<std::string> choices;
    std::string doc;
    std::function<json(const Profile&)> get;
    std::function<void(Profile&, const JsonValue&)> set;
};

std::vector<KeySpec> make_schema() {
    std::vector<KeySpec> s;
    // Helpers that bind a key to a field through a lambda returning a reference to it.
    auto num = [&s](std::string path, auto field, std::string unit, double lo, double hi, std::string doc) {
        s.push_back({std::move(path), Type::Number, std::move(unit), lo, hi, {}, std::move(doc),
                     [field](const Profile& p) { return json(field(const_cast<Profile&>(p))); },
                     [field, lo, hi](Profile& p, const JsonValue& v) { field(p) = v.number(lo, hi); }});
    };
    auto integer = [&s](std::string path, auto field, std::string unit, double lo, double hi, std::string doc) {
        s.push_back({std::move(path), Type::Integer, std::move(unit), lo, hi, {}, std::move(doc),
                     [field](const Profile& p) { return json(field(const_cast<Profile&>(p))); },
                     [field, lo, hi](Profile& p, const JsonValue& v) {
                         using T = std::remove_reference_t<decltype(field(p))>;
                         field(p) = static_cast<T>(v.integer(lo, hi));
                     }});
    };
    auto boolean = [&s](std::string path, auto field, std::string doc) {
        s.push_back({std::move(path), Type::Bool, "", 0, 0, {}, std::move(doc),
                     [field](const Profile& p) { return json(field(const_cast<Profile&>(p))); },
                     [field](Profile& p, const JsonValue& v) { field(p) = v.boolean(); }});
    };
    auto text = [&s](std::string path, auto field, std::string doc) {
        s.push_back({std::move(path), Type::String, "", 0, 0, {}, std::move(doc),
                     [field](const Profile& p) { return json(field(const_cast<Profile&>(p))); },
                     [field](Profile& p, const JsonValue& v) { field(p) = v.non_empty_string(); }});
    };
    auto controller = [&s](std::string path, auto field, std::string doc) {
        s.push_back({std::move(path), Type::Controller, "", 0, 0, {}, std::move(doc),
                     [field](const Profile& p) { return controller_list_to_json(field(const_cast<Profile&>(p))); },
                     [field](Profile& p, const JsonValue& v) { field(p) = parse_controller_list(v); }});
    };
    auto names = [&s](std::string path, auto field, std::string doc) {
        s.push_back({std::move(path), Type::Names, "", 0, 0, {}, std::move(doc),
                     [field](const Profile& p) { return json(field(const_cast<Profile&>(p))); },
                     [field](Profile& p, const JsonValue& v) { field(p) = parse_names(v); }});
    };
    auto vec3 = [&s](std::string path, auto field, std::string doc) {
        s.push_back({std::move(path), Type::Vec3, "", 0, 0, {}, std::move(doc),
                     [field](const Profile& p) {
                         const glm::vec3 v = field(const_cast<Profile&>(p));
                         return json::array({v.x, v.y, v.z});
                     },
                     [field](Profile& p, const JsonValue& v) { field(p) = v.vec3(); }});
    };

    integer("version", [](Profile& p) -> int& { return p.version; }, "", 1, 1,
            "profile format version; this build reads version 1");

    text("animation.name", [](Profile& p) -> std::string& { return p.animation.name; },
         "name of the glTF animation promanim adds");
    num("animation.fps", [](Profile& p) -> double& { return p.animation.fps; }, "frames/s", 1, 240,
        "bake rate: keys sit on integer frames at this rate (--fps overrides)");
    integer("animation.seed", [](Profile& p) -> std::uint64_t& { return p.animation.seed; }, "", 0, 9007199254740992.0,
            "seed of every random choice (blinks, gaze, clip choice); --seed replaces it");
    s.push_back({"animation.index", Type::Choice, "", 0, 0, {"first", "last"},
                 "place of the added animation: \"first\" = animation 0, the rig's clips follow in their order "
                 "(Blender makes animation 0 the active action, autoplaying viewers start it), \"last\" = after "
                 "the rig's clips, which keep their indices (--animation-index overrides)",
                 [](const Profile& p) { return json(p.animation.first ? "first" : "last"); },
                 [](Profile& p, const JsonValue& v) { p.animation.first = v.choice({"first", "last"}) == "first"; }});
    boolean("animation.keep_rig_animations", [](Profile& p) -> bool& { return p.animation.keep_rig_animations; },
            "keep the rig's own animations in the output (false drops them and the data only they used; "
            "--no-source-clips overrides)");

    integer("decode.analysis_rate_hz", [](Profile& p) -> int& { return p.decode.analysis_rate_hz; }, "Hz", 8000,
            48000, "rate the audio is resampled to before analysis");
    num("decode.max_duration_s", [](Profile& p) -> double& { return p.decode.max_duration_s; }, "s", 1, 86400,
        "longest accepted audio; longer files are refused before they are read (--max-audio-seconds overrides)");

    num("analysis.envelope.hop_ms", [](Profile& p) -> double& { return p.analysis.envelope.hop_ms; }, "ms", 1, 50,
        "frame step of the RMS envelope that drives the jaw");
    num("analysis.envelope.window_ms", [](Profile& p) -> double& { return p.analysis.envelope.window_ms; }, "ms", 5,
        200, "window length of the RMS envelope");

    s.push_back({"analysis.preset", Type::Choice, "", 0, 0, {"default", "paper"},
                 "starting point for every analysis.* key: \"default\" = the best values measured on the "
                 "development corpus, \"paper\" = the paper's constants as written (docs/analysis.md); keys "
                 "given beside it override either",
                 [](const Profile&) { return json("default"); },
                 [](Profile&, const JsonValue& v) { v.choice({"default", "paper"}); }});
    auto a = [](Profile& p) -> AnalysisParams& { return p.analysis; };
    num("analysis.filter.low_hz", [a](Profile& p) -> double& { return a(p).filter.low_hz; }, "Hz", 50, 1000,
        "lower edge of the Hann band-pass that keeps vowel (first formant) energy (paper: 500)");
    num("analysis.filter.high_hz", [a](Profile& p) -> double& { return a(p).filter.high_hz; }, "Hz", 150, 1900,
        "upper edge of the vowel band-pass (paper: 1000)");
    num("analysis.filter.smoothing_hz", [a](Profile& p) -> double& { return a(p).filter.smoothing_hz; }, "Hz", 20,
        500, "width of the band-pass's Hann-shaped edges (Praat's smoothing)");
    num("analysis.intensity.sigma_ms", [a](Profile& p) -> double& { return a(p).intensity.sigma_ms; }, "ms", 5, 100,
        "Gaussian sigma of the intensity window; the paper's \"80 ms\" window behaves like sigma 17.8 ms");
    num("analysis.intensity.hop_ms", [a](Profile& p) -> double& { return a(p).intensity.hop_ms; }, "ms", 1, 20,
        "step of the intensity contour");
    num("analysis.vowels.min_slope_db_per_s", [a](Profile& p) -> double& { return a(p).vowels.min_slope_db_per_s; },
        "dB/s", 0, 500, "steepness an onset/offset candidate of the intensity derivative must exceed");
    num("analysis.vowels.min_rise_db", [a](Profile& p) -> double& { return a(p).vowels.min_rise_db; }, "dB", 0, 30,
        "how far a vowel's peak must rise above the lower valley beside it");
    num("analysis.vowels.min_dip_db", [a](Profile& p) -> double& { return a(p).vowels.min_dip_db; }, "dB", 0, 20,
        "a valley this deep between two peaks separates two vowels; shallower ones merge");
    num("analysis.vowels.min_duration_ms", [a](Profile& p) -> double& { return a(p).vowels.min_duration_ms; }, "ms",
        5, 200, "shorter events are not vowels");
    num("analysis.vowels.max_duration_ms", [a](Profile& p) -> double& { return a(p).vowels.max_duration_ms; }, "ms",
        100, 2000, "longer events are cut to this around their peak");
    num("analysis.vowels.silence_gate_db", [a](Profile& p) -> double& { return a(p).vowels.silence_gate_db; }, "dB",
        5, 80, "a vowel's peak must be within this of the file's reference level");
    num("analysis.vowels.reference_percentile",
        [a](Profile& p) -> double& { return a(p).vowels.reference_percentile; }, "", 0.5, 1,
        "which frame level counts as the file's level (0.95 = loud speech)");
    num("analysis.vowels.onset_drop_db", [a](Profile& p) -> double& { return a(p).vowels.onset_drop_db; }, "dB", 0,
        30, "onsets are moved to where the contour is this far below the peak (derivative extrema land outside the vowel); 0 = off");
    num("analysis.vowels.offset_drop_db", [a](Profile& p) -> double& { return a(p).vowels.offset_drop_db; }, "dB", 0,
        30, "the same for offsets; 0 = off");
    num("analysis.vowels.min_voiced_fraction",
        [a](Profile& p) -> double& { return a(p).vowels.min_voiced_fraction; }, "", 0, 1,
        "share of the vowel's pitch frames that must be voiced (removes noise and fricatives)");
    num("analysis.vowels.max_f0_deviation_st",
        [a](Profile& p) -> double& { return a(p).vowels.max_f0_deviation_st; }, "st", 0, 48,
        "in the voicing check a pitch frame counts as voiced only with F0 within this many semitones of the median "
        "F0 of the file's voiced frames (a stop burst or aspiration tracked near the pitch ceiling is not voicing); 0 = off");
    num("analysis.vowels.f0_band_below_db", [a](Profile& p) -> double& { return a(p).vowels.f0_band_below_db; },
        "dB", 0, 80,
        "max_f0_deviation_st applies only to events whose peak is more than this below the file's reference level: "
        "a louder one is a vowel whose F0 the tracker got wrong (octave or harmonic jump, clipping); 0 = every event");
    num("analysis.pitch.floor_hz", [a](Profile& p) -> double& { return a(p).pitch.floor_hz; }, "Hz", 30, 300,
        "lowest F0 searched (Boersma 1993, Praat's pitch floor)");
    num("analysis.pitch.ceiling_hz", [a](Profile& p) -> double& { return a(p).pitch.ceiling_hz; }, "Hz", 60, 1200,
        "highest F0 searched");
    num("analysis.pitch.hop_ms", [a](Profile& p) -> double& { return a(p).pitch.hop_ms; }, "ms", 2, 50,
        "pitch frame step (10 ms contour)");
    num("analysis.pitch.periods_per_window", [a](Profile& p) -> double& { return a(p).pitch.periods_per_window; },
        "periods", 2, 8, "analysis window length in periods of the pitch floor");
    integer("analysis.pitch.max_candidates", [a](Profile& p) -> int& { return a(p).pitch.max_candidates; }, "", 2,
            30, "pitch candidates kept per frame for the path search");
    num("analysis.pitch.silence_threshold", [a](Profile& p) -> double& { return a(p).pitch.silence_threshold; }, "",
        0, 1, "frames quieter than this share of the global peak are unvoiced");
    num("analysis.pitch.voicing_threshold", [a](Profile& p) -> double& { return a(p).pitch.voicing_threshold; }, "",
        0, 1, "autocorrelation strength needed to call a frame voiced");
    num("analysis.pitch.octave_cost", [a](Profile& p) -> double& { return a(p).pitch.octave_cost; }, "per octave", 0,
        1, "favours higher candidates (Praat's octave cost)");
    num("analysis.pitch.octave_jump_cost", [a](Profile& p) -> double& { return a(p).pitch.octave_jump_cost; }, "", 0,
        2, "cost of a frame-to-frame octave jump in the path");
    num("analysis.pitch.voiced_unvoiced_cost",
        [a](Profile& p) -> double& { return a(p).pitch.voiced_unvoiced_cost; }, "", 0, 2,
        "cost of a voicing transition in the path");
    integer("analysis.pitch.analysis_rate_hz", [a](Profile& p) -> int& { return a(p).pitch.analysis_rate_hz; }, "Hz",
            4000, 48000, "the signal is decimated to about this rate for pitch tracking");
    num("analysis.voice.max_period_factor", [a](Profile& p) -> double& { return a(p).voice.max_period_factor; }, "",
        1.05, 3, "consecutive periods differing more than this factor are skipped in jitter and shimmer (Praat)");
    num("analysis.prominence.pitch_k", [a](Profile& p) -> double& { return a(p).prominence.pitch_k; }, "deviations",
        0, 4, "F0 this many deviations above the utterance centre promotes a vowel one level (paper: 1)");
    num("analysis.prominence.intensity_k", [a](Profile& p) -> double& { return a(p).prominence.intensity_k; },
        "deviations", 0, 4, "the same for peak intensity (paper: 1)");
    num("analysis.prominence.duration_k", [a](Profile& p) -> double& { return a(p).prominence.duration_k; },
        "deviations", 0, 4, "the same for vowel duration (paper: 1)");
    boolean("analysis.prominence.robust", [a](Profile& p) -> bool& { return a(p).prominence.robust; },
            "median and 1.4826 MAD instead of mean and standard deviation, so outliers do not set the scale");
    boolean("analysis.prominence.pitch_detrend", [a](Profile& p) -> bool& { return a(p).prominence.pitch_detrend; },
            "measure F0 against a declination line instead of the utterance mean");
    boolean("analysis.prominence.combined", [a](Profile& p) -> bool& { return a(p).prominence.combined; },
            "one weighted score of local-contrast features, each level_k it passes promotes a level (default); "
            "false = the paper's count of features above pitch_k/intensity_k/duration_k");
    boolean("analysis.prominence.per_locution_group",
            [a](Profile& p) -> bool& { return a(p).prominence.per_locution_group; },
            "z-score the combined score's features against each locution group (vowels between pauses of "
            "groups.locution_pause_ms) instead of the whole file");
    integer("analysis.prominence.context_vowels", [a](Profile& p) -> int& { return a(p).prominence.context_vowels; },
            "vowels", 0, 5, "neighbours on each side that peak intensity and duration are contrasted with; 0 = utterance only");
    integer("analysis.prominence.broadband_context_vowels",
            [a](Profile& p) -> int& { return a(p).prominence.broadband_context_vowels; }, "vowels", 0, 5,
            "neighbours on each side that broadband energy is contrasted with; 0 = utterance only");
    integer("analysis.prominence.pitch_context_vowels",
            [a](Profile& p) -> int& { return a(p).prominence.pitch_context_vowels; }, "vowels", 0, 8,
            "neighbours on each side the F0 peak is contrasted with");
    num("analysis.prominence.intensity_weight", [a](Profile& p) -> double& { return a(p).prominence.intensity_weight; },
        "", 0, 4, "weight of the vowel band's peak level in the combined score");
    num("analysis.prominence.intensity_mean_weight",
        [a](Profile& p) -> double& { return a(p).prominence.intensity_mean_weight; }, "", 0, 4,
        "weight of the mean level over the vowel");
    num("analysis.prominence.broadband_weight", [a](Profile& p) -> double& { return a(p).prominence.broadband_weight; },
        "", 0, 4, "weight of the vowel's whole-band (to 4 kHz) energy against its neighbours' (stressed vowels are louder across the spectrum, and longer)");
    num("analysis.prominence.next_contrast_weight",
        [a](Profile& p) -> double& { return a(p).prominence.next_contrast_weight; }, "", 0, 4,
        "weight of the vowel's mean level above the next vowel's (a stressed vowel is usually followed by a weaker one)");
    num("analysis.prominence.duration_weight", [a](Profile& p) -> double& { return a(p).prominence.duration_weight; },
        "", 0, 4, "weight of the (log) vowel duration");
    num("analysis.prominence.pitch_weight", [a](Profile& p) -> double& { return a(p).prominence.pitch_weight; }, "", 0,
        4, "weight of the F0 peak");
    num("analysis.prominence.voice_weight", [a](Profile& p) -> double& { return a(p).prominence.voice_weight; }, "", 0,
        4, "weight of the harmonics-to-noise ratio (clear, modal voice)");
    num("analysis.prominence.previous_contrast_weight",
        [a](Profile& p) -> double& { return a(p).prominence.previous_contrast_weight; }, "", 0, 4,
        "weight of the vowel's broadband level above the previous vowel's, in the stress score that sets levels 0-2 only");
    num("analysis.prominence.nucleus_weight", [a](Profile& p) -> double& { return a(p).prominence.nucleus_weight; },
        "", 0, 4, "weight of the syllable nucleus's energy (nucleus_db), in the stress score that sets levels 0-2 only");
    num("analysis.prominence.nucleus_drop_db", [a](Profile& p) -> double& { return a(p).prominence.nucleus_drop_db; },
        "dB", 3, 30, "the syllable nucleus is the stretch around the vowel's loudest broadband frame (~8 kHz signal, "
        "envelope.hop_ms / window_ms frames) within this many dB of it, between the neighbouring vowels' peaks");
    num("analysis.prominence.nucleus_accent_weight",
        [a](Profile& p) -> double& { return a(p).prominence.nucleus_accent_weight; }, "", 0, 4,
        "weight of the syllable nucleus's energy (nucleus_db) in the accent score that sets level 3 (it then counts in "
        "the stress score too)");
    boolean("analysis.prominence.nucleus_duration", [a](Profile& p) -> bool& { return a(p).prominence.nucleus_duration; },
            "the duration feature is the syllable nucleus's length instead of the detected vowel's");
    boolean("analysis.prominence.pitch_declination",
            [a](Profile& p) -> bool& { return a(p).prominence.pitch_declination; },
            "the pitch feature is the F0 peak over the syllable nucleus above the tone unit's declination line "
            "(least squares through its vowels' F0 minima) instead of the vowel's F0 peak against its neighbours'");
    num("analysis.prominence.emphasis_weight", [a](Profile& p) -> double& { return a(p).prominence.emphasis_weight; },
        "", 0, 4, "weight of the spectral emphasis (emphasis_db against its context_vowels neighbours), in the stress "
        "score only; 0 = off (cross-validated, it did not hold on human speech)");
    num("analysis.prominence.emphasis_hz", [a](Profile& p) -> double& { return a(p).prominence.emphasis_hz; }, "Hz",
        250, 3000, "spectral emphasis = the vowel's energy above this frequency (4th-order Butterworth high-pass) "
        "minus its whole-band energy");
    num("analysis.prominence.level1_k", [a](Profile& p) -> double& { return a(p).prominence.level1_k; }, "deviations",
        -3, 3, "stress score above which a vowel is at least level 1");
    num("analysis.prominence.level2_k", [a](Profile& p) -> double& { return a(p).prominence.level2_k; }, "deviations",
        -3, 3, "stress score above which a vowel is at least level 2");
    num("analysis.prominence.level3_k", [a](Profile& p) -> double& { return a(p).prominence.level3_k; }, "deviations",
        -3, 3, "accent score (prominence_score) above which a vowel is level 3");
    boolean("analysis.formants.enabled", [a](Profile& p) -> bool& { return a(p).formants.enabled; },
            "measure F1/F2 at each vowel peak (for viseme choice)");
    num("analysis.formants.window_ms", [a](Profile& p) -> double& { return a(p).formants.window_ms; }, "ms", 10, 50,
        "LPC analysis window");
    num("analysis.formants.preemphasis_hz", [a](Profile& p) -> double& { return a(p).formants.preemphasis_hz; }, "Hz",
        0, 200, "pre-emphasis from this frequency");
    integer("analysis.formants.lpc_order", [a](Profile& p) -> int& { return a(p).formants.lpc_order; }, "", 6, 16,
            "LPC order at the formant analysis rate");
    num("analysis.formants.max_bandwidth_hz", [a](Profile& p) -> double& { return a(p).formants.max_bandwidth_hz; },
        "Hz", 100, 1000, "wider resonances are not formants");
    num("analysis.formants.min_f1_hz", [a](Profile& p) -> double& { return a(p).formants.min_f1_hz; }, "Hz", 50, 400,
        "resonances below this are the voice source, not F1");
    integer("analysis.formants.analysis_rate_hz", [a](Profile& p) -> int& { return a(p).formants.analysis_rate_hz; },
            "Hz", 6000, 16000, "the signal is decimated to about this rate for LPC");
    num("analysis.groups.tone_unit_pause_ms", [a](Profile& p) -> double& { return a(p).groups.tone_unit_pause_ms; },
        "ms", 50, 2000, "a gap this long between vowels starts a new tone unit (section 2.2)");
    num("analysis.groups.f0_reset_st", [a](Profile& p) -> double& { return a(p).groups.f0_reset_st; }, "semitones",
        0, 24, "an upward F0 jump this large also starts a tone unit; 0 = off");
    num("analysis.groups.locution_pause_ms", [a](Profile& p) -> double& { return a(p).groups.locution_pause_ms; },
        "ms", 50, 5000, "a gap this long starts a new locution group (Table 1)");

    const std::string forms = "; null, one controller or a list of them (see the top of docs/profile.md)";
    auto role = [&](const char* name, ControllerList Controllers::*member, const std::string& doc) {
        controller(std::string("controllers.") + name, [member](Profile& p) -> ControllerList& { return p.controllers.*member; },
                   doc + forms);
    };
    role("jaw", &Controllers::jaw, "what opens the mouth (section 5.4)");
    role("blink_left", &Controllers::blink_left, "what closes the left eyelid (section 5.2)");
    role("blink_right", &Controllers::blink_right, "what closes the right eyelid");
    role("brow_raise", &Controllers::brow_raise, "what raises the eyebrows (section 5.1)");
    role("brow_frown", &Controllers::brow_frown, "what lowers the eyebrows into a frown (brows.frowns)");
    role("mouth_shape", &Controllers::mouth_shape, "the schwa/U mouth shape laid over the jaw at vowels (section 5.4)");
    role("viseme_aa", &Controllers::viseme_aa, "open vowel shape (as in 'father'), chosen by formants");
    role("viseme_E", &Controllers::viseme_E, "mid front vowel shape ('bed')");
    role("viseme_I", &Controllers::viseme_I, "close front vowel shape ('see')");
    role("viseme_O", &Controllers::viseme_O, "mid back rounded vowel shape ('law')");
    role("viseme_U", &Controllers::viseme_U, "close back rounded vowel shape ('boot')");
    role("viseme_PP", &Controllers::viseme_PP,
         "lips pressed shut, laid over the closed jaw at stop closures and bilabial murmurs (/p b m/)");
    role("viseme_FF", &Controllers::viseme_FF, "lower lip to the upper teeth, at weak frication (/f v/, /th/)");
    role("viseme_SS", &Controllers::viseme_SS, "teeth together, lips apart, at sibilants (/s z sh/)");
    role("viseme_nn", &Controllers::viseme_nn, "tongue up, lips apart, at alveolar and velar murmurs (/n ng/)");
    role("look_up", &Controllers::look_up, "eyes look up by morphs, when gaze.eyes lists no eye joints");
    role("look_down", &Controllers::look_down, "eyes look down by morphs");
    role("look_left", &Controllers::look_left, "eyes look to the character's left by morphs");
    role("look_right", &Controllers::look_right, "eyes look to the character's right by morphs");

    boolean("lipsync.enabled", [](Profile& p) -> bool& { return p.lipsync.enabled; },
            "drive the jaw from the audio amplitude");
    num("lipsync.smoothing_ms", [](Profile& p) -> double& { return p.lipsync.smoothing_ms; }, "ms", 0, 500,
        "sigma of the zero-phase Gaussian smoother (the paper smooths the jaw curve against jitter)");
    num("lipsync.acoustic_smoothing_ms", [](Profile& p) -> double& { return p.lipsync.acoustic_smoothing_ms; }, "ms", 0, 500,
        "the same for the acoustic source, whose jaw speed limit (max_jaw_speed) already bounds jitter: more smoothing "
        "blurs its closures and vowel heights (smoothing_ms stays the amplitude and phone sources')");
    num("lipsync.gate_db", [](Profile& p) -> double& { return p.lipsync.gate_db; }, "dB", -90, 0,
        "level relative to the file's loud speech (95th percentile) below which the jaw is fully closed");
    num("lipsync.silence_floor_db", [](Profile& p) -> double& { return p.lipsync.silence_floor_db; }, "dBFS", -120,
        -20, "absolute level below which the jaw stays closed, so digital silence or a near-silent file never opens it");
    num("lipsync.range_db", [](Profile& p) -> double& { return p.lipsync.range_db; }, "dB", 1, 90,
        "level span above the gate mapped onto jaw openness 0..1");
    num("lipsync.min_open", [](Profile& p) -> double& { return p.lipsync.min_open; }, "", 0, 0.5,
        "openness below which the jaw snaps closed (deadband against flutter)");
    s.push_back({"lipsync.source", Type::Choice, "", 0, 0, {"acoustic", "amplitude", "phonetic", "transcript"},
                 "what moves the mouth: acoustic = the amplitude plus consonants (lips shut on stop closures and "
                 "bilabial murmurs, teeth near together on frication) and vowel height from F1, from the signal "
                 "alone, in any language; amplitude = the paper's jaw from the RMS envelope only (section 5.4); "
                 "phonetic = phones recognised by pocketsphinx (US English); transcript = phones of the run's "
                 "transcript aligned by pocketsphinx (needs --transcript or a manifest transcript). --lipsync and "
                 "--transcript override it",
                 [](const Profile& p) { return json(to_string(p.lipsync.source)); },
                 [](Profile& p, const JsonValue& v) {
                     const std::string c = v.choice({"acoustic", "amplitude", "phonetic", "transcript"});
                     p.lipsync.source = c == "acoustic" ? LipSyncSource::Acoustic : c == "amplitude" ? LipSyncSource::Amplitude
                                      : c == "phonetic" ? LipSyncSource::Phonetic : LipSyncSource::Transcript;
                 }});
    auto lips = [&](const char* key, double LipSyncParams::*member, const char* unit, double lo, double hi, const char* doc) {
        num(std::string("lipsync.") + key, [member](Profile& p) -> double& { return p.lipsync.*member; }, unit, lo, hi, doc);
    };
    lips("vowel_reach_ms", &LipSyncParams::vowel_reach_ms, "ms", 50, 2000,
         "sound farther than this from every detected (voiced) vowel keeps the mouth shut: noise, breath, a hum (acoustic)");
    lips("local_ms", &LipSyncParams::local_ms, "ms", 30, 500,
         "half-width of the window whose loudest frame is the nearby vowel the consonant measures below");
    lips("stop_gap_db", &LipSyncParams::stop_gap_db, "dB", 5, 60,
         "broadband level this far below the nearby vowel is a stop closure: lips shut (acoustic)");
    lips("consonant_db", &LipSyncParams::consonant_db, "dB", 3, 40,
         "the first-formant band (700-1300 Hz) this far below the nearby vowel's is a consonant (acoustic)");
    lips("murmur_db", &LipSyncParams::murmur_db, "dB", 0, 40,
         "a consonant whose balance of low band (60-400 Hz) over first-formant band is this far above the nearby vowel's is a nasal murmur or voice bar");
    lips("labial_upper_db", &LipSyncParams::labial_upper_db, "dB", -40, 20,
         "a murmur whose 2-3 kHz band is at most this over its first-formant band is bilabial (lips shut), else alveolar");
    lips("labial_f2_rise_hz", &LipSyncParams::labial_f2_rise_hz, "Hz", 0, 2000,
         "a murmur the 2-3 kHz band read as alveolar is bilabial (lips shut) when the next vowel's second formant rises "
         "at least this from its onset to its middle (the transition out of the lips' low locus; 0 = off; acoustic)");
    lips("fricative_db", &LipSyncParams::fricative_db, "dB", -30, 40,
         "a consonant whose high band (above 2.5 kHz) is at least this over its first-formant band is a fricative");
    lips("lingual_burst_db", &LipSyncParams::lingual_burst_db, "dB", -40, 40,
         "a closure released into a burst whose high band (above 2.5 kHz) is at least this over its energy below 1.3 kHz (low "
         "and first-formant bands together) was made by the tongue (/t d k g/): the lips stay apart");
    lips("inside_burst_db", &LipSyncParams::inside_burst_db, "dB", -40, 40,
         "the same test on a burst still inside the closure run, in the run's last RMS window, where the sound has come "
         "back (noise_gate_db over the run's quietest frame) but stays under the gate: a weak or masked burst (acoustic)");
    lips("sibilant_db", &LipSyncParams::sibilant_db, "dB", -30, 60,
         "frication whose high band is at least this over its first-formant band is a sibilant (viseme_SS), weaker is viseme_FF");
    lips("consonant_open", &LipSyncParams::consonant_open, "", 0.15, 1,
         "jaw openness on frication and alveolar murmurs (teeth near together, lips apart)");
    lips("min_closure_ms", &LipSyncParams::min_closure_ms, "ms", 10, 300,
         "a lip closure is held at least this long, ending at its release");
    lips("close_ms", &LipSyncParams::close_ms, "ms", 0, 200, "the lips start closing this long before a closure (anticipation)");
    lips("release_ms", &LipSyncParams::release_ms, "ms", 0, 200, "and are open again this long after its release");
    lips("close_vowel_f1_hz", &LipSyncParams::close_vowel_f1_hz, "Hz", 150, 600,
         "F1 of a close vowel (/i/, /u/): the jaw opens close_vowel_open of the way");
    lips("open_vowel_f1_hz", &LipSyncParams::open_vowel_f1_hz, "Hz", 250, 1200, "F1 of an open vowel (/a/): the jaw opens fully");
    lips("close_vowel_open", &LipSyncParams::close_vowel_open, "", 0.1, 1,
         "jaw openness of a close vowel relative to an open one (vowel height from F1, or the phone with the phonetic and "
         "transcript sources; 1 = off)");
    lips("vowel_range_quantile", &LipSyncParams::vowel_range_quantile, "", 0, 0.45,
         "speaker normalisation of vowel height (acoustic): the F1 of the file's detected vowels at this rank quantile from "
         "the bottom and from the top are the speaker's close and open vowels and replace close_vowel_f1_hz and "
         "open_vowel_f1_hz, each weighed against them by vowel_range_prior (0 = off: the fixed anchors)");
    lips("vowel_range_prior", &LipSyncParams::vowel_range_prior, "vowels", 0, 1000,
         "the fixed F1 anchors count as this many vowels against the file's own quantiles, so a file of a few vowels keeps "
         "about the fixed anchors (acoustic)");
    lips("lip_consonant_open", &LipSyncParams::lip_consonant_open, "", 0, 0.5,
         "phonetic and transcript sources: jaw openness on /f v/ (lower lip to the teeth) and /w/ (rounded lips)");
    lips("phone_smoothing_ms", &LipSyncParams::phone_smoothing_ms, "ms", 0, 500,
         "phonetic and transcript sources: sigma of the zero-phase Gaussian over the phones' jaw targets (the acoustic "
         "jaw's smoothing_ms also smooths measurement jitter, which timed phones do not have)");
    lips("diphthong_glide", &LipSyncParams::diphthong_glide, "", 0, 1,
         "phonetic and transcript sources: share of the way from a diphthong's first jaw height to its second "
         "element's (AY AW EY OW OY) that the jaw moves over the vowel (1 = the whole way, 0 = one height)");
    lips("heard_in_silence", &LipSyncParams::heard_in_silence, "", 0, 1,
         "transcript source: over the phones aligned as silence, the jaw is at least this share of the acoustic "
         "source's jaw (the signal's), outside the aligned lip closures: band-limited and coded recordings align "
         "words as a long silence between 30 ms phones (0 = the alignment alone)");
    lips("closure_snap_ms", &LipSyncParams::closure_snap_ms, "ms", 0, 200,
         "transcript source: each aligned /p b m/ claims the nearest lip closure the acoustic source hears within this "
         "of it (one to one) and shuts the lips over its span too (the alignment places a short stop 20-40 ms off, a "
         "whole word 100-200 ms off where the models fit the voice badly; the closure's silence and burst place it); "
         "0 = the alignment alone");
    lips("recognised_vowel_weight", &LipSyncParams::recognised_vowel_weight, "", 0, 1,
         "phonetic source: the jaw is the acoustic source's (its closures and consonants), and on frames of a recognised "
         "vowel where both it and the recognised phones' jaw are open, this share of the phones' vowel height (by the "
         "vowel's identity) is mixed in");
    lips("transcript_vowel_ratio", &LipSyncParams::transcript_vowel_ratio, "", 1.1, 10,
         "transcript source: the transcript's vowel count and the recording's detected vowels (each plus 2) may differ by at "
         "most this factor; a transcript outside it is not this recording's text and is not aligned (the run warns and "
         "recognises the phones instead)");
    lips("transcript_vowels_in_pauses", &LipSyncParams::transcript_vowels_in_pauses, "", 0, 1,
         "transcript source: an alignment that puts more than this share of the detected vowels inside its pauses (150 ms "
         "or more) left speech without text (a transcript of part of the recording, another text): the run warns and "
         "recognises the phones instead");
    lips("noise_percentile", &LipSyncParams::noise_percentile, "", 0, 0.5,
         "each band's steady noise floor, its level at this quantile of the file's frames, is subtracted (in power) before "
         "the consonants are read, so noise under speech does not look like frication (0 = off; acoustic)");
    lips("noise_gate_db", &LipSyncParams::noise_gate_db, "dB", 0, 40,
         "the jaw stays shut below the broadband noise floor (its level at noise_percentile) plus this, so noise under "
         "speech does not open the mouth more often than the clean speech would (acoustic)");
    lips("vowel_core_db", &LipSyncParams::vowel_core_db, "dB", 0, 40,
         "a frame inside a detected vowel and within this of the nearby vowel's level is vowel: never a consonant or a burst "
         "(a close vowel's weak 700-1300 Hz band and bright upper bands would look like frication; 0 = off; acoustic)");
    lips("min_shape_ms", &LipSyncParams::min_shape_ms, "ms", 0, 300,
         "consonant mouth shapes (FF, SS, nn) are held at least this long, centred on the consonant (shorter ones flicker)");
    lips("max_jaw_speed", &LipSyncParams::max_jaw_speed, "1/s", 2, 1000,
         "openness per second the jaw can change by: a larger jump (shut to wide open) passes through in-between heights; "
         "the limit only lowers the curve, so closures stay shut");

    boolean("blinks.enabled", [](Profile& p) -> bool& { return p.blinks.enabled; }, "add spontaneous blinks");
    num("blinks.rate_per_min", [](Profile& p) -> double& { return p.blinks.rate_per_min; }, "blinks/min", 1, 60,
        "spontaneous blink rate; 21.5 is Doughty's conversation median (section 5.2)");
    num("blinks.duration_s", [](Profile& p) -> double& { return p.blinks.duration_s; }, "s", 0.1, 2,
        "one full close and open cycle (the paper's 0.5 s)");
    num("blinks.close_fraction", [](Profile& p) -> double& { return p.blinks.close_fraction; }, "", 0.05, 0.95,
        "share of the cycle spent closing: lids close fast and open slowly");
    s.push_back({"blinks.interval", Type::Choice, "", 0, 0, {"itype", "normal", "jtype"},
                 "inter-blink interval model (Doughty, Table 2): itype = uniform from one blink length, mean "
                 "60/rate (the paper's default), normal = Gaussian, jtype = mostly short with occasional long gaps",
                 [](const Profile& p) { return json(to_string(p.blinks.interval)); },
                 [](Profile& p, const JsonValue& v) {
                     const std::string mode = v.choice({"itype", "normal", "jtype"});
                     p.blinks.interval = mode == "itype"    ? BlinkInterval::IType
                                         : mode == "normal" ? BlinkInterval::Normal
                                                            : BlinkInterval::JType;
                 }});

    boolean("base.enabled", [](Profile& p) -> bool& { return p.base.enabled; },
            "humanoids stand in a relaxed pose computed from the role map (arms at the sides, whatever the bind "
            "pose), breathe and sway; every gesture layers on it. Rigs without mapped arms and head keep their rest pose");
    s.push_back({"base.idle_clip", Type::String, "", 0, 0, {},
                 "a clip of the rig looped as the base instead of the computed pose (\"\" = computed)",
                 [](const Profile& p) { return json(p.base.idle_clip); },
                 [](Profile& p, const JsonValue& v) { p.base.idle_clip = v.string(); }});
    num("base.arm_out_deg", [](Profile& p) -> double& { return p.base.arm_out_deg; }, "deg", 0, 45,
        "upper arms hang this far from straight down, out to the side (relaxed arms: 5-15)");
    num("base.arm_forward_deg", [](Profile& p) -> double& { return p.base.arm_forward_deg; }, "deg", -20, 30,
        "upper arms hang this far forward of straight down");
    num("base.elbow_bend_deg", [](Profile& p) -> double& { return p.base.elbow_bend_deg; }, "deg", 0, 60,
        "elbows bent forward by this much");
    num("base.wrist_bend_deg", [](Profile& p) -> double& { return p.base.wrist_bend_deg; }, "deg", 0, 40,
        "hands bent forward from the forearm by this much");
    num("base.finger_curl_deg", [](Profile& p) -> double& { return p.base.finger_curl_deg; }, "deg", 0, 40,
        "each finger joint below the hands curls by this much (thumbs by half)");
    num("base.breaths_per_min", [](Profile& p) -> double& { return p.base.breaths_per_min; }, "/min", 0, 40,
        "breathing rate of the chest and shoulders; 0 = no breathing");
    num("base.breath_chest_deg", [](Profile& p) -> double& { return p.base.breath_chest_deg; }, "deg", 0, 10,
        "spine and chest lean back by this much at full inhale");
    num("base.breath_shoulder_deg", [](Profile& p) -> double& { return p.base.breath_shoulder_deg; }, "deg", 0, 10,
        "shoulders rise by this much at full inhale");
    boolean("base.breath_at_pauses", [](Profile& p) -> bool& { return p.base.breath_at_pauses; },
            "inhale in the pauses of the speech, just before the next phrase, and exhale through it (false = a "
            "steady rhythm at breaths_per_min)");
    num("base.breath_pause_s", [](Profile& p) -> double& { return p.base.breath_pause_s; }, "s", 0.1, 5,
        "a pause between tone units at least this long takes an inhale (at most one per half breath period)");
    num("base.breath_inhale_s", [](Profile& p) -> double& { return p.base.breath_inhale_s; }, "s", 0.2, 3,
        "an inhale at a pause lasts at most this long, ending as the speech resumes");
    num("base.sway_period_s", [](Profile& p) -> double& { return p.base.sway_period_s; }, "s", 2, 60,
        "period of the slow sway and weight shift of the upper body");
    num("base.sway_deg", [](Profile& p) -> double& { return p.base.sway_deg; }, "deg", 0, 10,
        "amplitude of the sway (side to side; a slower turn at 0.7 of it)");

    for (const CharacterSetInfo& set : character_sets()) {
        const std::string base = std::string("gestures.") + set.name + ".";
        const CharacterSet which = set.set;
        auto field = [which](Profile& p) -> ClipSetParams& { return p.gestures[which]; };
        boolean(base + "enabled", [field](Profile& p) -> bool& { return field(p).enabled; },
                std::string("schedule the ") + set.description + " set");
        s.push_back({base + "library", Type::Choice, "", 0, 0, {"auto", "mix", "only", "off"},
                     "clips of the built-in gesture library (humanoids): auto = when the set lists no clip of the "
                     "rig, mix = together with the rig's clips, only = instead of them, off = never",
                     [field](const Profile& p) { return json(to_string(field(const_cast<Profile&>(p)).library)); },
                     [field](Profile& p, const JsonValue& v) {
                         const std::string use = v.choice({"auto", "mix", "only", "off"});
                         for (LibraryUse u : kLibraryUses)
                             if (use == to_string(u)) field(p).library = u;
                     }});
        names(base + "clips", [field](Profile& p) -> std::vector<std::string>& { return field(p).clips; },
              "the rig's clips this set may play; each must exist in the rig");
        names(base + "nodes", [field](Profile& p) -> std::vector<std::string>& { return field(p).nodes; },
              "the set's mask: nodes its clips may move (empty = every node they key)");
        integer(base + "min_level", [field](Profile& p) -> int& { return field(p).min_level; }, "level", 0, 3,
                "vowels of lower prominence never get a clip of this set");
        num(base + "frequency", [field](Profile& p) -> double& { return field(p).frequency; }, "", 0, 1,
            "share of eligible vowels that get a clip: the paper's 0..1 slider (0 = none, 1 = every vowel)");
        num(base + "min_gap_s", [field](Profile& p) -> double& { return field(p).min_gap_s; }, "s", 0, 10,
            "rest between two clips of this set");
        num(base + "blend_s", [field](Profile& p) -> double& { return field(p).blend_s; }, "s", 0, 5,
            "cross-fade with the rest pose or the previous clip");
        num(base + "amplitude", [field](Profile& p) -> double& { return field(p).amplitude; }, "", 0, 2,
            "scale of the clip's motion away from the rest pose (1 = as authored)");
        num(base + "max_speedup", [field](Profile& p) -> double& { return field(p).max_speedup; }, "", 1, 4,
            "a clip may play up to this much faster to fit before the next event");
        s.push_back({base + "strokes", Type::Strokes, "s", 0, 600, {},
                     "per clip, the time of its stroke (apex); clips not listed use their extras.stroke_s or the "
                     "clip's apex (where the set's joints are turned furthest from the rest pose)",
                     [field](const Profile& p) {
                         json out = json::object();
                         for (const auto& [clip, t] : field(const_cast<Profile&>(p)).strokes) out[clip] = t;
                         return out;
                     },
                     [field](Profile& p, const JsonValue& v) {
                         JsonObject obj = v.object();
                         auto& strokes = field(p).strokes;
                         strokes.clear();
                         for (const std::string& clip : obj.keys()) strokes.emplace_back(clip, obj.get(clip).number(0, 600));
                     }});
        num(base + "other_swings", [field](Profile& p) -> double& { return field(p).other_swings; }, "", 0, 1,
            "a rig clip that swings several times (a double nod, a shake) plays the stroke's swing as authored and "
            "scales its other swings so that none turns further than this share of the stroke, so the stroke on the "
            "vowel reads as the accent (1 = as authored; default 0.6 for the head, 1 for the other sets)");
    }
    s.push_back({"gestures.procedural_head.node", Type::String, "", 0, 0, {},
                 "joint that nods, tilts and turns procedurally when gestures.head.clips is empty (\"\" = off)",
                 [](const Profile& p) { return json(p.gestures.procedural_head.node); },
                 [](Profile& p, const JsonValue& v) { p.gestures.procedural_head.node = v.string(); }});
    num("gestures.procedural_head.nod_deg", [](Profile& p) -> double& { return p.gestures.procedural_head.nod_deg; },
        "deg", 0, 45, "procedural nod: down by this much and back");
    num("gestures.procedural_head.tilt_deg", [](Profile& p) -> double& { return p.gestures.procedural_head.tilt_deg; },
        "deg", 0, 45, "procedural tilt to either side");
    num("gestures.procedural_head.turn_deg", [](Profile& p) -> double& { return p.gestures.procedural_head.turn_deg; },
        "deg", 0, 60, "procedural turn to either side");
    num("gestures.procedural_head.duration_s",
        [](Profile& p) -> double& { return p.gestures.procedural_head.duration_s; }, "s", 0.2, 3,
        "length of one procedural movement (stroke at 40 %)");
    auto lib = [&num](const char* key, double LibraryParams::*member, const char* unit, double lo, double hi,
                      const char* doc) {
        num(std::string("gestures.library.") + key, [member](Profile& p) -> double& { return p.gestures.library.*member; },
            unit, lo, hi, doc);
    };
    lib("head_nod_deg", &LibraryParams::head_nod_deg, "deg", 0, 30, "library nod: the face turns down by this much at the stroke, then back");
    lib("head_tilt_deg", &LibraryParams::head_tilt_deg, "deg", 0, 30, "library head tilt to either side");
    lib("head_turn_deg", &LibraryParams::head_turn_deg, "deg", 0, 45, "library head turn to either side");
    lib("head_shake_deg", &LibraryParams::head_shake_deg, "deg", 0, 30, "library head shake: the first swing (the next two decay to half and a fifth)");
    lib("head_duration_s", &LibraryParams::head_duration_s, "s", 0.3, 3, "length of one library head movement (stroke at 40 %)");
    lib("beat_lift_deg", &LibraryParams::beat_lift_deg, "deg", 0, 90, "library beat, preparation: the elbow flexes by this much, raising the hand into gesture space");
    lib("beat_raise_deg", &LibraryParams::beat_raise_deg, "deg", 0, 60, "library beat, preparation: the upper arm swings forward by this much");
    lib("beat_deg", &LibraryParams::beat_deg, "deg", 0, 45, "library beat, stroke: the forearm beats down by this much on the vowel peak");
    lib("beat_duration_s", &LibraryParams::beat_duration_s, "s", 0.3, 3, "one library beat: preparation 35 %, stroke to 45 %, hold to 60 %, retraction to the base pose");
    lib("posture_lean_deg", &LibraryParams::posture_lean_deg, "deg", 0, 20, "library posture shift: the spine and chest lean by this much");
    lib("posture_twist_deg", &LibraryParams::posture_twist_deg, "deg", 0, 30, "library posture shift: the spine and chest turn by this much about the vertical");
    lib("posture_duration_s", &LibraryParams::posture_duration_s, "s", 1, 20, "one library posture shift, into the new posture and back");
    lib("weight_knee_deg", &LibraryParams::weight_knee_deg, "deg", 0, 30, "library weight shift: the free leg's knee bends by this much (foot kept flat)");
    lib("weight_duration_s", &LibraryParams::weight_duration_s, "s", 1, 20, "one library weight shift, onto one leg and back");
    lib("prominence_amplitude", &LibraryParams::prominence_amplitude, "", 0, 1, "library gestures on a level-2 vowel are this much smaller than on a level-3 one (level 1: twice that)");
    num("gestures.head_repeat", [](Profile& p) -> double& { return p.gestures.head_repeat; }, "", 0, 1,
        "chance that the previous head clip repeats within a locution group (Kendon: the same head movement "
        "recurs within a kinesic unit)");
    s.push_back({"gestures.exclusions", Type::Exclusions, "", 0, 0, {},
                 "pairs that never overlap, e.g. [{\"head\": \"head_nod\", \"arms\": \"arms_head_scratch\"}] (no "
                 "head scratch during a nod, section 4.3)",
                 [](const Profile& p) {
                     json out = json::array();
                     for (const auto& [head, arms] : p.gestures.exclusions) out.push_back(json{{to_string(CharacterSet::head), head}, {to_string(CharacterSet::arms), arms}});
                     return out;
                 },
                 [](Profile& p, const JsonValue& v) {
                     p.gestures.exclusions.clear();
                     for (const JsonValue& item : v.array()) {
                         JsonObject obj = item.object();
                         p.gestures.exclusions.emplace_back(obj.string(to_string(CharacterSet::head)),
                                                            obj.string(to_string(CharacterSet::arms)));
                         obj.finish();
                     }
                 }});
    boolean("gestures.emotion.enabled", [](Profile& p) -> bool& { return p.gestures.emotion; },
            "the vowel's activation scales gesture amplitude and frequency (the paper's planned emotional modelling)");
    num("gestures.emotion.amplitude_min", [](Profile& p) -> double& { return p.gestures.emotion_amplitude_min; }, "",
        0, 2, "amplitude factor at activation -1 (calm)");
    num("gestures.emotion.amplitude_max", [](Profile& p) -> double& { return p.gestures.emotion_amplitude_max; }, "",
        0, 2, "amplitude factor at activation +1 (excited)");
    num("gestures.emotion.frequency_min", [](Profile& p) -> double& { return p.gestures.emotion_frequency_min; }, "",
        0, 1, "frequency factor at activation -1");
    num("gestures.emotion.frequency_max", [](Profile& p) -> double& { return p.gestures.emotion_frequency_max; }, "",
        0, 1, "frequency factor at activation +1");

    boolean("brows.enabled", [](Profile& p) -> bool& { return p.brows.enabled; }, "raise the eyebrows on prominent vowels");
    integer("brows.min_level", [](Profile& p) -> int& { return p.brows.min_level; }, "level", 0, 3,
            "vowels at or above this prominence raise the brows (section 5.1 settled on 2)");
    num("brows.amount", [](Profile& p) -> double& { return p.brows.amount; }, "", 0, 1,
        "how far, as a share of the controller's range: the same every time, as in the paper");
    boolean("brows.pitch_driven", [](Profile& p) -> bool& { return p.brows.pitch_driven; },
            "scale the amount by the vowel's F0 peak against the utterance (future work of 5.1)");
    boolean("brows.frowns", [](Profile& p) -> bool& { return p.brows.frowns; },
            "vowels with falling pitch frown (controllers.brow_frown) instead of raising");
    num("brows.frown_slope_st_per_s", [](Profile& p) -> double& { return p.brows.frown_slope_st_per_s; }, "st/s",
        -200, 0, "F0 slope at or below which a vowel frowns");
    num("brows.rise_s", [](Profile& p) -> double& { return p.brows.rise_s; }, "s", 0.01, 2, "time to the raised pose, ending at the vowel peak");
    num("brows.hold_s", [](Profile& p) -> double& { return p.brows.hold_s; }, "s", 0.01, 2, "time held raised");
    num("brows.fall_s", [](Profile& p) -> double& { return p.brows.fall_s; }, "s", 0.01, 2, "time to come back down");
    num("brows.max_per_minute", [](Profile& p) -> double& { return p.brows.max_per_minute; }, "1/min", 0, 120,
        "at most this many raises per minute of speech and in any 60 s, the highest-ranked kept (0: no cap)");
    num("brows.refractory_s", [](Profile& p) -> double& { return p.brows.refractory_s; }, "s", 0, 30,
        "least time between the peaks of two raises");
    boolean("brows.phrase_starts", [](Profile& p) -> bool& { return p.brows.phrase_starts; },
            "the first candidate vowel of each tone unit ranks as one level more prominent");

    boolean("mouth.enabled", [](Profile& p) -> bool& { return p.mouth.enabled; },
            "lay a mouth shape over the jaw at each vowel (section 5.4)");
    num("mouth.amount", [](Profile& p) -> double& { return p.mouth.amount; }, "", 0, 1, "shape weight at a level-3 vowel");
    boolean("mouth.scale_by_prominence", [](Profile& p) -> bool& { return p.mouth.scale_by_prominence; },
            "level 0 vowels get a third of the amount, level 3 all of it");
    boolean("mouth.visemes", [](Profile& p) -> bool& { return p.mouth.visemes; },
            "choose aa/E/I/O/U from the vowel's formants when controllers.viseme_* are set (beyond the paper)");
    num("mouth.anticipation_ms", [](Profile& p) -> double& { return p.mouth.anticipation_ms; }, "ms", 0, 400,
        "a vowel's shape starts forming this long before its onset, across the consonants before it (coarticulation: "
        "lips round for /u/ during the consonant), never before the previous vowel's peak");

    boolean("gaze.enabled", [](Profile& p) -> bool& { return p.gaze.enabled; }, "shift the gaze between focus points (section 5.3)");
    num("gaze.root_amount", [](Profile& p) -> double& { return p.gaze.root_amount; }, "", 0, 1,
        "share of time spent on the root point, straight ahead to the viewer (Fukayama's gaze amount, 50 %)");
    s.push_back({"gaze.points", Type::GazePoints, "", 0, 0, {},
                 "focus objects: [{\"node\": name} | {\"position\": [x, y, z]}]; none = small aversions around the root",
                 [](const Profile& p) {
                     json out = json::array();
                     for (const GazePoint& g : p.gaze.points)
                         out.push_back(g.node.empty() ? json{{"position", {g.position.x, g.position.y, g.position.z}}}
                                                      : json{{"node", g.node}});
                     return out;
                 },
                 [](Profile& p, const JsonValue& v) {
                     p.gaze.points.clear();
                     for (const JsonValue& item : v.array()) {
                         JsonObject obj = item.object();
                         GazePoint g;
                         if (obj.has("node") == obj.has("position"))
                             item.fail("a gaze point needs exactly one of \"node\" or \"position\"");
                         if (obj.has("node")) g.node = obj.string("node");
                         else g.position = obj.get("position").vec3();
                         obj.finish();
                         p.gaze.points.push_back(g);
                     }
                 }});
    names("gaze.eyes", [](Profile& p) -> std::vector<std::string>& { return p.gaze.eyes; },
          "eye joints turned by look-at; empty = controllers.look_* morphs");
    vec3("gaze.forward", [](Profile& p) -> glm::vec3& { return p.gaze.forward; },
         "the character's facing in scene space: [0, 0, 1] for glTF, [0, 0, -1] for VRM 0.x");
    s.push_back({"gaze.head_node", Type::String, "", 0, 0, {}, "node that joins in large gaze shifts; \"\" = none",
                 [](const Profile& p) { return json(p.gaze.head_node); },
                 [](Profile& p, const JsonValue& v) { p.gaze.head_node = v.string(); }});
    num("gaze.min_hold_s", [](Profile& p) -> double& { return p.gaze.min_hold_s; }, "s", 0.1, 30, "shortest hold on a point");
    num("gaze.max_hold_s", [](Profile& p) -> double& { return p.gaze.max_hold_s; }, "s", 0.1, 30, "longest hold on a point");
    num("gaze.shift_s", [](Profile& p) -> double& { return p.gaze.shift_s; }, "s", 0.01, 0.5, "saccade duration");
    num("gaze.max_yaw_deg", [](Profile& p) -> double& { return p.gaze.max_yaw_deg; }, "deg", 0, 60, "eye turn limit left/right");
    num("gaze.max_pitch_deg", [](Profile& p) -> double& { return p.gaze.max_pitch_deg; }, "deg", 0, 60, "eye turn limit up/down");
    num("gaze.aversion_yaw_deg", [](Profile& p) -> double& { return p.gaze.aversion_yaw_deg; }, "deg", 0, 60,
        "spread of gaze aversions left/right when no points are given");
    num("gaze.aversion_pitch_deg", [](Profile& p) -> double& { return p.gaze.aversion_pitch_deg; }, "deg", 0, 60,
        "spread of gaze aversions up/down");
    num("gaze.head_follow", [](Profile& p) -> double& { return p.gaze.head_follow; }, "", 0, 1,
        "share of a large shift the head joins in with");
    num("gaze.head_follow_above_deg", [](Profile& p) -> double& { return p.gaze.head_follow_above_deg; }, "deg", 0, 90,
        "shifts larger than this move the head");
    num("gaze.snap_to_vowel_s", [](Profile& p) -> double& { return p.gaze.snap_to_vowel_s; }, "s", 0, 2,
        "a shift moves to a vowel onset this close, so gaze changes are timed relative to vowels");

    num("bake.rotation_tolerance_deg", [](Profile& p) -> double& { return p.bake.rotation_tolerance_deg; }, "deg",
        0, 10, "largest rotation error key reduction may introduce (local extrema are always kept)");
    num("bake.translation_tolerance", [](Profile& p) -> double& { return p.bake.translation_tolerance; },
        "rig units", 0, 1, "largest translation error key reduction may introduce");
    num("bake.weight_tolerance", [](Profile& p) -> double& { return p.bake.weight_tolerance; }, "weight", 0, 0.5,
        "largest morph weight error key reduction may introduce");
    return s;
}

const std::vector<KeySpec>& profile_schema() {
    static const std::vector<KeySpec> schema = make_schema();
    return schema;
}

bool is_section(const std::string& path) {
    const std::string prefix = path + ".";
    return std::any_of(profile_schema().begin(), profile_schema().end(),
                       [&](const KeySpec& k) { return k.path.rfind(prefix, 0) == 0; });
}

const KeySpec* find_key(const std::string& path) {
    for (const KeySpec& k : profile_schema())
        if (k.path == path) return &k;
    return nullptr;
}

// Names of the keys allowed directly inside a section, for "did you mean" messages.
std::vector<std::string> keys_in_section(const std::string& section) {
    std::vector<std::string> out;
    const std::string prefix = section.empty() ? "" : section + ".";
    for (const KeySpec& k : profile_schema()) {
        if (k.path.rfind(prefix, 0) != 0) continue;
        std::string rest = k.path.substr(prefix.size());
        rest = rest.substr(0, rest.find('.'));
        if (std::find(out.begin(), out.end(), rest) == out.end()) out.push_back(rest);
    }
    return out;
}

void parse_section(Profile& profile, const JsonValue& value, const std::string& section) {
    JsonObject obj = value.object();
    for (const std::string& key : obj.keys()) {
        const std::string path = section.empty() ? key : section + "." + key;
        const JsonValue child = obj.get(key);
        if (const KeySpec* spec = find_key(path)) {
            spec->set(profile, child);
        } else if (is_section(path)) {
            parse_section(profile, child, path);
        } else {
            child.fail("unknown key" + suggestion(key, keys_in_section(section)));
        }
    }
}

// Shortest text that reads back as the same double, independent of the locale.
std::string shortest(double v) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
    return std::string(buffer, result.ptr);
}

std::string describe_range(const KeySpec& k) {
    std::ostringstream out;
    out.imbue(std::locale::classic());
    switch (k.type) {
    case Type::Number:
    case Type::Integer: out << "[" << shortest(k.min) << ", " << shortest(k.max) << "]"; break;
    case Type::Choice:
        for (std::size_t i = 0; i < k.choices.size(); ++i) out << (i ? " | " : "") << k.choices[i];
        break;
    case Type::Bool: out << "true | false"; break;
    case Type::String: out << "non-empty text"; break;
    case Type::Controller: out << "null | controller | [controller, ...]"; break;
    case Type::Names: out << "[name, ...]"; break;
    case Type::Strokes: out << "{clip: seconds}"; break;
    case Type::Exclusions: out << "[{head, arms}, ...]"; break;
    case Type::GazePoints: out << "[{node} | {position}, ...]"; break;
    case Type::Vec3: out << "[x, y, z]"; break;
    }
    return out.str();
}

const char* type_name(Type t) {
    switch (t) {
    case Type::Bool: return "bool";
    case Type::Number: return "number";
    case Type::Integer: return "integer";
    case Type::String: return "string";
    case Type::Choice: return "choice";
    case Type::Controller: return "controllers";
    case Type::Names: return "names";
    case Type::Strokes: return "object";
    case Type::Exclusions: return "list";
    case Type::GazePoints: return "list";
    case Type::Vec3: return "vector";
    }
    return "";
}

// Ranges that depend on another key, checked once the whole profile is read.
void check_relations(const Profile& p, const JsonValue& root) {
    auto fail = [&root](const std::string& path, const std::string& problem) {
        root.fail_at(path, problem);
    };
    const AnalysisParams& a = p.analysis;
    if (a.filter.high_hz < a.filter.low_hz + 100)
        fail("analysis.filter.high_hz", "must be at least 100 Hz above analysis.filter.low_hz");
    if (a.pitch.ceiling_hz < 2 * a.pitch.floor_hz)
        fail("analysis.pitch.ceiling_hz", "must be at least twice analysis.pitch.floor_hz");
    if (a.groups.locution_pause_ms < a.groups.tone_unit_pause_ms)
        fail("analysis.groups.locution_pause_ms", "must not be shorter than analysis.groups.tone_unit_pause_ms");
    if (p.gaze.max_hold_s < p.gaze.min_hold_s)
        fail("gaze.max_hold_s", "must not be shorter than gaze.min_hold_s");
    if (p.gestures.emotion_amplitude_max < p.gestures.emotion_amplitude_min)
        fail("gestures.emotion.amplitude_max", "must not be below gestures.emotion.amplitude_min");
    if (p.gestures.emotion_frequency_max < p.gestures.emotion_frequency_min)
        fail("gestures.emotion.frequency_max", "must not be below gestures.emotion.frequency_min");
    if (!(a.prominence.level1_k <= a.prominence.level2_k && a.prominence.level2_k <= a.prominence.level3_k))
        fail("analysis.prominence.level3_k", "level1_k <= level2_k <= level3_k must hold");
    if (p.lipsync.open_vowel_f1_hz < p.lipsync.close_vowel_f1_hz + 100)
        fail("lipsync.open_vowel_f1_hz", "must be at least 100 Hz above lipsync.close_vowel_f1_hz");
    if (a.vowels.max_duration_ms <= a.vowels.min_duration_ms)
        fail("analysis.vowels.max_duration_ms", "must be longer than analysis.vowels.min_duration_ms");
}

}  // namespace

Profile parse_profile(const std::string& json_text, const std::string& source_name) {
    const JsonDocument doc = JsonDocument::parse(json_text, source_name, ErrorKind::Profile);
    Profile profile;
    // The preset is the base every other analysis key overrides, wherever it appears in the file.
    const auto& root = doc.root().raw();
    if (root.is_object() && root.contains("analysis") && root["analysis"].is_object() &&
        root["analysis"].value("preset", std::string()) == "paper")
        profile.analysis = paper_analysis_params();
    parse_section(profile, doc.root(), "");
    check_relations(profile, doc.root());
    return profile;
}

Profile load_profile(const std::filesystem::path& path) {
    return parse_profile(read_text_file(path, ErrorKind::Profile, "profile"), path.string());
}

void check_profile_against_rig(const Profile& profile, const Rig& rig) {
    std::vector<std::string> problems;
    std::vector<std::string> node_names, morph_names;
    for (const RigNode& n : rig.nodes)
        if (!n.name.empty()) node_names.push_back(n.name);
    for (const RigMesh& m : rig.meshes)
        for (const std::string& t : m.target_names)
            if (std::find(morph_names.begin(), morph_names.end(), t) == morph_names.end()) morph_names.push_back(t);

    std::vector<std::string> clip_names;
    for (const RigClip& c : rig.clips) clip_names.push_back(c.name);
    auto need_node = [&](const std::string& name, const std::string& path) {
        if (const auto index = node_index_reference(name); index && *index >= rig.nodes.size())
            problems.push_back(path + ": node index " + name + " is out of range (the rig has " +
                               std::to_string(rig.nodes.size()) + " nodes, #0 to #" +
                               std::to_string(rig.nodes.size() - 1) + ")");
        else if (rig.find_node(name) < 0)
            problems.push_back(path + ": the rig has no node \"" + name + "\"" + suggestion(name, node_names));
    };
    auto need_clip = [&](const std::string& name, const std::string& path) {
        if (rig.find_clip(name) < 0)
            problems.push_back(path + ": the rig has no clip \"" + name + "\"" + suggestion(name, clip_names));
    };

    const Controllers& cs = profile.controllers;
    for (const ControllerList* list : {&cs.jaw, &cs.blink_left, &cs.blink_right, &cs.brow_raise, &cs.brow_frown,
                                       &cs.mouth_shape, &cs.viseme_aa, &cs.viseme_E, &cs.viseme_I, &cs.viseme_O,
                                       &cs.viseme_U, &cs.viseme_PP, &cs.viseme_FF, &cs.viseme_SS, &cs.viseme_nn, &cs.look_up, &cs.look_down, &cs.look_left, &cs.look_right}) {
        for (const Controller& c : *list) {
            if (c.kind == Controller::Kind::Morph && rig.morph_target_users(c.target).empty())
                problems.push_back(c.json_path + ".morph: the rig has no morph target \"" + c.target + "\"" +
                                   suggestion(c.target, morph_names));
            if (c.kind == Controller::Kind::NodeRotation || c.kind == Controller::Kind::NodeTranslation)
                need_node(c.target, c.json_path + ".node");
        }
    }
    for (const CharacterSetInfo& info : character_sets()) {
        const ClipSetParams* set = &(profile.gestures.*info.params);
        const std::string base = std::string("gestures.") + info.name;
        for (std::size_t i = 0; i < set->clips.size(); ++i)
            need_clip(set->clips[i], base + ".clips[" + std::to_string(i) + "]");
        for (std::size_t i = 0; i < set->nodes.size(); ++i)
            need_node(set->nodes[i], base + ".nodes[" + std::to_string(i) + "]");
        for (const auto& [clip, t] : set->strokes) need_clip(clip, base + ".strokes." + clip);
    }
    for (std::size_t i = 0; i < profile.gestures.exclusions.size(); ++i) {
        need_clip(profile.gestures.exclusions[i].first,
                  "gestures.exclusions[" + std::to_string(i) + "]." + to_string(CharacterSet::head));
        need_clip(profile.gestures.exclusions[i].second,
                  "gestures.exclusions[" + std::to_string(i) + "]." + to_string(CharacterSet::arms));
    }
    for (std::size_t i = 0; i < profile.gaze.eyes.size(); ++i)
        need_node(profile.gaze.eyes[i], "gaze.eyes[" + std::to_string(i) + "]");
    for (std::size_t i = 0; i < profile.gaze.points.size(); ++i)
        if (!profile.gaze.points[i].node.empty())
            need_node(profile.gaze.points[i].node, "gaze.points[" + std::to_string(i) + "].node");
    if (!profile.gaze.head_node.empty()) need_node(profile.gaze.head_node, "gaze.head_node");
    if (!profile.gestures.procedural_head.node.empty())
        need_node(profile.gestures.procedural_head.node, "gestures.procedural_head.node");
    if (!profile.base.idle_clip.empty()) need_clip(profile.base.idle_clip, "base.idle_clip");
    if (problems.empty()) return;
    std::string message = "profile does not fit rig " + rig.source.string() + ":";
    for (const std::string& p : problems) message += "\n  " + p;
    throw Error(ErrorKind::Profile, message);
}

std::string profile_to_json(const Profile& profile) {
    json root = json::object();
    for (const KeySpec& k : profile_schema()) {
        json* node = &root;
        std::string rest = k.path;
        for (std::size_t dot; (dot = rest.find('.')) != std::string::npos; rest = rest.substr(dot + 1))
            node = &(*node)[rest.substr(0, dot)];
        (*node)[rest] = k.get(profile);
    }
    return root.dump(2) + "\n";
}

std::vector<ProfileKey> profile_keys() {
    std::vector<ProfileKey> keys;
    for (const KeySpec& k : profile_schema()) keys.push_back({k.path, type_name(k.type), k.min, k.max, k.choices});
    return keys;
}

std::string reference_profile_json() {
    const Profile defaults;
    json root = json::object();
    root["$comment"] =
        "promanim reference profile: every key with its default. Keys starting with '$' are comments. "
        "Generated by `promanim reference-profile`; docs/profile.md explains each key.";
    for (const KeySpec& k : profile_schema()) {
        json* node = &root;
        std::string rest = k.path;
        for (std::size_t dot; (dot = rest.find('.')) != std::string::npos; rest = rest.substr(dot + 1)) {
            node = &(*node)[rest.substr(0, dot)];
        }
        std::string comment = k.doc;
        if (!k.unit.empty()) comment += "; unit: " + k.unit;
        comment += "; range: " + describe_range(k);
        (*node)["$" + rest] = comment;
        (*node)[rest] = k.get(defaults);
    }
    return root.dump(2) + "\n";
}

std::string reference_profile_markdown() {
    const Profile defaults;
    std::string out = "| key | type | default | unit | range | meaning |\n|---|---|---|---|---|---|\n";
    for (const KeySpec& k : profile_schema()) {
        std::string doc = k.doc;
        std::string range = describe_range(k);
        for (std::string* cell : {&doc, &range}) {
            for (std::size_t pos = 0; (pos = cell->find('|', pos)) != std::string::npos; pos += 2)
                cell->replace(pos, 1, "\\|");
        }
        out += "| `" + k.path + "` | " + type_name(k.type) + " | `" + k.get(defaults).dump() + "` | " + k.unit +
               " | " + range + " | " + doc + " |\n";
    }
    return out;
}

}  // namespace promanim
