// How a cell is priced: by its unit's whole-arc cost in the table, or by its own per-cell
// coefficients, either a friction (one cost per metre, the same in every direction; float32 or
// float64) or a tensor [w11, w12, w22, c, b1, b2].
//
// Table pricing gives the cost of a whole arc inside the unit; per-cell pricing a cost per
// metre along the arc's direction (ux, uy), which the rules scale by the arc's length.
#pragma once

#include <cmath>
#include <cstdint>

#include "costs/arc_inputs.hpp"
#include "costs/tensor_cost.hpp"
#include "model/cell_envelope.hpp"

namespace anisonav {

// prefetch(in, v): warm the cache line that prices the arcs out of v, the cell a search settles
// next (-1: none), while it settles this one.  The searches settle cells in an order the hardware
// cannot foresee, and per-cell coefficients are the largest array they read per cell.
struct TablePricing {
    static constexpr bool per_cell = false;
    static void prefetch(const ArcInputs&, int64_t) {}
    static double value(const ArcInputs& in, int64_t, int64_t, int64_t klass, int64_t unit,
                        int64_t k, double, double) {
        return in.cost(klass, unit, k);
    }
};

// A friction per cell stored as T (costs/frictions.hpp): float32 frictions are read as they are,
// half the memory traffic of float64 ones, with the same costs.
template <class T>
struct FrictionPricing {
    static constexpr bool per_cell = true;
    static void prefetch(const ArcInputs& in, int64_t v) {
        if (v >= 0) __builtin_prefetch(in.frictions<T>().values.data + v);
    }
    static double value(const ArcInputs& in, int64_t r, int64_t c, int64_t, int64_t, int64_t,
                        double, double) {
        return in.frictions<T>()(r, c);
    }
};

struct TensorPricing {
    static constexpr bool per_cell = true;
    static void prefetch(const ArcInputs& in, int64_t v) {
        if (v >= 0) __builtin_prefetch(in.coefficients.data + 6 * v);
    }
    static double value(const ArcInputs& in, int64_t r, int64_t c, int64_t, int64_t, int64_t,
                        double ux, double uy) {
        const auto& w = in.coefficients;
        return tensor_cost_per_length(w(r, c, 0), w(r, c, 1), w(r, c, 2), w(r, c, 3), w(r, c, 4),
                                      w(r, c, 5), ux, uy);
    }
};

// The same with the convex envelope F** of strong cells (model/cell_envelope.hpp): relaxed
// per-cell tensors.
struct RelaxedTensorPricing {
    static constexpr bool per_cell = true;
    static void prefetch(const ArcInputs& in, int64_t v) { TensorPricing::prefetch(in, v); }
    static double value(const ArcInputs& in, int64_t r, int64_t c, int64_t, int64_t, int64_t,
                        double ux, double uy) {
        return relaxed_tensor_cost_per_length(&in.coefficients(r, c, 0), ux, uy);
    }
};

// Cost per metre along (ux, uy) in a cell with per-cell coefficients, whichever kind they are
// (relax: F** of strong tensors).
template <class Coefficients>  // a View or a Dense of (rows, cols, 1 or 6) float64
double cell_cost_per_length(const Coefficients& coefficients, int64_t row, int64_t col, double ux,
                            double uy, bool relax = false) {
    if (coefficients.shape[2] == 1) return coefficients(row, col, 0);
    const auto& w = coefficients;
    if (relax) return relaxed_tensor_cost_per_length(&w(row, col, 0), ux, uy);
    return tensor_cost_per_length(w(row, col, 0), w(row, col, 1), w(row, col, 2), w(row, col, 3),
                                  w(row, col, 4), w(row, col, 5), ux, uy);
}

}  // namespace anisonav
