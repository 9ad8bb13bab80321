// The executables' allocator is mimalloc (libmimalloc-dev, linked into promanim, the tests and the
// benchmarks, never into the library a user might embed, and not at all under the sanitizers, whose
// own allocator must stay in charge). This file turns on its large-OS-page option before main.
//
// Why large pages: a run over an hour of speech holds a handful of whole-file arrays (the decoded
// samples, the decimated signals, the baked curves, the output buffer), hundreds of MB written once,
// front to back. With 4 KiB pages each first touch is a page fault, and on virtual machines a fault
// costs microseconds. Most Linux distributions ship transparent huge pages in "madvise" mode, so a
// program has to ask. A hand-written global operator new that madvise(MADV_HUGEPAGE)d blocks of
// 1 MiB and up did that before (bench/huge_page_new.cpp, kept as the A/B baseline); measured against
// it in the same run (bench/bench_libraries.sh, 10 min of 16 kHz speech, medians of 5 interleaved
// rounds on the shared 2-core machine, CPU time): whole animate command 0.43 s with it, 0.40 s with
// mimalloc and large pages, 0.76 s with mimalloc's defaults, 0.67 s with glibc malloc alone;
// `analyze` 0.30 / 0.28 / 0.52 / 0.51 s (docs/performance.md). Output bytes are the same with any
// allocator (the bench compares them).
#if defined(PROMANIM_USE_MIMALLOC)
#include <mimalloc.h>

namespace {
// mimalloc reads its options when it first needs them; static initialisation of the executable comes
// before main and before any of the whole-file arrays.
[[maybe_unused]] const bool large_os_pages = [] {
    mi_option_enable(mi_option_large_os_pages);
    return true;
}();
}  // namespace
#endif
