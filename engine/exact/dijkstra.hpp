// Dijkstra / A* on non-negative reduced arc costs, on the engine's binary heap.
//
// Ties go to the lower cell index.  The search stops once every goal is settled, or once the
// least key exceeds the request's limit (every cell whose key is at most the limit is then
// settled).  ``lower[class, k]`` bounds every reduced cost of offset k from below: an arc
// that could not improve its head even at that cost is skipped without being costed.
#pragma once

#include <cstdint>

#include "costs/arc_cost.hpp"
#include "exact/request.hpp"
#include "queues/binary_heap.hpp"

namespace anisonav {

template <class Cost>
int64_t heap_search(const ArcInputs& inputs, const SearchRequest& request) {
    // Local copies: the searches write bytes (parents, states), which C++ lets alias anything,
    // so views reached through a reference would be reloaded after every write.
    const auto in = inputs;
    const auto q = request;
    const int64_t rows = in.rows(), cols = in.cols();
    IndexedHeap heap(rows * cols);
    Goals goals(q, cols);
    auto& dist = q.dist;
    for (int64_t i = 0; i < q.starts.shape[0]; ++i) {  // each start seeded at its reduced cost
        const int64_t s = q.starts[i];
        if (!(q.seeds[i] < dist[s])) continue;
        dist[s] = q.seeds[i];
        heap.push_or_lower(s, q.seeds[i] + goals.heuristic(s));
    }
    int64_t settled = 0;
    const int64_t n_offsets = in.offset_count();
    const bool fast = q.fast(rows * cols);
    while (!heap.empty()) {
        if (heap.top_key() > q.limit) break;
        const int64_t u = heap.pop();
        ++settled;
        if (goals.all_settled_with(u)) break;
        const int64_t row = u / cols, col = u % cols;
        const double du = dist[u];
        const int64_t klass = in.row_class[row];
        const bool inside = fast && q.inside_one_unit(u);
        const int64_t unit = inside ? in.unit_index(row, col) : 0;
        for (int64_t k = 0; k < n_offsets; ++k) {
            const int64_t v = inside ? u + in.offsets(k, 1) * cols + in.offsets(k, 0)
                                     : in.head(row, col, k);
            if (v < 0 || heap.closed(v) || !(du + q.lower(klass, k) < dist[v])) continue;
            const double w = inside ? q.uniform_cost(klass, unit, k)
                                    : Cost::reduced(in, q.potential, klass, row, col, k);
            if (w == kInf) continue;
            const double nd = du + w;
            if (nd < dist[v]) {
                dist[v] = nd;
                q.parent[v] = static_cast<int8_t>(k);
                heap.push_or_lower(v, nd + goals.heuristic(v));
            }
        }
    }
    return settled;
}

}  // namespace anisonav
