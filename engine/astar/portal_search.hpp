// Φ: distances in the portal graph from source cells to every portal (+inf: none).
//
// Dijkstra on Dinitz's bucket ring (portal_ring; a binary heap where rates of 0 or a ring too
// large forbid it): the same values, bit for bit.  Slots are last in, first out; zero arcs
// (portals a partial block clips together, corners too sharp for the corner rule) stay in
// their bucket and are followed as a label-correcting search would, so a closed portal may
// be queued again there.
#pragma once

#include <cstdint>
#include <vector>

#include "astar/block_metrics.hpp"
#include "astar/portal_lengths.hpp"
#include "astar/portals.hpp"
#include "queues/binary_heap.hpp"
#include "queues/bucket_ring.hpp"

namespace anisonav {

struct PortalSources {
    View<const int64_t, 1> rows, cols;
};

namespace portal_detail {

// Each source's rate times its distance to the segments its block's portals end, in the
// block's plane.
inline void seed_sources(const PortalGrid& g, const View<const double, 2>& rho,
                         const View<const double, 2>& points, const View<const double, 2>& metric,
                         const BlockMetrics& blocks, const std::vector<int32_t>& ids,
                         const PortalSources& src, const View<double, 1>& phi) {
    const int64_t e = g.entries();
    for (int64_t s = 0; s < src.rows.shape[0]; ++s) {
        const int64_t bi = src.rows[s] / g.k, bj = src.cols[s] / g.k;
        const double rate = rho(bi, bj);
        if (!(rate < kInf)) continue;
        const int64_t cls = blocks.of(bi, bj);
        double px, py;
        cell_point(metric, src.rows[s], src.cols[s], px, py);
        blocks.apply(cls, px, py);
        const int32_t* block = ids.data() + (bi * g.nbc + bj) * e;
        for (int64_t i = 0; i < e; ++i) {
            const int64_t q = block[i];
            if (q < 0) continue;
            const int64_t t = i / 4, side = i % 4;
            const int64_t a = block[4 * std::max<int64_t>(t - 1, 0) + side];
            const int64_t b = block[4 * std::min(t + 1, g.slots) + side];
            double ax = points(a, 0), ay = points(a, 1), bx = points(b, 0), by = points(b, 1);
            blocks.apply(cls, ax, ay);
            blocks.apply(cls, bx, by);
            const double d = rate * point_segment(px, py, ax, ay, bx, by);
            phi[q] = std::min(phi[q], d);
        }
    }
}

}  // namespace portal_detail

// Φ into phi (n portals, filled with +inf by the caller).
// Blocks measure their arcs in their planes (blocks; empty: every block in the ground's).
inline void portal_distances(const PortalGrid& grid, const View<const double, 2>& rho_view,
                             const View<const double, 2>& points,
                             const View<const double, 2>& metric, const PortalSources& src,
                             bool buckets, const View<double, 1>& phi_view,
                             const BlockMetrics& blocks = {}) {
    // Local copies, which no store of the loop can be taken to change.
    const PortalGrid g = grid;
    const auto rho = rho_view;
    const auto phi = phi_view;
    const int64_t n = points.shape[0];
    const int64_t e = g.entries();
    const std::vector<int32_t> ids = portal_table(g);
    const int64_t classes = blocks.classes();
    std::vector<double> table(static_cast<size_t>(classes * 4 * e * e));
    for (int64_t c = 0; c < classes; ++c) {  // one set of tables per block plane
        double m[4];
        blocks.compose(c, metric, m);
        const View<const double, 2> plane{m, {2, 2}, {2, 1}};
        View<double, 3> lengths{table.data() + c * 4 * e * e, {4, e, e}};
        arc_length_tables(g.rows, g.cols, g.k, g.along, plane, lengths);
    }
    double width = 0.0;
    int64_t ring_size = 0;
    if (buckets) {
        View<const double, 3> read{table.data(), {classes * 4, e, e}};
        portal_ring(rho, read, g.k, metric, width, ring_size, blocks.stretch());
    }
    const bool use_buckets = ring_size > 0;
    const int64_t mask = ring_size - 1;
    portal_detail::seed_sources(g, rho, points, metric, blocks, ids, src, phi);
    // -1 unseen, -2 closed, 0 in a bucket (the heap keeps its own positions)
    std::vector<int32_t> mark(static_cast<size_t>(use_buckets ? n : 0), -1);
    BucketRing ring(use_buckets ? n : 0, use_buckets ? ring_size : 1, use_buckets ? width : 1.0);
    IndexedHeap heap(use_buckets ? 0 : n);
    int64_t size = 0;
    int64_t current = 0;
    double lowest = kInf;
    for (int64_t q = 0; q < n; ++q)
        if (phi[q] < kInf) lowest = std::min(lowest, phi[q]);
    if (use_buckets && lowest < kInf) current = static_cast<int64_t>(lowest / width);
    for (int64_t q = 0; q < n; ++q) {  // the seeds, in index order
        if (!(phi[q] < kInf)) continue;
        if (use_buckets) {
            ring.push_front(static_cast<int64_t>(phi[q] / width) & mask, q);
            mark[q] = 0;
            ++size;
        } else {
            heap.push_or_lower(q, phi[q]);
        }
    }
    while (use_buckets ? size > 0 : !heap.empty()) {
        int64_t u;
        if (use_buckets) {
            int64_t slot = current & mask;
            while (ring.slot_empty(slot)) {
                ++current;
                slot = current & mask;
            }
            u = ring.pop_front(slot);
            --size;
            mark[u] = -2;
        } else {
            u = heap.pop();
        }
        const double du = phi[u];
        int64_t bi0, bi1, bj0, bj1;
        g.portal_blocks(u, bi0, bi1, bj0, bj1);
        for (int64_t bi = bi0; bi <= bi1; ++bi) {
            for (int64_t bj = bj0; bj <= bj1; ++bj) {
                const double rate = rho(bi, bj);
                if (!(rate < kInf)) continue;
                const int64_t which = 4 * blocks.of(bi, bj) + 2 * (bi == g.nbr - 1 ? 1 : 0) +
                                      (bj == g.nbc - 1 ? 1 : 0);
                const double* lengths_of = table.data() + which * e * e;
                const int32_t* block = ids.data() + (bi * g.nbc + bj) * e;
                int64_t entry[2];
                g.portal_entries(u, bi, bj, entry[0], entry[1]);
                for (const int64_t eu : entry) {
                    if (eu < 0) continue;
                    for (int64_t ev = 0; ev < e; ++ev) {
                        const int64_t v = block[ev];
                        if (v < 0 || (!use_buckets && heap.closed(v))) continue;
                        const double nd = du + rate * lengths_of[eu * e + ev];
                        if (!(nd < phi[v])) continue;  // a closed portal improves by a zero arc only
                        if (!use_buckets) {
                            phi[v] = nd;
                            heap.push_or_lower(v, nd);
                            continue;
                        }
                        if (mark[v] == 0) {
                            ring.remove(static_cast<int64_t>(phi[v] / width) & mask, v);
                        } else {
                            ++size;
                        }
                        phi[v] = nd;
                        ring.push_front(static_cast<int64_t>(nd / width) & mask, v);
                        mark[v] = 0;
                    }
                }
            }
        }
    }
}

}  // namespace anisonav
