#include "common/parallel.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <thread>

namespace promanim {

unsigned available_cpus() {
    cpu_set_t set;
    if (::sched_getaffinity(0, sizeof(set), &set) == 0) {
        const int n = CPU_COUNT(&set);
        if (n > 0) return static_cast<unsigned>(n);
    }
    return std::max(1u, std::thread::hardware_concurrency());
}

unsigned resolve_threads(unsigned requested) { return requested > 0 ? requested : available_cpus(); }

void run_tasks(unsigned threads, const std::vector<std::function<void()>>& tasks) {
    const std::size_t n = tasks.size();
    if (n == 0) return;
    std::vector<std::exception_ptr> errors(n);
    std::atomic<std::size_t> next{0};
    auto worker = [&] {
        for (std::size_t i; (i = next.fetch_add(1, std::memory_order_relaxed)) < n;) {
            try {
                tasks[i]();
            } catch (...) {
                errors[i] = std::current_exception();
            }
        }
    };
    const auto helpers = static_cast<std::size_t>(std::min<std::size_t>(std::max(1u, threads), n) - 1);
    std::vector<std::thread> pool;
    pool.reserve(helpers);
    try {
        for (std::size_t t = 0; t < helpers; ++t) pool.emplace_back(worker);
    } catch (...) {
        // No thread could be started (resource limits): the threads that did start and this one
        // still run every task.
    }
    worker();
    for (std::thread& t : pool) t.join();
    for (const std::exception_ptr& e : errors)
        if (e) std::rethrow_exception(e);
}

void populate_pages(void* data, std::size_t bytes, unsigned threads) {
#if defined(MADV_POPULATE_WRITE)
    constexpr std::size_t kMinBytes = std::size_t{16} << 20;  // below, one thread's faults are cheap
    constexpr std::uintptr_t kHugePage = std::uintptr_t{2} << 20;  // ranges meet at huge-page edges
    if (data == nullptr || bytes < kMinBytes || threads < 2) return;
    const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
    const auto begin = (reinterpret_cast<std::uintptr_t>(data) + page - 1) / page * page;
    const auto end = (reinterpret_cast<std::uintptr_t>(data) + bytes) / page * page;
    if (end <= begin) return;
    const std::uintptr_t base = begin / kHugePage * kHugePage;
    const std::size_t huge_pages = (end - base + kHugePage - 1) / kHugePage;
    run_ranges(threads, huge_pages, 4, [&](std::size_t first, std::size_t last) {
        const std::uintptr_t a = std::max(begin, base + first * kHugePage);
        const std::uintptr_t b = std::min(end, base + last * kHugePage);
        // An error (EINVAL on an older kernel, ENOMEM) only means the pages fault in later as usual.
        if (b > a) (void)::madvise(reinterpret_cast<void*>(a), b - a, MADV_POPULATE_WRITE);
    });
#else
    (void)data, (void)bytes, (void)threads;
#endif
}

void run_ranges(unsigned threads, std::size_t n, std::size_t min_range,
                const std::function<void(std::size_t begin, std::size_t end)>& body) {
    if (n == 0) return;
    const std::size_t by_size = std::max<std::size_t>(1, n / std::max<std::size_t>(1, min_range));
    const std::size_t ranges = std::min<std::size_t>(std::max(1u, threads), by_size);
    std::vector<std::function<void()>> tasks;
    tasks.reserve(ranges);
    for (std::size_t r = 0; r < ranges; ++r) {
        const std::size_t begin = n * r / ranges, end = n * (r + 1) / ranges;
        tasks.emplace_back([&body, begin, end] { body(begin, end); });
    }
    run_tasks(static_cast<unsigned>(ranges), tasks);
}

}  // namespace promanim
