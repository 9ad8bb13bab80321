// Fuzzes the profile parser on raw text: parse_profile must return a range-checked Profile or throw
// promanim::Error naming the JSON path; it never reads a file.
#include <cstdint>
#include <string>

#include "promanim/error.hpp"
#include "promanim/profile.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        (void)promanim::parse_profile(text, "fuzz.json");
    } catch (const promanim::Error&) {
    }
    return 0;
}
