#include "promanim/error.hpp"

namespace promanim {

const char* to_string(ErrorKind kind) {
    switch (kind) {
    case ErrorKind::Usage: return "usage";
    case ErrorKind::Audio: return "audio";
    case ErrorKind::Rig: return "rig";
    case ErrorKind::Profile: return "profile";
    case ErrorKind::Output: return "output";
    case ErrorKind::Dependency: return "dependency";
    case ErrorKind::Internal: return "internal";
    }
    return "internal";
}

}  // namespace promanim
