// Work split over threads for one run's stages (decimation, the analysis features, the per-vowel
// measures). The rule that keeps output byte-identical whatever the thread count: every task writes
// only its own outputs, and a task's arithmetic never depends on which thread runs it or on how the work
// was cut (the callers cut at boundaries their algorithms are exact across, e.g. the decimator's output
// ranges). Threads are started per call and joined before it returns: the calls are few and long (tens
// to hundreds of milliseconds on an hour of speech), so a pool would save nothing measurable.
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

namespace promanim {

// The CPUs this process may run on (taskset, a Slurm or container cpuset), else all cores; at least 1.
unsigned available_cpus();
// Threads a run may use: `requested`, or available_cpus() when it is 0.
unsigned resolve_threads(unsigned requested);

// Runs the tasks on at most `threads` threads (the calling thread is one of them), each task once,
// taken in order by whichever thread is free. Returns when all have run; if any threw, rethrows the
// exception of the first task (in list order) that threw, after every thread has finished.
void run_tasks(unsigned threads, const std::vector<std::function<void()>>& tasks);

// body(begin, end) over [0, n) cut into at most `threads` contiguous ranges of at least `min_range`
// items (fewer ranges when n is small), each range one task of run_tasks.
void run_ranges(unsigned threads, std::size_t n, std::size_t min_range,
                const std::function<void(std::size_t begin, std::size_t end)>& body);

// Commits the memory pages of [data, data + bytes) on `threads` threads at once. A whole-file array's
// first write is mostly the kernel zeroing fresh pages (on the virtual machines measured here about
// 1.5 ms per MB, more than half of decoding an hour of speech); spread over the cores, that part of the
// wall time divides. Linux 5.14+ (MADV_POPULATE_WRITE); elsewhere, for small ranges and on one thread
// it does nothing, and the pages are committed on first write as before. Contents are not touched.
void populate_pages(void* data, std::size_t bytes, unsigned threads);

}  // namespace promanim
