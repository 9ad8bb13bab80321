// The bad-input matrix (issue 7): promanim run as a user runs it on files nobody checked. Each case
// asserts the exit code, a message naming the file and the problem, and that no output (and no
// temporary file) appears. Cases already covered in test_cli.cpp (missing/text/empty audio, a broken
// GLB, a missing rig, unknown profile key, missing morph, non-JSON profile, missing output folder,
// unknown output format, output equal to the audio or the rig) are not repeated here. Also: the
// fuzzers' regression inputs (tests/data/fuzz-regressions/) and interrupting a run (SIGINT, SIGTERM,
// SIGKILL) while it works.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <ctime>
#include <limits>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/temp_files.hpp"
#include "promanim/error.hpp"
#include "promanim/profile.hpp"
#include "promanim/rig.hpp"
#include "test_support.hpp"

extern char** environ;

using namespace promanim;
namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

const std::string kRig = test::bundled_rig().string();
const std::string kProfile = test::bundled_profile().string();

std::vector<std::string> args_for(const fs::path& audio, const fs::path& rig, const fs::path& profile,
                                  const fs::path& out, std::vector<std::string> extra = {}) {
    std::vector<std::string> a{audio.string(), "--rig", rig.string(), "--profile", profile.string(), "-o", out.string()};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
}

std::vector<std::string> temp_files_in(const fs::path& folder) {
    std::vector<std::string> found;
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) return found;
    for (const auto& entry : fs::directory_iterator(folder, ec))
        if (entry.path().filename().string().find(".promanim-") != std::string::npos)
            found.push_back(entry.path().filename().string());
    return found;
}

// One row of the matrix: a failure with its exit code, the phrases the message must hold (the
// file's name among them), no output and no temporary file left.
void expect_refused(const std::string& label, const std::vector<std::string>& args, int code,
                    const std::vector<std::string>& phrases, const fs::path& output) {
    const test::CommandResult r = test::run_promanim(args);
    INFO("case: " << label << "\nstderr: " << r.err);
    CHECK(r.exit_code == code);
    CHECK_THAT(r.err, Catch::StartsWith("promanim: error: "));
    for (const std::string& p : phrases) CHECK_THAT(r.err, Catch::Contains(p));
    CHECK_FALSE(fs::exists(output));
    CHECK(temp_files_in(output.parent_path()).empty());
}

// A row that must succeed with a warning on stderr.
void expect_accepted(const std::string& label, const std::vector<std::string>& args, const fs::path& output,
                     const std::string& warning) {
    const test::CommandResult r = test::run_promanim(args);
    INFO("case: " << label << "\nstderr: " << r.err);
    CHECK(r.exit_code == 0);
    CHECK(fs::exists(output));
    if (!warning.empty()) CHECK_THAT(r.err, Catch::Contains(warning));
    CHECK(temp_files_in(output.parent_path()).empty());
}

void write_bytes(const fs::path& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string le32(std::uint32_t v) {
    std::string s(4, '\0');
    for (int i = 0; i < 4; ++i) s[static_cast<std::size_t>(i)] = static_cast<char>((v >> (8 * i)) & 0xFF);
    return s;
}
std::string le16(std::uint16_t v) { return le32(v).substr(0, 2); }

// A WAV header (PCM or IEEE float) whose data chunk announces `data_bytes`.
std::string wav_header(std::uint16_t format, std::uint16_t bits, int rate, std::uint32_t data_bytes) {
    const std::uint16_t block = static_cast<std::uint16_t>(bits / 8);
    return "RIFF" + le32(36 + data_bytes) + "WAVEfmt " + le32(16) + le16(format) + le16(1) +
           le32(static_cast<std::uint32_t>(rate)) + le32(static_cast<std::uint32_t>(rate) * block) + le16(block) +
           le16(bits) + "data" + le32(data_bytes);
}

std::string float_wav(const std::vector<float>& samples, int rate) {
    std::string data(samples.size() * 4, '\0');
    std::memcpy(data.data(), samples.data(), data.size());
    return wav_header(3, 32, rate, static_cast<std::uint32_t>(data.size())) + data;
}

std::vector<float> tone(double seconds, int rate, double amplitude = 0.3) {
    std::vector<float> s(static_cast<std::size_t>(seconds * rate));
    for (std::size_t i = 0; i < s.size(); ++i)
        s[i] = static_cast<float>(amplitude * std::sin(2 * M_PI * 150.0 * double(i) / rate) *
                                  (0.6 + 0.4 * std::sin(2 * M_PI * 4.0 * double(i) / rate)));
    return s;
}


// 36 bytes: a triangle of floats (0,0,0) (1,0,0) (0,1,0), base64.
const std::string kTriangleUri =
    "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA";

bool run_as_root() { return ::geteuid() == 0; }

}  // namespace

TEST_CASE("bad audio inputs are refused or accepted as documented", "[bad-input]") {
    PROMANIM_REQUIRE_TOOL("sox");  // the truncated FLAC and the MP3 named .wav rows
    test::TempDir dir("badaudio");
    const fs::path out = dir / "out.glb";
    auto refuse = [&](const std::string& label, const fs::path& audio, int code,
                      std::vector<std::string> phrases, std::vector<std::string> extra = {}) {
        phrases.insert(phrases.begin(), audio.filename().string());
        expect_refused(label, args_for(audio, kRig, kProfile, out, extra), code, phrases, out);
    };

    fs::create_directories(dir / "folder.wav");
    refuse("audio is a directory", dir / "folder.wav", 3, {"is a directory"});

    write_bytes(dir / "header_only.wav", wav_header(1, 16, 16000, 0));
    refuse("WAV header only", dir / "header_only.wav", 3, {"no audio samples"});

    write_bytes(dir / "cut_header.wav", wav_header(1, 16, 16000, 32000).substr(0, 30));
    refuse("WAV cut inside its header", dir / "cut_header.wav", 3, {"not audio"});

    write_bytes(dir / "header_says_more.wav", wav_header(1, 16, 16000, 32000) + std::string(1, '\0'));
    refuse("WAV whose data chunk holds not even one frame", dir / "header_says_more.wav", 3, {"no audio samples"});

    const std::string rig_bytes = test::read_text(test::bundled_rig());
    write_bytes(dir / "model.wav", rig_bytes.substr(0, 4096));
    refuse("GLB named .wav", dir / "model.wav", 3, {"not audio", "GLB model", "--rig"});

    std::vector<float> nan_samples = tone(0.5, 16000);
    nan_samples[4000] = std::numeric_limits<float>::quiet_NaN();
    write_bytes(dir / "nan.wav", float_wav(nan_samples, 16000));
    refuse("NaN in a float WAV", dir / "nan.wav", 3, {"NaN", "sample frame 4000"});

    std::vector<float> inf_samples = tone(0.5, 16000);
    inf_samples[100] = -std::numeric_limits<float>::infinity();
    write_bytes(dir / "inf.wav", float_wav(inf_samples, 16000));
    refuse("Inf in a float WAV", dir / "inf.wav", 3, {"infinite", "sample frame 100"});

    write_bytes(dir / "rate.wav", wav_header(1, 16, 4000, 800) + std::string(800, '\0'));
    refuse("sample rate below 8 kHz", dir / "rate.wav", 3, {"4000 Hz", "outside"});

    // The duration cap is read from the header: a 13-hour file is refused at once by the default
    // 12-hour cap, without reading it; a lower cap from the command line works the same way. (10 hours
    // are accepted: scripts/long_audio.sh 10 measures their time and memory, too slow for the suite.)
    test::write_sparse_silence_wav(dir / "thirteen_hours.wav", 13 * 3600.0);
    const auto t0 = std::chrono::steady_clock::now();
    refuse("13-hour audio over the default 12-hour cap", dir / "thirteen_hours.wav", 3,
           {"46800.000 s long", "over the limit of 43200.000 s", "--max-audio-seconds"});
    CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20));
    test::write_wav_pcm16(dir / "three_s.wav", tone(3.0, 16000), 16000);
    refuse("audio over --max-audio-seconds", dir / "three_s.wav", 3, {"over the limit of 2.000 s"},
           {"--max-audio-seconds", "2"});

    {
        test::run_program({"sox", "-n", "-r", "44100", "-c", "1", "-b", "16", (dir / "full.flac").string(), "synth",
                           "3", "sine", "300"});
        write_bytes(dir / "cut.flac", test::read_text(dir / "full.flac").substr(0, 30));
        refuse("FLAC cut inside its header", dir / "cut.flac", 3, {"not audio"});
        const std::string flac = test::read_text(dir / "full.flac");
        write_bytes(dir / "half.flac", flac.substr(0, flac.size() / 2));
        // Cut inside a compressed frame the decoder loses sync: that is damage, not a short file.
        refuse("FLAC cut inside a frame", dir / "half.flac", 3, {"could not be read after frame", "damaged"});
    }

    // Accepted, as documented in docs/security.md.
    test::write_wav_pcm16(dir / "silence.wav", std::vector<float>(32000, 0.0f), 16000);
    expect_accepted("silence", args_for(dir / "silence.wav", kRig, kProfile, dir / "silence.glb"),
                    dir / "silence.glb", "promanim: warning:");
    std::vector<float> noise(32000);
    std::uint32_t x = 12345;  // a fixed LCG: the same noise on every run
    for (float& v : noise) {
        x = x * 1664525u + 1013904223u;
        v = 0.5f * (static_cast<float>(x >> 8) / 8388608.0f - 1.0f);
    }
    test::write_wav_pcm16(dir / "noise.wav", noise, 16000);
    expect_accepted("pure noise", args_for(dir / "noise.wav", kRig, kProfile, dir / "noise.glb"), dir / "noise.glb",
                    "promanim: warning:");
    // A WAV whose header announces 2 s but whose data stops after 1 s (a recorder that died): the
    // second that is there is animated, and the user is told what is missing.
    {
        const std::vector<float> second = tone(1.0, 16000);
        std::string data(second.size() * 2, '\0');
        for (std::size_t i = 0; i < second.size(); ++i) {
            const auto v = static_cast<std::int16_t>(std::lround(second[i] * 32767.0f));
            data[2 * i] = static_cast<char>(v & 0xFF);
            data[2 * i + 1] = static_cast<char>((v >> 8) & 0xFF);
        }
        write_bytes(dir / "truncated.wav", wav_header(1, 16, 16000, 64000) + data);
        expect_accepted("truncated WAV (data shorter than its header says)",
                        args_for(dir / "truncated.wav", kRig, kProfile, dir / "truncated.glb"), dir / "truncated.glb",
                        "truncated.wav: is truncated: its header announces 2.000 s of audio but the data ends at 1.000 s");
    }
    test::write_wav_pcm16(dir / "one.wav", {0.25f}, 16000);
    expect_accepted("one-sample audio", args_for(dir / "one.wav", kRig, kProfile, dir / "one.glb"), dir / "one.glb", "");
    // libsndfile recognises formats by their content, so an MP3 named .wav is read as the MP3 it is.
    {
        test::run_program({"sox", "-n", "-r", "16000", "-c", "1", (dir / "speech.mp3").string(), "synth", "1", "sine",
                           "300"});
        if (fs::exists(dir / "speech.mp3") && fs::file_size(dir / "speech.mp3") > 0) {
            fs::rename(dir / "speech.mp3", dir / "mp3.wav");
            expect_accepted("MP3 named .wav", args_for(dir / "mp3.wav", kRig, kProfile, dir / "mp3.glb"),
                            dir / "mp3.glb", "");
        } else {
            FAIL("sox cannot write MP3 here: scripts/setup.sh installs libsox-fmt-all");
        }
    }
}

TEST_CASE("bad rigs are refused by the command with exit code 4", "[bad-input]") {
    test::TempDir dir("badrigcli");
    const fs::path audio = dir / "a.wav";
    test::write_wav_pcm16(audio, tone(1.0, 16000), 16000);
    const fs::path out = dir / "out.glb";
    auto refuse_json = [&](const std::string& label, const std::string& name, const json& doc,
                           const std::vector<std::string>& phrases, std::vector<std::string> extra = {}) {
        test::write_text(dir / name, doc.dump());
        std::vector<std::string> p{name};
        p.insert(p.end(), phrases.begin(), phrases.end());
        expect_refused(label, args_for(audio, dir / name, kProfile, out, extra), 4, p, out);
    };

    refuse_json("glTF with a missing buffer file", "missing_buffer.gltf", test::minimal_gltf("nothere.bin"),
                {"nothere.bin", "not found"});
    json no_data = test::minimal_gltf("x");
    no_data["buffers"][0].erase("uri");
    refuse_json("glTF buffer with no uri outside a GLB", "no_data.gltf", no_data, {"data is missing"});
    refuse_json("URI with ..", "dotdot.gltf", test::minimal_gltf("../../etc/passwd"), {"outside the rig's folder"});
    refuse_json("absolute URI", "absolute.gltf", test::minimal_gltf("/etc/passwd"), {"absolute path"});
    refuse_json("non-base64 data URI", "notbase64.gltf", test::minimal_gltf("data:application/octet-stream;base64,!!!!"),
                {"invalid base64"});
    json cyclic = test::minimal_gltf(kTriangleUri);
    cyclic["nodes"] = json::array({json{{"children", {1}}}, json{{"children", {2}}}, json{{"children", {0}}}});
    refuse_json("cyclic node hierarchy", "cyclic.gltf", cyclic, {"cycle"});
    json past = test::minimal_gltf(kTriangleUri);
    past["accessors"][0]["byteOffset"] = 4;
    refuse_json("accessor past its buffer", "past.gltf", past, {"accessor 0", "points past"});
    json view_past = test::minimal_gltf(kTriangleUri);
    view_past["bufferViews"][0]["byteOffset"] = 32;
    refuse_json("buffer view past its buffer", "view_past.gltf", view_past, {"points past the end of buffer 0"});
    json morph = test::minimal_gltf(kTriangleUri);
    morph["meshes"][0]["primitives"] =
        json::array({json{{"attributes", {{"POSITION", 0}}}, {"targets", json::array({json{{"POSITION", 0}}})}},
                     json{{"attributes", {{"POSITION", 0}}},
                          {"targets", json::array({json{{"POSITION", 0}}, json{{"POSITION", 0}}})}}});
    refuse_json("mismatched morph target counts", "morphs.gltf", morph, {"morph targets", "same number"});
    refuse_json("rig over --max-rig-bytes", "big.gltf", test::minimal_gltf(kTriangleUri), {"over the limit", "--max-rig-bytes"},
                {"--max-rig-bytes", "100"});
    refuse_json("rig over --max-nodes", "nodes.gltf", test::minimal_gltf(kTriangleUri), {"over the limit", "--max-nodes"},
                {"--max-nodes", "0"});

    // A GLB whose length field disagrees with the file.
    std::string glb = test::read_text(test::bundled_rig());
    glb[8] = static_cast<char>(glb[8] ^ 0x10);
    write_bytes(dir / "length.glb", glb);
    expect_refused("GLB with a wrong length field", args_for(audio, dir / "length.glb", kProfile, out), 4,
                   {"length.glb", "length field"}, out);
    write_bytes(dir / "empty.glb", "");
    expect_refused("zero-byte rig", args_for(audio, dir / "empty.glb", kProfile, out), 4, {"empty.glb", "empty"}, out);
    fs::create_directories(dir / "folder.glb");
    expect_refused("rig is a directory", args_for(audio, dir / "folder.glb", kProfile, out), 4,
                   {"folder.glb", "is a directory"}, out);

    // Symbolic links in the rig's folder that lead out of it: the URI text is clean, where it leads is not.
    // Each is refused with exit 4 naming the URI and the destination, and nothing is written.
    test::TempDir elsewhere("badrigcli-elsewhere");
    test::write_text(elsewhere / "tri.bin", std::string(36, '\0'));
    fs::create_symlink("/etc/passwd", dir / "leak.png");
    fs::create_symlink(elsewhere / "tri.bin", dir / "linked.bin");
    fs::create_directory_symlink(elsewhere.path(), dir / "maps");
    json image_link = test::minimal_gltf(kTriangleUri);
    image_link["images"] = json::array({json{{"uri", "leak.png"}}});
    refuse_json("image URI through a symlink to /etc/passwd", "image_link.gltf", image_link,
                {"\"leak.png\"", "leads outside the rig's folder", "/etc/passwd"});
    refuse_json("buffer URI through a symlink out of the folder", "buffer_link.gltf", test::minimal_gltf("linked.bin"),
                {"\"linked.bin\"", "leads outside the rig's folder", (elsewhere / "tri.bin").string()});
    json folder_link = test::minimal_gltf(kTriangleUri);
    folder_link["images"] = json::array({json{{"uri", "maps/tri.bin"}}});
    refuse_json("image URI through a symlinked folder", "folder_link.gltf", folder_link,
                {"\"maps/tri.bin\"", "leads outside the rig's folder"});
    const std::string passwd = test::read_text("/etc/passwd");
    for (const auto& entry : fs::directory_iterator(dir.path()))
        if (fs::is_regular_file(entry.symlink_status()) && entry.path().extension() != ".png")
            CHECK(test::read_text(entry.path()).find(passwd.substr(0, 24)) == std::string::npos);
}

TEST_CASE("bad profiles are refused by the command with exit code 5", "[bad-input]") {
    test::TempDir dir("badprofilecli");
    const fs::path audio = dir / "a.wav";
    test::write_wav_pcm16(audio, tone(1.0, 16000), 16000);
    const fs::path out = dir / "out.glb";
    auto refuse = [&](const std::string& label, const std::string& name, const std::string& text,
                      const std::vector<std::string>& phrases) {
        test::write_text(dir / name, text);
        std::vector<std::string> p{name};
        p.insert(p.end(), phrases.begin(), phrases.end());
        expect_refused(label, args_for(audio, kRig, dir / name, out), 5, p, out);
    };
    refuse("wrong type", "type.json", R"({"animation": {"fps": "thirty"}})",
           {"animation.fps", "expected a number, got a string"});
    refuse("out-of-range value", "range.json", R"({"animation": {"fps": 1000}})",
           {"animation.fps", "out of range [1, 240]"});
    // The message names the rig (the file that lacks the node) and the profile's JSON path.
    test::write_text(dir / "node.json", R"({"controllers": {"jaw": {"node": "NoSuchJaw"}}})");
    expect_refused("node the rig lacks", args_for(audio, kRig, dir / "node.json", out), 5,
                   {"pim.glb", "controllers.jaw.node", "NoSuchJaw"}, out);
    refuse("zero-byte profile", "empty.json", "", {"not valid JSON"});
    refuse("number too large for a double (fuzz regression)", "huge.json", R"({"animation": {"fps": 1e999}})",
           {"JSON"});
    refuse("top level is not an object", "array.json", "[1, 2]", {"expected an object"});
    expect_refused("profile missing", args_for(audio, kRig, dir / "nothere.json", out), 5,
                   {"nothere.json", "not found"}, out);
    fs::create_directories(dir / "folder.json");
    expect_refused("profile is a directory", args_for(audio, kRig, dir / "folder.json", out), 5,
                   {"folder.json", "is a directory"}, out);
    // A clip the rig lacks: the profile has no clip keys yet (they arrive with gestures); when it
    // does, add the case here.
}

TEST_CASE("bad outputs are refused with exit code 6 and nothing written", "[bad-input]") {
    test::TempDir dir("badoutput");
    const fs::path audio = dir / "a.wav";
    test::write_wav_pcm16(audio, tone(1.0, 16000), 16000);

    // Output equal to the profile (the audio and rig cases are in test_cli.cpp).
    fs::copy_file(test::bundled_profile(), dir / "p.json");
    const std::string profile_before = test::read_text(dir / "p.json");
    const auto r = test::run_promanim(args_for(audio, kRig, dir / "p.json", dir / "p.json"));
    CHECK(r.exit_code == 6);
    CHECK_THAT(r.err, Catch::Contains("one of the inputs"));
    CHECK(test::read_text(dir / "p.json") == profile_before);

    // A .gltf whose side-car .bin would overwrite an input.
    fs::copy_file(audio, dir / "speech.bin");
    const auto side = test::run_promanim(args_for(dir / "speech.bin", kRig, kProfile, dir / "speech.gltf"));
    INFO(side.err);
    CHECK(side.exit_code == 6);
    CHECK_THAT(side.err, Catch::Contains("speech.bin"));
    CHECK_FALSE(fs::exists(dir / "speech.gltf"));
    CHECK(test::read_text(dir / "speech.bin") == test::read_text(audio));

    fs::create_directories(dir / "out_dir.glb");
    expect_refused("output is a directory", args_for(audio, kRig, kProfile, dir / "out_dir.glb"), 6,
                   {"out_dir.glb", "is a directory"}, dir / "out_dir.glb" / "never");

}

TEST_CASE("a read-only output folder is refused with exit code 6", "[bad-input]") {
    test::TempDir dir("readonly");
    const fs::path audio = dir / "a.wav";
    test::write_wav_pcm16(audio, tone(1.0, 16000), 16000);
    // Root ignores permission bits, so as root the folder is made a read-only bind mount of itself.
    fs::create_directories(dir / "ro");
    bool read_only = false;
    if (!run_as_root()) {
        ::chmod((dir / "ro").c_str(), 0555);
        read_only = true;
    } else if (::mount((dir / "ro").c_str(), (dir / "ro").c_str(), nullptr, MS_BIND, nullptr) == 0) {
        read_only = ::mount(nullptr, (dir / "ro").c_str(), nullptr, MS_REMOUNT | MS_BIND | MS_RDONLY, nullptr) == 0;
        if (!read_only) ::umount((dir / "ro").c_str());
    }
    if (!read_only)
        PROMANIM_SKIP(test::Absent::environment, "mount", "root without mount permission cannot make a read-only folder");
    expect_refused("read-only output folder", args_for(audio, kRig, kProfile, dir / "ro" / "out.glb"), 6,
                   {"out.glb", "not writable"}, dir / "ro" / "out.glb");
    if (run_as_root()) ::umount((dir / "ro").c_str());
    ::chmod((dir / "ro").c_str(), 0755);
}

TEST_CASE("a full disk is refused with exit code 6 and the previous output is untouched", "[bad-input]") {
    test::TempDir dir("diskfull");
    const fs::path audio = dir / "a.wav";
    test::write_wav_pcm16(audio, tone(1.0, 16000), 16000);
    // A 64 KiB tmpfs cannot hold the 2 MB output.
    fs::create_directories(dir / "full");
    if (::mount("tmpfs", (dir / "full").c_str(), "tmpfs", 0, "size=64k") != 0)
        PROMANIM_SKIP(test::Absent::environment, "tmpfs mount", "needs root (CAP_SYS_ADMIN) to mount a small tmpfs");
    test::write_text(dir / "full" / "out.glb", "previous output");
    const auto full = test::run_promanim(args_for(audio, kRig, kProfile, dir / "full" / "out.glb"));
    INFO(full.err);
    CHECK(full.exit_code == 6);
    CHECK_THAT(full.err, Catch::Contains("out.glb"));
    CHECK_THAT(full.err, Catch::Contains("disk full"));
    // The previous output is untouched and no temporary file is left.
    CHECK(test::read_text(dir / "full" / "out.glb") == "previous output");
    CHECK(temp_files_in(dir / "full").empty());
    ::umount((dir / "full").c_str());
}

TEST_CASE("the fuzzers' crashing inputs are refused with an Error", "[bad-input]") {
    const fs::path folder = test::source_dir() / "tests" / "data" / "fuzz-regressions";
    REQUIRE(fs::is_directory(folder));
    std::size_t seen = 0;
    for (const auto& entry : fs::directory_iterator(folder)) {
        const fs::path file = entry.path();
        const std::string name = file.filename().string();
        INFO(name);
        ++seen;
        if (name.rfind("rig-", 0) == 0) {
            try {
                (void)read_rig(file, RigLimits{});
                FAIL("no error for " << name);
            } catch (const Error& e) {
                CHECK(e.kind() == ErrorKind::Rig);
                CHECK_THAT(e.what(), Catch::Contains(name));
            }
        } else if (name.rfind("profile-", 0) == 0) {
            try {
                (void)parse_profile(test::read_text(file), name);
                FAIL("no error for " << name);
            } catch (const Error& e) {
                CHECK(e.kind() == ErrorKind::Profile);
                CHECK_THAT(e.what(), Catch::Contains(name));
            }
        } else if (name.rfind("audio-", 0) == 0) {
            try {
                (void)decode_audio(file, DecodeParams{});
                FAIL("no error for " << name);
            } catch (const Error& e) {
                CHECK(e.kind() == ErrorKind::Audio);
            }
        } else {
            FAIL("unexpected file " << name << " (prefix it rig-, profile- or audio-)");
        }
    }
    CHECK(seen >= 7);
}

// ---- Nothing lost: interrupting a run -------------------------------------------------------------

namespace {

// Starts promanim with PROMANIM_TEST_STOP_AT=stop_at (src/common/test_hooks.hpp): it stops itself
// (SIGSTOP) at that point of the run, so the tests act at a known moment instead of after a sleep.
pid_t spawn_promanim(const std::vector<std::string>& args, const std::string& stop_at) {
    std::vector<std::string> argv{PROMANIM_EXE};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> raw;
    for (std::string& a : argv) raw.push_back(a.data());
    raw.push_back(nullptr);
    std::vector<std::string> env_strings;
    for (char** e = environ; *e != nullptr; ++e)
        if (std::strncmp(*e, "PROMANIM_TEST_STOP_AT=", 22) != 0) env_strings.emplace_back(*e);
    env_strings.push_back("PROMANIM_TEST_STOP_AT=" + stop_at);
    std::vector<char*> envp;
    for (std::string& e : env_strings) envp.push_back(e.data());
    envp.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    // The child must not inherit a blocked or ignored SIGINT/SIGTERM from the test runner.
    sigset_t defaults;
    sigemptyset(&defaults);
    sigaddset(&defaults, SIGINT);
    sigaddset(&defaults, SIGTERM);
    sigaddset(&defaults, SIGHUP);
    posix_spawnattr_setsigdefault(&attr, &defaults);
    sigset_t none;
    sigemptyset(&none);
    posix_spawnattr_setsigmask(&attr, &none);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, raw[0], &actions, &attr, raw.data(), envp.data());
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
    REQUIRE(rc == 0);
    return pid;
}

// Waits until the child stops at its point (true) or ends without reaching it (false).
bool wait_until_stopped(pid_t pid, int& status) {
    REQUIRE(::waitpid(pid, &status, WUNTRACED) == pid);
    return WIFSTOPPED(status);
}

struct Ended {
    bool by_signal = false;
    int signal = 0;
    int code = -1;
};

// Sends `sig` to a stopped child (0: none), continues it through any further stops, and reaps it.
Ended deliver_and_finish(pid_t pid, int sig) {
    if (sig != 0) REQUIRE(::kill(pid, sig) == 0);
    int status = 0;
    for (;;) {
        ::kill(pid, SIGCONT);
        REQUIRE(::waitpid(pid, &status, WUNTRACED) == pid);
        if (!WIFSTOPPED(status)) break;
    }
    Ended e;
    e.by_signal = WIFSIGNALED(status);
    e.signal = e.by_signal ? WTERMSIG(status) : 0;
    e.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return e;
}

}  // namespace

TEST_CASE("SIGINT and SIGTERM leave no partial output and no temporary file", "[bad-input][signals]") {
    // Each signal is delivered at a known point of the run (the stop hook), in every stage and while
    // each kind of output is being written: the output is then either the previous file or absent,
    // never partial, and no temporary file is left.
    test::TempDir dir("signals");
    const fs::path out = dir / "out.glb";
    const fs::path audio = dir / "short.wav";
    test::write_wav_pcm16(audio, tone(5.0, 16000), 16000);
    const auto ref = test::run_promanim(args_for(audio, kRig, kProfile, dir / "reference.glb"));
    INFO(ref.err);
    REQUIRE(ref.exit_code == 0);
    const std::string complete = test::read_text(dir / "reference.glb");
    fs::remove(dir / "reference.glb");

    const std::vector<std::string> points = {"read profile and rig", "decode", "analyse", "schedule", "bake", "writing"};
    for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
        for (const std::string& point : points) {
            for (const bool previous : {false, true}) {
                INFO("signal " << sig << " at \"" << point << "\", " << (previous ? "an earlier output exists" : "no output yet"));
                fs::remove(out);
                if (previous) test::write_text(out, "previous output");
                const pid_t pid = spawn_promanim(args_for(audio, kRig, kProfile, out), point);
                int status = 0;
                REQUIRE(wait_until_stopped(pid, status));
                if (point == "writing") CHECK(temp_files_in(dir.path()).size() == 1);  // the half-written file
                const Ended e = deliver_and_finish(pid, sig);
                CHECK(e.by_signal);
                CHECK(e.signal == sig);
                if (previous) CHECK(test::read_text(out) == "previous output");
                else CHECK_FALSE(fs::exists(out));
                CHECK(temp_files_in(dir.path()).empty());
            }
        }
    }

    // Side outputs (--tags-out, --schedule-out, --report) go through the same atomic writer: a signal
    // while the last of them is written leaves the main output complete and that side output absent.
    {
        fs::remove(out);
        const fs::path tags = dir / "tags.json", schedule = dir / "schedule.json", report = dir / "report.html";
        const pid_t pid = spawn_promanim(args_for(audio, kRig, kProfile, out,
                                                  {"--tags-out", tags.string(), "--schedule-out", schedule.string(),
                                                   "--report", report.string()}),
                                         "writing");
        int status = 0;
        int stops = 0;
        REQUIRE(wait_until_stopped(pid, status));
        // Continue through the stops of the main output, tags and schedule; stop in the report.
        for (; stops < 3; ++stops) {
            ::kill(pid, SIGCONT);
            REQUIRE(wait_until_stopped(pid, status));
        }
        const Ended e = deliver_and_finish(pid, SIGINT);
        CHECK(e.by_signal);
        CHECK(test::read_text(out) == complete);
        CHECK(fs::exists(tags));
        CHECK(fs::exists(schedule));
        CHECK_FALSE(fs::exists(report));
        CHECK(temp_files_in(dir.path()).empty());
    }

    // A signal after the output is in place changes nothing: it stays the complete new file.
    {
        test::write_text(out, "previous output");
        const pid_t pid = spawn_promanim(args_for(audio, kRig, kProfile, out), "write");
        int status = 0;
        REQUIRE(wait_until_stopped(pid, status));
        const Ended e = deliver_and_finish(pid, SIGTERM);
        CHECK(e.by_signal);
        CHECK(test::read_text(out) == complete);
        CHECK(temp_files_in(dir.path()).empty());
    }

    // Unset, the hook does nothing: the run completes.
    {
        fs::remove(out);
        const pid_t pid = spawn_promanim(args_for(audio, kRig, kProfile, out), "");
        int status = 0;
        CHECK_FALSE(wait_until_stopped(pid, status));
        CHECK(WIFEXITED(status));
        CHECK(WEXITSTATUS(status) == 0);
        CHECK(test::read_text(out) == complete);
    }
}

TEST_CASE("SIGKILL may leave a temporary file, which the next run into that folder removes", "[bad-input][signals]") {
    // kill -9 cannot be caught: the half-written temporary file stays (never a partial output). The
    // next run writing into the folder removes it, because its owner is provably gone: it holds no
    // lock and its pid, on this host and boot, no longer exists (common/temp_files.hpp).
    test::TempDir dir("sigkill");
    const fs::path audio = dir / "short.wav";
    test::write_wav_pcm16(audio, tone(3.0, 16000), 16000);
    const fs::path out = dir / "out.glb";
    test::write_text(out, "previous output");
    const pid_t pid = spawn_promanim(args_for(audio, kRig, kProfile, out), "writing");
    int status = 0;
    REQUIRE(wait_until_stopped(pid, status));
    REQUIRE(::kill(pid, SIGKILL) == 0);
    REQUIRE(::waitpid(pid, &status, 0) == pid);
    CHECK(WIFSIGNALED(status));
    CHECK(test::read_text(out) == "previous output");
    const std::vector<std::string> left = temp_files_in(dir.path());
    REQUIRE(left.size() == 1);
    CHECK_THAT(left[0], Catch::StartsWith(".out.glb.promanim-"));

    // Another output in the same folder: its run cleans the dead run's file first.
    const auto other = test::run_promanim(args_for(audio, kRig, kProfile, dir / "other.glb"));
    INFO(other.err);
    REQUIRE(other.exit_code == 0);
    CHECK(temp_files_in(dir.path()).empty());
    CHECK(test::read_text(out) == "previous output");
}

TEST_CASE("two batches into one folder: killing one leaves the other's files alone, a resumed batch cleans up", "[bad-input][signals][batch]") {
    test::TempDir dir("batchkill");
    const fs::path audio_a = dir / "a.wav", audio_b = dir / "b.wav";
    test::write_wav_pcm16(audio_a, tone(3.0, 16000), 16000);
    test::write_wav_pcm16(audio_b, tone(2.0, 16000), 16000);
    const fs::path out = dir / "out";
    fs::create_directories(out);
    const std::vector<std::string> batch_a{"batch", audio_a.string(), "--rig", kRig, "--profile", kProfile,
                                           "-o", out.string(), "--jobs", "1", "--quiet"};
    const std::vector<std::string> batch_b{"batch", audio_b.string(), "--rig", kRig, "--profile", kProfile,
                                           "-o", out.string(), "--jobs", "1", "--quiet"};

    // Batch A stops while writing a.glb: its temporary file exists and A is alive.
    const pid_t a = spawn_promanim(batch_a, "writing");
    int status = 0;
    REQUIRE(wait_until_stopped(a, status));
    const std::vector<std::string> a_temp = temp_files_in(out);
    REQUIRE(a_temp.size() == 1);

    // Batch B writes into the same folder meanwhile: it must not take A's file (A holds its lock).
    const auto b = test::run_promanim(batch_b);
    INFO(b.err);
    REQUIRE(b.exit_code == 0);
    CHECK(fs::exists(out / "b.glb"));
    CHECK(temp_files_in(out) == a_temp);

    // A dies of kill -9 mid-write: its file stays, and the resumed batch removes it and finishes A's job.
    REQUIRE(::kill(a, SIGKILL) == 0);
    REQUIRE(::waitpid(a, &status, 0) == a);
    CHECK(temp_files_in(out) == a_temp);
    CHECK_FALSE(fs::exists(out / "a.glb"));
    const auto resumed = test::run_promanim(batch_a);
    INFO(resumed.err);
    REQUIRE(resumed.exit_code == 0);
    CHECK(fs::exists(out / "a.glb"));
    CHECK(temp_files_in(out).empty());
}

TEST_CASE("stale temporary files: only provably dead owners are cleaned", "[bad-input][signals]") {
    test::TempDir dir("stale");
    auto make = [&](const std::string& name, bool old) {
        test::write_text(dir / name, "partial");
        if (old) {
            const struct timespec times[2] = {{std::time(nullptr) - 3600, 0}, {std::time(nullptr) - 3600, 0}};
            REQUIRE(::utimensat(AT_FDCWD, (dir / name).c_str(), times, 0) == 0);
        }
    };
    const std::string mine = temp_file_prefix(dir / "x.glb");  // this host, this boot, this pid
    const std::string host_boot = mine.substr(0, mine.rfind('-', mine.size() - 2) + 1);  // ".x.glb.promanim-HOST-BOOT-"
    // A pid that does not exist: a reaped child's.
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) ::_exit(0);
    REQUIRE(::waitpid(child, nullptr, 0) == child);
    const std::string dead_local = host_boot + std::to_string(child) + "-aaaaaa";
    const std::string alive_local = host_boot + std::to_string(::getppid()) + "-bbbbbb";  // our parent lives
    const std::string own = mine + "cccccc";
    const std::string host = host_boot.substr(0, host_boot.rfind('-', host_boot.size() - 2));  // ".x.glb.promanim-HOST"
    const std::string earlier_boot = host + "-00000000-1-dddddd";
    const std::string foreign_old = ".x.glb.promanim-otherhost-12345678-42-eeeeee";
    const std::string foreign_new = ".y.glb.promanim-otherhost-12345678-43-ffffff";
    const std::string foreign_locked = ".z.glb.promanim-otherhost-12345678-44-gggggg";
    const std::string legacy_old = ".w.glb.promanim-hhhhhh";
    const std::string not_ours = ".notes.promanim-keep";
    make(dead_local, false);
    make(alive_local, true);
    make(own, true);
    make(earlier_boot, false);
    make(foreign_old, true);
    make(foreign_new, false);
    make(foreign_locked, true);
    make(legacy_old, true);
    make(not_ours, true);
    // A live writer elsewhere holds its lock: the file is kept however old it looks.
    const int held = ::open((dir / foreign_locked).c_str(), O_RDWR);
    REQUIRE(held >= 0);
    REQUIRE(lock_temp_file(held));

    std::vector<std::string> removed = remove_stale_temp_files(dir.path());
    ::close(held);
    std::sort(removed.begin(), removed.end());
    std::vector<std::string> expected{dead_local, earlier_boot, foreign_old, legacy_old};
    std::sort(expected.begin(), expected.end());
    CHECK(removed == expected);
    for (const std::string& kept : {alive_local, own, foreign_new, foreign_locked, not_ours}) {
        INFO(kept);
        CHECK(fs::exists(dir / kept));
    }
}

TEST_CASE("the interrupt handler unlinks registered temporary files and dies of the signal", "[bad-input][signals]") {
    // Deterministic counterpart of the timing-based runs above: a child registers a file, as the
    // writer does for its temporary output, and is interrupted.
    test::TempDir dir("handler");
    for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
        const fs::path kept = dir / ("kept-" + std::to_string(sig));
        const fs::path temp = dir / (".out.glb.promanim-" + std::to_string(sig));
        test::write_text(kept, "x");
        test::write_text(temp, "partial");
        const pid_t pid = ::fork();
        REQUIRE(pid >= 0);
        if (pid == 0) {
            ::signal(sig, SIG_DFL);
            install_interrupt_cleanup();
            const int slot = register_temp_file(temp.c_str());
            const int other = register_temp_file(kept.c_str());
            unregister_temp_file(other);  // a file renamed into place leaves the registry
            if (slot < 0) ::_exit(10);
            ::raise(sig);
            ::_exit(11);  // not reached: the handler re-raises with the default action
        }
        int status = 0;
        ::waitpid(pid, &status, 0);
        CHECK(WIFSIGNALED(status));
        CHECK(WTERMSIG(status) == sig);
        CHECK_FALSE(fs::exists(temp));
        CHECK(fs::exists(kept));
    }
}
