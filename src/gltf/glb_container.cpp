#include "gltf/glb_container.hpp"

#include <cstring>

#include "promanim/error.hpp"

namespace promanim {

namespace {

constexpr std::uint32_t kMagic = 0x46546C67;      // "glTF"
constexpr std::uint32_t kJsonChunk = 0x4E4F534A;  // "JSON"
constexpr std::uint32_t kBinChunk = 0x004E4942;   // "BIN\0"

std::uint32_t read_u32(const std::vector<std::uint8_t>& b, std::size_t at) {
    return std::uint32_t(b[at]) | std::uint32_t(b[at + 1]) << 8 | std::uint32_t(b[at + 2]) << 16 |
           std::uint32_t(b[at + 3]) << 24;
}

void append_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

}  // namespace

bool looks_like_glb(const std::vector<std::uint8_t>& bytes) { return bytes.size() >= 4 && read_u32(bytes, 0) == kMagic; }

GlbChunks parse_glb(const std::vector<std::uint8_t>& bytes, const std::string& name) {
    auto fail = [&name](const std::string& problem) { throw Error(ErrorKind::Rig, name + ": invalid GLB: " + problem); };
    if (bytes.size() < 20) fail("file is " + std::to_string(bytes.size()) + " bytes, shorter than a GLB header");
    if (read_u32(bytes, 0) != kMagic) fail("wrong magic (not a binary glTF file)");
    if (const std::uint32_t version = read_u32(bytes, 4); version != 2)
        fail("container version " + std::to_string(version) + ", only version 2 is supported");
    const std::uint32_t length = read_u32(bytes, 8);
    if (length != bytes.size())
        fail("length field says " + std::to_string(length) + " bytes but the file has " + std::to_string(bytes.size()) +
             " (truncated or corrupt)");

    GlbChunks out;
    std::size_t at = 12;
    bool first = true;
    while (at < bytes.size()) {
        if (bytes.size() - at < 8) fail("chunk header at byte " + std::to_string(at) + " is cut off");
        const std::uint32_t chunk_length = read_u32(bytes, at);
        const std::uint32_t type = read_u32(bytes, at + 4);
        at += 8;
        if (chunk_length > bytes.size() - at)
            fail("chunk at byte " + std::to_string(at - 8) + " claims " + std::to_string(chunk_length) +
                 " bytes, past the end of the file");
        if (first && type != kJsonChunk) fail("the first chunk is not JSON");
        if (first) {
            out.json.assign(reinterpret_cast<const char*>(bytes.data() + at), chunk_length);
        } else if (type == kBinChunk) {
            if (out.bin) fail("more than one BIN chunk");
            out.bin.emplace(bytes.begin() + static_cast<std::ptrdiff_t>(at),
                            bytes.begin() + static_cast<std::ptrdiff_t>(at + chunk_length));
        } else if (type == kJsonChunk) {
            fail("more than one JSON chunk");
        }
        // Unknown chunk types are skipped, as the spec requires.
        at += chunk_length;
        first = false;
    }
    if (first) fail("no JSON chunk");
    return out;
}

std::vector<std::uint8_t> make_glb(const std::string& json, const std::vector<std::uint8_t>* bin) {
    // JSON is padded with spaces and BIN with zeros to 4-byte boundaries (spec 4.4.3).
    const std::size_t json_padded = (json.size() + 3) & ~std::size_t{3};
    const std::size_t bin_padded = bin ? (bin->size() + 3) & ~std::size_t{3} : 0;
    const std::size_t total = 12 + 8 + json_padded + (bin ? 8 + bin_padded : 0);
    std::vector<std::uint8_t> out;
    out.reserve(total);
    append_u32(out, kMagic);
    append_u32(out, 2);
    append_u32(out, static_cast<std::uint32_t>(total));
    append_u32(out, static_cast<std::uint32_t>(json_padded));
    append_u32(out, kJsonChunk);
    out.insert(out.end(), json.begin(), json.end());
    out.resize(out.size() + (json_padded - json.size()), ' ');
    if (bin) {
        append_u32(out, static_cast<std::uint32_t>(bin_padded));
        append_u32(out, kBinChunk);
        out.insert(out.end(), bin->begin(), bin->end());
        out.resize(out.size() + (bin_padded - bin->size()), 0);
    }
    return out;
}

}  // namespace promanim
