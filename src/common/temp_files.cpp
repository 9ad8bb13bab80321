#include "common/temp_files.hpp"

#include <limits.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstring>

namespace promanim {

namespace {

// A slot is free (0), being filled (1) or holds a path the handler may unlink (2). The handler
// only reads slots in state 2, and a path is written before its slot becomes 2 (release/acquire),
// so it never sees a half-copied path. Lock-free atomics are async-signal-safe.
struct Slot {
    std::atomic<int> state{0};
    char path[PATH_MAX];
};
static_assert(std::atomic<int>::is_always_lock_free);

Slot g_slots[kMaxTempFiles];  // the one piece of global state: a signal handler has no other way in

constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};

extern "C" void on_interrupt(int sig) {
    remove_registered_temp_files();
    // SA_RESETHAND already restored the default action; the signal is blocked while the handler
    // runs, so raise() takes effect as the handler returns and the process dies of `sig`.
    ::raise(sig);
}

sigset_t interrupt_set() noexcept {
    sigset_t set;
    sigemptyset(&set);
    for (int sig : kSignals) sigaddset(&set, sig);
    return set;
}

}  // namespace

int register_temp_file(const char* path) noexcept {
    const std::size_t length = std::strlen(path);
    if (length >= PATH_MAX) return -1;
    for (int i = 0; i < kMaxTempFiles; ++i) {
        int expected = 0;
        if (g_slots[i].state.compare_exchange_strong(expected, 1, std::memory_order_acq_rel)) {
            std::memcpy(g_slots[i].path, path, length + 1);
            g_slots[i].state.store(2, std::memory_order_release);
            return i;
        }
    }
    return -1;
}

void unregister_temp_file(int slot) noexcept {
    if (slot >= 0 && slot < kMaxTempFiles) g_slots[slot].state.store(0, std::memory_order_release);
}

void remove_registered_temp_files() noexcept {
    for (Slot& s : g_slots)
        if (s.state.load(std::memory_order_acquire) == 2) ::unlink(s.path);
}

void install_interrupt_cleanup() noexcept {
    struct sigaction action {};
    action.sa_handler = on_interrupt;
    action.sa_mask = interrupt_set();  // one cleanup at a time, even if SIGTERM follows SIGINT
    action.sa_flags = SA_RESETHAND;
    for (int sig : kSignals) {
        struct sigaction old {};
        // A signal ignored by whoever started us (nohup, `trap '' INT`) stays ignored.
        if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
        ::sigaction(sig, &action, nullptr);
    }
}

InterruptBlocker::InterruptBlocker() noexcept {
    const sigset_t set = interrupt_set();
    ::pthread_sigmask(SIG_BLOCK, &set, &saved_);
}

InterruptBlocker::~InterruptBlocker() { ::pthread_sigmask(SIG_SETMASK, &saved_, nullptr); }

}  // namespace promanim
