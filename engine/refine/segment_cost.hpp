// The exact cost of any straight segment under the segment rule, and under an arc-slope model.
//
// The rule: Σ fraction_i · |g|·F_i(ĝ) over the cells crossed, g the ground vector of the
// segment through the Jacobian of its start's row class.  A piece along a cell edge takes the
// cheaper of the two cells beside it; a piece of positive length in an impassable cell or
// outside makes the segment impassable (+inf); touching a corner is allowed.
//
// An arc-slope model costs a segment m·w + t in equal parts no longer than the stencil's
// longest arc, each from its rule cost w, its horizontal length and the rise of the DEM
// interpolated bilinearly at its ends: a stencil arc between cell centres is one part and costs
// what the graph's arc does, while a long segment still climbs what the terrain under it does.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "costs/slopes.hpp"
#include "model/traversal.hpp"
#include "refine/cell_cost.hpp"
#include "refine/heights.hpp"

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

// The segment rule's cost of the straight segment (x0, y0) → (x1, y1), unclamped (+inf:
// blocked).
template <class Cost>
double rule_cost(const SegmentModel& m, PieceBuffers& pieces, double x0, double y0, double x1,
                 double y1) {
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
    return w;
}

// One part of a segment under an arc-slope model: its ends and the DEM's rise between them.
struct Part {
    double x0, y0, x1, y1, rise;
};

// How many equal parts an arc-slope model costs a segment in: the fewest no longer than
// part_length (a stencil arc, whose length is part_length at most, is one).
inline int64_t parts_of(const SegmentModel& m, double x0, double y0, double x1, double y1) {
    const double dx = x1 - x0, dy = y1 - y0;
    const double share = std::sqrt(dx * dx + dy * dy) / m.part_length;
    return std::max<int64_t>(1, static_cast<int64_t>(std::ceil(share * (1.0 - 1e-12))));
}

// f(part) for each part of a segment, in order; the last part ends exactly at (x1, y1).
template <class F>
void for_each_part(const SegmentModel& m, double x0, double y0, double x1, double y1, F&& f) {
    const BilinearHeights heights{m.heights};
    const int64_t n = parts_of(m, x0, y0, x1, y1);
    double px = x0, py = y0, ph = heights.at(x0, y0);
    for (int64_t i = 1; i <= n; ++i) {
        const double share = static_cast<double>(i) / static_cast<double>(n);
        const double qx = i == n ? x1 : x0 + share * (x1 - x0);
        const double qy = i == n ? y1 : y0 + share * (y1 - y0);
        const double qh = heights.at(qx, qy);
        f(Part{px, py, qx, qy, qh - ph});
        px = qx, py = qy, ph = qh;
    }
}

// A part's model factor m and own term t (+inf factor: no such part, or no height known).
template <class Slope>
std::pair<double, double> part_terms(const SegmentModel& m, const Part& part) {
    const Ground g = ground_vector(m, part.x0, part.y0, part.x1, part.y1);
    const double length = std::sqrt(g.x * g.x + g.y * g.y);
    if (length == 0.0) return {1.0, 0.0};
    if (std::isnan(part.rise)) return {kInf, 0.0};
    return Slope::terms(m.slope_params.data, part.rise, length, 1.0 / length);
}

// The cost Σ m·w + t of a segment's parts under an arc-slope model, unclamped (+inf: blocked);
// where the model's factor is the same on every part (r.walk's and Tobler's λ), Σ m·w is
// λ times the rule cost of the whole segment, walked once.
template <class Cost, class Slope>
double sloped_cost(const SegmentModel& m, PieceBuffers& pieces, double x0, double y0,
                   double x1, double y1) {
    double total = 0.0;
    if constexpr (Slope::constant_factor) {
        const double w = rule_cost<Cost>(m, pieces, x0, y0, x1, y1);
        if (w == kInf) return kInf;
        double factor = 1.0;  // every part's (1 only if the segment has no length)
        for_each_part(m, x0, y0, x1, y1, [&](const Part& part) {
            const auto [f, own] = part_terms<Slope>(m, part);
            factor = f;
            total += f == kInf ? kInf : own;
        });
        return factor * w + total;
    } else {
        for_each_part(m, x0, y0, x1, y1, [&](const Part& part) {
            const double w = rule_cost<Cost>(m, pieces, part.x0, part.y0, part.x1, part.y1);
            const auto [factor, own] = part_terms<Slope>(m, part);
            total += (w == kInf || factor == kInf) ? kInf : factor * w + own;
        });
        return total;
    }
}

// Cost of the straight segment (x0, y0) → (x1, y1) (+inf: blocked) under the rule, or the
// arc-slope model Slope (NoSlope: none); with clamping a negative segment costs 0.
template <class Cost, class Slope>
double segment_cost(const SegmentModel& m, PieceBuffers& pieces, double x0, double y0,
                    double x1, double y1) {
    double w;
    if constexpr (Slope::code == NoSlope::code) {
        w = rule_cost<Cost>(m, pieces, x0, y0, x1, y1);
    } else {
        w = sloped_cost<Cost, Slope>(m, pieces, x0, y0, x1, y1);
    }
    if (m.clamp && w < 0.0) return 0.0;
    return w;
}

// The cost of the vector (dx, dy) (pixels) driven at (x, y) with the coefficients F of the cell
// holding it and, under an arc-slope model, the rise of the DEM's tangent plane there: what a
// zig-zag's legs and its chord cost by the model alone, the map's changes aside.
template <class Cost, class Slope>
double local_cost(const SegmentModel& m, double x, double y, double dx, double dy) {
    const Ground g = ground_vector(m, x, y, x + dx, y + dy);
    const double length = std::sqrt(g.x * g.x + g.y * g.y);
    if (length == 0.0) return 0.0;
    const int64_t row = static_cast<int64_t>(std::floor(y + 0.5));
    const int64_t col = static_cast<int64_t>(std::floor(x + 0.5));
    const double w = length * cell_cost<Cost>(m, row, col, g.x / length, g.y / length).plain;
    if constexpr (Slope::code == NoSlope::code) {
        return w;
    } else {
        const auto [gx, gy] = BilinearHeights{m.heights}.gradient(x, y);
        const Part tangent{x, y, x + dx, y + dy, gx * dx + gy * dy};
        const auto [factor, own] = part_terms<Slope>(m, tangent);
        return (w == kInf || factor == kInf) ? kInf : factor * w + own;
    }
}

// Calls f.template operator()<Cost, Slope>() with the model's cost policy and arc-slope model.
template <class F>
decltype(auto) with_segment_model(const SegmentModel& m, F&& f) {
    return with_cost_model(m, [&]<class Cost>() -> decltype(auto) {
        switch (m.slope_code) {
            case RWalk::code: return f.template operator()<Cost, RWalk>();
            case Tobler::code: return f.template operator()<Cost, Tobler>();
            case VerticalFactor::code: return f.template operator()<Cost, VerticalFactor>();
            default: return f.template operator()<Cost, NoSlope>();
        }
    });
}

}  // namespace anisonav
