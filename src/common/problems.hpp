// Collects invariant violations as locale-independent lines (the validate() functions of each stage).
#pragma once

#include <locale>
#include <sstream>
#include <string>
#include <vector>

namespace promanim {

class Problems {
public:
    template <typename... Parts>
    void add(Parts&&... parts) {
        std::ostringstream out;
        out.imbue(std::locale::classic());
        (out << ... << parts);
        lines_.push_back(out.str());
    }
    std::vector<std::string> take() { return std::move(lines_); }

private:
    std::vector<std::string> lines_;
};

}  // namespace promanim
