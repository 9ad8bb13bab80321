// The stress-tagging framework as files speech people open: JSON (schema in docs/analysis.md, read by
// ../shared/corpus-dev/score.py), CSV, a Praat TextGrid and an Audacity label track. Numbers go through
// std::to_chars with fixed precision: independent of the locale and byte-identical across runs.
#include <charconv>
#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>
#include <string_view>
#include <type_traits>

#include "promanim/analysis.hpp"
#include "common/parallel.hpp"

namespace promanim {

namespace {
// A number with fixed decimals through std::to_chars, "null" when not finite, and a negative zero (or a
// value that rounds to zero) written as 0.000...
struct Num {
    double x;
    int precision;
};
Num num(double x, int precision) { return {x, precision}; }
// An optional number, or `none` when empty.
struct Opt {
    const std::optional<double>& x;
    int precision;
    const char* none;
};
Opt opt(const std::optional<double>& x, int precision, const char* none = "null") { return {x, precision, none}; }

// What std::ostringstream did here, appending to one string: no locale, no virtual calls, no copy of
// the whole text at the end. Integers as std::to_chars writes them (the classic locale's digits).
class Text {
public:
    explicit Text(std::size_t chars = 0) { s_.reserve(chars); }
    void reserve(std::size_t chars) { s_.reserve(chars); }
    Text& operator<<(const char* v) {
        s_ += v;
        return *this;
    }
    Text& operator<<(const std::string& v) {
        s_ += v;
        return *this;
    }
    Text& operator<<(char v) {
        s_ += v;
        return *this;
    }
    template <class T>
        requires(std::is_integral_v<T> && !std::is_same_v<T, char> && !std::is_same_v<T, bool>)
    Text& operator<<(T v) {
        char buf[24];
        const auto r = std::to_chars(buf, buf + sizeof buf, v);
        s_.append(buf, r.ptr);
        return *this;
    }
    Text& operator<<(const Num& n) {
        if (!std::isfinite(n.x)) return *this << "null";
        char buf[64];
        const auto r = std::to_chars(buf, buf + sizeof buf, n.x, std::chars_format::fixed, n.precision);
        const std::string_view v(buf, static_cast<std::size_t>(r.ptr - buf));
        if (v == "-0" || v.find_first_not_of("-0.") == std::string_view::npos) {
            s_ += '0';
            if (n.precision > 0) s_.append(1, '.').append(static_cast<std::size_t>(n.precision), '0');
        } else {
            s_.append(v);
        }
        return *this;
    }
    Text& operator<<(const Opt& o) { return o.x ? *this << num(*o.x, o.precision) : *this << o.none; }
    std::string str() && { return std::move(s_); }

private:
    std::string s_;
};

std::string quoted(const std::string& s) {
    std::string o = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') o += '\\', o += c;
        else if (static_cast<unsigned char>(c) < 0x20) {
            char b[8];
            std::snprintf(b, sizeof b, "\\u%04x", c);
            o += b;
        } else o += c;
    }
    return o + "\"";
}
struct ContourJson {
    const Contour& c;
    int precision;
    bool zero_is_null;
};
Text& operator<<(Text& o, const ContourJson& j) {
    o << "{\"start\": " << num(j.c.start_s, 4) << ", \"step\": " << num(j.c.step_s, 4) << ", \"values\": [";
    for (std::size_t i = 0; i < j.c.values.size(); ++i) {
        if (i) o << ", ";
        if (j.zero_is_null && j.c.values[i] <= 0.0f) o << "null";
        else o << num(j.c.values[i], j.precision);
    }
    return o << "]}";
}
ContourJson contour_json(const Contour& c, int precision, bool zero_is_null) { return {c, precision, zero_is_null}; }

// Vowel i's object, after the separator that precedes it.
void vowel_json(Text& o, const Vowel& v, std::size_t i) {
    o << (i ? ",\n" : "\n") << "    {\"index\": " << i << ", \"onset\": " << num(v.onset_s, 4)
      << ", \"offset\": " << num(v.offset_s, 4) << ", \"peak\": " << num(v.peak_s, 4)
      << ", \"duration\": " << num(v.duration_s(), 4) << ", \"f0_hz\": " << opt(v.f0_mean_hz, 2)
      << ", \"f0_min_hz\": " << opt(v.f0_min_hz, 2) << ", \"f0_max_hz\": " << opt(v.f0_max_hz, 2)
      << ", \"f0_slope_st_per_s\": " << opt(v.f0_slope_st_per_s, 2)
      << ", \"intensity_db\": " << num(v.intensity_db, 2) << ", \"intensity_mean_db\": " << num(v.intensity_mean_db, 2)
      << ", \"broadband_db\": " << num(v.broadband_db, 2) << ", \"nucleus_db\": " << num(v.nucleus_db, 2)
      << ", \"nucleus_onset\": " << num(v.nucleus_onset_s, 4) << ", \"nucleus_offset\": " << num(v.nucleus_offset_s, 4)
      << ", \"nucleus_f0_max_hz\": " << opt(v.nucleus_f0_max_hz, 2)
      << ", \"emphasis_db\": " << opt(v.emphasis_db, 2)
      << ", \"jitter\": " << opt(v.jitter_local, 5) << ", \"shimmer\": " << opt(v.shimmer_local, 5)
      << ", \"hnr_db\": " << opt(v.hnr_db, 2) << ", \"activation\": " << num(v.activation, 3)
      << ", \"evaluation\": " << num(v.evaluation, 3) << ", \"prominence\": " << v.prominence
      << ", \"prominence_score\": " << num(v.prominence_score, 3) << ", \"f1_hz\": " << opt(v.f1_hz, 1)
      << ", \"f2_hz\": " << opt(v.f2_hz, 1) << ", \"vowel_class\": " << quoted(vowel_class(v))
      << ", \"tone_unit\": " << v.tone_unit << ", \"locution_group\": " << v.locution_group
      << ",\n     \"f0_contour\": " << contour_json(v.f0_contour, 2, true)
      << ",\n     \"intensity_contour\": " << contour_json(v.intensity_contour, 2, false) << "}";
}

std::string to_json(const SpeechAnalysis& a, const std::string& name, unsigned threads) {
    std::size_t values = 0;  // about 8 characters a contour value and 900 the rest of a vowel
    for (const Vowel& v : a.vowels) values += v.f0_contour.values.size() + v.intensity_contour.values.size();
    Text o(4096 + 8 * values + 900 * a.vowels.size() + 120 * (a.tone_units.size() + a.locution_groups.size() + a.phones.size()));
    o << "{\n  \"format\": \"promanim-tags\",\n  \"version\": 1,\n  \"audio\": " << quoted(name)
      << ",\n  \"sample_rate\": " << a.sample_rate_hz << ",\n  \"duration_s\": " << num(a.duration_s, 4)
      << ",\n  \"vowels\": [";
    // The vowels (most of the text) in contiguous ranges side by side, each range into its own text,
    // appended in order: the same bytes for every thread count.
    constexpr std::size_t kMinVowelsPerThread = 1024;
    const std::size_t n = a.vowels.size();
    const std::size_t ranges = std::min<std::size_t>(std::max(1u, threads), std::max<std::size_t>(1, n / kMinVowelsPerThread));
    std::vector<Text> parts(ranges - 1);
    std::vector<std::function<void()>> tasks;
    for (std::size_t r = 0; r < ranges; ++r) {
        const std::size_t begin = n * r / ranges, end = n * (r + 1) / ranges;
        Text* part = r == 0 ? &o : &parts[r - 1];
        tasks.emplace_back([&a, part, begin, end, r, ranges] {
            if (r > 0) {
                std::size_t chars = 0;
                for (std::size_t i = begin; i < end; ++i)
                    chars += 900 + 8 * (a.vowels[i].f0_contour.values.size() + a.vowels[i].intensity_contour.values.size());
                part->reserve(chars);
            }
            for (std::size_t i = begin; i < end; ++i) vowel_json(*part, a.vowels[i], i);
        });
    }
    run_tasks(static_cast<unsigned>(ranges), tasks);
    for (Text& part : parts) o << std::move(part).str();
    o << (a.vowels.empty() ? "]" : "\n  ]") << ",\n  \"tone_units\": [";
    for (std::size_t i = 0; i < a.tone_units.size(); ++i) {
        const ToneUnit& t = a.tone_units[i];
        o << (i ? ",\n" : "\n") << "    {\"id\": " << i << ", \"start\": " << num(t.start_s, 4) << ", \"end\": " << num(t.end_s, 4)
          << ", \"first_vowel\": " << t.first_vowel << ", \"vowel_count\": " << t.vowel_count
          << ", \"locution_group\": " << t.locution_group << "}";
    }
    o << (a.tone_units.empty() ? "]" : "\n  ]") << ",\n  \"locution_groups\": [";
    for (std::size_t i = 0; i < a.locution_groups.size(); ++i) {
        const LocutionGroup& g = a.locution_groups[i];
        o << (i ? ",\n" : "\n") << "    {\"id\": " << i << ", \"start\": " << num(g.start_s, 4) << ", \"end\": " << num(g.end_s, 4)
          << ", \"first_tone_unit\": " << g.first_tone_unit << ", \"tone_unit_count\": " << g.tone_unit_count << "}";
    }
    o << (a.locution_groups.empty() ? "]" : "\n  ]");
    // The phonetic and transcript lip sync's phones (ARPAbet, SIL = silence); absent for the other sources.
    if (!a.phones.empty()) {
        o << ",\n  \"phones\": [";
        for (std::size_t i = 0; i < a.phones.size(); ++i)
            o << (i ? ",\n" : "\n") << "    {\"phone\": " << quoted(a.phones[i].phone) << ", \"start\": " << num(a.phones[i].start_s, 3)
              << ", \"end\": " << num(a.phones[i].end_s, 3) << "}";
        o << "\n  ]";
    }
    o << ",\n  \"warnings\": [";
    for (std::size_t i = 0; i < a.warnings.size(); ++i) o << (i ? ", " : "") << quoted(a.warnings[i]);
    o << "]\n}\n";
    return std::move(o).str();
}

std::string to_csv(const SpeechAnalysis& a) {
    Text o;
    o << "index,onset,offset,peak,duration,f0_hz,f0_min_hz,f0_max_hz,f0_slope_st_per_s,intensity_db,"
         "intensity_mean_db,broadband_db,nucleus_db,emphasis_db,jitter,shimmer,hnr_db,activation,evaluation,prominence,tone_unit,locution_group,"
         "prominence_score,f1_hz,f2_hz,vowel_class\n";
    for (std::size_t i = 0; i < a.vowels.size(); ++i) {
        const Vowel& v = a.vowels[i];
        o << i << ',' << num(v.onset_s, 4) << ',' << num(v.offset_s, 4) << ',' << num(v.peak_s, 4) << ','
          << num(v.duration_s(), 4) << ',' << opt(v.f0_mean_hz, 2, "") << ',' << opt(v.f0_min_hz, 2, "") << ','
          << opt(v.f0_max_hz, 2, "") << ',' << opt(v.f0_slope_st_per_s, 2, "") << ',' << num(v.intensity_db, 2) << ','
          << num(v.intensity_mean_db, 2) << ',' << num(v.broadband_db, 2) << ',' << num(v.nucleus_db, 2) << ','
          << opt(v.emphasis_db, 2, "") << ',' << opt(v.jitter_local, 5, "") << ',' << opt(v.shimmer_local, 5, "") << ','
          << opt(v.hnr_db, 2, "") << ',' << num(v.activation, 3) << ',' << num(v.evaluation, 3) << ','
          << v.prominence << ',' << v.tone_unit << ',' << v.locution_group << ',' << num(v.prominence_score, 3) << ','
          << opt(v.f1_hz, 1, "") << ',' << opt(v.f2_hz, 1, "") << ',' << vowel_class(v) << '\n';
    }
    return std::move(o).str();
}

// The interval labels were written with std::quoted (argument-dependent lookup picked it over quoted()
// for a non-const string): '"' and '\\' escaped by a backslash, nothing else.
std::string std_quoted(const std::string& s) {
    std::string o = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') o += '\\';
        o += c;
    }
    return o + "\"";
}

struct Span {
    double a, b;
    std::string label;
};

// Intervals tiling [0, xmax]: the labelled spans with empty intervals in every gap.
void tier(Text& o, int index, const std::string& name, const std::vector<Span>& spans, double xmax) {
    std::vector<Span> iv;
    double t = 0.0;
    for (const Span& s : spans) {
        const double a = std::max(s.a, t), b = std::min(s.b, xmax);
        if (b <= a) continue;
        if (a > t) iv.push_back({t, a, ""});
        iv.push_back({a, b, s.label});
        t = b;
    }
    if (t < xmax || iv.empty()) iv.push_back({t, xmax, ""});
    o << "    item [" << index << "]:\n        class = \"IntervalTier\"\n        name = " << quoted(name)
      << "\n        xmin = 0\n        xmax = " << num(xmax, 4) << "\n        intervals: size = " << iv.size() << "\n";
    for (std::size_t i = 0; i < iv.size(); ++i)
        o << "        intervals [" << i + 1 << "]:\n            xmin = " << num(iv[i].a, 4) << "\n            xmax = "
          << num(iv[i].b, 4) << "\n            text = " << std_quoted(iv[i].label) << "\n";
}

std::string to_textgrid(const SpeechAnalysis& a) {
    double xmax = a.duration_s;
    for (const Vowel& v : a.vowels) xmax = std::max(xmax, v.offset_s);
    if (xmax <= 0.0) xmax = 0.0001;  // Praat needs xmax > xmin
    std::vector<Span> vs, tu, lg;
    for (const Vowel& v : a.vowels) vs.push_back({v.onset_s, v.offset_s, std::to_string(v.prominence)});
    for (std::size_t i = 0; i < a.tone_units.size(); ++i) tu.push_back({a.tone_units[i].start_s, a.tone_units[i].end_s, "TU" + std::to_string(i)});
    for (std::size_t i = 0; i < a.locution_groups.size(); ++i)
        lg.push_back({a.locution_groups[i].start_s, a.locution_groups[i].end_s, "LG" + std::to_string(i)});
    Text o;
    o << "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\nxmin = 0\nxmax = " << num(xmax, 4)
      << "\ntiers? <exists>\nsize = 3\nitem []:\n";
    tier(o, 1, "vowels", vs, xmax);
    tier(o, 2, "tone units", tu, xmax);
    tier(o, 3, "locution groups", lg, xmax);
    return std::move(o).str();
}

std::string to_audacity(const SpeechAnalysis& a) {
    Text o;
    for (const Vowel& v : a.vowels)
        o << num(v.onset_s, 6) << '\t' << num(v.offset_s, 6) << "\tP" << v.prominence << " TU" << v.tone_unit << '\n';
    return std::move(o).str();
}
}  // namespace

std::string export_tags(const SpeechAnalysis& analysis, TagFormat format, const std::string& audio_name, unsigned threads) {
    switch (format) {
    case TagFormat::Json: return to_json(analysis, audio_name, threads);
    case TagFormat::Csv: return to_csv(analysis);
    case TagFormat::TextGrid: return to_textgrid(analysis);
    case TagFormat::Audacity: return to_audacity(analysis);
    }
    return {};
}

}  // namespace promanim
