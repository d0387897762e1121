// Label-correcting search for arcs of any sign, with negative-loop detection:
// Bellman–Ford–Moore with a FIFO queue and Tarjan's subtree disassembly (Cherkassky &
// Goldberg 1996, "BFCT").
//
// The shortest-path tree is a threaded preorder list (a cell follows its parent, so a subtree
// is the run of cells after its root whose parents lie in it).  When a cell v improves, its
// subtree is cut out (its labels are stale); if the scanning cell u lies in it, the tree path
// v → … → u plus the arc u → v is a loop of negative cost, reported at once.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "costs/arc_cost.hpp"
#include "core/views.hpp"
#include "exact/threaded_tree.hpp"

namespace anisonav {

inline constexpr int64_t kNoLoop = -1;

struct LabelRequest {
    Dense<const double, 2> potential;  // (row classes, K) taken off every arc
    Dense<const int64_t, 1> starts;    // none: every cell at once, each at 0
    Dense<const double, 1> seeds;
    double tolerance = 0.0;           // an improvement must exceed it
    Dense<double, 1> dist;
    Dense<int8_t, 1> parent;
    double bound = kInf;              // no label above it is made
};

// (u, k): u == kNoLoop when the distances are final; otherwise the arc from u by offset k closes
// a negative loop whose other cells are u's tree ancestors up to the arc's head.
template <class Cost>
std::pair<int64_t, int64_t> label_correcting(const ArcInputs& inputs, const LabelRequest& request) {
    // Local copies: the searches write bytes (parents, states), which C++ lets alias anything,
    // so views reached through a reference would be reloaded after every write.
    const auto in = inputs;
    const auto q = request;
    const int64_t rows = in.rows(), cols = in.cols();
    const int64_t n = rows * cols;
    auto& dist = q.dist;
    auto& parent = q.parent;
    const auto tree_parent = tree_parents(in, parent, n);
    // the virtual root is the starts' parent, or every cell's
    ThreadedTree<decltype(tree_parent)> tree(n, tree_parent);
    ScanQueue queue(n);
    const bool every = q.starts.shape[0] == 0;
    const int64_t first = every ? n : q.starts.shape[0];
    int64_t last = tree.root();  // the first children threaded in order
    for (int64_t i = 0; i < first; ++i) {
        const int64_t v = every ? i : q.starts[i];
        if (!in.passable[in.unit_index(v / cols, v % cols)]) continue;
        dist[v] = every ? 0.0 : q.seeds[i];
        tree.link_after(last, v);
        last = v;
        queue.push(v);
    }
    const int64_t n_offsets = in.offset_count();
    while (!queue.empty()) {
        const int64_t u = queue.pop();
        if (!tree.contains(u)) continue;  // cut out with a stale label; back when it improves
        const int64_t row = u / cols, col = u % cols;
        const double du = dist[u];
        const int64_t klass = in.row_class[row];
        for (int64_t k = 0; k < n_offsets; ++k) {
            const int64_t v = in.head(row, col, k);
            if (v < 0) continue;
            const double w = Cost::inside(in, row, col, k);
            if (w == kInf) continue;
            const double nd = du + w - q.potential(klass, k);
            if (!(nd < dist[v] - q.tolerance) || nd > q.bound) continue;
            dist[v] = nd;
            if (tree.contains(v)) {  // disassemble v's subtree; u inside it closes a negative loop
                if (tree.cut_below(v, [&](int64_t x) { return x == u; })) return {u, k};
                tree.unlink(v);
            }
            parent[v] = static_cast<int8_t>(k);
            tree.link_after(u, v);
            queue.push(v);
        }
    }
    return {kNoLoop, 0};
}

// The least reduced cost a simple path can have (≤ 0): the sum over the candidate cells of
// their cheapest outgoing arc's reduced cost, where negative.
template <class Cost>
double simple_path_slack(const ArcInputs& in, const Dense<const double, 2>& potential,
                         const Dense<const bool, 2>& candidates) {
    const int64_t rows = in.rows(), cols = in.cols();
    double total = 0.0;
    for (int64_t row = 0; row < rows; ++row) {
        const int64_t klass = in.row_class[row];
        for (int64_t col = 0; col < cols; ++col) {
            if (!candidates(row, col) || !in.passable[in.unit_index(row, col)]) continue;
            double least = 0.0;
            for (int64_t k = 0; k < in.offset_count(); ++k) {
                if (in.head(row, col, k) < 0) continue;
                const double w = Cost::inside(in, row, col, k);
                if (w != kInf && w - potential(klass, k) < least) least = w - potential(klass, k);
            }
            total += least;
        }
    }
    return total;
}

}  // namespace anisonav
