// Small DSP helpers shared by the analysis algorithms. Eigen's FFT (kissfft backend) stays here.
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include <unsupported/Eigen/FFT>

#include "analysis/analysis_internal.hpp"

namespace promanim::analysis {

namespace {
// Four floats processed together (GCC/Clang vector extension: plain SSE/NEON, no intrinsics).
typedef float Lanes __attribute__((vector_size(16)));
Lanes splat(float v) { return Lanes{v, v, v, v}; }
}  // namespace

std::vector<float> decimate(const std::vector<float>& x, int factor) {
    if (factor <= 1) return x;
    // 24 taps per factor: Hann transition ~3.1 * rate / taps, so the band above 0.9 of the new Nyquist
    // is attenuated before it folds; speech energy there is small and the later stages use < 0.6 of it.
    const int half = 12 * factor;
    const double fc = 0.45 / factor;  // cycles per input sample
    std::vector<float> h(2 * half + 1);
    double sum = 0.0;
    for (int k = -half; k <= half; ++k) {
        const double t = static_cast<double>(k);
        const double sinc = k == 0 ? 2.0 * fc : std::sin(2.0 * std::numbers::pi * fc * t) / (std::numbers::pi * t);
        const double w = 0.5 + 0.5 * std::cos(std::numbers::pi * t / (half + 1));
        h[k + half] = static_cast<float>(sinc * w);
        sum += sinc * w;
    }
    for (auto& v : h) v = static_cast<float>(v / sum);
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    std::vector<float> out(static_cast<std::size_t>((n + factor - 1) / factor));
    const auto outputs = static_cast<std::ptrdiff_t>(out.size());
    const float* hc = h.data() + half;
    // Edges: taps outside the signal count as zero.
    auto edge_output = [&](std::ptrdiff_t o) {
        const std::ptrdiff_t c = o * factor;
        float acc = 0.0f;
        for (int k = -half; k <= half; ++k) {
            const std::ptrdiff_t i = c + k;
            if (i >= 0 && i < n) acc += h[k + half] * x[i];
        }
        return acc;
    };
    // Interior: symmetric taps, four independent partial sums (the hot loop of the whole stage), and
    // four outputs at once, one per vector lane; each lane does the scalar sequence of operations, so
    // the result does not depend on which outputs share a vector.
    const std::ptrdiff_t first = (half + factor - 1) / factor;  // first o with o * factor - half >= 0
    const std::ptrdiff_t last = n - 1 - half >= 0 ? (n - 1 - half) / factor : -1;  // last o with o * factor + half < n
    std::ptrdiff_t o = 0;
    for (; o < std::min(first, outputs); ++o) out[o] = edge_output(o);
    const std::ptrdiff_t f = factor;
    auto lanes_at = [f](const float* p) { return Lanes{p[0], p[f], p[2 * f], p[3 * f]}; };
    for (; o + 3 <= last; o += 4) {
        const float* px = x.data() + o * factor;
        Lanes a0 = splat(hc[0]) * lanes_at(px), a1{}, a2{}, a3{};
        int k = 1;
        for (; k + 3 <= half; k += 4) {
            a0 += splat(hc[k]) * (lanes_at(px + k) + lanes_at(px - k));
            a1 += splat(hc[k + 1]) * (lanes_at(px + k + 1) + lanes_at(px - k - 1));
            a2 += splat(hc[k + 2]) * (lanes_at(px + k + 2) + lanes_at(px - k - 2));
            a3 += splat(hc[k + 3]) * (lanes_at(px + k + 3) + lanes_at(px - k - 3));
        }
        for (; k <= half; ++k) a0 += splat(hc[k]) * (lanes_at(px + k) + lanes_at(px - k));
        const Lanes acc = (a0 + a1) + (a2 + a3);
        for (int l = 0; l < 4; ++l) out[o + l] = acc[l];
    }
    for (; o <= last; ++o) {
        const float* px = x.data() + o * factor;
        float a0 = hc[0] * px[0], a1 = 0.0f, a2 = 0.0f, a3 = 0.0f;
        int k = 1;
        for (; k + 3 <= half; k += 4) {
            a0 += hc[k] * (px[k] + px[-k]);
            a1 += hc[k + 1] * (px[k + 1] + px[-k - 1]);
            a2 += hc[k + 2] * (px[k + 2] + px[-k - 2]);
            a3 += hc[k + 3] * (px[k + 3] + px[-k - 3]);
        }
        for (; k <= half; ++k) a0 += hc[k] * (px[k] + px[-k]);
        out[o] = (a0 + a1) + (a2 + a3);
    }
    for (; o < outputs; ++o) out[o] = edge_output(o);
    return out;
}

std::vector<float> convolve_same(const std::vector<float>& x, const std::vector<float>& h) {
    std::vector<float> out(x.size(), 0.0f);
    if (x.empty() || h.empty()) return out;
    const std::size_t m = h.size();
    std::size_t nfft = 1;
    while (nfft < 4 * m) nfft <<= 1;
    nfft = std::max<std::size_t>(nfft, 4096);
    const std::size_t block = nfft - m + 1;
    Eigen::FFT<float> fft;
    std::vector<float> hp(nfft, 0.0f);
    std::copy(h.begin(), h.end(), hp.begin());
    std::vector<std::complex<float>> H, X;
    fft.fwd(H, hp);
    std::vector<float> buf(nfft), y;
    const std::size_t delay = (m - 1) / 2;
    for (std::size_t start = 0; start < x.size(); start += block) {
        const std::size_t len = std::min(block, x.size() - start);
        std::fill(buf.begin(), buf.end(), 0.0f);
        std::copy(x.begin() + static_cast<std::ptrdiff_t>(start), x.begin() + static_cast<std::ptrdiff_t>(start + len), buf.begin());
        fft.fwd(X, buf);
        for (std::size_t k = 0; k < X.size(); ++k) X[k] *= H[k];
        fft.inv(y, X);
        // y[j] is the full-convolution sample start + j; out[i] = full[i + delay].
        for (std::size_t j = 0; j < len + m - 1 && j < y.size(); ++j) {
            const std::size_t full = start + j;
            if (full < delay) continue;
            const std::size_t i = full - delay;
            if (i >= out.size()) break;
            out[i] += y[j];
        }
    }
    return out;
}

double parabolic_offset(double a, double b, double c) {
    const double den = a - 2.0 * b + c;
    if (den >= 0.0) return 0.0;  // not a maximum
    return std::clamp(0.5 * (a - c) / den, -1.0, 1.0);
}

Spread spread_of(std::vector<double> v, bool robust) {
    Spread s;
    if (v.empty()) return s;
    if (robust) {
        auto median = [](std::vector<double>& a) {
            const std::size_t mid = a.size() / 2;
            std::nth_element(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(mid), a.end());
            double m = a[mid];
            if (a.size() % 2 == 0) m = 0.5 * (m + *std::max_element(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(mid)));
            return m;
        };
        s.centre = median(v);
        if (v.size() < 2) return s;
        std::vector<double> dev(v.size());
        for (std::size_t i = 0; i < v.size(); ++i) dev[i] = std::abs(v[i] - s.centre);
        s.deviation = 1.4826 * median(dev);
        if (s.deviation > 0.0) return s;
        // More than half the values tie: fall back to the SD so the rest can still stand out.
    }
    double sum = 0.0;
    for (double x : v) sum += x;
    const double mean = sum / static_cast<double>(v.size());
    if (!robust) s.centre = mean;
    if (v.size() < 2) return s;
    double ss = 0.0;
    for (double x : v) ss += (x - mean) * (x - mean);
    s.deviation = std::sqrt(ss / static_cast<double>(v.size() - 1));
    return s;
}

}  // namespace promanim::analysis
