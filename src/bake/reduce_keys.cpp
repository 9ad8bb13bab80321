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
#include <functional>

#include <glm/gtc/quaternion.hpp>

#include "common/parallel.hpp"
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

    glm::quat rotation(std::size_t i) const { return glm::quat(at(i)[3], at(i)[0], at(i)[1], at(i)[2]); }

    // glm::slerp(qa, qb, u) for many u between the same two keys: the same operations in the same order
    // (so the same floats), with the arc's acos and sine taken once per span instead of once per key.
    struct SpanSlerp {
        glm::quat x, z;
        bool linear = false;
        float angle = 0.0f, sin_angle = 1.0f;
        SpanSlerp(const glm::quat& qa, const glm::quat& qb) : x(qa), z(qb) {
            float cos_theta = glm::dot(qa, qb);
            if (cos_theta < 0.0f) {
                z = -qb;
                cos_theta = -cos_theta;
            }
            linear = cos_theta > 1.0f - glm::epsilon<float>();
            if (!linear) {
                angle = glm::acos(cos_theta);
                sin_angle = glm::sin(angle);
            }
        }
        glm::quat at(float a) const {
            if (linear) return glm::quat(glm::mix(x.w, z.w, a), glm::mix(x.x, z.x, a), glm::mix(x.y, z.y, a), glm::mix(x.z, z.z, a));
            return (glm::sin((1.0f - a) * angle) * x + glm::sin(a * angle) * z) / sin_angle;
        }
    };

    double u_of(std::size_t a, std::size_t b, std::size_t i) const {
        return static_cast<double>(t_.frames[i] - t_.frames[a]) / (t_.frames[b] - t_.frames[a]);
    }

    // Error at key i when it is interpolated between kept keys a and b (not rotations: see worst_key).
    double error(std::size_t a, std::size_t b, std::size_t i) const {
        const double u = u_of(a, b, i);
        double worst = 0.0, sum = 0.0;
        for (std::size_t k = 0; k < c_; ++k) {
            const double v = at(a)[k] + (at(b)[k] - at(a)[k]) * u;
            const double e = v - at(i)[k];
            worst = std::max(worst, std::abs(e));
            sum += e * e;
        }
        return t_.path == TrackPath::Weights ? worst : std::sqrt(sum);
    }

    // The key between a and b (exclusive) that interpolates worst, and its error. For rotations the
    // error is the slerp angle, 2 acos |q . qi|, which falls as the dot product rises: the worst key is
    // the one of least dot product (the first of equal ones, as with the angles), and the acos is taken
    // once, for it (it was a tenth of a humanoid's whole run, once per key and pass).
    std::pair<std::size_t, double> worst_key(std::size_t a, std::size_t b) const {
        std::size_t worst_i = a;
        if (t_.path == TrackPath::Rotation) {
            const SpanSlerp arc(rotation(a), rotation(b));
            double least = 2.0;
            for (std::size_t i = a + 1; i < b; ++i) {
                const glm::quat q = arc.at(static_cast<float>(u_of(a, b, i)));
                const double d = std::min(1.0, std::abs(static_cast<double>(glm::dot(q, rotation(i)))));
                if (d < least) {
                    least = d;
                    worst_i = i;
                }
            }
            return {worst_i, glm::degrees(2.0 * std::acos(least))};
        }
        double worst = -1.0;
        for (std::size_t i = a + 1; i < b; ++i) {
            const double e = error(a, b, i);
            if (e > worst) {
                worst = e;
                worst_i = i;
            }
        }
        return {worst_i, worst};
    }

    // An explicit stack instead of recursion: a long monotonic ramp must not exhaust the call stack.
    void refine(std::size_t first, std::size_t last, std::vector<std::size_t>& kept) const {
        std::vector<std::pair<std::size_t, std::size_t>> spans{{first, last}};
        while (!spans.empty()) {
            const auto [a, b] = spans.back();
            spans.pop_back();
            if (b <= a + 1) continue;
            const auto [worst_i, worst] = worst_key(a, b);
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

ReduceStats reduce_keys(Tracks& tracks, const ReduceParams& params, unsigned threads) {
    std::vector<std::function<void()>> jobs;
    jobs.reserve(tracks.tracks.size());
    for (Track& track : tracks.tracks) jobs.emplace_back([&track, &params] {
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
    });
    ReduceStats stats;
    for (const Track& track : tracks.tracks) stats.keys_before += track.frames.size();
    run_tasks(threads, jobs);
    for (const Track& track : tracks.tracks) stats.keys_after += track.frames.size();
    return stats;
}

}  // namespace promanim
