// The cost per metre of a cell along a direction, for the segment rule of any straight segment.
//
// Four variants, one policy type each: per-unit coefficients (Fixed), the same with the
// convex envelope F** where a unit has gaps (Relaxed), per-cell coefficients (PerCell) and the
// same with the envelope of strong cells (PerCellRelaxed, model/cell_envelope.hpp).
// Kernels are templates over the policy, chosen once per call (with_cost_model).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "core/infinity.hpp"
#include "core/views.hpp"
#include "costs/frictions.hpp"
#include "model/cell_envelope.hpp"

namespace anisonav {

// The arrays of a field as the segment kernels see them (the Python side's model tuple).
struct SegmentModel {
    UnitIndex unit_index;
    View<const bool, 1> passable;
    View<const double, 2> unit_coefficients;  // (U, 6): [w11, w12, w22, c, b1, b2]
    View<const double, 3> cell_coefficients;  // (rows, cols, 6 or 1), or a (1, 1, 6) stand-in
    View<const float, 3> cell_frictions32;    // (rows, cols, 1) float32 frictions, or empty
    View<const double, 1> divisor;            // (rows,) frictions per cell crossed ÷ this, or empty
    bool per_cell = false;
    View<const int64_t, 1> gap_ptr;  // unit u's gaps are rows gap_ptr[u]:gap_ptr[u + 1]
    View<const double, 2> gaps;      // (G, 6): [u1x, u1y, u2x, u2y, F(u1), F(u2)]
    bool relax = false;
    bool relax_cells = false;  // per-cell tensors by F**: gaps are the kinds of CellGap
    View<const double, 3> jacobians;  // (C, 2, 2)
    View<const int32_t, 1> row_class;
    bool clamp = false;
    // an arc-slope model (slope_code 0: none): the DEM, the model's parameters (the layout of
    // costs/slopes.hpp) and the longest segment it costs in one part (pixels)
    View<const double, 2> heights;
    View<const double, 1> slope_params;
    int64_t slope_code = 0;
    double part_length = 1.0;
    // whether the refinement puts zig-zags where the tables keep F but the model at a segment's
    // midpoint drives cheaper as one (the relaxation asked for, but impossible in the tables)
    bool zigzags = false;

    // Whether the per-cell coefficients are frictions, one per cell, and a cell's cost per metre.
    bool frictions() const { return cell_frictions32.data != nullptr || cell_coefficients.shape[2] == 1; }
    double friction(int64_t row, int64_t col) const {
        if (cell_frictions32.data != nullptr)
            return Frictions<float, View>{cell_frictions32, divisor}(row, col);
        return Frictions<double, View>{cell_coefficients, divisor}(row, col);
    }

    bool inside(int64_t row, int64_t col) const {
        return row >= 0 && row < unit_index.rows && col >= 0 && col < unit_index.cols;
    }
};

// What a cell costs along a direction: F or F**, F itself, the gap used (-1: none) and the
// metres of each leg per metre of progress.
struct CellCost {
    double f = kInf, plain = kInf;
    int64_t gap = -1;
    double a = 0.0, b = 0.0;
};

// sqrt(uᵀWu) + s(c + ⟨b, u⟩) of six coefficients w[0..5] = [w11, w12, w22, c, b1, b2].
inline double coefficient_cost(const double* w, double ux, double uy) {
    const double q = w[0] * ux * ux + 2.0 * w[1] * ux * uy + w[2] * uy * uy;
    const double f = w[3] + w[4] * ux + w[5] * uy;
    const double weak = q > 0.0 ? std::sqrt(q) : 0.0;
    const double strong = f >= 0.0 ? std::sqrt(f) : -std::sqrt(-f);
    return weak + strong;
}

inline double unit_coefficient_cost(const View<const double, 2>& w, int64_t unit, double ux,
                                    double uy) {
    return coefficient_cost(&w(unit, 0), ux, uy);
}

// F** of a unit along (ux, uy) given F: the chord of the first gap whose cone holds the
// direction, if cheaper.
inline CellCost relaxed_cost(const View<const int64_t, 1>& gap_ptr,
                             const View<const double, 2>& gaps, int64_t unit, double ux,
                             double uy, double f) {
    for (int64_t g = gap_ptr[unit]; g < gap_ptr[unit + 1]; ++g) {
        const double u1x = gaps(g, 0), u1y = gaps(g, 1), u2x = gaps(g, 2), u2y = gaps(g, 3);
        const double det = u1x * u2y - u1y * u2x;
        const double a = (ux * u2y - uy * u2x) / det;
        const double b = (u1x * uy - u1y * ux) / det;
        if (a > 0.0 && b > 0.0) {
            const double chord = a * gaps(g, 4) + b * gaps(g, 5);
            if (chord < f) return {chord, f, g, a, b};
            return {f, f, -1, 0.0, 0.0};
        }
    }
    return {f, f, -1, 0.0, 0.0};
}

struct Fixed {
    static CellCost of(const SegmentModel& m, int64_t unit, int64_t, int64_t, double ux,
                       double uy) {
        const double f = unit_coefficient_cost(m.unit_coefficients, unit, ux, uy);
        return {f, f, -1, 0.0, 0.0};
    }
};

struct Relaxed {
    static CellCost of(const SegmentModel& m, int64_t unit, int64_t, int64_t, double ux,
                       double uy) {
        const double f = unit_coefficient_cost(m.unit_coefficients, unit, ux, uy);
        return relaxed_cost(m.gap_ptr, m.gaps, unit, ux, uy, f);
    }
};

// Six coefficients per cell, or one: a friction (cost surfaces, float32 or float64).
struct PerCell {
    static constexpr bool per_cell = true;
    static CellCost of(const SegmentModel& m, int64_t, int64_t row, int64_t col, double ux,
                       double uy) {
        const double f = m.frictions() ? m.friction(row, col)
                                       : coefficient_cost(&m.cell_coefficients(row, col, 0), ux, uy);
        return {f, f, -1, 0.0, 0.0};
    }
};

// The same, strong cells by their envelope: the gap is its kind (CellGap), one of three.
struct PerCellRelaxed {
    static constexpr bool per_cell = true;
    static CellCost of(const SegmentModel& m, int64_t unit, int64_t row, int64_t col, double ux,
                       double uy) {
        const CellCost plain = PerCell::of(m, unit, row, col, ux, uy);
        if (m.frictions()) return plain;
        const CellGap g = strong_cell_gap(&m.cell_coefficients(row, col, 0), ux, uy, plain.f);
        if (g.kind < 0) return plain;
        return {g.f, plain.f, g.kind, g.a, g.b};
    }
};

// Gaps a per-cell envelope tells apart (CellGap's kinds).
inline constexpr int64_t kCellGapKinds = 3;

// Whether a cost model's cost depends on the cell only through its unit.
template <class Cost>
constexpr bool per_unit() {
    return !requires { Cost::per_cell; };
}

// The cost of cell (row, col) along (ux, uy); +inf if impassable or outside the raster.
template <class Cost>
CellCost cell_cost(const SegmentModel& m, int64_t row, int64_t col, double ux, double uy) {
    if (!m.inside(row, col)) return {};
    const int64_t unit = m.unit_index(row, col);
    if (!m.passable[unit]) return {};
    return Cost::of(m, unit, row, col, ux, uy);
}

// Calls f.template operator()<Cost>() with the model's cost policy.
template <class F>
decltype(auto) with_cost_model(const SegmentModel& m, F&& f) {
    if (m.per_cell && m.relax_cells) return f.template operator()<PerCellRelaxed>();
    if (m.per_cell) return f.template operator()<PerCell>();
    if (m.relax) return f.template operator()<Relaxed>();
    return f.template operator()<Fixed>();
}

}  // namespace anisonav
