// First and second formants per vowel for viseme choice (issue 4), by linear prediction:
//  - at the ~8 kHz pitch-analysis rate (F1/F2 of speech lie below 3 kHz), three frames centred on
//    the vowel's peak and 10 ms either side (clamped into the vowel), each a Hann window of
//    window_ms after first-order pre-emphasis (coefficient exp(-2 pi preemphasis_hz / rate));
//  - autocorrelation method + Levinson-Durbin recursion, order lpc_order (2 + rate in kHz);
//  - formants are the roots of A(z) with positive imaginary part (eigenvalues of the companion
//    matrix, Eigen), frequency arg(z) rate / 2 pi and bandwidth -ln|z| rate / pi; resonances wider
//    than max_bandwidth_hz or below min_f1_hz are dropped; F1, F2 = the two lowest left;
//  - the vowel's F1/F2 is the median over the frames that gave both (empty when none did).
// vowel_class maps F1/F2 to five mouth shapes with the boundaries documented in docs/analysis.md.
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include <Eigen/Dense>

#include "analysis/analysis_internal.hpp"

namespace promanim {

const char* vowel_class(const Vowel& v) {
    if (!v.f1_hz || !v.f2_hz) return "";
    const double f1 = *v.f1_hz, f2 = *v.f2_hz;
    if (f1 >= kVowelOpenF1Hz) return "aa";
    if (f1 < kVowelCloseF1Hz) return f2 >= kVowelFrontF2Hz ? "I" : "U";
    return f2 >= kVowelFrontF2Hz ? "E" : "O";
}

}  // namespace promanim

namespace promanim::analysis {

namespace {
// LPC polynomial a[0..order] (a[0] = 1) of one frame; false when the frame has no energy.
bool lpc(const std::vector<double>& frame, int order, std::vector<double>& a) {
    std::vector<double> r(static_cast<std::size_t>(order) + 1, 0.0);
    const std::size_t n = frame.size();
    for (int k = 0; k <= order; ++k)
        for (std::size_t i = static_cast<std::size_t>(k); i < n; ++i) r[k] += frame[i] * frame[i - static_cast<std::size_t>(k)];
    if (r[0] <= 1e-12) return false;
    r[0] *= 1.0 + 1e-9;  // a little white-noise correction for stability
    a.assign(static_cast<std::size_t>(order) + 1, 0.0);
    a[0] = 1.0;
    double err = r[0];
    std::vector<double> prev;
    for (int i = 1; i <= order; ++i) {
        double acc = r[i];
        for (int j = 1; j < i; ++j) acc += a[j] * r[i - j];
        const double k = -acc / err;
        prev = a;
        for (int j = 1; j < i; ++j) a[j] = prev[j] + k * prev[i - j];
        a[i] = k;
        err *= 1.0 - k * k;
        if (err <= 0.0) return false;
    }
    return true;
}

// The two lowest formants of one frame, or false.
bool frame_formants(const std::vector<float>& x, double rate, std::ptrdiff_t centre, const FormantParams& p,
                    const std::vector<double>& window, double& f1, double& f2) {
    const auto half = static_cast<std::ptrdiff_t>(std::llround(0.5 * p.window_ms / 1000.0 * rate));
    const auto n = static_cast<std::ptrdiff_t>(x.size());
    if (half < 4 || centre - half - 1 < 0 || centre + half >= n) return false;
    const double pre = p.preemphasis_hz > 0.0 ? std::exp(-2.0 * std::numbers::pi * p.preemphasis_hz / rate) : 0.0;
    const auto len = static_cast<std::size_t>(2 * half + 1);
    if (window.size() != len) return false;
    std::vector<double> frame(len);
    for (std::size_t i = 0; i < len; ++i) {
        const std::ptrdiff_t j = centre - half + static_cast<std::ptrdiff_t>(i);
        frame[i] = window[i] * (static_cast<double>(x[j]) - pre * static_cast<double>(x[j - 1]));
    }
    const int order = std::clamp(p.lpc_order, 2, 32);
    std::vector<double> a;
    if (!lpc(frame, order, a)) return false;
    Eigen::MatrixXd companion = Eigen::MatrixXd::Zero(order, order);
    for (int j = 0; j < order; ++j) companion(0, j) = -a[static_cast<std::size_t>(j) + 1];
    for (int i = 1; i < order; ++i) companion(i, i - 1) = 1.0;
    const Eigen::VectorXcd roots = companion.eigenvalues();
    std::vector<double> freqs;
    for (Eigen::Index i = 0; i < roots.size(); ++i) {
        const std::complex<double> z = roots[i];
        if (z.imag() <= 0.0) continue;
        const double f = std::arg(z) * rate / (2.0 * std::numbers::pi);
        const double bw = -std::log(std::max(1e-12, std::abs(z))) * rate / std::numbers::pi;
        if (f < p.min_f1_hz || f > 0.5 * rate - 50.0 || bw > p.max_bandwidth_hz) continue;
        freqs.push_back(f);
    }
    if (freqs.size() < 2) return false;
    std::sort(freqs.begin(), freqs.end());
    f1 = freqs[0];
    f2 = freqs[1];
    return true;
}

double median_of(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}
}  // namespace

void measure_formants(std::vector<Vowel>& vowels, const std::vector<float>& x, double rate, const FormantParams& p) {
    if (!p.enabled || x.empty() || rate <= 0.0) return;
    // The Hann window once, not per frame (its cosines were a visible share of the stage).
    const auto half = static_cast<std::ptrdiff_t>(std::llround(0.5 * p.window_ms / 1000.0 * rate));
    const auto len = static_cast<std::size_t>(2 * std::max<std::ptrdiff_t>(half, 0) + 1);
    std::vector<double> window(len);
    for (std::size_t i = 0; i < len; ++i)
        window[i] = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * (static_cast<double>(i) + 0.5) / static_cast<double>(len));
    for (auto& v : vowels) {
        std::vector<double> f1s, f2s;
        for (double dt : {-0.01, 0.0, 0.01}) {
            const double t = std::clamp(v.peak_s + dt, v.onset_s, v.offset_s);
            double f1 = 0.0, f2 = 0.0;
            if (frame_formants(x, rate, static_cast<std::ptrdiff_t>(std::llround(t * rate)), p, window, f1, f2)) {
                f1s.push_back(f1);
                f2s.push_back(f2);
            }
        }
        if (f1s.empty()) continue;
        v.f1_hz = median_of(f1s);
        v.f2_hz = median_of(f2s);
    }
}

}  // namespace promanim::analysis
