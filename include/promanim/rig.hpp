// The project's own view of a character: what the scheduler and baker need to know about a rig.
// The untouched glTF document that the writer appends to stays opaque (RigDocument::Source).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

namespace promanim {

enum class TrackPath { Translation, Rotation, Scale, Weights };
const char* to_string(TrackPath path);

struct RigNode {
    std::string name;               // may be empty: glTF names are optional
    int parent = -1;
    std::vector<int> children;
    glm::vec3 translation{0.0f};    // rest pose (the node's own TRS, or its decomposed matrix)
    glm::quat rotation{1.0f, 0.0f, 0.0f, 0.0f};
    glm::vec3 scale{1.0f};
    int mesh = -1;
    bool is_joint = false;          // listed by some skin
};

struct RigMesh {
    std::string name;
    std::size_t target_count = 0;           // morph targets, the same on every primitive
    std::vector<std::string> target_names;  // from mesh.extras.targetNames or primitive extras; may be empty
    std::vector<float> default_weights;     // mesh.weights, or zeros
};

// One channel of one of the rig's own animations, decoded to floats.
struct ClipChannel {
    int node = -1;
    TrackPath path = TrackPath::Rotation;
    bool step = false;                      // STEP interpolation (else LINEAR; CUBICSPLINE is resampled)
    std::vector<float> times;
    std::vector<float> values;              // times.size() * components
    std::size_t components = 0;             // 3, 4 or the mesh's target count
};

struct RigClip {
    std::string name;
    double duration_s = 0.0;
    std::vector<ClipChannel> channels;
    std::optional<double> stroke_s;         // the clip's apex from its extras.stroke_s, when the author gave one
    // Clips whose data sits in compressed buffer views (EXT_meshopt_compression) cannot be sampled.
    std::optional<std::string> unavailable_reason;
    // promanim's gesture library (src/motion/): the clip's rotations are deltas on top of the base layer
    // (rest * delta), so the baker multiplies them onto it; a rig's own clip replaces the base in its mask.
    bool layered = false;
};

struct Rig {
    std::filesystem::path source;
    std::vector<RigNode> nodes;
    std::vector<RigMesh> meshes;
    std::vector<RigClip> clips;
    std::vector<std::string> extensions_used;
    std::vector<std::string> warnings;  // what the reader noticed and worked around

    // First node with that exact name, or -1. "#12" (a '#' and only digits) is node 12 by index,
    // for nodes whose name is missing or repeated (-1 when out of range).
    int find_node(const std::string& name) const;
    // How a profile names the node: its name when find_node finds it by that name, else "#index".
    std::string node_reference(int node) const;
    int find_clip(const std::string& name) const;
    // The node's rest-pose transform in scene space (its chain of rest TRS from the root).
    glm::mat4 rest_world_matrix(int node) const;
    // Nodes whose mesh has a morph target of that name, with the target's index.
    std::vector<std::pair<int, std::size_t>> morph_target_users(const std::string& target) const;
};

// The index a profile's "#12" names (a '#' and 1-10 digits), or empty for an ordinary name.
std::optional<std::size_t> node_index_reference(const std::string& name);

// Caps against hostile or broken files; each is overridable from the command line.
struct RigLimits {
    std::uint64_t max_file_bytes = 2ull << 30;  // 2 GiB of glTF/GLB plus its buffers
    std::size_t max_nodes = 100000;
    // Buffers and images must really lie inside the rig's folder (symlinks resolved at the open);
    // true (--allow-links-outside-rig) reads what a link inside the folder points at anywhere.
    bool allow_links_outside_folder = false;
};

// A parsed rig plus everything needed to write it back unchanged with an animation appended.
class RigDocument {
public:
    struct Source;  // defined in src/gltf/; holds the original JSON and buffer bytes
    RigDocument(Rig rig, std::shared_ptr<const Source> source);
    const Rig& rig() const { return rig_; }
    const Source& source() const { return *source_; }

private:
    Rig rig_;
    std::shared_ptr<const Source> source_;
};

// Reads .glb, .gltf or .vrm. Throws Error(Rig) naming the file for anything unreadable, invalid or
// unsafe (a buffer or image URI outside the rig's folder).
RigDocument read_rig(const std::filesystem::path& path, const RigLimits& limits);

}  // namespace promanim
