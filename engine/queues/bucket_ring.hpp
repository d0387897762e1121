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
          links_(new int32_t[2 * static_cast<size_t>(cells)]),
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
    // The first cell of a slot (-1: empty).
    int64_t front(int64_t slot) const { return head_[slot]; }

    // Append v to the tail of a slot.
    void push(int64_t slot, int64_t v) {
        const int32_t cell = static_cast<int32_t>(v);
        next_of(v) = -1;
        prev_of(v) = tail_[slot];
        if (tail_[slot] >= 0)
            next_of(tail_[slot]) = cell;
        else
            head_[slot] = cell;
        tail_[slot] = cell;
    }

    // Prepend v to the head of a slot (a slot then works last in, first out).
    void push_front(int64_t slot, int64_t v) {
        const int32_t cell = static_cast<int32_t>(v);
        prev_of(v) = -1;
        next_of(v) = head_[slot];
        if (head_[slot] >= 0)
            prev_of(head_[slot]) = cell;
        else
            tail_[slot] = cell;
        head_[slot] = cell;
    }

    // Unlink v from the slot it is in.
    void remove(int64_t slot, int64_t v) {
        if (prev_of(v) >= 0)
            next_of(prev_of(v)) = next_of(v);
        else
            head_[slot] = next_of(v);
        if (next_of(v) >= 0)
            prev_of(next_of(v)) = prev_of(v);
        else
            tail_[slot] = prev_of(v);
    }

    // Remove and return the first cell of a non-empty slot.
    int64_t pop_front(int64_t slot) {
        const int64_t u = head_[slot];
        head_[slot] = next_of(u);
        if (next_of(u) >= 0)
            prev_of(next_of(u)) = -1;
        else
            tail_[slot] = -1;
        return u;
    }

private:
    double width_;
    int64_t ring_;
    // Next and previous in a cell's slot, side by side (one page for both), written only for
    // queued cells (not a vector, which would write every cell's at once).
    std::unique_ptr<int32_t[]> links_;
    int32_t& next_of(int64_t v) { return links_[2 * v]; }
    int32_t& prev_of(int64_t v) { return links_[2 * v + 1]; }
    std::vector<int32_t> head_, tail_;
};

}  // namespace anisonav
