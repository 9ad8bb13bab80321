// Writer stage: the rig exactly as read, plus one animation appended.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "promanim/rig.hpp"
#include "promanim/tracks.hpp"

namespace promanim {

enum class BufferStorage {
    Embedded,  // .gltf: every buffer as a base64 data URI in the JSON
    Sidecar,   // .gltf: every buffer as a .bin file beside the output (written atomically too)
};

// Where the baked animation goes among the rig's own clips. Importers that pick one animation (Blender
// makes animation 0 the active action, autoplaying web viewers start animation 0) show the first.
enum class AnimationPlace {
    First,  // animation 0; the rig's clips follow in their order (default)
    Last,   // after the rig's clips, which keep their indices
};

struct WriteOptions {
    std::string animation_name = "promanim";
    AnimationPlace place = AnimationPlace::First;
    bool keep_rig_animations = true;  // false: the rig's clips and the data only they used are left out
    bool keep_textures = true;        // false: textures, images and samplers are left out (review files)
    BufferStorage gltf_buffers = BufferStorage::Sidecar;  // ignored for .glb/.vrm, which carry one BIN chunk
};

struct WriteStats {
    std::size_t bytes_written = 0;
    std::size_t channels = 0;
    std::vector<std::string> warnings;
};

// Output format follows the extension: .glb and .vrm write binary glTF, .gltf writes JSON.
// Every buffer view of the input keeps its bytes; new data is appended after them. Leaving out clips or
// textures also leaves out the accessors, buffer views and bytes only they used, and re-packs the
// remaining views (same bytes, same alignment, smaller offsets). The file (and any
// side-car) is written to a temporary file in the destination folder and renamed into place, so a
// failure never leaves a partial output. Throws Error(Output).
WriteStats write_animated_gltf(const RigDocument& rig, const Tracks& tracks, const WriteOptions& options,
                               const std::filesystem::path& output);

// Writes bytes to path through a temporary file in the same folder and an atomic rename.
void write_file_atomically(const std::filesystem::path& path, const std::string& bytes);

}  // namespace promanim
