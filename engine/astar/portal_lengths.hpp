// The lengths of the portal graph's arcs inside a block, which keep values interpolated
// linearly between portals ρ-Lipschitz across the block (anisonav.search.coarse, "The bound"
// and "Corners"), and the bucket ring that suits the graph.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/views.hpp"
#include "costs/rules.hpp"  // kInf

namespace anisonav {

namespace portal_detail {

inline double sq(double x) { return x * x; }

struct Point {
    double x, y;
};

inline double point_segment(double px, double py, double ax, double ay, double bx, double by) {
    const double dx = bx - ax, dy = by - ay;
    const double den = dx * dx + dy * dy;
    double t = den > 0.0 ? ((px - ax) * dx + (py - ay) * dy) / den : 0.0;
    t = std::min(std::max(t, 0.0), 1.0);
    const double ex = ax + t * dx - px, ey = ay + t * dy - py;
    return std::sqrt(ex * ex + ey * ey);
}

inline Point nearest_on_segment(double px, double py, double ax, double ay, double bx, double by) {
    const double dx = bx - ax, dy = by - ay;
    const double den = dx * dx + dy * dy;
    double t = den > 0.0 ? ((px - ax) * dx + (py - ay) * dy) / den : 0.0;
    t = std::min(std::max(t, 0.0), 1.0);
    return {ax + t * dx, ay + t * dy};
}

// Unit vector from the nearest point of [g[a1], g[b1]] to the nearest point of
// [g[a2], g[b2]], and their distance (0: touching).
inline void separating_direction(const std::vector<Point>& g, int64_t a1, int64_t b1, int64_t a2,
                                 int64_t b2, double& nx, double& ny, double& best) {
    best = kInf;
    nx = 0.0;
    ny = 0.0;
    for (int which = 0; which < 4; ++which) {
        double px, py, qx, qy;
        if (which < 2) {
            const Point p = which == 0 ? g[a1] : g[b1];
            px = p.x;
            py = p.y;
            const Point q = nearest_on_segment(px, py, g[a2].x, g[a2].y, g[b2].x, g[b2].y);
            qx = q.x;
            qy = q.y;
        } else {
            const Point q = which == 2 ? g[a2] : g[b2];
            qx = q.x;
            qy = q.y;
            const Point p = nearest_on_segment(qx, qy, g[a1].x, g[a1].y, g[b1].x, g[b1].y);
            px = p.x;
            py = p.y;
        }
        const double d = std::sqrt(sq(qx - px) + sq(qy - py));
        if (d < best) {
            best = d;
            if (d > 0.0) {
                nx = (qx - px) / d;
                ny = (qy - py) / d;
            }
        }
    }
}

// The block corner entry 4·t + side lies on (0 top-left, 1 top-right, 2 bottom-left,
// 3 bottom-right), or -1 when it is no corner.
inline int64_t corner_of(int64_t side, int64_t t, int64_t slots) {
    if (t != 0 && t != slots) return -1;
    const int64_t end = t == slots ? 1 : 0;
    if (side == 0) return 2 * end;
    if (side == 1) return 1 + 2 * end;
    if (side == 2) return end;
    return 2 + end;
}

// Largest arc length between entries e1 and e2 (sides s1 ≠ s2) that keeps φ ρ-Lipschitz on
// the segment pair [t1, n1] × [t2, n2].
inline double pair_bound(const std::vector<Point>& g, int64_t e1, int64_t t1, int64_t s1,
                         int64_t n1, int64_t e2, int64_t t2, int64_t s2, int64_t n2,
                         int64_t slots) {
    const int64_t a1 = 4 * std::min(t1, n1) + s1, b1 = 4 * std::max(t1, n1) + s1;
    const int64_t a2 = 4 * std::min(t2, n2) + s2, b2 = 4 * std::max(t2, n2) + s2;
    const int64_t c1 = corner_of(s1, n1, slots) >= 0 ? corner_of(s1, n1, slots)
                                                     : corner_of(s1, t1, slots);
    const int64_t c2 = corner_of(s2, n2, slots) >= 0 ? corner_of(s2, n2, slots)
                                                     : corner_of(s2, t2, slots);
    if (c1 < 0 || c1 != c2) {
        double nx, ny, d;
        separating_direction(g, a1, b1, a2, b2, nx, ny, d);
        if (!(d > 0.0)) return 0.0;
        return std::max(nx * (g[e2].x - g[e1].x) + ny * (g[e2].y - g[e1].y), 0.0);
    }
    const int64_t corner1 = corner_of(s1, n1, slots) == c1 ? n1 : t1;
    const int64_t corner2 = corner_of(s2, n2, slots) == c2 ? n2 : t2;
    const double cx = g[4 * corner1 + s1].x, cy = g[4 * corner1 + s1].y;
    const int64_t other1 = t1 + n1 - corner1, other2 = t2 + n2 - corner2;
    const double px = g[4 * other1 + s1].x - cx, py = g[4 * other1 + s1].y - cy;
    const double qx = g[4 * other2 + s2].x - cx, qy = g[4 * other2 + s2].y - cy;
    const double lp = std::sqrt(px * px + py * py), lq = std::sqrt(qx * qx + qy * qy);
    if (lp == 0.0 || lq == 0.0) return 0.0;
    const double cosine = (px * qx + py * qy) / (lp * lq);
    const double through = std::min(lp - lq * cosine, lq - lp * cosine);
    if (through < 0.0) return 0.0;
    const bool at_corner1 = t1 == corner1, at_corner2 = t2 == corner2;
    if (at_corner1 && at_corner2) return 0.0;
    if (at_corner2) return lp;
    if (at_corner1) return lq;
    return through;
}

}  // namespace portal_detail

// Lengths (metres) of the portal-graph arcs of a height × width block between its
// E = 4·(slots + 1) entries, into out (E × E, row-major).
inline void block_arc_lengths(int64_t height, int64_t width, const View<const double, 1>& along,
                              const View<const double, 2>& metric, double* out) {
    using namespace portal_detail;
    const int64_t slots = along.shape[0] - 1;
    const int64_t n = 4 * (slots + 1);
    std::vector<Point> g(static_cast<size_t>(n));
    for (int64_t t = 0; t <= slots; ++t) {
        const double along_y = std::min(along[t], static_cast<double>(height));
        const double along_x = std::min(along[t], static_cast<double>(width));
        for (int64_t side = 0; side < 4; ++side) {
            const double x = side == 0 ? 0.0 : side == 1 ? static_cast<double>(width) : along_x;
            const double y = side < 2 ? along_y : side == 2 ? 0.0 : static_cast<double>(height);
            g[4 * t + side] = {metric(0, 0) * x + metric(0, 1) * y,
                               metric(1, 0) * x + metric(1, 1) * y};
        }
    }
    for (int64_t e1 = 0; e1 < n; ++e1) {
        const int64_t t1 = e1 / 4, s1 = e1 % 4;
        for (int64_t e2 = 0; e2 < n; ++e2) {
            const int64_t t2 = e2 / 4, s2 = e2 % 4;
            if (s1 == s2) {
                out[e1 * n + e2] = std::sqrt(sq(g[e1].x - g[e2].x) +
                                             sq(g[e1].y - g[e2].y));
                continue;
            }
            double best = kInf;
            for (const int64_t n1 : {t1 - 1, t1 + 1}) {
                if (n1 < 0 || n1 > slots) continue;
                for (const int64_t n2 : {t2 - 1, t2 + 1}) {
                    if (n2 < 0 || n2 > slots) continue;
                    best = std::min(best, pair_bound(g, e1, t1, s1, n1, e2, t2, s2, n2, slots));
                }
            }
            out[e1 * n + e2] = best;
        }
    }
}

// block_arc_lengths for full blocks and the partial ones of the last block row and column,
// (4, E, E): index 2·(last partial row) + (last partial column).
inline void arc_length_tables(int64_t rows, int64_t cols, int64_t k,
                              const View<const double, 1>& along,
                              const View<const double, 2>& metric, const View<double, 3>& out) {
    const int64_t h_last = rows - ((rows + k - 1) / k - 1) * k;
    const int64_t w_last = cols - ((cols + k - 1) / k - 1) * k;
    const int64_t n = 4 * along.shape[0];
    block_arc_lengths(k, k, along, metric, out.data);
    block_arc_lengths(k, w_last, along, metric, out.data + n * n);
    block_arc_lengths(h_last, k, along, metric, out.data + 2 * n * n);
    block_arc_lengths(h_last, w_last, along, metric, out.data + 3 * n * n);
}

// The portal graph's Dijkstra runs on a ring of at most this many buckets, else on a heap.
inline constexpr int64_t kMaxPortalRing = int64_t{1} << 22;

// (width, ring) of a bucket queue for the portal graph, or (0, 0) for a heap: buckets
// narrower than the least positive arc (rate × table entry) hold only final portals.
// stretch: at least the largest factor by which a block plane's map lengthens the ground's
// (block_metrics.hpp), for the farthest seed.
inline void portal_ring(const View<const double, 2>& rho, const View<const double, 3>& lengths,
                        int64_t k, const View<const double, 2>& metric, double& width,
                        int64_t& ring, double stretch = 1.0) {
        using portal_detail::sq;
    double low = kInf, high = 0.0;
    for (int64_t i = 0; i < rho.size(); ++i) {
        const double r = rho.data[i];
        if (r < kInf) {
            low = std::min(low, r);
            high = std::max(high, r);
        }
    }
    double shortest = kInf, longest = 0.0;
    for (int64_t i = 0; i < lengths.size(); ++i) {
        const double x = lengths.data[i];
        if (x > 0.0) {
            shortest = std::min(shortest, x);
            longest = std::max(longest, x);
        }
    }
    width = 0.0;
    ring = 0;
    if (!(low > 0.0 && low < kInf && shortest < kInf)) return;
    double diagonal = std::sqrt(sq(metric(0, 0) + metric(0, 1)) +
                                sq(metric(1, 0) + metric(1, 1)));
    diagonal = std::max(diagonal, std::sqrt(sq(metric(0, 0) - metric(0, 1)) +
                                            sq(metric(1, 0) - metric(1, 1)))) *
               static_cast<double>(k) * stretch;
    const double w = low * shortest * (1.0 - 1e-9);
    const double slots = std::ceil(high * std::max(longest, diagonal) / w) + 3.0;
    if (slots > static_cast<double>(kMaxPortalRing)) return;
    int64_t r = 1;
    while (static_cast<double>(r) < slots) r *= 2;
    width = w;
    ring = r;
}

}  // namespace anisonav
