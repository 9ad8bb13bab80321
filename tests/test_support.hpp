// Shared helpers for the tests: paths, temporary folders, running the CLI and the glTF validator.
#pragma once

#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace promanim::test {

// ---- Skips ---------------------------------------------------------------------------------------
// Catch2 2.13 has no skip. A test case that cannot run calls PROMANIM_SKIP (or one of the
// require_* helpers below) before its first assertion: it prints "SKIPPED (kind: what): why" and
// returns, and the runner exits with skip_exit_code, which CTest reports as skipped
// (SKIP_RETURN_CODE). scripts/test.sh fails when any test skipped for a missing *tool*: the README's
// test command installs them all. Missing ../shared data is the one allowed absence (a user's clone).
inline constexpr int skip_exit_code = 77;
enum class Absent {
    shared_data,  // ../shared beside the checkout (third-party rigs, corpus): absent in users' clones
    tool,         // a program the suite uses (sox, praat, the glTF validator, chromium): setup installs it
    environment,  // a condition of the machine (not root, no mount permission, a sanitizer build)
};
const char* absent_name(Absent kind);
// Records the skip for the running test case; fails it instead when an assertion already ran.
void note_skip(Absent kind, const std::string& what, const std::string& why);
#define PROMANIM_SKIP(kind, what, why)                         \
    do {                                                       \
        ::promanim::test::note_skip((kind), (what), (why));    \
        return;                                                \
    } while (false)

// The tools the suite uses, by the names test.sh reports: "sox", "praat", "python3", "node",
// "gltf-validator" (node + node_modules/gltf-validator), "chromium".
bool tool_available(const std::string& tool);
// Skips the running test case unless the tool is there / ../shared is there.
#define PROMANIM_REQUIRE_TOOL(tool_name)                                                                   \
    do {                                                                                                   \
        if (!::promanim::test::tool_available(tool_name))                                                  \
            PROMANIM_SKIP(::promanim::test::Absent::tool, (tool_name), "not installed (run scripts/setup.sh)"); \
    } while (false)
#define PROMANIM_REQUIRE_SHARED()                                                                        \
    do {                                                                                                 \
        if (!::promanim::test::shared_dir())                                                             \
            PROMANIM_SKIP(::promanim::test::Absent::shared_data, "../shared", "absent beside the checkout"); \
    } while (false)

namespace detail {
struct SkipCounts {
    int cases_run = 0;
    int cases_skipped = 0;
};
void begin_test_case(const std::string& name);
void count_assertion();
const SkipCounts& skip_counts();
}  // namespace detail

std::filesystem::path source_dir();
// ../shared beside the checkout, or empty when absent (a user's clone): tests that need it skip.
std::optional<std::filesystem::path> shared_dir();
std::filesystem::path bundled_rig();      // rigs/pim.glb
std::filesystem::path bundled_profile();  // profiles/pim.json
std::filesystem::path example_speech();   // examples/speech.wav

// A fresh folder removed when the object goes out of scope.
class TempDir {
public:
    explicit TempDir(const std::string& tag);
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::filesystem::path& path() const { return path_; }
    std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

private:
    std::filesystem::path path_;
};

struct CommandResult {
    int exit_code = -1;
    std::string out;
    std::string err;
};

// Runs the promanim executable with arguments (no shell: each argument is passed as is).
CommandResult run_promanim(const std::vector<std::string>& args);
// Runs any program found on PATH, no shell.
CommandResult run_program(const std::vector<std::string>& argv);
bool program_available(const std::string& name);

struct ValidatorReport {
    int errors = 0;
    int warnings = 0;
    std::vector<std::string> codes_and_pointers;  // "CODE pointer" per message with severity error/warning
    std::string raw;
};
// Runs the Khronos glTF-Validator (scripts/validate-gltf.mjs). Empty when node or the npm package is missing.
std::optional<ValidatorReport> validate_gltf(const std::filesystem::path& file);
// The same for many files in one validator process (node's start-up is most of a small file's time),
// one report per file, in order. Empty when node or the npm package is missing.
std::optional<std::vector<ValidatorReport>> validate_gltf_files(const std::vector<std::filesystem::path>& files);
// Fails the test, with the validator's output, when a report is not one (errors -1). The output is
// given only then: as an INFO it would be copied into every later assertion of the scope (megabytes
// for a rig with many messages, which made a round-trip test 20x slower under the sanitizers).
void require_validator_report(const ValidatorReport& report);

// A minimal valid glTF (one node, one triangle) whose pieces tests can break; its one buffer has
// byte_length bytes at buffer_uri.
nlohmann::ordered_json minimal_gltf(const std::string& buffer_uri, std::size_t byte_length = 36);

void write_text(const std::filesystem::path& path, const std::string& text);
std::string read_text(const std::filesystem::path& path);

// Passes x through second-order resonators, one per (centre Hz, bandwidth Hz) pair in turn: the
// source-filter model of vowels, nasals and bursts the analysis and lip sync tests synthesise.
std::vector<float> resonated(std::vector<float> x, std::initializer_list<std::pair<double, double>> formants, int rate);

// A mono sine/silence test signal as a 16-bit WAV written directly (no sox needed).
void write_wav_pcm16(const std::filesystem::path& path, const std::vector<float>& samples, int rate, int channels = 1);

// A 16 kHz 16-bit mono WAV of `seconds` of silence whose data is a hole in a sparse file: hours of
// audio cost nothing on disk and nothing to write.
void write_sparse_silence_wav(const std::filesystem::path& path, double seconds);

}  // namespace promanim::test
