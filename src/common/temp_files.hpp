// Temporary files that must not outlive an interrupted run. The writer registers each temporary
// output (".NAME.promanim-XXXXXX") while it exists; a SIGINT/SIGTERM/SIGHUP handler unlinks the
// registered ones and then dies of the signal as usual. Nothing in here allocates or locks, so the
// handler only calls async-signal-safe functions (unlink, sigaction, raise: POSIX.1-2017 2.4.3).
#pragma once

#include <signal.h>

namespace promanim {

// Number of temporary files that can be registered at once: a run writes at most a .gltf, its
// side-car .bin files and nothing else; a full registry is reported by register_temp_file.
inline constexpr int kMaxTempFiles = 32;

// Returns a slot for unregister_temp_file, or -1 when the registry is full or the path is longer
// than PATH_MAX (the caller then refuses to write, rather than risk leaving the file behind).
int register_temp_file(const char* path) noexcept;
void unregister_temp_file(int slot) noexcept;

// Unlinks every registered file; async-signal-safe.
void remove_registered_temp_files() noexcept;

// Installs the SIGINT/SIGTERM/SIGHUP handler (once, from main). After cleaning up it restores the
// default action and re-raises, so the shell still sees "killed by SIGINT" (exit status 130/143).
void install_interrupt_cleanup() noexcept;

// Blocks the interrupt signals for the lifetime of the object (used around mkstemp + register and
// around the renames that publish a finished output, so neither can be cut in half).
class InterruptBlocker {
public:
    InterruptBlocker() noexcept;
    ~InterruptBlocker();
    InterruptBlocker(const InterruptBlocker&) = delete;
    InterruptBlocker& operator=(const InterruptBlocker&) = delete;

private:
    sigset_t saved_;
};

}  // namespace promanim
