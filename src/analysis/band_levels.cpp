// Four band levels per envelope hop, for the acoustic lip sync (docs/analysis.md "Band levels"):
// what the mouth does between the vowels is read from where the energy sits, not from how much of it
// there is. A nasal murmur or a voice bar is low-band energy with the first-formant band gone; a
// fricative is high-band energy; a stop closure is a gap in all of them; /m/ and /n/ differ in the
// 2-3 kHz band (the antiresonance of the closed mouth behind the lips is near 1 kHz for /m/, near
// 2 kHz for /n/, so /m/'s murmur has the weaker upper band).
//
// Each band is two or four Butterworth biquad sections (RBJ cookbook, Q = 1/sqrt 2, transposed direct
// form II in float) on the ~8 kHz signal the formants already use; the four bands run as the four lanes
// of one SSE vector, so the whole file costs one pass of four sections per sample. The level of frame f is the
// mean power over the two hops around f * hop, in dBFS (floor -120 dB), like rms_db.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "analysis/analysis_internal.hpp"

#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

namespace promanim {

namespace {

struct Biquad {
    double b0 = 1.0, b1 = 0.0, b2 = 0.0, a1 = 0.0, a2 = 0.0;  // pass-through by default
};

Biquad butterworth(bool highpass, double hz, double rate) {
    // Edges above 0.45 of the rate are pulled in, so a low analysis rate still gives four bands.
    const double w = 2.0 * std::numbers::pi * std::min(hz, 0.45 * rate) / rate;
    const double alpha = std::sin(w) / std::sqrt(2.0), c = std::cos(w), a0 = 1.0 + alpha;
    Biquad q;
    q.b0 = (highpass ? (1.0 + c) : (1.0 - c)) / 2.0 / a0;
    q.b1 = (highpass ? -(1.0 + c) : (1.0 - c)) / a0;
    q.b2 = q.b0;
    q.a1 = -2.0 * c / a0;
    q.a2 = (1.0 - alpha) / a0;
    return q;
}

typedef float Lanes __attribute__((vector_size(16)));  // one value per band, one SSE register
typedef double Sums __attribute__((vector_size(32)));

}  // namespace

BandLevels band_levels_db(const std::vector<float>& x, double rate, double hop_s, double duration_s) {
    BandLevels out;
    for (Contour* c : {&out.low_db, &out.mid_db, &out.upper_db, &out.high_db}) c->step_s = hop_s;
    if (x.empty() || rate <= 0.0 || hop_s <= 0.0) return out;
    constexpr std::size_t kStages = 4;
    // Lane 0 low (60-400 Hz), 1 mid (700-1300 Hz), 2 upper (2-3 kHz), 3 high (above 2.5 kHz).
    const std::array<std::array<Biquad, 4>, kStages> stages = {{
        {butterworth(true, kBandLowHz[0], rate), butterworth(true, kBandMidHz[0], rate), butterworth(true, kBandUpperHz[0], rate), butterworth(true, kBandHighHz, rate)},
        {butterworth(false, kBandLowHz[1], rate), butterworth(true, kBandMidHz[0], rate), butterworth(true, kBandUpperHz[0], rate), butterworth(true, kBandHighHz, rate)},
        {butterworth(false, kBandLowHz[1], rate), butterworth(false, kBandMidHz[1], rate), butterworth(false, kBandUpperHz[1], rate), butterworth(true, kBandHighHz, rate)},
        {Biquad{}, butterworth(false, kBandMidHz[1], rate), butterworth(false, kBandUpperHz[1], rate), Biquad{}},
    }};
    // Transposed direct form II, two state lanes per section, all in registers.
    Lanes b0[kStages], b1[kStages], b2[kStages], a1[kStages], a2[kStages];
    for (std::size_t k = 0; k < kStages; ++k)
        for (int l = 0; l < 4; ++l) {
            const Biquad& q = stages[k][static_cast<std::size_t>(l)];
            b0[k][l] = static_cast<float>(q.b0); b1[k][l] = static_cast<float>(q.b1); b2[k][l] = static_cast<float>(q.b2);
            a1[k][l] = static_cast<float>(q.a1); a2[k][l] = static_cast<float>(q.a2);
        }
    Lanes z1_0 = {}, z2_0 = {}, z1_1 = {}, z2_1 = {}, z1_2 = {}, z2_2 = {}, z1_3 = {}, z2_3 = {};
    auto section = [](Lanes v, Lanes b0_, Lanes b1_, Lanes b2_, Lanes a1_, Lanes a2_, Lanes& z1, Lanes& z2) {
        const Lanes y = b0_ * v + z1;
        z1 = b1_ * v - a1_ * y + z2;
        z2 = b2_ * v - a2_ * y;
        return y;
    };
    const auto frames = static_cast<std::size_t>(std::floor(duration_s / hop_s)) + 1;
    // Block k holds the power summed over samples [edge(k), edge(k + 1)), edge(k) the first sample at
    // or after (k - 1/2) hops; frame f is blocks f and f + 1, i.e. one hop either side of f * hop.
    const auto n = static_cast<std::int64_t>(x.size());
    auto edge = [&](std::size_t k) {
        return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil((static_cast<double>(k) - 0.5) * hop_s * rate)), 0, n);
    };
    // A filter ringing down in digital silence reaches subnormal numbers, which cost ~100x per
    // operation on x86: flush them to zero for this loop (levels are floored at -120 dB anyway, far above
    // the subnormal range, so the result is the same) and restore the caller's mode after.
#if defined(__SSE2__)
    const unsigned int saved_csr = _mm_getcsr();
    _mm_setcsr(saved_csr | 0x8040u);  // FTZ (bit 15) and DAZ (bit 6)
#endif
    std::vector<Sums> block(frames + 1);
    std::vector<std::int64_t> count(frames + 1);
    for (std::size_t k = 0; k <= frames; ++k) {
        const std::int64_t lo = edge(k), hi = k == frames ? n : edge(k + 1);
        Lanes sum = {};
        for (std::int64_t i = lo; i < hi; ++i) {
            const float xi = x[static_cast<std::size_t>(i)];
            Lanes v = {xi, xi, xi, xi};
            v = section(v, b0[0], b1[0], b2[0], a1[0], a2[0], z1_0, z2_0);
            v = section(v, b0[1], b1[1], b2[1], a1[1], a2[1], z1_1, z2_1);
            v = section(v, b0[2], b1[2], b2[2], a1[2], a2[2], z1_2, z2_2);
            v = section(v, b0[3], b1[3], b2[3], a1[3], a2[3], z1_3, z2_3);
            sum += v * v;
        }
        // Power sums per block in double, so a long block of float squares loses nothing.
        block[k] = Sums{sum[0], sum[1], sum[2], sum[3]};
        count[k] = hi - lo;
    }
#if defined(__SSE2__)
    _mm_setcsr(saved_csr);
#endif
    for (Contour* c : {&out.low_db, &out.mid_db, &out.upper_db, &out.high_db}) c->values.resize(frames);
    Contour* lanes[4] = {&out.low_db, &out.mid_db, &out.upper_db, &out.high_db};
    for (std::size_t f = 0; f < frames; ++f) {
        const Sums e = block[f] + block[f + 1];
        const double len = static_cast<double>(std::max<std::int64_t>(1, count[f] + count[f + 1]));
        for (int l = 0; l < 4; ++l)
            lanes[l]->values[f] = static_cast<float>(std::max(-120.0, 10.0 * std::log10(std::max(e[l] / len, 1e-12))));
    }
    return out;
}

}  // namespace promanim
