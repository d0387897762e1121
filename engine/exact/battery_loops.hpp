// Energy-aware search where no potential orders the cells: label-correcting over charges
// (Bellman–Ford–Moore, a FIFO queue, Tarjan's subtree disassembly as in label_correcting.hpp),
// with gaining loops driven as places to charge.
//
// Charges only rise and never exceed B, so the search is finite once every improvement must
// exceed a tolerance.  A loop that gains is found as the plain search finds a negative one (the
// cell improved lies above the scanning cell in the tree); instead of lapping it in the queue,
// its anchor (the improved cell) is given at once the charge driving the loop to exhaustion
// gives: a plain loop's transfer is b ↦ min(b + G, K) for its gain per lap G > 0, so laps
// raise the charge to K = the charge after one lap from a full battery (a loop whose tree path
// passes other anchors, whose loops it drives on the way: the charge the tree gives).  The
// anchor keeps the arc it was entered by; the loop is recorded (its cells, K), and a path
// through the anchor drives it as many laps as pay.
//
// The cap breaks one step of the plain disassembly: a cell cut out of the tree because an
// ancestor improved may keep its charge (a full battery stays full), so it would never improve
// and never come back.  Here a cut-out cell comes back when its tree parent is scanned and the
// arc still gives it its charge (or, for an anchor, still lets it drive its loop): at the end
// every labelled cell is in the tree, and the parents hold no cycle.
#pragma once

#include <algorithm>
#include <cstdint>
#include <unordered_set>
#include <vector>

#include "core/views.hpp"
#include "costs/arc_cost.hpp"
#include "exact/battery.hpp"
#include "exact/threaded_tree.hpp"

namespace anisonav {

struct ChargingLoops {
    std::vector<int64_t> anchors;  // the anchor of each loop, in the order found
    std::vector<int64_t> first;    // its cells' first index in cells (one more: the end)
    std::vector<int64_t> cells;    // each loop's cells from its anchor, in driving order
    std::vector<double> top;       // K: the anchor's charge once the loop is driven enough
    std::vector<double> entry;     // the anchor's charge the loop was found from
    int64_t scanned = 0;
};

template <class Cost>
ChargingLoops battery_correcting(const ArcInputs& inputs, const BatteryRequest& request) {
    const auto in = inputs;  // local copies: byte writes would force reloads through references
    const auto q = request;
    const int64_t rows = in.rows(), cols = in.cols();
    const int64_t n = rows * cols;
    auto& charge = q.charge;
    auto& parent = q.parent;
    const auto tree_parent = tree_parents(in, parent, n);
    ThreadedTree<decltype(tree_parent)> tree(n, tree_parent);  // its virtual root: the start's parent
    ScanQueue queue(n);
    struct Loop {
        int64_t anchor;
        std::vector<int64_t> cells;
        double top;
        double entry;
    };
    // Every loop found, in order: a loop's tree path may pass anchors found before it, whose
    // loops a path drives on the way (they stay drivable when their anchor is later reached
    // directly with more).  Few: a list and a set, not per-cell tables.
    std::vector<Loop> found;
    std::unordered_set<int64_t> anchors;
    // The loop v → … → u (tree path) → v by offset k: its cells, and the anchor's charge once
    // the loop's own arcs are driven lap after lap from v's charge: their transfer is
    // b ↦ min(b − C, K), so where C < 0 and a lap is allowed from v's charge, laps reach K, the
    // charge after a lap from a full battery (else kNoCharge: the tree's labels, which may
    // hold other anchors' loops, are what the loop gives).
    auto plain_top = [&](int64_t v, int64_t u, int64_t k, std::vector<int64_t>& cells) {
        cells.clear();
        for (int64_t x = u; x != v; x = tree_parent(x)) cells.push_back(x);
        cells.push_back(v);
        std::reverse(cells.begin(), cells.end());
        double from_full = q.capacity, from_v = charge[v], total = 0.0;
        for (size_t i = 0; i < cells.size(); ++i) {
            const int64_t x = cells[i];
            const int64_t kx = i + 1 < cells.size() ? parent[cells[i + 1]] : k;
            const double c = arc_energy<Cost>(in, q, x / cols, x % cols, kx);
            if (c == kInf) return kNoCharge;
            total += c;
            from_full = arrival(q, from_full, c);
            from_v = arrival(q, from_v, c);
            if (from_full == kNoCharge || from_v == kNoCharge) return kNoCharge;
        }
        return total < 0.0 ? from_full : kNoCharge;
    };

    const int64_t s = q.start;
    charge[s] = q.initial;
    tree.link_after(tree.root(), s);
    queue.push(s);
    std::vector<int64_t> cells;
    ChargingLoops out;
    while (!queue.empty()) {
        const int64_t u = queue.pop();
        if (!tree.contains(u)) continue;  // cut out: back when its parent gives it its charge again
        ++out.scanned;
        const int64_t row = u / cols, col = u % cols;
        const double bu = charge[u];
        for (int64_t k = 0; k < in.offset_count(); ++k) {
            const int64_t v = in.head(row, col, k);
            if (v < 0) continue;
            const double c = arc_energy<Cost>(in, q, row, col, k);
            if (c == kInf) continue;
            const double b = arrival(q, bu, c);
            if (b == kNoCharge) continue;
            if (!(b > charge[v] + q.tolerance)) {
                // No better; but a cut-out cell this arc gave its charge comes back (an anchor:
                // its loop is driven from any charge its entry gives, which only rises).
                if (!tree.contains(v) && charge[v] != kNoCharge && parent[v] == k &&
                    (b >= charge[v] - q.tolerance || anchors.count(v))) {
                    tree.link_after(u, v);
                    queue.push(v);
                }
                continue;
            }
            bool below = false;
            if (tree.contains(v))
                tree.cut_below(v, [&](int64_t x) { below = below || x == u; return false; });
            if (below) {
                // u lies below v: the tree path v → … → u and this arc gain.  Charge v to the
                // top of the loop, keeping the arc it was entered by; u is cut out now.
                const double top = std::max(plain_top(v, u, k, cells), b);
                anchors.insert(v);
                found.push_back(Loop{v, cells, top, charge[v]});
                charge[v] = top;
                queue.push(v);
                break;  // u's label no longer hangs from the tree: rescanned when back
            }
            if (tree.contains(v)) tree.unlink(v);  // its descendants are cut out already
            charge[v] = b;
            parent[v] = static_cast<int8_t>(k);
            tree.link_after(u, v);
            queue.push(v);
        }
    }
    for (const Loop& loop : found) {
        out.anchors.push_back(loop.anchor);
        out.first.push_back(static_cast<int64_t>(out.cells.size()));
        out.cells.insert(out.cells.end(), loop.cells.begin(), loop.cells.end());
        out.top.push_back(loop.top);
        out.entry.push_back(loop.entry);
    }
    out.first.push_back(static_cast<int64_t>(out.cells.size()));
    return out;
}

}  // namespace anisonav
