// What the writer needs of the input: the original JSON, untouched, and the bytes of every buffer and
// external image. Writing appends to this; it never re-serialises a parsed model, so unknown
// extensions, extras and their number formatting pass through exactly.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "promanim/rig.hpp"

namespace promanim {

using Bytes = std::vector<std::uint8_t>;

struct RigDocument::Source {
    std::filesystem::path path;
    bool was_glb = false;
    nlohmann::ordered_json json;
    // One entry per glTF buffer; empty optional for a buffer that has no data by design
    // (an EXT_meshopt_compression fallback buffer).
    std::vector<std::optional<Bytes>> buffers;
    // One entry per glTF image: the file's bytes for images stored as external files (so a GLB output
    // can carry them), empty for images in buffer views or data URIs (already carried).
    std::vector<std::optional<Bytes>> external_images;
};

// Checks the text of a relative URI from an untrusted rig and returns the relative path it names.
// Refuses absolute paths, '..' components, schemes other than data: and percent-decodes. Where the
// path really leads (symlinks) is checked when the file is opened (read_rig.cpp, read_beneath).
std::filesystem::path relative_uri_path(const std::string& uri, const std::string& what,
                                        const std::filesystem::path& rig_path);

// Decodes `data:[mime];base64,...`; returns empty optional if the URI is not a data URI; throws if it
// is one but is not valid base64.
std::optional<Bytes> decode_data_uri(const std::string& uri, const std::string& what,
                                     const std::filesystem::path& rig_path);
std::string encode_data_uri(const Bytes& bytes, const std::string& mime);

}  // namespace promanim
