// Whole-grid passes over a coarse bound: its side tables (what cell_bound reads of each block
// side, gathered once per bound), every cell's bound, the corridor test's per-block sums and
// the least bound near a window's open edges.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "astar/block_metrics.hpp"
#include "astar/cell_bound.hpp"
#include "astar/portals.hpp"

namespace anisonav {

struct SideTables {
    View<double, 4> geom, pos, val;  // zeros, zeros and +inf on entry (the caller's arrays)
};

// The side tables in each block's plane; with block planes (geom of 10 columns) side 0's
// columns 6–9 get the block's pixel → plane map, metric composed with its class's.
inline void side_tables(const PortalGrid& g, const View<const double, 2>& points,
                        const View<const double, 1>& phi, const BlockMetrics& blocks,
                        const View<const double, 2>& metric, const SideTables& out) {
    std::vector<int64_t> ids(static_cast<size_t>(g.entries()));
    const bool planes = out.geom.shape[3] > 6;
    for (int64_t bi = 0; bi < g.nbr; ++bi) {
        for (int64_t bj = 0; bj < g.nbc; ++bj) {
            g.block_portals(bi, bj, ids.data());
            const int64_t cls = blocks.of(bi, bj);
            if (planes) {
                double m[4];
                blocks.compose(cls, metric, m);
                for (int i = 0; i < 4; ++i) out.geom(bi, bj, 0, 6 + i) = m[i];
            }
            auto at = [&](int64_t q, double& x, double& y) {
                x = points(q, 0);
                y = points(q, 1);
                blocks.apply(cls, x, y);
            };
            for (int64_t side = 0; side < 4; ++side) {
                out.geom(bi, bj, side, 5) = kInf;
                const int64_t first = ids[side], last = ids[4 * g.slots + side];
                if (first < 0) continue;
                double fx, fy, lx, ly;
                at(first, fx, fy);
                at(last, lx, ly);
                const double ex = lx - fx, ey = ly - fy;
                const double span = std::sqrt(ex * ex + ey * ey);
                if (span == 0.0) continue;
                const double ux = ex / span, uy = ey / span;
                double low = kInf;
                for (int64_t t = 0; t <= g.slots; ++t) {
                    const int64_t q = ids[4 * t + side];
                    double qx, qy;
                    at(q, qx, qy);
                    out.pos(bi, bj, side, t) = (qx - fx) * ux + (qy - fy) * uy;
                    out.val(bi, bj, side, t) = phi[q];
                    low = std::min(low, phi[q]);
                }
                out.geom(bi, bj, side, 0) = fx;
                out.geom(bi, bj, side, 1) = fy;
                out.geom(bi, bj, side, 2) = ux;
                out.geom(bi, bj, side, 3) = uy;
                out.geom(bi, bj, side, 4) = span;
                out.geom(bi, bj, side, 5) = low;
            }
        }
    }
}

// h of every cell into out (rows, cols).
inline void field_bound(const CoarseBoundTables& b, const View<double, 2>& out) {
    for (int64_t r = 0; r < out.shape[0]; ++r)
        for (int64_t c = 0; c < out.shape[1]; ++c) out(r, c) = cell_bound(b, r, c);
}

// Per block: min over its portals of Φ_a + Φ_b, a lower bound of h_a + h_b over its cells
// (+inf for blocks of no passable cell).
inline void block_through(const PortalGrid& g, const View<const double, 2>& rho,
                          const View<const double, 1>& phi_a, const View<const double, 1>& phi_b,
                          const View<double, 2>& out) {
    std::vector<int64_t> ids(static_cast<size_t>(g.entries()));
    for (int64_t bi = 0; bi < g.nbr; ++bi) {
        for (int64_t bj = 0; bj < g.nbc; ++bj) {
            out(bi, bj) = kInf;
            if (!(rho(bi, bj) < kInf)) continue;
            g.block_portals(bi, bj, ids.data());
            double best = kInf;
            for (const int64_t q : ids)
                if (q >= 0) best = std::min(best, phi_a[q] + phi_b[q]);
            out(bi, bj) = best;
        }
    }
}

// Which edges of a grid are open (the world goes on beyond a window there).
struct OpenEdges {
    bool top, bottom, left, right;
};

// Least h over the cells within width of the open edges (+inf when none is open).
inline double band_minimum(const CoarseBoundTables& b, int64_t rows, int64_t cols, int64_t width,
                           OpenEdges e) {
    double best = kInf;
    for (int64_t r = 0; r < rows; ++r) {
        const bool near_row = (e.top && r < width) || (e.bottom && r >= rows - width);
        for (int64_t c = 0; c < cols; ++c) {
            if (near_row || (e.left && c < width) || (e.right && c >= cols - width)) {
                const double h = cell_bound(b, r, c);
                if (h < best) best = h;
            }
        }
    }
    return best;
}

}  // namespace anisonav
