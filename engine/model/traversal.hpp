// The one walk of a straight segment through the cells of a raster (the segment rule's cells).
//
// Cell (row, col) is the unit square centred on (x, y) = (col, row).  Every user of the
// segment rule walks segments here: the refinement, its accounting, the stencil's tabulated
// arcs, and any kernel that prices arbitrary segments.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace anisonav {

// Edge codes of a piece: inside its cell, along the vertical edge on the cell's west side, or
// along the horizontal edge on its north side.
enum : int64_t { kInside = 0, kWestEdge = 1, kNorthEdge = 2 };

// Entries the piece buffers need for the segment (x0, y0) → (x1, y1).
inline int64_t pieces_needed(double x0, double y0, double x1, double y1) {
    return static_cast<int64_t>(std::abs(x1 - x0) + std::abs(y1 - y0)) + 3;
}

// Fills cols, rows, fracs and edges (anything indexable by [i]: Views, vectors, pointers)
// with the cells crossed in order, their length fractions and edge codes; returns how many.
// Consecutive pieces in one cell are merged.  The buffers need pieces_needed() entries.
template <class Ints, class Reals>
int64_t segment_pieces(double x0, double y0, double x1, double y1, Ints&& cols, Ints&& rows,
                       Reals&& fracs, Ints&& edges) {
    const double dx = x1 - x0, dy = y1 - y0;
    // next crossing of each family of lines, as the integer k of the line k + 1/2
    double kx = 0.0, sx = 0.0, ky = 0.0, sy = 0.0;
    if (dx > 0.0) {
        kx = std::floor(x0 - 0.5) + 1.0, sx = 1.0;
    } else if (dx < 0.0) {
        kx = std::ceil(x0 - 0.5) - 1.0, sx = -1.0;
    }
    if (dy > 0.0) {
        ky = std::floor(y0 - 0.5) + 1.0, sy = 1.0;
    } else if (dy < 0.0) {
        ky = std::ceil(y0 - 0.5) - 1.0, sy = -1.0;
    }
    const bool on_x = dx == 0.0 && (x0 + 0.5) == std::floor(x0 + 0.5);
    const bool on_y = dy == 0.0 && (y0 + 0.5) == std::floor(y0 + 0.5);
    const int64_t edge = on_x ? kWestEdge : (on_y ? kNorthEdge : kInside);
    int64_t n = 0;
    double t0 = 0.0;
    // each crossing's parameter is computed once, when its line becomes the next one
    double tx = sx != 0.0 ? (kx + 0.5 - x0) / dx : 2.0;
    double ty = sy != 0.0 ? (ky + 0.5 - y0) / dy : 2.0;
    while (true) {
        const double t1 = std::min(std::min(tx, ty), 1.0);
        if (t1 > t0) {
            const double mid = 0.5 * (t0 + t1);
            const auto col = static_cast<int64_t>(std::floor(x0 + mid * dx + 0.5));
            const auto row = static_cast<int64_t>(std::floor(y0 + mid * dy + 0.5));
            if (n > 0 && cols[n - 1] == col && rows[n - 1] == row) {
                fracs[n - 1] += t1 - t0;
            } else {
                cols[n] = col, rows[n] = row, fracs[n] = t1 - t0, edges[n] = edge;
                ++n;
            }
            t0 = t1;
        }
        if (t1 >= 1.0) return n;
        if (tx <= t1) {
            kx += sx;
            tx = (kx + 0.5 - x0) / dx;
        }
        if (ty <= t1) {
            ky += sy;
            ty = (ky + 0.5 - y0) / dy;
        }
    }
}

}  // namespace anisonav
