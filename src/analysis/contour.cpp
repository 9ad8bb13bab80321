#include <cmath>

#include "promanim/analysis.hpp"

namespace promanim {

float Contour::sample(double t) const {
    if (values.empty()) return 0.0f;
    const double x = (t - start_s) / step_s;
    if (x <= 0.0) return values.front();
    const double last = static_cast<double>(values.size() - 1);
    if (x >= last) return values.back();
    const auto i = static_cast<std::size_t>(std::floor(x));
    const auto f = static_cast<float>(x - static_cast<double>(i));
    return values[i] + (values[i + 1] - values[i]) * f;
}

}  // namespace promanim
