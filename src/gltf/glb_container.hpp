// The GLB binary container (glTF 2.0 spec, section 4.4): 12-byte header, a JSON chunk and an optional
// BIN chunk, each 4-byte aligned.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace promanim {

struct GlbChunks {
    std::string json;
    std::optional<std::vector<std::uint8_t>> bin;
};

bool looks_like_glb(const std::vector<std::uint8_t>& bytes);
// Throws Error(Rig) naming `name` for a wrong magic, version, length field or chunk layout.
GlbChunks parse_glb(const std::vector<std::uint8_t>& bytes, const std::string& name);
std::vector<std::uint8_t> make_glb(const std::string& json, const std::vector<std::uint8_t>* bin);

}  // namespace promanim
