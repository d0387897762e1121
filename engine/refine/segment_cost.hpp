// The exact cost of any straight segment under the segment rule.
//
// Σ fraction_i · |g|·F_i(ĝ) over the cells crossed, g the ground vector of the segment through
// the Jacobian of its start's row class.  A piece along a cell edge takes the cheaper of the two
// cells beside it; a piece of positive length in an impassable cell or outside makes the segment
// impassable (+inf); touching a corner is allowed.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "model/traversal.hpp"
#include "refine/cell_cost.hpp"

namespace anisonav {

// Pieces shorter than this (pixels) in impassable cells are corner touches: they do not block.
inline constexpr double kTouch = 1e-9;

// The pieces of one segment at a time, grown when a segment needs more.
struct PieceBuffers {
    std::vector<int64_t> cols, rows, edges;
    std::vector<double> fracs;

    explicit PieceBuffers(int64_t size = 0) { reserve(size); }

    void reserve(int64_t size) {
        if (size <= static_cast<int64_t>(cols.size())) return;
        cols.resize(size), rows.resize(size), edges.resize(size), fracs.resize(size);
    }

    int64_t walk(double x0, double y0, double x1, double y1) {
        reserve(pieces_needed(x0, y0, x1, y1));
        return segment_pieces(x0, y0, x1, y1, cols.data(), rows.data(), fracs.data(),
                              edges.data());
    }
};

struct Ground {
    double x, y;
};

// Ground vector (metres) of a segment, through the Jacobian of its start's row class.
inline Ground ground_vector(const SegmentModel& m, double x0, double y0, double x1, double y1) {
    const int64_t last = m.row_class.shape[0] - 1;
    const int64_t row = std::min(std::max(static_cast<int64_t>(std::floor(y0 + 0.5)),
                                          int64_t{0}),
                                 last);
    const int64_t c = m.row_class[row];
    const auto& j = m.jacobians;
    const double dx = x1 - x0, dy = y1 - y0;
    return {j(c, 0, 0) * dx + j(c, 0, 1) * dy, j(c, 1, 0) * dx + j(c, 1, 1) * dy};
}

// A piece's cost and the cell that costs it: along an edge the cheaper of the cells beside it.
struct PieceCost {
    CellCost cost;
    int64_t row, col;
};

template <class Cost>
PieceCost piece_cost(const SegmentModel& m, int64_t row, int64_t col, int64_t edge, double ux,
                     double uy) {
    const CellCost here = cell_cost<Cost>(m, row, col, ux, uy);
    if (edge != kInside) {
        const int64_t row2 = edge == kWestEdge ? row : row - 1;
        const int64_t col2 = edge == kWestEdge ? col - 1 : col;
        const CellCost beside = cell_cost<Cost>(m, row2, col2, ux, uy);
        if (beside.f < here.f) return {beside, row2, col2};
    }
    return {here, row, col};
}

// Cost of the straight segment (x0, y0) → (x1, y1) (+inf: blocked); with clamping a negative
// segment costs 0.
template <class Cost>
double segment_cost(const SegmentModel& m, PieceBuffers& pieces, double x0, double y0,
                    double x1, double y1) {
    const Ground g = ground_vector(m, x0, y0, x1, y1);
    const double length = std::sqrt(g.x * g.x + g.y * g.y);
    if (length == 0.0) return 0.0;
    const double ux = g.x / length, uy = g.y / length;
    const int64_t n = pieces.walk(x0, y0, x1, y1);
    const int64_t* rows = pieces.rows.data();
    const int64_t* cols = pieces.cols.data();
    const int64_t* edges = pieces.edges.data();
    const double* fracs = pieces.fracs.data();
    double w = 0.0;
    // with per-unit costs a cell's cost depends only on its unit: runs of cells of one unit
    // (the rule) reuse the last unit's
    int64_t last_unit = -1;
    double last_f = 0.0;
    for (int64_t p = 0; p < n; ++p) {
        const int64_t row = rows[p], col = cols[p];
        double f;
        if (!per_unit<Cost>() || edges[p] != kInside || !m.inside(row, col)) {
            f = cell_cost<Cost>(m, row, col, ux, uy).f;
            if (edges[p] == kWestEdge) {
                f = std::min(f, cell_cost<Cost>(m, row, col - 1, ux, uy).f);
            } else if (edges[p] == kNorthEdge) {
                f = std::min(f, cell_cost<Cost>(m, row - 1, col, ux, uy).f);
            }
        } else {
            const int64_t unit = m.unit_index(row, col);
            if (unit != last_unit) last_unit = unit, last_f = cell_cost<Cost>(m, row, col, ux, uy).f;
            f = last_f;
        }
        if (f == kInf) {
            const double ddx = x1 - x0, ddy = y1 - y0;
            if (fracs[p] * std::sqrt(ddx * ddx + ddy * ddy) < kTouch) continue;  // a corner
            return kInf;
        }
        w += fracs[p] * (length * f);
    }
    if (m.clamp && w < 0.0) return 0.0;
    return w;
}

}  // namespace anisonav
