#include "test_support.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <numbers>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

extern char** environ;

namespace promanim::test {

namespace detail {
namespace {
SkipCounts counts;
std::string current_case;
int assertions_in_case = 0;
bool skipped_current = false;
}  // namespace

void begin_test_case(const std::string& name) {
    ++counts.cases_run;
    current_case = name;
    assertions_in_case = 0;
    skipped_current = false;
}
void count_assertion() { ++assertions_in_case; }
const SkipCounts& skip_counts() { return counts; }
}  // namespace detail

const char* absent_name(Absent kind) {
    switch (kind) {
        case Absent::shared_data: return "data";
        case Absent::tool: return "tool";
        case Absent::environment: return "environment";
    }
    return "?";
}

void note_skip(Absent kind, const std::string& what, const std::string& why) {
    // A skip after assertions would report a half-run test as skipped: fail it instead.
    if (detail::assertions_in_case > 0)
        FAIL("test case \"" << detail::current_case << "\" skipped (" << what << ": " << why << ") after "
                            << detail::assertions_in_case << " assertions: skips must come first");
    if (!detail::skipped_current) {
        detail::skipped_current = true;
        ++detail::counts.cases_skipped;
    }
    std::printf("SKIPPED (%s: %s): %s [%s]\n", absent_name(kind), what.c_str(), why.c_str(),
                detail::current_case.c_str());
    std::fflush(stdout);
}

bool tool_available(const std::string& tool) {
    if (tool == "gltf-validator")
        return program_available("node") && std::filesystem::exists(source_dir() / "node_modules" / "gltf-validator");
    return program_available(tool);
}

std::filesystem::path source_dir() { return PROMANIM_SOURCE_DIR; }

std::optional<std::filesystem::path> shared_dir() {
    const std::filesystem::path p = source_dir().parent_path() / "shared";
    if (std::filesystem::is_directory(p / "rigs")) return p;
    return std::nullopt;
}

std::filesystem::path bundled_rig() { return source_dir() / "rigs" / "pim.glb"; }
std::filesystem::path bundled_profile() { return source_dir() / "profiles" / "pim.json"; }
std::filesystem::path example_speech() { return source_dir() / "examples" / "speech.wav"; }

TempDir::TempDir(const std::string& tag) {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            ("promanim-test-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
    std::error_code ec;
    // Restore write permission first: read-only folders are part of the bad-input tests.
    std::filesystem::permissions(path_, std::filesystem::perms::owner_all, std::filesystem::perm_options::add, ec);
    std::filesystem::remove_all(path_, ec);
}

CommandResult run_program(const std::vector<std::string>& argv) {
    TempDir io("io");
    const std::string out_path = (io / "stdout").string();
    const std::string err_path = (io / "stderr").string();
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_t pid = 0;
    CommandResult result;
    if (posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ) == 0) {
        int status = 0;
        waitpid(pid, &status, 0);
        result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    posix_spawn_file_actions_destroy(&actions);
    result.out = read_text(out_path);
    result.err = read_text(err_path);
    return result;
}

CommandResult run_promanim(const std::vector<std::string>& args) {
    std::vector<std::string> argv{PROMANIM_EXE};
    argv.insert(argv.end(), args.begin(), args.end());
    return run_program(argv);
}

bool program_available(const std::string& name) {
    const char* path = std::getenv("PATH");
    if (!path) return false;
    std::stringstream dirs(path);
    for (std::string dir; std::getline(dirs, dir, ':');)
        if (!dir.empty() && ::access((std::filesystem::path(dir) / name).c_str(), X_OK) == 0) return true;
    return false;
}

namespace {
// One line of validate-gltf.mjs's output as a report; errors -1 when the line is not its JSON.
ValidatorReport parse_validator_line(const std::string& line, const std::string& raw) {
    ValidatorReport report;
    report.raw = raw;
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
        report.errors = -1;
        return report;
    }
    report.errors = j["errors"].get<int>();
    report.warnings = j["warnings"].get<int>();
    for (const auto& m : j["messages"])
        if (m["severity"].get<int>() <= 1)
            report.codes_and_pointers.push_back(m["code"].get<std::string>() + " " + m["pointer"].get<std::string>());
    return report;
}
}  // namespace

std::optional<std::vector<ValidatorReport>> validate_gltf_files(const std::vector<std::filesystem::path>& files) {
    const std::filesystem::path script = source_dir() / "scripts" / "validate-gltf.mjs";
    if (!program_available("node") || !std::filesystem::exists(source_dir() / "node_modules" / "gltf-validator"))
        return std::nullopt;
    std::vector<std::string> command{"node", script.string()};
    for (const auto& f : files) command.push_back(f.string());
    const CommandResult r = run_program(command);
    const std::string raw = r.out + r.err;
    // One JSON line per file, in the order given; a file the script could not read ends its output, so
    // the missing reports say so (errors -1) with everything it printed.
    std::vector<ValidatorReport> reports;
    std::istringstream lines(r.out);
    std::string line;
    while (reports.size() < files.size() && std::getline(lines, line)) reports.push_back(parse_validator_line(line, raw));
    while (reports.size() < files.size()) reports.push_back(parse_validator_line("", raw));
    return reports;
}

void require_validator_report(const ValidatorReport& report) {
    if (report.errors < 0) FAIL("the glTF validator printed no report: " << report.raw);
}

std::optional<ValidatorReport> validate_gltf(const std::filesystem::path& file) {
    auto reports = validate_gltf_files({file});
    if (!reports) return std::nullopt;
    return std::move(reports->front());
}

nlohmann::ordered_json minimal_gltf(const std::string& buffer_uri, std::size_t byte_length) {
    using json = nlohmann::ordered_json;
    return json{{"asset", {{"version", "2.0"}}},
                {"scene", 0},
                {"scenes", json::array({json{{"nodes", json::array({0})}}})},
                {"nodes", json::array({json{{"name", "Root"}, {"mesh", 0}}})},
                {"meshes", json::array({json{{"primitives", json::array({json{{"attributes", {{"POSITION", 0}}}}})}}})},
                {"accessors", json::array({json{{"bufferView", 0},
                                                {"componentType", 5126},
                                                {"count", 3},
                                                {"type", "VEC3"},
                                                {"min", {0, 0, 0}},
                                                {"max", {1, 1, 0}}}})},
                {"bufferViews", json::array({json{{"buffer", 0}, {"byteLength", 36}}})},
                {"buffers", json::array({json{{"byteLength", byte_length}, {"uri", buffer_uri}}})}};
}

void write_text(const std::filesystem::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
}

std::string read_text(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

std::vector<float> resonated(std::vector<float> x, std::initializer_list<std::pair<double, double>> formants, int rate) {
    for (const auto& [f, bw] : formants) {
        const double r = std::exp(-std::numbers::pi * bw / rate), th = 2.0 * std::numbers::pi * f / rate;
        const double a1 = 2.0 * r * std::cos(th), a2 = -r * r;
        double y1 = 0.0, y2 = 0.0;
        for (float& v : x) {
            const double out = v + a1 * y1 + a2 * y2;
            y2 = y1;
            y1 = out;
            v = static_cast<float>(out);
        }
    }
    return x;
}

namespace {
// The 44-byte header of a 16-bit PCM WAV whose data chunk announces data_bytes.
void write_pcm16_header(std::ofstream& out, std::uint32_t data_bytes, int rate, int channels) {
    auto u32 = [&out](std::uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
    auto u16 = [&out](std::uint16_t v) { out.write(reinterpret_cast<const char*>(&v), 2); };
    out.write("RIFF", 4);
    u32(36 + data_bytes);
    out.write("WAVEfmt ", 8);
    u32(16);
    u16(1);
    u16(static_cast<std::uint16_t>(channels));
    u32(static_cast<std::uint32_t>(rate));
    u32(static_cast<std::uint32_t>(rate * channels * 2));
    u16(static_cast<std::uint16_t>(channels * 2));
    u16(16);
    out.write("data", 4);
    u32(data_bytes);
}
}  // namespace

void write_wav_pcm16(const std::filesystem::path& path, const std::vector<float>& samples, int rate, int channels) {
    std::ofstream out(path, std::ios::binary);
    write_pcm16_header(out, static_cast<std::uint32_t>(samples.size() * 2), rate, channels);
    for (float s : samples) {
        const float clamped = s > 1.0f ? 1.0f : (s < -1.0f ? -1.0f : s);
        const auto v = static_cast<std::uint16_t>(static_cast<std::int16_t>(clamped * 32767.0f));
        out.write(reinterpret_cast<const char*>(&v), 2);
    }
}

void write_sparse_silence_wav(const std::filesystem::path& path, double seconds) {
    const auto bytes = static_cast<std::uint32_t>(seconds * 16000) * 2u;
    {
        std::ofstream out(path, std::ios::binary);
        write_pcm16_header(out, bytes, 16000, 1);
    }
    std::filesystem::resize_file(path, 44 + static_cast<std::uintmax_t>(bytes));
}

}  // namespace promanim::test
