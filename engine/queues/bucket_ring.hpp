// The one bucket ring of the engine: Dinitz's buckets of width Δ on a ring of B slots.
//
// A cell of key f lies in bucket floor(f / Δ), slot bucket mod B; each slot is a doubly linked
// list, first in first out, so that inserting, moving and removing a cell are O(1).  The ring
// holds every queued cell at once when no key exceeds the least queued one by B·Δ or more,
// which the searches ensure by their choice of Δ and B.  Links take 8 bytes per cell.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

namespace anisonav {

class BucketRing {
public:
    BucketRing(int64_t cells, int64_t ring, double width)
        : width_(width),
          ring_(ring),
          next_(new int32_t[static_cast<size_t>(cells)]),
          prev_(new int32_t[static_cast<size_t>(cells)]),
          head_(static_cast<size_t>(ring), -1),
          tail_(static_cast<size_t>(ring), -1) {}

    double width() const { return width_; }
    int64_t ring() const { return ring_; }

    // The absolute bucket of a key, and its slot on the ring.
    int64_t bucket(double key) const { return static_cast<int64_t>(key / width_); }
    // Python's modulo (never negative), as the searches' keys may start below zero.
    int64_t slot_of_bucket(int64_t bucket) const {
        const int64_t s = bucket % ring_;
        return s < 0 ? s + ring_ : s;
    }
    int64_t slot(double key) const { return slot_of_bucket(bucket(key)); }

    bool slot_empty(int64_t slot) const { return head_[slot] < 0; }

    // Append v to the tail of a slot.
    void push(int64_t slot, int64_t v) {
        const int32_t cell = static_cast<int32_t>(v);
        next_[v] = -1;
        prev_[v] = tail_[slot];
        if (tail_[slot] >= 0)
            next_[tail_[slot]] = cell;
        else
            head_[slot] = cell;
        tail_[slot] = cell;
    }

    // Prepend v to the head of a slot (a slot then works last in, first out).
    void push_front(int64_t slot, int64_t v) {
        const int32_t cell = static_cast<int32_t>(v);
        prev_[v] = -1;
        next_[v] = head_[slot];
        if (head_[slot] >= 0)
            prev_[head_[slot]] = cell;
        else
            tail_[slot] = cell;
        head_[slot] = cell;
    }

    // Unlink v from the slot it is in.
    void remove(int64_t slot, int64_t v) {
        if (prev_[v] >= 0)
            next_[prev_[v]] = next_[v];
        else
            head_[slot] = next_[v];
        if (next_[v] >= 0)
            prev_[next_[v]] = prev_[v];
        else
            tail_[slot] = prev_[v];
    }

    // Remove and return the first cell of a non-empty slot.
    int64_t pop_front(int64_t slot) {
        const int64_t u = head_[slot];
        head_[slot] = next_[u];
        if (next_[u] >= 0)
            prev_[next_[u]] = -1;
        else
            tail_[slot] = -1;
        return u;
    }

private:
    double width_;
    int64_t ring_;
    // Written only for queued cells (not vectors, which would write every cell's at once).
    std::unique_ptr<int32_t[]> next_, prev_;
    std::vector<int32_t> head_, tail_;
};

}  // namespace anisonav
