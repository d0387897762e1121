// Exact accounting of a polyline, segment by segment: metres and cost per unit, each segment's
// cost, and the switchback (envelope gap) saving most on each segment.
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
};

// The outputs are zeroed here (gap set to −1) and filled.
template <class Cost>
void account_polyline(const SegmentModel& m, const double* px, const double* py, int64_t points,
                      const PolylineAccount& out) {
    const int64_t segments = points - 1;
    const int64_t n_gaps = m.gaps.shape[0];
    for (int64_t u = 0; u < out.lengths.shape[0]; ++u) out.lengths[u] = 0.0, out.costs[u] = 0.0;
    for (int64_t s = 0; s < segments; ++s) {
        out.segment[s] = 0.0, out.saved[s] = 0.0, out.gap[s] = -1;
        out.leg1[s] = 0.0, out.leg2[s] = 0.0;
    }
    std::vector<double> gap_saved(std::max<int64_t>(n_gaps, 1));
    std::vector<double> gap_legs(2 * std::max<int64_t>(n_gaps, 1));
    PieceBuffers pieces(m.unit_index.rows + m.unit_index.cols + 8);
    for (int64_t s = 0; s < segments; ++s) {
        const Ground g = ground_vector(m, px[s], py[s], px[s + 1], py[s + 1]);
        const double length = std::sqrt(g.x * g.x + g.y * g.y);
        if (length == 0.0) continue;
        const double ux = g.x / length, uy = g.y / length;
        const int64_t n = pieces.walk(px[s], py[s], px[s + 1], py[s + 1]);
        std::fill(gap_saved.begin(), gap_saved.end(), 0.0);
        std::fill(gap_legs.begin(), gap_legs.end(), 0.0);
        for (int64_t p = 0; p < n; ++p) {
            const PieceCost pc =
                piece_cost<Cost>(m, pieces.rows[p], pieces.cols[p], pieces.edges[p], ux, uy);
            const CellCost& c = pc.cost;
            if (c.f == kInf) continue;  // a corner touched (refined paths cross no impassable cell)
            const int64_t unit = m.unit_index(pc.row, pc.col);
            const double frac = pieces.fracs[p];
            const double piece = frac * length;
            out.lengths[unit] += piece;
            out.costs[unit] += frac * (length * c.f);
            out.segment[s] += frac * (length * c.f);
            if (c.gap >= 0) {
                out.saved[s] += piece * (c.plain - c.f);
                gap_saved[c.gap] += piece * (c.plain - c.f);
                gap_legs[2 * c.gap] += piece * c.a;
                gap_legs[2 * c.gap + 1] += piece * c.b;
            }
        }
        if (n_gaps == 0) continue;
        // the first of the largest savings, as numpy's argmax
        const auto most = std::max_element(gap_saved.begin(), gap_saved.end());
        if (*most > 0.0) {
            const int64_t best = most - gap_saved.begin();
            out.gap[s] = best, out.leg1[s] = gap_legs[2 * best], out.leg2[s] = gap_legs[2 * best + 1];
        }
    }
}

}  // namespace anisonav
