// First and second formants per vowel for viseme choice (issue 4), by linear prediction:
//  - at the ~8 kHz pitch-analysis rate (F1/F2 of speech lie below 3 kHz), three frames centred on
//    the vowel's peak and 10 ms either side (clamped into the vowel), each a Hann window of
//    window_ms after first-order pre-emphasis (coefficient exp(-2 pi preemphasis_hz / rate));
//  - autocorrelation method + Levinson-Durbin recursion, order lpc_order (2 + rate in kHz);
//  - formants are the roots of A(z) with positive imaginary part (polynomial_roots: Laguerre's method,
//    the companion matrix's eigenvalues as the fallback), frequency arg(z) rate / 2 pi and bandwidth
//    -ln|z| rate / pi; resonances wider than max_bandwidth_hz or below min_f1_hz are dropped; F1, F2 =
//    the two lowest left;
//  - the vowel's F1/F2 is the median over the frames that gave both (empty when none did);
//  - for the acoustic lip sync's place of a nasal murmur (docs/scheduler.md "Lip sync"), F2 at the
//    onset too: the median of three frames at onset - 10 ms, onset and onset + 10 ms (only for a vowel
//    whose F1/F2 were measured).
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

// Roots by the eigenvalues of the companion matrix: the fallback of polynomial_roots. The companion
// matrix is already upper Hessenberg, so its real Schur form is computed from it directly (Eigen's
// EigenSolver would first reduce it to the form it has, and allocate on the heap); the eigenvalues
// are read off the quasi-triangular T as EigenSolver does: 1x1 blocks real, 2x2 blocks conjugate pairs.
using Companion = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 32, 32>;
bool companion_roots(const std::vector<double>& a, std::vector<std::complex<double>>& roots) {
    const auto n = static_cast<Eigen::Index>(a.size()) - 1;
    roots.clear();
    if (n < 1 || n > 32) return false;
    Companion c = Companion::Zero(n, n);
    for (Eigen::Index j = 0; j < n; ++j) c(0, j) = -a[static_cast<std::size_t>(j) + 1] / a[0];
    for (Eigen::Index i = 1; i < n; ++i) c(i, i - 1) = 1.0;
    Eigen::RealSchur<Companion> schur(n);
    schur.computeFromHessenberg(c, Companion::Identity(n, n), false);
    if (schur.info() != Eigen::Success) return false;
    const Companion& t = schur.matrixT();
    for (Eigen::Index i = 0; i < n;) {
        if (i == n - 1 || t(i + 1, i) == 0.0) {
            roots.emplace_back(t(i, i), 0.0);
            ++i;
            continue;
        }
        // EigenSolver's scaled square root, against overflow.
        const double p = 0.5 * (t(i, i) - t(i + 1, i + 1));
        const double scale = std::max(std::abs(p), std::max(std::abs(t(i + 1, i)), std::abs(t(i, i + 1))));
        const double p0 = p / scale, t0 = t(i + 1, i) / scale, t1 = t(i, i + 1) / scale;
        const double z = scale * std::sqrt(std::abs(p0 * p0 + t0 * t1));
        roots.emplace_back(t(i + 1, i + 1) + p, z);
        roots.emplace_back(t(i + 1, i + 1) + p, -z);
        i += 2;
    }
    return true;
}

// One root of c[0] x^m + ... + c[m] by Laguerre's method from x (Press et al., Numerical Recipes,
// section 9.5: cubic convergence from almost any start, a fractional step every 10th iteration to
// break limit cycles, stop when |p(x)| is within the rounding error of its evaluation).
bool laguerre(const std::complex<double>* c, int m, std::complex<double>& x) {
    constexpr int kCycle = 10, kMaxIterations = 8 * kCycle;
    constexpr double kFraction[] = {0.5, 0.25, 0.75, 0.13, 0.38, 0.62, 0.88, 1.0};
    constexpr double kEps = 1e-15;
    // Real arithmetic throughout: std::complex's * and / handle infinities and NaN through library
    // calls and its abs is hypot, which made this loop several times slower. Magnitudes in the
    // rounding-error bound are L1 norms (an upper bound of the modulus, so the bound stays safe).
    const double dm = static_cast<double>(m);
    for (int iter = 1; iter <= kMaxIterations; ++iter) {
        const double xr = x.real(), xi = x.imag();
        // Horner for p, p' and p''/2.
        double br = c[0].real(), bi = c[0].imag(), dr = 0.0, di = 0.0, fr = 0.0, fi = 0.0;
        const double abx = std::abs(xr) + std::abs(xi);
        double err = std::abs(br) + std::abs(bi);
        for (int j = 1; j <= m; ++j) {
            const double nfr = xr * fr - xi * fi + dr, nfi = xr * fi + xi * fr + di;
            const double ndr = xr * dr - xi * di + br, ndi = xr * di + xi * dr + bi;
            const double nbr = xr * br - xi * bi + c[j].real(), nbi = xr * bi + xi * br + c[j].imag();
            fr = nfr, fi = nfi, dr = ndr, di = ndi, br = nbr, bi = nbi;
            err = std::abs(br) + std::abs(bi) + abx * err;
        }
        const double b2 = br * br + bi * bi;
        if (std::sqrt(b2) <= err * kEps) return true;
        // g = p'/p, h = g^2 - p''/p, sq = sqrt((m - 1)(m h - g^2)).
        const double rbr = br / b2, rbi = -bi / b2;
        const double gr = dr * rbr - di * rbi, gi = dr * rbi + di * rbr;
        const double g2r = gr * gr - gi * gi, g2i = 2.0 * gr * gi;
        const double hr = g2r - 2.0 * (fr * rbr - fi * rbi), hi = g2i - 2.0 * (fr * rbi + fi * rbr);
        const std::complex<double> sq = std::sqrt(std::complex<double>((dm - 1.0) * (dm * hr - g2r), (dm - 1.0) * (dm * hi - g2i)));
        double pr = gr + sq.real(), pi = gi + sq.imag();
        const double mr = gr - sq.real(), mi = gi - sq.imag();
        const double abp = pr * pr + pi * pi, abm = mr * mr + mi * mi;
        if (abp < abm) pr = mr, pi = mi;
        double dxr, dxi;
        if (std::max(abp, abm) > 0.0) {
            const double den = pr * pr + pi * pi;  // dx = m / gp
            dxr = dm * pr / den;
            dxi = -dm * pi / den;
        } else {
            dxr = (1.0 + abx) * std::cos(static_cast<double>(iter));
            dxi = (1.0 + abx) * std::sin(static_cast<double>(iter));
        }
        const std::complex<double> x1(xr - dxr, xi - dxi);
        if (x1 == x) return true;
        const double step = iter % kCycle ? 1.0 : kFraction[iter / kCycle - 1];
        x = std::complex<double>(xr - step * dxr, xi - step * dxi);
    }
    return false;
}
}  // namespace

// Laguerre with deflation, each root then polished on the undeflated polynomial: under a third of the
// instructions of Eigen's EigenSolver on the companion matrix (which took 0.46 s of the analysis of an
// hour of speech), with the same roots to rounding; the Schur form remains the fallback when an
// iteration fails.
std::vector<std::complex<double>> polynomial_roots(const std::vector<double>& a) {
    std::vector<std::complex<double>> roots;
    const int m = static_cast<int>(a.size()) - 1;
    if (m < 1 || a[0] == 0.0) return roots;
    std::vector<std::complex<double>> full(a.begin(), a.end()), deflated = full;
    for (int j = m; j >= 1; --j) {
        std::complex<double> x = 0.0;
        if (!laguerre(deflated.data(), j, x)) {
            companion_roots(a, roots);
            return roots;
        }
        if (std::abs(x.imag()) <= 2e-15 * std::abs(x.real())) x = x.real();
        roots.push_back(x);
        // Synthetic division by (z - x).
        for (int k = 1; k < j; ++k) deflated[static_cast<std::size_t>(k)] += x * deflated[static_cast<std::size_t>(k) - 1];
    }
    for (auto& x : roots)
        if (!laguerre(full.data(), m, x)) {
            companion_roots(a, roots);
            return roots;
        }
    return roots;
}

namespace {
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
    std::vector<double> freqs;
    for (const std::complex<double> z : polynomial_roots(a)) {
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

void measure_formants(std::span<Vowel> vowels, const std::vector<float>& x, double rate, const FormantParams& p) {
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
        // The onset's F2, not clamped into the vowel: the frames where the second formant is still moving
        // from the consonant's place (its locus) towards the vowel's.
        if (!p.onset_f2) continue;
        f2s.clear();
        for (double dt : {-0.01, 0.0, 0.01}) {
            double f1 = 0.0, f2 = 0.0;
            if (frame_formants(x, rate, static_cast<std::ptrdiff_t>(std::llround((v.onset_s + dt) * rate)), p, window, f1, f2))
                f2s.push_back(f2);
        }
        if (!f2s.empty()) v.onset_f2_hz = median_of(f2s);
    }
}

}  // namespace promanim::analysis
