// Per-cell frictions as the kernels read them: one value per cell, stored as T (float where the
// raster holds float32, widened exactly when read; double otherwise), and, where the values are
// costs per cell crossed (GRASS r.cost's), a divisor per row, the cells' east-west size in
// metres.  A cell's cost per metre is double(value) / divisor[row]: the very division a float64
// friction map makes once, ahead of the search, so that both give the same bits.
#pragma once

#include <cstdint>

#include "core/views.hpp"

namespace anisonav {

template <class T, template <class, int> class V = Dense>
struct Frictions {
    V<const T, 3> values;        // (rows, cols, 1)
    V<const double, 1> divisor;  // (rows,), or empty: the values are costs per metre

    double operator()(int64_t row, int64_t col) const {
        const double f = static_cast<double>(values(row, col, 0));
        return divisor.shape[0] != 0 ? f / divisor[row] : f;
    }

    // Whether two cells cost the same per metre: equal values over equal divisors need no
    // division (distinct values may still divide to the same cost).
    bool same(int64_t row, int64_t col, int64_t row2, int64_t col2) const {
        const bool one_divisor = divisor.shape[0] == 0 || divisor[row] == divisor[row2];
        if (one_divisor && values(row, col, 0) == values(row2, col2, 0)) return true;
        return divisor.shape[0] != 0 && (*this)(row, col) == (*this)(row2, col2);
    }
};

}  // namespace anisonav
