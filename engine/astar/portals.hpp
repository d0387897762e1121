// The portal graph's numbering: portals on the lines between blocks of k × k cells.
//
// Along every side of a block the portals sit at along[t] (t = 0 .. slots; 0 and k are the
// corners).  They are numbered on the vertical lines x = J·k (J = 1 .. nbc−1), index
// bi·slots + t down the line (clipped to the raster), then on the horizontal lines y = I·k
// (I = 1 .. nbr−1), index bj·slots + t along it, except the corners already numbered on a
// vertical line (anisonav.search.coarse documents the scheme).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/views.hpp"

namespace anisonav {

// A grid of rows × cols cells in blocks of k, with the portal positions along a side.
struct PortalGrid {
    int64_t rows = 0, cols = 0, k = 1;
    View<const double, 1> along;
    int64_t nbr = 0, nbc = 0, slots = 1, ny = 0, nx = 0, n_vertical = 0;

    PortalGrid() = default;
    PortalGrid(int64_t rows_, int64_t cols_, int64_t k_, View<const double, 1> along_)
        : rows(rows_), cols(cols_), k(k_), along(along_) {
        nbr = (rows + k - 1) / k;
        nbc = (cols + k - 1) / k;
        slots = along.shape[0] - 1;
        ny = nbr * slots;
        nx = nbc * slots;
        n_vertical = std::max<int64_t>(nbc - 1, 0) * (ny + 1);
    }

    int64_t portal_count() const { return n_vertical + std::max<int64_t>(nbr - 1, 0) * (nx + 1); }
    int64_t entries() const { return 4 * (slots + 1); }

    int64_t vertical_id(int64_t line, int64_t t) const { return (line - 1) * (ny + 1) + t; }

    int64_t horizontal_id(int64_t line, int64_t t) const {
        if (t % slots == 0 && 1 <= t / slots && t / slots <= nbc - 1)
            return vertical_id(t / slots, line * slots);
        return n_vertical + (line - 1) * (nx + 1) + t;
    }

    double position(int64_t t, int64_t limit) const {
        return std::min(static_cast<double>((t / slots) * k) + along[t % slots],
                        static_cast<double>(limit));
    }

    // The portals on block (bi, bj)'s sides into out[4·t + side] (sides left, right, top,
    // bottom); -1 where the side is the raster's edge.  Corners appear on two sides.
    template <class Out>
    void block_portals(int64_t bi, int64_t bj, Out&& out) const {
        int64_t i = 0;
        for (int64_t t = 0; t <= slots; ++t) {
            const int64_t ty = bi * slots + t, tx = bj * slots + t;
            out[i] = bj >= 1 ? vertical_id(bj, ty) : -1;
            out[i + 1] = bj + 1 <= nbc - 1 ? vertical_id(bj + 1, ty) : -1;
            out[i + 2] = bi >= 1 ? horizontal_id(bi, tx) : -1;
            out[i + 3] = bi + 1 <= nbr - 1 ? horizontal_id(bi + 1, tx) : -1;
            i += 4;
        }
    }

    // The ranges of blocks portal q lies on (2 on a side, 4 at a corner): bi0, bi1, bj0, bj1.
    void portal_blocks(int64_t q, int64_t& bi0, int64_t& bi1, int64_t& bj0, int64_t& bj1) const {
        if (q < n_vertical) {
            const int64_t line = q / (ny + 1) + 1, t = q % (ny + 1);
            const int64_t bi = std::min(t / slots, nbr - 1);
            bi0 = (t % slots == 0 && bi >= 1 && t / slots <= nbr - 1) ? bi - 1 : bi;
            bi1 = bi;
            bj0 = line - 1;
            bj1 = line;
            return;
        }
        const int64_t r = q - n_vertical;
        const int64_t line = r / (nx + 1) + 1, t = r % (nx + 1);
        const int64_t bj = std::min(t / slots, nbc - 1);
        bi0 = line - 1;
        bi1 = line;
        bj0 = (t % slots == 0 && bj >= 1 && t / slots <= nbc - 1) ? bj - 1 : bj;
        bj1 = bj;
    }

    // The entries (4·t + side) of portal q on block (bi, bj), one of the blocks it lies on:
    // its side's, and at a block corner the other side's (-1 where there is none).
    void portal_entries(int64_t q, int64_t bi, int64_t bj, int64_t& first,
                        int64_t& second) const {
        if (q < n_vertical) {
            const int64_t line = q / (ny + 1) + 1, t = q % (ny + 1) - bi * slots;
            const bool left = bj == line - 1;  // the line is the block's right side
            first = 4 * t + (left ? 1 : 0);
            const int64_t corner = left ? slots : 0;
            if (t == 0 && bi >= 1) {
                second = 4 * corner + 2;
            } else if (t == slots && bi + 1 <= nbr - 1) {
                second = 4 * corner + 3;
            } else {
                second = -1;
            }
            return;
        }
        const int64_t line = (q - n_vertical) / (nx + 1) + 1;
        const int64_t t = (q - n_vertical) % (nx + 1) - bj * slots;
        first = 4 * t + (bi == line - 1 ? 3 : 2);
        second = -1;
    }
};

// Ground position of a cell centre under the (col, row) → ground metric.
inline void cell_point(const View<const double, 2>& metric, int64_t row, int64_t col, double& px,
                       double& py) {
    const double x = static_cast<double>(col) + 0.5, y = static_cast<double>(row) + 0.5;
    px = metric(0, 0) * x + metric(0, 1) * y;
    py = metric(1, 0) * x + metric(1, 1) * y;
}

// Pixel (x = col, y = row) positions of all portals, (N, 2); unused ids stay NaN (the caller
// fills them).
inline void portal_points(const PortalGrid& g, const View<double, 2>& out) {
    for (int64_t line = 1; line < g.nbc; ++line) {
        for (int64_t t = 0; t <= g.ny; ++t) {
            const int64_t q = g.vertical_id(line, t);
            out(q, 0) = static_cast<double>(line * g.k);
            out(q, 1) = g.position(t, g.rows);
        }
    }
    for (int64_t line = 1; line < g.nbr; ++line) {
        for (int64_t t = 0; t <= g.nx; ++t) {
            const int64_t q = g.horizontal_id(line, t);
            out(q, 0) = g.position(t, g.cols);
            out(q, 1) = static_cast<double>(line * g.k);
        }
    }
}

// points ← points · metricᵀ, in place.
inline void to_ground(const View<double, 2>& points, const View<const double, 2>& metric) {
    for (int64_t q = 0; q < points.shape[0]; ++q) {
        const double x = points(q, 0), y = points(q, 1);
        points(q, 0) = metric(0, 0) * x + metric(0, 1) * y;
        points(q, 1) = metric(1, 0) * x + metric(1, 1) * y;
    }
}

// block_portals of every block, (nbr, nbc, entries) flattened.
inline std::vector<int32_t> portal_table(const PortalGrid& g) {
    const int64_t e = g.entries();
    std::vector<int32_t> out(static_cast<size_t>(g.nbr * g.nbc * e));
    for (int64_t bi = 0; bi < g.nbr; ++bi)
        for (int64_t bj = 0; bj < g.nbc; ++bj)
            g.block_portals(bi, bj, out.data() + (bi * g.nbc + bj) * e);
    return out;
}

}  // namespace anisonav
