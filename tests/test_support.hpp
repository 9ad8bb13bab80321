// Shared helpers for the tests: paths, temporary folders, running the CLI and the glTF validator.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace promanim::test {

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

// A minimal valid glTF (one node, one triangle) whose pieces tests can break; its one buffer has
// byte_length bytes at buffer_uri.
nlohmann::ordered_json minimal_gltf(const std::string& buffer_uri, std::size_t byte_length = 36);

void write_text(const std::filesystem::path& path, const std::string& text);
std::string read_text(const std::filesystem::path& path);

// A mono sine/silence test signal as a 16-bit WAV written directly (no sox needed).
void write_wav_pcm16(const std::filesystem::path& path, const std::vector<float>& samples, int rate, int channels = 1);

}  // namespace promanim::test
