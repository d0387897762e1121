// The shortest-path tree of a label-correcting search (Tarjan's subtree disassembly), and its
// FIFO of cells to scan: what the plain search and the battery's search share.
//
// The tree is a threaded preorder list under a virtual root (cell n): a cell follows its
// parent, so a subtree is the run of cells after its root whose tree parents lie in it.
#pragma once

#include <cstdint>
#include <vector>

namespace anisonav {

// The tree parent of each cell of a search's parents (arriving offsets; -1: a first cell, whose
// parent is the virtual root `root`).
template <class Inputs, class Parents>
auto tree_parents(const Inputs& in, const Parents& parent, int64_t root) {
    const int64_t cols = in.cols();
    return [&in, &parent, root, cols](int64_t x) -> int64_t {
        const int64_t k = parent[x];
        if (k < 0) return root;
        return x - in.offsets(k, 1) * cols - in.offsets(k, 0);
    };
}

// ParentOf(x): x's tree parent, or the root (n) for a tree's first cells.
template <class ParentOf>
class ThreadedTree {
public:
    ThreadedTree(int64_t cells, ParentOf parent_of)
        : root_(cells), parent_of_(parent_of), next_(static_cast<size_t>(cells + 1)),
          prev_(static_cast<size_t>(cells + 1)), in_(static_cast<size_t>(cells + 1), 0) {
        in_[root_] = 1;
        next_[root_] = prev_[root_] = static_cast<int32_t>(root_);
    }

    int64_t root() const { return root_; }
    bool contains(int64_t v) const { return in_[v] != 0; }

    // v becomes u's first child in the thread (v is not in the tree).
    void link_after(int64_t u, int64_t v) {
        const int32_t after = next_[u];
        next_[v] = after;
        prev_[after] = static_cast<int32_t>(v);
        next_[u] = static_cast<int32_t>(v);
        prev_[v] = static_cast<int32_t>(u);
        in_[v] = 1;
    }

    // Cut v's descendants out of the tree (v stays in it), calling seen(x) for each in thread
    // order; as soon as seen returns true the cut stops there (the tree is then left as it is,
    // the search over).  Whether it stopped.
    template <class Seen>
    bool cut_below(int64_t v, Seen seen) {
        in_[v] = 0;  // so that its children test as cut
        int64_t x = next_[v];
        while (x != root_ && !in_[parent_of_(x)]) {
            if (seen(x)) return true;
            in_[x] = 0;
            x = next_[x];
        }
        in_[v] = 1;
        next_[v] = static_cast<int32_t>(x);
        prev_[x] = static_cast<int32_t>(v);
        return false;
    }

    // Take v out of the thread (its descendants cut out already), to be linked elsewhere.
    void unlink(int64_t v) {
        next_[prev_[v]] = next_[v];
        prev_[next_[v]] = prev_[v];
        in_[v] = 0;
    }

private:
    int64_t root_;
    ParentOf parent_of_;
    std::vector<int32_t> next_, prev_;
    std::vector<uint8_t> in_;
};

// The cells waiting to be scanned, first in first out, each at most once.
class ScanQueue {
public:
    explicit ScanQueue(int64_t cells)
        : fifo_(static_cast<size_t>(cells)), queued_(static_cast<size_t>(cells), 0) {}

    bool empty() const { return count_ == 0; }

    void push(int64_t v) {
        if (queued_[v]) return;
        fifo_[(head_ + count_) % fifo_.size()] = static_cast<int32_t>(v);
        queued_[v] = 1;
        ++count_;
    }

    int64_t pop() {
        const int64_t u = fifo_[head_];
        head_ = (head_ + 1) % static_cast<int64_t>(fifo_.size());
        --count_;
        queued_[u] = 0;
        return u;
    }

private:
    std::vector<int32_t> fifo_;
    std::vector<uint8_t> queued_;
    int64_t head_ = 0, count_ = 0;
};

}  // namespace anisonav
