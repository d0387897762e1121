// The march's two queues behind one interface: the engine's indexed heap (any causality, and
// reopening) and its bucket ring (causal fields: every update rises by at least a bucket).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "queues/binary_heap.hpp"
#include "queues/bucket_ring.hpp"

namespace anisonav::eikonal {

// Cell states of the march.
inline constexpr uint8_t kUnseen = 0, kQueued = 1, kClosed = 2;

class HeapQueue {
public:
    HeapQueue(int64_t cells, double, int64_t) : heap_(cells) {}

    bool empty() const { return heap_.empty(); }
    void insert(int64_t v, double key) { heap_.push_or_lower(v, key); }
    int64_t pop() { return heap_.pop(); }

    // v's value fell to key; `state` is v's state before (a closed cell is reopened).
    void lower(int64_t v, double key, uint8_t state) {
        if (state == kClosed) heap_.reopen(v);
        heap_.push_or_lower(v, key);
    }

private:
    IndexedHeap heap_;
};

class RingQueue {
public:
    RingQueue(int64_t cells, double width, int64_t ring)
        : ring_(cells, ring, width), slot_(static_cast<size_t>(cells)) {}

    bool empty() const { return size_ == 0; }

    void insert(int64_t v, double key) { append(v, ring_.slot(key)); }

    int64_t pop() {
        int64_t s = ring_.slot_of_bucket(current_);
        while (ring_.slot_empty(s)) {
            ++current_;
            s = ring_.slot_of_bucket(current_);
        }
        --size_;
        return ring_.pop_front(s);
    }

    // A key never goes below the current bucket; a queued cell stays where it is when its
    // bucket does not change (FIFO order within a bucket).
    void lower(int64_t v, double key, uint8_t state) {
        const int64_t s = ring_.slot_of_bucket(std::max(ring_.bucket(key), current_));
        if (state == kQueued) {
            if (slot_[v] != s) {
                ring_.remove(slot_[v], v);
                slot_[v] = static_cast<int32_t>(s);
                ring_.push(s, v);
            }
        } else {
            append(v, s);
        }
    }

private:
    void append(int64_t v, int64_t s) {
        slot_[v] = static_cast<int32_t>(s);
        ring_.push(s, v);
        ++size_;
    }

    BucketRing ring_;
    std::vector<int32_t> slot_;
    int64_t size_ = 0;
    int64_t current_ = 0;  // absolute index of the lowest bucket that may be non-empty
};

}  // namespace anisonav::eikonal
