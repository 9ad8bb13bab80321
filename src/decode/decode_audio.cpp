// Decode stage: any file libsndfile reads -> mono float samples at the analysis rate.
//
// Memory: the file is read in blocks of at most kBlockSamples interleaved samples, each block is
// mixed to mono and pushed straight through a streaming libsamplerate converter, so the decoder
// only ever holds one block plus the output (never the whole file at its original rate and
// channel count). The duration cap is checked from the header before anything is read, and again
// while reading for files whose header does not state a frame count.
//
// Converter quality: SRC_SINC_FASTEST, libsamplerate's shortest band-limited sinc filter. Its stop
// band is 97 dB down (the same as MEDIUM) and its pass band covers 80 % of the output Nyquist band
// (0-6.4 kHz at 16 kHz): still beyond what the analysis needs (F0 below 600 Hz, F1/F2 below 3 kHz,
// the vowel band below 1 kHz, RMS level). It is about 4x faster than MEDIUM (measured here: 10 min of
// 44.1 kHz speech, 6.8 s -> 1.7 s of decoding), and decoding was the largest stage for long files.
// The format, rate and analysis tests pass unchanged with it; MEDIUM or BEST would only widen the
// pass band above anything promanim measures.

#include "promanim/audio.hpp"
#include "promanim/error.hpp"
#include "common/parallel.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <samplerate.h>
#include <sndfile.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

namespace promanim {
namespace {

constexpr int kMinSourceRateHz = 8000;
constexpr int kMaxSourceRateHz = 192000;
constexpr int kMinAnalysisRateHz = 8000;
constexpr int kMaxAnalysisRateHz = 48000;
constexpr double kMaxDurationCapS = 86400.0;
constexpr int kConverter = SRC_SINC_FASTEST;
// Interleaved samples per read block (256 KiB of floats), whatever the channel count.
constexpr sf_count_t kBlockSamples = 65536;
// Mono samples per src_process call when resampling a buffer already in memory.
constexpr long kResampleChunk = 65536;

const char* const kConvertHint =
    "convert it to WAV or FLAC, e.g. `ffmpeg -i IN -ac 1 out.wav` or `sox IN out.wav`";

std::string quoted(const std::filesystem::path& path) { return "'" + path.string() + "'"; }

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& problem) {
    throw Error(ErrorKind::Audio, "audio file " + quoted(path) + ": " + problem);
}

std::string format_seconds(double s) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3f s", s);
    return buf;
}

std::string format_name(int format_code) {
    SF_FORMAT_INFO info{};
    info.format = format_code;
    if (sf_command(nullptr, SFC_GET_FORMAT_INFO, &info, sizeof info) == 0 && info.name != nullptr)
        return info.name;
    char buf[32];
    std::snprintf(buf, sizeof buf, "unknown (0x%x)", static_cast<unsigned>(format_code));
    return buf;
}

bool starts_with_bytes(int fd, const char* magic, std::size_t n) {
    std::string head(n, '\0');
    const ssize_t got = ::pread(fd, head.data(), n, 0);
    return got == static_cast<ssize_t>(n) && std::memcmp(head.data(), magic, n) == 0;
}

struct SndfileCloser {
    void operator()(SNDFILE* f) const noexcept { sf_close(f); }
};
using SndfilePtr = std::unique_ptr<SNDFILE, SndfileCloser>;

struct FdCloser {
    int fd = -1;
    ~FdCloser() {
        if (fd >= 0) ::close(fd);
    }
};

// Streaming mono resampler: push blocks, then finish(). Output length is exactly
// round(total_in * to / from); the converter's own count can differ by a sample at the end, so the
// tail is padded with zeros or trimmed.
class StreamResampler {
public:
    StreamResampler(int from_hz, int to_hz, std::vector<float>& out)
        : ratio_(static_cast<double>(to_hz) / from_hz), passthrough_(from_hz == to_hz), out_(out) {
        if (!passthrough_) {
            int err = 0;
            state_ = src_new(kConverter, 1, &err);
            if (state_ == nullptr)
                throw Error(ErrorKind::Internal,
                            std::string("libsamplerate could not create a converter: ") +
                                src_strerror(err));
        }
    }
    ~StreamResampler() {
        if (state_ != nullptr) src_delete(state_);
    }
    StreamResampler(const StreamResampler&) = delete;
    StreamResampler& operator=(const StreamResampler&) = delete;

    void push(const float* in, long n) { process(in, n, false); }
    // Passthrough only: the caller appended n samples to the output itself (read straight into it,
    // which saves a copy of the whole file).
    void appended(long n) { total_in_ += n; }
    bool passthrough() const { return passthrough_; }

    void finish() {
        if (!passthrough_) process(nullptr, 0, true);
        const auto target = static_cast<std::size_t>(
            std::llround(static_cast<double>(total_in_) * ratio_));
        out_.resize(target, 0.0f);
    }

    std::int64_t total_in() const { return total_in_; }

private:
    void process(const float* in, long n, bool end) {
        total_in_ += n;
        if (passthrough_) {
            out_.insert(out_.end(), in, in + n);
            return;
        }
        SRC_DATA d{};
        d.src_ratio = ratio_;
        d.data_in = in;
        d.input_frames = n;
        d.end_of_input = end ? 1 : 0;
        d.data_out = scratch_.data();
        d.output_frames = static_cast<long>(scratch_.size());
        for (;;) {
            const int err = src_process(state_, &d);
            if (err != 0)
                throw Error(ErrorKind::Internal,
                            std::string("libsamplerate failed: ") + src_strerror(err));
            out_.insert(out_.end(), scratch_.data(), scratch_.data() + d.output_frames_gen);
            d.data_in += d.input_frames_used;
            d.input_frames -= d.input_frames_used;
            // Done when all input is consumed and, at the end, the converter has flushed its tail.
            if (d.input_frames == 0 && (!end || d.output_frames_gen == 0)) break;
            if (d.input_frames_used == 0 && d.output_frames_gen == 0 && !end) break;
        }
    }

    double ratio_;
    bool passthrough_;
    std::vector<float>& out_;
    SRC_STATE* state_ = nullptr;
    std::vector<float> scratch_ = std::vector<float>(16384);
    std::int64_t total_in_ = 0;
};

bool is_uncompressed(int subtype) {
    switch (subtype) {
    case SF_FORMAT_PCM_S8: case SF_FORMAT_PCM_U8: case SF_FORMAT_PCM_16: case SF_FORMAT_PCM_24:
    case SF_FORMAT_PCM_32: case SF_FORMAT_FLOAT: case SF_FORMAT_DOUBLE:
        return true;
    default:
        return false;
    }
}

// Index of the first NaN or infinite value of v[0..n), or n. A float is finite unless its exponent bits
// are all ones; the scan takes the largest |bits| of each block of 256 in four lanes (the compiler's
// vector loop, no branch per value) and looks for the value only in a block that has one.
std::size_t first_non_finite(const float* v, std::size_t n) {
    typedef std::uint32_t Bits __attribute__((vector_size(16)));
    constexpr std::uint32_t kExponent = 0x7f800000u;
    constexpr std::size_t kBlock = 256;
    auto scan = [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i)
            if (!std::isfinite(v[i])) return i;
        return end;
    };
    std::size_t i = 0;
    for (; i + kBlock <= n; i += kBlock) {
        Bits top{};
        for (std::size_t k = 0; k < kBlock; k += 4) {
            Bits b;
            std::memcpy(&b, v + i + k, sizeof b);
            b &= 0x7fffffffu;
            top = b > top ? b : top;
        }
        if (std::max(std::max(top[0], top[1]), std::max(top[2], top[3])) >= kExponent) return scan(i, i + kBlock);
    }
    return scan(i, n);
}

// v[i] * (1 / 0x8000) as libsndfile's float read of 16-bit PCM computes it (exact in float), eight
// values at a time in vector registers (plain SSE2 / NEON through the compiler's vector extensions).
void shorts_to_floats(const short* v, std::size_t n, float* out) {
    typedef short Short8 __attribute__((vector_size(16)));
    typedef float Float8 __attribute__((vector_size(32)));
    constexpr float kScale = 1.0f / 32768.0f;
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        Short8 s;
        std::memcpy(&s, v + i, sizeof s);
        const Float8 f = __builtin_convertvector(s, Float8) * kScale;
        std::memcpy(out + i, &f, sizeof f);
    }
    for (; i < n; ++i) out[i] = static_cast<float>(v[i]) * kScale;
}

void check_rates(int from_hz, int to_hz) {
    if (from_hz <= 0 || to_hz <= 0 ||
        src_is_valid_ratio(static_cast<double>(to_hz) / from_hz) == 0)
        throw Error(ErrorKind::Internal, "resample: cannot convert " + std::to_string(from_hz) +
                                             " Hz to " + std::to_string(to_hz) +
                                             " Hz (rates must be positive, ratio within 1/256..256)");
}

}  // namespace

std::vector<float> mix_to_mono(const std::vector<float>& interleaved, int channels) {
    if (channels <= 0 || interleaved.size() % static_cast<std::size_t>(channels) != 0)
        throw Error(ErrorKind::Internal, "mix_to_mono: " + std::to_string(interleaved.size()) +
                                             " samples is not a whole number of " +
                                             std::to_string(channels) + "-channel frames");
    const auto ch = static_cast<std::size_t>(channels);
    const std::size_t frames = interleaved.size() / ch;
    if (ch == 1) return interleaved;
    std::vector<float> mono(frames);
    for (std::size_t f = 0; f < frames; ++f) {
        double sum = 0.0;  // double: no precision loss or overflow for many loud channels
        const float* frame = interleaved.data() + f * ch;
        for (std::size_t c = 0; c < ch; ++c) sum += frame[c];
        mono[f] = static_cast<float>(sum / static_cast<double>(ch));
    }
    return mono;
}

std::vector<float> resample(const std::vector<float>& mono, int from_hz, int to_hz) {
    check_rates(from_hz, to_hz);
    std::vector<float> out;
    out.reserve(static_cast<std::size_t>(
                    std::llround(static_cast<double>(mono.size()) * to_hz / from_hz)) +
                1);
    StreamResampler rs(from_hz, to_hz, out);  // one converter across chunks: no seams
    for (std::size_t pos = 0; pos < mono.size();) {
        const long n = static_cast<long>(
            std::min<std::size_t>(static_cast<std::size_t>(kResampleChunk), mono.size() - pos));
        rs.push(mono.data() + pos, n);
        pos += static_cast<std::size_t>(n);
    }
    rs.finish();
    return out;
}

Audio decode_audio(const std::filesystem::path& path, const DecodeParams& params, unsigned threads) {
    if (params.analysis_rate_hz < kMinAnalysisRateHz || params.analysis_rate_hz > kMaxAnalysisRateHz)
        throw Error(ErrorKind::Internal, "decode_audio: analysis_rate_hz " +
                                             std::to_string(params.analysis_rate_hz) +
                                             " is outside [8000, 48000] (the caller must validate it)");
    if (!(params.max_duration_s > 0.0 && params.max_duration_s <= kMaxDurationCapS))
        throw Error(ErrorKind::Internal, "decode_audio: max_duration_s " +
                                             std::to_string(params.max_duration_s) +
                                             " is outside (0, 86400] (the caller must validate it)");

    // --- The file itself: exists, is a regular non-empty file, can be opened. ---
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(st)) {
        if (ec && ec != std::errc::no_such_file_or_directory)
            fail(path, "cannot be examined (" + ec.message() + "); check the path and its permissions");
        fail(path, "does not exist; check the path (it is relative to the current directory "
                   "unless absolute)");
    }
    if (std::filesystem::is_directory(st))
        fail(path, "is a directory, not an audio file; pass the path of a file inside it");
    if (!std::filesystem::is_regular_file(st))
        fail(path, "is not a regular file (a device, FIFO or socket); save the audio to a file first");

    FdCloser fd_guard;
    fd_guard.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd_guard.fd < 0) {
        const int e = errno;
        fail(path, std::string("cannot be opened (") + std::strerror(e) +
                       "); check that it is readable by this user");
    }
    struct stat fst {};
    if (::fstat(fd_guard.fd, &fst) != 0 || !S_ISREG(fst.st_mode))
        fail(path, "is not a regular file; save the audio to a file first");
    if (fst.st_size == 0)
        fail(path, "is empty (0 bytes); the recording or copy that produced it failed, "
                   "export the audio again");

    const bool looks_like_glb = starts_with_bytes(fd_guard.fd, "glTF", 4);

    SF_INFO info{};
    // libsndfile gets a duplicate of the descriptor to own (close_desc = SF_TRUE) and fd_guard keeps
    // the original. libsndfile 1.2.0 (Debian 12) closes the descriptor it was given when the open fails,
    // even with close_desc = SF_FALSE (libsndfile issue #949): with fd_guard closing it as well, the
    // second close hit whatever file another batch job's thread had opened under that number in
    // between (seen as "Bad file descriptor" reading a rig or an audio file in `batch --jobs 2`).
    const int lib_fd = ::fcntl(fd_guard.fd, F_DUPFD_CLOEXEC, 0);
    if (lib_fd < 0) {
        const int e = errno;
        fail(path, std::string("cannot be opened (") + std::strerror(e) + "); too many open files?");
    }
    SndfilePtr snd(sf_open_fd(lib_fd, SFM_READ, &info, SF_TRUE));
    if (!snd) {
        const int code = sf_error(nullptr);
        const std::string lib = std::string(" (libsndfile: \"") + sf_strerror(nullptr) + "\")";
        std::string problem;
        if (looks_like_glb)
            problem = "is not audio" + lib +
                      "; it starts with the glTF binary magic, so it looks like a GLB model: "
                      "did you swap the audio file and the --rig argument?";
        else if (code == SF_ERR_MALFORMED_FILE)
            problem = "is in a format libsndfile knows but is damaged or truncated" + lib + "; " +
                      "export the audio again, or try to repair it with `ffmpeg -i IN out.wav`";
        else if (code == SF_ERR_UNSUPPORTED_ENCODING)
            problem = std::string("uses a sample encoding libsndfile cannot decode") + lib + "; " +
                      kConvertHint;
        else
            problem = std::string("is not audio in a format libsndfile can read") + lib + "; " +
                      kConvertHint;
        fail(path, problem);
    }

    // --- The header: rate, channels, length. ---
    if (info.samplerate < kMinSourceRateHz || info.samplerate > kMaxSourceRateHz)
        fail(path, "has a sample rate of " + std::to_string(info.samplerate) +
                       " Hz, outside the supported 8000-192000 Hz; resample it, e.g. "
                       "`sox IN -r 16000 out.wav`");
    if (info.channels < 1)
        fail(path, "declares " + std::to_string(info.channels) +
                       " channels; the header is damaged, export the audio again");

    const bool frames_known = info.frames > 0 && info.frames != SF_COUNT_MAX;
    if (info.frames == 0)
        fail(path, "contains no audio samples (the header is there but the data is empty or "
                   "truncated); export the audio again");
    const double rate = info.samplerate;
    const auto max_frames = static_cast<sf_count_t>(std::floor(params.max_duration_s * rate));
    const std::string limit_text = "over the limit of " + format_seconds(params.max_duration_s) +
                                   "; split it into shorter files (e.g. `sox IN part.wav trim 0 "
                                   "3600 : newfile : restart`) or raise the limit with "
                                   "--max-audio-seconds (profile: decode.max_duration_s)";
    // The message names the flag that raises the cap (docs/security.md, "Limits").
    if (frames_known && info.frames > max_frames)
        fail(path, "is " + format_seconds(static_cast<double>(info.frames) / rate) + " long, " +
                       limit_text);

    Audio audio;
    audio.sample_rate_hz = params.analysis_rate_hz;
    audio.source.format = format_name(info.format & SF_FORMAT_TYPEMASK);
    audio.source.subtype = format_name(info.format & SF_FORMAT_SUBMASK);
    audio.source.sample_rate_hz = info.samplerate;
    audio.source.channels = info.channels;

    // --- The samples: read in blocks, check, mix, resample. ---
    // Integer PCM is normalised to [-1, 1) (libsndfile's default for float reads); float files
    // pass through unchanged, so values beyond +-1 are kept (clipping is the caller's business).
    const auto channels = static_cast<std::size_t>(info.channels);
    const sf_count_t block_frames =
        std::max<sf_count_t>(1, kBlockSamples / static_cast<sf_count_t>(channels));
    const std::size_t block_capacity = static_cast<std::size_t>(block_frames) * channels;
    std::vector<float> block(block_capacity);
    if (frames_known) {
        try {  // a hint only: a header that overstates its length must not fail the decode
            audio.samples.reserve(static_cast<std::size_t>(
                std::llround(static_cast<double>(info.frames) * params.analysis_rate_hz / rate) + 1));
        } catch (const std::bad_alloc&) {
        }
        // Uncompressed data: libsndfile's frame count is the data's own size, so the reserved room is
        // what will be written, and its pages can be committed on every thread at once (the larger
        // part of decoding an hour). A compressed stream's header could announce more than there is.
        if (is_uncompressed(info.format & SF_FORMAT_SUBMASK))
            populate_pages(audio.samples.data(), audio.samples.capacity() * sizeof(float), threads);
    }
    StreamResampler rs(info.samplerate, params.analysis_rate_hz, audio.samples);

    // Mono at the analysis rate (the usual speech file): read straight into the samples, as far as the
    // room reserved from the header goes (so a short last block never reallocates the whole file).
    sf_count_t frames_read = 0;
    const int subtype = info.format & SF_FORMAT_SUBMASK;
    const bool integer_pcm = is_uncompressed(subtype) && subtype != SF_FORMAT_FLOAT && subtype != SF_FORMAT_DOUBLE;
    const bool pcm16 = subtype == SF_FORMAT_PCM_16;
    std::vector<short> shorts(pcm16 && channels == 1 ? static_cast<std::size_t>(block_frames) : 0);
    for (;;) {
        const auto room = static_cast<sf_count_t>(audio.samples.capacity() - audio.samples.size());
        const sf_count_t in_place = channels == 1 && rs.passthrough() ? std::min(room, block_frames) : 0;
        float* dst = block.data();
        if (in_place > 0) {
            audio.samples.resize(audio.samples.size() + static_cast<std::size_t>(in_place));
            dst = audio.samples.data() + (audio.samples.size() - static_cast<std::size_t>(in_place));
        }
        sf_count_t got = 0;
        if (in_place > 0 && pcm16) {
            // 16-bit PCM: libsndfile's float read is each short times 1 / 0x8000 (exact in float), done
            // here in a loop the compiler vectorises instead of libsndfile's scalar one.
            got = sf_readf_short(snd.get(), shorts.data(), in_place);
            shorts_to_floats(shorts.data(), static_cast<std::size_t>(std::max<sf_count_t>(got, 0)), dst);
        } else {
            got = sf_readf_float(snd.get(), dst, in_place > 0 ? in_place : block_frames);
        }
        if (in_place > 0)
            audio.samples.resize(audio.samples.size() - static_cast<std::size_t>(in_place - std::max<sf_count_t>(got, 0)));
        if (got <= 0) break;
        if (frames_read + got > max_frames)
            fail(path, "is longer than " + format_seconds(params.max_duration_s) + " (" +
                           std::to_string(frames_read + got) + " frames read so far at " +
                           std::to_string(info.samplerate) + " Hz), " + limit_text);
        const auto n = static_cast<std::size_t>(got) * channels;
        // Integer PCM converts to finite floats only; float and compressed data are checked.
        if (!integer_pcm) {
            const std::size_t i = first_non_finite(dst, n);
            if (i < n) {
                const auto frame = frames_read + static_cast<sf_count_t>(i / channels);
                fail(path, std::string("sample frame ") + std::to_string(frame) + " (channel " +
                               std::to_string(i % channels) + ", at " +
                               format_seconds(static_cast<double>(frame) / rate) + ") is " +
                               (std::isnan(dst[i]) ? "NaN" : "infinite") +
                               "; the file is corrupt, export it again from the source recording");
            }
        }
        if (in_place > 0) {
            rs.appended(static_cast<long>(n));
            frames_read += got;
            continue;
        }
        block.resize(n);  // shrinking and regrowing never reallocates
        if (channels == 1) {
            rs.push(block.data(), static_cast<long>(n));
        } else {
            const std::vector<float> mono = mix_to_mono(block, info.channels);
            rs.push(mono.data(), static_cast<long>(mono.size()));
        }
        block.resize(block_capacity);
        frames_read += got;
    }
    if (sf_error(snd.get()) != SF_ERR_NO_ERROR)
        fail(path, std::string("could not be read after frame ") + std::to_string(frames_read) +
                       " (libsndfile: \"" + sf_strerror(snd.get()) + "\"); the file is damaged, " +
                       kConvertHint);
    if (frames_read == 0)
        fail(path, frames_known ? "contains no audio samples: libsndfile read none of the " +
                                      std::to_string(info.frames) +
                                      " frames its header announces (the file is truncated or "
                                      "damaged); export the audio again"
                                : std::string("contains no audio samples that libsndfile can read "
                                              "(the file is empty, truncated or damaged); "
                                              "export the audio again"));
    audio.source.frames = frames_read;
    // A recorder that stopped mid-write leaves a header announcing more than there is. What is
    // there is real speech, so it is animated, but the user must hear that the end is missing.
    // FLAC and friends keep the announced length in info.frames; for WAV-like containers
    // libsndfile clamps info.frames to the file and says so only in its log ("data : N (should be
    // M)"), in bytes of sample data.
    std::optional<double> announced_s;
    if (frames_known && frames_read < info.frames) announced_s = static_cast<double>(info.frames) / rate;
    if (!announced_s) {
        std::string log(8192, '\0');
        sf_command(snd.get(), SFC_GET_LOG_INFO, log.data(), static_cast<int>(log.size()));
        const std::size_t at = log.find("\ndata : ");
        if (at != std::string::npos) {
            const std::string line = log.substr(at + 8, log.find('\n', at + 1) - at - 8);
            long long said = 0, held = 0;
            if (std::sscanf(line.c_str(), "%lld (should be %lld)", &said, &held) == 2 && held > 0 && said > held)
                announced_s = static_cast<double>(frames_read) * static_cast<double>(said) /
                              static_cast<double>(held) / rate;
        }
    }
    if (announced_s)
        audio.warnings.push_back(path.string() + ": is truncated: its header announces " +
                                 format_seconds(*announced_s) + " of audio but the data ends at " +
                                 format_seconds(static_cast<double>(frames_read) / rate) +
                                 "; animating what is there");

    rs.finish();
    // A non-empty file always gives at least one sample, even when round(n * to / from) is 0
    // (e.g. 1 frame at 192 kHz -> 16 kHz), so every later stage may assume samples is non-empty.
    if (audio.samples.empty()) audio.samples.push_back(0.0f);
    // Finite input can only overflow the filter when it is near FLT_MAX; say so rather than pass
    // Inf on. (Samples that were not filtered were checked as they were read.)
    for (std::size_t i = 0; !rs.passthrough() && i < audio.samples.size(); ++i) {
        if (!std::isfinite(audio.samples[i]))
            fail(path, "holds sample values so large (near the float maximum) that resampling "
                       "overflowed at " +
                           format_seconds(static_cast<double>(i) / params.analysis_rate_hz) +
                           "; normalise the file, e.g. `sox IN out.wav gain -n -1`");
    }
    return audio;
}

}  // namespace promanim
