// What the watchable review page embeds: the speech as a small Ogg Vorbis stream written with
// libsndfile into memory, and the written model (the output's bytes; a .gltf with its buffers inlined).
#include <sndfile.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "promanim/error.hpp"
#include "promanim/report.hpp"

namespace promanim {

namespace {

// libsndfile's virtual I/O onto a growing string (Ogg writing only appends, but libsndfile may seek).
struct MemoryFile {
    std::string bytes;
    sf_count_t position = 0;
};

sf_count_t memory_length(void* user) { return static_cast<sf_count_t>(static_cast<MemoryFile*>(user)->bytes.size()); }

sf_count_t memory_seek(sf_count_t offset, int whence, void* user) {
    auto* m = static_cast<MemoryFile*>(user);
    const sf_count_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? m->position : static_cast<sf_count_t>(m->bytes.size());
    if (base + offset < 0) return -1;
    m->position = base + offset;
    return m->position;
}

sf_count_t memory_read(void* out, sf_count_t count, void* user) {
    auto* m = static_cast<MemoryFile*>(user);
    const sf_count_t size = static_cast<sf_count_t>(m->bytes.size());
    const sf_count_t n = std::clamp<sf_count_t>(size - m->position, 0, count);
    if (n > 0) std::memcpy(out, m->bytes.data() + m->position, static_cast<std::size_t>(n));
    m->position += n;
    return n;
}

sf_count_t memory_write(const void* in, sf_count_t count, void* user) {
    auto* m = static_cast<MemoryFile*>(user);
    const auto end = static_cast<std::size_t>(m->position + count);
    if (end > m->bytes.size()) m->bytes.resize(end);
    std::memcpy(m->bytes.data() + m->position, in, static_cast<std::size_t>(count));
    m->position += count;
    return count;
}

sf_count_t memory_tell(void* user) { return static_cast<MemoryFile*>(user)->position; }

// The Ogg page checksum: CRC-32 with polynomial 0x04C11DB7, MSB first, no reflection, zero initial
// value and no final inversion (RFC 3533 section 6).
std::uint32_t ogg_crc(const unsigned char* data, std::size_t size) {
    static const auto table = [] {
        std::array<std::uint32_t, 256> t{};
        for (std::uint32_t i = 0; i < 256; ++i) {
            std::uint32_t r = i << 24;
            for (int k = 0; k < 8; ++k) r = (r & 0x80000000u) ? (r << 1) ^ 0x04C11DB7u : r << 1;
            t[i] = r;
        }
        return t;
    }();
    std::uint32_t crc = 0;
    for (std::size_t i = 0; i < size; ++i) crc = (crc << 8) ^ table[((crc >> 24) ^ data[i]) & 0xFFu];
    return crc;
}

// libsndfile gives each Ogg stream a serial number from the clock (psf_rand_int32), so two runs would
// differ in those four bytes of every page. The page rewrites them to one constant and re-checksums,
// which keeps the report byte-identical for the same inputs; a single-stream file may use any serial.
void fix_ogg_serial(std::string& ogg) {
    constexpr std::uint32_t kSerial = 0x6d696e61;  // "anim"
    auto* data = reinterpret_cast<unsigned char*>(ogg.data());
    std::size_t at = 0;
    while (at + 27 <= ogg.size()) {
        if (std::memcmp(data + at, "OggS", 4) != 0)
            throw Error(ErrorKind::Internal, "the review page's Ogg Vorbis stream has no page at byte " + std::to_string(at));
        const std::size_t segments = data[at + 26];
        if (at + 27 + segments > ogg.size()) break;
        std::size_t body = 0;
        for (std::size_t s = 0; s < segments; ++s) body += data[at + 27 + s];
        const std::size_t length = 27 + segments + body;
        if (at + length > ogg.size())
            throw Error(ErrorKind::Internal, "the review page's Ogg Vorbis stream ends inside a page");
        for (int b = 0; b < 4; ++b) {
            data[at + 14 + b] = static_cast<unsigned char>(kSerial >> (8 * b));
            data[at + 22 + b] = 0;
        }
        const std::uint32_t crc = ogg_crc(data + at, length);
        for (int b = 0; b < 4; ++b) data[at + 22 + b] = static_cast<unsigned char>(crc >> (8 * b));
        at += length;
    }
}

std::string read_bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in)
        throw Error(ErrorKind::Output, path.string() + ": cannot read back the written file for the review page");
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A buffer URI the writer produced ("speech.bin", maybe percent-encoded) as a file name.
std::string decode_uri(const std::string& uri) {
    std::string out;
    for (std::size_t i = 0; i < uri.size(); ++i) {
        if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
            std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
            out.push_back(static_cast<char>(std::stoi(uri.substr(i + 1, 2), nullptr, 16)));
            i += 2;
        } else {
            out.push_back(uri[i]);
        }
    }
    return out;
}

}  // namespace

std::string base64(std::string_view bytes) {
    static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    std::size_t i = 0;
    for (; i + 3 <= bytes.size(); i += 3) {
        const std::uint32_t v = std::uint32_t(std::uint8_t(bytes[i])) << 16 | std::uint32_t(std::uint8_t(bytes[i + 1])) << 8 |
                                std::uint8_t(bytes[i + 2]);
        for (int k = 18; k >= 0; k -= 6) out.push_back(kAlphabet[(v >> k) & 63u]);
    }
    if (const std::size_t rest = bytes.size() - i) {
        std::uint32_t v = std::uint32_t(std::uint8_t(bytes[i])) << 16;
        if (rest == 2) v |= std::uint32_t(std::uint8_t(bytes[i + 1])) << 8;
        out.push_back(kAlphabet[(v >> 18) & 63u]);
        out.push_back(kAlphabet[(v >> 12) & 63u]);
        out.push_back(rest == 2 ? kAlphabet[(v >> 6) & 63u] : '=');
        out.push_back('=');
    }
    return out;
}

std::string encode_report_audio(const Audio& audio) {
    if (audio.sample_rate_hz <= 0 || audio.samples.empty())
        throw Error(ErrorKind::Internal, "the review page was given no audio to embed");
    const int rate = std::min(audio.sample_rate_hz, kReportAudioMaxRateHz);
    std::vector<float> samples =
        rate == audio.sample_rate_hz ? audio.samples : resample(audio.samples, audio.sample_rate_hz, rate);
    for (float& s : samples) s = std::clamp(s, -1.0f, 1.0f);

    MemoryFile file;
    SF_VIRTUAL_IO io{memory_length, memory_seek, memory_read, memory_write, memory_tell};
    SF_INFO info{};
    info.samplerate = rate;
    info.channels = 1;
    info.format = SF_FORMAT_OGG | SF_FORMAT_VORBIS;
    SNDFILE* sf = sf_open_virtual(&io, SFM_WRITE, &info, &file);
    if (!sf)
        throw Error(ErrorKind::Output, std::string("cannot encode the review page's audio as Ogg Vorbis (libsndfile: ") +
                                           sf_strerror(nullptr) + ")");
    double quality = kReportVorbisQuality;
    const bool quality_set = sf_command(sf, SFC_SET_VBR_ENCODING_QUALITY, &quality, sizeof quality) == SF_TRUE;
    const sf_count_t frames = static_cast<sf_count_t>(samples.size());
    const sf_count_t written = quality_set ? sf_writef_float(sf, samples.data(), frames) : 0;
    const std::string problem = sf_strerror(sf);
    sf_close(sf);
    if (!quality_set || written != frames)
        throw Error(ErrorKind::Output, "cannot encode the review page's audio as Ogg Vorbis (libsndfile: " + problem + ")");
    fix_ogg_serial(file.bytes);
    return std::move(file.bytes);
}

ReportModel read_report_model(const std::filesystem::path& output) {
    ReportModel model;
    model.name = output.filename().string();
    std::string ext = output.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    model.bytes = read_bytes(output);
    if (ext != ".gltf") return model;  // .glb and .vrm are binary glTF: one file, as written

    // JSON glTF: side-car buffers become data URIs so the page holds the whole model. Images with
    // their own URIs stay as they are; the page loads nothing from outside and says so.
    nlohmann::json doc;
    try {
        doc = nlohmann::json::parse(model.bytes);
    } catch (const std::exception& e) {
        throw Error(ErrorKind::Internal, output.string() + ": the written glTF is not JSON: " + e.what());
    }
    if (doc.contains("buffers") && doc["buffers"].is_array())
        for (auto& buffer : doc["buffers"]) {
            if (!buffer.contains("uri") || !buffer["uri"].is_string()) continue;
            const std::string uri = buffer["uri"].get<std::string>();
            if (uri.rfind("data:", 0) == 0) continue;
            buffer["uri"] = "data:application/octet-stream;base64," + base64(read_bytes(output.parent_path() / decode_uri(uri)));
        }
    model.bytes = doc.dump();
    return model;
}

}  // namespace promanim
