// Reads an untrusted glTF/GLB/VRM rig. promanim resolves every buffer and image itself (so a URI can
// never reach outside the rig's folder and no path is shell-expanded), then hands tinygltf a copy of
// the JSON whose buffers point at those bytes, and builds the project's Rig view from tinygltf's model.
// The original JSON and bytes are kept untouched for the writer.
#include <fcntl.h>
#include <linux/openat2.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <set>

#define GLM_ENABLE_EXPERIMENTAL
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/gtx/matrix_decompose.hpp>
#include <tiny_gltf.h>

#include "gltf/glb_container.hpp"
#include "gltf/gltf_source.hpp"
#include "gltf/meshopt_views.hpp"
#include "promanim/error.hpp"

namespace promanim {

namespace {

using json = nlohmann::ordered_json;

[[noreturn]] void fail_rig(const std::filesystem::path& rig, const std::string& problem) {
    throw Error(ErrorKind::Rig, rig.string() + ": " + problem);
}

// Reads the whole of an open file, refusing one over max_bytes. `shown` names it in messages.
Bytes read_open_file(int fd, const std::filesystem::path& shown, std::uint64_t max_bytes,
                     const std::filesystem::path& rig, const std::string& what) {
    struct stat st {};
    if (::fstat(fd, &st) != 0) fail_rig(rig, "cannot read the size of " + what + " " + shown.string());
    if (S_ISDIR(st.st_mode)) fail_rig(rig, what + " " + shown.string() + " is a directory");
    if (!S_ISREG(st.st_mode)) fail_rig(rig, what + " " + shown.string() + " is not a regular file");
    const auto size = static_cast<std::uint64_t>(st.st_size);
    if (size > max_bytes)
        fail_rig(rig, what + " " + shown.string() + " is " + std::to_string(size) + " bytes, over the limit of " +
                      std::to_string(max_bytes) + " (raise it with --max-rig-bytes)");
    Bytes bytes(static_cast<std::size_t>(size));
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) fail_rig(rig, "read error in " + what + " " + shown.string() + ": " + std::strerror(errno));
        if (n == 0)
            fail_rig(rig, what + " " + shown.string() + " ended after " + std::to_string(done) + " of its " +
                              std::to_string(bytes.size()) + " bytes (changed while being read?)");
        done += static_cast<std::size_t>(n);
    }
    return bytes;
}

// Closes a descriptor when it goes out of scope.
struct FileDescriptor {
    int fd = -1;
    explicit FileDescriptor(int f) : fd(f) {}
    ~FileDescriptor() {
        if (fd >= 0) ::close(fd);
    }
    FileDescriptor(const FileDescriptor&) = delete;
    FileDescriptor& operator=(const FileDescriptor&) = delete;
};

Bytes read_file(const std::filesystem::path& path, std::uint64_t max_bytes, const std::filesystem::path& rig,
                const std::string& what) {
    const FileDescriptor file(::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY));
    if (file.fd < 0) {
        if (errno == ENOENT || errno == ENOTDIR) fail_rig(rig, what + " " + path.string() + " not found");
        fail_rig(rig, "cannot open " + what + " " + path.string() + ": " + std::strerror(errno));
    }
    return read_open_file(file.fd, path, max_bytes, rig, what);
}

// Where a path inside the rig's folder really leads, for messages (symlinks resolved as far as they exist).
std::string real_destination(const std::filesystem::path& path) {
    std::error_code ec;
    const std::filesystem::path real = std::filesystem::weakly_canonical(path, ec);
    return ec ? path.string() : real.string();
}

// Whether `inner` is `folder` or lies below it (both canonical).
bool lies_beneath(const std::filesystem::path& inner, const std::filesystem::path& folder) {
    auto f = folder.begin();
    auto i = inner.begin();
    for (; f != folder.end(); ++f, ++i) {
        if (f->empty()) continue;  // the trailing "" of "dir/"
        if (i == inner.end() || *i != *f) return false;
    }
    return true;
}

// Reads a file a URI names, beside the rig. The URI's text was already checked (no scheme, no absolute
// path, no ".."), but a symlink in the rig's folder can still lead anywhere: rigs arrive as unpacked
// archives from other people, and a render farm that returns outputs would hand back any file the
// link reaches (/etc/passwd as a "texture"). So the file is opened with openat2(RESOLVE_BENEATH),
// which refuses any resolution that leaves the folder at the moment of the open (nothing can swap a
// link between a check and the read); where openat2 is unavailable (kernels before 5.6, seccomp
// filters), the real path of the opened descriptor is checked instead. Symlinks that stay inside the
// folder are followed as usual. `allow_outside` (--allow-links-outside-rig) opens the path as given.
Bytes read_beneath(const std::filesystem::path& folder, const std::filesystem::path& relative,
                   const std::string& uri, std::uint64_t max_bytes, const std::filesystem::path& rig,
                   const std::string& what, bool allow_outside) {
    const std::filesystem::path full = folder / relative;
    if (allow_outside) return read_file(full, max_bytes, rig, what);
    auto escapes = [&] {
        fail_rig(rig, what + " URI \"" + uri + "\" leads outside the rig's folder, to " + real_destination(full) +
                      " (through a symbolic link); refused (--allow-links-outside-rig reads it anyway)");
    };
    const std::filesystem::path dir = folder.empty() ? std::filesystem::path(".") : folder;
    const FileDescriptor dir_fd(::open(dir.c_str(), O_PATH | O_DIRECTORY | O_CLOEXEC));
    if (dir_fd.fd < 0) fail_rig(rig, "cannot open the rig's folder " + dir.string() + ": " + std::strerror(errno));
    struct open_how how {};
    how.flags = O_RDONLY | O_CLOEXEC | O_NOCTTY;
    how.resolve = RESOLVE_BENEATH | RESOLVE_NO_MAGICLINKS;
    int fd = static_cast<int>(::syscall(SYS_openat2, dir_fd.fd, relative.c_str(), &how, sizeof how));
    if (fd < 0 && (errno == ENOSYS || errno == EPERM || errno == E2BIG)) {
        // No openat2 here: open, then check where the descriptor really is.
        fd = ::openat(dir_fd.fd, relative.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY);
        if (fd >= 0) {
            const FileDescriptor opened(fd);
            std::error_code link_error, root_error;
            const auto real = std::filesystem::read_symlink("/proc/self/fd/" + std::to_string(fd), link_error);
            const auto root = std::filesystem::canonical(dir, root_error);
            if (link_error || root_error || !lies_beneath(real, root)) escapes();
            return read_open_file(fd, full, max_bytes, rig, what);
        }
    }
    if (fd < 0) {
        if (errno == EXDEV || errno == ELOOP) escapes();
        if (errno == ENOENT || errno == ENOTDIR) fail_rig(rig, what + " " + full.string() + " not found");
        fail_rig(rig, "cannot open " + what + " " + full.string() + ": " + std::strerror(errno));
    }
    const FileDescriptor opened(fd);
    return read_open_file(fd, full, max_bytes, rig, what);
}

constexpr std::size_t kMaxJsonDepth = 512;

// Deepest nesting of objects and arrays in JSON text (strings skipped), without parsing it.
std::size_t json_nesting_depth(const std::string& text) {
    std::size_t depth = 0, deepest = 0;
    bool in_string = false, escaped = false;
    for (const char c : text) {
        if (in_string) {
            if (escaped) escaped = false;
            else if (c == '\\') escaped = true;
            else if (c == '"') in_string = false;
        } else if (c == '"') {
            in_string = true;
        } else if (c == '[' || c == '{') {
            deepest = std::max(deepest, ++depth);
        } else if ((c == ']' || c == '}') && depth > 0) {
            --depth;
        }
    }
    return deepest;
}

// The writer copies and rebases buffer views from the JSON itself, including the compressed
// location EXT_meshopt_compression keeps in the view's extension, which tinygltf does not check:
// a string byteOffset threw a type_error and a meshopt "buffer": 7 indexed past the writer's tables
// (tests/data/fuzz-regressions/rig-view-offset-string.gltf, rig-meshopt-bad-buffer.gltf).
void check_buffer_view_json(const json& doc, std::size_t buffer_count, const std::filesystem::path& path) {
    if (!doc.contains("bufferViews")) return;
    const json& views = doc["bufferViews"];
    if (!views.is_array()) fail_rig(path, "\"bufferViews\" is not an array");
    auto check = [&](const json& ref, const std::string& what) {
        if (!ref.is_object()) fail_rig(path, what + " is not an object");
        if (!ref.contains("buffer") || !ref["buffer"].is_number_unsigned() ||
            ref["buffer"].get<std::uint64_t>() >= buffer_count)
            fail_rig(path, what + " does not name an existing buffer");
        for (const char* key : {"byteOffset", "byteLength", "byteStride"})
            if (ref.contains(key) && !ref[key].is_number_unsigned())
                fail_rig(path, what + " " + key + " is not a non-negative integer");
    };
    for (std::size_t v = 0; v < views.size(); ++v) {
        const std::string what = "buffer view " + std::to_string(v);
        check(views[v], what);
        if (views[v].contains("extensions") && views[v]["extensions"].is_object() &&
            views[v]["extensions"].contains("EXT_meshopt_compression"))
            check(views[v]["extensions"]["EXT_meshopt_compression"], what + " (EXT_meshopt_compression)");
    }
}

int base64_value(unsigned char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+' || c == '-') return 62;  // '-' and '_': the URL-safe alphabet some exporters use
    if (c == '/' || c == '_') return 63;
    return -1;
}

// ---- Building the Rig view from tinygltf's model ----

std::vector<std::string> target_names_from(const tinygltf::Value& extras) {
    std::vector<std::string> names;
    if (!extras.IsObject() || !extras.Has("targetNames")) return names;
    const tinygltf::Value& list = extras.Get("targetNames");
    if (!list.IsArray()) return names;
    for (std::size_t i = 0; i < list.ArrayLen(); ++i) {
        const tinygltf::Value& v = list.Get(static_cast<int>(i));
        names.push_back(v.IsString() ? v.Get<std::string>() : std::string());
    }
    return names;
}

struct ClipDataUnavailable {
    std::string reason;
};

class AccessorReader {
public:
    // `decoded` holds the EXT_meshopt_compression views that were decoded (those animations read);
    // an accessor in any other compressed view has no data here.
    AccessorReader(const tinygltf::Model& model, const std::filesystem::path& rig, std::uint64_t max_bytes,
                   const DecodedViews& decoded)
        : model_(model), rig_(rig), max_bytes_(max_bytes), decoded_(decoded) {}

    // Decodes an accessor of `components` per element to floats, applying glTF's normalisation rules
    // for integer rotations and weights (spec 3.11, animation samplers).
    std::vector<float> floats(int index, std::size_t components) const {
        const tinygltf::Accessor& a = accessor(index);
        if (a.sparse.isSparse) throw ClipDataUnavailable{"accessor " + std::to_string(index) + " is sparse"};
        const int per_element = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
        if (per_element <= 0 || static_cast<std::size_t>(per_element) != components)
            fail_rig(rig_, "accessor " + std::to_string(index) + " has " + std::to_string(per_element) +
                           " components, expected " + std::to_string(components));
        // An accessor without a buffer view is all zeros by spec, so its count comes from nothing but
        // the JSON: "count": 1e15 made this allocate petabytes (tests/data/fuzz-regressions/
        // rig-zero-accessor-count.gltf). Such an accessor may be no larger than the rig size limit.
        if (a.bufferView < 0 && (a.count > max_bytes_ / (4 * components)))
            fail_rig(rig_, "accessor " + std::to_string(index) + " has no data but a count of " + std::to_string(a.count) +
                           ", more than the rig size limit allows (raise it with --max-rig-bytes)");
        std::vector<float> out(a.count * components, 0.0f);
        if (a.bufferView < 0) return out;  // all zeros by spec
        const auto [data, stride] = element_bytes(index);
        const int size = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.componentType));
        for (std::size_t e = 0; e < a.count; ++e) {
            const std::uint8_t* p = data + e * stride;
            for (std::size_t c = 0; c < components; ++c) out[e * components + c] = component(p + c * size, a);
        }
        return out;
    }

    // Bounds check of an accessor against its buffer view and buffer, for any accessor.
    std::pair<const std::uint8_t*, std::size_t> element_bytes(int index) const {
        const tinygltf::Accessor& a = accessor(index);
        const std::string name = "accessor " + std::to_string(index);
        if (a.bufferView < 0 || static_cast<std::size_t>(a.bufferView) >= model_.bufferViews.size())
            fail_rig(rig_, name + " refers to buffer view " + std::to_string(a.bufferView) + ", which does not exist");
        const tinygltf::BufferView& view = model_.bufferViews[static_cast<std::size_t>(a.bufferView)];
        // The view's bytes: decoded ones for a compressed view (exactly byteLength long, checked by
        // the decoder), else the view's range of its buffer.
        const std::uint8_t* view_data = nullptr;
        if (view.extensions.count("EXT_meshopt_compression")) {
            const auto it = decoded_.find(static_cast<std::size_t>(a.bufferView));
            if (it == decoded_.end())
                throw ClipDataUnavailable{name + " is stored in a meshopt-compressed buffer view"};
            view_data = it->second.data();
        } else {
            if (view.buffer < 0 || static_cast<std::size_t>(view.buffer) >= model_.buffers.size())
                fail_rig(rig_, "buffer view " + std::to_string(a.bufferView) + " refers to a missing buffer");
            const tinygltf::Buffer& buffer = model_.buffers[static_cast<std::size_t>(view.buffer)];
            if (view.byteOffset > buffer.data.size() || view.byteLength > buffer.data.size() - view.byteOffset)
                fail_rig(rig_, "buffer view " + std::to_string(a.bufferView) + " points past the end of buffer " +
                               std::to_string(view.buffer));
            view_data = buffer.data.data() + view.byteOffset;
        }
        const int comp_size = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.componentType));
        const int comps = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
        if (comp_size <= 0 || comps <= 0) fail_rig(rig_, name + " has an invalid component type or type");
        const std::size_t element = static_cast<std::size_t>(comp_size) * static_cast<std::size_t>(comps);
        const std::size_t stride = view.byteStride > 0 ? view.byteStride : element;
        // Checked without computing byteOffset + (count - 1) * stride + element, which a huge count
        // wraps around to a small number that passed the old check and let floats() read far past
        // the buffer (found by review while fuzzing; tests/data/fuzz-regressions/rig-count-wraps.gltf).
        const bool fits = a.count == 0 || (a.byteOffset <= view.byteLength && element <= view.byteLength - a.byteOffset &&
                                           (a.count - 1) <= (view.byteLength - a.byteOffset - element) / stride);
        if (!fits)
            fail_rig(rig_, name + " points past its buffer view " + std::to_string(a.bufferView) + " (" +
                           std::to_string(a.count) + " elements of " + std::to_string(element) + " bytes from byte " +
                           std::to_string(a.byteOffset) + ", the view has " + std::to_string(view.byteLength) + ")");
        return {view_data + a.byteOffset, stride};
    }

private:
    const tinygltf::Accessor& accessor(int index) const {
        if (index < 0 || static_cast<std::size_t>(index) >= model_.accessors.size())
            fail_rig(rig_, "accessor " + std::to_string(index) + " does not exist");
        return model_.accessors[static_cast<std::size_t>(index)];
    }

    static float component(const std::uint8_t* p, const tinygltf::Accessor& a) {
        switch (a.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float v;
            std::memcpy(&v, p, 4);
            return v;
        }
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
            const auto v = static_cast<std::int8_t>(*p);
            return a.normalized ? std::max(static_cast<float>(v) / 127.0f, -1.0f) : static_cast<float>(v);
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return a.normalized ? static_cast<float>(*p) / 255.0f : static_cast<float>(*p);
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            std::int16_t v;
            std::memcpy(&v, p, 2);
            return a.normalized ? std::max(static_cast<float>(v) / 32767.0f, -1.0f) : static_cast<float>(v);
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            std::uint16_t v;
            std::memcpy(&v, p, 2);
            return a.normalized ? static_cast<float>(v) / 65535.0f : static_cast<float>(v);
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            std::uint32_t v;
            std::memcpy(&v, p, 4);
            return static_cast<float>(v);
        }
        default: return 0.0f;
        }
    }

    const tinygltf::Model& model_;
    const std::filesystem::path& rig_;
    std::uint64_t max_bytes_;
    const DecodedViews& decoded_;
};

void read_nodes(const tinygltf::Model& model, Rig& rig) {
    rig.nodes.resize(model.nodes.size());
    for (std::size_t i = 0; i < model.nodes.size(); ++i) {
        const tinygltf::Node& src = model.nodes[i];
        RigNode& node = rig.nodes[i];
        node.name = src.name;
        node.mesh = src.mesh;
        if (src.mesh >= static_cast<int>(model.meshes.size()))
            fail_rig(rig.source, "node " + std::to_string(i) + " refers to mesh " + std::to_string(src.mesh) +
                                 ", which does not exist");
        if (src.matrix.size() == 16) {
            glm::dmat4 m = glm::make_mat4(src.matrix.data());
            glm::dvec3 scale(1.0), translation(0.0), skew(0.0);
            glm::dvec4 perspective(0.0, 0.0, 0.0, 1.0);
            glm::dquat rotation(1.0, 0.0, 0.0, 0.0);
            if (!glm::decompose(m, scale, rotation, translation, skew, perspective))
                fail_rig(rig.source, "node " + std::to_string(i) + " has a singular matrix that is not a TRS transform");
            node.translation = glm::vec3(translation);
            node.rotation = glm::normalize(glm::quat(rotation));
            node.scale = glm::vec3(scale);
        } else {
            if (src.translation.size() == 3)
                node.translation = glm::vec3(glm::dvec3(src.translation[0], src.translation[1], src.translation[2]));
            if (src.rotation.size() == 4)
                node.rotation = glm::normalize(glm::quat(glm::dquat(src.rotation[3], src.rotation[0], src.rotation[1],
                                                                    src.rotation[2])));
            if (src.scale.size() == 3) node.scale = glm::vec3(glm::dvec3(src.scale[0], src.scale[1], src.scale[2]));
        }
        for (int child : src.children) {
            if (child < 0 || static_cast<std::size_t>(child) >= model.nodes.size())
                fail_rig(rig.source, "node " + std::to_string(i) + " lists child " + std::to_string(child) +
                                     ", which does not exist");
            if (static_cast<std::size_t>(child) == i) fail_rig(rig.source, "node " + std::to_string(i) + " is its own child");
            node.children.push_back(child);
        }
    }
    for (std::size_t i = 0; i < rig.nodes.size(); ++i)
        for (int child : rig.nodes[i].children) {
            RigNode& c = rig.nodes[static_cast<std::size_t>(child)];
            if (c.parent >= 0)
                fail_rig(rig.source, "node " + std::to_string(child) + " has two parents (" + std::to_string(c.parent) +
                                     " and " + std::to_string(i) + "); glTF node hierarchies must be trees");
            c.parent = static_cast<int>(i);
        }
    // With one parent per node, a cycle is a parent chain longer than the node count.
    for (std::size_t i = 0; i < rig.nodes.size(); ++i) {
        int at = static_cast<int>(i);
        for (std::size_t steps = 0; at >= 0; ++steps) {
            if (steps > rig.nodes.size())
                fail_rig(rig.source, "the node hierarchy has a cycle through node " + std::to_string(i));
            at = rig.nodes[static_cast<std::size_t>(at)].parent;
        }
    }
    for (const tinygltf::Skin& skin : model.skins)
        for (int joint : skin.joints)
            if (joint >= 0 && static_cast<std::size_t>(joint) < rig.nodes.size())
                rig.nodes[static_cast<std::size_t>(joint)].is_joint = true;
}

void read_meshes(const tinygltf::Model& model, Rig& rig) {
    for (std::size_t m = 0; m < model.meshes.size(); ++m) {
        const tinygltf::Mesh& src = model.meshes[m];
        RigMesh mesh;
        mesh.name = src.name;
        for (std::size_t p = 0; p < src.primitives.size(); ++p) {
            const std::size_t count = src.primitives[p].targets.size();
            if (p == 0) mesh.target_count = count;
            if (count != mesh.target_count)
                fail_rig(rig.source, "mesh " + std::to_string(m) + " \"" + src.name + "\": primitive " + std::to_string(p) +
                                     " has " + std::to_string(count) + " morph targets, primitive 0 has " +
                                     std::to_string(mesh.target_count) + " (glTF requires the same number)");
        }
        // Names live in mesh.extras.targetNames (three.js, Blender) or, for some VRM exporters, in
        // the primitives' extras.
        mesh.target_names = target_names_from(src.extras);
        if (mesh.target_names.empty() && !src.primitives.empty())
            mesh.target_names = target_names_from(src.primitives[0].extras);
        if (!mesh.target_names.empty() && mesh.target_names.size() != mesh.target_count) {
            rig.warnings.push_back("mesh \"" + src.name + "\" lists " + std::to_string(mesh.target_names.size()) +
                                   " target names for " + std::to_string(mesh.target_count) +
                                   " morph targets; names ignored");
            mesh.target_names.clear();
        }
        mesh.default_weights.assign(mesh.target_count, 0.0f);
        for (std::size_t w = 0; w < src.weights.size() && w < mesh.target_count; ++w)
            mesh.default_weights[w] = std::clamp(static_cast<float>(src.weights[w]), 0.0f, 1.0f);
        rig.meshes.push_back(std::move(mesh));
    }
}

// The buffer views animation samplers read (inputs and outputs): the ones worth decoding when they
// are compressed. Out-of-range indices are left to the reader, which names them.
std::set<std::size_t> animation_views(const tinygltf::Model& model) {
    std::set<std::size_t> views;
    auto add = [&](int accessor) {
        if (accessor < 0 || static_cast<std::size_t>(accessor) >= model.accessors.size()) return;
        const int view = model.accessors[static_cast<std::size_t>(accessor)].bufferView;
        if (view >= 0) views.insert(static_cast<std::size_t>(view));
    };
    for (const tinygltf::Animation& animation : model.animations)
        for (const tinygltf::AnimationSampler& sampler : animation.samplers) {
            add(sampler.input);
            add(sampler.output);
        }
    return views;
}

void read_clips(const tinygltf::Model& model, Rig& rig, std::uint64_t max_bytes, const DecodedViews& decoded) {
    const AccessorReader reader(model, rig.source, max_bytes, decoded);
    for (std::size_t a = 0; a < model.animations.size(); ++a) {
        const tinygltf::Animation& src = model.animations[a];
        RigClip clip;
        clip.name = src.name.empty() ? "animation_" + std::to_string(a) : src.name;
        if (src.extras.IsObject() && src.extras.Has("stroke_s") && src.extras.Get("stroke_s").IsNumber())
            clip.stroke_s = src.extras.Get("stroke_s").GetNumberAsDouble();
        try {
            for (const tinygltf::AnimationChannel& ch : src.channels) {
                if (ch.sampler < 0 || static_cast<std::size_t>(ch.sampler) >= src.samplers.size())
                    fail_rig(rig.source, "animation \"" + clip.name + "\" has a channel with a missing sampler");
                if (ch.target_node < 0 || static_cast<std::size_t>(ch.target_node) >= rig.nodes.size())
                    continue;  // targets through extensions (KHR_animation_pointer) are not ours to sample
                const tinygltf::AnimationSampler& s = src.samplers[static_cast<std::size_t>(ch.sampler)];
                ClipChannel out;
                out.node = ch.target_node;
                if (ch.target_path == "translation") {
                    out.path = TrackPath::Translation;
                    out.components = 3;
                } else if (ch.target_path == "rotation") {
                    out.path = TrackPath::Rotation;
                    out.components = 4;
                } else if (ch.target_path == "scale") {
                    out.path = TrackPath::Scale;
                    out.components = 3;
                } else if (ch.target_path == "weights") {
                    out.path = TrackPath::Weights;
                    const int mesh = rig.nodes[static_cast<std::size_t>(out.node)].mesh;
                    out.components = mesh >= 0 ? rig.meshes[static_cast<std::size_t>(mesh)].target_count : 0;
                    if (out.components == 0) continue;
                } else {
                    continue;
                }
                out.step = s.interpolation == "STEP";
                out.times = reader.floats(s.input, 1);
                // Weights outputs are scalar accessors holding `targets` values per key.
                std::vector<float> values =
                    out.path == TrackPath::Weights ? reader.floats(s.output, 1) : reader.floats(s.output, out.components);
                const std::size_t per_key = s.interpolation == "CUBICSPLINE" ? 3 * out.components : out.components;
                if (values.size() != out.times.size() * per_key)
                    fail_rig(rig.source, "animation \"" + clip.name + "\": sampler output has " +
                                         std::to_string(values.size()) + " values for " +
                                         std::to_string(out.times.size()) + " keys");
                if (s.interpolation == "CUBICSPLINE") {
                    // Keep the key values, drop the tangents: the clip is resampled linearly.
                    std::vector<float> keys;
                    for (std::size_t k = 0; k < out.times.size(); ++k)
                        keys.insert(keys.end(), values.begin() + static_cast<std::ptrdiff_t>(k * per_key + out.components),
                                    values.begin() + static_cast<std::ptrdiff_t>(k * per_key + 2 * out.components));
                    values = std::move(keys);
                }
                out.values = std::move(values);
                if (!out.times.empty()) clip.duration_s = std::max(clip.duration_s, double(out.times.back()));
                clip.channels.push_back(std::move(out));
            }
        } catch (const ClipDataUnavailable& e) {
            clip.channels.clear();
            clip.unavailable_reason = e.reason;
            rig.warnings.push_back("clip \"" + clip.name + "\" cannot be sampled: " + e.reason);
        }
        rig.clips.push_back(std::move(clip));
    }
}

// Structural checks tinygltf does not make, so broken files fail here with a clear message rather
// than later in a viewer.
void check_accessors(const tinygltf::Model& model, const std::filesystem::path& rig, std::uint64_t max_bytes,
                     const DecodedViews& decoded) {
    // Every buffer view, referenced by an accessor or not: the writer rebases all of them when it
    // merges buffers into a GLB's BIN chunk and indexed its tables with "buffer" unchecked, so a
    // view naming buffer 99 read past them (tests/data/fuzz-regressions/rig-view-bad-buffer.gltf).
    for (std::size_t v = 0; v < model.bufferViews.size(); ++v) {
        const tinygltf::BufferView& view = model.bufferViews[v];
        if (view.buffer < 0 || static_cast<std::size_t>(view.buffer) >= model.buffers.size())
            fail_rig(rig, "buffer view " + std::to_string(v) + " refers to buffer " + std::to_string(view.buffer) +
                          ", which does not exist");
        const std::size_t size = model.buffers[static_cast<std::size_t>(view.buffer)].data.size();
        if (view.byteOffset > size || view.byteLength > size - view.byteOffset)
            fail_rig(rig, "buffer view " + std::to_string(v) + " points past the end of buffer " +
                          std::to_string(view.buffer));
    }
    const AccessorReader reader(model, rig, max_bytes, decoded);
    for (std::size_t i = 0; i < model.accessors.size(); ++i) {
        if (model.accessors[i].bufferView < 0) continue;
        try {
            reader.element_bytes(static_cast<int>(i));
        } catch (const ClipDataUnavailable&) {
            // Compressed views are decoded by viewers from the extension; their fallback is not data.
        }
    }
}

// tinygltf reads "files" through these callbacks: the only files it can see are the buffers we
// resolved, by synthetic name. No real file system access, no wordexp() expansion.
struct SyntheticFiles {
    std::map<std::string, const Bytes*> files;
};

bool synthetic_exists(const std::string& name, void* user) {
    return static_cast<SyntheticFiles*>(user)->files.count(name) > 0;
}
std::string synthetic_expand(const std::string& name, void*) { return name; }
bool synthetic_read(std::vector<unsigned char>* out, std::string* err, const std::string& name, void* user) {
    const auto& files = static_cast<SyntheticFiles*>(user)->files;
    const auto it = files.find(name);
    if (it == files.end()) {
        if (err) *err += "no such buffer: " + name;
        return false;
    }
    out->assign(it->second->begin(), it->second->end());
    return true;
}
bool synthetic_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    if (err) *err += "promanim does not let tinygltf write files";
    return false;
}
bool no_image_decoding(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                       void*) {
    return true;  // images are passed through as bytes, never decoded
}

}  // namespace

std::filesystem::path relative_uri_path(const std::string& uri, const std::string& what,
                                        const std::filesystem::path& rig_path) {
    // Percent-decoding first, so "%2e%2e/" cannot smuggle a parent reference past the check.
    std::string decoded;
    for (std::size_t i = 0; i < uri.size(); ++i) {
        if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
            std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
            decoded.push_back(static_cast<char>(std::stoi(uri.substr(i + 1, 2), nullptr, 16)));
            i += 2;
        } else {
            decoded.push_back(uri[i]);
        }
    }
    const std::size_t colon = decoded.find(':');
    const std::size_t slash = decoded.find('/');
    if (colon != std::string::npos && (slash == std::string::npos || colon < slash))
        fail_rig(rig_path, what + " URI \"" + uri + "\" has a scheme; only relative file paths and data: URIs are read");
    const std::filesystem::path relative(decoded);
    if (decoded.empty() || relative.is_absolute() || decoded[0] == '/' || decoded[0] == '\\')
        fail_rig(rig_path, what + " URI \"" + uri + "\" is an absolute path; promanim only reads files beside the rig");
    for (const auto& part : relative)
        if (part == "..")
            fail_rig(rig_path, what + " URI \"" + uri + "\" points outside the rig's folder (\"..\"); refused");
    if (decoded.find('\0') != std::string::npos) fail_rig(rig_path, what + " URI contains a NUL byte");
    return relative;
}

std::optional<Bytes> decode_data_uri(const std::string& uri, const std::string& what,
                                     const std::filesystem::path& rig_path) {
    if (uri.rfind("data:", 0) != 0) return std::nullopt;
    const std::size_t comma = uri.find(',');
    if (comma == std::string::npos || comma < 12 || uri.compare(comma - 7, 7, ";base64") != 0)
        fail_rig(rig_path, what + " data URI is not base64 (\"data:...;base64,\" expected)");
    Bytes out;
    out.reserve((uri.size() - comma) * 3 / 4);
    std::uint32_t acc = 0;
    int bits = 0;
    std::size_t padding = 0;
    for (std::size_t i = comma + 1; i < uri.size(); ++i) {
        const auto c = static_cast<unsigned char>(uri[i]);
        if (c == '=') {
            ++padding;
            continue;
        }
        const int v = base64_value(c);
        if (v < 0 || padding > 0)
            fail_rig(rig_path, what + " data URI has an invalid base64 character at offset " + std::to_string(i));
        acc = (acc << 6) | static_cast<std::uint32_t>(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(static_cast<std::uint8_t>(acc >> bits));
        }
    }
    if (padding > 2) fail_rig(rig_path, what + " data URI has invalid base64 padding");
    return out;
}

std::string encode_data_uri(const Bytes& bytes, const std::string& mime) {
    static constexpr char alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out = "data:" + mime + ";base64,";
    out.reserve(out.size() + (bytes.size() + 2) / 3 * 4);
    for (std::size_t i = 0; i < bytes.size(); i += 3) {
        const std::uint32_t n = std::uint32_t(bytes[i]) << 16 | (i + 1 < bytes.size() ? std::uint32_t(bytes[i + 1]) << 8 : 0) |
                                (i + 2 < bytes.size() ? std::uint32_t(bytes[i + 2]) : 0);
        out.push_back(alphabet[(n >> 18) & 63]);
        out.push_back(alphabet[(n >> 12) & 63]);
        out.push_back(i + 1 < bytes.size() ? alphabet[(n >> 6) & 63] : '=');
        out.push_back(i + 2 < bytes.size() ? alphabet[n & 63] : '=');
    }
    return out;
}

RigDocument::RigDocument(Rig rig, std::shared_ptr<const Source> source)
    : rig_(std::move(rig)), source_(std::move(source)) {}

std::optional<std::size_t> node_index_reference(const std::string& name) {
    if (name.size() < 2 || name.size() > 11 || name[0] != '#') return std::nullopt;
    std::size_t index = 0;
    for (std::size_t i = 1; i < name.size(); ++i) {
        if (!std::isdigit(static_cast<unsigned char>(name[i]))) return std::nullopt;
        index = index * 10 + static_cast<std::size_t>(name[i] - '0');
    }
    return index;
}

int Rig::find_node(const std::string& name) const {
    if (const auto index = node_index_reference(name))
        return *index < nodes.size() ? static_cast<int>(*index) : -1;
    for (std::size_t i = 0; i < nodes.size(); ++i)
        if (nodes[i].name == name) return static_cast<int>(i);
    return -1;
}

std::string Rig::node_reference(int node) const {
    const std::string& name = nodes[static_cast<std::size_t>(node)].name;
    if (!name.empty() && find_node(name) == node) return name;
    return "#" + std::to_string(node);
}

int Rig::find_clip(const std::string& name) const {
    for (std::size_t i = 0; i < clips.size(); ++i)
        if (clips[i].name == name) return static_cast<int>(i);
    return -1;
}

glm::mat4 Rig::rest_world_matrix(int node) const {
    glm::mat4 m(1.0f);
    for (int n = node; n >= 0; n = nodes[static_cast<std::size_t>(n)].parent) {
        const RigNode& r = nodes[static_cast<std::size_t>(n)];
        m = glm::translate(glm::mat4(1.0f), r.translation) * glm::mat4_cast(r.rotation) *
            glm::scale(glm::mat4(1.0f), r.scale) * m;
    }
    return m;
}

std::vector<std::pair<int, std::size_t>> Rig::morph_target_users(const std::string& target) const {
    std::vector<std::pair<int, std::size_t>> users;
    for (std::size_t n = 0; n < nodes.size(); ++n) {
        if (nodes[n].mesh < 0) continue;
        const RigMesh& mesh = meshes[static_cast<std::size_t>(nodes[n].mesh)];
        for (std::size_t t = 0; t < mesh.target_names.size(); ++t)
            if (mesh.target_names[t] == target) users.emplace_back(static_cast<int>(n), t);
    }
    return users;
}

RigDocument read_rig(const std::filesystem::path& path, const RigLimits& limits) {
    auto source = std::make_shared<RigDocument::Source>();
    source->path = path;
    const std::filesystem::path folder = path.parent_path();
    const Bytes file = read_file(path, limits.max_file_bytes, path, "rig file");
    if (file.empty()) fail_rig(path, "file is empty (0 bytes), not a glTF rig");

    std::optional<Bytes> bin;
    std::string json_text;
    if (looks_like_glb(file)) {
        GlbChunks chunks = parse_glb(file, path.string());
        source->was_glb = true;
        json_text = std::move(chunks.json);
        bin = std::move(chunks.bin);
    } else {
        json_text.assign(file.begin(), file.end());
    }
    // tinygltf converts extras and extensions recursively, and dump() recurses too: a JSON chunk of
    // 100000 '[' overflowed the stack (tests/data/fuzz-regressions/rig-deep-nesting.gltf). Real
    // glTF nests a dozen levels; extras get ample room.
    if (const std::size_t depth = json_nesting_depth(json_text); depth > kMaxJsonDepth)
        fail_rig(path, "the glTF JSON nests " + std::to_string(depth) + " levels deep, more than the " +
                       std::to_string(kMaxJsonDepth) + " promanim accepts");
    try {
        source->json = json::parse(json_text);
    } catch (const json::exception& e) {
        // json::exception, not only parse_error: a number too large for a double ("1e999") is
        // out_of_range (406) and escaped as an internal error (found by fuzzing, see
        // tests/data/fuzz-regressions/rig-number-overflow.gltf).
        fail_rig(path, std::string(source->was_glb ? "the GLB's JSON chunk" : "the file") +
                       " is not valid glTF JSON (" + e.what() + ")");
    }
    json& doc = source->json;
    if (!doc.is_object()) fail_rig(path, "the glTF JSON is not an object");
    if (!doc.contains("asset") || !doc["asset"].is_object() || !doc["asset"].contains("version") ||
        !doc["asset"]["version"].is_string())
        fail_rig(path, "missing asset.version: not a glTF 2.0 file");
    if (doc["asset"]["version"].get<std::string>().rfind("2.", 0) != 0)
        fail_rig(path, "glTF version " + doc["asset"]["version"].get<std::string>() + " is not supported (2.x only)");
    if (doc.contains("nodes") && doc["nodes"].is_array() && doc["nodes"].size() > limits.max_nodes)
        fail_rig(path, "has " + std::to_string(doc["nodes"].size()) + " nodes, over the limit of " +
                       std::to_string(limits.max_nodes) + " (raise it with --max-nodes)");

    // Resolve every buffer ourselves.
    std::uint64_t total_bytes = file.size();
    const json buffers = doc.value("buffers", json::array());
    if (!buffers.is_array()) fail_rig(path, "\"buffers\" is not an array");
    for (std::size_t i = 0; i < buffers.size(); ++i) {
        const json& b = buffers[i];
        const std::string what = "buffer " + std::to_string(i);
        if (!b.is_object() || !b.contains("byteLength") || !b["byteLength"].is_number_unsigned())
            fail_rig(path, what + " has no valid byteLength");
        const auto length = b["byteLength"].get<std::uint64_t>();
        std::optional<Bytes> data;
        if (b.contains("uri")) {
            if (!b["uri"].is_string()) fail_rig(path, what + " uri is not a string");
            const std::string uri = b["uri"].get<std::string>();
            data = decode_data_uri(uri, what, path);
            if (!data)
                data = read_beneath(folder, relative_uri_path(uri, what, path), uri,
                                    limits.max_file_bytes - std::min(limits.max_file_bytes, total_bytes), path, what,
                                    limits.allow_links_outside_folder);
        } else if (i == 0 && bin) {
            data = *bin;
        } else if (b.contains("extensions") && b["extensions"].contains("EXT_meshopt_compression")) {
            // A fallback buffer: data only exists compressed in other buffers. tinygltf is handed
            // byteLength zeros for it, so its declared length counts against the size limit (a
            // 3-line file declaring 2^60 bytes made promanim allocate them;
            // tests/data/fuzz-regressions/rig-fallback-length.gltf).
            if (length > limits.max_file_bytes - std::min(limits.max_file_bytes, total_bytes))
                fail_rig(path, what + " (a meshopt fallback) declares " + std::to_string(length) +
                               " bytes, over the rig size limit of " + std::to_string(limits.max_file_bytes) +
                               " (raise it with --max-rig-bytes)");
            total_bytes += length;
        } else {
            fail_rig(path, what + " has no uri and is not the GLB binary chunk: its data is missing");
        }
        if (data) {
            // The BIN chunk may carry up to 3 bytes of padding beyond byteLength; less is corruption.
            if (data->size() < length)
                fail_rig(path, what + " declares " + std::to_string(length) + " bytes but only " +
                               std::to_string(data->size()) + " are present (truncated or missing data)");
            total_bytes += data->size();
        }
        source->buffers.push_back(std::move(data));
    }

    // External image files are read (and checked for safety) now: a GLB output must carry them.
    const json images = doc.value("images", json::array());
    // An object here made images[i] throw nlohmann's type_error, reported as an internal error
    // (tests/data/fuzz-regressions/rig-images-object.gltf).
    if (!images.is_array()) fail_rig(path, "\"images\" is not an array");
    check_buffer_view_json(doc, buffers.size(), path);
    for (std::size_t i = 0; i < images.size(); ++i) {
        std::optional<Bytes> bytes;
        if (images[i].is_object() && images[i].contains("uri") && images[i]["uri"].is_string()) {
            const std::string uri = images[i]["uri"].get<std::string>();
            const std::string what = "image " + std::to_string(i);
            if (!decode_data_uri(uri, what, path))
                bytes = read_beneath(folder, relative_uri_path(uri, what, path), uri, limits.max_file_bytes,
                                     path, what, limits.allow_links_outside_folder);
        }
        source->external_images.push_back(std::move(bytes));
    }

    // tinygltf sees a copy whose buffers have synthetic names and whose images are removed (never
    // decoded: textures are passed through as bytes).
    json patched = doc;
    patched.erase("images");
    SyntheticFiles files;
    std::vector<Bytes> zero_fallbacks;
    zero_fallbacks.reserve(buffers.size());
    for (std::size_t i = 0; i < buffers.size(); ++i) {
        const std::string name = "promanim-buffer-" + std::to_string(i) + ".bin";
        patched["buffers"][i]["uri"] = name;
        if (source->buffers[i]) {
            files.files[name] = &*source->buffers[i];
        } else {
            zero_fallbacks.emplace_back(static_cast<std::size_t>(buffers[i]["byteLength"].get<std::uint64_t>()), 0);
            files.files[name] = &zero_fallbacks.back();
        }
    }
    tinygltf::TinyGLTF loader;
    loader.SetFsCallbacks(tinygltf::FsCallbacks{synthetic_exists, synthetic_expand, synthetic_read, synthetic_write,
                                                &files});
    loader.SetImageLoader(no_image_decoding, nullptr);
    tinygltf::Model model;
    std::string err, warn;
    const std::string patched_text = patched.dump();
    if (!loader.LoadASCIIFromString(&model, &err, &warn, patched_text.c_str(),
                                    static_cast<unsigned int>(patched_text.size()), "")) {
        while (!err.empty() && (err.back() == '\n' || err.back() == '\r')) err.pop_back();
        fail_rig(path, "not a valid glTF: " + err);
    }

    Rig rig;
    rig.source = path;
    rig.extensions_used = model.extensionsUsed;
    read_nodes(model, rig);
    read_meshes(model, rig);
    // Compressed animation data is decoded (mesh data is not: promanim never reads it, and the writer
    // passes every view through as it was). Decoded bytes count against what is left of the size limit.
    const DecodedViews decoded =
        decode_meshopt_views(doc, source->buffers, animation_views(model),
                             limits.max_file_bytes - std::min(limits.max_file_bytes, total_bytes), path);
    check_accessors(model, path, limits.max_file_bytes, decoded);
    read_clips(model, rig, limits.max_file_bytes, decoded);
    return RigDocument(std::move(rig), std::move(source));
}

}  // namespace promanim
