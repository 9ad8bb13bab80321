// Strict reading of JSON documents users write by hand (profiles, schedules): every accessor checks
// the type and range and, on failure, throws an Error naming the file and the JSON path
// (`gestures.head.clips[2]`) and what was expected.
#pragma once

#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "promanim/error.hpp"

namespace promanim {

struct JsonContext {
    std::string source;  // file name for messages
    ErrorKind kind;
};

class JsonObject;

class JsonValue {
public:
    JsonValue(const nlohmann::ordered_json* value, std::string path, std::shared_ptr<const JsonContext> context)
        : value_(value), path_(std::move(path)), context_(std::move(context)) {}

    const std::string& path() const { return path_; }
    const nlohmann::ordered_json& raw() const { return *value_; }
    bool is_null() const { return value_->is_null(); }

    JsonObject object() const;
    double number(double lo, double hi) const;
    double integer(double lo, double hi) const;
    bool boolean() const;
    std::string string() const;
    std::string non_empty_string() const;
    std::string choice(const std::vector<std::string>& choices) const;
    std::vector<JsonValue> array() const;
    glm::vec3 vec3() const;
    JsonValue child(const std::string& key) const;  // key must exist

    [[noreturn]] void fail(const std::string& problem) const;
    // Fails naming another path of the same document (for rules that relate two keys).
    [[noreturn]] void fail_at(const std::string& path, const std::string& problem) const;

private:
    std::string type_name() const;
    const nlohmann::ordered_json* value_;
    std::string path_;
    std::shared_ptr<const JsonContext> context_;
};

// An object whose keys are checked off as they are read; finish() rejects the rest.
// Keys that start with '$' are comments and always allowed.
class JsonObject {
public:
    explicit JsonObject(JsonValue value) : value_(std::move(value)) {}

    bool has(const std::string& key) const { return value_.raw().contains(key); }
    JsonValue get(const std::string& key);
    std::vector<std::string> keys() const;  // in file order, comments left out

    std::string string(const std::string& key);
    double number(const std::string& key, double fallback, double lo, double hi);
    std::string choice(const std::string& key, const std::string& fallback, const std::vector<std::string>& choices);
    glm::vec3 unit_vec3(const std::string& key, glm::vec3 fallback);
    void finish() const;

private:
    JsonValue value_;
    std::set<std::string> read_;
};

class JsonDocument {
public:
    static JsonDocument parse(const std::string& text, const std::string& source, ErrorKind kind);
    JsonValue root() const { return JsonValue(json_.get(), "", context_); }

private:
    std::shared_ptr<const nlohmann::ordered_json> json_;
    std::shared_ptr<const JsonContext> context_;
};

// " (did you mean \"x\"?)" for the closest candidate by edit distance, or "".
std::string suggestion(const std::string& given, const std::vector<std::string>& candidates);

// Reads a whole (small) text file; missing, directory and unreadable files are an Error of `kind`,
// with `what` ("profile", "schedule") in the message.
std::string read_text_file(const std::filesystem::path& path, ErrorKind kind, const std::string& what);

}  // namespace promanim
