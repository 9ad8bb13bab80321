#include "schedule/mouth_curves.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace promanim {

std::vector<float> gaussian_smooth(const std::vector<float>& x, double sigma_frames) {
    if (sigma_frames < 0.5 || x.size() < 2) return x;
    const auto radius = static_cast<std::ptrdiff_t>(std::ceil(3.0 * sigma_frames));
    std::vector<double> kernel(static_cast<std::size_t>(2 * radius + 1));
    for (std::ptrdiff_t k = -radius; k <= radius; ++k)
        kernel[static_cast<std::size_t>(k + radius)] = std::exp(-0.5 * static_cast<double>(k * k) / (sigma_frames * sigma_frames));
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    std::vector<float> y(x.size());
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        // Renormalise at the edges instead of padding: padding with zeros would pull the first and
        // last frames towards closed, padding with copies would invent sound.
        double sum = 0.0, weight = 0.0;
        for (std::ptrdiff_t k = std::max(-radius, -i); k <= std::min(radius, n - 1 - i); ++k) {
            const double w = kernel[static_cast<std::size_t>(k + radius)];
            sum += w * x[static_cast<std::size_t>(i + k)];
            weight += w;
        }
        y[static_cast<std::size_t>(i)] = static_cast<float>(sum / weight);
    }
    return y;
}

void shut_on_closures(std::vector<float>& open, const Contour& jaw,
                      const std::vector<std::pair<double, double>>& closures, double close_s, double release_s) {
    const std::size_t n = open.size();
    for (const auto& [close, release] : closures) {
        const auto first = static_cast<std::size_t>(std::max(0.0, std::floor((close - close_s - jaw.start_s) / jaw.step_s)));
        for (std::size_t i = first; i < n; ++i) {
            const double t = jaw.time_at(i);
            if (t > release + release_s) break;
            double gain = 0.0;
            if (t < close) gain = close_s > 0.0 ? (close - t) / close_s : 1.0;
            else if (t > release) gain = release_s > 0.0 ? (t - release) / release_s : 1.0;
            open[i] = static_cast<float>(open[i] * std::clamp(gain, 0.0, 1.0));
        }
    }
}

}  // namespace promanim
