// Exact accounting of a polyline, segment by segment: metres and cost per unit, each segment's
// cost, the switchback (envelope gap) saving most on each segment, and what an arc-slope model
// adds of its own.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "refine/segment_cost.hpp"

namespace anisonav {

struct PolylineAccount {
    View<double, 1> lengths, costs;  // (U,): ground metres and cost (F** when relaxed) per unit
    View<double, 1> segment, saved;  // (M − 1,): each segment's cost (unclamped), Σ (F − F**)·length
    View<int64_t, 1> gap;            // (M − 1,): the gap saving most (−1: none)
    View<double, 1> leg1, leg2;      // (M − 1,): metres along its first and second leg
    View<double, 1> slope;           // (M − 1,): the arc-slope model's own terms t
};

// What one segment's gaps save and the metres of their legs, gap by gap.
struct GapTally {
    std::vector<double> saved, legs;
    explicit GapTally(int64_t gaps)
        : saved(std::max<int64_t>(gaps, 1)), legs(2 * std::max<int64_t>(gaps, 1)) {}
    void clear() {
        std::fill(saved.begin(), saved.end(), 0.0);
        std::fill(legs.begin(), legs.end(), 0.0);
    }
};

// The pieces of (x0, y0) → (x1, y1) into the outputs of segment s, their costs times factor
// (an arc-slope model's m; 1 without one).
template <class Cost>
void account_pieces(const SegmentModel& m, PieceBuffers& pieces, double x0, double y0,
                    double x1, double y1, double factor, int64_t s, const PolylineAccount& out,
                    GapTally& tally) {
    const Ground g = ground_vector(m, x0, y0, x1, y1);
    const double length = std::sqrt(g.x * g.x + g.y * g.y);
    if (length == 0.0) return;
    const double ux = g.x / length, uy = g.y / length;
    const int64_t n = pieces.walk(x0, y0, x1, y1);
    for (int64_t p = 0; p < n; ++p) {
        const PieceCost pc =
            piece_cost<Cost>(m, pieces.rows[p], pieces.cols[p], pieces.edges[p], ux, uy);
        const CellCost& c = pc.cost;
        if (c.f == kInf) continue;  // a corner touched (refined paths cross no impassable cell)
        const int64_t unit = m.unit_index(pc.row, pc.col);
        const double frac = pieces.fracs[p];
        const double piece = frac * length;
        out.lengths[unit] += piece;
        out.costs[unit] += factor * (frac * (length * c.f));
        out.segment[s] += factor * (frac * (length * c.f));
        if (c.gap >= 0) {
            out.saved[s] += piece * (c.plain - c.f);
            tally.saved[c.gap] += piece * (c.plain - c.f);
            tally.legs[2 * c.gap] += piece * c.a;
            tally.legs[2 * c.gap + 1] += piece * c.b;
        }
    }
}

// The outputs are zeroed here (gap set to −1) and filled.
template <class Cost, class Slope>
void account_polyline(const SegmentModel& m, const double* px, const double* py, int64_t points,
                      const PolylineAccount& out) {
    const int64_t segments = points - 1;
    const int64_t n_gaps = m.relax_cells ? kCellGapKinds : m.gaps.shape[0];
    for (int64_t u = 0; u < out.lengths.shape[0]; ++u) out.lengths[u] = 0.0, out.costs[u] = 0.0;
    for (int64_t s = 0; s < segments; ++s) {
        out.segment[s] = 0.0, out.saved[s] = 0.0, out.gap[s] = -1;
        out.leg1[s] = 0.0, out.leg2[s] = 0.0, out.slope[s] = 0.0;
    }
    GapTally tally(n_gaps);
    PieceBuffers pieces(m.unit_index.rows + m.unit_index.cols + 8);
    for (int64_t s = 0; s < segments; ++s) {
        tally.clear();
        if constexpr (Slope::code == NoSlope::code) {
            account_pieces<Cost>(m, pieces, px[s], py[s], px[s + 1], py[s + 1], 1.0, s, out,
                                 tally);
        } else {
            for_each_part(m, px[s], py[s], px[s + 1], py[s + 1], [&](const Part& part) {
                const auto [factor, own] = part_terms<Slope>(m, part);
                account_pieces<Cost>(m, pieces, part.x0, part.y0, part.x1, part.y1, factor, s,
                                     out, tally);
                out.segment[s] += own, out.slope[s] += own;
            });
        }
        if (n_gaps == 0) continue;
        // the first of the largest savings, as numpy's argmax
        const auto most = std::max_element(tally.saved.begin(), tally.saved.end());
        if (*most > 0.0) {
            const int64_t best = most - tally.saved.begin();
            out.gap[s] = best, out.leg1[s] = tally.legs[2 * best];
            out.leg2[s] = tally.legs[2 * best + 1];
        }
    }
}

}  // namespace anisonav
