// LaneFft (lane_fft.hpp): Eigen's kissfft, four signals at a time.
// Kept over FFTW 3 (issue 15, bench/fft_bench.cpp, docs/performance.md): FFTW's SIMD codelets are up to a
// third faster on these jobs (0.68-0.98x LaneFft's time, two runs) but are chosen by the CPU they run on, and their
// results differ in the last bits from FFTW's own scalar path in ~87 % of values, so tags would depend
// on the machine of a farm; FFTW's scalar path (FFTW_NO_SIMD), the same everywhere, takes 1.9-3.2x
// LaneFft's time. These lanes are plain vector arithmetic without fused multiply-add: the same bits on
// every machine.
#include "analysis/lane_fft.hpp"

#include <algorithm>
#include <cmath>

namespace promanim::analysis {

LaneFft::LaneFft(std::size_t nfft) : nfft_(nfft), half_(nfft / 2), in_(nfft / 2), tmp_(nfft / 2), out_(nfft / 2), spec_(nfft / 2 + 1) {
    const int ncfft = static_cast<int>(half_);
    fwd_plan_.make_twiddles(ncfft, false);
    fwd_plan_.factorize(ncfft);
    inv_plan_.make_twiddles(ncfft, true);
    inv_plan_.factorize(ncfft);
    const int ncfft2 = ncfft / 2;
    const float pi = std::acos(-1.0f);
    for (int k = 1; k <= ncfft2; ++k)
        real_tw_.push_back(std::exp(std::complex<float>(0.0f, -pi * (static_cast<float>(k) / static_cast<float>(ncfft) + 0.5f))));
    clear();
}

void LaneFft::clear() { std::fill(in_.begin(), in_.end(), LaneComplex{}); }

void LaneFft::set(int slot, const float* v, std::size_t len) {
    std::size_t i = 0;
    for (; i + 2 <= len; i += 2) {
        in_[i / 2].re[slot] = v[i];
        in_[i / 2].im[slot] = v[i + 1];
    }
    if (i < len) in_[i / 2].re[slot] = v[i];
}

void LaneFft::forward() {
    // Complex transform of the even/odd-packed signal, then kissfft's real recombination.
    work(fwd_plan_, 0, out_.data(), in_.data(), 1);
    const LaneComplex* dst = out_.data();
    const std::size_t ncfft = half_, ncfft2 = half_ / 2;
    const LaneComplex dc{dst[0].re + dst[0].im, Lanes{}};
    const LaneComplex nyquist{dst[0].re - dst[0].im, Lanes{}};
    const Lanes h = splat(0.5f);
    for (std::size_t k = 1; k <= ncfft2; ++k) {
        const LaneComplex fpk = dst[k], fpnk = conj(dst[ncfft - k]);
        const LaneComplex f1k = fpk + fpnk, f2k = fpk - fpnk;
        const LaneComplex tw = f2k * real_tw_[k - 1];
        spec_[k] = LaneComplex{(f1k.re + tw.re) * h, (f1k.im + tw.im) * h};
        const LaneComplex d = conj(f1k - tw);
        spec_[ncfft - k] = LaneComplex{d.re * h, d.im * h};
    }
    spec_[0] = dc;
    spec_[ncfft] = nyquist;
}

void LaneFft::multiply(const std::vector<std::complex<float>>& h) {
    for (std::size_t k = 0; k < spec_.size(); ++k) spec_[k] = spec_[k] * h[k];
}

void LaneFft::square_magnitudes() {
    for (auto& c : spec_) c = LaneComplex{c.re * c.re + c.im * c.im, Lanes{}};
}

void LaneFft::inverse() {
    // kissfft's half-complex to real packing, then the inverse complex transform and Eigen's scale.
    const std::size_t ncfft = half_;
    tmp_[0] = LaneComplex{spec_[0].re + spec_[ncfft].re, spec_[0].re - spec_[ncfft].re};
    for (std::size_t k = 1; k <= ncfft / 2; ++k) {
        const LaneComplex fk = spec_[k], fnkc = conj(spec_[ncfft - k]);
        const LaneComplex fek = fk + fnkc, t = fk - fnkc;
        const LaneComplex fok = t * std::conj(real_tw_[k - 1]);
        tmp_[k] = fek + fok;
        tmp_[ncfft - k] = conj(fek - fok);
    }
    work(inv_plan_, 0, out_.data(), tmp_.data(), 1);
    const Lanes scale = splat(static_cast<float>(1.0 / static_cast<double>(nfft_)));
    for (auto& c : out_) c = LaneComplex{c.re * scale, c.im * scale};
}

void LaneFft::work(const Plan& plan, std::size_t stage, LaneComplex* xout, const LaneComplex* xin, std::size_t fstride) {
    const int p = plan.m_stageRadix[stage];
    const int m = plan.m_stageRemainder[stage];
    LaneComplex* const begin = xout;
    LaneComplex* const end = xout + p * m;
    if (m > 1) {
        do {
            work(plan, stage + 1, xout, xin, fstride * static_cast<std::size_t>(p));
            xin += fstride;
        } while ((xout += m) != end);
    } else {
        do {
            *xout = *xin;
            xin += fstride;
        } while (++xout != end);
    }
    xout = begin;
    const auto mm = static_cast<std::size_t>(m);
    const std::vector<std::complex<float>>& tw = plan.m_twiddles;
    if (p == 2) {
        for (std::size_t k = 0; k < mm; ++k) {
            const LaneComplex t = xout[mm + k] * tw[k * fstride];
            xout[mm + k] = xout[k] - t;
            xout[k] += t;
        }
    } else {  // p == 4
        const Lanes sign = splat(plan.m_inverse ? -1.0f : 1.0f);
        for (std::size_t k = 0; k < mm; ++k) {
            const LaneComplex s0 = xout[k + mm] * tw[k * fstride];
            const LaneComplex s1 = xout[k + 2 * mm] * tw[k * fstride * 2];
            const LaneComplex s2 = xout[k + 3 * mm] * tw[k * fstride * 3];
            const LaneComplex s5 = xout[k] - s1;
            xout[k] += s1;
            const LaneComplex s3 = s0 + s2;
            const LaneComplex d = s0 - s2;
            const LaneComplex s4{d.im * sign, -d.re * sign};
            xout[k + 2 * mm] = xout[k] - s3;
            xout[k] += s3;
            xout[k + mm] = s5 + s4;
            xout[k + 3 * mm] = s5 - s4;
        }
    }
}

}  // namespace promanim::analysis
