// FFT A/B (issue 15): the analysis's two FFT jobs done by the hand-written four-lane kissfft (LaneFft)
// and by FFTW 3 (single precision, many transforms per plan, FFTW_ESTIMATE plans, no wisdom), with and
// without FFTW's SIMD codelets (FFTW_NO_SIMD). The variants run alternately, REPS rounds; each prints
// the median time per transform (forward, the spectral step, inverse) and its ratio to LaneFft, then
// how many output values of four transforms differ in their bits between LaneFft, FFTW with SIMD and
// FFTW without (the SIMD codelets FFTW picks depend on the CPU, so bits that differ between the two
// FFTW paths would differ between machines of a farm).
//   pitch: nfft 512, forward, |X|^2, inverse (the pitch tracker's autocorrelations at 8 kHz)
//   band:  nfft 4096, forward, X H, inverse (the vowel band's overlap-add blocks at 4 kHz)
// usage: promanim_fft_bench [--reps N] [--transforms N]
#include <fftw3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "analysis/lane_fft.hpp"

namespace {

using promanim::analysis::LaneFft;
using Clock = std::chrono::steady_clock;

// One FFTW job: `batch` real signals of nfft each, r2c, a spectral step, c2r.
class FftwBatch {
public:
    FftwBatch(int nfft, int batch, unsigned flags) : nfft_(nfft), batch_(batch), bins_(nfft / 2 + 1) {
        in_ = fftwf_alloc_real(static_cast<std::size_t>(nfft) * static_cast<std::size_t>(batch));
        spec_ = fftwf_alloc_complex(static_cast<std::size_t>(bins_) * static_cast<std::size_t>(batch));
        out_ = fftwf_alloc_real(static_cast<std::size_t>(nfft) * static_cast<std::size_t>(batch));
        fwd_ = fftwf_plan_many_dft_r2c(1, &nfft_, batch, in_, nullptr, 1, nfft, spec_, nullptr, 1, bins_, flags);
        inv_ = fftwf_plan_many_dft_c2r(1, &nfft_, batch, spec_, nullptr, 1, bins_, out_, nullptr, 1, nfft, flags);
        if (fwd_ == nullptr || inv_ == nullptr) {
            std::fprintf(stderr, "fftw: no plan\n");
            std::exit(1);
        }
        std::memset(in_, 0, sizeof(float) * static_cast<std::size_t>(nfft) * static_cast<std::size_t>(batch));
    }
    ~FftwBatch() {
        fftwf_destroy_plan(fwd_);
        fftwf_destroy_plan(inv_);
        fftwf_free(in_);
        fftwf_free(spec_);
        fftwf_free(out_);
    }
    FftwBatch(const FftwBatch&) = delete;
    FftwBatch& operator=(const FftwBatch&) = delete;
    float* signal(int slot) { return in_ + static_cast<std::ptrdiff_t>(slot) * nfft_; }
    const float* result(int slot) const { return out_ + static_cast<std::ptrdiff_t>(slot) * nfft_; }
    fftwf_complex* spectrum(int slot) { return spec_ + static_cast<std::ptrdiff_t>(slot) * bins_; }
    int batch() const { return batch_; }
    int bins() const { return bins_; }
    void forward() { fftwf_execute(fwd_); }
    void inverse() { fftwf_execute(inv_); }

private:
    int nfft_, batch_, bins_;
    float *in_, *out_;
    fftwf_complex* spec_;
    fftwf_plan fwd_, inv_;
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    int reps = 7, transforms = 40000;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--reps" && i + 1 < argc) reps = std::max(1, std::atoi(argv[++i]));
        else if (a == "--transforms" && i + 1 < argc) transforms = std::max(64, std::atoi(argv[++i]));
        else {
            std::puts("usage: promanim_fft_bench [--reps N] [--transforms N]");
            return a == "-h" || a == "--help" ? 0 : 2;
        }
    }
    std::mt19937 rng(15);
    std::normal_distribution<float> noise(0.0f, 0.1f);

    for (const bool band : {false, true}) {
        const int nfft = band ? 4096 : 512;
        const int len = band ? 3936 : 320;  // a block / a pitch window
        std::vector<float> signal(static_cast<std::size_t>(len) * 64);
        for (float& v : signal) v = noise(rng);
        std::vector<std::complex<float>> h(static_cast<std::size_t>(nfft / 2 + 1));
        for (auto& c : h) c = {noise(rng), noise(rng)};
        float sink = 0.0f;  // keeps the results alive
        auto input = [&](int t) { return signal.data() + static_cast<std::size_t>(t % 64) * static_cast<std::size_t>(len); };

        struct Variant {
            std::string name;
            std::function<void()> run;
        };
        std::vector<Variant> variants;
        LaneFft lanes(static_cast<std::size_t>(nfft));
        variants.push_back({"LaneFft (4 lanes)", [&] {
                                for (int t = 0; t < transforms; t += LaneFft::kSlots) {
                                    lanes.clear();
                                    for (int s = 0; s < LaneFft::kSlots; ++s) lanes.set(s, input(t + s), static_cast<std::size_t>(len));
                                    lanes.forward();
                                    if (band) lanes.multiply(h);
                                    else lanes.square_magnitudes();
                                    lanes.inverse();
                                    for (int s = 0; s < LaneFft::kSlots; ++s) sink += lanes.at(s, 7);
                                }
                            }});
        std::vector<std::unique_ptr<FftwBatch>> plans;
        for (const unsigned simd_flag : {0u, unsigned{FFTW_NO_SIMD}})
            for (const int batch : {4, 16, 64}) {
                plans.push_back(std::make_unique<FftwBatch>(nfft, batch, FFTW_ESTIMATE | simd_flag));
                FftwBatch* f = plans.back().get();
                const float scale = 1.0f / static_cast<float>(nfft);
                variants.push_back({"FFTW " + std::string(simd_flag ? "no SIMD" : "SIMD") + ", " + std::to_string(batch) + " per plan", [&, f, scale] {
                                        for (int t = 0; t < transforms; t += f->batch()) {
                                            for (int s = 0; s < f->batch(); ++s) {
                                                std::copy_n(input(t + s), len, f->signal(s));
                                                std::fill(f->signal(s) + len, f->signal(s) + nfft, 0.0f);
                                            }
                                            f->forward();
                                            for (int s = 0; s < f->batch(); ++s) {
                                                fftwf_complex* x = f->spectrum(s);
                                                for (int k = 0; k < f->bins(); ++k) {
                                                    const float re = x[k][0], im = x[k][1];
                                                    if (band) {
                                                        const std::complex<float> y = std::complex<float>(re, im) * h[static_cast<std::size_t>(k)];
                                                        x[k][0] = y.real() * scale;
                                                        x[k][1] = y.imag() * scale;
                                                    } else {
                                                        x[k][0] = (re * re + im * im) * scale;
                                                        x[k][1] = 0.0f;
                                                    }
                                                }
                                            }
                                            f->inverse();
                                            for (int s = 0; s < f->batch(); ++s) sink += f->result(s)[7];
                                        }
                                    }});
            }
        std::vector<std::vector<double>> times(variants.size());
        for (int r = 0; r < reps; ++r)
            for (std::size_t v = 0; v < variants.size(); ++v) {
                const auto t0 = Clock::now();
                variants[v].run();
                times[v].push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / transforms);
            }
        std::printf("%s: nfft %d, %d transforms per round, %d rounds alternating (sink %g)\n",
                    band ? "band (fwd, X H, inv)" : "pitch (fwd, |X|^2, inv)", nfft, transforms, reps, static_cast<double>(sink));
        // Bits: the first four transforms through LaneFft, FFTW SIMD (4 per plan) and FFTW no SIMD (4 per plan).
        auto outputs = [&](std::size_t v) {
            const int saved = transforms;
            transforms = LaneFft::kSlots;
            std::vector<float> got;
            if (v == 0) {
                variants[0].run();
                for (int s = 0; s < LaneFft::kSlots; ++s)
                    for (int i = 0; i < nfft; ++i) got.push_back(lanes.at(s, static_cast<std::size_t>(i)));
            } else {
                FftwBatch* f = plans[v - 1].get();
                variants[v].run();
                for (int s = 0; s < LaneFft::kSlots; ++s) got.insert(got.end(), f->result(s), f->result(s) + nfft);
            }
            transforms = saved;
            return got;
        };
        auto differing = [](const std::vector<float>& a, const std::vector<float>& b) {
            std::size_t n = 0;
            float worst = 0.0f;
            for (std::size_t i = 0; i < a.size(); ++i)
                if (std::memcmp(&a[i], &b[i], sizeof(float)) != 0) {
                    ++n;
                    worst = std::max(worst, std::abs(a[i] - b[i]));
                }
            char text[96];
            std::snprintf(text, sizeof text, "%zu of %zu values differ in their bits (largest difference %.3g)", n, a.size(),
                          static_cast<double>(worst));
            return std::string(text);
        };
        const std::vector<float> lane_out = outputs(0), simd_out = outputs(1), scalar_out = outputs(4);
        const double base = median(times[0]);
        for (std::size_t v = 0; v < variants.size(); ++v)
            std::printf("  %-26s %8.3f us per transform  x%.2f of LaneFft\n", variants[v].name.c_str(), median(times[v]),
                        median(times[v]) / base);
        std::printf("  bits: FFTW SIMD vs no SIMD: %s\n", differing(simd_out, scalar_out).c_str());
        std::printf("  bits: LaneFft vs FFTW SIMD: %s\n", differing(lane_out, simd_out).c_str());
    }
    return 0;
}
