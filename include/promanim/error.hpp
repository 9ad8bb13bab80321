// The one error type of promanim's library code, and the exit codes the CLI maps it to.
#pragma once

#include <stdexcept>
#include <string>

namespace promanim {

// What went wrong, from the user's point of view. Each kind has its own documented exit code
// (README "Exit codes") so shell loops and CI can tell a bad rig from a full disk.
enum class ErrorKind {
    Usage,     // bad command line
    Audio,     // audio file missing, unreadable or not audio
    Rig,       // glTF/GLB/VRM missing, unreadable, invalid or unsafe
    Profile,   // profile missing, not JSON, unknown key, wrong type, out of range, names what the rig lacks
    Output,    // output cannot be written (folder missing, read-only, disk full, equals an input)
    Dependency,  // an optional run-time component is not installed (pocketsphinx's models for --lipsync phonetic)
    Internal,  // a bug in promanim: an invariant of its own data did not hold
};

// Exit codes, stable and documented. 1 is left to "some jobs failed" in batch mode; CLI11's own
// 100-127 range never reaches the user (main maps parse errors to Usage).
constexpr int exit_code(ErrorKind kind) {
    switch (kind) {
    case ErrorKind::Usage: return 2;
    case ErrorKind::Audio: return 3;
    case ErrorKind::Rig: return 4;
    case ErrorKind::Profile: return 5;
    case ErrorKind::Output: return 6;
    case ErrorKind::Dependency: return 7;
    case ErrorKind::Internal: return 70;  // EX_SOFTWARE from sysexits.h
    }
    return 70;
}

const char* to_string(ErrorKind kind);

// Carries a kind and a message that names the file, JSON path or node and what would fix it.
// Layers add context with std::throw_with_nested; main prints the whole chain.
class Error : public std::runtime_error {
public:
    Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
    ErrorKind kind() const noexcept { return kind_; }

private:
    ErrorKind kind_;
};

}  // namespace promanim
