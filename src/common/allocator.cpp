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
// The option has to be set before mimalloc initialises itself, which it does in its own library
// constructor, before any of the executable's static initialisers run. Set there (as it was before),
// the whole-file arrays still got huge pages, but the segments mimalloc had already set up stayed on
// small pages and were decommitted and faulted in again as they were reused: 28 000 page faults on the
// 60 min animate command against 9 900, and about 0.35 s more CPU time (user 1.61-1.71 s, sys
// 0.31-0.63 s, against 1.50-1.56 s and 0.14-0.28 s, four interleaved runs; docs/performance.md). The
// executable's preinit_array runs before every shared library's constructor, and mi_option_enable only
// stores the value (no allocation, so it cannot start mimalloc's initialisation early).
void enable_large_os_pages(int, char**, char**) { mi_option_enable(mi_option_large_os_pages); }
[[maybe_unused]] __attribute__((section(".preinit_array"), used)) void (*const preinit_large_os_pages)(int, char**, char**) =
    &enable_large_os_pages;
}  // namespace
#endif
