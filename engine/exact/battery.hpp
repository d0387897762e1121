// Energy-aware search with a finite battery: the most charge one can arrive with at each cell.
//
// An arc of energy c may be driven from charge b only if b − c ≥ R (the reserve); the charge on
// arrival is min(b − c, B) (regeneration beyond a full battery is lost).  Each arc's transfer
// b ↦ min(b − c, B) is monotone, so one label per cell (its best charge) suffices.
//
// Label-setting (battery_setting): with a potential φ that makes every reduced arc
// c' = c − φ(v) + φ(u) ≥ 0, the key κ(v) = (b0 − b(v)) − φ(v) (the deficit less the potential)
// never decreases along an arc: κ(v) = max(κ(u) + c', −φ(v) − (B − b0)), the cap at B only
// raising it.  A cell popped with the least key holds its best charge, as in Dijkstra, and the
// plain search's A* heuristic stays consistent on these keys.  Where neither the cap nor the
// reserve binds, κ is the plain search's reduced distance, bit for bit (the same reduced arcs
// summed in the same order): then the plan and its ties are the plain plan's.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>

#include "costs/arc_cost.hpp"
#include "exact/request.hpp"
#include "queues/binary_heap.hpp"

namespace anisonav {

inline constexpr double kNoCharge = -std::numeric_limits<double>::infinity();

struct BatteryRequest {
    int64_t start = 0;
    double capacity = 0.0, initial = 0.0, reserve = 0.0;
    // The energy of an arc is the arc-cost policy's cost plus height_gain · (h_head − h_tail):
    // the potential-based descent gain and an arc-slope model's height potential, which the
    // policy's cost leaves out.
    double height_gain = 0.0;
    Dense<const double, 2> heights;  // (rows, cols); empty when height_gain is 0
    // The label-setting search's potential φ(v) = per_col · col + per_row · row +
    // height_gain · h(v) (per_col, per_row: the linear potential per column and row step).
    double per_col = 0.0, per_row = 0.0;
    double tolerance = 0.0;          // label-correcting: an improvement must exceed it
    Dense<double, 1> charge;         // out: kNoCharge where unreached
    Dense<int8_t, 1> parent;         // out: the arriving offset (-1: none)
};

// The energy of the arc from (row, col) by offset k (+inf: no such arc; the head is inside).
template <class Cost>
inline double arc_energy(const ArcInputs& in, const BatteryRequest& q, int64_t row, int64_t col,
                         int64_t k) {
    const double w = Cost::inside(in, row, col, k);
    if (w == kInf || q.height_gain == 0.0) return w;
    const double rise = q.heights(row + in.offsets(k, 1), col + in.offsets(k, 0)) -
                        q.heights(row, col);
    return w + q.height_gain * rise;
}

// The charge on arrival over an arc of energy c from charge b, or kNoCharge where the reserve
// forbids the arc.
inline double arrival(const BatteryRequest& q, double b, double c) {
    const double left = b - c;
    if (!(left >= q.reserve)) return kNoCharge;
    return left < q.capacity ? left : q.capacity;
}

// aim: a SearchRequest's goals, hscale and jac only (the plain search's heuristic); the reduced
// arcs are the plain search's (potential: its (row class, K) reduction).
template <class Cost>
int64_t battery_setting(const ArcInputs& inputs, const BatteryRequest& request,
                        const SearchRequest& aim, const Dense<const double, 2>& reduction) {
    const auto in = inputs;  // local copies: byte writes would force reloads through references
    const auto q = request;
    const int64_t rows = in.rows(), cols = in.cols();
    IndexedHeap heap(rows * cols);
    Goals goals(aim, cols);
    auto& key = q.charge;  // κ while searching, the charge once done
    const int64_t s = q.start;
    const int64_t s_row = s / cols, s_col = s % cols;
    auto potential = [&](int64_t row, int64_t col) {
        double p = q.per_col * static_cast<double>(col - s_col) +
                   q.per_row * static_cast<double>(row - s_row);
        if (q.height_gain != 0.0)
            p += q.height_gain * (q.heights(row, col) - q.heights(s_row, s_col));
        return p;
    };
    const double headroom = q.capacity - q.initial;  // κ ≥ −φ − headroom: at most full
    const double spare = q.initial - q.reserve;       // κ + φ ≤ spare: never below the reserve
    for (int64_t v = 0; v < rows * cols; ++v) key[v] = kInf;
    key[s] = 0.0;
    heap.push_or_lower(s, goals.heuristic(s));
    int64_t settled = 0;
    while (!heap.empty()) {
        const int64_t u = heap.pop();
        ++settled;
        if (goals.all_settled_with(u)) break;
        const int64_t row = u / cols, col = u % cols;
        const double ku = key[u];
        const int64_t klass = in.row_class[row];
        for (int64_t k = 0; k < in.offset_count(); ++k) {
            const int64_t v = in.head(row, col, k);
            if (v < 0 || heap.closed(v)) continue;
            const double w = Cost::reduced(in, reduction, klass, row, col, k);
            if (w == kInf) continue;
            double kv = ku + w;
            if (!(kv < key[v])) continue;  // cheap test first: the cap only raises κ
            const int64_t row2 = v / cols, col2 = v % cols;
            const double p = potential(row2, col2);
            if (!(kv + p <= spare)) continue;
            if (kv < -p - headroom) kv = -p - headroom;
            if (!(kv < key[v])) continue;
            key[v] = kv;
            q.parent[v] = static_cast<int8_t>(k);
            heap.push_or_lower(v, kv + goals.heuristic(v));
        }
    }
    for (int64_t v = 0; v < rows * cols; ++v)  // κ → charge: b = b0 − κ − φ, capped at B
        if (key[v] != kInf) key[v] = std::min(q.initial - key[v] - potential(v / cols, v % cols),
                                              q.capacity);
        else key[v] = kNoCharge;
    return settled;
}

}  // namespace anisonav
