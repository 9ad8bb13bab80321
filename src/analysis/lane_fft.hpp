// Four real transforms at once, one per lane of a 4-float vector, through exactly the arithmetic of
// Eigen's kissfft (the radix-4/2 stages, their twiddles, the real-signal packing and the 1/nfft
// scale of Eigen::FFT<float>), so each lane is bit-identical to Eigen::FFT<float> fwd and inv on its
// own signal: four transforms for the price of about one. Used by the pitch tracker's
// autocorrelations (fwd, |X|^2, inv) and the vowel band's overlap-add convolution (fwd, X H, inv).
#pragma once

#include <complex>
#include <cstddef>
#include <vector>

#include <unsupported/Eigen/FFT>

namespace promanim::analysis {

class LaneFft {
public:
    static constexpr int kSlots = 4;

    explicit LaneFft(std::size_t nfft);  // nfft a power of two, >= 4
    std::size_t size() const { return nfft_; }

    void clear();  // all slots' signals to zero
    // Signal of `slot` (after clear()), len <= nfft values, zero-padded to nfft.
    void set(int slot, const float* v, std::size_t len);
    // Spectrum bins 0..nfft/2 of each slot's signal, as Eigen::FFT<float>::fwd computes them.
    void forward();
    // Each bin k times h[k] (h: bins 0..nfft/2 of one filter, as std::complex<float> multiplies).
    void multiply(const std::vector<std::complex<float>>& h);
    // Each bin replaced by its squared magnitude (as std::norm), imaginary part zero.
    void square_magnitudes();
    // The real signals of the current spectra, as Eigen::FFT<float>::inv computes them (scaled).
    void inverse();
    // Sample i of slot's signal after inverse().
    float at(int slot, std::size_t i) const { return (i % 2 == 0 ? out_[i / 2].re : out_[i / 2].im)[slot]; }

private:
    typedef float Lanes __attribute__((vector_size(16)));
    struct LaneComplex {
        Lanes re{}, im{};
        LaneComplex operator+(const LaneComplex& o) const { return {re + o.re, im + o.im}; }
        LaneComplex operator-(const LaneComplex& o) const { return {re - o.re, im - o.im}; }
        LaneComplex& operator+=(const LaneComplex& o) {
            re += o.re;
            im += o.im;
            return *this;
        }
        // As std::complex<float> * std::complex<float> for finite values.
        LaneComplex operator*(std::complex<float> w) const {
            const Lanes c = splat(w.real()), d = splat(w.imag());
            return {re * c - im * d, re * d + im * c};
        }
    };
    using Plan = Eigen::internal::kiss_cpx_fft<float>;
    static Lanes splat(float v) { return Lanes{v, v, v, v}; }
    static LaneComplex conj(const LaneComplex& c) { return {c.re, -c.im}; }
    // kiss_cpx_fft::work with its radix-2 and radix-4 butterflies (nfft is a power of two).
    void work(const Plan& plan, std::size_t stage, LaneComplex* xout, const LaneComplex* xin, std::size_t fstride);

    std::size_t nfft_, half_;
    Plan fwd_plan_, inv_plan_;
    std::vector<std::complex<float>> real_tw_;
    std::vector<LaneComplex> in_, tmp_, out_, spec_;
};

}  // namespace promanim::analysis
