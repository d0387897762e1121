// The coarse bound h of a cell (anisonav.search.coarse, "The bound"), from the side tables of
// a bound: per block side its first portal, unit direction, length and least Φ (geom), where
// each portal lies along it (pos) and its Φ (val), all in the block's plane ("Block metrics":
// geom(bi, bj, 0, 6:10) then holds the block's pixel → plane map, else the plane is the
// ground's, metric).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "astar/portals.hpp"
#include "core/views.hpp"
#include "costs/rules.hpp"  // kInf

namespace anisonav {

// What cell_bound reads: the grid's rates and metric, a bound's side tables and sources.
struct CoarseBoundTables {
    View<const double, 2> rho;      // (nbr, nbc) least reduced rate of each block
    View<const double, 2> metric;   // (2, 2) pixel (col, row) → ground
    int64_t k = 1;
    View<const double, 4> geom;     // (nbr, nbc, 4, 6), or (nbr, nbc, 4, 10) with block planes
    View<const double, 4> pos;      // (nbr, nbc, 4, slots + 1)
    View<const double, 4> val;      // (nbr, nbc, 4, slots + 1)
    View<const int64_t, 1> source_rows, source_cols;
};

namespace bound_detail {

// min over t ∈ [0, 1] of fa + t·(fb − fa) + rate·|(along − t·length, across)| (convex in t).
inline double segment_minimum(double fa, double fb, double length, double along, double across,
                              double rate) {
    if (length > 0.0 && rate > 0.0) {
        const double s = (fb - fa) / length;
        const double r2 = rate * rate - s * s;
        bool first;
        if (r2 > 0.0) {
            const double root = std::sqrt(r2);
            const double x = along - s * across / root;
            if (x > 0.0 && x < length) return fa + s * along + across * root;
            first = x <= 0.0;
        } else {
            first = s > 0.0;
        }
        if (first) return fa + rate * std::sqrt(along * along + across * across);
        const double rest = along - length;
        return fb + rate * std::sqrt(rest * rest + across * across);
    }
    const double rest = along - length;
    return std::min(fa + rate * std::sqrt(along * along + across * across),
                    fb + rate * std::sqrt(rest * rest + across * across));
}

// low + rate·√squared < best, without the root (rate ≥ 0): a pruning test only.
inline bool beats(double low, double rate, double squared, double best) {
    const double room = best - low;
    return room > 0.0 && rate * rate * squared < room * room;
}

inline double segment_bound(const CoarseBoundTables& b, int64_t bi, int64_t bj, int64_t side,
                            int64_t t, double along, double across, double rate, double best) {
    const double fa = b.val(bi, bj, side, t), fb = b.val(bi, bj, side, t + 1);
    const double lo = std::min(fa, fb);
    if (!(lo + rate * across < best)) return best;
    const double a0 = b.pos(bi, bj, side, t), a1 = b.pos(bi, bj, side, t + 1);
    const double gap = std::max(std::max(a0 - along, along - a1), 0.0);
    if (!beats(lo, rate, gap * gap + across * across, best)) return best;
    return std::min(best, segment_minimum(fa, fb, a1 - a0, along - a0, across, rate));
}

// Position of a cell centre in block (bi, bj)'s plane.
inline void plane_point(const CoarseBoundTables& b, int64_t bi, int64_t bj, int64_t row,
                        int64_t col, double& px, double& py) {
    if (b.geom.shape[3] <= 6) {
        cell_point(b.metric, row, col, px, py);
        return;
    }
    const double x = static_cast<double>(col) + 0.5, y = static_cast<double>(row) + 0.5;
    px = b.geom(bi, bj, 0, 6) * x + b.geom(bi, bj, 0, 7) * y;
    py = b.geom(bi, bj, 0, 8) * x + b.geom(bi, bj, 0, 9) * y;
}

}  // namespace bound_detail

// h of cell (row, col).  Sides in order of their least Φ, each skipped when it cannot beat the
// best so far; along a side, segments outwards from the foot of the perpendicular, each
// direction stopping once the gap alone cannot beat it.
inline double cell_bound(const CoarseBoundTables& b, int64_t row, int64_t col) {
    using namespace bound_detail;
    const int64_t bi = row / b.k, bj = col / b.k;
    const double rate = b.rho(bi, bj);
    if (!(rate < kInf)) return kInf;
    double px, py;
    plane_point(b, bi, bj, row, col, px, py);
    double best = kInf;
    for (int64_t s = 0; s < b.source_rows.shape[0]; ++s) {
        if (b.source_rows[s] / b.k == bi && b.source_cols[s] / b.k == bj) {
            double sx, sy;
            plane_point(b, bi, bj, b.source_rows[s], b.source_cols[s], sx, sy);
            const double dx = sx - px, dy = sy - py;
            best = std::min(best, rate * std::sqrt(dx * dx + dy * dy));
        }
    }
    const int64_t slots = b.pos.shape[3] - 1;
    double m[4] = {b.geom(bi, bj, 0, 5), b.geom(bi, bj, 1, 5), b.geom(bi, bj, 2, 5),
                   b.geom(bi, bj, 3, 5)};
    for (int o = 0; o < 4; ++o) {
        int64_t side = 0;
        double low = m[0];
        for (int64_t i = 1; i < 4; ++i) {
            if (m[i] < low) {
                side = i;
                low = m[i];
            }
        }
        if (!(low < best)) break;
        m[side] = kInf;
        const double ux = b.geom(bi, bj, side, 2), uy = b.geom(bi, bj, side, 3);
        const double span = b.geom(bi, bj, side, 4);
        const double rx = px - b.geom(bi, bj, side, 0), ry = py - b.geom(bi, bj, side, 1);
        const double along = rx * ux + ry * uy;
        const double across = std::abs(rx * uy - ry * ux);
        if (!(low + rate * across < best)) continue;
        const int64_t foot = std::min<int64_t>(
            std::max<int64_t>(static_cast<int64_t>(along / span * static_cast<double>(slots)), 0),
            slots - 1);
        for (int64_t t = foot; t < slots; ++t) {
            const double gap = std::max(b.pos(bi, bj, side, t) - along, 0.0);
            if (!beats(low, rate, gap * gap + across * across, best)) break;
            best = segment_bound(b, bi, bj, side, t, along, across, rate, best);
        }
        for (int64_t t = foot - 1; t >= 0; --t) {
            const double gap = std::max(along - b.pos(bi, bj, side, t + 1), 0.0);
            if (!beats(low, rate, gap * gap + across * across, best)) break;
            best = segment_bound(b, bi, bj, side, t, along, across, rate, best);
        }
    }
    return best;
}

}  // namespace anisonav
