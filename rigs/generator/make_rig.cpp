// promanim-make-rig: writes "Pim", the bundled test character, as a GLB authored entirely in code.
//
// Why generated: the project needs a rig whose joints, morph targets and clips it controls exactly
// (names the profiles rely on), under a licence it can ship (CC0), and that anyone can rebuild
// bit-for-bit. Everything below is plain arithmetic on fixed constants: no randomness, no clock, no
// unordered containers, so the same compiler and libm give the same bytes.
//
// Layout of the file:
//   skeleton      joint names, parents, rest positions (all rest rotations are identity)
//   geometry      small generators (lat-long ellipsoids, lofts, tubes, boxes, shells) into a "soup"
//   skinning      per-part weight rules (blend along chains, jaw field)
//   morphs        analytic displacement fields for the face targets
//   clips         keyposes (some by two-bone IK) sampled at 30 fps with eased interpolation
//   glTF / GLB    buffer packing, JSON, and the binary container
//
// Conventions: glTF axes (+Y up, character faces +Z, its left is +X), metres, radians inside the code.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

namespace {

using json = nlohmann::ordered_json;
using glm::dquat;
using glm::dvec3;

constexpr double kPi = 3.14159265358979323846;
double deg(double d) { return d * kPi / 180.0; }
double clamp01(double x) { return std::clamp(x, 0.0, 1.0); }
// smoothstep with edges in either order, so "fade out as y drops" reads as smoothstep(hi, lo, y).
double smoothstep(double e0, double e1, double x) {
    const double t = clamp01((x - e0) / (e1 - e0));
    return t * t * (3.0 - 2.0 * t);
}
double mix(double a, double b, double t) { return a + (b - a) * t; }

// ------------------------------------------------------------------------------------------------
// Skeleton
// ------------------------------------------------------------------------------------------------

enum Joint : int {
    Hips, Spine, Chest, Neck, Head, Jaw, Eye_L, Eye_R,
    Shoulder_L, UpperArm_L, ForeArm_L, Hand_L,
    Shoulder_R, UpperArm_R, ForeArm_R, Hand_R,
    UpperLeg_L, LowerLeg_L, Foot_L,
    UpperLeg_R, LowerLeg_R, Foot_R,
    kJointCount
};

const std::array<const char*, kJointCount> kJointNames = {
    "Hips", "Spine", "Chest", "Neck", "Head", "Jaw", "Eye_L", "Eye_R",
    "Shoulder_L", "UpperArm_L", "ForeArm_L", "Hand_L",
    "Shoulder_R", "UpperArm_R", "ForeArm_R", "Hand_R",
    "UpperLeg_L", "LowerLeg_L", "Foot_L",
    "UpperLeg_R", "LowerLeg_R", "Foot_R"};

const std::array<int, kJointCount> kParent = {
    -1, Hips, Spine, Chest, Neck, Head, Head, Head,
    Chest, Shoulder_L, UpperArm_L, ForeArm_L,
    Chest, Shoulder_R, UpperArm_R, ForeArm_R,
    Hips, UpperLeg_L, LowerLeg_L,
    Hips, UpperLeg_R, LowerLeg_R};

// Body measurements. Head shape constants are shared by the head surface, hair, eyes and brows.
const dvec3 kHeadCentre{0.0, 1.585, 0.01};
const dvec3 kHeadRadii{0.085, 0.11, 0.10};
constexpr double kMouthY = 1.515;        // height of the lip seam
constexpr double kMouthHalfWidth = 0.022;
constexpr double kEyeRadius = 0.017;
constexpr double kEyeX = 0.033, kEyeY = 1.60;
// A-pose: arms hang 60 degrees below horizontal, which keeps hands clear of the hips in renders.
const dvec3 kArmDir{std::cos(deg(60.0)), -std::sin(deg(60.0)), 0.0};
constexpr double kUpperArmLen = 0.28, kForeArmLen = 0.25;

struct Skeleton {
    std::array<dvec3, kJointCount> world{};  // rest positions; rest rotations are identity
};

dvec3 head_surface(double theta, double phi, double inflate);

Skeleton make_skeleton() {
    Skeleton s;
    auto& w = s.world;
    w[Hips] = {0, 0.95, 0};
    w[Spine] = {0, 1.05, 0};
    w[Chest] = {0, 1.22, 0};
    w[Neck] = {0, 1.44, -0.005};
    w[Head] = {0, 1.53, 0};
    // Hinge of the jaw: just in front of the ear, a little below the eyes.
    w[Jaw] = {0, 1.56, -0.005};
    for (int side = 0; side < 2; ++side) {
        const double sx = side == 0 ? 1.0 : -1.0;
        // Eye centres sit 45% of a radius behind the head surface, so the eyeballs bulge a little.
        const double ct = (kEyeY - kHeadCentre.y) / kHeadRadii.y;
        const double theta = std::acos(ct);
        const double taper = 1.0;  // eyes are above the jaw taper
        const double phi = std::asin(kEyeX / (kHeadRadii.x * taper * std::sin(theta)));
        const dvec3 surf = head_surface(theta, sx * phi, 0.0);
        w[side == 0 ? Eye_L : Eye_R] = {sx * kEyeX, kEyeY, surf.z - 0.45 * kEyeRadius};
        const dvec3 mirror{sx, 1, 1};
        const int sh = side == 0 ? Shoulder_L : Shoulder_R;
        w[sh] = dvec3{0.03, 1.40, -0.01} * mirror;
        w[sh + 1] = dvec3{0.17, 1.40, -0.01} * mirror;
        w[sh + 2] = w[sh + 1] + kUpperArmLen * kArmDir * mirror;
        w[sh + 3] = w[sh + 2] + kForeArmLen * kArmDir * mirror;
        const int ul = side == 0 ? UpperLeg_L : UpperLeg_R;
        // Straight legs at rest, so two-bone IK of the rest target returns the rest pose exactly.
        w[ul] = dvec3{0.09, 0.90, 0} * mirror;
        w[ul + 1] = dvec3{0.09, 0.50, 0} * mirror;
        w[ul + 2] = dvec3{0.09, 0.09, 0} * mirror;
    }
    return s;
}

// ------------------------------------------------------------------------------------------------
// Geometry soup: vertices with skin weights and a tag that the morph fields key on
// ------------------------------------------------------------------------------------------------

enum Tag : int {
    TagNone, TagHead, TagLipUpper, TagLipLower, TagLid_L, TagLid_R, TagIris_L, TagIris_R,
    TagBrow_L, TagBrow_R, TagMouthInside, TagTeethLower
};

struct Vert {
    dvec3 p{0.0};
    dvec3 n{0.0};
    std::array<int, 4> j{0, 0, 0, 0};
    std::array<double, 4> w{1, 0, 0, 0};
    int tag = TagNone;
    double aux = 0.0;  // per-tag parameter (brow: 0 inner .. 1 outer; lid: +1 upper, -1 lower)
};

struct Tri {
    std::array<uint32_t, 3> v;
    int prim;  // primitive key (material + group); see kPrims
};

struct Soup {
    std::vector<Vert> v;
    std::vector<Tri> t;
};

// A "part" is a contiguous range of a soup; generators return it so weights can be set afterwards.
struct Range {
    size_t v0, v1;
};

// Smooth normals from area-weighted face normals. Analytic normals would be exact for spheres, but
// most parts are deformed after generation, and this keeps one code path for all of them.
void compute_normals(Soup& s, Range r, size_t t0) {
    for (size_t i = r.v0; i < r.v1; ++i) s.v[i].n = dvec3(0.0);
    for (size_t k = t0; k < s.t.size(); ++k) {
        const auto& tri = s.t[k].v;
        const dvec3 a = s.v[tri[0]].p, b = s.v[tri[1]].p, c = s.v[tri[2]].p;
        const dvec3 fn = glm::cross(b - a, c - a);
        for (auto vi : tri) s.v[vi].n += fn;
    }
    for (size_t i = r.v0; i < r.v1; ++i) {
        const double len = glm::length(s.v[i].n);
        s.v[i].n = len > 1e-12 ? s.v[i].n / len : dvec3(0, 1, 0);
    }
}

// Lat-long grid with single pole vertices (no degenerate pole triangles).
// rows: interior rings 1..rows-1 between poles; cols: segments around. f(u in (0,1), v in [0,1)) -> p,
// u = 0 at the "north" pole, 1 at the south pole. Triangles wind counter-clockwise seen from outside
// when f is an outward-facing sphere with v increasing counter-clockwise about the pole axis.
Range add_latlong(Soup& s, int rows, int cols, int prim, const std::function<dvec3(double, double)>& f,
                  bool flip = false) {
    const size_t base = s.v.size(), t0 = s.t.size();
    auto push = [&](dvec3 p) { Vert vt; vt.p = p; s.v.push_back(vt); };
    push(f(0.0, 0.0));
    for (int i = 1; i < rows; ++i)
        for (int j = 0; j < cols; ++j) push(f(double(i) / rows, double(j) / cols));
    push(f(1.0, 0.0));
    const uint32_t north = uint32_t(base), south = uint32_t(s.v.size() - 1);
    auto ring = [&](int i, int j) { return uint32_t(base + 1 + size_t(i - 1) * cols + size_t((j % cols + cols) % cols)); };
    auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
        if (flip) std::swap(b, c);
        s.t.push_back({{a, b, c}, prim});
    };
    for (int j = 0; j < cols; ++j) tri(north, ring(1, j), ring(1, j + 1));
    for (int i = 1; i < rows - 1; ++i)
        for (int j = 0; j < cols; ++j) {
            tri(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
            tri(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
        }
    for (int j = 0; j < cols; ++j) tri(ring(rows - 1, j), south, ring(rows - 1, j + 1));
    Range r{base, s.v.size()};
    compute_normals(s, r, t0);
    return r;
}

// Unit sphere direction with the pole on +Y, azimuth 0 at +Z turning towards +X (outward winding
// matches add_latlong).
dvec3 sphere_dir_y(double u, double v) {
    const double th = u * kPi, ph = v * 2.0 * kPi;
    return {std::sin(th) * std::sin(ph), std::cos(th), std::sin(th) * std::cos(ph)};
}

// Ellipsoid, optionally "boxy" (superellipsoid exponent < 1 flattens the sides).
Range add_ellipsoid(Soup& s, dvec3 c, dvec3 r, int rows, int cols, int prim, double boxy = 1.0) {
    return add_latlong(s, rows, cols, prim, [&](double u, double v) {
        dvec3 d = sphere_dir_y(u, v);
        auto sp = [&](double x) { return std::copysign(std::pow(std::abs(x), boxy), x); };
        d = {sp(d.x), sp(d.y), sp(d.z)};
        return c + d * r;
    });
}

// Tube along a polyline of (point, radius) with hemispherical end caps, rings perpendicular to the
// path. Returns the range; vertex aux holds the arc length from the first point (caps extend beyond).
struct TubePoint {
    dvec3 p;
    double r;
};

Range add_tube(Soup& s, const std::vector<TubePoint>& path, int cols, int prim, int ringsPerSeg = 6,
               dvec3 sideHint = {0, 0, 1}, double flatten = 1.0) {
    // Sample the path finely with linear radius interpolation.
    std::vector<TubePoint> pts;
    std::vector<double> arc;
    double acc = 0.0;
    for (size_t k = 0; k + 1 < path.size(); ++k) {
        for (int i = 0; i < ringsPerSeg; ++i) {
            const double t = double(i) / ringsPerSeg;
            pts.push_back({glm::mix(path[k].p, path[k + 1].p, t), mix(path[k].r, path[k + 1].r, t)});
            arc.push_back(acc + t * glm::length(path[k + 1].p - path[k].p));
        }
        acc += glm::length(path[k + 1].p - path[k].p);
    }
    pts.push_back(path.back());
    arc.push_back(acc);
    const int capRings = 5;
    const int n = int(pts.size());
    // rows: caps + body rings; u maps to ring index.
    const int rows = 2 * capRings + (n - 1);
    auto frame = [&](int k, dvec3& t, dvec3& a, dvec3& b) {
        const dvec3 d = k + 1 < n ? pts[size_t(k + 1)].p - pts[size_t(k)].p : pts[size_t(k)].p - pts[size_t(k - 1)].p;
        t = glm::normalize(d);
        a = glm::normalize(glm::cross(sideHint, t));
        b = glm::cross(t, a);
    };
    std::vector<double> arcOut;
    Range r = add_latlong(s, rows, cols, prim, [&](double u, double v) {
        const int i = int(std::lround(u * rows));
        const double ph = v * 2.0 * kPi;
        dvec3 t, a, b;
        if (i <= capRings) {
            frame(0, t, a, b);
            const double ang = (double(i) / capRings) * kPi / 2.0;  // 0 at the tip
            const double rr = pts[0].r * std::sin(ang);
            arcOut.push_back(-pts[0].r * std::cos(ang));
            return pts[0].p - t * pts[0].r * std::cos(ang) + rr * (b * flatten * std::cos(ph) + a * std::sin(ph));
        }
        if (i >= rows - capRings) {
            frame(n - 1, t, a, b);
            const double ang = (double(rows - i) / capRings) * kPi / 2.0;
            const double rr = pts.back().r * std::sin(ang);
            arcOut.push_back(acc + pts.back().r * std::cos(ang));
            return pts.back().p + t * pts.back().r * std::cos(ang) + rr * (b * flatten * std::cos(ph) + a * std::sin(ph));
        }
        const int k = i - capRings;
        frame(k, t, a, b);
        arcOut.push_back(arc[size_t(k)]);
        return pts[size_t(k)].p + pts[size_t(k)].r * (b * flatten * std::cos(ph) + a * std::sin(ph));
    });
    for (size_t i = r.v0; i < r.v1; ++i) s.v[i].aux = arcOut[i - r.v0];
    return r;
}

// Loft: elliptical superellipse rings stacked along Y, from a profile of keys (y, rx, rz, zc),
// interpolated smoothly; closed with pole vertices top and bottom.
struct LoftKey {
    double y, rx, rz, zc;
};

Range add_loft(Soup& s, const std::vector<LoftKey>& keys, int rows, int cols, int prim, double boxy) {
    auto at = [&](double y) {
        for (size_t k = 0; k + 1 < keys.size(); ++k)
            if (y <= keys[k + 1].y) {
                const double t = smoothstep(keys[k].y, keys[k + 1].y, y);
                return LoftKey{y, mix(keys[k].rx, keys[k + 1].rx, t), mix(keys[k].rz, keys[k + 1].rz, t),
                               mix(keys[k].zc, keys[k + 1].zc, t)};
            }
        return keys.back();
    };
    const double y0 = keys.front().y, y1 = keys.back().y;
    return add_latlong(s, rows, cols, prim, [&](double u, double v) {
        const double y = mix(y1, y0, u);
        LoftKey k = at(y);
        // Round the ends: shrink the first and last 12% of the height like a capsule.
        const double h = y1 - y0, e = 0.12 * h;
        double shrink = 1.0;
        if (y > y1 - e) shrink = std::sqrt(std::max(0.0, 1.0 - std::pow((y - (y1 - e)) / e, 2.0)));
        if (y < y0 + e) shrink = std::sqrt(std::max(0.0, 1.0 - std::pow(((y0 + e) - y) / e, 2.0)));
        if (u == 0.0 || u == 1.0) shrink = 0.0;
        const double ph = v * 2.0 * kPi;
        auto sp = [&](double x) { return std::copysign(std::pow(std::abs(x), boxy), x); };
        return dvec3{k.rx * shrink * sp(std::sin(ph)), y, k.zc + k.rz * shrink * sp(std::cos(ph))};
    });
}

// ------------------------------------------------------------------------------------------------
// Skinning helpers
// ------------------------------------------------------------------------------------------------

// Normalises and keeps the 4 largest influences. The last kept weight is 1 minus the others in
// float, so the stored float weights sum to 1 as exactly as the validator checks.
void set_weights(Vert& v, std::vector<std::pair<int, double>> infl) {
    std::map<int, double> merged;
    for (auto& [j, w] : infl)
        if (w > 1e-4) merged[j] += w;
    std::vector<std::pair<int, double>> list(merged.begin(), merged.end());
    std::stable_sort(list.begin(), list.end(), [](auto& a, auto& b) { return a.second > b.second; });
    if (list.size() > 4) list.resize(4);
    // Drop tiny leftovers so every stored joint carries a visible share (>= 1%).
    while (list.size() > 1 && list.back().second < 0.01 * list.front().second) list.pop_back();
    double sum = 0.0;
    for (auto& p : list) sum += p.second;
    v.j = {0, 0, 0, 0};
    v.w = {0, 0, 0, 0};
    float fsum = 0.0f;
    for (size_t i = 0; i < list.size(); ++i) {
        v.j[i] = list[i].first;
        const float fw = i + 1 == list.size() ? 1.0f - fsum : float(list[i].second / sum);
        v.w[i] = double(fw);
        fsum += fw;
    }
}

void weight_all(Soup& s, Range r, int joint) {
    for (size_t i = r.v0; i < r.v1; ++i) set_weights(s.v[i], {{joint, 1.0}});
}

// Blend along a chain of joints by a scalar coordinate (arc length or height): joint k owns
// [edges[k], edges[k+1]); across each edge the weight crossfades over +-blend.
std::vector<std::pair<int, double>> chain_weights(double x, const std::vector<int>& joints,
                                                  const std::vector<double>& edges, double blend) {
    std::vector<std::pair<int, double>> out;
    // edges has joints.size()-1 entries: boundary between joints[k] and joints[k+1].
    double remaining = 1.0;
    for (size_t k = 0; k < edges.size(); ++k) {
        const double t = smoothstep(edges[k] - blend, edges[k] + blend, x);
        out.push_back({joints[k], remaining * (1.0 - t)});
        remaining *= t;
    }
    out.push_back({joints.back(), remaining});
    return out;
}

// Jaw share of a face vertex. Lens-shaped along the lip seam (full at the centre, a third at the
// corners) so a jaw rotation opens an almond rather than a slot; full on the chin; zero behind the
// hinge and above the mouth.
double jaw_weight(const dvec3& p, int tag, const Skeleton& sk) {
    if (tag == TagTeethLower) return 1.0;
    const double dy = p.y - kMouthY;
    const double ax = std::abs(p.x);
    const double lens = ax < kMouthHalfWidth ? 0.35 + 0.65 * (1.0 - std::pow(ax / kMouthHalfWidth, 2.0))
                                             : 0.35 * std::exp(-std::pow((ax - kMouthHalfWidth) / 0.02, 2.0));
    const double front = smoothstep(sk.world[Jaw].z - 0.03, sk.world[Jaw].z + 0.05, p.z);
    if (tag == TagLipUpper) return 0.0;
    if (tag == TagLipLower) return lens * front;
    if (tag == TagMouthInside) return smoothstep(0.004, -0.006, dy) * front;
    if (dy > 1e-9) return 0.0;
    if (dy > -1e-9) return lens * front;
    return mix(lens, 1.0, smoothstep(0.0, -0.02, dy)) * front;
}

// ------------------------------------------------------------------------------------------------
// Head
// ------------------------------------------------------------------------------------------------

// The head as a deformed ellipsoid in polar coordinates (theta from +Y, phi from +Z towards +X).
// Deformations keep y = f(theta) only, so the mouth seam can be one exact row of the grid.
dvec3 head_surface(double theta, double phi, double inflate) {
    const double yn = std::cos(theta);
    const double xs = std::sin(theta) * std::sin(phi), zs = std::sin(theta) * std::cos(phi);
    // Narrower jaw and a slightly forward chin read as a face rather than an egg.
    const double taper = 1.0 - 0.20 * smoothstep(0.0, -1.0, yn);
    const double chin = zs > 0.0 ? 1.0 + 0.06 * smoothstep(-0.4, -0.85, yn) * zs : 1.0;
    const dvec3 r = kHeadRadii + dvec3(inflate);
    return kHeadCentre + dvec3{r.x * taper * xs, r.y * yn, r.z * chin * zs};
}

// Primitive keys. Each becomes one glTF primitive; several can share a material.
enum Prim : int {
    // face mesh
    PHeadSkin, PLips, PLids, PEyeWhite, PIris, PPupil, PBrows, PHair, PMouthInside, PTeeth, PFaceExtras,
    // body mesh
    PBodySkin, PShirt, PTrousers, PShoes,
    kPrimCount
};

enum Material : int { MSkin, MLips, MShirt, MTrousers, MShoes, MEyeWhite, MIris, MPupil, MHair, MMouth, MTeeth, kMatCount };

const std::array<int, kPrimCount> kPrimMaterial = {MSkin, MLips, MSkin, MEyeWhite, MIris, MPupil, MHair, MHair,
                                                   MMouth, MTeeth, MSkin, MSkin, MShirt, MTrousers, MShoes};

// Head skin with a lip seam: the seam row is duplicated between the mouth corners (an upper copy
// skinned to Head, a lower copy partly to Jaw), so opening the jaw opens a real hole into the mouth.
void add_head(Soup& s, const Skeleton& sk) {
    const int rows = 64, cols = 96;
    const double thetaMouth = std::acos((kMouthY - kHeadCentre.y) / kHeadRadii.y);
    const int im = int(std::lround(rows * thetaMouth / kPi));
    auto theta_of = [&](int i) {
        return i <= im ? thetaMouth * i / im : thetaMouth + (kPi - thetaMouth) * (i - im) / (rows - im);
    };
    auto phi_of = [&](int j) { return 2.0 * kPi * j / cols; };
    const double taperM = 1.0 - 0.20 * smoothstep(0.0, -1.0, std::cos(thetaMouth));
    const double phiM = std::asin(kMouthHalfWidth / (kHeadRadii.x * taperM * std::sin(thetaMouth)));
    const int jm = int(std::floor(phiM / (2.0 * kPi / cols) + 0.5));  // corner column index (+-)
    auto signed_col = [&](int j) { return j > cols / 2 ? j - cols : j; };

    const size_t base = s.v.size(), t0 = s.t.size();
    auto shape = [&](int i, int j) {
        dvec3 p = head_surface(theta_of(i), phi_of(j), 0.0);
        const int sj = signed_col(j);
        const double across = std::abs(double(sj)) / (jm + 1.5);
        if (across < 1.0) {
            const double lipAmt = 1.0 - across * across;
            // A crease at the seam and slightly full lips either side make the closed mouth readable.
            double scale = 0.0;
            if (i == im) scale = -0.022 * lipAmt;
            else if (std::abs(i - im) == 1) scale = 0.008 * lipAmt;
            // Radial in x/z only: every row must keep its exact height (the jaw field keys on it).
            p.x = kHeadCentre.x + (p.x - kHeadCentre.x) * (1.0 + scale);
            p.z = kHeadCentre.z + (p.z - kHeadCentre.z) * (1.0 + scale);
        }
        return p;
    };
    std::vector<std::vector<uint32_t>> upper(size_t(rows + 1)), lower(size_t(rows + 1));
    auto push = [&](dvec3 p, int tag) {
        Vert v;
        v.p = p;
        v.tag = tag;
        s.v.push_back(v);
        return uint32_t(s.v.size() - 1);
    };
    for (int i = 0; i <= rows; ++i) {
        const int n = (i == 0 || i == rows) ? 1 : cols;
        for (int j = 0; j < n; ++j) {
            const dvec3 p = shape(i, j);
            const bool seam = i == im && std::abs(signed_col(j)) < jm;
            const uint32_t a = push(p, seam ? TagLipUpper : TagHead);
            upper[size_t(i)].push_back(a);
            lower[size_t(i)].push_back(seam ? push(p, TagLipLower) : a);
        }
    }
    // Quads between row i (use its lower copies) and row i+1 (use its upper copies).
    auto idx = [&](int i, int j, bool below) {
        const auto& row = below ? lower[size_t(i)] : upper[size_t(i)];
        return row.size() == 1 ? row[0] : row[size_t(((j % cols) + cols) % cols)];
    };
    for (int i = 0; i < rows; ++i) {
        for (int j = 0; j < cols; ++j) {
            const int sj = signed_col(j), sj1 = signed_col((j + 1) % cols);
            const bool inMouth = std::max(std::abs(sj), std::abs(sj1)) <= jm + 1;
            const bool lip = inMouth && (i == im - 1 || i == im);
            const int prim = lip ? PLips : PHeadSkin;
            const uint32_t a = idx(i, j, true), b = idx(i + 1, j, false), c = idx(i + 1, j + 1, false),
                           d = idx(i, j + 1, true);
            if (i == 0) s.t.push_back({{a, b, c}, prim});
            else if (i == rows - 1) s.t.push_back({{a, b, d}, prim});
            else {
                s.t.push_back({{a, b, c}, prim});
                s.t.push_back({{a, c, d}, prim});
            }
        }
    }
    Range r{base, s.v.size()};
    compute_normals(s, r, t0);
    for (size_t k = r.v0; k < r.v1; ++k) {
        Vert& v = s.v[k];
        const double wj = jaw_weight(v.p, v.tag, sk);
        // The back of the skull base follows the neck a little so a nod does not crease the nape.
        set_weights(v, {{Head, 1.0 - wj}, {Jaw, wj}});
    }
}

void add_eyes(Soup& s, const Skeleton& sk) {
    for (int side = 0; side < 2; ++side) {
        const int joint = side == 0 ? Eye_L : Eye_R;
        const dvec3 c = sk.world[size_t(joint)];
        // Pole on +Z so the iris and pupil are concentric caps around the gaze axis.
        auto cap = [&](double radius, double maxAngle, int rings, int prim, int tag) {
            Range r = add_latlong(s, rings, 40, prim, [&](double u, double v) {
                const double a = u * maxAngle, ph = v * 2.0 * kPi;
                // Close the cap's open edge with a flat ring (u == 1 -> pole of radius 0 at the rim
                // plane) so the cap is a watertight lens.
                if (u >= 1.0) return c + dvec3{0, 0, radius * std::cos(maxAngle) * 0.98};
                return c + radius * dvec3{std::sin(a) * std::sin(ph), std::sin(a) * std::cos(ph), std::cos(a)};
            }, true);
            weight_all(s, r, joint);
            for (size_t i = r.v0; i < r.v1; ++i) s.v[i].tag = tag;
        };
        cap(kEyeRadius, kPi, 20, PEyeWhite, TagNone);
        cap(kEyeRadius * 1.006, deg(30.0), 8, PIris, side == 0 ? TagIris_L : TagIris_R);
        cap(kEyeRadius * 1.012, deg(13.0), 5, PPupil, side == 0 ? TagIris_L : TagIris_R);
    }
}

// Lid geometry: a shell around the eyeball parameterised by beta (angle from the eye's X axis, so
// both lids meet at the eye corners) and alpha (angle from +Y over the front towards -Y).
constexpr double kLidBack = -35.0, kLidUpperRest = 57.0, kLidUpperClosed = 104.0;
constexpr double kLidLowerBack = 215.0, kLidLowerRest = 122.0, kLidLowerClosed = 98.0;
constexpr double kLidRadius = kEyeRadius * 1.13;

dvec3 lid_point(const dvec3& c, double beta, double alpha, double radius) {
    return c + radius * dvec3{std::cos(beta), std::sin(beta) * std::cos(alpha), std::sin(beta) * std::sin(alpha)};
}

void add_lids(Soup& s, const Skeleton& sk) {
    for (int side = 0; side < 2; ++side) {
        const int joint = side == 0 ? Eye_L : Eye_R;
        const dvec3 c = sk.world[size_t(joint)];
        for (int lid = 0; lid < 2; ++lid) {
            const bool upper = lid == 0;
            const double a0 = deg(upper ? kLidBack : kLidLowerBack), a1 = deg(upper ? kLidUpperRest : kLidLowerRest);
            const double radius = upper ? kLidRadius : kLidRadius * 0.985;
            const int nb = 24, na = 14;
            const size_t base = s.v.size(), t0 = s.t.size();
            for (int ib = 0; ib <= nb; ++ib)
                for (int ia = 0; ia <= na; ++ia) {
                    const double beta = deg(12.0) + (kPi - deg(24.0)) * ib / nb;
                    const double alpha = mix(a0, a1, double(ia) / na);
                    Vert v;
                    v.p = lid_point(c, beta, alpha, radius);
                    v.tag = side == 0 ? TagLid_L : TagLid_R;
                    v.aux = upper ? 1.0 : -1.0;
                    s.v.push_back(v);
                }
            for (int ib = 0; ib < nb; ++ib)
                for (int ia = 0; ia < na; ++ia) {
                    const uint32_t a = uint32_t(base + size_t(ib * (na + 1) + ia));
                    const uint32_t b = a + uint32_t(na + 1);
                    // Winding chosen so the outward side faces away from the eyeball.
                    s.t.push_back({{a, b + 1, a + 1}, PLids});
                    s.t.push_back({{a, b, b + 1}, PLids});
                }
            Range r{base, s.v.size()};
            compute_normals(s, r, t0);
            weight_all(s, r, Head);  // lids follow the head, not the eyeball
        }
    }
}

// Point on the face surface at a given (x, y), pushed out by `out` along the head radial direction.
dvec3 face_point(double x, double y, double out) {
    const double ct = std::clamp((y - kHeadCentre.y) / kHeadRadii.y, -1.0, 1.0);
    const double theta = std::acos(ct);
    const double taper = 1.0 - 0.20 * smoothstep(0.0, -1.0, ct);
    const double phi = std::asin(std::clamp(x / (kHeadRadii.x * taper * std::sin(theta)), -1.0, 1.0));
    return head_surface(theta, phi, out);
}

void add_brows(Soup& s) {
    for (int side = 0; side < 2; ++side) {
        const double sx = side == 0 ? 1.0 : -1.0;
        std::vector<TubePoint> path;
        const int n = 6;
        for (int k = 0; k <= n; ++k) {
            const double u = double(k) / n;
            const double x = mix(0.012, 0.060, u);
            // Arched: highest a little outside the middle, drooping at the outer end.
            const double y = kEyeY + 0.027 + 0.006 * std::sin(u * kPi * 0.9) - 0.004 * u * u;
            path.push_back({face_point(sx * x, y, 0.004), 0.0042 * (1.0 - 0.45 * u)});
        }
        if (side == 1) std::reverse(path.begin(), path.end());
        Range r = add_tube(s, path, 10, PBrows, 4, {0, 1, 0}, 0.55);
        const double total = r.v1 > r.v0 ? s.v[r.v1 - 1].aux : 1.0;
        for (size_t i = r.v0; i < r.v1; ++i) {
            Vert& v = s.v[i];
            const double u = clamp01(v.aux / total);
            v.aux = side == 0 ? u : 1.0 - u;  // 0 at the inner end for both brows
            v.tag = side == 0 ? TagBrow_L : TagBrow_R;
            set_weights(v, {{Head, 1.0}});
        }
    }
}

void add_hair(Soup& s) {
    // A cap over the skull whose hairline sits high at the forehead and low at the nape.
    Range r = add_latlong(s, 30, 72, PHair, [&](double u, double v) {
        const double phi = v * 2.0 * kPi;
        const double limit = deg(54.0) + deg(66.0) * (1.0 - std::cos(phi)) * 0.5;
        const double theta = u * limit;
        const double tuft = 0.006 * std::pow(std::sin(u * kPi), 2.0);  // a little volume
        return head_surface(theta, phi, 0.006 + tuft);
    });
    weight_all(s, r, Head);
}

void add_face_extras(Soup& s, const Skeleton& sk) {
    // Nose: a soft wedge sitting on the face between the eyes and the mouth.
    const dvec3 nb = face_point(0.0, 1.565, -0.004);
    Range nose = add_ellipsoid(s, nb + dvec3{0, 0, 0.004}, {0.011, 0.019, 0.014}, 12, 20, PFaceExtras);
    weight_all(s, nose, Head);
    for (int side = 0; side < 2; ++side) {
        const double sx = side == 0 ? 1.0 : -1.0;
        Range ear = add_ellipsoid(s, {sx * 0.084, 1.578, -0.008}, {0.008, 0.024, 0.015}, 12, 18, PFaceExtras);
        weight_all(s, ear, Head);
    }
    // Mouth cavity: a dark sack just behind the lips; its lower half rides the jaw so the opening
    // always shows darkness instead of the head's back faces.
    const dvec3 front = face_point(0.0, kMouthY, 0.0);
    Range cav = add_ellipsoid(s, {0.0, kMouthY + 0.001, front.z - 0.032}, {0.024, 0.016, 0.026}, 16, 24, PMouthInside);
    for (size_t i = cav.v0; i < cav.v1; ++i) {
        Vert& v = s.v[i];
        v.tag = TagMouthInside;
        const double wj = jaw_weight(v.p, v.tag, sk);
        set_weights(v, {{Head, 1.0 - wj}, {Jaw, wj}});
    }
    // Teeth: two flattened arcs just inside the lips, seen when the mouth opens.
    for (int k = 0; k < 2; ++k) {
        const bool up = k == 0;
        Range t = add_ellipsoid(s, {0.0, kMouthY + (up ? 0.0022 : -0.0050), front.z - 0.014},
                                {0.019, 0.0042, 0.008}, 8, 24, PTeeth);
        for (size_t i = t.v0; i < t.v1; ++i) {
            Vert& v = s.v[i];
            v.tag = up ? TagNone : TagTeethLower;
            set_weights(v, {{up ? Head : Jaw, 1.0}});
        }
    }
}

// ------------------------------------------------------------------------------------------------
// Body
// ------------------------------------------------------------------------------------------------

void add_body(Soup& s, const Skeleton& sk) {
    const auto& w = sk.world;
    // Torso (shirt): hips to the base of the neck.
    Range torso = add_loft(s,
                           {{0.88, 0.150, 0.102, 0.0}, {0.98, 0.146, 0.098, 0.0}, {1.10, 0.138, 0.092, 0.0},
                            {1.25, 0.156, 0.100, 0.0}, {1.36, 0.172, 0.094, -0.005}, {1.43, 0.150, 0.080, -0.01},
                            {1.47, 0.060, 0.050, -0.01}},
                           48, 48, PShirt, 0.8);
    for (size_t i = torso.v0; i < torso.v1; ++i) {
        Vert& v = s.v[i];
        auto infl = chain_weights(v.p.y, {Hips, Spine, Chest, Neck}, {1.0, 1.16, 1.45}, 0.05);
        // The shoulder tops follow the clavicles so shrugs and raised arms lift them.
        const double sh = smoothstep(0.09, 0.16, std::abs(v.p.x)) * smoothstep(1.28, 1.38, v.p.y);
        for (auto& p : infl) p.second *= 1.0 - 0.8 * sh;
        infl.push_back({v.p.x > 0 ? Shoulder_L : Shoulder_R, 0.8 * sh});
        set_weights(v, infl);
    }
    // Pelvis (trousers).
    Range pelvis = add_loft(s, {{0.83, 0.100, 0.080, 0.0}, {0.88, 0.140, 0.094, 0.0}, {0.96, 0.140, 0.094, 0.0},
                                {1.00, 0.136, 0.092, 0.0}},
                            16, 48, PTrousers, 0.85);
    for (size_t i = pelvis.v0; i < pelvis.v1; ++i) {
        Vert& v = s.v[i];
        const double leg = smoothstep(0.88, 0.80, v.p.y) * smoothstep(0.01, 0.06, std::abs(v.p.x));
        set_weights(v, {{Hips, 1.0 - leg}, {v.p.x > 0 ? UpperLeg_L : UpperLeg_R, leg}});
    }
    // Neck.
    Range neck = add_tube(s, {{w[Chest] + dvec3{0, 0.17, -0.01}, 0.045}, {w[Head] + dvec3{0, 0.0, 0.0}, 0.042}}, 24,
                          PBodySkin, 8);
    for (size_t i = neck.v0; i < neck.v1; ++i) {
        Vert& v = s.v[i];
        set_weights(v, chain_weights(v.p.y, {Chest, Neck, Head}, {1.42, 1.52}, 0.03));
    }
    for (int side = 0; side < 2; ++side) {
        const double sx = side == 0 ? 1.0 : -1.0;
        const dvec3 mirror{sx, 1, 1};
        const int sh = side == 0 ? Shoulder_L : Shoulder_R;
        const dvec3 U = w[size_t(sh + 1)], E = w[size_t(sh + 2)], W = w[size_t(sh + 3)];
        const dvec3 d = kArmDir * mirror;
        // Sleeve from the shoulder ball to the wrist.
        Range arm = add_tube(s, {{U, 0.050}, {E, 0.041}, {W, 0.033}}, 20, PShirt, 10);
        for (size_t i = arm.v0; i < arm.v1; ++i) {
            Vert& v = s.v[i];
            set_weights(v, chain_weights(v.aux, {sh, sh + 1, sh + 2, sh + 3}, {0.0, kUpperArmLen, kUpperArmLen + kForeArmLen},
                                         0.04));
        }
        // Hand: a mitten with the palm facing the thigh and the thumb forward.
        const dvec3 palmNormal = glm::normalize(glm::cross(d, dvec3{0, 0, 1})) * sx;  // towards the body
        auto hand_pt = [&](double along, double wide, double thick) {
            return W + d * along + dvec3{0, 0, 1} * wide + palmNormal * thick;
        };
        const size_t h0 = s.v.size();
        Range palm = add_latlong(s, 14, 24, PBodySkin, [&](double u, double v) {
            const dvec3 q = sphere_dir_y(u, v);
            auto sp = [](double x) { return std::copysign(std::pow(std::abs(x), 0.7), x); };
            // local: y along the hand, x across (thumb side +Z), z thickness
            const double along = 0.085 + 0.085 * sp(-q.y) * (q.y < 0 ? 1.0 : 0.9);
            const double wide = 0.042 * sp(q.x) * (1.0 - 0.25 * smoothstep(0.0, 1.0, -q.y));
            const double thick = 0.021 * sp(q.z) * (1.0 - 0.35 * smoothstep(0.0, 1.0, -q.y));
            return hand_pt(along, wide, thick);
        });
        (void)palm;
        Range thumb = add_tube(s, {{hand_pt(0.035, 0.028, -0.004), 0.012}, {hand_pt(0.075, 0.052, -0.010), 0.010},
                                   {hand_pt(0.105, 0.058, -0.012), 0.009}},
                               12, PBodySkin, 4, d);
        (void)thumb;
        for (size_t i = h0; i < s.v.size(); ++i) set_weights(s.v[i], {{sh + 3, 1.0}});
        // Legs (trousers) and shoes.
        const int ul = side == 0 ? UpperLeg_L : UpperLeg_R;
        const dvec3 H = w[size_t(ul)], K = w[size_t(ul + 1)], A = w[size_t(ul + 2)];
        Range leg = add_tube(s, {{H + dvec3{0, 0.05, 0}, 0.078}, {H + dvec3{0, -0.08, 0}, 0.072}, {K, 0.056},
                                 {A + dvec3{0, 0.02, 0}, 0.046}},
                             24, PTrousers, 8, {0, 0, 1});
        for (size_t i = leg.v0; i < leg.v1; ++i) {
            Vert& v = s.v[i];
            set_weights(v, chain_weights(v.p.y, {ul + 2, ul + 1, ul}, {A.y + 0.04, K.y}, 0.04));
        }
        (void)mirror;
        Range shoe = add_ellipsoid(s, A + dvec3{0, -0.045, 0.05}, {0.05, 0.048, 0.125}, 14, 28, PShoes, 0.55);
        for (size_t i = shoe.v0; i < shoe.v1; ++i) {
            Vert& v = s.v[i];
            v.p.y = std::max(v.p.y, 0.0);  // flat sole at y = 0
        }
        compute_normals(s, shoe, s.t.size() - 2 * 28 * 13);
        weight_all(s, shoe, ul + 2);
    }
}

// ------------------------------------------------------------------------------------------------
// Morph targets
// ------------------------------------------------------------------------------------------------

const std::vector<std::string> kTargetNames = {
    "jawOpen", "mouthFunnel", "mouthPucker", "mouthClose",
    "eyeBlinkLeft", "eyeBlinkRight",
    "browInnerUp", "browOuterUpLeft", "browOuterUpRight", "browDownLeft", "browDownRight",
    "eyeLookUpLeft", "eyeLookUpRight", "eyeLookDownLeft", "eyeLookDownRight",
    "eyeLookInLeft", "eyeLookInRight", "eyeLookOutLeft", "eyeLookOutRight",
    "viseme_aa", "viseme_E", "viseme_I", "viseme_O", "viseme_U"};

// A mouth shape as a handful of physical parameters; every mouth target is one of these, so they
// combine sensibly when a lip-sync layer mixes them.
struct MouthShape {
    double jawDeg = 0;     // chin/lower lip rotation about the jaw hinge (+X opens)
    double upper = 0;      // upper lip raise (m)
    double lower = 0;      // extra lower lip drop (m)
    double widen = 0;      // relative change of mouth width (+ spread, - round)
    double forward = 0;    // lip protrusion (m)
    double close = 0;      // 1 = pull the lower lip up to meet the upper one when the jaw is open
};

dvec3 mouth_delta(const MouthShape& m, const Vert& v, const Skeleton& sk) {
    if (v.tag != TagHead && v.tag != TagLipUpper && v.tag != TagLipLower && v.tag != TagMouthInside &&
        v.tag != TagTeethLower)
        return dvec3(0.0);
    dvec3 d(0.0);
    const dvec3 pivot = sk.world[Jaw];
    const double wj = jaw_weight(v.p, v.tag, sk);
    if (m.jawDeg != 0.0 && wj > 0.0) {
        const dquat q = glm::angleAxis(deg(m.jawDeg), dvec3{1, 0, 0});
        d += wj * (q * (v.p - pivot) + pivot - v.p);
    }
    if (v.tag == TagTeethLower || v.tag == TagMouthInside) return d;
    // Lip region falloff: strongest on the lips, fading over the cheeks and chin, front only.
    const double dy = v.p.y - kMouthY;
    const double ax = std::abs(v.p.x);
    const bool below = v.tag == TagLipLower || (v.tag == TagHead && dy < -1e-9);
    const double frontness = smoothstep(0.02, 0.06, v.p.z - kHeadCentre.z);
    const double fall = std::exp(-std::pow(v.p.x / (1.7 * kMouthHalfWidth), 2.0) - std::pow(dy / 0.016, 2.0)) * frontness;
    const double lens = clamp01(1.0 - std::pow(ax / (1.15 * kMouthHalfWidth), 2.0));
    const double lipBand = std::exp(-std::pow(dy / 0.007, 2.0)) * fall;
    d.x += m.widen * v.p.x * fall;
    d.z += m.forward * lipBand * (1.0 - 0.5 * std::pow(ax / (1.6 * kMouthHalfWidth), 2.0));
    if (below) d.y -= m.lower * lens * fall;
    else if (v.tag != TagLipLower) d.y += m.upper * lens * fall;
    if (m.close > 0.0 && below) {
        // Cancel the jaw drop of the lower lip (a jawOpen of 1 at the default angle).
        const dquat q = glm::angleAxis(deg(18.0), dvec3{1, 0, 0});
        const dvec3 open = wj * (q * (v.p - pivot) + pivot - v.p);
        d -= m.close * open * std::exp(-std::pow(dy / 0.006, 2.0));
    }
    return d;
}

dvec3 blink_delta(const Vert& v, int eyeTag, const Skeleton& sk) {
    if (v.tag != eyeTag) return dvec3(0.0);
    const dvec3 c = sk.world[v.tag == TagLid_L ? Eye_L : Eye_R];
    const dvec3 q = v.p - c;
    const double radius = glm::length(q);
    const double beta = std::acos(std::clamp(q.x / radius, -1.0, 1.0));
    const double alpha = std::atan2(q.z, q.y);  // from +Y towards +Z
    double a = alpha;
    if (v.aux > 0) {
        const double b = deg(kLidBack), r0 = deg(kLidUpperRest), r1 = deg(kLidUpperClosed);
        a = b + (alpha - b) * (r1 - b) / (r0 - b);
    } else {
        double al = alpha < 0 ? alpha + 2 * kPi : alpha;  // lower lid spans past 180 degrees
        const double b = deg(kLidLowerBack), r0 = deg(kLidLowerRest), r1 = deg(kLidLowerClosed);
        al = b + (al - b) * (r1 - b) / (r0 - b);
        a = al;
    }
    return lid_point(c, beta, a, radius) - v.p;
}

dvec3 brow_delta(const Vert& v, int browTag, double innerUp, double outerUp, double down) {
    if (v.tag != browTag) return dvec3(0.0);
    const double u = v.aux;  // 0 inner .. 1 outer
    const double sx = v.tag == TagBrow_L ? 1.0 : -1.0;
    dvec3 d(0.0);
    d.y += innerUp * 0.011 * std::pow(1.0 - u, 1.3);
    d.y += outerUp * 0.011 * std::pow(u, 1.3);
    // A frown lowers the whole brow and pulls the inner end towards the nose.
    d.y -= down * 0.007 * (1.0 - 0.4 * u);
    d.x -= down * sx * 0.003 * (1.0 - u);
    d.z += down * 0.0015 * (1.0 - u);
    return d;
}

// Gaze as a morph: the iris and pupil rotate over the eyeball (the Eye_* joints can be used instead).
dvec3 look_delta(const Vert& v, int irisTag, double pitchDeg, double yawDeg, const Skeleton& sk) {
    if (v.tag != irisTag) return dvec3(0.0);
    const dvec3 c = sk.world[irisTag == TagIris_L ? Eye_L : Eye_R];
    const dquat q = glm::angleAxis(deg(yawDeg), dvec3{0, 1, 0}) * glm::angleAxis(deg(pitchDeg), dvec3{1, 0, 0});
    return q * (v.p - c) + c - v.p;
}

dvec3 target_delta(size_t target, const Vert& v, const Skeleton& sk) {
    const std::string& n = kTargetNames[target];
    // Look angles: positive yaw turns the gaze to the character's left (+X); negative pitch looks up.
    constexpr double kLookUp = 22.0, kLookDown = 25.0, kLookSide = 28.0;
    if (n == "jawOpen") return mouth_delta({18.0, 0.0, 0.0, -0.05, 0.0, 0.0}, v, sk);
    if (n == "mouthFunnel") return mouth_delta({4.0, 0.003, 0.003, -0.30, 0.008, 0.0}, v, sk);
    if (n == "mouthPucker") return mouth_delta({0.0, 0.0, 0.0, -0.45, 0.011, 0.0}, v, sk);
    if (n == "mouthClose") return mouth_delta({0.0, 0.0, 0.0, 0.0, 0.0, 1.0}, v, sk);
    if (n == "viseme_aa") return mouth_delta({15.0, 0.003, 0.002, 0.05, 0.0, 0.0}, v, sk);
    if (n == "viseme_E") return mouth_delta({7.0, 0.002, 0.001, 0.22, 0.0, 0.0}, v, sk);
    if (n == "viseme_I") return mouth_delta({3.0, 0.001, 0.0015, 0.30, 0.0, 0.0}, v, sk);
    if (n == "viseme_O") return mouth_delta({10.0, 0.002, 0.002, -0.32, 0.007, 0.0}, v, sk);
    if (n == "viseme_U") return mouth_delta({3.0, 0.0, 0.0, -0.42, 0.010, 0.0}, v, sk);
    if (n == "eyeBlinkLeft") return blink_delta(v, TagLid_L, sk);
    if (n == "eyeBlinkRight") return blink_delta(v, TagLid_R, sk);
    if (n == "browInnerUp") return brow_delta(v, TagBrow_L, 1, 0, 0) + brow_delta(v, TagBrow_R, 1, 0, 0);
    if (n == "browOuterUpLeft") return brow_delta(v, TagBrow_L, 0, 1, 0);
    if (n == "browOuterUpRight") return brow_delta(v, TagBrow_R, 0, 1, 0);
    if (n == "browDownLeft") return brow_delta(v, TagBrow_L, 0, 0, 1);
    if (n == "browDownRight") return brow_delta(v, TagBrow_R, 0, 0, 1);
    if (n == "eyeLookUpLeft") return look_delta(v, TagIris_L, -kLookUp, 0, sk);
    if (n == "eyeLookUpRight") return look_delta(v, TagIris_R, -kLookUp, 0, sk);
    if (n == "eyeLookDownLeft") return look_delta(v, TagIris_L, kLookDown, 0, sk);
    if (n == "eyeLookDownRight") return look_delta(v, TagIris_R, kLookDown, 0, sk);
    // "In" is towards the nose: -X for the left eye, +X for the right eye.
    if (n == "eyeLookInLeft") return look_delta(v, TagIris_L, 0, -kLookSide, sk);
    if (n == "eyeLookInRight") return look_delta(v, TagIris_R, 0, kLookSide, sk);
    if (n == "eyeLookOutLeft") return look_delta(v, TagIris_L, 0, kLookSide, sk);
    if (n == "eyeLookOutRight") return look_delta(v, TagIris_R, 0, -kLookSide, sk);
    return dvec3(0.0);
}

// ------------------------------------------------------------------------------------------------
// Clips
// ------------------------------------------------------------------------------------------------

struct Pose {
    std::map<int, dquat> rot;     // local rotation per joint (absent = rest)
    dvec3 hipsOffset{0.0};        // translation of Hips from its rest position
};

struct Key {
    double t;
    Pose pose;
};

struct Clip {
    std::string name;
    double duration = 0;
    double stroke = 0;
    std::vector<int> joints;          // nodes the clip may touch (its character set)
    std::vector<Pose> frames;         // sampled at kFps, frames.size() == round(duration*kFps)+1
    bool translatesHips = false;
};

constexpr int kFps = 30;

dquat euler(double pitchDeg, double yawDeg, double rollDeg) {
    return glm::angleAxis(deg(yawDeg), dvec3{0, 1, 0}) * glm::angleAxis(deg(pitchDeg), dvec3{1, 0, 0}) *
           glm::angleAxis(deg(rollDeg), dvec3{0, 0, 1});
}

dquat rotation_between(dvec3 a, dvec3 b) {
    a = glm::normalize(a);
    b = glm::normalize(b);
    const double c = glm::dot(a, b);
    const dvec3 axis = glm::cross(a, b);
    const double s = glm::length(axis);
    if (s < 1e-12) return dquat(1, 0, 0, 0);  // never asked for a 180-degree flip here
    return glm::angleAxis(std::atan2(s, c), axis / s);
}

dquat slerp_short(dquat a, dquat b, double t) {
    if (glm::dot(a, b) < 0) b = -b;
    return glm::normalize(glm::slerp(a, b, t));
}

// Eased keyframe interpolation: each segment uses smoothstep timing, so motion settles into every
// key (the "ease in / ease out" an animator sets on each key) and starts and ends at rest velocity.
std::vector<Pose> sample_keys(const std::vector<Key>& keys, double duration) {
    const int n = int(std::lround(duration * kFps));
    std::vector<Pose> out;
    for (int f = 0; f <= n; ++f) {
        const double t = double(f) / kFps;
        size_t k = 0;
        while (k + 2 < keys.size() && t > keys[k + 1].t) ++k;
        const Key& a = keys[k];
        const Key& b = keys[k + 1];
        const double u = smoothstep(a.t, b.t, t);
        Pose p;
        std::vector<int> js;
        for (auto& [j, q] : a.pose.rot) js.push_back(j);
        for (auto& [j, q] : b.pose.rot) js.push_back(j);
        std::sort(js.begin(), js.end());
        js.erase(std::unique(js.begin(), js.end()), js.end());
        for (int j : js) {
            auto qa = a.pose.rot.count(j) ? a.pose.rot.at(j) : dquat(1, 0, 0, 0);
            auto qb = b.pose.rot.count(j) ? b.pose.rot.at(j) : dquat(1, 0, 0, 0);
            p.rot[j] = slerp_short(qa, qb, u);
        }
        p.hipsOffset = glm::mix(a.pose.hipsOffset, b.pose.hipsOffset, u);
        out.push_back(p);
    }
    return out;
}

// Head/neck pose split so the neck carries 40% of the motion, as in natural head movement.
Pose head_pose(double pitch, double yaw, double roll) {
    Pose p;
    p.rot[Neck] = euler(0.4 * pitch, 0.4 * yaw, 0.4 * roll);
    p.rot[Head] = euler(0.6 * pitch, 0.6 * yaw, 0.6 * roll);
    return p;
}

// Two-bone IK: returns (upper, lower) world rotations that put the end effector at `target`,
// bending towards `pole`. Rest limbs are straight, so the rest target gives identity.
std::pair<dquat, dquat> two_bone_ik(dvec3 root, dvec3 restDir, double l1, double l2, dvec3 target, dvec3 pole) {
    const dvec3 to = target - root;
    const double d = std::min(glm::length(to), l1 + l2 - 1e-9);
    const dvec3 u = glm::normalize(to);
    dvec3 v = pole - glm::dot(pole, u) * u;
    v = glm::normalize(v);
    const double cosA = std::clamp((l1 * l1 + d * d - l2 * l2) / (2 * l1 * d), -1.0, 1.0);
    const double sinA = std::sqrt(std::max(0.0, 1 - cosA * cosA));
    const dvec3 elbow = root + l1 * (cosA * u + sinA * v);
    const dquat w1 = rotation_between(restDir, elbow - root);
    const dquat w2 = rotation_between(w1 * restDir, root + u * d - elbow) * w1;
    return {w1, w2};
}

// Arm keypose from a wrist target and a fingertip aim point, in world space.
struct ArmGoal {
    dvec3 wrist;
    dvec3 aim;            // point the fingers point at
    dvec3 pole;           // elbow direction
    double clavicleUp = 0;  // degrees
};

void arm_pose(Pose& p, const Skeleton& sk, int side, const ArmGoal& g) {
    const double sx = side == 0 ? 1.0 : -1.0;
    const int sh = side == 0 ? Shoulder_L : Shoulder_R;
    const dvec3 mirror{sx, 1, 1};
    const dquat qs = glm::angleAxis(deg(sx * g.clavicleUp), dvec3{0, 0, 1});
    const dvec3 U = sk.world[size_t(sh)] + qs * (sk.world[size_t(sh + 1)] - sk.world[size_t(sh)]);
    const dvec3 rest = kArmDir * mirror;
    auto [w1, w2] = two_bone_ik(U, qs * rest, kUpperArmLen, kForeArmLen, g.wrist, g.pole);
    // Upper-arm world = qs * local; the IK works from the clavicle-rotated rest direction.
    const dquat wu = w1 * qs;
    const dquat wf = w2 * qs;
    const dquat wh = rotation_between(wf * rest, g.aim - g.wrist) * wf;
    p.rot[sh] = qs;
    p.rot[sh + 1] = glm::normalize(glm::inverse(qs) * wu);
    p.rot[sh + 2] = glm::normalize(glm::inverse(wu) * wf);
    p.rot[sh + 3] = glm::normalize(glm::inverse(wf) * wh);
}

// Simple FK arm pose for the beats and the idle pose: raise (towards T-pose), forward swing,
// elbow flex about the arm's own hinge, wrist flex. Mirrored for the right side.
void arm_fk(Pose& p, int side, double raise, double forward, double elbow, double wrist) {
    const double sx = side == 0 ? 1.0 : -1.0;
    const int sh = side == 0 ? Shoulder_L : Shoulder_R;
    const dvec3 d = kArmDir * dvec3{sx, 1, 1};
    // Hinge axis: rotating the forearm about d x Z by a positive angle swings it forwards (+Z).
    const dvec3 hinge = glm::normalize(glm::cross(d, dvec3{0, 0, 1}));
    p.rot[sh + 1] = glm::angleAxis(deg(-forward), dvec3{1, 0, 0}) * glm::angleAxis(deg(sx * raise), dvec3{0, 0, 1});
    p.rot[sh + 2] = glm::angleAxis(deg(elbow), hinge);
    p.rot[sh + 3] = glm::angleAxis(deg(wrist), hinge);
}

// Leg state for per-frame IK (feet stay planted while the hips move).
struct LegKey {
    double t;
    dvec3 hips{0.0};
    std::array<dvec3, 2> foot{dvec3(0.0), dvec3(0.0)};  // ankle offsets from rest
    std::array<double, 2> toe{0.0, 0.0};                // foot pitch, degrees (+ = toes down)
};

std::vector<Pose> sample_legs(const std::vector<LegKey>& keys, double duration, const Skeleton& sk) {
    const int n = int(std::lround(duration * kFps));
    std::vector<Pose> out;
    for (int f = 0; f <= n; ++f) {
        const double t = double(f) / kFps;
        size_t k = 0;
        while (k + 2 < keys.size() && t > keys[k + 1].t) ++k;
        const double u = smoothstep(keys[k].t, keys[k + 1].t, t);
        const LegKey& a = keys[k];
        const LegKey& b = keys[k + 1];
        Pose p;
        p.hipsOffset = glm::mix(a.hips, b.hips, u);
        for (int side = 0; side < 2; ++side) {
            const int ul = side == 0 ? UpperLeg_L : UpperLeg_R;
            const dvec3 foot = glm::mix(a.foot[size_t(side)], b.foot[size_t(side)], u);
            const double toe = mix(a.toe[size_t(side)], b.toe[size_t(side)], u);
            const bool rest = glm::length(foot - p.hipsOffset) < 1e-12 && glm::length(foot) < 1e-12 && toe == 0.0;
            if (rest) {
                p.rot[ul] = p.rot[ul + 1] = p.rot[ul + 2] = dquat(1, 0, 0, 0);
                continue;
            }
            const dvec3 H = sk.world[size_t(ul)] + p.hipsOffset;
            const dvec3 A = sk.world[size_t(ul + 2)] + foot;
            const double l1 = glm::length(sk.world[size_t(ul)] - sk.world[size_t(ul + 1)]);
            const double l2 = glm::length(sk.world[size_t(ul + 1)] - sk.world[size_t(ul + 2)]);
            auto [w1, w2] = two_bone_ik(H, {0, -1, 0}, l1, l2, A, {0, 0, 1});
            const dquat wfoot = glm::angleAxis(deg(toe), dvec3{1, 0, 0});
            p.rot[ul] = w1;
            p.rot[ul + 1] = glm::normalize(glm::inverse(w1) * w2);
            p.rot[ul + 2] = glm::normalize(glm::inverse(w2) * wfoot);
        }
        out.push_back(p);
    }
    return out;
}

std::vector<Clip> make_clips(const Skeleton& sk) {
    std::vector<Clip> clips;
    const std::vector<int> headSet = {Neck, Head};
    const std::vector<int> bodySet = {Hips, Spine, Chest};
    const std::vector<int> armSet = {Shoulder_L, UpperArm_L, ForeArm_L, Hand_L, Shoulder_R, UpperArm_R, ForeArm_R, Hand_R};
    const std::vector<int> legSet = {Hips, UpperLeg_L, LowerLeg_L, Foot_L, UpperLeg_R, LowerLeg_R, Foot_R};
    auto add = [&](std::string name, double dur, double stroke, const std::vector<int>& set, std::vector<Key> keys) {
        Clip c;
        c.name = std::move(name);
        c.duration = dur;
        c.stroke = stroke;
        c.joints = set;
        c.frames = sample_keys(keys, dur);
        clips.push_back(std::move(c));
    };
    auto H = [](double t, double pitch, double yaw, double roll) { return Key{t, head_pose(pitch, yaw, roll)}; };

    // Head set. Positive pitch = nod down (+X rotation), positive yaw = turn to the character's
    // left, negative roll = tilt towards the left shoulder.
    add("head_nod", 1.0, 0.30, headSet, {H(0, 0, 0, 0), H(0.30, 13, 0, 0), H(0.55, -3, 0, 0), H(0.78, 2, 0, 0), H(1.0, 0, 0, 0)});
    add("head_tilt_left", 1.4, 0.50, headSet, {H(0, 0, 0, 0), H(0.50, 2, 4, -13), H(0.90, 2, 4, -12), H(1.4, 0, 0, 0)});
    add("head_tilt_right", 1.4, 0.50, headSet, {H(0, 0, 0, 0), H(0.50, 2, -4, 13), H(0.90, 2, -4, 12), H(1.4, 0, 0, 0)});
    add("head_turn", 1.6, 0.55, headSet, {H(0, 0, 0, 0), H(0.55, 3, 28, -2), H(1.0, 3, 27, -2), H(1.6, 0, 0, 0)});
    add("head_shake", 1.5, 0.55, headSet,
        {H(0, 0, 0, 0), H(0.25, 1, 12, 0), H(0.55, 2, -15, 0), H(0.85, 1, 10, 0), H(1.15, 0, -4, 0), H(1.5, 0, 0, 0)});

    // Body set: rotations only, so the planted feet (children of Hips) do not slide.
    auto B = [](double t, double spineP, double spineR, double chestP, double chestR, double hipsYaw) {
        Pose p;
        p.rot[Hips] = euler(0, hipsYaw, 0);
        p.rot[Spine] = euler(spineP, 0, spineR);
        p.rot[Chest] = euler(chestP, 0, chestR);
        return Key{t, p};
    };
    add("body_shift_left", 1.8, 0.70, bodySet, {B(0, 0, 0, 0, 0, 0), B(0.70, 1, -5, 0, -3, 3), B(1.10, 1, -5, 0, -3, 3), B(1.8, 0, 0, 0, 0, 0)});
    add("body_shift_right", 1.8, 0.70, bodySet, {B(0, 0, 0, 0, 0, 0), B(0.70, 1, 5, 0, 3, -3), B(1.10, 1, 5, 0, 3, -3), B(1.8, 0, 0, 0, 0, 0)});
    add("body_lean", 1.8, 0.75, bodySet, {B(0, 0, 0, 0, 0, 0), B(0.75, 6, 0, 5, 0, 0), B(1.15, 6, 0, 4.5, 0, 0), B(1.8, 0, 0, 0, 0, 0)});

    // Arms set.
    Pose rest;
    for (int j : armSet) rest.rot[j] = dquat(1, 0, 0, 0);
    auto A = [&](double t, Pose p) { return Key{t, std::move(p)}; };
    {
        // Relaxed speaking pose: arms nearer the body, elbows bent, hands in front of the hips.
        // This clip ends in the pose (it does not return to rest): it is the base a scene starts from.
        Pose idle;
        for (int s = 0; s < 2; ++s) arm_fk(idle, s, -14, 6, 28, 8);
        add("arms_initial_pose", 1.0, 1.0, armSet, {A(0, rest), A(1.0, idle)});
    }
    {
        Pose lift = rest, lift2 = rest;
        for (int s = 0; s < 2; ++s) {
            const double sx = s == 0 ? 1.0 : -1.0;
            arm_pose(lift, sk, s, {{sx * 0.22, 1.10, 0.24}, {sx * 0.26, 1.18, 0.40}, {sx * 0.6, -1, -0.5}, 0});
            arm_pose(lift2, sk, s, {{sx * 0.23, 1.08, 0.23}, {sx * 0.27, 1.15, 0.39}, {sx * 0.6, -1, -0.5}, 0});
        }
        add("arms_hands_lift", 1.6, 0.60, armSet, {A(0, rest), A(0.60, lift), A(1.0, lift2), A(1.6, rest)});
    }
    {
        // Right hand up to the side of the head, a few scratching strokes, back down.
        auto goal = [&](double dy, double dz) {
            Pose p = rest;
            arm_pose(p, sk, 1, {{-0.135, 1.765 + dy, -0.01 + dz}, {-0.03, 1.67 + 2 * dy, -0.01 + dz}, {-1, -0.1, -0.2}, 12});
            return p;
        };
        add("arms_head_scratch", 2.5, 0.80, armSet,
            {A(0, rest), A(0.80, goal(0, 0)), A(1.00, goal(0.012, 0.005)), A(1.20, goal(-0.008, 0)),
             A(1.40, goal(0.012, 0.005)), A(1.60, goal(-0.006, 0)), A(2.5, rest)});
    }
    {
        // No finger joints: "closing" the right hand is a forearm lift with the wrist curling inwards.
        Pose close = rest;
        arm_fk(close, 1, -6, 12, 38, 40);
        Pose hold = rest;
        arm_fk(hold, 1, -6, 11, 34, 36);
        add("arms_right_hand_close", 1.2, 0.45, armSet, {A(0, rest), A(0.45, close), A(0.70, hold), A(1.2, rest)});
    }
    {
        auto goal = [&](double dx) {
            Pose p = rest;
            arm_pose(p, sk, 1, {{-0.035 + dx, 1.30, 0.155}, {0.0 + 2 * dx, 1.47, 0.10}, {-0.6, -1, 0.2}, 4});
            return p;
        };
        add("arms_chin_scratch", 2.5, 0.80, armSet,
            {A(0, rest), A(0.80, goal(0)), A(1.00, goal(0.008)), A(1.20, goal(-0.006)), A(1.40, goal(0.008)),
             A(1.60, goal(-0.004)), A(2.5, rest)});
    }
    {
        // Beats: a quick up-down flick of forearm and hand (biphasic), with a small overshoot.
        for (int s = 0; s < 2; ++s) {
            Pose up = rest, down = rest;
            arm_fk(up, s, 0, 6, 26, 20);
            arm_fk(down, s, 0, 1, -4, -8);
            add(s == 0 ? "arms_beat_left" : "arms_beat_right", 0.6, 0.20, armSet,
                {A(0, rest), A(0.20, up), A(0.38, down), A(0.6, rest)});
        }
    }

    // Legs set, by per-frame IK so the supporting foot stays planted.
    auto legs = [&](std::string name, double dur, double stroke, std::vector<LegKey> keys) {
        Clip c;
        c.name = std::move(name);
        c.duration = dur;
        c.stroke = stroke;
        c.joints = legSet;
        c.translatesHips = true;
        c.frames = sample_legs(keys, dur, sk);
        clips.push_back(std::move(c));
    };
    {
        // Weight onto the right foot while the left heel lifts and the knee relaxes.
        LegKey k0{0.0, {}, {}, {}};
        LegKey k1{0.65, {-0.030, -0.018, 0.0}, {dvec3{0.0, 0.028, 0.02}, dvec3(0.0)}, {18.0, 0.0}};
        LegKey k2{0.95, {-0.032, -0.018, 0.0}, {dvec3{0.0, 0.026, 0.02}, dvec3(0.0)}, {17.0, 0.0}};
        LegKey k3{1.4, {}, {}, {}};
        legs("legs_foot_shift", 1.4, 0.65, {k0, k1, k2, k3});
    }
    {
        // A small step forward with the left foot, weight transfer, and the step back.
        LegKey k0{0.0, {}, {}, {}};
        LegKey lift{0.35, {0.0, -0.012, 0.03}, {dvec3{0.0, 0.06, 0.10}, dvec3(0.0)}, {-8.0, 0.0}};
        LegKey plant{0.65, {0.0, -0.02, 0.07}, {dvec3{0.0, 0.0, 0.20}, dvec3(0.0)}, {0.0, 0.0}};
        LegKey weight{1.10, {0.0, -0.015, 0.10}, {dvec3{0.0, 0.0, 0.20}, dvec3(0.0)}, {0.0, 0.0}};
        LegKey back{1.55, {0.0, -0.015, 0.05}, {dvec3{0.0, 0.05, 0.10}, dvec3(0.0)}, {-6.0, 0.0}};
        LegKey end{2.2, {}, {}, {}};
        legs("legs_step", 2.2, 0.65, {k0, lift, plant, weight, back, end});
    }
    return clips;
}

// ------------------------------------------------------------------------------------------------
// T-pose (the VRM 1.0 avatar)
// ------------------------------------------------------------------------------------------------

// VRM 1.0 requires the avatar bound in a T-pose: the arms raised 60 degrees about Z at the upper arm
// (+Z for the left arm, -Z for the right) to horizontal. Joint j's rigid motion is p -> R_j (p - pivot) +
// pivot with pivot the upper arm, for the upper arm, forearm and hand; every other joint stays.
struct ArmRaise {
    std::array<bool, kJointCount> moved{};
    std::array<dquat, kJointCount> rot{};
    std::array<dvec3, kJointCount> pivot{};
};

ArmRaise t_pose_raise(const Skeleton& sk) {
    ArmRaise r;
    for (int j = 0; j < kJointCount; ++j) r.rot[size_t(j)] = dquat(1, 0, 0, 0);
    for (int side = 0; side < 2; ++side) {
        const int ua = side == 0 ? UpperArm_L : UpperArm_R;
        const dquat q = glm::angleAxis(deg(side == 0 ? 60.0 : -60.0), dvec3(0, 0, 1));
        for (int j = ua; j <= ua + 2; ++j) {
            r.moved[size_t(j)] = true;
            r.rot[size_t(j)] = q;
            r.pivot[size_t(j)] = sk.world[size_t(ua)];
        }
    }
    return r;
}

Skeleton t_pose_skeleton(const Skeleton& sk, const ArmRaise& r) {
    Skeleton t = sk;
    for (int j = 0; j < kJointCount; ++j)
        if (r.moved[size_t(j)]) t.world[size_t(j)] = r.pivot[size_t(j)] + r.rot[size_t(j)] * (sk.world[size_t(j)] - r.pivot[size_t(j)]);
    return t;
}

// Linear blend skinning of the A-pose soup into the T-pose; vertices on joints that stay are left
// bit-for-bit as they are (the face, whose morph targets are computed from the A-pose vertices).
void pose_soup(Soup& s, const ArmRaise& r) {
    for (Vert& v : s.v) {
        bool any = false;
        for (int k = 0; k < 4; ++k) any = any || (v.w[size_t(k)] > 0.0 && r.moved[size_t(v.j[size_t(k)])]);
        if (!any) continue;
        dvec3 p(0.0), n(0.0);
        for (int k = 0; k < 4; ++k) {
            const double w = v.w[size_t(k)];
            if (w <= 0.0) continue;
            const size_t j = size_t(v.j[size_t(k)]);
            p += w * (r.moved[j] ? r.pivot[j] + r.rot[j] * (v.p - r.pivot[j]) : v.p);
            n += w * (r.rot[j] * v.n);
        }
        v.p = p;
        v.n = glm::normalize(n);
    }
}

// ------------------------------------------------------------------------------------------------
// glTF assembly
// ------------------------------------------------------------------------------------------------

struct BinWriter {
    std::vector<uint8_t> data;
    json views = json::array();
    json accessors = json::array();

    // One bufferView per accessor keeps the layout trivial; target is set for vertex/index data only
    // (animation data must not have one).
    int view(const void* bytes, size_t n, int target) {
        while (data.size() % 4) data.push_back(0);
        json v;
        v["buffer"] = 0;
        v["byteOffset"] = data.size();
        v["byteLength"] = n;
        if (target) v["target"] = target;
        const auto* b = static_cast<const uint8_t*>(bytes);
        data.insert(data.end(), b, b + n);
        views.push_back(v);
        return int(views.size() - 1);
    }
    int accessor(int viewIndex, int componentType, size_t count, const char* type, json min = nullptr,
                 json max = nullptr, bool normalized = false) {
        json a;
        a["bufferView"] = viewIndex;
        a["componentType"] = componentType;
        if (normalized) a["normalized"] = true;
        a["count"] = count;
        a["type"] = type;
        if (!min.is_null()) a["min"] = min;
        if (!max.is_null()) a["max"] = max;
        accessors.push_back(a);
        return int(accessors.size() - 1);
    }
    int vec3(const std::vector<glm::vec3>& v, bool minmax, int target = 34962) {
        glm::vec3 lo(v[0]), hi(v[0]);
        for (auto& p : v) {
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
        }
        const int bv = view(v.data(), v.size() * sizeof(glm::vec3), target);
        if (!minmax) return accessor(bv, 5126, v.size(), "VEC3");
        return accessor(bv, 5126, v.size(), "VEC3", {double(lo.x), double(lo.y), double(lo.z)},
                        {double(hi.x), double(hi.y), double(hi.z)});
    }
};

constexpr int kFloat = 5126, kUShort = 5123, kUInt = 5125, kUByte = 5121;

json material_json(const char* name, glm::dvec3 color, double rough, bool doubleSided) {
    json m;
    m["name"] = name;
    m["pbrMetallicRoughness"] = {{"baseColorFactor", {color.r, color.g, color.b, 1.0}},
                                 {"metallicFactor", 0.0},
                                 {"roughnessFactor", rough}};
    if (doubleSided) m["doubleSided"] = true;
    return m;
}

// Builds one mesh from a soup: one primitive per key in use, vertices remapped per primitive.
json build_mesh(BinWriter& bw, const Soup& s, const std::string& name, bool withTargets, const Skeleton& sk,
                size_t& vertexCount) {
    json mesh;
    mesh["name"] = name;
    json prims = json::array();
    for (int key = 0; key < kPrimCount; ++key) {
        std::vector<uint32_t> remap(s.v.size(), UINT32_MAX);
        std::vector<uint32_t> srcOf;
        std::vector<uint32_t> idx;
        for (const Tri& t : s.t) {
            if (t.prim != key) continue;
            for (uint32_t vi : t.v) {
                if (remap[vi] == UINT32_MAX) {
                    remap[vi] = uint32_t(srcOf.size());
                    srcOf.push_back(vi);
                }
                idx.push_back(remap[vi]);
            }
        }
        if (idx.empty()) continue;
        std::vector<glm::vec3> pos, nrm;
        std::vector<glm::vec4> wts;
        std::vector<std::array<uint8_t, 4>> jts;
        for (uint32_t vi : srcOf) {
            const Vert& v = s.v[vi];
            pos.emplace_back(v.p);
            nrm.push_back(glm::normalize(glm::vec3(v.n)));
            wts.emplace_back(float(v.w[0]), float(v.w[1]), float(v.w[2]), float(v.w[3]));
            jts.push_back({uint8_t(v.j[0]), uint8_t(v.j[1]), uint8_t(v.j[2]), uint8_t(v.j[3])});
        }
        vertexCount += pos.size();
        json attrs;
        attrs["POSITION"] = bw.vec3(pos, true);
        attrs["NORMAL"] = bw.vec3(nrm, false);
        attrs["JOINTS_0"] = bw.accessor(bw.view(jts.data(), jts.size() * 4, 34962), kUByte, jts.size(), "VEC4");
        attrs["WEIGHTS_0"] = bw.accessor(bw.view(wts.data(), wts.size() * 16, 34962), kFloat, wts.size(), "VEC4");
        json prim;
        prim["attributes"] = attrs;
        if (pos.size() < 65536) {
            std::vector<uint16_t> i16(idx.begin(), idx.end());
            prim["indices"] = bw.accessor(bw.view(i16.data(), i16.size() * 2, 34963), kUShort, i16.size(), "SCALAR");
        } else {
            prim["indices"] = bw.accessor(bw.view(idx.data(), idx.size() * 4, 34963), kUInt, idx.size(), "SCALAR");
        }
        prim["material"] = kPrimMaterial[size_t(key)];
        prim["mode"] = 4;
        if (withTargets) {
            json targets = json::array();
            int zero = -1;  // targets that leave this primitive alone share one all-zero accessor
            for (size_t t = 0; t < kTargetNames.size(); ++t) {
                std::vector<glm::vec3> d;
                bool any = false;
                for (uint32_t vi : srcOf) {
                    const glm::vec3 dv(target_delta(t, s.v[vi], sk));
                    any = any || dv != glm::vec3(0.0f);
                    d.push_back(dv);
                }
                int acc;
                if (any) acc = bw.vec3(d, true);
                else {
                    if (zero < 0) zero = bw.vec3(d, true);
                    acc = zero;
                }
                targets.push_back({{"POSITION", acc}});
            }
            prim["targets"] = targets;
        }
        prims.push_back(prim);
    }
    mesh["primitives"] = prims;
    if (withTargets) {
        mesh["weights"] = std::vector<double>(kTargetNames.size(), 0.0);
        mesh["extras"] = {{"targetNames", kTargetNames}};
    }
    return mesh;
}

std::vector<uint8_t> make_glb(const json& doc, std::vector<uint8_t> bin) {
    std::string js = doc.dump();
    while (js.size() % 4) js.push_back(' ');
    while (bin.size() % 4) bin.push_back(0);
    std::vector<uint8_t> out;
    auto u32 = [&](uint32_t x) {
        for (int i = 0; i < 4; ++i) out.push_back(uint8_t((x >> (8 * i)) & 0xFF));
    };
    const uint32_t total = uint32_t(12 + 8 + js.size() + 8 + bin.size());
    u32(0x46546C67);  // "glTF"
    u32(2);
    u32(total);
    u32(uint32_t(js.size()));
    u32(0x4E4F534A);  // "JSON"
    out.insert(out.end(), js.begin(), js.end());
    u32(uint32_t(bin.size()));
    u32(0x004E4942);  // "BIN\0"
    out.insert(out.end(), bin.begin(), bin.end());
    return out;
}

struct BuildStats {
    size_t vertices = 0;
};

// The VRMC_vrm 1.0 extension of the avatar: humanoid bones, expressions bound to the face's morph
// targets, bone look-at, and the licence (CC0, as for pim.glb).
json vrm_extension(int faceNode, const Skeleton& sk) {
    const std::array<const char*, kJointCount> bone = {
        "hips", "spine", "chest", "neck", "head", "jaw", "leftEye", "rightEye",
        "leftShoulder", "leftUpperArm", "leftLowerArm", "leftHand",
        "rightShoulder", "rightUpperArm", "rightLowerArm", "rightHand",
        "leftUpperLeg", "leftLowerLeg", "leftFoot",
        "rightUpperLeg", "rightLowerLeg", "rightFoot"};
    json humanBones = json::object();
    for (int j = 0; j < kJointCount; ++j) humanBones[bone[size_t(j)]] = {{"node", 1 + j}};
    auto target = [](const char* name) {
        return int(std::find(kTargetNames.begin(), kTargetNames.end(), name) - kTargetNames.begin());
    };
    auto expression = [&](std::vector<const char*> targets) {
        json binds = json::array();
        for (const char* t : targets) binds.push_back({{"node", faceNode}, {"index", target(t)}, {"weight", 1.0}});
        return json{{"morphTargetBinds", binds}, {"isBinary", false}};
    };
    json preset = json::object();
    preset["aa"] = expression({"viseme_aa"});
    preset["ih"] = expression({"viseme_I"});
    preset["ou"] = expression({"viseme_U"});
    preset["ee"] = expression({"viseme_E"});
    preset["oh"] = expression({"viseme_O"});
    preset["blink"] = expression({"eyeBlinkLeft", "eyeBlinkRight"});
    preset["blinkLeft"] = expression({"eyeBlinkLeft"});
    preset["blinkRight"] = expression({"eyeBlinkRight"});
    preset["surprised"] = expression({"browInnerUp", "browOuterUpLeft", "browOuterUpRight"});
    preset["angry"] = expression({"browDownLeft", "browDownRight"});
    // Look expressions for players that aim the eyes by shapes; the look-at below is by bone.
    preset["lookUp"] = expression({"eyeLookUpLeft", "eyeLookUpRight"});
    preset["lookDown"] = expression({"eyeLookDownLeft", "eyeLookDownRight"});
    preset["lookLeft"] = expression({"eyeLookOutLeft", "eyeLookInRight"});
    preset["lookRight"] = expression({"eyeLookInLeft", "eyeLookOutRight"});
    const dvec3 eyes = 0.5 * (sk.world[Eye_L] + sk.world[Eye_R]) - sk.world[Head];
    const glm::vec3 eyesF(eyes);
    auto range = [](double degrees) { return json{{"inputMaxValue", 90.0}, {"outputScale", degrees}}; };
    json vrm;
    vrm["specVersion"] = "1.0";
    vrm["meta"] = {{"name", "Pim"},
                   {"version", "1"},
                   {"authors", {"promanim"}},
                   {"copyrightInformation", "CC0 1.0 (generated by promanim)"},
                   {"licenseUrl", "https://vrm.dev/licenses/1.0/"},
                   {"avatarPermission", "everyone"},
                   {"allowExcessivelyViolentUsage", true},
                   {"allowExcessivelySexualUsage", true},
                   {"commercialUsage", "corporation"},
                   {"allowPoliticalOrReligiousUsage", true},
                   {"allowAntisocialOrHateUsage", true},
                   {"creditNotation", "unnecessary"},
                   {"allowRedistribution", true},
                   {"modification", "allowModificationRedistribution"},
                   {"otherLicenseUrl", "https://creativecommons.org/publicdomain/zero/1.0/"}};
    vrm["humanoid"] = {{"humanBones", humanBones}};
    vrm["expressions"] = {{"preset", preset}};
    vrm["lookAt"] = {{"offsetFromHeadBone", {double(eyesF.x), double(eyesF.y), double(eyesF.z)}},
                     {"type", "bone"},
                     {"rangeMapHorizontalInner", range(25.0)},
                     {"rangeMapHorizontalOuter", range(30.0)},
                     {"rangeMapVerticalDown", range(25.0)},
                     {"rangeMapVerticalUp", range(25.0)}};
    return vrm;
}

// vrm = false: pim.glb (A-pose, with clips). vrm = true: pim.vrm, the same character bound in a T-pose as
// VRM 1.0 requires, with the VRMC_vrm extension and no clips (they were authored from the A-pose rest;
// the built-in gesture library moves a VRM).
json build_document(BinWriter& bw, BuildStats& stats, bool vrm) {
    const Skeleton aPose = make_skeleton();
    Soup face, body;
    add_head(face, aPose);
    add_eyes(face, aPose);
    add_lids(face, aPose);
    add_brows(face);
    add_hair(face);
    add_face_extras(face, aPose);
    add_body(body, aPose);
    const ArmRaise raise = t_pose_raise(aPose);
    if (vrm) {
        pose_soup(face, raise);
        pose_soup(body, raise);
    }
    // The face's morph fields are keyed on the A-pose head, which the T-pose leaves where it was.
    const Skeleton sk = vrm ? t_pose_skeleton(aPose, raise) : aPose;

    json doc;
    doc["asset"] = {{"version", "2.0"}, {"generator", "promanim-make-rig"}, {"copyright", "CC0 1.0 (generated by promanim)"}};
    doc["scene"] = 0;

    // Nodes: 0 = "Pim" (armature root), 1.. = joints in enum order, then the two mesh nodes.
    json nodes = json::array();
    json pim;
    pim["name"] = "Pim";
    pim["children"] = {1 + Hips};
    nodes.push_back(pim);
    for (int j = 0; j < kJointCount; ++j) {
        json n;
        n["name"] = kJointNames[size_t(j)];
        const dvec3 local = kParent[size_t(j)] < 0 ? sk.world[size_t(j)] : sk.world[size_t(j)] - sk.world[size_t(kParent[size_t(j)])];
        const glm::vec3 lf(local);
        n["translation"] = {double(lf.x), double(lf.y), double(lf.z)};
        json children = json::array();
        for (int c = 0; c < kJointCount; ++c)
            if (kParent[size_t(c)] == j) children.push_back(1 + c);
        if (!children.empty()) n["children"] = children;
        nodes.push_back(n);
    }
    const int bodyNode = int(nodes.size()), faceNode = bodyNode + 1;
    nodes.push_back({{"name", "PimBody"}, {"mesh", 0}, {"skin", 0}});
    nodes.push_back({{"name", "PimFace"}, {"mesh", 1}, {"skin", 0}});
    doc["scenes"] = json::array({{{"name", "Pim"}, {"nodes", {0, bodyNode, faceNode}}}});

    json meshes = json::array();
    meshes.push_back(build_mesh(bw, body, "PimBody", false, sk, stats.vertices));
    meshes.push_back(build_mesh(bw, face, "PimFace", true, aPose, stats.vertices));

    // Inverse bind matrices: with identity rest rotations they are pure translations. Built from the
    // float node translations accumulated in float, so they match what a loader computes.
    std::vector<glm::vec3> worldF(kJointCount);
    for (int j = 0; j < kJointCount; ++j) {
        const int p = kParent[size_t(j)];
        const glm::vec3 lf(p < 0 ? sk.world[size_t(j)] : sk.world[size_t(j)] - sk.world[size_t(p)]);
        worldF[size_t(j)] = p < 0 ? lf : worldF[size_t(p)] + lf;
    }
    std::vector<glm::mat4> ibm;
    for (int j = 0; j < kJointCount; ++j) {
        glm::mat4 m(1.0f);
        m[3] = glm::vec4(-worldF[size_t(j)], 1.0f);
        ibm.push_back(m);
    }
    const int ibmAcc = bw.accessor(bw.view(ibm.data(), ibm.size() * 64, 0), kFloat, ibm.size(), "MAT4");
    json joints = json::array();
    for (int j = 0; j < kJointCount; ++j) joints.push_back(1 + j);
    doc["skins"] = json::array({{{"name", "PimSkin"}, {"inverseBindMatrices", ibmAcc}, {"skeleton", 1 + Hips}, {"joints", joints}}});

    // Animations.
    json anims = json::array();
    for (const Clip& c : vrm ? std::vector<Clip>{} : make_clips(sk)) {
        std::vector<float> times;
        for (size_t f = 0; f < c.frames.size(); ++f) times.push_back(float(double(f) / kFps));
        const int tv = bw.view(times.data(), times.size() * 4, 0);
        const int tAcc = bw.accessor(tv, kFloat, times.size(), "SCALAR", {double(times.front())}, {double(times.back())});
        json samplers = json::array(), channels = json::array();
        for (int j : c.joints) {
            // Only joints that actually move get a track.
            bool moves = false;
            for (const Pose& p : c.frames)
                if (p.rot.count(j) && std::abs(std::abs(p.rot.at(j).w) - 1.0) > 1e-9) moves = true;
            if (moves) {
                std::vector<glm::vec4> q;
                dquat prev(1, 0, 0, 0);
                for (const Pose& p : c.frames) {
                    dquat r = p.rot.count(j) ? glm::normalize(p.rot.at(j)) : dquat(1, 0, 0, 0);
                    if (glm::dot(r, prev) < 0) r = -r;  // keep the hemisphere: no sign flips between keys
                    prev = r;
                    q.emplace_back(float(r.x), float(r.y), float(r.z), float(r.w));
                }
                const int acc = bw.accessor(bw.view(q.data(), q.size() * 16, 0), kFloat, q.size(), "VEC4");
                samplers.push_back({{"input", tAcc}, {"interpolation", "LINEAR"}, {"output", acc}});
                channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", 1 + j}, {"path", "rotation"}}}});
            }
            if (j == Hips && c.translatesHips) {
                std::vector<glm::vec3> tr;
                for (const Pose& p : c.frames) tr.emplace_back(sk.world[Hips] + p.hipsOffset);
                const int acc = bw.accessor(bw.view(tr.data(), tr.size() * 12, 0), kFloat, tr.size(), "VEC3");
                samplers.push_back({{"input", tAcc}, {"interpolation", "LINEAR"}, {"output", acc}});
                channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", 1 + j}, {"path", "translation"}}}});
            }
        }
        anims.push_back({{"name", c.name}, {"channels", channels}, {"samplers", samplers}, {"extras", {{"stroke_s", c.stroke}}}});
    }

    json mats = json::array();
    mats.push_back(material_json("Skin", {0.80, 0.50, 0.36}, 0.65, false));
    mats.push_back(material_json("Lips", {0.62, 0.24, 0.22}, 0.5, false));
    mats.push_back(material_json("Shirt", {0.10, 0.28, 0.55}, 0.85, false));
    mats.push_back(material_json("Trousers", {0.09, 0.09, 0.12}, 0.9, false));
    mats.push_back(material_json("Shoes", {0.05, 0.03, 0.02}, 0.6, false));
    mats.push_back(material_json("EyeWhite", {0.90, 0.90, 0.86}, 0.3, false));
    mats.push_back(material_json("Iris", {0.16, 0.08, 0.03}, 0.3, false));
    mats.push_back(material_json("Pupil", {0.005, 0.005, 0.005}, 0.2, false));
    mats.push_back(material_json("Hair", {0.07, 0.04, 0.02}, 0.8, true));
    mats.push_back(material_json("MouthInside", {0.04, 0.008, 0.01}, 1.0, false));
    mats.push_back(material_json("Teeth", {0.85, 0.84, 0.78}, 0.4, false));

    doc["nodes"] = nodes;
    doc["meshes"] = meshes;
    doc["materials"] = mats;
    if (!anims.empty()) doc["animations"] = anims;
    if (vrm) {
        doc["extensionsUsed"] = json::array({"VRMC_vrm"});
        doc["extensions"] = {{"VRMC_vrm", vrm_extension(faceNode, sk)}};
    }
    while (bw.data.size() % 4) bw.data.push_back(0);
    doc["buffers"] = json::array({{{"byteLength", bw.data.size()}}});
    doc["bufferViews"] = bw.views;
    doc["accessors"] = bw.accessors;
    return doc;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::cerr << "usage: promanim-make-rig OUTPUT.glb | OUTPUT.vrm   (.vrm: the VRM 1.0 avatar, bound in T-pose)\n";
        return 2;
    }
    const std::string path = argv[1];
    const bool vrm = path.size() >= 4 && path.compare(path.size() - 4, 4, ".vrm") == 0;
    BinWriter bw;
    BuildStats stats;
    const json doc = build_document(bw, stats, vrm);
    const std::vector<uint8_t> glb = make_glb(doc, bw.data);
    std::ofstream f(argv[1], std::ios::binary);
    if (!f) {
        std::cerr << "promanim-make-rig: cannot write " << argv[1] << "\n";
        return 1;
    }
    f.write(reinterpret_cast<const char*>(glb.data()), std::streamsize(glb.size()));
    if (!f) {
        std::cerr << "promanim-make-rig: write failed for " << argv[1] << "\n";
        return 1;
    }
    std::cout << "wrote " << argv[1] << ": " << glb.size() << " bytes, " << stats.vertices << " vertices\n";
    return 0;
}
