// Which cells may skip the march's checks: one-unit neighbourhoods (per-unit fields' fast
// path, per-cell fields' 16-neighbour polygon) and neighbourhoods with no impassable cell.
#pragma once

#include <algorithm>
#include <cstdint>

#include "core/views.hpp"
#include "eikonal/tables.hpp"

namespace anisonav::eikonal {

// 1 where every cell within `radius` (Chebyshev) has the cell's own passable unit.
inline void interior_cells(const UnitIndex& units, const View<const bool, 1>& passable,
                           int64_t radius, const View<uint8_t, 2>& out) {
    const int64_t rows = units.rows, cols = units.cols;
    for (int64_t r = radius; r < rows - radius; ++r) {
        for (int64_t c = radius; c < cols - radius; ++c) {
            const int64_t u = units(r, c);
            if (!passable[u]) continue;
            bool ok = true;
            for (int64_t dr = -radius; dr <= radius && ok; ++dr)
                for (int64_t dc = -radius; dc <= radius; ++dc)
                    if (units(r + dr, c + dc) != u) {
                        ok = false;
                        break;
                    }
            if (ok) out(r, c) = 1;
        }
    }
}

// 0 within `radius` (Chebyshev, inside the raster) of an impassable cell; `out` starts at 1.
inline void clear_cells(const UnitIndex& units, const View<const bool, 1>& passable,
                        int64_t radius, const View<uint8_t, 2>& out) {
    const int64_t rows = units.rows, cols = units.cols;
    for (int64_t r = 0; r < rows; ++r)
        for (int64_t c = 0; c < cols; ++c) {
            if (passable[units(r, c)]) continue;
            for (int64_t rr = std::max<int64_t>(0, r - radius); rr < std::min(rows, r + radius + 1); ++rr)
                for (int64_t cc = std::max<int64_t>(0, c - radius); cc < std::min(cols, c + radius + 1); ++cc)
                    out(rr, cc) = 0;
        }
}

// Mark with kHalf (in place) the cells whose every cell within `radius` (inside the raster)
// has the cell's own passable unit; returns how many.
inline int64_t half_polygon_cells(const UnitIndex& units, const View<const bool, 1>& passable,
                                  const View<uint8_t, 2>& interior, int64_t radius) {
    const int64_t rows = units.rows, cols = units.cols;
    int64_t count = 0;
    for (int64_t r = 0; r < rows; ++r) {
        for (int64_t c = 0; c < cols; ++c) {
            const int64_t u = units(r, c);
            if (!passable[u]) continue;
            bool ok = true;
            for (int64_t rr = std::max<int64_t>(0, r - radius); rr < std::min(rows, r + radius + 1) && ok; ++rr)
                for (int64_t cc = std::max<int64_t>(0, c - radius); cc < std::min(cols, c + radius + 1); ++cc)
                    if (units(rr, cc) != u) {
                        ok = false;
                        break;
                    }
            if (ok) {
                interior(r, c) = static_cast<uint8_t>(interior(r, c) | kHalf);
                ++count;
            }
        }
    }
    return count;
}

}  // namespace anisonav::eikonal
