// Key reduction that keeps peaks (the paper's section 5.4 future work: "reduce the number of keyed
// frames without missing signal peaks, as would occur with a simple linear frame skip").
//   1. Anchors: the first and last key and every key where any component's slope changes sign
//      (maxima, minima, and both ends of plateaus) are always kept.
//   2. Between two anchors, the key with the largest interpolation error is kept while that error
//      exceeds the channel's tolerance (Douglas-Peucker on the time axis), so the reduced curve is
//      within tolerance of the baked one at every frame.
// The error is measured the way glTF interpolates: slerp angle for rotations, distance for
// translation and scale, largest component difference for morph weights.
#include <algorithm>
#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "promanim/bake.hpp"

namespace promanim {

namespace {

int slope_sign(float a, float b) { return (b > a) - (b < a); }

class Reducer {
public:
    Reducer(const Track& track, double tolerance) : t_(track), tol_(tolerance), c_(track.components) {}

    std::vector<std::size_t> keep() {
        const std::size_t n = t_.frames.size();
        std::vector<std::size_t> anchors{0};
        for (std::size_t i = 1; i + 1 < n; ++i)
            if (is_turning_point(i)) anchors.push_back(i);
        if (n > 1) anchors.push_back(n - 1);
        std::vector<std::size_t> kept;
        for (std::size_t a = 0; a + 1 < anchors.size(); ++a) {
            kept.push_back(anchors[a]);
            refine(anchors[a], anchors[a + 1], kept);
        }
        kept.push_back(anchors.back());
        std::sort(kept.begin(), kept.end());
        kept.erase(std::unique(kept.begin(), kept.end()), kept.end());
        return kept;
    }

private:
    const float* at(std::size_t i) const { return &t_.values[i * c_]; }

    bool is_turning_point(std::size_t i) const {
        for (std::size_t k = 0; k < c_; ++k)
            if (slope_sign(at(i - 1)[k], at(i)[k]) != slope_sign(at(i)[k], at(i + 1)[k])) return true;
        return false;
    }

    // Error at key i when it is interpolated between kept keys a and b.
    double error(std::size_t a, std::size_t b, std::size_t i) const {
        const double u = static_cast<double>(t_.frames[i] - t_.frames[a]) / (t_.frames[b] - t_.frames[a]);
        if (t_.path == TrackPath::Rotation) {
            const glm::quat qa(at(a)[3], at(a)[0], at(a)[1], at(a)[2]);
            const glm::quat qb(at(b)[3], at(b)[0], at(b)[1], at(b)[2]);
            const glm::quat qi(at(i)[3], at(i)[0], at(i)[1], at(i)[2]);
            const glm::quat q = glm::slerp(qa, qb, static_cast<float>(u));
            const double d = std::min(1.0, std::abs(static_cast<double>(glm::dot(q, qi))));
            return glm::degrees(2.0 * std::acos(d));
        }
        double worst = 0.0, sum = 0.0;
        for (std::size_t k = 0; k < c_; ++k) {
            const double v = at(a)[k] + (at(b)[k] - at(a)[k]) * u;
            const double e = v - at(i)[k];
            worst = std::max(worst, std::abs(e));
            sum += e * e;
        }
        return t_.path == TrackPath::Weights ? worst : std::sqrt(sum);
    }

    // An explicit stack instead of recursion: a long monotonic ramp must not exhaust the call stack.
    void refine(std::size_t first, std::size_t last, std::vector<std::size_t>& kept) const {
        std::vector<std::pair<std::size_t, std::size_t>> spans{{first, last}};
        while (!spans.empty()) {
            const auto [a, b] = spans.back();
            spans.pop_back();
            if (b <= a + 1) continue;
            std::size_t worst_i = a;
            double worst = -1.0;
            for (std::size_t i = a + 1; i < b; ++i) {
                const double e = error(a, b, i);
                if (e > worst) {
                    worst = e;
                    worst_i = i;
                }
            }
            if (worst <= tol_) continue;
            kept.push_back(worst_i);
            spans.emplace_back(a, worst_i);
            spans.emplace_back(worst_i, b);
        }
    }

    const Track& t_;
    double tol_;
    std::size_t c_;
};

double tolerance_for(const Track& track, const ReduceParams& p) {
    switch (track.path) {
    case TrackPath::Rotation: return p.rotation_tolerance_deg;
    case TrackPath::Translation:
    case TrackPath::Scale: return p.translation_tolerance;
    case TrackPath::Weights: return p.weight_tolerance;
    }
    return 0.0;
}

}  // namespace

ReduceStats reduce_keys(Tracks& tracks, const ReduceParams& params) {
    ReduceStats stats;
    for (Track& track : tracks.tracks) {
        stats.keys_before += track.frames.size();
        const std::vector<std::size_t> kept = Reducer(track, tolerance_for(track, params)).keep();
        std::vector<std::int32_t> frames;
        std::vector<float> values;
        frames.reserve(kept.size());
        values.reserve(kept.size() * track.components);
        for (std::size_t i : kept) {
            frames.push_back(track.frames[i]);
            values.insert(values.end(), track.values.begin() + static_cast<std::ptrdiff_t>(i * track.components),
                          track.values.begin() + static_cast<std::ptrdiff_t>((i + 1) * track.components));
        }
        track.frames = std::move(frames);
        track.values = std::move(values);
        stats.keys_after += track.frames.size();
    }
    return stats;
}

}  // namespace promanim
