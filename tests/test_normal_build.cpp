// The cases that measure the normal build itself, tagged [normal-build]: the executables' allocator
// (mimalloc on huge pages) and promanim's memory over 10 hours of audio. Under the sanitizers their
// allocator and shadow memory would make both meaningless, so this file is its own small runner
// (promanim_normal_build_tests), built and registered in the normal build only; scripts/test.sh builds
// just it and promanim in build/ and runs it beside the client tests, while the rest of the suite
// (promanim_tests) runs under the sanitizers. Moved here from test_cli.cpp and test_bad_input.cpp so
// the normal build need not compile the whole suite to run these two.
#include <catch2/catch.hpp>

#include <sys/resource.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "test_support.hpp"

using namespace promanim;
namespace fs = std::filesystem;

#if defined(PROMANIM_SANITIZER_BUILD)
#error "test_normal_build.cpp measures the normal build: the sanitizer build does not compile it"
#endif

namespace {
// AnonHugePages of this process, kB (/proc/self/smaps_rollup), or -1 when the kernel does not say.
long anon_huge_pages_kb() {
    std::ifstream in("/proc/self/smaps_rollup");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("AnonHugePages:", 0) == 0) return std::stol(line.substr(14));
    return -1;
}
}  // namespace

// The executables (promanim, this test runner) link promanim_allocator: mimalloc with its large-OS-page
// option, which src/common/allocator.cpp turns on before mimalloc starts (docs/performance.md: without huge pages
// the whole command takes ~1.6x the CPU time here). A block the size of a few minutes' samples must come
// back at least partly on transparent huge pages.
TEST_CASE("the executables' allocator puts large blocks on huge pages", "[cli][normal-build]") {
    std::ifstream mode_file("/sys/kernel/mm/transparent_hugepage/enabled");
    std::string mode;
    std::getline(mode_file, mode);
    if (mode.find("[never]") != std::string::npos || mode.empty())
        PROMANIM_SKIP(test::Absent::environment, "transparent huge pages", "disabled by the kernel (" + mode + ")");
    const long before = anon_huge_pages_kb();
    if (before < 0) PROMANIM_SKIP(test::Absent::environment, "/proc/self/smaps_rollup", "no AnonHugePages figure");
    std::vector<float> block(std::size_t{16} << 20, 0.0f);  // 64 MiB
    for (std::size_t i = 0; i < block.size(); i += 1024) block[i] = static_cast<float>(i);  // every page touched
    const long after = anon_huge_pages_kb();
    INFO("AnonHugePages before " << before << " kB, after " << after << " kB; THP mode " << mode);
    CHECK(after - before >= 2048);  // at least one 2 MiB page (64 MiB would be 32)
    CHECK(block[4096] == 4096.0f);
    // And in promanim itself the option is on when mimalloc starts (src/common/allocator.cpp sets it
    // from the executable's preinit_array): set any later, the segments mimalloc set up first stayed on
    // small pages and cost a third more page faults. mimalloc prints its options at start-up.
    const auto started = test::run_program({"env", "MIMALLOC_VERBOSE=1", PROMANIM_EXE, "--version"});
    REQUIRE(started.exit_code == 0);
    CHECK_THAT(started.err, Catch::Contains("option 'large_os_pages': 1"));
}

TEST_CASE("10-hour audio is accepted with bounded memory", "[bad-input][long][normal-build]") {
    test::TempDir dir("tenhours");
    test::write_sparse_silence_wav(dir / "ten_hours.wav", 10 * 3600.0);
    const test::CommandResult r =
        test::run_promanim({(dir / "ten_hours.wav").string(), "--rig", test::bundled_rig().string(), "--profile",
                            test::bundled_profile().string(), "-o", (dir / "ten.glb").string()});
    INFO("stderr: " << r.err);
    CHECK(r.exit_code == 0);
    CHECK(fs::exists(dir / "ten.glb"));
    // This process's only child was that run (Catch2 runs each case in its own process under CTest),
    // so the children's peak RSS is its peak. The bound, 0.45 GiB per hour of audio, is what
    // docs/security.md promises (measured: 3.5 GB for these 10 h, about 0.35 GB per hour); memory is
    // linear in duration, never in the input's rate or channel count, and the duration cap bounds it.
    rusage usage{};
    REQUIRE(::getrusage(RUSAGE_CHILDREN, &usage) == 0);
    const double peak_gib = static_cast<double>(usage.ru_maxrss) / (1024.0 * 1024.0);  // ru_maxrss is in KiB
    INFO("peak RSS " << peak_gib << " GiB");
    CHECK(peak_gib < 0.45 * 10);
}
