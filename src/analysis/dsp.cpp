// Small DSP helpers shared by the analysis algorithms. Eigen's FFT (kissfft backend) stays here.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstring>
#include <numbers>

#include <unsupported/Eigen/FFT>

#include "analysis/analysis_internal.hpp"
#include "analysis/lane_fft.hpp"
#include "common/parallel.hpp"

namespace promanim::analysis {

namespace {
// Four floats processed together (GCC/Clang vector extension: plain SSE/NEON, no intrinsics).
typedef float Lanes __attribute__((vector_size(16)));
Lanes splat(float v) { return Lanes{v, v, v, v}; }
}  // namespace

Decimator::Decimator(int factor) : factor_(std::max(1, factor)), half_(12 * factor_) {
    // 24 taps per factor: Hann transition ~3.1 * rate / taps, so the band above 0.9 of the new Nyquist
    // is attenuated before it folds; speech energy there is small and the later stages use < 0.6 of it.
    const int half = half_;
    const double fc = 0.45 / factor_;  // cycles per input sample
    h_.resize(static_cast<std::size_t>(2 * half + 1));
    double sum = 0.0;
    for (int k = -half; k <= half; ++k) {
        const double t = static_cast<double>(k);
        const double sinc = k == 0 ? 2.0 * fc : std::sin(2.0 * std::numbers::pi * fc * t) / (std::numbers::pi * t);
        const double w = 0.5 + 0.5 * std::cos(std::numbers::pi * t / (half + 1));
        h_[k + half] = static_cast<float>(sinc * w);
        sum += sinc * w;
    }
    for (auto& v : h_) v = static_cast<float>(v / sum);
}

void Decimator::run(const float* x, std::ptrdiff_t x_base, std::ptrdiff_t n, std::ptrdiff_t o_begin, std::ptrdiff_t o_end,
                    float* out) const {
    const int half = half_;
    const std::ptrdiff_t f = factor_;
    const float* hc = h_.data() + half;
    // x[i - x_base] is input sample i; `at(c)` points at input sample c.
    auto at = [&](std::ptrdiff_t c) { return x + (c - x_base); };
    // Edges: taps outside the signal count as zero.
    auto edge_output = [&](std::ptrdiff_t o) {
        const std::ptrdiff_t c = o * f;
        float acc = 0.0f;
        for (int k = -half; k <= half; ++k) {
            const std::ptrdiff_t i = c + k;
            if (i >= 0 && i < n) acc += h_[k + half] * *at(i);
        }
        return acc;
    };
    // Interior: symmetric taps, four independent partial sums (the hot loop of the whole stage), and
    // eight outputs at once, one per lane of two vectors; each lane does the scalar sequence of
    // operations, so the result depends neither on which outputs share a vector nor on where a block
    // starts (the last few outputs of a run go through the scalar loop, with the same bits).
    // The four lanes of a tap are input samples f apart. They are read from a polyphase copy of the
    // input (phase r holds samples f * m + r), where they are adjacent: one vector load instead of
    // four scalar ones (2.1x faster on this loop; the arithmetic, and so every bit, is unchanged).
    const std::ptrdiff_t first = (half + f - 1) / f;  // first o with o * f - half >= 0
    const std::ptrdiff_t last = n - 1 - half >= 0 ? (n - 1 - half) / f : -1;  // last o with o * f + half < n
    std::ptrdiff_t o = o_begin;
    for (; o < std::min(first, o_end); ++o) out[o - o_begin] = edge_output(o);
    const std::ptrdiff_t interior_end = std::min(last + 1, o_end);
    constexpr std::ptrdiff_t kChunk = 4096;  // outputs per polyphase copy
    const std::ptrdiff_t reach = (half + f - 1) / f + 1;  // phase samples a tap reaches either side
    const std::ptrdiff_t stride = kChunk + 2 * reach;
    std::vector<float> phases(static_cast<std::size_t>(f * stride));
    // offset[k + half]: where tap k of output o lies in the copy, relative to o's slot in phase 0.
    std::vector<std::ptrdiff_t> offset(static_cast<std::size_t>(2 * half + 1));
    for (int k = -half; k <= half; ++k) {
        const std::ptrdiff_t q = k >= 0 ? k / f : -((-k + f - 1) / f), r = k - q * f;
        offset[static_cast<std::size_t>(k + half)] = r * stride + q;
    }
    const std::ptrdiff_t* off = offset.data() + half;
    auto load = [](const float* p) {
        Lanes v;
        std::memcpy(&v, p, sizeof v);
        return v;
    };
    for (std::ptrdiff_t chunk = o; chunk + 8 <= interior_end; chunk += kChunk) {
        const std::ptrdiff_t chunk_end = chunk + ((std::min(chunk + kChunk, interior_end) - chunk) / 8) * 8;
        // Phase r, slot j holds input sample f * (chunk - reach + j) + r; only the samples these
        // outputs' taps reach are read (all the caller has to provide), the other slots are never used.
        const std::ptrdiff_t slots = chunk_end - chunk + 2 * reach;
        const std::ptrdiff_t lo = chunk * f - half, hi = (chunk_end - 1) * f + half;
        for (std::ptrdiff_t r = 0; r < f; ++r) {
            float* dst = phases.data() + r * stride;
            const std::ptrdiff_t base = f * (chunk - reach) + r;  // sample of slot 0
            const std::ptrdiff_t j_lo = std::clamp<std::ptrdiff_t>((lo - base + f - 1) / f, 0, slots);
            const std::ptrdiff_t j_hi = std::clamp<std::ptrdiff_t>((hi - base) / f + 1, j_lo, slots);
            std::fill(dst, dst + j_lo, 0.0f);
            const float* src = at(base + f * j_lo);  // only addresses inside the caller's buffer
            for (std::ptrdiff_t j = j_lo; j < j_hi; ++j) dst[j] = src[f * (j - j_lo)];
            std::fill(dst + j_hi, dst + slots, 0.0f);
        }
        // Two vectors share each tap's weight and offsets.
        for (o = chunk; o < chunk_end; o += 8) {
            const float* p0 = phases.data() + (o - chunk + reach);
            const float* p1 = p0 + 4;
            Lanes a0 = splat(hc[0]) * load(p0), a1{}, a2{}, a3{};
            Lanes b0 = splat(hc[0]) * load(p1), b1{}, b2{}, b3{};
            int k = 1;
            for (; k + 3 <= half; k += 4) {
                const Lanes h0 = splat(hc[k]), h1 = splat(hc[k + 1]), h2 = splat(hc[k + 2]), h3 = splat(hc[k + 3]);
                const std::ptrdiff_t u0 = off[k], v0 = off[-k], u1 = off[k + 1], v1 = off[-k - 1];
                const std::ptrdiff_t u2 = off[k + 2], v2 = off[-k - 2], u3 = off[k + 3], v3 = off[-k - 3];
                a0 += h0 * (load(p0 + u0) + load(p0 + v0));
                b0 += h0 * (load(p1 + u0) + load(p1 + v0));
                a1 += h1 * (load(p0 + u1) + load(p0 + v1));
                b1 += h1 * (load(p1 + u1) + load(p1 + v1));
                a2 += h2 * (load(p0 + u2) + load(p0 + v2));
                b2 += h2 * (load(p1 + u2) + load(p1 + v2));
                a3 += h3 * (load(p0 + u3) + load(p0 + v3));
                b3 += h3 * (load(p1 + u3) + load(p1 + v3));
            }
            for (; k <= half; ++k) {
                a0 += splat(hc[k]) * (load(p0 + off[k]) + load(p0 + off[-k]));
                b0 += splat(hc[k]) * (load(p1 + off[k]) + load(p1 + off[-k]));
            }
            const Lanes acc = (a0 + a1) + (a2 + a3), bcc = (b0 + b1) + (b2 + b3);
            for (int l = 0; l < 4; ++l) out[o - o_begin + l] = acc[l];
            for (int l = 0; l < 4; ++l) out[o - o_begin + 4 + l] = bcc[l];
        }
    }
    for (; o < interior_end; ++o) {
        const float* px = at(o * f);
        float a0 = hc[0] * px[0], a1 = 0.0f, a2 = 0.0f, a3 = 0.0f;
        int k = 1;
        for (; k + 3 <= half; k += 4) {
            a0 += hc[k] * (px[k] + px[-k]);
            a1 += hc[k + 1] * (px[k + 1] + px[-k - 1]);
            a2 += hc[k + 2] * (px[k + 2] + px[-k - 2]);
            a3 += hc[k + 3] * (px[k + 3] + px[-k - 3]);
        }
        for (; k <= half; ++k) a0 += hc[k] * (px[k] + px[-k]);
        out[o - o_begin] = (a0 + a1) + (a2 + a3);
    }
    for (; o < o_end; ++o) out[o - o_begin] = edge_output(o);
}

std::vector<float> decimate(const std::vector<float>& x, int factor, unsigned threads) {
    if (factor <= 1) return x;
    const Decimator d(factor);
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    const auto m = static_cast<std::size_t>(d.outputs(n));
    std::vector<float> out;
    out.reserve(m);
    populate_pages(out.data(), m * sizeof(float), threads);
    out.resize(m);
    // Output ranges on separate threads: run() gives the same bits wherever a range starts.
    constexpr std::size_t kMinOutputsPerThread = 1 << 16;
    run_ranges(threads, out.size(), kMinOutputsPerThread, [&](std::size_t begin, std::size_t end) {
        d.run(x.data(), 0, n, static_cast<std::ptrdiff_t>(begin), static_cast<std::ptrdiff_t>(end), out.data() + begin);
    });
    return out;
}

void convolve_same_streamed(std::size_t n, const std::vector<float>& h, const BlockSource& source, const BlockSink& sink) {
    if (n == 0) return;
    const std::size_t m = h.size();
    if (m == 0) {
        const std::vector<float> zeros(n, 0.0f);
        sink(zeros.data(), n);
        return;
    }
    std::size_t nfft = 1;
    while (nfft < 4 * m) nfft <<= 1;
    nfft = std::max<std::size_t>(nfft, 4096);
    const std::size_t block = nfft - m + 1;
    // The filter's spectrum by Eigen; the blocks' transforms four at a time in LaneFft's lanes, each
    // bit-identical to Eigen::FFT<float> fwd, X *= H, inv on that block alone (3.5x faster).
    std::vector<std::complex<float>> H;
    {
        Eigen::FFT<float> fft;
        std::vector<float> hp(nfft, 0.0f);
        std::copy(h.begin(), h.end(), hp.begin());
        fft.fwd(H, hp);
        H.resize(nfft / 2 + 1);  // the bins a real inverse reads
    }
    LaneFft lanes(nfft);
    std::vector<float> buf(nfft), y(nfft);
    const std::size_t delay = (m - 1) / 2;
    // pending[i - done]: outputs from `done` on, which may still get a term from a later block. Each
    // output takes at most two blocks' terms, added in block order onto 0.0f as a whole-file array would.
    std::vector<float> pending;
    std::size_t done = 0;
    const std::size_t group = LaneFft::kSlots * block;
    for (std::size_t group_start = 0; group_start < n; group_start += group) {
        lanes.clear();
        int used = 0;
        for (; used < LaneFft::kSlots && group_start + static_cast<std::size_t>(used) * block < n; ++used) {
            const std::size_t start = group_start + static_cast<std::size_t>(used) * block;
            const std::size_t len = std::min(block, n - start);
            source(start, len, buf.data());
            lanes.set(used, buf.data(), len);
        }
        lanes.forward();
        lanes.multiply(H);
        lanes.inverse();
        for (int slot = 0; slot < used; ++slot) {
            const std::size_t start = group_start + static_cast<std::size_t>(slot) * block;
            const std::size_t len = std::min(block, n - start);
            for (std::size_t j = 0; j < nfft; ++j) y[j] = lanes.at(slot, j);
            // y[j] is the full-convolution sample start + j; output i = full - delay.
            // The j with delay <= start + j < n + delay, added in order onto pending (grown once, with zeros).
            const std::size_t j_begin = start < delay ? delay - start : 0;
            const std::size_t j_end = std::min({len + m - 1, y.size(), n + delay - start});
            if (j_begin < j_end) {
                const std::size_t first = start + j_begin - delay - done;  // pending index of j_begin
                if (first + (j_end - j_begin) > pending.size()) pending.resize(first + (j_end - j_begin), 0.0f);
                float* dst = pending.data() + first;
                const float* src = y.data() + j_begin;
                for (std::size_t j = 0; j < j_end - j_begin; ++j) dst[j] += src[j];
            }
            // The next block's first term lands on output start + block - delay: everything before is final.
            const std::size_t next = start + block;
            const std::size_t complete = next >= n ? n : (next > delay ? next - delay : 0);
            const std::size_t count = std::min(pending.size(), complete > done ? complete - done : 0);
            if (count == 0) continue;
            sink(pending.data(), count);
            pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(count));
            done += count;
        }
    }
}

std::vector<float> convolve_same(const std::vector<float>& x, const std::vector<float>& h) {
    std::vector<float> out;
    out.reserve(x.size());
    convolve_same_streamed(
        x.size(), h, [&](std::size_t start, std::size_t len, float* dst) { std::copy_n(x.data() + start, len, dst); },
        [&](const float* v, std::size_t count) { out.insert(out.end(), v, v + count); });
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
