#include "common/test_hooks.hpp"

#include <signal.h>

#include <cstdlib>
#include <cstring>

namespace promanim {

void test_stop_point(const char* point) noexcept {
    const char* list = std::getenv("PROMANIM_TEST_STOP_AT");
    if (list == nullptr || *list == '\0') return;
    const std::size_t length = std::strlen(point);
    for (const char* p = list; *p != '\0';) {
        const char* comma = std::strchr(p, ',');
        const std::size_t n = comma ? static_cast<std::size_t>(comma - p) : std::strlen(p);
        if (n == length && std::strncmp(p, point, n) == 0) {
            ::raise(SIGSTOP);
            return;
        }
        if (!comma) break;
        p = comma + 1;
    }
}

}  // namespace promanim
