// The searches' fast path: cells whose every arc lies inside one unit and the raster, priced
// from a per-unit table computed as the rule computes it (the same bits) — or, for per-cell
// frictions, cells whose box holds one friction, priced from their own (ArcCost::uniform_reduced).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/views.hpp"

namespace anisonav {

namespace uniform_detail {

// The bits of the cells whose (2·radius + 1)² box lies inside the raster and holds cells that are
// all `same` as one another and passable: runs of same cells along each row, then runs of such
// rows down each column.  same(r, c, r2, c2) compares two cells; passable(r, c) one.
template <class Same, class Passable>
void uniform_boxes(int64_t rows, int64_t cols, int64_t radius, Same&& same, Passable&& passable,
                   const View<uint8_t, 1>& out) {
    const int64_t span = 2 * radius + 1;
    std::vector<uint8_t> line(static_cast<size_t>(cols));
    std::vector<int64_t> run(static_cast<size_t>(cols), 0);
    for (int64_t r = 0; r < rows; ++r) {
        std::fill(line.begin(), line.end(), 0);
        int64_t along = 0;
        for (int64_t c = 0; c < cols; ++c) {
            along = c > 0 && same(r, c, r, c - 1) ? along + 1 : 1;
            if (along >= span && passable(r, c)) line[c - radius] = 1;
        }
        for (int64_t c = 0; c < cols; ++c) {
            if (!line[c]) {
                run[c] = 0;
            } else if (run[c] > 0 && same(r, c, r - 1, c)) {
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
// the raster.
inline void uniform_cells(const UnitIndex& unit_index, const View<const bool, 1>& passable,
                          int64_t radius, const View<uint8_t, 1>& out) {
    uniform_detail::uniform_boxes(
        unit_index.rows, unit_index.cols, radius,
        [&](int64_t r, int64_t c, int64_t r2, int64_t c2) {
            return unit_index(r, c) == unit_index(r2, c2);
        },
        [&](int64_t r, int64_t c) { return passable[unit_index(r, c)]; }, out);
}

// The same bits for a per-cell friction (costs/frictions.hpp): 1 where the box's cells are
// passable and cost the same per metre, so that every arc out of the cell costs what its own
// friction gives.
template <class Friction>
void uniform_friction_cells(const UnitIndex& unit_index, const View<const bool, 1>& passable,
                            const Friction& friction, int64_t radius, const View<uint8_t, 1>& out) {
    uniform_detail::uniform_boxes(
        unit_index.rows, unit_index.cols, radius,
        [&](int64_t r, int64_t c, int64_t r2, int64_t c2) {
            return friction.same(r, c, r2, c2);
        },
        [&](int64_t r, int64_t c) { return passable[unit_index(r, c)]; }, out);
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
