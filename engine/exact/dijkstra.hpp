// Dijkstra / A* on non-negative reduced arc costs, on the engine's binary heap.
//
// Ties go to the lower cell index.  The search stops once every goal is settled, or once the
// least key exceeds the request's limit (every cell whose key is at most the limit is then
// settled).  ``lower[class, k]`` bounds every reduced cost of offset k from below: an arc
// that could not improve its head even at that cost is skipped without being costed.
#pragma once

#include <cstdint>

#include "costs/arc_cost.hpp"
#include "exact/arcs_out.hpp"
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
    const bool fast = q.fast(rows * cols);
    UniformArcs<Cost> uniform;
    while (!heap.empty()) {
        if (heap.top_key() > q.limit) break;
        const int64_t u = heap.pop();
        Cost::Pricing::prefetch(in, heap.empty() ? -1 : heap.top());
        ++settled;
        if (goals.all_settled_with(u)) break;
        relax_arcs_out<Cost>(
            in, q, fast, u, uniform, [&](int64_t v) { return heap.closed(v); },
            [&](int64_t v, int64_t k, double nd) {
                dist[v] = nd;
                q.parent[v] = static_cast<int8_t>(k);
                heap.push_or_lower(v, nd + goals.heuristic(v));
            });
    }
    return settled;
}

}  // namespace anisonav
