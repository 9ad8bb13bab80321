// Text helpers of the review page, shared by its lane drawing and its player parts.
#pragma once

#include <array>
#include <charconv>
#include <cmath>
#include <string>

namespace promanim::report_page {

// Locale-independent fixed-point text (DESIGN "Number formatting must not depend on the locale").
inline std::string num(double v, int decimals = 1) {
    if (!std::isfinite(v)) v = 0.0;
    if (std::fabs(v) < 0.5 * std::pow(10.0, -decimals)) v = 0.0;  // no "-0.0"
    std::array<char, 64> buf{};
    const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed, decimals);
    return std::string(buf.data(), r.ptr);
}

// Escaped for HTML text and attribute values.
inline std::string esc(const std::string& s) {
    std::string out;
    out.reserve(s.size());
    for (char c : s) {
        switch (c) {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '"': out += "&quot;"; break;
        case '\'': out += "&#39;"; break;
        default: out.push_back(c);
        }
    }
    return out;
}

}  // namespace promanim::report_page
