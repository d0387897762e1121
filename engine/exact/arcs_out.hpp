// The arcs out of a settled cell, as Dijkstra's heap and the bucket ring both relax them.
//
// Arcs into settled cells, and arcs that could not improve their head even at the offset's least
// reduced cost, are skipped before they are costed; a cell whose every arc lies in its unit
// (the request's fast path) prices them from the per-unit table — or, for per-cell frictions,
// a cell whose box holds one friction, from its own — with no test of the raster's edges.
// improve(v, k, nd) is called for each arc that lowers its head's distance to nd.
#pragma once

#include <cstdint>

#include "costs/arc_cost.hpp"
#include "costs/uniform_arcs.hpp"
#include "exact/request.hpp"

namespace anisonav {

template <class Cost, class Settled, class Improve>
inline void relax_arcs_out(const ArcInputs& in, const SearchRequest& q, bool fast, int64_t u,
                           UniformArcs<Cost>& uniform, Settled settled, Improve improve) {
    const int64_t cols = in.cols();
    const int64_t row = u / cols, col = u % cols;
    const double du = q.dist[u];
    const int64_t klass = in.row_class[row];
    const bool inside = fast && q.inside_one_unit(u);
    const int64_t unit = inside ? in.unit_index(row, col) : 0;
    double own = 0.0;  // per-cell frictions: the cell's own cost per metre, once for its arcs
    if constexpr (Cost::Pricing::per_cell)
        if (inside) own = Cost::uniform_friction(in, row, col);
    if constexpr (UniformArcs<Cost>::applies)
        if (inside) uniform.cell(own, klass);
    for (int64_t k = 0; k < in.offset_count(); ++k) {
        const int64_t v = inside ? u + in.offsets(k, 1) * cols + in.offsets(k, 0)
                                 : in.head(row, col, k);
        // the distance first: most arcs fail it, and its load is needed anyway, where the
        // cell's state is a second cache line
        if (v < 0 || !(du + q.lower(klass, k) < q.dist[v]) || settled(v)) continue;
        double w;
        if (!inside) {
            w = Cost::reduced(in, q.potential, klass, row, col, k);
        } else if constexpr (UniformArcs<Cost>::applies) {
            w = uniform.cost(in, q.potential, row, col, k);
        } else if constexpr (Cost::Pricing::per_cell) {
            w = Cost::uniform_reduced(in, q.potential, klass, row, col, k, own);
        } else {
            w = q.uniform_cost(klass, unit, k);
        }
        if (w == kInf) continue;
        const double nd = du + w;
        if (nd < q.dist[v]) improve(v, k, nd);
    }
}

}  // namespace anisonav
