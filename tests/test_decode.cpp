// Decode stage tests: formats, rates, channel mixing, resampling accuracy and the error matrix.
//
// Test audio is generated at test time into a private temporary folder: with `sox` for the
// format/rate/channel matrix (skipped with a WARN when sox is not on PATH), and written byte by
// byte in C++ for everything that must not depend on sox (hand-made WAV headers, the error files).

#include <catch2/catch.hpp>

#include "promanim/audio.hpp"
#include "promanim/error.hpp"
#include "test_support.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using promanim::Audio;
using promanim::DecodeParams;
using promanim::Error;
using promanim::ErrorKind;

namespace {

constexpr double kPi = 3.14159265358979323846;

// A unique folder under the system temp dir, removed with everything in it at scope exit.
class TempDir {
public:
    TempDir() {
        std::random_device rd;
        const auto tag = std::to_string(::getpid()) + "_" + std::to_string(rd()) + "_" +
                         std::to_string(counter_++);
        path_ = fs::temp_directory_path() / ("promanim_test_decode_" + tag);
        fs::create_directories(path_);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const fs::path& path() const { return path_; }
    fs::path operator/(const std::string& name) const { return path_ / name; }

private:
    fs::path path_;
    static inline int counter_ = 0;
};

// Runs `sox -D -n <args_before_output> 'OUT' <effects>`: a synthetic signal written to OUT. All
// arguments are fixed strings from this file; OUT lives in the TempDir, whose name has no quote.
void sox_synth(const std::string& out_options, const fs::path& out, const std::string& effects) {
    const std::string cmd = "sox -D -n " + out_options + " '" + out.string() + "' " + effects +
                            " 2>/dev/null";
    INFO("command: " << cmd);
    REQUIRE(std::system(cmd.c_str()) == 0);
    REQUIRE(fs::file_size(out) > 0);
}

#define SKIP_WITHOUT_SOX() PROMANIM_REQUIRE_TOOL("sox")

// ---- Hand-made WAV files --------------------------------------------------------------------

void put_u16(std::vector<std::uint8_t>& b, std::uint32_t v) {
    b.push_back(static_cast<std::uint8_t>(v & 0xff));
    b.push_back(static_cast<std::uint8_t>((v >> 8) & 0xff));
}
void put_u32(std::vector<std::uint8_t>& b, std::uint32_t v) {
    put_u16(b, v & 0xffff);
    put_u16(b, v >> 16);
}
void put_tag(std::vector<std::uint8_t>& b, const char* tag) {
    for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(tag[i]));
}

enum class WavFormat { Pcm16, Pcm24Extensible, Float32 };

struct WavSpec {
    WavFormat format = WavFormat::Pcm16;
    int rate = 16000;
    int channels = 1;
};

// Interleaved samples in [-1, 1] (or anything, for float) -> bytes of a canonical WAV file.
// declared_data_bytes overrides the data chunk's size field (to fake truncated files).
std::vector<std::uint8_t> make_wav(const WavSpec& spec, const std::vector<float>& samples,
                                   long long declared_data_bytes = -1) {
    const int bits = spec.format == WavFormat::Pcm16 ? 16 : spec.format == WavFormat::Pcm24Extensible ? 24 : 32;
    const std::uint32_t block_align = static_cast<std::uint32_t>(spec.channels * bits / 8);
    std::vector<std::uint8_t> data;
    for (float s : samples) {
        if (spec.format == WavFormat::Float32) {
            std::uint32_t u = 0;
            std::memcpy(&u, &s, 4);
            put_u32(data, u);
        } else {
            const double scale = spec.format == WavFormat::Pcm16 ? 32767.0 : 8388607.0;
            const auto v = static_cast<std::int32_t>(std::lround(std::clamp(s, -1.0f, 1.0f) * scale));
            const auto u = static_cast<std::uint32_t>(v);
            data.push_back(static_cast<std::uint8_t>(u & 0xff));
            data.push_back(static_cast<std::uint8_t>((u >> 8) & 0xff));
            if (bits == 24) data.push_back(static_cast<std::uint8_t>((u >> 16) & 0xff));
        }
    }
    const bool ext = spec.format == WavFormat::Pcm24Extensible;
    std::vector<std::uint8_t> fmt;
    put_u16(fmt, ext ? 0xFFFE : spec.format == WavFormat::Float32 ? 3 : 1);
    put_u16(fmt, static_cast<std::uint32_t>(spec.channels));
    put_u32(fmt, static_cast<std::uint32_t>(spec.rate));
    put_u32(fmt, static_cast<std::uint32_t>(spec.rate) * block_align);
    put_u16(fmt, block_align);
    put_u16(fmt, static_cast<std::uint32_t>(bits));
    if (ext) {
        put_u16(fmt, 22);                       // cbSize
        put_u16(fmt, static_cast<std::uint32_t>(bits));  // valid bits per sample
        put_u32(fmt, spec.channels == 1 ? 0x4 : 0x3);    // channel mask: FC or FL|FR
        // KSDATAFORMAT_SUBTYPE_PCM {00000001-0000-0010-8000-00aa00389b71}
        const std::uint8_t guid[16] = {0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x10, 0x00,
                                       0x80, 0x00, 0x00, 0xaa, 0x00, 0x38, 0x9b, 0x71};
        fmt.insert(fmt.end(), guid, guid + 16);
    }
    const auto data_size = declared_data_bytes >= 0 ? static_cast<std::uint32_t>(declared_data_bytes)
                                                    : static_cast<std::uint32_t>(data.size());
    std::vector<std::uint8_t> out;
    put_tag(out, "RIFF");
    put_u32(out, static_cast<std::uint32_t>(4 + 8 + fmt.size() + 8 + data_size));
    put_tag(out, "WAVE");
    put_tag(out, "fmt ");
    put_u32(out, static_cast<std::uint32_t>(fmt.size()));
    out.insert(out.end(), fmt.begin(), fmt.end());
    put_tag(out, "data");
    put_u32(out, data_size);
    out.insert(out.end(), data.begin(), data.end());
    return out;
}

void write_bytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    REQUIRE(f.good());
}

std::vector<float> sine(double freq, double amp, int rate, double seconds, int channels = 1) {
    const auto frames = static_cast<std::size_t>(std::llround(seconds * rate));
    std::vector<float> s(frames * static_cast<std::size_t>(channels));
    for (std::size_t i = 0; i < frames; ++i)
        for (int c = 0; c < channels; ++c)
            s[i * static_cast<std::size_t>(channels) + static_cast<std::size_t>(c)] =
                static_cast<float>(amp * std::sin(2.0 * kPi * freq * static_cast<double>(i) / rate));
    return s;
}

// ---- Signal measurements --------------------------------------------------------------------

// Amplitude of the `freq` component over the middle 80 % of the signal (Hann-windowed DFT bin).
double amplitude_at(const std::vector<float>& x, int rate, double freq) {
    const std::size_t begin = x.size() / 10, end = x.size() - x.size() / 10;
    const double n = static_cast<double>(end - begin);
    double re = 0, im = 0, wsum = 0;
    for (std::size_t i = begin; i < end; ++i) {
        const double w = 0.5 - 0.5 * std::cos(2.0 * kPi * static_cast<double>(i - begin) / n);
        const double ph = 2.0 * kPi * freq * static_cast<double>(i) / rate;
        re += w * x[i] * std::cos(ph);
        im -= w * x[i] * std::sin(ph);
        wsum += w;
    }
    return 2.0 * std::hypot(re, im) / wsum;
}

// Sign changes between samples [begin, end).
int zero_crossings(const std::vector<float>& x, std::size_t begin, std::size_t end) {
    int count = 0;
    for (std::size_t i = begin + 1; i < end; ++i)
        if ((x[i - 1] < 0.0f) != (x[i] < 0.0f)) ++count;
    return count;
}

double peak(const std::vector<float>& x) {
    double p = 0;
    for (float v : x) p = std::max(p, static_cast<double>(std::fabs(v)));
    return p;
}

// Checks a decoded 1 kHz sine: frequency (zero crossings over the middle), amplitude and length.
void check_1khz(const Audio& a, double expected_amp, double amp_tol, double seconds,
                double duration_tol_s = 0.001) {
    REQUIRE(a.sample_rate_hz > 0);
    CHECK(std::fabs(a.duration_s() - seconds) <= duration_tol_s);
    const std::size_t begin = a.samples.size() / 10, end = a.samples.size() - a.samples.size() / 10;
    const double span_s = static_cast<double>(end - begin) / a.sample_rate_hz;
    const int zc = zero_crossings(a.samples, begin, end);
    CHECK(std::abs(zc - static_cast<int>(std::lround(2000.0 * span_s))) <= 2);
    CHECK(amplitude_at(a.samples, a.sample_rate_hz, 1000.0) == Approx(expected_amp).epsilon(amp_tol));
    // No energy moved to another frequency (e.g. a wrong-rate mistake would show 1 kHz elsewhere).
    CHECK(amplitude_at(a.samples, a.sample_rate_hz, 1300.0) < 0.01);
}

// Asserts decode_audio throws Error(Audio) whose message names the file and contains `phrase`.
std::string expect_audio_error(const fs::path& path, const std::string& phrase,
                               const DecodeParams& params = {}) {
    try {
        (void)promanim::decode_audio(path, params);
    } catch (const Error& e) {
        const std::string msg = e.what();
        INFO("message: " << msg);
        CHECK(e.kind() == ErrorKind::Audio);
        CHECK(msg.find(path.string()) != std::string::npos);
        CHECK(msg.find(phrase) != std::string::npos);
        return msg;
    }
    FAIL("decode_audio(" << path << ") did not throw promanim::Error (expected: " << phrase << ")");
    return {};
}

}  // namespace

// ================================ Formats (sox) ==============================================

TEST_CASE("decode: every common container/codec gives the same 1 kHz sine", "[decode]") {
    SKIP_WITHOUT_SOX();
    TempDir dir;
    struct Case {
        const char* file;
        const char* options;  // output options for sox
        const char* format;   // substring of libsndfile's major format name
        const char* subtype;  // substring of the subtype name
        double amp_tol;
    };
    const Case cases[] = {
        {"pcm16.wav", "-r 44100 -c 1 -b 16 -e signed-integer", "WAV", "16 bit", 0.01},
        {"pcm24.wav", "-r 44100 -c 1 -b 24 -e signed-integer", "WAV", "24 bit", 0.01},
        {"float32.wav", "-r 44100 -c 1 -b 32 -e floating-point", "WAV", "float", 0.01},
        {"tone.flac", "-r 44100 -c 1 -b 16", "FLAC", "16 bit", 0.01},
        {"tone.ogg", "-r 44100 -c 1 -C 6", "OGG", "Vorbis", 0.05},
        {"tone.aiff", "-r 44100 -c 1 -b 16", "AIFF", "16 bit", 0.01},
        {"tone.caf", "-r 44100 -c 1 -b 16", "CAF", "16 bit", 0.01},
        {"tone.w64", "-r 44100 -c 1 -b 16", "W64", "16 bit", 0.01},
        {"tone.au", "-r 44100 -c 1 -b 16", "AU", "16 bit", 0.01},
    };
    for (const Case& c : cases) {
        SECTION(c.file) {
            const fs::path file = dir / c.file;
            sox_synth(c.options, file, "synth 1 sine 1000 vol 0.5");
            const Audio a = promanim::decode_audio(file, DecodeParams{});
            INFO("format '" << a.source.format << "', subtype '" << a.source.subtype << "'");
            CHECK(a.sample_rate_hz == 16000);
            CHECK(a.samples.size() == 16000);
            CHECK(a.source.format.find(c.format) != std::string::npos);
            CHECK(a.source.subtype.find(c.subtype) != std::string::npos);
            CHECK(a.source.sample_rate_hz == 44100);
            CHECK(a.source.channels == 1);
            CHECK(a.source.frames == 44100);
            check_1khz(a, 0.5, c.amp_tol, 1.0);
        }
    }
}

TEST_CASE("decode: MP3 (libsndfile >= 1.1 reads MPEG Layer III)", "[decode]") {
    SKIP_WITHOUT_SOX();
    TempDir dir;
    const fs::path file = dir / "tone.mp3";
    const std::string cmd = "sox -D -n -r 44100 -c 1 '" + file.string() +
                            "' synth 1 sine 1000 vol 0.5 2>/dev/null";
    if (std::system(cmd.c_str()) != 0) {
        PROMANIM_SKIP(::promanim::test::Absent::tool, "libsox-fmt-mp3", "this sox cannot write MP3 (run scripts/setup.sh)");
    }
    const Audio a = promanim::decode_audio(file, DecodeParams{});
    CHECK(a.source.format.find("MPEG") != std::string::npos);
    // The encoder adds up to ~50 ms of delay and padding; libsndfile keeps it.
    check_1khz(a, 0.5, 0.1, 1.0, 0.06);  // lossy at 64 kbit/s: about -0.4 dB here
}

TEST_CASE("decode: sox's 24-bit WAV is WAVE_FORMAT_EXTENSIBLE", "[decode]") {
    SKIP_WITHOUT_SOX();
    TempDir dir;
    const fs::path file = dir / "ext24.wav";
    sox_synth("-r 48000 -c 1 -b 24 -e signed-integer", file, "synth 0.5 sine 1000 vol 0.5");
    std::ifstream f(file, std::ios::binary);
    unsigned char head[22] = {};
    f.read(reinterpret_cast<char*>(head), sizeof head);
    REQUIRE(f.good());
    CHECK(head[20] == 0xFE);  // format tag 0xFFFE, little endian
    CHECK(head[21] == 0xFF);
    const Audio a = promanim::decode_audio(file, DecodeParams{});
    CHECK(a.source.subtype.find("24 bit") != std::string::npos);
    check_1khz(a, 0.5, 0.01, 0.5);
}

// ================================ Rates (sox) ================================================

TEST_CASE("decode: 8-192 kHz inputs resample to the analysis rate", "[decode]") {
    SKIP_WITHOUT_SOX();
    TempDir dir;
    const int rates[] = {8000, 16000, 22050, 44100, 48000, 96000, 192000};
    for (int rate : rates) {
        for (int analysis : {16000, 48000}) {
            DYNAMIC_SECTION("source " << rate << " Hz -> " << analysis << " Hz") {
                const fs::path file = dir / ("tone_" + std::to_string(rate) + ".wav");
                // 1.3 s: 1.3 * rate is whole for every rate; 28665 frames at 22.05 kHz.
                sox_synth("-r " + std::to_string(rate) + " -c 1 -b 16", file,
                          "synth 1.3 sine 1000 vol 0.5");
                DecodeParams p;
                p.analysis_rate_hz = analysis;
                const Audio a = promanim::decode_audio(file, p);
                const auto frames = static_cast<std::int64_t>(std::llround(1.3 * rate));
                CHECK(a.source.frames == frames);
                CHECK(a.source.sample_rate_hz == rate);
                CHECK(a.sample_rate_hz == analysis);
                CHECK(a.samples.size() ==
                      static_cast<std::size_t>(std::llround(static_cast<double>(frames) * analysis / rate)));
                check_1khz(a, 0.5, 0.01, 1.3);
            }
        }
    }
}

// ================================ Channels (sox) =============================================

TEST_CASE("decode: channels are mixed to their mean", "[decode]") {
    SKIP_WITHOUT_SOX();
    TempDir dir;
    SECTION("stereo, 440 Hz only in the left channel -> half amplitude") {
        const fs::path file = dir / "left_only.wav";
        sox_synth("-r 48000 -b 16", file, "synth 1 sine 440 vol 0.8 remix 1 0");
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        CHECK(a.source.channels == 2);
        CHECK(amplitude_at(a.samples, a.sample_rate_hz, 440.0) == Approx(0.4).epsilon(0.01));
    }
    SECTION("stereo, same tone in both channels -> unchanged amplitude") {
        const fs::path file = dir / "both.wav";
        sox_synth("-r 44100 -b 16", file, "synth 1 sine 1000 vol 0.5 remix 1 1");
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        CHECK(a.source.channels == 2);
        check_1khz(a, 0.5, 0.01, 1.0);
    }
    SECTION("6 channels (5.1), tone only in channel 1 -> one sixth") {
        const fs::path file = dir / "six.flac";
        sox_synth("-r 48000 -b 24", file, "synth 1 sine 440 vol 0.6 remix 1 0 0 0 0 0");
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        CHECK(a.source.channels == 6);
        CHECK(a.source.frames == 48000);
        CHECK(amplitude_at(a.samples, a.sample_rate_hz, 440.0) == Approx(0.1).epsilon(0.01));
    }
    SECTION("opposite-phase stereo cancels to silence") {
        const fs::path file = dir / "antiphase.wav";
        sox_synth("-r 48000 -b 32 -e floating-point", file, "synth 1 sine 440 vol 0.5 remix 1 1i");
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        CHECK(peak(a.samples) < 1e-3);
    }
}

// ================================ Hand-made files (no sox) ===================================

TEST_CASE("decode: hand-made WAV files of each sample format", "[decode]") {
    TempDir dir;
    SECTION("16-bit PCM: every value is v / 32768 exactly, as libsndfile's float read gives it") {
        const fs::path file = dir / "pcm16_all.wav";
        std::vector<float> s;
        for (int v = -32767; v <= 32767; ++v) s.push_back(static_cast<float>(v) / 32767.0f);
        for (int v : {5, -7, 32767}) s.push_back(static_cast<float>(v) / 32767.0f);  // not a multiple of 8
        write_bytes(file, make_wav({WavFormat::Pcm16, 16000, 1}, s));
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        REQUIRE(a.samples.size() == s.size());
        std::size_t wrong = 0;
        for (std::size_t i = 0; i < s.size(); ++i)
            wrong += a.samples[i] != static_cast<float>(std::lround(static_cast<double>(s[i]) * 32767.0)) * (1.0f / 32768.0f);
        CHECK(wrong == 0);
    }
    SECTION("16-bit PCM at the analysis rate: samples pass through unchanged") {
        const fs::path file = dir / "pcm16_16k.wav";
        const auto s = sine(1000, 0.5, 16000, 1.0);
        write_bytes(file, make_wav({WavFormat::Pcm16, 16000, 1}, s));
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        REQUIRE(a.samples.size() == s.size());
        double max_err = 0;
        for (std::size_t i = 0; i < s.size(); ++i)
            max_err = std::max(max_err, static_cast<double>(std::fabs(a.samples[i] - s[i])));
        CHECK(max_err < 1.0 / 32768.0 + 1e-6);
        CHECK(a.source.format.find("WAV") != std::string::npos);
        CHECK(a.source.subtype.find("16 bit") != std::string::npos);
    }
    SECTION("24-bit WAVE_FORMAT_EXTENSIBLE (tag 0xFFFE), stereo, 44.1 kHz") {
        const fs::path file = dir / "ext24_stereo.wav";
        write_bytes(file, make_wav({WavFormat::Pcm24Extensible, 44100, 2}, sine(1000, 0.5, 44100, 1.0, 2)));
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        CHECK(a.source.subtype.find("24 bit") != std::string::npos);
        CHECK(a.source.channels == 2);
        CHECK(a.source.frames == 44100);
        check_1khz(a, 0.5, 0.01, 1.0);
    }
    SECTION("32-bit float, 48 kHz, values beyond +-1 are kept (not an error)") {
        const fs::path file = dir / "float_hot.wav";
        write_bytes(file, make_wav({WavFormat::Float32, 48000, 1}, sine(1000, 1.5, 48000, 1.0)));
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        CHECK(a.source.subtype.find("float") != std::string::npos);
        check_1khz(a, 1.5, 0.01, 1.0);
    }
    SECTION("6-channel float: mono is the exact mean of the channels") {
        const fs::path file = dir / "six_dc.wav";
        std::vector<float> s;
        for (int i = 0; i < 1600; ++i)
            for (int c = 0; c < 6; ++c) s.push_back(0.1f * static_cast<float>(c));  // mean 0.25
        write_bytes(file, make_wav({WavFormat::Float32, 16000, 6}, s));
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        REQUIRE(a.samples.size() == 1600);
        for (float v : a.samples) REQUIRE(v == Approx(0.25f).margin(1e-6));
    }
    SECTION("a path with spaces, quotes and shell characters is used literally") {
        const fs::path file = dir / "my speech $(echo x) 'take 2' ;*.wav";
        write_bytes(file, make_wav({WavFormat::Pcm16, 16000, 1}, sine(1000, 0.5, 16000, 0.5)));
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        CHECK(a.samples.size() == 8000);
    }
}

TEST_CASE("decode: truncated and tiny files", "[decode]") {
    TempDir dir;
    SECTION("data chunk claims 1 s but holds 0.1 s: the 0.1 s present is decoded") {
        const fs::path file = dir / "truncated.wav";
        const auto s = sine(1000, 0.5, 16000, 0.1);
        write_bytes(file, make_wav({WavFormat::Pcm16, 16000, 1}, s, 16000 * 2));
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        CHECK(a.source.frames == 1600);
        CHECK(a.samples.size() == 1600);
        CHECK(a.duration_s() == Approx(0.1).margin(0.001));
    }
    SECTION("one frame at the analysis rate gives one sample") {
        const fs::path file = dir / "one.wav";
        write_bytes(file, make_wav({WavFormat::Float32, 16000, 1}, {0.25f}));
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        REQUIRE(a.samples.size() == 1);
        CHECK(a.samples[0] == Approx(0.25f));
        CHECK(a.source.frames == 1);
    }
    SECTION("one frame at 192 kHz still gives one sample (decode_audio never returns empty)") {
        // resample() alone gives round(1 * 16000 / 192000) = 0 samples; decode_audio pads to 1.
        const fs::path file = dir / "one_192k.wav";
        write_bytes(file, make_wav({WavFormat::Pcm16, 192000, 1}, {0.5f}));
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        CHECK(a.samples.size() == 1);
        CHECK(a.source.frames == 1);
        CHECK(std::isfinite(a.samples[0]));
    }
    SECTION("three frames at 22.05 kHz give round(3 * 16000 / 22050) = 2 samples") {
        const fs::path file = dir / "three.wav";
        write_bytes(file, make_wav({WavFormat::Pcm16, 22050, 1}, {0.1f, 0.2f, 0.3f}));
        const Audio a = promanim::decode_audio(file, DecodeParams{});
        CHECK(a.samples.size() == 2);
    }
}

TEST_CASE("decode: truncated compressed and chunked files (sox)", "[decode]") {
    SKIP_WITHOUT_SOX();
    TempDir dir;
    const auto cut_in_half = [&](const fs::path& from, const fs::path& to) {
        std::ifstream in(from, std::ios::binary);
        std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        bytes.resize(bytes.size() / 2);
        write_bytes(to, std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
    };
    SECTION("FLAC cut in half decodes the part that is there") {
        sox_synth("-r 44100 -c 1 -b 16", dir / "full.flac", "synth 5 sine 1000 vol 0.5");
        cut_in_half(dir / "full.flac", dir / "half.flac");
        const Audio a = promanim::decode_audio(dir / "half.flac", DecodeParams{});
        CHECK(a.duration_s() > 1.0);
        CHECK(a.duration_s() < 4.0);
        CHECK(amplitude_at(a.samples, a.sample_rate_hz, 1000.0) == Approx(0.5).epsilon(0.02));
    }
    SECTION("AIFF cut in half decodes the part that is there") {
        sox_synth("-r 44100 -c 1 -b 16", dir / "full.aiff", "synth 5 sine 1000 vol 0.5");
        cut_in_half(dir / "full.aiff", dir / "half.aiff");
        const Audio a = promanim::decode_audio(dir / "half.aiff", DecodeParams{});
        CHECK(a.duration_s() == Approx(2.5).margin(0.01));
    }
    SECTION("OGG Vorbis cut in half: libsndfile reports an unknown length and reads nothing") {
        sox_synth("-r 44100 -c 1", dir / "full.ogg", "synth 5 sine 1000 vol 0.5");
        cut_in_half(dir / "full.ogg", dir / "half.ogg");
        expect_audio_error(dir / "half.ogg", "contains no audio samples");
    }
    SECTION("CAF cut in half: libsndfile calls it malformed") {
        sox_synth("-r 44100 -c 1 -b 16", dir / "full.caf", "synth 5 sine 1000 vol 0.5");
        cut_in_half(dir / "full.caf", dir / "half.caf");
        expect_audio_error(dir / "half.caf", "damaged or truncated");
    }
}

// ================================ Error matrix ===============================================

TEST_CASE("decode: error matrix", "[decode]") {
    TempDir dir;
    SECTION("missing file") {
        expect_audio_error(dir / "nope.wav", "does not exist");
    }
    SECTION("directory") {
        fs::create_directory(dir / "folder.wav");
        expect_audio_error(dir / "folder.wav", "is a directory");
    }
    SECTION("zero-byte file") {
        write_bytes(dir / "empty.wav", {});
        expect_audio_error(dir / "empty.wav", "is empty (0 bytes)");
    }
    SECTION("WAV header only (44 bytes, data size 0)") {
        const auto bytes = make_wav({WavFormat::Pcm16, 16000, 1}, {});
        REQUIRE(bytes.size() == 44);
        write_bytes(dir / "header_only.wav", bytes);
        expect_audio_error(dir / "header_only.wav", "contains no audio samples");
    }
    SECTION("WAV header claiming 1 s with no data at all") {
        write_bytes(dir / "claims.wav", make_wav({WavFormat::Pcm16, 16000, 1}, {}, 32000));
        expect_audio_error(dir / "claims.wav", "contains no audio samples");
    }
    SECTION("random bytes named .wav") {
        std::mt19937 rng(1234);
        std::vector<std::uint8_t> bytes(4096);
        for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
        write_bytes(dir / "noise.wav", bytes);
        const auto msg = expect_audio_error(dir / "noise.wav", "not audio in a format libsndfile can read");
        CHECK(msg.find("libsndfile: \"") != std::string::npos);  // sf_strerror text is quoted
    }
    SECTION("text file named .wav") {
        const std::string text = "this is not audio, just some words in a text file\n";
        write_bytes(dir / "words.wav", std::vector<std::uint8_t>(text.begin(), text.end()));
        expect_audio_error(dir / "words.wav", "not audio");
    }
    SECTION("GLB model named .wav: the message suggests swapped arguments") {
        std::vector<std::uint8_t> glb;
        put_tag(glb, "glTF");
        put_u32(glb, 2);
        put_u32(glb, 12 + 8 + 4);
        put_u32(glb, 4);
        put_tag(glb, "JSON");
        put_tag(glb, "{}  ");
        write_bytes(dir / "pim.wav", glb);
        const auto msg = expect_audio_error(dir / "pim.wav", "GLB");
        CHECK(msg.find("--rig") != std::string::npos);
    }
    SECTION("float WAV with a NaN in the last, partial block of the finite check") {
        auto s = sine(1000, 0.5, 16000, 0.5);
        s[s.size() - 3] = -std::numeric_limits<float>::quiet_NaN();
        s[s.size() - 2] = std::numeric_limits<float>::infinity();
        write_bytes(dir / "nan_end.wav", make_wav({WavFormat::Float32, 16000, 1}, s));
        const auto msg = expect_audio_error(dir / "nan_end.wav", "NaN");
        CHECK(msg.find("sample frame " + std::to_string(s.size() - 3)) != std::string::npos);
    }
    SECTION("float WAV with a NaN names the sample index and time") {
        auto s = sine(1000, 0.5, 16000, 0.5);
        s[4000] = std::numeric_limits<float>::quiet_NaN();
        write_bytes(dir / "nan.wav", make_wav({WavFormat::Float32, 16000, 1}, s));
        const auto msg = expect_audio_error(dir / "nan.wav", "NaN");
        CHECK(msg.find("sample frame 4000") != std::string::npos);
        CHECK(msg.find("0.250 s") != std::string::npos);
    }
    SECTION("stereo float WAV with +Inf in the right channel, past the first read block") {
        auto s = sine(1000, 0.5, 16000, 10.0, 2);
        s[2 * 100000 + 1] = std::numeric_limits<float>::infinity();
        write_bytes(dir / "inf.wav", make_wav({WavFormat::Float32, 16000, 2}, s));
        const auto msg = expect_audio_error(dir / "inf.wav", "infinite");
        CHECK(msg.find("sample frame 100000 (channel 1, at 6.250 s)") != std::string::npos);
    }
    SECTION("longer than max_duration_s (checked from the header)") {
        write_bytes(dir / "long.wav", make_wav({WavFormat::Pcm16, 16000, 1}, sine(1000, 0.5, 16000, 2.0)));
        DecodeParams p;
        p.max_duration_s = 1.5;
        expect_audio_error(dir / "long.wav", "over the limit of 1.500 s", p);
        p.max_duration_s = 2.0;  // exactly at the limit is accepted
        CHECK(promanim::decode_audio(dir / "long.wav", p).samples.size() == 32000);
    }
    SECTION("sample rate below 8 kHz") {
        write_bytes(dir / "4k.wav", make_wav({WavFormat::Pcm16, 4000, 1}, sine(500, 0.5, 4000, 0.5)));
        expect_audio_error(dir / "4k.wav", "sample rate of 4000 Hz");
    }
    SECTION("sample rate above 192 kHz") {
        write_bytes(dir / "384k.wav", make_wav({WavFormat::Pcm16, 384000, 1}, sine(500, 0.5, 384000, 0.1)));
        expect_audio_error(dir / "384k.wav", "sample rate of 384000 Hz");
    }
    SECTION("an analysis rate outside 8-48 kHz is a caller bug (Internal), not an audio error") {
        write_bytes(dir / "ok.wav", make_wav({WavFormat::Pcm16, 16000, 1}, sine(1000, 0.5, 16000, 0.1)));
        DecodeParams p;
        p.analysis_rate_hz = 96000;
        try {
            (void)promanim::decode_audio(dir / "ok.wav", p);
            FAIL("no error");
        } catch (const Error& e) {
            CHECK(e.kind() == ErrorKind::Internal);
        }
    }
}

// ================================ mix_to_mono / resample =====================================

TEST_CASE("mix_to_mono", "[decode]") {
    CHECK(promanim::mix_to_mono({0.5f, -0.5f, 0.25f}, 1) == std::vector<float>{0.5f, -0.5f, 0.25f});
    CHECK(promanim::mix_to_mono({1.0f, 0.0f, 0.5f, 0.5f}, 2) == std::vector<float>{0.5f, 0.5f});
    CHECK(promanim::mix_to_mono({}, 2).empty());
    const auto m = promanim::mix_to_mono({0.0f, 0.1f, 0.2f, 0.3f, 0.4f, 0.5f}, 6);
    REQUIRE(m.size() == 1);
    CHECK(m[0] == Approx(0.25f));
    CHECK_THROWS_AS(promanim::mix_to_mono({1.0f, 2.0f, 3.0f}, 2), Error);
    CHECK_THROWS_AS(promanim::mix_to_mono({1.0f}, 0), Error);
}

TEST_CASE("resample: length is round(n * to / from)", "[decode]") {
    const std::pair<int, int> pairs[] = {{44100, 16000}, {48000, 16000}, {8000, 16000},
                                         {22050, 16000}, {192000, 16000}, {16000, 48000},
                                         {96000, 8000}};
    for (auto [from, to] : pairs) {
        for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{2}, std::size_t{7},
                              std::size_t{1000}, std::size_t{65535}, std::size_t{65536},
                              std::size_t{65537}, std::size_t{200001}}) {
            const std::vector<float> in(n, 0.1f);
            const auto out = promanim::resample(in, from, to);
            INFO(from << " -> " << to << " Hz, n = " << n);
            CHECK(out.size() == static_cast<std::size_t>(std::llround(static_cast<double>(n) * to / from)));
        }
    }
    const std::vector<float> same = {0.1f, -0.2f, 0.3f};
    CHECK(promanim::resample(same, 16000, 16000) == same);
    CHECK_THROWS_AS(promanim::resample(same, 0, 16000), Error);
    CHECK_THROWS_AS(promanim::resample(same, 1000, 1000000), Error);
}

TEST_CASE("resample: a long input is chunked without seams or delay", "[decode]") {
    // 12 s at 44.1 kHz = 529200 samples: 9 internal chunks. The output must match the ideal
    // 1 kHz sine sampled at 16 kHz sample for sample (so no latency, no glitch at chunk joins).
    const auto in = sine(1000, 0.5, 44100, 12.0);
    const auto out = promanim::resample(in, 44100, 16000);
    REQUIRE(out.size() == 192000);
    const auto ideal = sine(1000, 0.5, 16000, 12.0);
    double max_err = 0;
    for (std::size_t i = 200; i + 200 < out.size(); ++i)
        max_err = std::max(max_err, static_cast<double>(std::fabs(out[i] - ideal[i])));
    CHECK(max_err < 2e-3);
    CHECK(amplitude_at(out, 16000, 1000.0) == Approx(0.5).epsilon(0.002));
}

TEST_CASE("resample: content above the new Nyquist frequency is filtered out", "[decode]") {
    const auto in = sine(12000, 0.5, 48000, 1.0);  // above 8 kHz: must vanish at 16 kHz
    const auto out = promanim::resample(in, 48000, 16000);
    std::vector<float> mid(out.begin() + 1000, out.end() - 1000);
    CHECK(peak(mid) < 1e-3);
}

TEST_CASE("decode: a file that is not audio leaves no descriptor open", "[decode]") {
    // libsndfile 1.2.0 closes the descriptor it is given when sf_open_fd fails, whatever close_desc
    // says, so decode_audio gives it a duplicate to own and closes its own original (closing the one
    // libsndfile had closed would close whatever another thread opened under that number in between:
    // the batch test with --jobs 2 saw "Bad file descriptor" that way). Nothing may leak either: a
    // batch over thousands of bad files would run out of descriptors.
    TempDir dir;
    const fs::path bad = dir / "not_audio.wav";
    std::ofstream(bad) << "not audio at all";
    auto open_descriptors = [] {
        return std::distance(fs::directory_iterator("/proc/self/fd"), fs::directory_iterator{});
    };
    const auto before = open_descriptors();
    for (int i = 0; i < 50; ++i) CHECK_THROWS_AS(promanim::decode_audio(bad, DecodeParams{}), Error);
    CHECK(open_descriptors() == before);
}
