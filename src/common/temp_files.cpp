#include "common/temp_files.hpp"

#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <mutex>
#include <optional>
#include <set>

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

namespace {

std::string sanitised_host() {
    char name[256] = {};
    if (::gethostname(name, sizeof name - 1) != 0 || name[0] == '\0') return "host";
    std::string host;
    // '-' separates the fields of the name, so it becomes '_'; at most 32 characters keep the name
    // well under NAME_MAX for long output names.
    for (const char* c = name; *c != '\0' && host.size() < 32; ++c)
        host.push_back(std::isalnum(static_cast<unsigned char>(*c)) || *c == '.' ? *c : '_');
    return host;
}

std::string boot_id() {
    std::ifstream in("/proc/sys/kernel/random/boot_id");
    std::string id;
    std::getline(in, id);
    std::string hex;
    for (const char c : id)
        if (std::isxdigit(static_cast<unsigned char>(c)) && hex.size() < 8) hex.push_back(c);
    return hex.size() == 8 ? hex : "00000000";
}

struct Owner {
    std::string host, boot;
    long pid = -1;
};

// This process as an owner: host and boot read once, the pid each time (a forked child is another owner).
Owner this_process() {
    static const std::string host = sanitised_host(), boot = boot_id();
    return {host, boot, static_cast<long>(::getpid())};
}

// Parses ".NAME.promanim-HOST-BOOT-PID-XXXXXX" (or an earlier version's ".NAME.promanim-XXXXXX").
// Returns false for names that are not promanim temporary files at all.
bool parse_temp_name(const std::string& name, std::optional<Owner>& owner) {
    const std::string marker = ".promanim-";
    const std::size_t at = name.rfind(marker);
    if (name.empty() || name[0] != '.' || at == std::string::npos || at == 0) return false;
    const std::string tail = name.substr(at + marker.size());
    auto is_random = [](const std::string& x) {
        if (x.size() != 6) return false;
        for (const char c : x)
            if (!std::isalnum(static_cast<unsigned char>(c))) return false;
        return true;
    };
    owner.reset();
    if (is_random(tail)) return true;  // an earlier version's name: no owner recorded
    // From the right: XXXXXX, PID, BOOT; the rest is the host.
    const std::size_t r = tail.rfind('-');
    if (r == std::string::npos || !is_random(tail.substr(r + 1))) return false;
    const std::size_t p = tail.rfind('-', r - 1);
    if (p == std::string::npos || p == 0) return false;
    const std::size_t b = tail.rfind('-', p - 1);
    if (b == std::string::npos || b == 0) return false;
    const std::string pid = tail.substr(p + 1, r - p - 1), boot = tail.substr(b + 1, p - b - 1);
    if (pid.empty() || pid.size() > 9 || boot.size() != 8) return false;
    for (const char c : pid)
        if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    Owner o;
    o.host = tail.substr(0, b);
    o.boot = boot;
    o.pid = std::stol(pid);
    owner = o;
    return true;
}

bool owner_is_gone(const std::optional<Owner>& owner, const struct stat& st) {
    const Owner self = this_process();
    if (owner && owner->host == self.host && owner->boot == self.boot) {
        // This host, this boot: the pid says it. A pid in use again (or ours) is not proof: wait.
        if (owner->pid == self.pid) return false;
        return ::kill(static_cast<pid_t>(owner->pid), 0) != 0 && errno == ESRCH;
    }
    if (owner && owner->host == self.host) return true;  // an earlier boot of this host ended its writer
    // Another host, or no owner recorded: the lock is free (checked by the caller) and it is old.
    return std::difftime(std::time(nullptr), st.st_mtime) > kForeignStaleSeconds;
}

}  // namespace

std::string temp_file_prefix(const std::filesystem::path& output) {
    const Owner self = this_process();
    return "." + output.filename().string() + ".promanim-" + self.host + "-" + self.boot + "-" + std::to_string(self.pid) + "-";
}

bool lock_temp_file(int fd) noexcept {
    struct flock lock {};
    lock.l_type = F_WRLCK;
    lock.l_whence = SEEK_SET;  // l_start = l_len = 0: the whole file
    return ::fcntl(fd, F_OFD_SETLK, &lock) == 0;
}

std::vector<std::string> remove_stale_temp_files(const std::filesystem::path& folder) {
    std::vector<std::string> removed;
    std::error_code ec;
    const std::filesystem::path dir = folder.empty() ? std::filesystem::path(".") : folder;
    // Names first, then the checks: unlinking while iterating a directory may skip or repeat entries.
    std::vector<std::pair<std::string, std::optional<Owner>>> candidates;
    for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        std::optional<Owner> owner;
        std::string name = it->path().filename().string();
        if (parse_temp_name(name, owner)) candidates.emplace_back(std::move(name), std::move(owner));
    }
    for (const auto& [name, owner] : candidates) {
        const std::filesystem::path path = dir / name;
        const int fd = ::open(path.c_str(), O_RDWR | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
        if (fd < 0) continue;
        struct stat st {};
        // Holding the lock while deciding and unlinking: a live writer holds it, so it cannot be
        // taken from under one; the name must still be the inode we locked.
        if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && lock_temp_file(fd) && owner_is_gone(owner, st)) {
            struct stat now {};
            if (::lstat(path.c_str(), &now) == 0 && now.st_dev == st.st_dev && now.st_ino == st.st_ino &&
                ::unlink(path.c_str()) == 0)
                removed.push_back(name);
        }
        ::close(fd);
    }
    return removed;
}

void remove_stale_temp_files_once(const std::filesystem::path& folder) {
    static std::mutex mutex;
    static std::set<std::string> done;
    std::error_code ec;
    const std::string key = std::filesystem::weakly_canonical(folder.empty() ? "." : folder, ec).string();
    {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!done.insert(key).second) return;
    }
    (void)remove_stale_temp_files(folder);
}

InterruptBlocker::InterruptBlocker() noexcept {
    const sigset_t set = interrupt_set();
    ::pthread_sigmask(SIG_BLOCK, &set, &saved_);
}

InterruptBlocker::~InterruptBlocker() { ::pthread_sigmask(SIG_SETMASK, &saved_, nullptr); }

}  // namespace promanim
