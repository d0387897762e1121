// The two arc-cost rules, each written once for every pricing and both uses: a search wants
// the arc's cost; accounting also adds the ground length and the cost each piece of the arc
// spends in its unit to shares[2 * unit] and shares[2 * unit + 1].  Costs are before clamping.
//
// Arithmetic is done in the order of anisonav's reference formulas, so that results agree
// to the last bit wherever the compiler keeps IEEE semantics (no contraction, no fast-math).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "core/infinity.hpp"
#include "costs/arc_inputs.hpp"
#include "costs/pricing.hpp"

namespace anisonav {

// ``segment``: the line integral over the cells the segment crosses, each weighted by the
// share of the segment inside it; +inf if it crosses an impassable cell.
struct SegmentRule {
    template <class Pricing, bool Accounting>
    static double cost(const ArcInputs& in, int64_t row, int64_t col, int64_t k, double* shares) {
        const int64_t klass = in.row_class[row];
        double length = 0.0, ux = 0.0, uy = 0.0;
        if constexpr (Pricing::per_cell || Accounting) {
            const double gx = in.ground(klass, k, 0), gy = in.ground(klass, k, 1);
            length = std::sqrt(gx * gx + gy * gy);
            ux = gx / length;
            uy = gy / length;
        }
        double w = 0.0;
        for (int64_t s = in.seg_ptr[k]; s < in.seg_ptr[k + 1]; ++s) {
            const int64_t r = row + in.seg_drow[s];
            const int64_t c = col + in.seg_dcol[s];
            const int64_t unit = in.unit_index(r, c);
            if (!in.passable[unit]) return kInf;
            const double part = in.seg_frac[s] * Pricing::value(in, r, c, klass, unit, k, ux, uy);
            if constexpr (Accounting) {
                shares[2 * unit] += in.seg_frac[s] * length;
                shares[2 * unit + 1] += Pricing::per_cell ? part * length : part;
            }
            w += part;
        }
        return Pricing::per_cell ? w * length : w;
    }

    // The cost of an arc whose every cell is passable and costs f per metre (a box of one
    // friction): the sum above, in its order, with no look at the cells — the same bits.
    static double uniform_cost(const ArcInputs& in, int64_t klass, int64_t k, double f) {
        const double gx = in.ground(klass, k, 0), gy = in.ground(klass, k, 1);
        const double length = std::sqrt(gx * gx + gy * gy);
        double w = 0.0;
        for (int64_t s = in.seg_ptr[k]; s < in.seg_ptr[k + 1]; ++s) w += in.seg_frac[s] * f;
        return w * length;
    }
};

// ``origin`` (the paper's rule): the whole arc at the cost of the cell it starts from; +inf if
// it ends in an impassable cell.
struct OriginRule {
    template <class Pricing, bool Accounting>
    static double cost(const ArcInputs& in, int64_t row, int64_t col, int64_t k, double* shares) {
        const int64_t head_unit = in.unit_index(row + in.offsets(k, 1), col + in.offsets(k, 0));
        const int64_t klass = in.row_class[row];
        const int64_t unit = in.unit_index(row, col);
        double w;
        double length = 0.0;
        if constexpr (Pricing::per_cell || Accounting) {
            const double gx = in.ground(klass, k, 0), gy = in.ground(klass, k, 1);
            length = std::sqrt(gx * gx + gy * gy);
            if constexpr (Pricing::per_cell) {
                if (!in.passable[head_unit]) return kInf;
                w = length * Pricing::value(in, row, col, klass, unit, k, gx / length, gy / length);
            } else {
                w = Pricing::value(in, row, col, klass, unit, k, 0.0, 0.0);
            }
        } else {
            w = Pricing::value(in, row, col, klass, unit, k, 0.0, 0.0);
        }
        if constexpr (Accounting) {
            shares[2 * unit] += length;
            shares[2 * unit + 1] += w;
        }
        return in.passable[head_unit] ? w : kInf;
    }

    // The cost of an arc whose every cell is passable and costs f per metre.
    static double uniform_cost(const ArcInputs& in, int64_t klass, int64_t k, double f) {
        const double gx = in.ground(klass, k, 0), gy = in.ground(klass, k, 1);
        const double length = std::sqrt(gx * gx + gy * gy);
        return length * f;
    }
};

}  // namespace anisonav
