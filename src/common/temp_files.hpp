// Temporary files that must not outlive an interrupted run. The writer registers each temporary
// output (".NAME.promanim-XXXXXX") while it exists; a SIGINT/SIGTERM/SIGHUP handler unlinks the
// registered ones and then dies of the signal as usual. Nothing in here allocates or locks, so the
// handler only calls async-signal-safe functions (unlink, sigaction, raise: POSIX.1-2017 2.4.3).
#pragma once

#include <signal.h>

#include <filesystem>
#include <string>
#include <vector>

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

// ---- Temporary files of dead runs -------------------------------------------------------------
// SIGKILL, a crash or a power cut cannot run the handler above, so a temporary file can outlive its
// run. The next run writing into that folder removes it, but only when its owner is provably gone,
// also when several hosts write into one shared folder (parallel -S, Slurm):
//  - a writer holds an open-file-description lock (F_OFD_SETLK) on its temporary file for the file's
//    whole life; the kernel (or the NFS lock manager) drops it when the process dies, however it dies;
//  - the name records the writer: ".NAME.promanim-HOST-BOOT-PID-XXXXXX" (HOST the sanitised host
//    name, BOOT the first 8 hex digits of the kernel's boot id).
// A file is stale when nobody holds its lock and: it was written on this host in this boot by a pid
// that no longer exists; or on this host in an earlier boot; or, for other hosts and names without
// an owner (earlier versions), it is older than kForeignStaleSeconds (the lock alone is not trusted
// across hosts: it is only taken a moment after the file is created).
inline constexpr double kForeignStaleSeconds = 600.0;

// ".NAME.promanim-HOST-BOOT-PID-" for an output path; mkstemp's XXXXXX follows.
std::string temp_file_prefix(const std::filesystem::path& output);

// Takes the writer's lock on a freshly created temporary file; false where the file system has no
// locks (the host/boot/pid in the name still protect it from cleaners on the same host).
bool lock_temp_file(int fd) noexcept;

// Removes the stale temporary files in `folder` (the rules above) and returns their names. Errors
// (permissions, races with other cleaners) leave a file alone; it never throws.
std::vector<std::string> remove_stale_temp_files(const std::filesystem::path& folder);

// remove_stale_temp_files once per folder per process: the writer calls it before its first
// temporary file in a folder, so a batch of thousands of outputs scans its folder once.
void remove_stale_temp_files_once(const std::filesystem::path& folder);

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
