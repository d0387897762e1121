// The convex envelope F** of any strong cell, F(u) = s(c + ⟨b, u⟩) with a negative eigenvalue
// (0 < c < |b|), from one table: in the cell's own frame (ψ from b) F = sqrt(r)·s(t + cos ψ),
// r = |b|, t = c/r, so the envelope's contact directions depend on t alone. Per-cell fields need
// no per-cell tables and no hull per cell (anisonav/model/envelope.py says what the gaps mean).
//
// The gaps over t ∈ (t_L, 1) (below t_L = (√2 − 1)/2 the cell alone gains on loops; from t = 1
// both eigenvalues are ≥ 0 and F is convex):
// * a side gap (α1, α2) above the axis, 0 < α1 < arccos(−t) < α2 < π, and its mirror image;
// * for t < 1/2, a middle gap (π − β, π + β) about the direction opposite to b.
// Its contacts make the curve p(ψ) = F·e(ψ) + F'·e⊥(ψ) (the gradients of the homogeneous cost)
// cross itself, p(α1) = p(α2): solved by Newton's method node by node, each node seeded by its
// neighbour's solution (the first by the sampled hull of envelope.hpp). Near t = 1 the contacts
// run into π as (1 − t)^(1/6) and (1 − t)^(1/2), near t = 1/2 the middle gap opens as
// (1/2 − t)^(1/2): the side table's nodes are spaced evenly in each binade of x = 1 − t, the
// middle one's in each binade of x = 1/2 − t, and read by the bits of x (no root on the way:
// root latencies are what a search would wait on), so that a node's spacing is a fixed share of
// its x and the powers are as smooth as anywhere.
//
// A leg pair read from the table, once its interpolated directions are normalised, is a real
// zig-zag: its chord is never below F**, and since F** is stationary in the contacts the chord
// exceeds it only to second order in the interpolation's error.
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "core/infinity.hpp"
#include "model/envelope.hpp"

namespace anisonav {

// The t = c/|b| below which a strong cell admits gaining loops (λ_min/λ_max < −(4√2 − 5)).
inline constexpr double kLoopT = (std::numbers::sqrt2 - 1.0) / 2.0;

// One gap of a cell's envelope along a direction: which (0: side gap above b, 1: middle,
// 2: side gap below), F** there, the metres of each leg per metre of progress and the legs'
// ground directions (counter-clockwise from the first).
struct CellGap {
    int64_t kind = -1;
    double f = 0.0, a = 0.0, b = 0.0;
    double u1x = 0.0, u1y = 0.0, u2x = 0.0, u2y = 0.0;
};

class StrongEnvelopeTable {
  public:
    // Binades 2^e ≤ x < 2^(e + 1) for e = kLowest … −1, kSteps nodes in each. Below x = 2^kLowest
    // (1 − t < 9e-13; 1/2 − t likewise) a cell keeps F: its saving is below 3e-6·F there.
    static constexpr int kLowest = -40, kStepBits = 6, kSteps = 1 << kStepBits;
    static constexpr int kNodes = -kLowest * kSteps + 1;

    static const StrongEnvelopeTable& get() {
        static const StrongEnvelopeTable table;  // built once, thread-safe
        return table;
    }

    // (cos, sin) of α1 and α2 at t, interpolated (not normalised); false below the table.
    bool side(double t, double out[4]) const { return read(side_.data(), 4, 1.0 - t, out); }
    // (cos, sin) of π − β at t < 1/2, interpolated; false below the table.
    bool middle(double t, double out[2]) const { return read(middle_.data(), 2, 0.5 - t, out); }

    // The exact contacts at t, for tests: α1, α2 and π − β (NaN where t ≥ 1/2).
    static std::array<double, 3> contacts(double t);

    // x at node i: 2^e·(1 + m/kSteps).
    static double node_x(int i) {
        return std::ldexp(1.0 + static_cast<double>(i % kSteps) / kSteps, kLowest + i / kSteps);
    }

  private:
    StrongEnvelopeTable();

    // Linear interpolation between the nodes about x (0 < x < 1), found from x's exponent and
    // leading mantissa bits.
    static bool read(const double* nodes, int width, double x, double* out) {
        if (!(x >= std::ldexp(1.0, kLowest))) return false;
        const uint64_t bits = std::bit_cast<uint64_t>(std::min(x, 0.9999999999999999));
        const int exponent = static_cast<int>(bits >> 52) - 1023;
        constexpr int shift = 52 - kStepBits;
        const int i = (exponent - kLowest) * kSteps + static_cast<int>((bits >> shift) & (kSteps - 1));
        const double w = static_cast<double>(bits & ((uint64_t{1} << shift) - 1)) *
                         (1.0 / static_cast<double>(uint64_t{1} << shift));
        for (int j = 0; j < width; ++j)
            out[j] = nodes[width * i + j] + w * (nodes[width * (i + 1) + j] - nodes[width * i + j]);
        return true;
    }

    std::array<double, 4 * kNodes> side_;
    std::array<double, 2 * kNodes> middle_;
};

namespace envelope_detail {

// F, F' and F + F'' of s(t + cos ψ) (r = 1) at ψ.
struct Derivatives {
    double f, d1, curvature;
};

inline Derivatives derivatives(double t, double psi) {
    const double c = std::cos(psi), s = std::sin(psi);
    const double x = t + c, y = std::fabs(x), root = std::sqrt(y);
    const double sign = x < 0.0 ? -1.0 : 1.0;
    const double f = sign * root;
    const double d1 = -s / (2.0 * root);
    const double d2 = -c / (2.0 * root) - sign * s * s / (4.0 * y * root);
    return {f, d1, f + d2};
}

// p(ψ) = F·e + F'·e⊥ and its derivative (F + F'')·e⊥.
inline void curve(double t, double psi, double p[2], double dp[2]) {
    const Derivatives d = derivatives(t, psi);
    const double c = std::cos(psi), s = std::sin(psi);
    p[0] = d.f * c - d.d1 * s;
    p[1] = d.f * s + d.d1 * c;
    dp[0] = -d.curvature * s;
    dp[1] = d.curvature * c;
}

// Newton on p(α1) = p(α2) from (a1, a2); false if it does not settle. Near t = 1 rounding in
// t + cos ψ keeps the steps from falling below ~1e-9: the residual |p(α1) − p(α2)| (p is of
// order 1) then says whether the contacts are found.
inline bool solve_side(double t, double& a1, double& a2) {
    double residual = INFINITY;
    for (int it = 0; it < 40; ++it) {
        double p1[2], d1[2], p2[2], d2[2];
        curve(t, a1, p1, d1);
        curve(t, a2, p2, d2);
        const double r0 = p1[0] - p2[0], r1 = p1[1] - p2[1];
        residual = std::max(std::fabs(r0), std::fabs(r1));
        // J = [d1, −d2]; δ = −J⁻¹ r
        const double det = -d1[0] * d2[1] + d2[0] * d1[1];
        if (!(std::fabs(det) > 0.0)) break;
        double x = (-r0 * -d2[1] + d2[0] * -r1) / det;
        double y = (d1[0] * -r1 - d1[1] * -r0) / det;
        const double step = std::max(std::fabs(x), std::fabs(y));
        if (step > 0.05) x *= 0.05 / step, y *= 0.05 / step;
        a1 += x, a2 += y;
        if (step < 1e-11) return true;  // quadratic: the next step is below rounding
    }
    return residual < 1e-9;
}

// Newton on p_y(ψ) = 0 (the middle gap's contact π − β) from ψ.
inline bool solve_middle(double t, double& psi) {
    for (int it = 0; it < 50; ++it) {
        double p[2], dp[2];
        curve(t, psi, p, dp);
        if (!(std::fabs(dp[1]) > 0.0)) return false;
        double x = -p[1] / dp[1];
        if (std::fabs(x) > 0.05) x = std::copysign(0.05, x);
        psi += x;
        if (std::fabs(x) < 1e-11) return true;
    }
    return false;
}

// The nodes' t (beyond t_L, solved just above it, where the gaps still part).
inline double side_t(int i) {
    return std::max(1.0 - StrongEnvelopeTable::node_x(i), kLoopT + 1e-9);
}

inline double middle_t(int i) {
    return std::max(0.5 - StrongEnvelopeTable::node_x(i), kLoopT + 1e-9);
}

// The sampled hull's gaps at t (r = 1), as seeds.
inline std::vector<EnvelopeGap> hull_seeds(double t) {
    return strong_gaps(t, 1.0, int64_t{1} << 16, 16, 1e-12).value_or(std::vector<EnvelopeGap>{});
}

}  // namespace envelope_detail

inline StrongEnvelopeTable::StrongEnvelopeTable() {
    using namespace envelope_detail;
    constexpr double pi = std::numbers::pi;
    // side gaps: from the node nearest t = 3/4 (x = 1/4) both ways, each seeded by the last
    int start = 0;
    while (side_t(start) > 0.75) ++start;
    const std::vector<EnvelopeGap> seed = hull_seeds(side_t(start));
    const double s1 = seed.empty() ? 1.5 : seed.front().first;
    const double s2 = seed.empty() ? 2.6 : seed.front().second;
    for (int direction : {-1, 1}) {
        double a1 = s1, a2 = s2;
        for (int i = start; i >= 0 && i < kNodes; i += direction) {
            const double t = side_t(i);
            double x1 = a1, x2 = a2;
            if (solve_side(t, x1, x2)) a1 = x1, a2 = x2;  // else the neighbour's contacts
            side_[4 * i] = std::cos(a1), side_[4 * i + 1] = std::sin(a1);
            side_[4 * i + 2] = std::cos(a2), side_[4 * i + 3] = std::sin(a2);
        }
    }
    // the middle gap: from the node nearest t = 0.35 both ways
    int mid = 0;
    while (middle_t(mid) > 0.35) ++mid;
    const std::vector<EnvelopeGap> mseed = hull_seeds(middle_t(mid));
    const double m0 = mseed.size() == 3 ? mseed[1].first : 2.2;
    for (int direction : {-1, 1}) {
        double psi = m0;
        for (int i = mid; i >= 0 && i < kNodes; i += direction) {
            double x = psi;
            if (solve_middle(middle_t(i), x)) psi = x;
            middle_[2 * i] = std::cos(psi), middle_[2 * i + 1] = std::sin(psi);
        }
    }
}

inline std::array<double, 3> StrongEnvelopeTable::contacts(double t) {
    using namespace envelope_detail;
    const std::vector<EnvelopeGap> g = hull_seeds(t);
    std::array<double, 3> out{NAN, NAN, NAN};
    if (g.empty()) return out;
    double a1 = g.front().first, a2 = g.front().second;
    solve_side(t, a1, a2);
    out[0] = a1, out[1] = a2;
    if (g.size() == 3) {
        double psi = g[1].first;
        solve_middle(t, psi);
        out[2] = psi;
    }
    return out;
}

// The envelope of a strong cell of coefficients w (six; the weak part zero) along the unit
// vector (ux, uy) where it lies below f = F(u); kind −1 where it does not (convex cells, a
// direction outside every gap, mixed cells, whose envelope the table does not hold).
namespace envelope_detail {

// The chord of legs e1, e2 (interpolated between unit vectors, so short of unit length by
// δ < 1e-6: scaled by 1/√(1 − δ) to third order, no root) along (cp, sp), both in the cell's
// frame; +inf outside the legs' cone.
struct Chord {
    double f, a, b, e1x, e1y, e2x, e2y;
};

inline Chord chord_of(double e1x, double e1y, double e2x, double e2y, double cp, double sp,
                      double c, double r) {
    const auto normalise = [](double& x, double& y) {
        const double d = 1.0 - (x * x + y * y);
        const double scale = 1.0 + d * (0.5 + d * (0.375 + d * 0.3125));
        x *= scale, y *= scale;
    };
    normalise(e1x, e1y);
    normalise(e2x, e2y);
    const double inverse_det = 1.0 / (e1x * e2y - e1y * e2x);
    const double a = (cp * e2y - sp * e2x) * inverse_det, b = (e1x * sp - e1y * cp) * inverse_det;
    const double x1 = c + r * e1x, x2 = c + r * e2x;
    const double f = a * std::copysign(std::sqrt(std::fabs(x1)), x1) +
                     b * std::copysign(std::sqrt(std::fabs(x2)), x2);
    return {a > 0.0 && b > 0.0 ? f : kInf, a, b, e1x, e1y, e2x, e2y};
}

}  // namespace envelope_detail

inline CellGap strong_cell_gap(const double* w, double ux, double uy, double f) {
    using envelope_detail::Chord;
    using envelope_detail::chord_of;
    CellGap out;
    if (w[0] != 0.0 || w[1] != 0.0 || w[2] != 0.0) return out;
    const double c = w[3], r2 = w[4] * w[4] + w[5] * w[5];
    if (!(c * c < r2) || !(c > 0.0)) return out;  // both eigenvalues ≥ 0, or gaining loops
    const double inverse = 1.0 / std::sqrt(r2), r = r2 * inverse;
    const double t = c * inverse, bx = w[4] * inverse, by = w[5] * inverse;
    if (!(t > kLoopT)) return out;
    const double cp = ux * bx + uy * by;  // cos ψ, sin ψ of u in the cell's frame
    const double sp = uy * bx - ux * by;
    const StrongEnvelopeTable& table = StrongEnvelopeTable::get();
    double e[4];
    if (!table.side(t, e)) return out;
    // the gap above b, or its mirror image below (its legs in counter-clockwise order)
    const bool below = sp < 0.0;
    Chord best = chord_of(below ? e[2] : e[0], below ? -e[3] : e[1], below ? e[0] : e[2],
                          below ? -e[1] : e[3], cp, sp, c, r);
    int64_t kind = below ? 2 : 0;
    double m[2];
    if (t < 0.5 && table.middle(t, m)) {  // π − β, π + β
        const Chord middle = chord_of(m[0], m[1], m[0], -m[1], cp, sp, c, r);
        if (middle.f < best.f) best = middle, kind = 1;
    }
    if (!(best.f < f)) return out;
    out.kind = kind, out.f = best.f, out.a = best.a, out.b = best.b;
    out.u1x = bx * best.e1x - by * best.e1y, out.u1y = by * best.e1x + bx * best.e1y;
    out.u2x = bx * best.e2x - by * best.e2y, out.u2y = by * best.e2x + bx * best.e2y;
    return out;
}

// F** of a cell's six coefficients along (ux, uy): F itself unless a gap of a strong cell holds
// the direction.
inline double relaxed_tensor_cost_per_length(const double* w, double ux, double uy) {
    const double f = tensor_cost_per_length(w[0], w[1], w[2], w[3], w[4], w[5], ux, uy);
    const CellGap g = strong_cell_gap(w, ux, uy, f);
    return g.kind < 0 ? f : g.f;
}

}  // namespace anisonav
