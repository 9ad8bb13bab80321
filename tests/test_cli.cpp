// The command as a user runs it: exit codes, messages naming the file and the problem, no output file
// after a failure, validator-clean and byte-identical outputs.
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <fstream>

#include <nlohmann/json.hpp>

#include "promanim/rig.hpp"
#include "gltf/gltf_source.hpp"
#include "test_support.hpp"

using namespace promanim;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> animate_args(const fs::path& audio, const fs::path& out) {
    return {audio.string(), "--rig", test::bundled_rig().string(), "--profile", test::bundled_profile().string(), "-o",
            out.string()};
}

// Two seconds of a voiced buzz between silences: enough to open the jaw and blink.
fs::path write_speechlike(const fs::path& path) {
    std::vector<float> s(16000 * 4, 0.0f);
    for (std::size_t i = 16000; i < 48000; ++i)
        s[i] = 0.3f * static_cast<float>(std::sin(2 * M_PI * 150.0 * double(i) / 16000.0) *
                                         (0.6 + 0.4 * std::sin(2 * M_PI * 4.0 * double(i) / 16000.0)));
    test::write_wav_pcm16(path, s, 16000);
    return path;
}

void expect_failure(const std::vector<std::string>& args, int code, const std::vector<std::string>& phrases,
                    const fs::path& output) {
    const test::CommandResult r = test::run_promanim(args);
    INFO("stderr: " << r.err);
    CHECK(r.exit_code == code);
    CHECK_THAT(r.err, Catch::StartsWith("promanim: error: "));
    for (const std::string& p : phrases) CHECK_THAT(r.err, Catch::Contains(p));
    CHECK_FALSE(fs::exists(output));
    // No temporary file is left in the output folder either.
    if (fs::is_directory(output.parent_path()))
        for (const auto& entry : fs::directory_iterator(output.parent_path()))
            CHECK(entry.path().filename().string().find(".promanim-") == std::string::npos);
}

}  // namespace

TEST_CASE("the example animates and the output is validator-clean", "[cli]") {
    PROMANIM_REQUIRE_TOOL("gltf-validator");
    test::TempDir dir("cli");
    const fs::path out = dir / "speech.glb";
    const test::CommandResult r = test::run_promanim(animate_args(test::example_speech(), out));
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    CHECK_THAT(r.out, Catch::Contains("wrote"));
    REQUIRE(fs::exists(out));
    const auto report = test::validate_gltf(out);
    REQUIRE(report);
    INFO(report->raw.substr(0, 2000));
    CHECK(report->errors == 0);
    CHECK(report->warnings == 0);
}

TEST_CASE("outputs are byte-identical for the same inputs and seed", "[cli]") {
    test::TempDir dir("determinism");
    const fs::path audio = write_speechlike(dir / "a.wav");
    auto run = [&](const std::string& name, std::vector<std::string> extra) {
        auto args = animate_args(audio, dir / name);
        args.insert(args.end(), extra.begin(), extra.end());
        REQUIRE(test::run_promanim(args).exit_code == 0);
        return test::read_text(dir / name);
    };
    const std::string a = run("a.glb", {});
    CHECK(a == run("b.glb", {}));
    CHECK(a == run("c.glb", {"--seed", "1"}));  // the profile's seed is 1
    CHECK(a == run("t1.glb", {"--threads", "1"}));
    CHECK(a == run("t3.glb", {"--threads", "3"}));
    CHECK(a != run("d.glb", {"--seed", "2"}));  // blinks move
    CHECK(a != run("e.glb", {"--fps", "24"}));
}

TEST_CASE("gltf outputs: side-car and embedded buffers quiet and verbose", "[cli]") {
    PROMANIM_REQUIRE_TOOL("gltf-validator");
    test::TempDir dir("formats");
    const fs::path audio = write_speechlike(dir / "a.wav");
    auto args = animate_args(audio, dir / "out.gltf");
    args.push_back("--quiet");
    const auto quiet = test::run_promanim(args);
    REQUIRE(quiet.exit_code == 0);
    CHECK(quiet.out.empty());
    CHECK(fs::exists(dir / "out.bin"));

    args = animate_args(audio, dir / "embedded.gltf");
    args.insert(args.end(), {"--gltf-buffers", "embed", "--verbose"});
    const auto verbose = test::run_promanim(args);
    REQUIRE(verbose.exit_code == 0);
    CHECK_FALSE(fs::exists(dir / "embedded.bin"));
    CHECK_THAT(verbose.err, Catch::Contains("after reduction"));
    for (const char* name : {"out.gltf", "embedded.gltf"}) {
        const auto report = test::validate_gltf(dir / name);
        REQUIRE(report);
        INFO(name << ": " << report->raw.substr(0, 2000));
        CHECK(report->errors == 0);
        CHECK(report->warnings == 0);
    }
}

TEST_CASE("help and version exit 0", "[cli]") {
    const auto help = test::run_promanim({"--help"});
    CHECK(help.exit_code == 0);
    CHECK_THAT(help.out, Catch::Contains("--rig"));
    CHECK_THAT(help.out, Catch::Contains("Exit codes"));
    const auto version = test::run_promanim({"--version"});
    CHECK(version.exit_code == 0);
    CHECK_THAT(version.out, Catch::StartsWith("promanim "));
}

TEST_CASE("each failure has its exit code a message naming the file and no output", "[cli]") {
    test::TempDir dir("failures");
    const fs::path audio = write_speechlike(dir / "a.wav");
    const fs::path out = dir / "out.glb";
    const std::string rig = test::bundled_rig().string();
    const std::string profile = test::bundled_profile().string();

    // 2: usage
    expect_failure({}, 2, {"missing"}, out);
    expect_failure({audio.string(), "--rig", rig, "--profile", profile}, 2, {"-o/--output"}, out);
    expect_failure({audio.string(), "--rig", rig, "--profile", profile, "-o", out.string(), "--bogus"}, 2,
                   {"--bogus"}, out);
    expect_failure({audio.string(), "--rig", rig, "--profile", profile, "-o", out.string(), "--fps", "0"}, 2,
                   {"--fps"}, out);

    // 3: audio
    expect_failure(animate_args(dir / "nothere.wav", out), 3, {"nothere.wav", "does not exist"}, out);
    test::write_text(dir / "text.wav", "this is not audio at all, just text in a file named .wav");
    expect_failure(animate_args(dir / "text.wav", out), 3, {"text.wav", "not audio"}, out);
    test::write_text(dir / "empty.wav", "");
    expect_failure(animate_args(dir / "empty.wav", out), 3, {"empty.wav", "empty"}, out);

    // 4: rig
    test::write_text(dir / "broken.glb", "glTF\x02\x00\x00\x00garbage");
    expect_failure({audio.string(), "--rig", (dir / "broken.glb").string(), "--profile", profile, "-o", out.string()}, 4,
                   {"broken.glb", "GLB"}, out);
    expect_failure({audio.string(), "--rig", (dir / "none.glb").string(), "--profile", profile, "-o", out.string()}, 4,
                   {"none.glb", "not found"}, out);

    // 5: profile
    test::write_text(dir / "typo.json", R"({"blinks": {"rate": 20}})");
    expect_failure({audio.string(), "--rig", rig, "--profile", (dir / "typo.json").string(), "-o", out.string()}, 5,
                   {"typo.json", "blinks.rate", "unknown key"}, out);
    test::write_text(dir / "lacks.json", R"({"controllers": {"jaw": {"morph": "mouthOpen"}}})");
    expect_failure({audio.string(), "--rig", rig, "--profile", (dir / "lacks.json").string(), "-o", out.string()}, 5,
                   {"controllers.jaw.morph", "mouthOpen"}, out);
    test::write_text(dir / "notjson.json", "fps = 30");
    expect_failure({audio.string(), "--rig", rig, "--profile", (dir / "notjson.json").string(), "-o", out.string()}, 5,
                   {"notjson.json", "not valid JSON"}, out);

    // 6: output
    expect_failure(animate_args(audio, dir / "no" / "such" / "out.glb"), 6, {"does not exist"}, dir / "no" / "such" / "out.glb");
    expect_failure(animate_args(audio, dir / "out.fbx"), 6, {"out.fbx", "unknown output format"}, dir / "out.fbx");
    fs::create_directories(dir / "ro");
    ::chmod((dir / "ro").c_str(), 0555);
    // Root writes anyway; test_bad_input.cpp's read-only case covers root with a read-only bind mount.
    if (::geteuid() != 0)
        expect_failure(animate_args(audio, dir / "ro" / "out.glb"), 6, {"not writable"}, dir / "ro" / "out.glb");
    ::chmod((dir / "ro").c_str(), 0755);
}

TEST_CASE("an input is never overwritten", "[cli]") {
    test::TempDir dir("inputs");
    const fs::path audio = write_speechlike(dir / "a.wav");
    const std::string before = test::read_text(audio);
    const auto r = test::run_promanim(animate_args(audio, audio));
    CHECK(r.exit_code == 6);
    CHECK_THAT(r.err, Catch::Contains("one of the inputs"));
    CHECK(test::read_text(audio) == before);

    // The rig, through another spelling of its path.
    fs::copy_file(test::bundled_rig(), dir / "rig.glb");
    const std::string rig_before = test::read_text(dir / "rig.glb");
    const auto r2 = test::run_promanim({audio.string(), "--rig", (dir / "rig.glb").string(), "--profile",
                                        test::bundled_profile().string(), "-o", (dir / "." / "rig.glb").string()});
    CHECK(r2.exit_code == 6);
    CHECK(test::read_text(dir / "rig.glb") == rig_before);
}

TEST_CASE("an existing output is replaced only by a complete new file", "[cli]") {
    test::TempDir dir("replace");
    const fs::path audio = write_speechlike(dir / "a.wav");
    const fs::path out = dir / "out.glb";
    test::write_text(out, "old");
    test::write_text(dir / "bad.json", "{");
    const auto failed = test::run_promanim(
        {audio.string(), "--rig", test::bundled_rig().string(), "--profile", (dir / "bad.json").string(), "-o", out.string()});
    CHECK(failed.exit_code == 5);
    CHECK(test::read_text(out) == "old");
    REQUIRE(test::run_promanim(animate_args(audio, out)).exit_code == 0);
    CHECK(test::read_text(out).substr(0, 4) == "glTF");
}

namespace {

std::vector<std::string> animation_names(const fs::path& file) {
    const RigDocument doc = read_rig(file, RigLimits{});
    std::vector<std::string> names;
    if (doc.source().json.contains("animations"))
        for (const auto& a : doc.source().json["animations"]) names.push_back(a.value("name", std::string()));
    return names;
}

}  // namespace

TEST_CASE("the animate, bake and batch commands put the baked animation first and honour the output options",
          "[cli]") {
    PROMANIM_REQUIRE_TOOL("gltf-validator");
    test::TempDir dir("outputopts");
    const fs::path audio = write_speechlike(dir / "a.wav");
    const std::size_t rig_clips = animation_names(test::bundled_rig()).size();
    REQUIRE(rig_clips > 1);
    auto animate = [&](const std::string& name, std::vector<std::string> extra) {
        auto args = animate_args(audio, dir / name);
        args.insert(args.end(), extra.begin(), extra.end());
        const auto r = test::run_promanim(args);
        INFO(r.err);
        REQUIRE(r.exit_code == 0);
        const auto report = test::validate_gltf(dir / name);
        REQUIRE(report);
        INFO(name << ": " << report->raw.substr(0, 2000));
        CHECK(report->errors == 0);
        CHECK(report->warnings == 0);
        return animation_names(dir / name);
    };
    const auto first = animate("first.glb", {"--schedule-out", (dir / "s.json").string()});
    REQUIRE(first.size() == rig_clips + 1);
    CHECK(first.front() == "promanim");
    CHECK(first[1] == animation_names(test::bundled_rig()).front());
    const auto last = animate("last.glb", {"--animation-index", "last"});
    REQUIRE(last.size() == rig_clips + 1);
    CHECK(last.back() == "promanim");
    const auto alone = animate("alone.glb", {"--no-source-clips", "--no-textures"});
    CHECK(alone == std::vector<std::string>{"promanim"});
    CHECK(fs::file_size(dir / "alone.glb") < fs::file_size(dir / "first.glb"));
    // A bad value is a usage error.
    auto bad = animate_args(audio, dir / "bad.glb");
    bad.insert(bad.end(), {"--animation-index", "middle"});
    CHECK(test::run_promanim(bad).exit_code == 2);
    CHECK_FALSE(fs::exists(dir / "bad.glb"));

    // bake: the unedited schedule with the same options gives the same bytes as the main command.
    auto bake = [&](const std::string& name, std::vector<std::string> extra) {
        std::vector<std::string> args{"bake", "--schedule", (dir / "s.json").string(), "--rig", test::bundled_rig().string(),
                                      "--profile", test::bundled_profile().string(), "-o", (dir / name).string()};
        args.insert(args.end(), extra.begin(), extra.end());
        const auto r = test::run_promanim(args);
        INFO(r.err);
        REQUIRE(r.exit_code == 0);
        return test::read_text(dir / name);
    };
    CHECK(bake("baked.glb", {}) == test::read_text(dir / "first.glb"));
    bake("baked_alone.glb", {"--no-source-clips"});
    CHECK(animation_names(dir / "baked_alone.glb") == std::vector<std::string>{"promanim"});
    CHECK(bake("baked_last.glb", {"--animation-index", "last"}).size() == test::read_text(dir / "last.glb").size());
    CHECK(animation_names(dir / "baked_last.glb").back() == "promanim");

    // batch: the options reach every job and a change of them makes the output out of date.
    const fs::path out = dir / "batch";
    auto batch = [&](std::vector<std::string> extra) {
        std::vector<std::string> args{"batch", audio.string(), "--rig", test::bundled_rig().string(), "--profile",
                                      test::bundled_profile().string(), "-o", out.string(), "--quiet"};
        args.insert(args.end(), extra.begin(), extra.end());
        const auto r = test::run_promanim(args);
        INFO(r.out << r.err);
        REQUIRE(r.exit_code == 0);
        return animation_names(out / "a.glb");
    };
    CHECK(batch({"--no-source-clips"}) == std::vector<std::string>{"promanim"});
    const auto batch_last = batch({"--animation-index", "last"});
    REQUIRE(batch_last.size() == rig_clips + 1);
    CHECK(batch_last.back() == "promanim");
}
