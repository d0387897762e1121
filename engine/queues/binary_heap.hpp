// The one binary heap of the engine: an indexed min-heap of cells keyed by a double.
//
// Ties go to the lower cell index, so that every search settles cells in one fixed order
// whatever the order in which they were queued.  Each cell's position in the heap is kept
// (4 bytes per cell), so that a key can be lowered in place; the heap itself holds only the
// frontier and grows on demand.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

namespace anisonav {

class IndexedHeap {
public:
    static constexpr int32_t kUnseen = -1;
    static constexpr int32_t kClosed = -2;

    explicit IndexedHeap(int64_t cells) : pos_(new int32_t[static_cast<size_t>(cells)]) {
        std::fill_n(pos_.get(), cells, kUnseen);
        key_.reserve(1024);
        node_.reserve(1024);
    }

    // Positions left unwritten until a cell is queued, for a search that knows which cells
    // are queued from its own state (push and lower, not push_or_lower, closed or unseen): the
    // memory of cells it never reaches is never touched.
    struct Unfilled {};
    IndexedHeap(int64_t cells, Unfilled) : pos_(new int32_t[static_cast<size_t>(cells)]) {
        key_.reserve(1024);
        node_.reserve(1024);
    }

    bool empty() const { return key_.empty(); }
    int64_t size() const { return static_cast<int64_t>(key_.size()); }
    double top_key() const { return key_[0]; }
    int32_t top() const { return node_[0]; }
    bool closed(int64_t v) const { return pos_[v] == kClosed; }
    bool queued(int64_t v) const { return pos_[v] >= 0; }
    bool unseen(int64_t v) const { return pos_[v] == kUnseen; }

    // Queue v at key f, or lower its key to f if it is queued (a key is never raised).
    void push_or_lower(int64_t v, double f) {
        if (pos_[v] < 0) {
            key_.push_back(f);
            node_.push_back(static_cast<int32_t>(v));
            sift_up(static_cast<int64_t>(key_.size()) - 1, f, static_cast<int32_t>(v));
        } else {
            sift_up(pos_[v], f, static_cast<int32_t>(v));
        }
    }

    // Queue v, which is not queued, at key f.
    void push(int64_t v, double f) {
        key_.push_back(f);
        node_.push_back(static_cast<int32_t>(v));
        sift_up(static_cast<int64_t>(key_.size()) - 1, f, static_cast<int32_t>(v));
    }

    // Lower the key of v, which is queued, to f.
    void lower(int64_t v, double f) { sift_up(pos_[v], f, static_cast<int32_t>(v)); }

    // Remove the least cell and mark it closed.
    int32_t pop() {
        const int32_t u = node_[0];
        const double last_key = key_.back();
        const int32_t last_node = node_.back();
        key_.pop_back();
        node_.pop_back();
        if (!key_.empty()) sift_down(0, last_key, last_node);
        pos_[u] = kClosed;
        return u;
    }

    // A closed cell may be queued again (label-correcting and non-causal updates).
    void reopen(int64_t v) { pos_[v] = kUnseen; }

private:
    static bool before(double fa, int32_t va, double fb, int32_t vb) {
        return fa < fb || (fa == fb && va < vb);
    }

    // Place (f, v) at hole i or above, moving larger parents down (one write per level).
    void sift_up(int64_t i, double f, int32_t v) {
        while (i > 0) {
            const int64_t up = (i - 1) >> 1;
            if (!before(f, v, key_[up], node_[up])) break;
            key_[i] = key_[up];
            node_[i] = node_[up];
            pos_[node_[i]] = static_cast<int32_t>(i);
            i = up;
        }
        key_[i] = f;
        node_[i] = v;
        pos_[v] = static_cast<int32_t>(i);
    }

    // Place (f, v) at hole i or below, moving smaller children up.
    void sift_down(int64_t i, double f, int32_t v) {
        const int64_t size = static_cast<int64_t>(key_.size());
        while (true) {
            const int64_t left = 2 * i + 1;
            if (left >= size) break;
            int64_t best = left;
            if (left + 1 < size && before(key_[left + 1], node_[left + 1], key_[left], node_[left]))
                best = left + 1;
            if (!before(key_[best], node_[best], f, v)) break;
            key_[i] = key_[best];
            node_[i] = node_[best];
            pos_[node_[i]] = static_cast<int32_t>(i);
            i = best;
        }
        key_[i] = f;
        node_[i] = v;
        pos_[v] = static_cast<int32_t>(i);
    }

    std::vector<double> key_;
    std::vector<int32_t> node_;
    std::unique_ptr<int32_t[]> pos_;  // not a vector: an Unfilled heap leaves it unwritten
};

}  // namespace anisonav
