// Dinitz's bucket queue: exact Dijkstra without a heap when every arc raises a key by at least
// the buckets' width Δ > 0.
//
// A cell in the lowest non-empty bucket is final, since any arc out of its bucket-mates lands
// in a later bucket (Dinitz 1978; Dial's algorithm for real weights), so the cells of one bucket
// are settled first in, first out.  Keys are dist + h (the A* heuristic of the request).
// Starts are queued lazily, in the order of their keys, once their bucket is within the ring
// (the seeds of several starts may lie further apart than the ring spans).
#pragma once

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include "costs/arc_cost.hpp"
#include "exact/arcs_out.hpp"
#include "exact/request.hpp"
#include "queues/bucket_ring.hpp"

namespace anisonav {

namespace detail {

enum : uint8_t { kBucketUnseen = 0, kBucketQueued = 1, kBucketSettled = 2 };

// The starts, queued in the order of their keys as the lowest bucket reaches them.
class PendingStarts {
public:
    PendingStarts(const SearchRequest& q, const Goals& goals) : q_(q) {
        const int64_t n = q.starts.shape[0];
        keys_.resize(static_cast<size_t>(n));
        for (int64_t i = 0; i < n; ++i) keys_[i] = q.seeds[i] + goals.heuristic(q.starts[i]);
        order_.resize(static_cast<size_t>(n));
        std::iota(order_.begin(), order_.end(), int64_t{0});
        std::stable_sort(order_.begin(), order_.end(),
                         [&](int64_t a, int64_t b) { return keys_[a] < keys_[b]; });
    }

    bool left() const { return next_ < static_cast<int64_t>(order_.size()); }
    double next_key() const { return keys_[order_[next_]]; }

    // Queue the starts whose bucket lies below current + ring (a start already reached at no
    // more than its seed is left as it is); returns how many more cells are queued.
    int64_t queue_up_to(int64_t current, BucketRing& ring, std::vector<uint8_t>& state) {
        int64_t added = 0;
        auto& dist = q_.dist;
        while (left()) {
            const int64_t i = order_[next_];
            const int64_t bucket = ring.bucket(keys_[i]);
            if (bucket >= current + ring.ring()) break;
            ++next_;
            const int64_t v = q_.starts[i];
            if (state[v] == kBucketSettled || !(q_.seeds[i] < dist[v])) continue;
            if (state[v] == kBucketQueued) {
                ring.remove(ring.slot(dist[v] + keys_[i] - q_.seeds[i]), v);
            } else {
                ++added;
                state[v] = kBucketQueued;
            }
            dist[v] = q_.seeds[i];
            q_.parent[v] = -1;
            ring.push(ring.slot_of_bucket(bucket), v);
        }
        return added;
    }

private:
    const SearchRequest& q_;
    std::vector<double> keys_;
    std::vector<int64_t> order_;
    int64_t next_ = 0;
};

}  // namespace detail

template <class Cost>
int64_t bucket_search(const ArcInputs& inputs, const SearchRequest& request, double width, int64_t slots) {
    // Local copies: the searches write bytes (parents, states), which C++ lets alias anything,
    // so views reached through a reference would be reloaded after every write.
    const auto in = inputs;
    const auto q = request;
    using namespace detail;
    const int64_t rows = in.rows(), cols = in.cols();
    const int64_t n = rows * cols;
    Goals goals(q, cols);
    BucketRing ring(n, slots, width);
    std::vector<uint8_t> state(static_cast<size_t>(n), kBucketUnseen);
    auto& dist = q.dist;
    PendingStarts starts(q, goals);
    if (!starts.left()) return 0;
    int64_t current = ring.bucket(starts.next_key());  // the lowest bucket that may be non-empty
    int64_t queued = starts.queue_up_to(current, ring, state);
    int64_t settled = 0;
    const bool fast = q.fast(n);
    UniformArcs<Cost> uniform;
    while (queued > 0 || starts.left()) {
        if (queued == 0) {  // the next start lies beyond the ring: jump to it
            current = std::max(current, ring.bucket(starts.next_key()));
            queued += starts.queue_up_to(current, ring, state);
            continue;
        }
        int64_t slot = ring.slot_of_bucket(current);
        while (ring.slot_empty(slot)) {
            ++current;
            slot = ring.slot_of_bucket(current);
            if (starts.left()) queued += starts.queue_up_to(current, ring, state);
        }
        if (static_cast<double>(current) * width > q.limit) break;
        const int64_t u = ring.pop_front(slot);
        Cost::Pricing::prefetch(in, ring.front(slot));
        --queued;
        state[u] = kBucketSettled;
        ++settled;
        if (goals.all_settled_with(u)) break;
        relax_arcs_out<Cost>(
            in, q, fast, u, uniform, [&](int64_t v) { return state[v] == kBucketSettled; },
            [&](int64_t v, int64_t k, double nd) {
                const double hv = goals.heuristic(v);
                if (state[v] == kBucketQueued) {
                    ring.remove(ring.slot(dist[v] + hv), v);
                } else {
                    ++queued;
                    state[v] = kBucketQueued;
                }
                dist[v] = nd;
                q.parent[v] = static_cast<int8_t>(k);
                ring.push(ring.slot(nd + hv), v);
            });
    }
    return settled;
}

}  // namespace anisonav
