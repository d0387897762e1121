// Whole-map passes over per-cell coefficients: the range of costs per metre of each offset,
// and whether every passable cell is isotropic (then one cost per cell serves the searches).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/views.hpp"
#include "costs/pricing.hpp"

namespace anisonav {

// Least and greatest cost per metre of a friction (costs/frictions.hpp: float32 or float64) over
// all passable cells, per (row class, offset): the same along every offset.
template <class Friction>
void friction_cost_range(const DenseUnitIndex& unit_index, const Dense<const bool, 1>& passable,
                         const Dense<const int32_t, 1>& row_class, const Friction& friction,
                         const Dense<double, 2>& least, const Dense<double, 2>& greatest) {
    const int64_t n_offsets = least.shape[1];
    for (int64_t row = 0; row < unit_index.rows; ++row) {
        const int64_t klass = row_class[row];
        double lo = least(klass, 0), hi = greatest(klass, 0);
        for (int64_t col = 0; col < unit_index.cols; ++col) {
            if (!passable[unit_index(row, col)]) continue;
            const double f = friction(row, col);
            lo = std::min(lo, f);
            hi = std::max(hi, f);
        }
        for (int64_t k = 0; k < n_offsets; ++k) least(klass, k) = lo, greatest(klass, k) = hi;
    }
}

// The same for six coefficients per cell (tensors; relax: by F**), per (row class, offset), into
// least / greatest (filled with +inf / −inf by the caller).
inline void cell_cost_range(const DenseUnitIndex& unit_index, const Dense<const bool, 1>& passable,
                            const Dense<const int32_t, 1>& row_class,
                            const Dense<const double, 3>& coefficients,
                            const Dense<const double, 3>& ground, const Dense<double, 2>& least,
                            const Dense<double, 2>& greatest, bool relax) {
    const int64_t n_offsets = ground.shape[1];
    for (int64_t row = 0; row < unit_index.rows; ++row) {
        const int64_t klass = row_class[row];
        for (int64_t k = 0; k < n_offsets; ++k) {
            const double gx = ground(klass, k, 0), gy = ground(klass, k, 1);
            const double length = std::sqrt(gx * gx + gy * gy);
            double lo = least(klass, k), hi = greatest(klass, k);
            for (int64_t col = 0; col < unit_index.cols; ++col) {
                if (!passable[unit_index(row, col)]) continue;
                const double f = cell_cost_per_length(coefficients, row, col, gx / length, gy / length,
                                                      relax);
                lo = std::min(lo, f);
                hi = std::max(hi, f);
            }
            least(klass, k) = lo;
            greatest(klass, k) = hi;
        }
    }
}

// Each passable cell's cost per metre sqrt(w11) into out[r, c, 0] (0 elsewhere); false as soon
// as a passable cell is not isotropic (w12, c, b zero and w11 = w22).
inline bool isotropic_costs(const Dense<const double, 3>& w, const Dense<const bool, 2>& passable_cells,
                            const Dense<double, 3>& out) {
    for (int64_t r = 0; r < passable_cells.shape[0]; ++r) {
        for (int64_t c = 0; c < passable_cells.shape[1]; ++c) {
            if (!passable_cells(r, c)) {
                out(r, c, 0) = 0.0;
                continue;
            }
            if (w(r, c, 1) != 0.0 || w(r, c, 3) != 0.0 || w(r, c, 4) != 0.0 ||
                w(r, c, 5) != 0.0 || w(r, c, 0) != w(r, c, 2))
                return false;
            out(r, c, 0) = std::sqrt(w(r, c, 0));
        }
    }
    return true;
}

}  // namespace anisonav
