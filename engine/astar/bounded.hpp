// A* on reduced costs with the coarse bound h as heuristic, inside a corridor of blocks
// (anisonav.search.bounded), written once over the arc cost and the queue.
//
// Keys are dist + scale·h: on the binary heap scale is the weight (1: exact A*; > 1: weighted
// A*, a quick upper bound), on Dinitz's bucket ring the share (1 − ε) that keeps every arc's
// rise of the key at least the buckets' width.  h is priced once per cell, on first sight,
// unless a helper thread priced it already (dh[v, 1] ≠ 0: astar/prefetch.hpp), and cells of
// blocks outside the corridor, or whose bound is +inf (proven to reach no goal), are never
// queued.  The per-cell state (state, dh, parent and the queue's) is written only where the
// search reaches.
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include "astar/cell_bound.hpp"
#include "costs/arc_cost.hpp"
#include "costs/uniform_arcs.hpp"
#include "queues/binary_heap.hpp"
#include "queues/bucket_ring.hpp"

namespace anisonav {

// A cell's state in a bounded search: not reached, queued, closed, or proven to reach no goal.
enum : uint8_t { kBoundedUnseen = 0, kBoundedQueued = 1, kBoundedClosed = 2, kBoundedDead = 3 };

struct BoundedRequest {
    View<const double, 2> potential;  // (C, K) ⟨ℓ, g_k⟩ taken off every arc
    View<const double, 2> lower;      // (C, K) the least reduced cost of each offset
    int64_t start = 0;
    View<const int64_t, 1> goals;
    View<const bool, 2> allowed;      // (nbr, nbc) the corridor's blocks
    View<uint8_t, 1> state;           // (n,) zeros
    View<double, 2> dh;               // (n, 2) distance and cached bound (0: not priced)
    View<int8_t, 1> parent;           // (n,)
    View<const uint8_t, 1> uniform;   // one bit per cell (astar/uniform.hpp), or empty
    View<const double, 3> ucost;      // (C, U, K) reduced cost of an arc inside one unit
    View<double, 1> progress;         // (1,) the key closed last, for the helper's pace
};

namespace bounded_detail {

// The cached bound of a cell, which a helper thread may write at any time (the very value the
// search would price): relaxed atomic accesses, plain moves on x86-64 and AArch64.
inline double load_bound(double& slot) {
    return std::atomic_ref<double>(slot).load(std::memory_order_relaxed);
}
inline void store_bound(double& slot, double h) {
    std::atomic_ref<double>(slot).store(h, std::memory_order_relaxed);
}

// The binary heap with keys dist + weight·h (ties to the lower cell index).
class HeapKeys {
public:
    HeapKeys(int64_t cells, double weight) : heap_(cells, IndexedHeap::Unfilled{}), scale_(weight) {}
    double scale() const { return scale_; }
    void first(int64_t v, double h) { heap_.push(v, scale_ * h); }
    bool empty() const { return heap_.empty(); }
    int64_t pop() { return heap_.pop(); }
    int64_t next() const { return heap_.empty() ? -1 : heap_.top(); }  // the cell popped next
    void insert(int64_t v, double d, double h) { heap_.push(v, d + scale_ * h); }
    void improve(int64_t v, double, double d, double h) { heap_.lower(v, d + scale_ * h); }

private:
    IndexedHeap heap_;
    double scale_;
};

// Dinitz's buckets on a ring of a power of two slots, keys dist + share·h, first in first out.
class BucketKeys {
public:
    BucketKeys(int64_t cells, double width, int64_t ring, double share)
        : ring_(cells, ring, width), per_width_(1.0 / width), mask_(ring - 1), share_(share) {}
    double scale() const { return share_; }
    void first(int64_t v, double h) {
        current_ = static_cast<int64_t>(share_ * h * per_width_);
        ring_.push(current_ & mask_, v);
        queued_ = 1;
    }
    bool empty() const { return queued_ == 0; }
    int64_t pop() {
        int64_t slot = current_ & mask_;
        while (ring_.slot_empty(slot)) {
            ++current_;
            slot = current_ & mask_;
        }
        --queued_;
        return ring_.pop_front(slot);
    }
    int64_t next() const { return ring_.front(current_ & mask_); }  // -1: another slot's
    void insert(int64_t v, double d, double h) {
        ++queued_;
        ring_.push(slot(d, h * share_), v);
    }
    // v, queued at distance old_d, now at d (its bound h unchanged).
    void improve(int64_t v, double old_d, double d, double h) {
        const double hv = h * share_;
        ring_.remove(slot(old_d, hv), v);
        ring_.push(slot(d, hv), v);
    }

private:
    int64_t slot(double d, double hv) const {
        return static_cast<int64_t>((d + hv) * per_width_) & mask_;
    }
    BucketRing ring_;
    double per_width_;
    int64_t mask_;
    double share_;
    int64_t current_ = 0;
    int64_t queued_ = 0;
};

// Whether allowed leaves out a block with passable cells (a corridor): if not, arcs out of
// uniform cells need no corridor test.
inline bool cuts(const View<const double, 2>& rho, const View<const bool, 2>& allowed) {
    for (int64_t i = 0; i < rho.size(); ++i)
        if (rho.data[i] < kInf && !allowed.data[i]) return true;
    return false;
}

}  // namespace bounded_detail

// A* from the request's start until every goal is closed; the number of closed cells.
template <class Cost, class Queue>
int64_t bounded_search(const ArcInputs& inputs, const CoarseBoundTables& bound_tables,
                       const BoundedRequest& request, Queue& queue) {
    using namespace bounded_detail;
    // Local copies: the search writes bytes (states, parents), which C++ lets alias anything.
    const auto in = inputs;
    const auto b = bound_tables;
    const auto q = request;
    const int64_t rows = in.rows(), cols = in.cols();
    const int64_t n = rows * cols;
    const bool fast = q.uniform.shape[0] == ((n + 7) >> 3);
    std::vector<int32_t> block_row(static_cast<size_t>(rows)), block_col(static_cast<size_t>(cols));
    for (int64_t r = 0; r < rows; ++r) block_row[r] = static_cast<int32_t>(r / b.k);
    for (int64_t c = 0; c < cols; ++c) block_col[c] = static_cast<int32_t>(c / b.k);
    const bool cut = cuts(b.rho, q.allowed);
    const double scale = queue.scale();
    int64_t remaining = q.goals.shape[0];
    const int64_t start = q.start;
    const double h0 = cell_bound(b, start / cols, start % cols);
    if (!(h0 < kInf)) {
        q.state[start] = kBoundedDead;
        return 0;
    }
    q.state[start] = kBoundedQueued;
    q.dh(start, 0) = 0.0;
    store_bound(q.dh(start, 1), h0);
    q.parent[start] = -1;
    queue.first(start, h0);
    std::atomic_ref<double>(q.progress[0]).store(scale * h0, std::memory_order_relaxed);
    int64_t settled = 0;
    const int64_t n_offsets = in.offset_count();
    UniformArcs<Cost> uniform;
    while (!queue.empty()) {
        const int64_t u = queue.pop();
        Cost::Pricing::prefetch(in, queue.next());
        q.state[u] = kBoundedClosed;
        ++settled;
        for (int64_t g = 0; g < q.goals.shape[0]; ++g)
            if (q.goals[g] == u) --remaining;
        if (remaining == 0) break;
        const int64_t row = u / cols, col = u % cols;
        const double du = q.dh(u, 0);
        std::atomic_ref<double>(q.progress[0])
            .store(du + scale * load_bound(q.dh(u, 1)), std::memory_order_relaxed);
        const int64_t klass = in.row_class[row];
        const bool inside = fast && ((q.uniform[u >> 3] >> (u & 7)) & 1) == 1;
        const int64_t unit = in.unit_index(row, col);
        double own = 0.0;  // per-cell frictions: the cell's own cost per metre, once for its arcs
        if constexpr (Cost::Pricing::per_cell)
            if (inside) own = Cost::uniform_friction(in, row, col);
        if constexpr (UniformArcs<Cost>::applies)
            if (inside) uniform.cell(own, klass);
        for (int64_t k = 0; k < n_offsets; ++k) {
            const int64_t r2 = row + in.offsets(k, 1), c2 = col + in.offsets(k, 0);
            int64_t v;
            double nd;
            uint8_t seen;
            if (inside) {
                v = r2 * cols + c2;
                seen = q.state[v];
                if (seen >= kBoundedClosed) continue;
                if constexpr (UniformArcs<Cost>::applies)
                    nd = du + uniform.cost(in, q.potential, row, col, k);
                else if constexpr (Cost::Pricing::per_cell)
                    nd = du + Cost::uniform_reduced(in, q.potential, klass, row, col, k, own);
                else
                    nd = du + q.ucost(klass, unit, k);
                if (seen == kBoundedQueued && !(nd < q.dh(v, 0))) continue;
                if (cut && !q.allowed(block_row[r2], block_col[c2])) continue;
            } else {
                if (r2 < 0 || r2 >= rows || c2 < 0 || c2 >= cols) continue;
                v = r2 * cols + c2;
                seen = q.state[v];
                if (seen >= kBoundedClosed) continue;
                if (seen == kBoundedQueued && !(du + q.lower(klass, k) < q.dh(v, 0))) continue;
                if (!q.allowed(block_row[r2], block_col[c2])) continue;
                const double w = Cost::reduced(in, q.potential, klass, row, col, k);
                if (w == kInf) continue;
                nd = du + w;
                if (seen == kBoundedQueued && !(nd < q.dh(v, 0))) continue;
            }
            if (seen == kBoundedUnseen) {
                double h = load_bound(q.dh(v, 1));
                if (h == 0.0) h = cell_bound(b, r2, c2);
                if (!(h < kInf)) {
                    q.state[v] = kBoundedDead;
                    continue;
                }
                store_bound(q.dh(v, 1), h);
                q.dh(v, 0) = nd;
                q.parent[v] = static_cast<int8_t>(k);
                q.state[v] = kBoundedQueued;
                queue.insert(v, nd, h);
            } else {
                const double old = q.dh(v, 0);
                const double h = load_bound(q.dh(v, 1));
                q.dh(v, 0) = nd;
                q.parent[v] = static_cast<int8_t>(k);
                queue.improve(v, old, nd, h);
            }
        }
    }
    return settled;
}

}  // namespace anisonav
