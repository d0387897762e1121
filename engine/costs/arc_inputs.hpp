// What every arc-cost policy reads: the field's units, the stencil's tables, the per-cell
// coefficients and the arc-slope model's heights and parameters (anisonav.search.arcs'
// KernelArrays, viewed in place).
#pragma once

#include <cstdint>
#include <type_traits>

#include "core/views.hpp"
#include "costs/frictions.hpp"

namespace anisonav {

struct ArcInputs {
    DenseUnitIndex unit_index;                 // (rows, cols) unit of each cell
    Dense<const bool, 1> passable;         // (units,)
    Dense<const double, 3> cost;           // (row classes, units, K) a unit's cost of each arc
    Dense<const int32_t, 1> row_class;     // (rows,) the row's Jacobian class
    Dense<const int64_t, 2> offsets;       // (K, 2) (dcol, drow) of each arc
    Dense<const int64_t, 1> seg_ptr;       // (K + 1,) each arc's cells in the seg_* arrays
    Dense<const int64_t, 1> seg_dcol;
    Dense<const int64_t, 1> seg_drow;
    Dense<const double, 1> seg_frac;       // the share of the arc inside each of its cells
    bool clamp = false;                   // gains clamped: no arc costs less than 0
    Dense<const double, 3> coefficients;   // (rows, cols, 6) tensors or (rows, cols, 1) costs
    Dense<const float, 3> coefficients32;  // (rows, cols, 1) costs kept as float32, or empty
    Dense<const double, 1> divisor;        // (rows,) costs per cell crossed ÷ this, or empty
    bool relax_cells = false;              // tensors priced by F** (strong cells' envelope)
    Dense<const double, 3> ground;         // (row classes, K, 2) each arc's ground vector
    Dense<const double, 2> heights;        // the arc-slope models' DEM
    Dense<const double, 1> params;         // their parameters (anisonav.search.slopes)
    Dense<const double, 3> lengths;        // (row classes, K, 2) each arc's L and 1 / L

    // The frictions of one value per cell stored as T (float: coefficients32).
    template <class T>
    Frictions<T> frictions() const {
        if constexpr (std::is_same_v<T, float>) return {coefficients32, divisor};
        else return {coefficients, divisor};
    }

    int64_t rows() const { return unit_index.rows; }
    int64_t cols() const { return unit_index.cols; }
    int64_t offset_count() const { return offsets.shape[0]; }

    // Flat index of the cell offset k leads to from (row, col); -1 outside the raster.
    int64_t head(int64_t row, int64_t col, int64_t k) const {
        const int64_t row2 = row + offsets(k, 1);
        const int64_t col2 = col + offsets(k, 0);
        if (row2 < 0 || row2 >= rows() || col2 < 0 || col2 >= cols()) return -1;
        return row2 * cols() + col2;
    }
};

}  // namespace anisonav
