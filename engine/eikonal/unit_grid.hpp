// The unit of each cell, for the march's innermost loops: UnitIndex with its cell type fixed
// at compile time (one byte or two), so that no lookup tests which it is.
#pragma once

#include <cstdint>

#include "core/views.hpp"

namespace anisonav::eikonal {

template <class Cell>
struct UnitGrid {
    const Cell* data = nullptr;
    int64_t rows = 0, cols = 0;
    int64_t row_stride = 0, col_stride = 0;

    int64_t operator()(int64_t row, int64_t col) const {
        return data[row * row_stride + col * col_stride];
    }
};

// Run body(grid) with the grid of the index's cell type.
template <class Body>
auto with_unit_grid(const UnitIndex& index, Body&& body) {
    if (index.narrow) {
        return body(UnitGrid<uint8_t>{index.narrow, index.rows, index.cols, index.row_stride,
                                      index.col_stride});
    }
    return body(UnitGrid<uint16_t>{index.wide, index.rows, index.cols, index.row_stride,
                                   index.col_stride});
}

}  // namespace anisonav::eikonal
