// The bounded search's fast path: cells whose every arc lies inside one unit and the raster,
// priced from a per-unit table computed as the rule computes it (the same bits).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/views.hpp"

namespace anisonav {

namespace uniform_detail {

template <class Unit>
void uniform_cells(const Unit* units, int64_t rows, int64_t cols,
                   const View<const bool, 1>& passable, int64_t radius,
                   const View<uint8_t, 1>& out) {
    const int64_t span = 2 * radius + 1;
    std::vector<uint8_t> line(static_cast<size_t>(cols));
    std::vector<int64_t> run(static_cast<size_t>(cols), 0);
    for (int64_t r = 0; r < rows; ++r) {
        const Unit* here = units + r * cols;
        const Unit* above = r > 0 ? here - cols : here;  // read only when r > 0
        std::fill(line.begin(), line.end(), 0);
        int64_t same = 0;
        for (int64_t c = 0; c < cols; ++c) {
            same = c > 0 && here[c] == here[c - 1] ? same + 1 : 1;
            if (same >= span && passable[here[c]]) line[c - radius] = 1;
        }
        for (int64_t c = 0; c < cols; ++c) {
            if (!line[c]) {
                run[c] = 0;
            } else if (run[c] > 0 && here[c] == above[c]) {
                run[c] += 1;
            } else {
                run[c] = 1;
            }
            if (run[c] >= span) {
                const int64_t i = (r - radius) * cols + c;
                out[i >> 3] |= static_cast<uint8_t>(1 << (i & 7));
            }
        }
    }
}

}  // namespace uniform_detail

// One bit per cell (flat, bit i & 7 of byte i >> 3) into out (zeroed by the caller): 1 where
// every cell of the (2·radius + 1)² box around a cell holds its passable unit and lies inside
// the raster.  Runs of equal units along each row, then runs of such rows down each column.
inline void uniform_cells(const UnitIndex& unit_index, const View<const bool, 1>& passable,
                          int64_t radius, const View<uint8_t, 1>& out) {
    if (unit_index.narrow)
        uniform_detail::uniform_cells(unit_index.narrow, unit_index.rows, unit_index.cols,
                                      passable, radius, out);
    else
        uniform_detail::uniform_cells(unit_index.wide, unit_index.rows, unit_index.cols,
                                      passable, radius, out);
}

// Reduced cost of every offset's arc inside one unit into out (C, U, K): the segment rule's sum
// over the crossed cells in its order (or the origin rule's whole arc), clamping, then the
// potential.
inline void uniform_costs(const View<const double, 3>& cost, const View<const int64_t, 1>& seg_ptr,
                          const View<const double, 1>& seg_frac,
                          const View<const double, 2>& reduction, bool clamp, bool segment,
                          const View<double, 3>& out) {
    for (int64_t c = 0; c < cost.shape[0]; ++c) {
        for (int64_t u = 0; u < cost.shape[1]; ++u) {
            for (int64_t k = 0; k < cost.shape[2]; ++k) {
                double w = 0.0;
                if (segment) {
                    for (int64_t s = seg_ptr[k]; s < seg_ptr[k + 1]; ++s)
                        w += seg_frac[s] * cost(c, u, k);
                } else {
                    w = cost(c, u, k);
                }
                if (clamp && w < 0.0) w = 0.0;
                w -= reduction(c, k);
                out(c, u, k) = w > 0.0 ? w : 0.0;
            }
        }
    }
}

}  // namespace anisonav
