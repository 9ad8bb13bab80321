// EXT_meshopt_compression: decoding the buffer views an animation reads, so compressed clips can be
// sampled. meshoptimizer.h stays behind this file; the rest of the reader sees decoded bytes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include <nlohmann/json.hpp>

#include "gltf/gltf_source.hpp"

namespace promanim {

// Decoded view index -> the view's uncompressed bytes (exactly its byteLength).
using DecodedViews = std::map<std::size_t, Bytes>;

// Decodes each view in `views` that carries EXT_meshopt_compression (views without it are skipped),
// from the compressed range in `buffers`. The extension's JSON is untrusted: mode, filter,
// byteStride and count are checked against the extension's rules before anything is decoded, the
// compressed range against its buffer, and the decoded total against `max_decoded_bytes` (what the
// rig size limit leaves after the file and its buffers). Any
// violation, or a bitstream meshoptimizer rejects, throws Error(Rig) naming `rig` and the view.
// `doc` must have passed the reader's buffer-view JSON checks (integers where integers belong).
DecodedViews decode_meshopt_views(const nlohmann::ordered_json& doc, const std::vector<std::optional<Bytes>>& buffers,
                                  const std::set<std::size_t>& views, std::uint64_t max_decoded_bytes,
                                  const std::filesystem::path& rig);

}  // namespace promanim
