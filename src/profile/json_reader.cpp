#include "profile/json_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

#include <glm/geometric.hpp>

namespace promanim {

namespace {

std::string child_path(const std::string& parent, const std::string& key) {
    return parent.empty() ? key : parent + "." + key;
}

std::string format_number(double v) {
    std::ostringstream out;
    out.imbue(std::locale::classic());
    out << v;
    return out.str();
}

// Optimal string alignment distance, case-insensitive: a swapped pair ("fsp" for "fps") is one edit,
// the most common typo in hand-written keys.
std::size_t edit_distance(const std::string& a, const std::string& b) {
    auto same = [](char x, char y) {
        return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
    };
    std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
    for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
    for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        for (std::size_t j = 1; j <= b.size(); ++j) {
            d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (same(a[i - 1], b[j - 1]) ? 0 : 1)});
            if (i > 1 && j > 1 && same(a[i - 1], b[j - 2]) && same(a[i - 2], b[j - 1]))
                d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
        }
    }
    return d[a.size()][b.size()];
}

}  // namespace

void JsonValue::fail(const std::string& problem) const {
    throw Error(context_->kind, context_->source + ": " + (path_.empty() ? "(top level)" : path_) + ": " + problem);
}

void JsonValue::fail_at(const std::string& path, const std::string& problem) const {
    throw Error(context_->kind, context_->source + ": " + path + ": " + problem);
}

std::string JsonValue::type_name() const {
    switch (value_->type()) {
    case nlohmann::ordered_json::value_t::null: return "null";
    case nlohmann::ordered_json::value_t::object: return "an object";
    case nlohmann::ordered_json::value_t::array: return "an array";
    case nlohmann::ordered_json::value_t::string: return "a string";
    case nlohmann::ordered_json::value_t::boolean: return "a boolean";
    case nlohmann::ordered_json::value_t::number_integer:
    case nlohmann::ordered_json::value_t::number_unsigned:
    case nlohmann::ordered_json::value_t::number_float: return "a number";
    default: return "an unsupported value";
    }
}

JsonObject JsonValue::object() const {
    if (!value_->is_object()) fail("expected an object, got " + type_name());
    return JsonObject(*this);
}

double JsonValue::number(double lo, double hi) const {
    if (!value_->is_number()) fail("expected a number, got " + type_name());
    const double v = value_->get<double>();
    if (!(v >= lo && v <= hi))
        fail("value " + format_number(v) + " is out of range [" + format_number(lo) + ", " + format_number(hi) + "]");
    return v;
}

double JsonValue::integer(double lo, double hi) const {
    const double v = number(lo, hi);
    if (std::floor(v) != v) fail("expected a whole number, got " + format_number(v));
    return v;
}

bool JsonValue::boolean() const {
    if (!value_->is_boolean()) fail("expected true or false, got " + type_name());
    return value_->get<bool>();
}

std::string JsonValue::string() const {
    if (!value_->is_string()) fail("expected a string, got " + type_name());
    return value_->get<std::string>();
}

std::string JsonValue::non_empty_string() const {
    std::string s = string();
    if (s.empty()) fail("expected a non-empty string");
    return s;
}

std::string JsonValue::choice(const std::vector<std::string>& choices) const {
    const std::string s = string();
    if (std::find(choices.begin(), choices.end(), s) != choices.end()) return s;
    std::string list;
    for (const std::string& c : choices) list += (list.empty() ? "\"" : ", \"") + c + "\"";
    fail("\"" + s + "\" is not one of " + list);
}

std::vector<JsonValue> JsonValue::array() const {
    if (!value_->is_array()) fail("expected an array, got " + type_name());
    std::vector<JsonValue> items;
    for (std::size_t i = 0; i < value_->size(); ++i)
        items.emplace_back(&(*value_)[i], path_ + "[" + std::to_string(i) + "]", context_);
    return items;
}

glm::vec3 JsonValue::vec3() const {
    const std::vector<JsonValue> items = array();
    if (items.size() != 3) fail("expected 3 numbers [x, y, z], got " + std::to_string(items.size()));
    return glm::vec3(static_cast<float>(items[0].number(-1e6, 1e6)), static_cast<float>(items[1].number(-1e6, 1e6)),
                     static_cast<float>(items[2].number(-1e6, 1e6)));
}

JsonValue JsonValue::child(const std::string& key) const {
    return JsonValue(&value_->at(key), child_path(path_, key), context_);
}

JsonValue JsonObject::get(const std::string& key) {
    read_.insert(key);
    if (!has(key)) value_.fail("missing required key \"" + key + "\"");
    return value_.child(key);
}

std::vector<std::string> JsonObject::keys() const {
    std::vector<std::string> out;
    for (const auto& item : value_.raw().items())
        if (item.key().empty() || item.key()[0] != '$') out.push_back(item.key());
    return out;
}

std::string JsonObject::string(const std::string& key) { return get(key).non_empty_string(); }

double JsonObject::number(const std::string& key, double fallback, double lo, double hi) {
    return has(key) ? get(key).number(lo, hi) : fallback;
}

std::string JsonObject::choice(const std::string& key, const std::string& fallback,
                               const std::vector<std::string>& choices) {
    return has(key) ? get(key).choice(choices) : fallback;
}

glm::vec3 JsonObject::unit_vec3(const std::string& key, glm::vec3 fallback) {
    if (!has(key)) return fallback;
    const JsonValue v = get(key);
    const glm::vec3 axis = v.vec3();
    if (glm::length(axis) < 1e-6f) v.fail("the axis must not be zero");
    return glm::normalize(axis);
}

void JsonObject::finish() const {
    std::vector<std::string> known(read_.begin(), read_.end());
    for (const std::string& key : keys()) {
        if (read_.count(key) == 0) value_.child(key).fail("unknown key" + suggestion(key, known));
    }
}

JsonDocument JsonDocument::parse(const std::string& text, const std::string& source, ErrorKind kind) {
    JsonDocument doc;
    doc.context_ = std::make_shared<const JsonContext>(JsonContext{source, kind});
    try {
        doc.json_ = std::make_shared<const nlohmann::ordered_json>(nlohmann::ordered_json::parse(text));
    } catch (const nlohmann::ordered_json::parse_error& e) {
        // e.byte is 1-based; turn it into line:column, which editors jump to.
        std::size_t line = 1, column = 1;
        for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
            if (text[i] == '\n') {
                ++line;
                column = 1;
            } else {
                ++column;
            }
        }
        std::string what = e.what();
        const std::size_t colon = what.find("parse error");
        if (colon != std::string::npos) what = what.substr(colon);
        throw Error(kind, source + ":" + std::to_string(line) + ":" + std::to_string(column) +
                              ": not valid JSON (" + what + ")");
    } catch (const nlohmann::ordered_json::exception& e) {
        // Found by fuzzing (tests/data/fuzz-regressions/profile-number-overflow.json): a number too large for a
        // double ("1e3081") is syntactically valid JSON, so nlohmann throws out_of_range (406), not
        // parse_error; it escaped as an internal error (exit 70) instead of a profile error.
        std::string what = e.what();
        if (const std::size_t bracket = what.find("] "); bracket != std::string::npos) what = what.substr(bracket + 2);
        throw Error(kind, source + ": not usable JSON (" + what + ")");
    }
    return doc;
}

std::string suggestion(const std::string& given, const std::vector<std::string>& candidates) {
    const std::string* best = nullptr;
    std::size_t best_distance = 0;
    for (const std::string& c : candidates) {
        const std::size_t d = edit_distance(given, c);
        if (best == nullptr || d < best_distance) {
            best = &c;
            best_distance = d;
        }
    }
    // Only suggest what is plausibly a typo: at most a third of the name differs.
    if (best == nullptr || best_distance * 3 > std::max<std::size_t>(given.size(), 3)) return "";
    return " (did you mean \"" + *best + "\"?)";
}

std::string read_text_file(const std::filesystem::path& path, ErrorKind kind, const std::string& what) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(status))
        throw Error(kind, path.string() + ": " + what + " file not found");
    if (std::filesystem::is_directory(status))
        throw Error(kind, path.string() + ": is a directory, expected a " + what + " file");
    // Profiles are small; a multi-megabyte "profile" is a mistake (or an attack), not a profile.
    constexpr std::uintmax_t max_bytes = 16u << 20;
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (!ec && size > max_bytes)
        throw Error(kind, path.string() + ": " + what + " file is " + std::to_string(size) +
                              " bytes, more than the 16 MiB a " + what + " may have");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(kind, path.string() + ": cannot open " + what + " file for reading");
    std::ostringstream buffer;
    buffer << in.rdbuf();
    if (in.bad()) throw Error(kind, path.string() + ": read error in " + what + " file");
    return buffer.str();
}

}  // namespace promanim
