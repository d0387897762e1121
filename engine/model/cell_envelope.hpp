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
// neighbour's solution (the first by the sampled hull of envelope.hpp). The contacts are powers
// of the distance to either end of their range of t (StrongEnvelopeTable): each gap has a table
// from either end, its nodes spaced evenly in each binade of that distance (in t², so that a
// cell is looked up with no root).
//
// A cell's lookup (its frame, legs, their determinant and costs) is kept by the thread that made
// it, in a few thousand slots keyed by the coefficients (PreparedCells): a search prices a cell
// for dozens of arcs within a few expansions, so most pricings only turn the direction into the
// cell's frame and test two cones.
//
// A leg pair read from the table, once its interpolated directions are normalised, is a real
// zig-zag: its chord is never below F**, and since F** is stationary in the contacts the chord
// exceeds it only to second order in the interpolation's error.
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>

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

// Nodes over x ∈ [2^kLowest, 1), kSteps of them evenly spaced in each binade, read by the bits of
// x: a node's spacing is a fixed share of its x, so powers of x are as smooth as anywhere.
template <int Width>
struct BinadeTable {
    static constexpr int kLowest = -40, kStepBits = 7, kSteps = 1 << kStepBits;
    static constexpr int kNodes = -kLowest * kSteps + 1;
    static constexpr double kFirst = 1.0 / static_cast<double>(uint64_t{1} << -kLowest);

    static double node_x(int i) {
        return std::ldexp(1.0 + static_cast<double>(i % kSteps) / kSteps, kLowest + i / kSteps);
    }

    // Linear interpolation at x (< 1); below the first node false, or its values if clamp.
    bool read(double x, double* out, bool clamp) const {
        if (!(x >= kFirst)) {
            if (!clamp) return false;
            for (int j = 0; j < Width; ++j) out[j] = nodes[j];
            return true;
        }
        const uint64_t bits = std::bit_cast<uint64_t>(std::min(x, 0.9999999999999999));
        const int exponent = static_cast<int>(bits >> 52) - 1023;
        constexpr int shift = 52 - kStepBits;
        const int i = (exponent - kLowest) * kSteps + static_cast<int>((bits >> shift) & (kSteps - 1));
        const double w = static_cast<double>(bits & ((uint64_t{1} << shift) - 1)) *
                         (1.0 / static_cast<double>(uint64_t{1} << shift));
        for (int j = 0; j < Width; ++j)
            out[j] = nodes[Width * i + j] + w * (nodes[Width * (i + 1) + j] - nodes[Width * i + j]);
        return true;
    }

    std::array<double, Width * kNodes> nodes;
};

class StrongEnvelopeTable {
  public:
    // Where each gap's table hands over from the end at t_L to the other end (t²).
    static constexpr double kSideSplit = 0.5, kMiddleSplit = 0.125;

    static const StrongEnvelopeTable& get() {
        static const StrongEnvelopeTable table;  // built once, thread-safe
        return table;
    }

    // (cos, sin) of α1 and α2 at t² (one_minus = 1 − t², given to full precision), interpolated
    // (not normalised); false where 1 − t² < 2^-40: the cell keeps F (its saving is below
    // 3e-6·F there).
    bool side(double t2, double one_minus, double out[4]) const {
        if (t2 >= kSideSplit) return side_high_.read(one_minus, out, false);
        return side_low_.read(t2 - kLoopT * kLoopT, out, true);
    }
    // (cos, sin) of π − β at t² < 1/4, interpolated; false as for side.
    bool middle(double t2, double out[2]) const {
        if (t2 >= kMiddleSplit) return middle_high_.read(0.25 - t2, out, false);
        return middle_low_.read(t2 - kLoopT * kLoopT, out, true);
    }

    // The exact contacts at t, for tests: α1, α2 and π − β (NaN where t ≥ 1/2).
    static std::array<double, 3> contacts(double t);

  private:
    StrongEnvelopeTable();

    // Near t = 1 and t = 1/2 the contacts run into π as (1 − t)^(1/6), (1 − t)^(1/2) and
    // (1/2 − t)^(1/2); near t_L, where the gaps meet, as roots of t − t_L: each gap has a table
    // from either end, over x = 1 − t² (1/4 − t²) and over t² − t_L².
    BinadeTable<4> side_high_, side_low_;
    BinadeTable<2> middle_high_, middle_low_;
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

// t of each end's nodes (t² = 1 − x or 1/4 − x; t² = t_L² + x), kept inside (t_L, 1).
inline double clamped_t(double t2) {
    return std::min(std::max(std::sqrt(std::max(t2, 0.0)), kLoopT + 1e-9), 1.0 - 1e-15);
}

// The sampled hull's gaps at t (r = 1), as seeds.
inline std::vector<EnvelopeGap> hull_seeds(double t) {
    return strong_gaps(t, 1.0, int64_t{1} << 16, 16, 1e-12).value_or(std::vector<EnvelopeGap>{});
}

// A table's contacts (Width / 2 angles a node) from the node nearest split_x both ways, each node
// seeded by the last (where solve does not settle, the neighbour's contacts); the first seeded
// by seed_of, at that node's t.
template <int Width, class TOf, class SeedOf, class Solve>
void fill(BinadeTable<Width>& table, double split_x, TOf t_of, SeedOf seed_of, Solve solve) {
    using Table = BinadeTable<Width>;
    int start = 0;
    while (Table::node_x(start + 1) <= split_x) ++start;
    const std::array<double, Width / 2> seed = seed_of(t_of(Table::node_x(start)));
    for (int direction : {-1, 1}) {
        std::array<double, Width / 2> angles = seed;
        for (int i = start; i >= 0 && i < Table::kNodes; i += direction) {
            std::array<double, Width / 2> trial = angles;
            if (solve(t_of(Table::node_x(i)), trial)) angles = trial;
            for (int j = 0; j < Width / 2; ++j)
                table.nodes[Width * i + 2 * j] = std::cos(angles[j]),
                table.nodes[Width * i + 2 * j + 1] = std::sin(angles[j]);
        }
    }
}

}  // namespace envelope_detail

inline StrongEnvelopeTable::StrongEnvelopeTable() {
    using namespace envelope_detail;
    constexpr double low = kLoopT * kLoopT;
    const auto side_seed = [](double t) {
        const std::vector<EnvelopeGap> g = hull_seeds(t);
        return g.empty() ? std::array<double, 2>{1.5, 2.6}
                         : std::array<double, 2>{g.front().first, g.front().second};
    };
    const auto side = [](double t, std::array<double, 2>& a) { return solve_side(t, a[0], a[1]); };
    fill(side_high_, 1.0 - kSideSplit, [](double x) { return clamped_t(1.0 - x); }, side_seed, side);
    fill(side_low_, kSideSplit - low, [](double x) { return clamped_t(low + x); }, side_seed, side);
    const auto middle_seed = [](double t) {
        const std::vector<EnvelopeGap> g = hull_seeds(t);
        return std::array<double, 1>{g.size() == 3 ? g[1].first : 2.2};
    };
    const auto middle = [](double t, std::array<double, 1>& a) { return solve_middle(t, a[0]); };
    fill(middle_high_, 0.25 - kMiddleSplit, [](double x) { return clamped_t(0.25 - x); },
         middle_seed, middle);
    fill(middle_low_, kMiddleSplit - low, [](double x) { return clamped_t(low + x); }, middle_seed,
         middle);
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

// Whether six coefficients are a strong cell (no weak part) with a negative eigenvalue,
// 0 < c < |b|: the cells the table may relax (prepare tells the rest), tested before anything
// is looked up.
inline bool strong_nonconvex(double w11, double w12, double w22, double c, double b1, double b2) {
    return w11 == 0.0 && w12 == 0.0 && w22 == 0.0 && c > 0.0 && c * c < b1 * b1 + b2 * b2;
}

// What a cell's envelope needs whatever the direction, from its coefficients (c, b1, b2): its
// frame, its legs normalised (the side gap above b; the one below is its mirror image, of the
// same determinant and leg costs) with the inverse of their determinant and F along each, and
// the middle gap's. gaps: 0 (the cell keeps F), 1 (side gaps) or 2 (and the middle one).
struct PreparedCell {
    double c = NAN, b1 = NAN, b2 = NAN;  // the key: NaN matches nothing
    int gaps = 0;
    double bx = 0.0, by = 0.0;
    double side[4] = {}, side_inverse_det = 0.0, side_f1 = 0.0, side_f2 = 0.0;
    double middle[2] = {}, middle_inverse_det = 0.0, middle_f = 0.0;
};

namespace envelope_detail {

// Interpolated between unit vectors, a leg is short of unit length by δ < 1e-6: scaled by
// 1/√(1 − δ) to third order, no root.
inline void normalise(double& x, double& y) {
    const double d = 1.0 - (x * x + y * y);
    const double scale = 1.0 + d * (0.5 + d * (0.375 + d * 0.3125));
    x *= scale, y *= scale;
}

inline double signed_root(double x) { return std::copysign(std::sqrt(std::fabs(x)), x); }

inline void prepare(PreparedCell& p, const double* w) {
    p.c = w[3], p.b1 = w[4], p.b2 = w[5], p.gaps = 0;
    if (!strong_nonconvex(w[0], w[1], w[2], w[3], w[4], w[5])) return;
    const double c = w[3], r2 = w[4] * w[4] + w[5] * w[5];
    const double inverse_r2 = 1.0 / r2;
    const double t2 = c * c * inverse_r2;
    if (!(t2 > kLoopT * kLoopT)) return;
    const StrongEnvelopeTable& table = StrongEnvelopeTable::get();
    double* e = p.side;
    if (!table.side(t2, (r2 - c * c) * inverse_r2, e)) return;
    const double inverse_r = std::sqrt(inverse_r2), r = r2 * inverse_r;
    p.bx = w[4] * inverse_r, p.by = w[5] * inverse_r;
    normalise(e[0], e[1]);
    normalise(e[2], e[3]);
    p.side_inverse_det = 1.0 / (e[0] * e[3] - e[1] * e[2]);
    p.side_f1 = signed_root(c + r * e[0]), p.side_f2 = signed_root(c + r * e[2]);
    p.gaps = 1;
    double* m = p.middle;
    if (!(t2 < 0.25) || !table.middle(t2, m)) return;
    normalise(m[0], m[1]);
    p.middle_inverse_det = 1.0 / (-2.0 * m[0] * m[1]);  // legs (m0, m1) and (m0, −m1)
    p.middle_f = signed_root(c + r * m[0]);
    p.gaps = 2;
}

// Cells prepared lately, by the thread that asks, in slots chosen by the cell's address and
// keyed by its coefficients: a search prices each cell for many arcs, a few at a time, and the
// refinement each cell for many segments. A slot holds what its key alone determines, so which
// cells are held changes no result.
struct PreparedCells {
    static constexpr int kSlots = 2048;
    std::array<PreparedCell, kSlots> slots;
};

inline const PreparedCell& prepared(const double* w) {
    thread_local std::unique_ptr<PreparedCells> cells;
    if (!cells) cells = std::make_unique<PreparedCells>();
    const auto slot = (reinterpret_cast<uintptr_t>(w) / (6 * sizeof(double))) %
                      PreparedCells::kSlots;
    PreparedCell& p = cells->slots[slot];
    if (!(p.c == w[3] && p.b1 == w[4] && p.b2 == w[5])) prepare(p, w);
    return p;
}

}  // namespace envelope_detail

// Whether a cell of coefficients w (six) costs an envelope from the table (a strong cell with a
// negative eigenvalue that admits no gaining loop on its own).
inline bool has_cell_envelope(const double* w) {
    PreparedCell p;
    envelope_detail::prepare(p, w);
    return p.gaps > 0;
}

// The envelope of a strong cell of coefficients w (six; the weak part zero) along the unit
// vector (ux, uy) where it lies below f = F(u); kind −1 where it does not (convex cells, a
// direction outside every gap, mixed cells, whose envelope the table does not hold).
[[gnu::always_inline]] inline CellGap strong_cell_gap(const double* w, double ux, double uy,
                                                    double f) {
    CellGap out;
    if (!strong_nonconvex(w[0], w[1], w[2], w[3], w[4], w[5])) return out;  // F is its envelope
    const PreparedCell& p = envelope_detail::prepared(w);
    if (p.gaps == 0) return out;
    const double cp = ux * p.bx + uy * p.by, sp = uy * p.bx - ux * p.by;  // u in the frame
    const double* s = p.side;
    const bool below = sp < 0.0;  // the mirror gap, its legs counter-clockwise
    double e1x = below ? s[2] : s[0], e1y = below ? -s[3] : s[1];
    double e2x = below ? s[0] : s[2], e2y = below ? -s[1] : s[3];
    double a = (cp * e2y - sp * e2x) * p.side_inverse_det;
    double b = (e1x * sp - e1y * cp) * p.side_inverse_det;
    double chord = a * (below ? p.side_f2 : p.side_f1) + b * (below ? p.side_f1 : p.side_f2);
    int64_t kind = below ? 2 : 0;
    if (!(a > 0.0 && b > 0.0)) {
        if (p.gaps < 2) return out;
        const double* m = p.middle;  // π − β, π + β
        e1x = m[0], e1y = m[1], e2x = m[0], e2y = -m[1];
        a = (cp * e2y - sp * e2x) * p.middle_inverse_det;
        b = (e1x * sp - e1y * cp) * p.middle_inverse_det;
        if (!(a > 0.0 && b > 0.0)) return out;
        chord = (a + b) * p.middle_f, kind = 1;
    }
    if (!(chord < f)) return out;
    out.kind = kind, out.f = chord, out.a = a, out.b = b;
    out.u1x = p.bx * e1x - p.by * e1y, out.u1y = p.by * e1x + p.bx * e1y;
    out.u2x = p.bx * e2x - p.by * e2y, out.u2y = p.by * e2x + p.bx * e2y;
    return out;
}

// F** of a cell's six coefficients along (ux, uy): F itself unless a gap of a strong cell holds
// the direction. (Inlined, strong_cell_gap's legs are never computed here: the searches call
// this for every piece of every arc.)
inline double relaxed_tensor_cost_per_length(const double* w, double ux, double uy) {
    const double f = tensor_cost_per_length(w[0], w[1], w[2], w[3], w[4], w[5], ux, uy);
    const CellGap g = strong_cell_gap(w, ux, uy, f);
    return g.kind < 0 ? f : g.f;
}

}  // namespace anisonav
