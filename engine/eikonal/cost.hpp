// The cost per metre of the eikonal solver: F(d) of a ground displacement and its gradient.
//
// F(d) = sqrt(dᵀWd) + s(c|d|² + |d|⟨b, d⟩), coefficients [w11, w12, w22, c, b1, b2]; per-unit
// rows also carry the gaps of the unit's convex envelope F** (linear in each gap), and strong
// cells of per-cell fields cost theirs (model/cell_envelope.hpp).  The arithmetic follows the
// Python reference operation by operation, so that values agree to the last bit.
#pragma once

#include <cmath>
#include <cstdint>
#include <utility>

#include "core/views.hpp"
#include "eikonal/root.hpp"
#include "model/cell_envelope.hpp"
#include "eikonal/unit_grid.hpp"

namespace anisonav::eikonal {

struct CostGrad {
    double f, gx, gy;
};

// Columns of a unit's coefficient row: the six of F, the gap count, then six per gap.
inline constexpr int kGapCount = 6;
inline constexpr int kFirstGap = 7;
inline constexpr int kGapWidth = 6;

inline CostGrad cost_and_gradient(double w11, double w12, double w22, double c, double b1,
                                  double b2, double dx, double dy) {
    double f = 0.0, gx = 0.0, gy = 0.0;
    const double wx = w11 * dx + w12 * dy;
    const double wy = w12 * dx + w22 * dy;
    const double q = dx * wx + dy * wy;
    if (q > 0.0) {
        const double r = root(q);
        f += r;
        gx += wx / r;
        gy += wy / r;
    }
    if (c != 0.0 || b1 != 0.0 || b2 != 0.0) {
        const double n = root(dx * dx + dy * dy);
        const double bd = b1 * dx + b2 * dy;
        const double s = c * n * n + n * bd;
        if (s != 0.0) {
            const double r = root(std::fabs(s));
            f += s > 0.0 ? r : -r;
            gx += (2.0 * c * dx + bd * dx / n + n * b1) / (2.0 * r);
            gy += (2.0 * c * dy + bd * dy / n + n * b2) / (2.0 * r);
        }
    }
    return {f, gx, gy};
}

inline double cost_only(double w11, double w12, double w22, double c, double b1, double b2,
                        double dx, double dy) {
    double f = 0.0;
    const double q = dx * (w11 * dx + w12 * dy) + dy * (w12 * dx + w22 * dy);
    if (q > 0.0) f += root(q);
    if (c != 0.0 || b1 != 0.0 || b2 != 0.0) {
        const double n = root(dx * dx + dy * dy);
        const double s = c * n * n + n * (b1 * dx + b2 * dy);
        if (s != 0.0) {
            const double r = root(std::fabs(s));
            f += s > 0.0 ? r : -r;
        }
    }
    return f;
}

// cost_and_gradient given n = |d| and 1/n: every cell a move crosses is priced at the same d.
inline CostGrad cost_and_gradient_n(double w11, double w12, double w22, double c, double b1,
                                    double b2, double dx, double dy, double n, double inv_n) {
    double f = 0.0, gx = 0.0, gy = 0.0;
    const double wx = w11 * dx + w12 * dy;
    const double wy = w12 * dx + w22 * dy;
    const double q = dx * wx + dy * wy;
    if (q > 0.0) {
        const double r = root(q);
        f += r;
        const double ir = 1.0 / r;
        gx += wx * ir;
        gy += wy * ir;
    }
    if (c != 0.0 || b1 != 0.0 || b2 != 0.0) {
        const double bd = b1 * dx + b2 * dy;
        const double s = n * (c * n + bd);
        if (s != 0.0) {
            const double r = root(std::fabs(s));
            f += s > 0.0 ? r : -r;
            const double h = 0.5 / r;
            const double a = (2.0 * c + bd * inv_n) * h;  // ∇s = (2c + ⟨b,d⟩/n)·d + n·b, over 2r
            gx += a * dx + n * b1 * h;
            gy += a * dy + n * b2 * h;
        }
    }
    return {f, gx, gy};
}

inline double cost_only_n(double w11, double w12, double w22, double c, double b1, double b2,
                          double dx, double dy, double n) {
    double f = 0.0;
    const double q = dx * (w11 * dx + w12 * dy) + dy * (w12 * dx + w22 * dy);
    if (q > 0.0) f += root(q);
    if (c != 0.0 || b1 != 0.0 || b2 != 0.0) {
        const double s = n * (c * n + (b1 * dx + b2 * dy));
        if (s != 0.0) {
            const double r = root(std::fabs(s));
            f += s > 0.0 ? r : -r;
        }
    }
    return f;
}

// A unit's coefficient row: F** — linear in a gap of its convex envelope, else F.
struct UnitRow {
    const double* co;  // contiguous row of UNIT_WIDTH values
    int64_t step;      // stride between columns, in elements

    double operator[](int64_t i) const { return co[i * step]; }

    // The gap containing d strictly, or -1.
    int gap_of(double dx, double dy) const {
        const int gaps = static_cast<int>((*this)[kGapCount]);
        for (int i = 0; i < gaps; ++i) {
            const int64_t o = kFirstGap + kGapWidth * i;
            if ((*this)[o] * dy - (*this)[o + 1] * dx > 0.0 &&
                dx * (*this)[o + 3] - dy * (*this)[o + 2] > 0.0)
                return i;
        }
        return -1;
    }

    CostGrad cost(double dx, double dy) const {
        const int g = gap_of(dx, dy);
        if (g >= 0) {
            const int64_t o = kFirstGap + kGapWidth * g;
            const double gx = (*this)[o + 4], gy = (*this)[o + 5];
            return {gx * dx + gy * dy, gx, gy};
        }
        return cost_and_gradient((*this)[0], (*this)[1], (*this)[2], (*this)[3], (*this)[4],
                                 (*this)[5], dx, dy);
    }

    double cost_only(double dx, double dy) const {
        const int g = gap_of(dx, dy);
        if (g >= 0) {
            const int64_t o = kFirstGap + kGapWidth * g;
            return (*this)[o + 4] * dx + (*this)[o + 5] * dy;
        }
        return eikonal::cost_only((*this)[0], (*this)[1], (*this)[2], (*this)[3], (*this)[4],
                                  (*this)[5], dx, dy);
    }
};

inline UnitRow unit_row(const View<const double, 2>& unit_co, int64_t u) {
    return {&unit_co(u, 0), unit_co.stride[1]};
}

// The cost policy of per-unit fields: every cell costs its unit's F**.
template <class Units>
struct UnitCosts {
    static constexpr bool per_cell = false;
    Units units;
    View<const double, 2> unit_co;

    CostGrad cost(int64_t r, int64_t c, double dx, double dy) const {
        return unit_row(unit_co, units(r, c)).cost(dx, dy);
    }
    CostGrad cost_at(double, double, int64_t r, int64_t c, double dx, double dy) const {
        return cost(r, c, dx, dy);
    }
    double cost_only_at(double, int64_t r, int64_t c, double dx, double dy) const {
        return unit_row(unit_co, units(r, c)).cost_only(dx, dy);
    }
    // cost(r, c, dx, dy).f to the last bit, without the gradient's divisions.
    double value(int64_t r, int64_t c, double dx, double dy) const {
        return unit_row(unit_co, units(r, c)).cost_only(dx, dy);
    }
    // The cells (r, c0..c1) of a row, as an address range.
    std::pair<const void*, const void*> row_span(int64_t r, int64_t c0, int64_t c1) const {
        return {&units.data[r * units.row_stride + c0 * units.col_stride],
                &units.data[r * units.row_stride + c1 * units.col_stride] + 1};
    }
};

// F** of a strong cell of six coefficients (k, stride s) with a negative eigenvalue along d
// (|d| = n, or n < 0: not known yet), given F there: F itself unless d lies in a gap of its
// envelope, where F** is linear, its gradient the p with ⟨p, u1⟩ = F(u1) and ⟨p, u2⟩ = F(u2) at
// the gap's legs.
[[gnu::noinline]] inline CostGrad strong_cell_cost(const double* k, int64_t s, double dx,
                                                   double dy, double n, const CostGrad& plain) {
    if (n < 0.0) n = root(dx * dx + dy * dy);
    if (!(n > 0.0)) return plain;
    const double w[6] = {0.0, 0.0, 0.0, k[3 * s], k[4 * s], k[5 * s]};
    const double inv_n = 1.0 / n;
    const CellGap g = strong_cell_gap(w, dx * inv_n, dy * inv_n, plain.f * inv_n);
    if (g.kind < 0) return plain;
    const double f1 = envelope_detail::signed_root(w[3] + w[4] * g.u1x + w[5] * g.u1y);
    const double f2 = envelope_detail::signed_root(w[3] + w[4] * g.u2x + w[5] * g.u2y);
    const double det = g.u1x * g.u2y - g.u1y * g.u2x;
    return {n * g.f, (f1 * g.u2y - f2 * g.u1y) / det, (g.u1x * f2 - g.u2x * f1) / det};
}

// The same, told apart inline from the cells it cannot change (weak, mixed and convex strong
// cells, frictions), which keep F at the price of a few comparisons.
inline CostGrad relaxed_cell_cost(const double* k, int64_t s, double dx, double dy, double n,
                                  const CostGrad& plain) {
    if (!strong_nonconvex(k[0], k[s], k[2 * s], k[3 * s], k[4 * s], k[5 * s])) return plain;
    return strong_cell_cost(k, s, dx, dy, n, plain);
}

// A per-cell cost: F of the cell's six coefficients, or with Relax a strong cell's F** (the
// march is compiled both ways, so that fields with no such cell pay nothing for the test).
template <bool Relax>
inline CostGrad cell_cost(const double* k, int64_t s, double dx, double dy, double n,
                          const CostGrad& plain) {
    if constexpr (Relax) {
        return relaxed_cell_cost(k, s, dx, dy, n, plain);
    } else {
        return plain;
    }
}

// The cost policy of per-cell (terrain) fields: every cell has its own six coefficients (with
// Relax, a strong cell with a negative eigenvalue its convex envelope).
template <class Units, bool Relax>
struct CellCosts {
    static constexpr bool per_cell = true;
    Units units;
    View<const double, 2> unit_co;
    View<const double, 3> cell_co;

    const double* row(int64_t r, int64_t c) const { return &cell_co(r, c, 0); }

    CostGrad cost(int64_t r, int64_t c, double dx, double dy) const {
        const double* k = row(r, c);
        const int64_t s = cell_co.stride[2];
        const CostGrad plain =
            cost_and_gradient(k[0], k[s], k[2 * s], k[3 * s], k[4 * s], k[5 * s], dx, dy);
        return cell_cost<Relax>(k, s, dx, dy, -1.0, plain);
    }
    CostGrad cost_at(double n, double inv_n, int64_t r, int64_t c, double dx, double dy) const {
        const double* k = row(r, c);
        const int64_t s = cell_co.stride[2];
        const CostGrad plain = cost_and_gradient_n(k[0], k[s], k[2 * s], k[3 * s], k[4 * s],
                                                   k[5 * s], dx, dy, n, inv_n);
        return cell_cost<Relax>(k, s, dx, dy, n, plain);
    }
    double cost_only_at(double n, int64_t r, int64_t c, double dx, double dy) const {
        const double* k = row(r, c);
        const int64_t s = cell_co.stride[2];
        const double f = cost_only_n(k[0], k[s], k[2 * s], k[3 * s], k[4 * s], k[5 * s], dx, dy, n);
        return cell_cost<Relax>(k, s, dx, dy, n, {f, 0.0, 0.0}).f;
    }
    double value(int64_t r, int64_t c, double dx, double dy) const { return cost(r, c, dx, dy).f; }
    std::pair<const void*, const void*> row_span(int64_t r, int64_t c0, int64_t c1) const {
        return {row(r, c0), row(r, c1) + 5 * cell_co.stride[2] + 1};
    }
};

}  // namespace anisonav::eikonal
