// Fuzzes the glTF/GLB/VRM reader: bytes -> file -> read_rig. Both containers are reached: the reader
// tells a GLB from JSON by its magic, not by the file name. Relative URIs resolve inside the
// fuzzer's private folder, so the fuzzer can only ever read its own input back. Accepted rigs are
// written back (as a GLB, with an empty animation) to fuzz the writer's buffer merging as well.
#include "fuzz_support.hpp"
#include "promanim/error.hpp"
#include "promanim/gltf_writer.hpp"
#include "promanim/rig.hpp"
#include "promanim/tracks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::filesystem::path path = promanim::fuzz::write_input("input.glb", data, size);
    promanim::RigLimits limits;
    // 64 MiB: far above any input the fuzzer makes, low enough that a size field trusted by mistake
    // shows up as an out-of-memory report.
    limits.max_file_bytes = 64u << 20;
    try {
        const promanim::RigDocument doc = promanim::read_rig(path, limits);
        // What the scheduler would do with the result: walk parents and look up names.
        const promanim::Rig& rig = doc.rig();
        for (const promanim::RigNode& n : rig.nodes) {
            if (n.parent >= static_cast<int>(rig.nodes.size())) std::abort();
            if (n.mesh >= static_cast<int>(rig.meshes.size())) std::abort();
        }
        (void)rig.morph_target_users("jawOpen");
        // And what the writer does with any rig it accepts: merging every buffer, data URI and
        // image into one BIN chunk rebases every buffer view, so write it back as a GLB too.
        promanim::Tracks none;
        none.fps = 30.0;
        (void)promanim::write_animated_gltf(doc, none, promanim::WriteOptions{},
                                            promanim::fuzz::scratch_dir() / "output.glb");
    } catch (const promanim::Error&) {
    }
    return 0;
}
