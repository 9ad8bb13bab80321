// Decodes EXT_meshopt_compression buffer views with Debian's libmeshoptimizer (the reference decoder).
// Rules checked before decoding come from the extension's specification ("For the extension object
// to be valid, the following must hold"); meshoptimizer asserts rather than fails on some of them
// (a byteStride over 256 or not a multiple of 4), so they must never reach it unchecked.
#include "gltf/meshopt_views.hpp"

#include <string>

#include <meshoptimizer.h>

#include "promanim/error.hpp"

namespace promanim {

namespace {

using json = nlohmann::ordered_json;

enum class Mode { Attributes, Triangles, Indices };
enum class Filter { None, Octahedral, Quaternion, Exponential };

struct Compressed {
    std::size_t buffer = 0;
    std::uint64_t byte_offset = 0;
    std::uint64_t byte_length = 0;
    std::uint64_t byte_stride = 0;
    std::uint64_t count = 0;
    Mode mode = Mode::Attributes;
    Filter filter = Filter::None;
};

class ViewChecker {
public:
    ViewChecker(const std::filesystem::path& rig, std::size_t view) : rig_(rig), view_(view) {}

    [[noreturn]] void fail(const std::string& problem) const {
        throw Error(ErrorKind::Rig, rig_.string() + ": buffer view " + std::to_string(view_) +
                                        " (EXT_meshopt_compression): " + problem);
    }

    std::uint64_t unsigned_field(const json& ext, const char* key, bool required) const {
        if (!ext.contains(key)) {
            if (required) fail(std::string("has no \"") + key + "\"");
            return 0;
        }
        if (!ext[key].is_number_unsigned()) fail(std::string("\"") + key + "\" is not a non-negative integer");
        return ext[key].get<std::uint64_t>();
    }

    std::string string_field(const json& ext, const char* key, const char* fallback) const {
        if (!ext.contains(key)) {
            if (!fallback) fail(std::string("has no \"") + key + "\"");
            return fallback;
        }
        if (!ext[key].is_string()) fail(std::string("\"") + key + "\" is not a string");
        return ext[key].get<std::string>();
    }

private:
    const std::filesystem::path& rig_;
    std::size_t view_;
};

Compressed parse_extension(const json& view, const ViewChecker& check) {
    const json& ext = view["extensions"]["EXT_meshopt_compression"];
    Compressed c;
    c.buffer = static_cast<std::size_t>(check.unsigned_field(ext, "buffer", true));
    c.byte_offset = check.unsigned_field(ext, "byteOffset", false);
    c.byte_length = check.unsigned_field(ext, "byteLength", true);
    c.byte_stride = check.unsigned_field(ext, "byteStride", true);
    c.count = check.unsigned_field(ext, "count", true);
    const std::string mode = check.string_field(ext, "mode", nullptr);
    if (mode == "ATTRIBUTES") c.mode = Mode::Attributes;
    else if (mode == "TRIANGLES") c.mode = Mode::Triangles;
    else if (mode == "INDICES") c.mode = Mode::Indices;
    else check.fail("mode \"" + mode + "\" is not ATTRIBUTES, TRIANGLES or INDICES");
    const std::string filter = check.string_field(ext, "filter", "NONE");
    if (filter == "NONE") c.filter = Filter::None;
    else if (filter == "OCTAHEDRAL") c.filter = Filter::Octahedral;
    else if (filter == "QUATERNION") c.filter = Filter::Quaternion;
    else if (filter == "EXPONENTIAL") c.filter = Filter::Exponential;
    else check.fail("filter \"" + filter + "\" is not NONE, OCTAHEDRAL, QUATERNION or EXPONENTIAL");

    const std::string stride = "byteStride " + std::to_string(c.byte_stride);
    if (c.mode == Mode::Attributes) {
        if (c.byte_stride == 0 || c.byte_stride % 4 != 0 || c.byte_stride > 256)
            check.fail(stride + " is not a multiple of 4 from 4 to 256, as ATTRIBUTES requires");
    } else {
        if (c.byte_stride != 2 && c.byte_stride != 4) check.fail(stride + " is not 2 or 4, as " + mode + " requires");
        if (c.filter != Filter::None) check.fail("filter " + filter + " is only allowed with mode ATTRIBUTES");
        if (c.mode == Mode::Triangles && c.count % 3 != 0)
            check.fail("count " + std::to_string(c.count) + " is not a multiple of 3, as TRIANGLES requires");
    }
    if (c.filter == Filter::Octahedral && c.byte_stride != 4 && c.byte_stride != 8)
        check.fail(stride + " is not 4 or 8, as filter OCTAHEDRAL requires");
    if (c.filter == Filter::Quaternion && c.byte_stride != 8) check.fail(stride + " is not 8, as filter QUATERNION requires");

    if (view.contains("byteStride") && view["byteStride"].get<std::uint64_t>() != c.byte_stride)
        check.fail(stride + " differs from the view's own byteStride " +
                   std::to_string(view["byteStride"].get<std::uint64_t>()));
    // The decoded data fills the view exactly. Compared by division so a huge count cannot wrap.
    const std::uint64_t view_length = view.value("byteLength", std::uint64_t{0});
    if (view_length % c.byte_stride != 0 || c.count != view_length / c.byte_stride)
        check.fail("count " + std::to_string(c.count) + " times " + stride + " is not the view's byteLength " +
                   std::to_string(view_length));
    return c;
}

}  // namespace

DecodedViews decode_meshopt_views(const json& doc, const std::vector<std::optional<Bytes>>& buffers,
                                  const std::set<std::size_t>& views, std::uint64_t max_decoded_bytes,
                                  const std::filesystem::path& rig) {
    DecodedViews decoded;
    if (!doc.contains("bufferViews")) return decoded;
    const json& all = doc["bufferViews"];
    std::uint64_t total = 0;
    for (const std::size_t v : views) {
        if (v >= all.size()) continue;  // a missing view is reported where an accessor names it
        const json& view = all[v];
        if (!view.contains("extensions") || !view["extensions"].is_object() ||
            !view["extensions"].contains("EXT_meshopt_compression"))
            continue;
        const ViewChecker check(rig, v);
        const Compressed c = parse_extension(view, check);
        if (c.buffer >= buffers.size() || !buffers[c.buffer])
            check.fail("its compressed data names buffer " + std::to_string(c.buffer) +
                       ", which holds no data (a fallback buffer or none)");
        const Bytes& source = *buffers[c.buffer];
        if (c.byte_offset > source.size() || c.byte_length > source.size() - c.byte_offset)
            check.fail("its compressed range (" + std::to_string(c.byte_length) + " bytes from byte " +
                       std::to_string(c.byte_offset) + ") points past the end of buffer " + std::to_string(c.buffer) +
                       " (" + std::to_string(source.size()) + " bytes)");
        const std::uint64_t size = c.count * c.byte_stride;  // == byteLength, which fits its buffer: no overflow
        if (size > max_decoded_bytes - total)
            check.fail("decoding its " + std::to_string(size) + " bytes would take the rig past its size limit (" +
                       std::to_string(max_decoded_bytes - total) + " bytes left; raise it with --max-rig-bytes)");
        total += size;
        Bytes out(static_cast<std::size_t>(size));
        const unsigned char* in = source.data() + c.byte_offset;
        const auto in_size = static_cast<std::size_t>(c.byte_length);
        const auto count = static_cast<std::size_t>(c.count);
        const auto stride = static_cast<std::size_t>(c.byte_stride);
        int result = 0;
        switch (c.mode) {
        case Mode::Attributes: result = meshopt_decodeVertexBuffer(out.data(), count, stride, in, in_size); break;
        case Mode::Triangles: result = meshopt_decodeIndexBuffer(out.data(), count, stride, in, in_size); break;
        case Mode::Indices: result = meshopt_decodeIndexSequence(out.data(), count, stride, in, in_size); break;
        }
        if (result != 0)
            check.fail("the compressed data is not a valid meshopt bitstream (meshoptimizer error " +
                       std::to_string(result) + ")");
        // Filters run in place on the decoded elements; the vector's storage is aligned for the
        // 16- and 32-bit loads they make.
        switch (c.filter) {
        case Filter::None: break;
        case Filter::Octahedral: meshopt_decodeFilterOct(out.data(), count, stride); break;
        case Filter::Quaternion: meshopt_decodeFilterQuat(out.data(), count, stride); break;
        case Filter::Exponential: meshopt_decodeFilterExp(out.data(), count, stride); break;
        }
        decoded.emplace(v, std::move(out));
    }
    return decoded;
}

}  // namespace promanim
