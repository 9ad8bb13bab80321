// Writes the rig back with one animation appended. The original JSON is copied, never re-serialised
// from a parsed model, so every extension (VRM, KHR_*, EXT_meshopt_compression), extra and unknown
// property passes through; buffers keep their bytes and indices, and new data goes after them.
#include "promanim/gltf_writer.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <map>
#include <set>

#include "common/temp_files.hpp"
#include "common/test_hooks.hpp"
#include "gltf/glb_container.hpp"
#include "gltf/gltf_source.hpp"
#include "promanim/error.hpp"

namespace promanim {

namespace {

using json = nlohmann::ordered_json;

static_assert(sizeof(float) == 4, "glTF stores IEEE-754 binary32 floats");

[[noreturn]] void fail_output(const std::filesystem::path& path, const std::string& problem) {
    throw Error(ErrorKind::Output, path.string() + ": " + problem);
}

constexpr int kFloat = 5126;

void append_floats(Bytes& out, const float* data, std::size_t count) {
    // glTF is little-endian; so is every platform promanim builds on (checked in CMake).
    const auto* p = reinterpret_cast<const std::uint8_t*>(data);
    out.insert(out.end(), p, p + count * sizeof(float));
}

void pad_to(Bytes& out, std::size_t alignment) {
    out.resize((out.size() + alignment - 1) / alignment * alignment, 0);
}

std::string image_mime(const json& image, const Bytes& bytes) {
    if (image.contains("mimeType") && image["mimeType"].is_string()) return image["mimeType"].get<std::string>();
    if (bytes.size() >= 8 && bytes[0] == 0x89 && bytes[1] == 'P' && bytes[2] == 'N' && bytes[3] == 'G')
        return "image/png";
    if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) return "image/jpeg";
    if (bytes.size() >= 12 && std::memcmp(bytes.data(), "RIFF", 4) == 0 && std::memcmp(bytes.data() + 8, "WEBP", 4) == 0)
        return "image/webp";
    if (bytes.size() >= 12 && std::memcmp(bytes.data() + 4, "ftypavif", 8) == 0) return "image/avif";
    if (bytes.size() >= 12 && std::memcmp(bytes.data(), "\xABKTX 20\xBB", 8) == 0) return "image/ktx2";
    return "application/octet-stream";
}

// The appended data: accessors, buffer views and the animation, for buffer `buffer` starting at
// byte `base` of it.
struct Appended {
    Bytes bytes;
    std::size_t channels = 0;
};

Appended append_animation(json& doc, const Tracks& tracks, const WriteOptions& options, int buffer,
                          std::size_t base) {
    Appended out;
    if (!doc.contains("accessors")) doc["accessors"] = json::array();
    if (!doc.contains("bufferViews")) doc["bufferViews"] = json::array();
    json& accessors = doc["accessors"];
    json& views = doc["bufferViews"];

    auto add_view_and_accessor = [&](const std::vector<float>& data, std::size_t count, const char* type,
                                     const json* min, const json* max) {
        pad_to(out.bytes, 4);
        const std::size_t offset = out.bytes.size();
        append_floats(out.bytes, data.data(), data.size());
        // Animation data has no bufferView target and no byteStride (glTF 3.6.2.4, validator rules).
        views.push_back(json{{"buffer", buffer},
                             {"byteOffset", base + offset},
                             {"byteLength", data.size() * sizeof(float)}});
        json accessor{{"bufferView", views.size() - 1}, {"componentType", kFloat}, {"count", count}, {"type", type}};
        if (min) accessor["min"] = *min;
        if (max) accessor["max"] = *max;
        accessors.push_back(std::move(accessor));
        return static_cast<int>(accessors.size() - 1);
    };

    // Tracks with the same key frames share one input accessor.
    std::map<std::vector<std::int32_t>, int> inputs;
    json samplers = json::array();
    json channels = json::array();
    for (const Track& track : tracks.tracks) {
        auto [it, inserted] = inputs.try_emplace(track.frames, -1);
        if (inserted) {
            std::vector<float> times(track.frames.size());
            // Frame index to seconds in double, rounded once to float: no accumulated drift.
            for (std::size_t i = 0; i < times.size(); ++i)
                times[i] = static_cast<float>(static_cast<double>(track.frames[i]) / tracks.fps);
            const json min = json::array({static_cast<double>(times.front())});
            const json max = json::array({static_cast<double>(times.back())});
            it->second = add_view_and_accessor(times, times.size(), "SCALAR", &min, &max);
        }
        const bool weights = track.path == TrackPath::Weights;
        const char* type = weights ? "SCALAR" : track.components == 4 ? "VEC4" : "VEC3";
        const std::size_t count = weights ? track.values.size() : track.frames.size();
        const int output = add_view_and_accessor(track.values, count, type, nullptr, nullptr);
        samplers.push_back(json{{"input", it->second}, {"interpolation", "LINEAR"}, {"output", output}});
        channels.push_back(json{{"sampler", samplers.size() - 1},
                                {"target", json{{"node", track.node}, {"path", to_string(track.path)}}}});
    }
    out.channels = channels.size();
    if (channels.empty()) return out;
    if (!doc.contains("animations")) doc["animations"] = json::array();
    json animation{{"name", options.animation_name}, {"channels", std::move(channels)}, {"samplers", std::move(samplers)}};
    json& animations = doc["animations"];
    // No glTF 2.0 core property, ratified Khronos extension or VRM 0.x/1.0 extension refers to an
    // animation by index (channels point from the animation to nodes; KHR_animation_pointer likewise),
    // so moving the rig's clips one place up needs no rewriting (write_animated_gltf refuses to move
    // them for KHR_interactivity, whose graphs can compute animation indices).
    if (options.place == AnimationPlace::First) animations.insert(animations.begin(), std::move(animation));
    else animations.push_back(std::move(animation));
    return out;
}

// ---- Leaving things out (--no-source-clips, --no-textures) ------------------------------------------

// Calls f(index_json) for every place core glTF and the extensions promanim knows put an accessor index.
template <typename F>
void for_each_accessor_ref(json& doc, F&& f) {
    auto each_value = [&](json& object) {
        if (!object.is_object()) return;
        for (auto& item : object.items())
            if (item.value().is_number_integer()) f(item.value());
    };
    if (doc.contains("meshes"))
        for (json& mesh : doc["meshes"]) {
            if (!mesh.contains("primitives")) continue;
            for (json& prim : mesh["primitives"]) {
                if (prim.contains("attributes")) each_value(prim["attributes"]);
                if (prim.contains("indices")) f(prim["indices"]);
                if (prim.contains("targets"))
                    for (json& target : prim["targets"]) each_value(target);
            }
        }
    if (doc.contains("skins"))
        for (json& skin : doc["skins"])
            if (skin.contains("inverseBindMatrices")) f(skin["inverseBindMatrices"]);
    if (doc.contains("animations"))
        for (json& animation : doc["animations"])
            if (animation.contains("samplers"))
                for (json& sampler : animation["samplers"]) {
                    if (sampler.contains("input")) f(sampler["input"]);
                    if (sampler.contains("output")) f(sampler["output"]);
                }
    if (doc.contains("nodes"))
        for (json& node : doc["nodes"])
            if (node.contains("extensions") && node["extensions"].contains("EXT_mesh_gpu_instancing"))
                each_value(node["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]);
}

// The same for buffer view indices (accessors, sparse accessors, images, Draco primitives).
template <typename F>
void for_each_view_ref(json& doc, F&& f) {
    if (doc.contains("accessors"))
        for (json& accessor : doc["accessors"]) {
            if (accessor.contains("bufferView")) f(accessor["bufferView"]);
            if (accessor.contains("sparse")) {
                json& sparse = accessor["sparse"];
                if (sparse.contains("indices") && sparse["indices"].contains("bufferView")) f(sparse["indices"]["bufferView"]);
                if (sparse.contains("values") && sparse["values"].contains("bufferView")) f(sparse["values"]["bufferView"]);
            }
        }
    if (doc.contains("images"))
        for (json& image : doc["images"])
            if (image.contains("bufferView")) f(image["bufferView"]);
    if (doc.contains("meshes"))
        for (json& mesh : doc["meshes"])
            if (mesh.contains("primitives"))
                for (json& prim : mesh["primitives"])
                    if (prim.contains("extensions") && prim["extensions"].contains("KHR_draco_mesh_compression"))
                        f(prim["extensions"]["KHR_draco_mesh_compression"]["bufferView"]);
}

// Removes the array elements of doc[key] that `drop` marks and renumbers the references `for_each`
// visits (each reference points at a kept element: the callers drop only unreferenced ones).
template <typename ForEachRef>
void remove_and_renumber(json& doc, const char* key, const std::vector<bool>& drop, ForEachRef&& for_each) {
    std::vector<std::int64_t> new_index(drop.size(), -1);
    json kept = json::array();
    for (std::size_t i = 0; i < drop.size(); ++i) {
        if (drop[i]) continue;
        new_index[i] = static_cast<std::int64_t>(kept.size());
        kept.push_back(std::move(doc[key][i]));
    }
    doc[key] = std::move(kept);
    for_each(doc, [&](json& ref) {
        const auto old = ref.get<std::int64_t>();
        if (old >= 0 && static_cast<std::size_t>(old) < new_index.size()) ref = new_index[static_cast<std::size_t>(old)];
    });
    if (doc[key].empty()) doc.erase(key);
}

// Drops the accessors in `candidates` that nothing left refers to, then the buffer views in
// `view_candidates` (plus those of the dropped accessors) that nothing left refers to.
void drop_unused(json& doc, std::set<std::int64_t> accessor_candidates, std::set<std::int64_t> view_candidates) {
    if (doc.contains("accessors") && !accessor_candidates.empty()) {
        std::set<std::int64_t> used;
        for_each_accessor_ref(doc, [&](json& ref) { used.insert(ref.get<std::int64_t>()); });
        std::vector<bool> drop(doc["accessors"].size(), false);
        for (const std::int64_t a : accessor_candidates)
            if (!used.count(a) && a >= 0 && static_cast<std::size_t>(a) < drop.size()) {
                drop[static_cast<std::size_t>(a)] = true;
                const json& accessor = doc["accessors"][static_cast<std::size_t>(a)];
                if (accessor.contains("bufferView")) view_candidates.insert(accessor["bufferView"].get<std::int64_t>());
                if (accessor.contains("sparse"))
                    for (const char* part : {"indices", "values"})
                        if (accessor["sparse"].contains(part))
                            view_candidates.insert(accessor["sparse"][part]["bufferView"].get<std::int64_t>());
            }
        remove_and_renumber(doc, "accessors", drop, [](json& d, auto&& f) { for_each_accessor_ref(d, f); });
    }
    if (doc.contains("bufferViews") && !view_candidates.empty()) {
        std::set<std::int64_t> used;
        for_each_view_ref(doc, [&](json& ref) { used.insert(ref.get<std::int64_t>()); });
        std::vector<bool> drop(doc["bufferViews"].size(), false);
        for (const std::int64_t v : view_candidates)
            if (!used.count(v) && v >= 0 && static_cast<std::size_t>(v) < drop.size()) drop[static_cast<std::size_t>(v)] = true;
        remove_and_renumber(doc, "bufferViews", drop, [](json& d, auto&& f) { for_each_view_ref(d, f); });
    }
}

// Removes the rig's animations; returns the accessors only they may have used.
std::set<std::int64_t> drop_rig_animations(json& doc) {
    std::set<std::int64_t> accessors;
    for (const json& animation : doc["animations"])
        for (const json& sampler : animation.value("samplers", json::array()))
            for (const char* key : {"input", "output"})
                if (sampler.contains(key) && sampler[key].is_number_integer()) accessors.insert(sampler[key].get<std::int64_t>());
    doc.erase("animations");
    return accessors;
}

// Extensions that only exist on textures or texture infos; declared unused once textures are gone.
const std::set<std::string> kTextureExtensions{"KHR_texture_basisu", "KHR_texture_transform", "EXT_texture_webp",
                                               "EXT_texture_avif", "MSFT_texture_dds"};

// Removes every texture reference inside a material (core and extension texture infos are objects
// named "...Texture" with an "index"), so materials stay valid with their factors.
void drop_texture_infos(json& value) {
    if (value.is_array()) {
        for (json& item : value) drop_texture_infos(item);
        return;
    }
    if (!value.is_object()) return;
    std::vector<std::string> gone;
    for (auto& item : value.items()) {
        const std::string& key = item.key();
        const bool texture_info = key.size() >= 7 && key.compare(key.size() - 7, 7, "Texture") == 0 &&
                                  item.value().is_object() && item.value().contains("index");
        if (texture_info) gone.push_back(key);
        else drop_texture_infos(item.value());
    }
    for (const std::string& key : gone) value.erase(key);
}

// Removes textures, images and samplers and every reference to them (materials, VRM 0.x material
// properties and thumbnail, VRM 1.0 thumbnail); returns the buffer views only images used.
std::set<std::int64_t> drop_textures(json& doc) {
    std::set<std::int64_t> views;
    if (doc.contains("images"))
        for (const json& image : doc["images"])
            if (image.contains("bufferView")) views.insert(image["bufferView"].get<std::int64_t>());
    for (const char* key : {"textures", "images", "samplers"}) doc.erase(key);
    if (doc.contains("materials")) drop_texture_infos(doc["materials"]);
    if (doc.contains("extensions")) {
        json& ext = doc["extensions"];
        if (ext.contains("VRM") && ext["VRM"].is_object()) {
            json& vrm0 = ext["VRM"];
            if (vrm0.contains("materialProperties"))
                for (json& m : vrm0["materialProperties"])
                    if (m.contains("textureProperties")) m["textureProperties"] = json::object();
            if (vrm0.contains("meta") && vrm0["meta"].is_object()) vrm0["meta"].erase("texture");
        }
        if (ext.contains("VRMC_vrm") && ext["VRMC_vrm"].contains("meta") && ext["VRMC_vrm"]["meta"].is_object())
            ext["VRMC_vrm"]["meta"].erase("thumbnailImage");
    }
    for (const char* list : {"extensionsUsed", "extensionsRequired"}) {
        if (!doc.contains(list)) continue;
        json kept = json::array();
        for (const json& name : doc[list])
            if (!name.is_string() || !kTextureExtensions.count(name.get<std::string>())) kept.push_back(name);
        if (kept.empty()) doc.erase(list);
        else doc[list] = std::move(kept);
    }
    return views;
}

// After views were dropped, each buffer with data keeps only the bytes its remaining views (and
// meshopt's compressed ranges) cover. Overlapping views move together; every range keeps its offset
// modulo 16, so every accessor keeps its alignment. Returns which buffers changed.
std::vector<bool> repack_buffers(json& doc, std::vector<std::optional<Bytes>>& buffers) {
    struct Ref {
        json* holder;  // a buffer view, or its EXT_meshopt_compression object
        std::size_t start, end;
    };
    std::vector<std::vector<Ref>> refs(buffers.size());
    auto note = [&](json& holder) {
        const auto b = holder["buffer"].get<std::size_t>();
        if (b >= buffers.size() || !buffers[b]) return;  // a fallback buffer has no bytes to repack
        const std::size_t start = holder.value("byteOffset", std::size_t{0});
        refs[b].push_back({&holder, start, start + holder["byteLength"].get<std::size_t>()});
    };
    if (doc.contains("bufferViews"))
        for (json& view : doc["bufferViews"]) {
            note(view);
            if (view.contains("extensions") && view["extensions"].contains("EXT_meshopt_compression"))
                note(view["extensions"]["EXT_meshopt_compression"]);
        }
    std::vector<bool> changed(buffers.size(), false);
    for (std::size_t b = 0; b < buffers.size(); ++b) {
        if (!buffers[b] || refs[b].empty()) continue;
        std::sort(refs[b].begin(), refs[b].end(), [](const Ref& x, const Ref& y) { return x.start < y.start; });
        const Bytes& old = *buffers[b];
        Bytes packed;
        std::vector<std::size_t> new_offset(refs[b].size());
        std::size_t i = 0;
        while (i < refs[b].size()) {
            std::size_t j = i, end = refs[b][i].end;
            while (j + 1 < refs[b].size() && refs[b][j + 1].start < end) end = std::max(end, refs[b][++j].end);
            const std::size_t start = refs[b][i].start;
            const std::size_t at = packed.size() + (start % 16 + 16 - packed.size() % 16) % 16;
            packed.resize(at, 0);
            packed.insert(packed.end(), old.begin() + static_cast<std::ptrdiff_t>(start),
                          old.begin() + static_cast<std::ptrdiff_t>(end));
            for (std::size_t k = i; k <= j; ++k) new_offset[k] = refs[b][k].start - start + at;
            i = j + 1;
        }
        if (packed.size() == old.size()) continue;  // nothing to gain: every byte keeps its place
        for (std::size_t k = 0; k < refs[b].size(); ++k) (*refs[b][k].holder)["byteOffset"] = new_offset[k];
        buffers[b] = std::move(packed);
        doc["buffers"][b]["byteLength"] = buffers[b]->size();
        changed[b] = true;
    }
    return changed;
}

// A GLB carries one binary chunk, and data URIs inside a GLB are discouraged (validator warning
// DATA_URI_GLB). When the input's data is spread over several buffers, data URIs or external files,
// it is all moved into buffer 0 (the BIN chunk): each buffer keeps its bytes, 16-byte aligned, and
// buffer views are rebased onto it. Buffers without data (meshopt fallbacks) stay separate. External
// image files are moved into the BIN chunk as buffer views with their bytes unchanged.
void merge_into_bin_chunk(json& doc, std::vector<std::optional<Bytes>>& buffers,
                          const std::vector<std::optional<Bytes>>& external_images) {
    std::size_t with_data = 0;
    for (const auto& b : buffers) with_data += b.has_value();
    bool external = false;
    for (const auto& i : external_images) external |= i.has_value();
    const bool already_single = with_data == 0 || (with_data == 1 && buffers[0].has_value());
    if (already_single && !external) return;

    Bytes bin;
    std::vector<std::size_t> offset(buffers.size(), 0);
    std::vector<int> new_index(buffers.size(), -1);
    json new_buffers = json::array({json::object()});
    std::vector<std::optional<Bytes>> kept{Bytes{}};
    for (std::size_t i = 0; i < buffers.size(); ++i) {
        if (buffers[i]) {
            pad_to(bin, 16);
            offset[i] = bin.size();
            bin.insert(bin.end(), buffers[i]->begin(), buffers[i]->end());
            new_index[i] = 0;
        } else {
            new_index[i] = static_cast<int>(new_buffers.size());
            new_buffers.push_back(doc["buffers"][i]);
            kept.emplace_back(std::nullopt);
        }
    }
    auto rebase = [&](json& ref) {
        const auto old = ref["buffer"].get<std::size_t>();
        ref["buffer"] = new_index[old];
        if (buffers[old]) ref["byteOffset"] = ref.value("byteOffset", std::size_t{0}) + offset[old];
    };
    if (doc.contains("bufferViews")) {
        for (json& view : doc["bufferViews"]) {
            rebase(view);
            // EXT_meshopt_compression keeps the compressed bytes' location in the view's extension.
            if (view.contains("extensions") && view["extensions"].contains("EXT_meshopt_compression"))
                rebase(view["extensions"]["EXT_meshopt_compression"]);
        }
    }
    for (std::size_t i = 0; i < external_images.size(); ++i) {
        if (!external_images[i]) continue;
        pad_to(bin, 16);
        if (!doc.contains("bufferViews")) doc["bufferViews"] = json::array();
        doc["bufferViews"].push_back(json{{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", external_images[i]->size()}});
        json& image = doc["images"][i];
        image["mimeType"] = image_mime(image, *external_images[i]);
        image.erase("uri");
        image["bufferView"] = doc["bufferViews"].size() - 1;
        bin.insert(bin.end(), external_images[i]->begin(), external_images[i]->end());
    }
    new_buffers[0]["byteLength"] = bin.size();
    kept[0] = std::move(bin);
    doc["buffers"] = std::move(new_buffers);
    buffers = std::move(kept);
}

std::string lower_extension(const std::filesystem::path& p) {
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext;
}

struct PendingFile {
    std::filesystem::path final_path;
    std::filesystem::path temp_path;
    int slot = -1;  // in the interrupt handler's registry (common/temp_files.hpp) until renamed or removed
    // Kept open, holding the writer's lock, until the file is renamed into place or removed: the lock
    // tells the next run's cleaner that this file's owner is alive (common/temp_files.hpp).
    int lock_fd = -1;
};

void release(PendingFile& f) {
    if (f.lock_fd >= 0) ::close(f.lock_fd);
    f.lock_fd = -1;
}

PendingFile write_temp(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
    std::filesystem::path folder = path.parent_path();
    if (folder.empty()) folder = ".";
    std::error_code ec;
    if (!std::filesystem::is_directory(folder, ec))
        fail_output(path, "output folder " + folder.string() + " does not exist");
    // Temporary files that dead runs left in this folder go first (once per folder and process).
    remove_stale_temp_files_once(folder);
    std::string pattern = (folder / (temp_file_prefix(path) + "XXXXXX")).string();
    std::vector<char> name(pattern.begin(), pattern.end());
    name.push_back('\0');
    // SIGINT/SIGTERM must not leave the temporary file behind: it is registered with the interrupt
    // handler, with the signals blocked so that no signal lands between mkstemp and the registration.
    int fd = -1;
    int slot = -1;
    {
        const InterruptBlocker blocked;
        fd = ::mkstemp(name.data());
        if (fd >= 0) {
            (void)lock_temp_file(fd);  // a file system without locks still has the owner in the name
            slot = register_temp_file(name.data());
        }
    }
    if (fd < 0) fail_output(path, std::string("cannot create a file in ") + folder.string() + ": " + std::strerror(errno));
    const std::filesystem::path temp(name.data());
    if (slot < 0) {
        ::close(fd);
        std::filesystem::remove(temp, ec);
        fail_output(path, "too many temporary files at once, or the path is longer than PATH_MAX");
    }
    auto abandon = [&](const std::string& problem) {
        const int saved = errno;
        ::close(fd);
        std::filesystem::remove(temp, ec);
        unregister_temp_file(slot);
        fail_output(path, problem + ": " + std::strerror(saved) + (saved == ENOSPC ? " (disk full)" : ""));
    };
    std::size_t done = 0;
    const std::size_t half = size / 2;
    bool stopped = false;
    while (done < size) {
        if (!stopped && done >= half) {
            stopped = true;
            test_stop_point("writing");  // tests only (common/test_hooks.hpp): the file is half written
        }
        std::size_t chunk = std::min<std::size_t>(size - done, 1 << 20);
        if (!stopped && done + chunk > half) chunk = half - done;  // up to the test point, then the rest
        const ssize_t n = ::write(fd, data + done, chunk);
        if (n < 0) {
            if (errno == EINTR) continue;
            abandon("write failed");
        }
        done += static_cast<std::size_t>(n);
    }
    if (::fsync(fd) != 0) abandon("flushing to disk failed");
    // mkstemp creates 0600; outputs get the usual 0644 less the umask.
    const mode_t mask = ::umask(0);
    ::umask(mask);
    ::fchmod(fd, 0666 & ~mask);
    // fsync above reported any deferred write error; the descriptor stays open for its lock.
    return {path, temp, slot, fd};
}

// Renames every temporary file into place, or removes them all if any step before failed.
class Commit {
public:
    void add(PendingFile f) { files_.push_back(std::move(f)); }
    void publish() {
        // The renames of one output (a .gltf and its side-cars) happen with SIGINT/SIGTERM blocked:
        // an interrupt arriving now is delivered once they are all done, so it never leaves a new
        // .bin beside an old .gltf. A file leaves the registry only after its rename.
        const InterruptBlocker blocked;
        while (!files_.empty()) {
            const PendingFile& f = files_.front();
            if (std::rename(f.temp_path.c_str(), f.final_path.c_str()) != 0)
                fail_output(f.final_path, std::string("cannot rename the finished file into place: ") + std::strerror(errno));
            unregister_temp_file(f.slot);
            release(files_.front());
            files_.erase(files_.begin());
        }
    }
    ~Commit() {
        std::error_code ec;
        for (PendingFile& f : files_) {
            std::filesystem::remove(f.temp_path, ec);
            unregister_temp_file(f.slot);
            release(f);
        }
    }

private:
    std::vector<PendingFile> files_;
};

}  // namespace

void write_file_atomically(const std::filesystem::path& path, const std::string& bytes) {
    Commit commit;
    commit.add(write_temp(path, reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
    commit.publish();
}

WriteStats write_animated_gltf(const RigDocument& rig, const Tracks& tracks, const WriteOptions& options,
                               const std::filesystem::path& output) {
    const RigDocument::Source& src = rig.source();
    const std::string ext = lower_extension(output);
    const bool glb = ext == ".glb" || ext == ".vrm";
    if (!glb && ext != ".gltf") fail_output(output, "unknown output format \"" + ext + "\"; use .glb, .gltf or .vrm");

    json doc = src.json;
    std::vector<std::optional<Bytes>> buffers = src.buffers;
    std::vector<std::optional<Bytes>> external_images = src.external_images;
    std::vector<std::string> warnings;
    WriteOptions effective = options;
    const auto used_extension = [&doc](const char* name) {
        return doc.contains("extensionsUsed") && std::find(doc["extensionsUsed"].begin(), doc["extensionsUsed"].end(),
                                                           name) != doc["extensionsUsed"].end();
    };
    if (effective.place == AnimationPlace::First && effective.keep_rig_animations && doc.contains("animations") &&
        !doc["animations"].empty() && used_extension("KHR_interactivity")) {
        effective.place = AnimationPlace::Last;
        warnings.push_back(src.path.string() +
                           ": uses KHR_interactivity, whose graphs may refer to animations by index: the promanim "
                           "animation goes last so the rig's clips keep their indices");
    }

    // Left-out clips and textures take the accessors, buffer views and bytes only they used with them.
    std::set<std::int64_t> accessor_candidates, view_candidates;
    bool dropped = false;
    if (!effective.keep_rig_animations && doc.contains("animations")) {
        accessor_candidates = drop_rig_animations(doc);
        dropped = true;
    }
    if (!effective.keep_textures && (doc.contains("images") || doc.contains("textures") || doc.contains("samplers"))) {
        view_candidates = drop_textures(doc);
        external_images.clear();
        dropped = true;
    }
    std::vector<bool> repacked(buffers.size(), false);
    if (dropped) {
        drop_unused(doc, accessor_candidates, view_candidates);
        repacked = repack_buffers(doc, buffers);
    }
    if (!doc.contains("buffers")) doc["buffers"] = json::array();
    if (glb) {
        merge_into_bin_chunk(doc, buffers, external_images);
        repacked.assign(buffers.size(), false);  // the merged buffers all become the BIN chunk
    }

    // New data goes at the end of buffer 0 when it holds data (in a GLB it must be the BIN chunk),
    // otherwise into a new buffer: existing byte offsets never move.
    int target = 0;
    if (buffers.empty() || !buffers[0]) {
        target = static_cast<int>(buffers.size());
        buffers.emplace_back(Bytes{});
        doc["buffers"].push_back(json{{"byteLength", 0}});
    }
    const std::size_t target_index = static_cast<std::size_t>(target);
    // Start after the declared length (a BIN chunk may carry padding), 16-byte aligned.
    std::size_t base = doc["buffers"][target_index]["byteLength"].get<std::size_t>();
    base = (base + 15) / 16 * 16;
    // append_animation adds top-level keys, which may move doc's members: no references across it.
    Appended added = append_animation(doc, tracks, effective, target, base);
    if (!added.bytes.empty()) {
        Bytes& target_bytes = *buffers[target_index];
        target_bytes.resize(base, 0);
        target_bytes.insert(target_bytes.end(), added.bytes.begin(), added.bytes.end());
        doc["buffers"][target_index]["byteLength"] = target_bytes.size();
    }
    const bool target_changed = !added.bytes.empty();

    Commit commit;
    const std::string stem = output.stem().string();
    for (std::size_t i = 0; i < buffers.size(); ++i) {
        if (!buffers[i]) continue;  // a fallback buffer stays without data
        json& b = doc["buffers"][i];
        const bool unchanged_data_uri = !(i == target_index && target_changed) && !(i < repacked.size() && repacked[i]) &&
                                        b.contains("uri") &&
                                        b["uri"].get<std::string>().rfind("data:", 0) == 0;
        if (glb && i == 0) {
            b.erase("uri");  // carried by the BIN chunk
        } else if (unchanged_data_uri) {
            // already self-contained
        } else if (glb || options.gltf_buffers == BufferStorage::Embedded) {
            b["uri"] = encode_data_uri(*buffers[i], "application/octet-stream");
        } else {
            const std::string name = stem + (i == 0 ? "" : "_" + std::to_string(i)) + ".bin";
            b["uri"] = name;
            commit.add(write_temp(output.parent_path() / name, buffers[i]->data(), buffers[i]->size()));
        }
    }
    // In a .gltf, external image files become data URIs with their bytes unchanged, so the output does
    // not depend on files beside the input (a GLB carries them in its BIN chunk, see above).
    for (std::size_t i = 0; i < external_images.size() && !glb; ++i) {
        if (!external_images[i]) continue;
        json& image = doc["images"][i];
        const std::string mime = image_mime(image, *external_images[i]);
        image["uri"] = encode_data_uri(*external_images[i], mime);
    }

    WriteStats stats;
    stats.channels = added.channels;
    stats.warnings = std::move(warnings);
    if (glb) {
        const bool has_bin = !buffers.empty() && buffers[0].has_value();
        const Bytes file = make_glb(doc.dump(), has_bin ? &*buffers[0] : nullptr);
        commit.add(write_temp(output, file.data(), file.size()));
        stats.bytes_written = file.size();
    } else {
        const std::string text = doc.dump(2) + "\n";
        commit.add(write_temp(output, reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
        stats.bytes_written = text.size();
    }
    commit.publish();
    return stats;
}

}  // namespace promanim
