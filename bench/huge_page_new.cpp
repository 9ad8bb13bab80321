// Global operator new/delete that back large blocks with transparent huge pages: promanim's allocator
// until issue 15, now only the baseline of the allocator A/B (bench/bench_libraries.sh): mimalloc with
// large OS pages (src/common/allocator.cpp) was as fast in the same run.
//
// Why: a run over an hour of speech holds a handful of whole-file arrays (the decoded samples, the
// decimated and band-passed signals, the baked curves, the output buffer), hundreds of MB that are
// written once, front to back. With 4 KiB pages each first touch is a page fault, and on virtual
// machines a fault costs microseconds: measured on the 2-core CI machine, 60 min of 16 kHz speech
// spent 1.43 s decoding (of which ~75 % in faults and the copy that takes them), 0.92 s baking and
// 0.48 s writing; with 2 MiB pages 0.23 s, 0.49 s and 0.09 s, with identical output. Most Linux
// distributions ship THP in "madvise" mode, so a program has to ask: blocks of kHugeThreshold or more
// are allocated 2 MiB-aligned in whole 2 MiB pages and madvise(MADV_HUGEPAGE)d (the 0.49 s bake
// figure is with glibc's own glibc.malloc.hugetlb=1 tunable, which only an environment variable sets;
// this file is what makes it the default). Everything else, and
// every free, is plain malloc/free, so the two kinds need no bookkeeping (aligned_alloc'ed memory is
// released by free).
//
// Linked into build/bench/promanim_with_huge_page_new only, and compiled out under AddressSanitizer,
// whose own operator new must stay in charge.
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define PROMANIM_NO_NEW_REPLACEMENT 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define PROMANIM_NO_NEW_REPLACEMENT 1
#endif

#if !defined(PROMANIM_NO_NEW_REPLACEMENT) && defined(__linux__)

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>

namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;
// 1 MiB and up: an hour's baked curves (~1.7 MB each) qualify too (bake 0.83 s -> 0.55 s against an
// 8 MiB threshold). A block just over the threshold occupies one whole huge page once touched, so the
// cost is at most ~1 MiB of memory per such block, a few tens of MB per run.
constexpr std::size_t kHugeThreshold = std::size_t{1} << 20;

void* allocate(std::size_t n) noexcept {
    if (n >= kHugeThreshold && n <= SIZE_MAX - kHugePage) {
        const std::size_t rounded = (n + kHugePage - 1) / kHugePage * kHugePage;
        if (void* p = std::aligned_alloc(kHugePage, rounded)) {
            ::madvise(p, rounded, MADV_HUGEPAGE);  // advice only: on failure the pages are small
            return p;
        }
    }
    return std::malloc(n == 0 ? 1 : n);
}

// The standard's loop: on failure call the new-handler, if any, and try again.
void* allocate_or_throw(std::size_t n) {
    for (;;) {
        if (void* p = allocate(n)) return p;
        std::new_handler handler = std::get_new_handler();
        if (handler == nullptr) throw std::bad_alloc();
        handler();
    }
}

}  // namespace

void* operator new(std::size_t n) { return allocate_or_throw(n); }
void* operator new[](std::size_t n) { return allocate_or_throw(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
    try {
        return allocate_or_throw(n);
    } catch (...) {
        return nullptr;
    }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
    try {
        return allocate_or_throw(n);
    } catch (...) {
        return nullptr;
    }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

#endif
