// Curves the lip-sync sources share: the jaw's zero-phase smoothing and the lips shutting on closures.
// Internal to the schedule stage (src/schedule/lipsync.cpp, lipsync_phones.cpp).
#pragma once

#include <utility>
#include <vector>

#include "promanim/analysis.hpp"

namespace promanim {

// Zero-phase Gaussian smoothing of a per-frame curve (sigma in frames; below half a frame: unchanged),
// renormalised at the edges instead of padded.
std::vector<float> gaussian_smooth(const std::vector<float>& x, double sigma_frames);

// Shuts the jaw curve `open` (sampled like `jaw`) on each (close, release) pair in seconds: fully shut
// from close to release, ramping in over close_s before and out over release_s after.
void shut_on_closures(std::vector<float>& open, const Contour& jaw,
                      const std::vector<std::pair<double, double>>& closures, double close_s, double release_s);

}  // namespace promanim
