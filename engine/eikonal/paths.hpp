// Paths from an eikonal field: back-tracking along the upwind directions, the exact line
// integral of a polyline, the passability of a segment, and each cell's arriving direction.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "core/views.hpp"
#include "eikonal/cost.hpp"
#include "eikonal/edge_solve.hpp"
#include "eikonal/tables.hpp"

namespace anisonav::eikonal {

// Sorted parameters in [0, 1] where the segment crosses cell boundaries (k + 1/2).
inline void segment_cuts(double r0, double c0, double r1, double c1, std::vector<double>& cuts) {
    cuts.clear();
    cuts.push_back(0.0);
    cuts.push_back(1.0);
    const double ends[2][2] = {{r0, r1}, {c0, c1}};
    for (const auto& end : ends) {
        const double a = end[0], b = end[1];
        if (a == b) continue;
        const double lo = std::min(a, b), hi = std::max(a, b);
        double k = std::floor(lo + 0.5) + 0.5;
        while (k < hi) {
            if (k > lo) cuts.push_back((k - a) / (b - a));
            k += 1.0;
        }
    }
    std::sort(cuts.begin(), cuts.end());
}

// Whether every cell the segment crosses with positive length is passable.
inline bool segment_passable(const UnitIndex& units, const View<const bool, 1>& passable, double r0,
                             double c0, double r1, double c1, std::vector<double>& cuts) {
    segment_cuts(r0, c0, r1, c1, cuts);
    for (size_t i = 0; i + 1 < cuts.size(); ++i) {
        if (cuts[i + 1] - cuts[i] <= 1e-12) continue;
        const double m = 0.5 * (cuts[i] + cuts[i + 1]);
        const auto r = static_cast<int64_t>(std::floor(r0 + m * (r1 - r0) + 0.5));
        const auto c = static_cast<int64_t>(std::floor(c0 + m * (c1 - c0) + 0.5));
        if (r < 0 || r >= units.rows || c < 0 || c >= units.cols || !passable[units(r, c)])
            return false;
    }
    return true;
}

struct Field2 {
    View<const double, 2> dist;
    View<const int8_t, 2> edge;
    View<const float, 2> tpar;
    View<const int64_t, 2> offsets;
};

struct Dir {
    double dr, dc;
};

// Unit upwind direction (drow, dcol) of cell (r, c), or (0, 0) if it has none.
inline Dir upwind(const Field2& f, int64_t start_r, int64_t start_c, int64_t r, int64_t c) {
    int64_t e = f.edge(r, c);
    if (!std::isfinite(f.dist(r, c)) || e == kNoEdge) return {0.0, 0.0};
    double dr, dc;
    if (e == kFromStart) {
        dr = static_cast<double>(start_r - r);
        dc = static_cast<double>(start_c - c);
    } else {
        const EdgeEnds ends = edge_ends(e, f.offsets.shape[0]);
        const double t = f.tpar(r, c);
        const auto& o = f.offsets;
        dc = static_cast<double>(o(ends.b, 0)) + t * static_cast<double>(o(ends.a, 0) - o(ends.b, 0));
        dr = static_cast<double>(o(ends.b, 1)) + t * static_cast<double>(o(ends.a, 1) - o(ends.b, 1));
    }
    const double n = std::sqrt(dr * dr + dc * dc);
    return {dr / n, dc / n};
}

struct Traced {
    int64_t points;
    bool ok;
};

// Back-track from the goal to the start by `step` cells, writing (row, col) points into
// `pts` (max_steps + 4 rows); `nearest`: the containing cell's direction, not the bilinear
// blend of the four around the point.
inline Traced trace(const Field2& f, const UnitIndex& units, const View<const bool, 1>& passable,
                    int64_t start_r, int64_t start_c, int64_t goal_r, int64_t goal_c, double step,
                    int64_t max_steps, bool nearest, const View<double, 2>& pts) {
    const int64_t rows = units.rows, cols = units.cols;
    std::vector<double> cuts;
    pts(0, 0) = static_cast<double>(goal_r);
    pts(0, 1) = static_cast<double>(goal_c);
    int64_t n = 1;
    double x_r = static_cast<double>(goal_r), x_c = static_cast<double>(goal_c);
    const double sr = static_cast<double>(start_r), sc = static_cast<double>(start_c);
    while (n < max_steps) {
        const auto yr = static_cast<int64_t>(std::floor(x_r + 0.5));
        const auto yc = static_cast<int64_t>(std::floor(x_c + 0.5));
        if ((yr == start_r && yc == start_c) || f.edge(yr, yc) == kFromStart) {
            if (segment_passable(units, passable, x_r, x_c, sr, sc, cuts)) {
                pts(n, 0) = sr;
                pts(n, 1) = sc;
                return {n + 1, true};
            }
        }
        // bilinear weights of the four cells around x
        const auto r0 = static_cast<int64_t>(std::floor(x_r));
        const auto c0 = static_cast<int64_t>(std::floor(x_c));
        const double fr = x_r - static_cast<double>(r0), fc = x_c - static_cast<double>(c0);
        double vr = 0.0, vc = 0.0, wsum = 0.0;
        for (int i = 0; i < 2; ++i) {
            for (int j = 0; j < 2; ++j) {
                const int64_t r = r0 + i, c = c0 + j;
                if (r < 0 || r >= rows || c < 0 || c >= cols) continue;
                double w = (i ? fr : 1.0 - fr) * (j ? fc : 1.0 - fc);
                if (nearest) w = (r == yr && c == yc) ? 1.0 : 0.0;
                if (w <= 0.0) continue;
                const Dir u = upwind(f, start_r, start_c, r, c);
                if (u.dr == 0.0 && u.dc == 0.0) continue;
                vr += w * u.dr;
                vc += w * u.dc;
                wsum += w;
            }
        }
        const double norm = std::sqrt(vr * vr + vc * vc);
        bool moved = false;
        if (wsum > 0.0 && norm > 1e-6 * wsum) {
            const double nr = x_r + step * vr / norm, nc = x_c + step * vc / norm;
            if (segment_passable(units, passable, x_r, x_c, nr, nc, cuts)) {
                x_r = nr;
                x_c = nc;
                moved = true;
            }
        }
        if (!moved) {
            // the cell's own upwind move: to its centre, then to its upwind point
            const int64_t e = f.edge(yr, yc);
            if (e < 0) return {n, false};
            if (x_r != static_cast<double>(yr) || x_c != static_cast<double>(yc)) {
                pts(n, 0) = static_cast<double>(yr);
                pts(n, 1) = static_cast<double>(yc);
                ++n;
            }
            const EdgeEnds ends = edge_ends(e, f.offsets.shape[0]);
            const double t = f.tpar(yr, yc);
            const auto& o = f.offsets;
            x_c = static_cast<double>(yc) + static_cast<double>(o(ends.b, 0)) +
                  t * static_cast<double>(o(ends.a, 0) - o(ends.b, 0));
            x_r = static_cast<double>(yr) + static_cast<double>(o(ends.b, 1)) +
                  t * static_cast<double>(o(ends.a, 1) - o(ends.b, 1));
        }
        pts(n, 0) = x_r;
        pts(n, 1) = x_c;
        ++n;
    }
    return {n, false};
}

// Exact line integral of the per-cell cost along a polyline of (row, col) points: per-unit
// ground lengths and costs added into `lengths` and `costs` (zeroed by the caller).
template <class Costs>
void polyline_cost(const Costs& costs, const View<const double, 2>& points,
                   const View<const int32_t, 1>& row_class, const View<const double, 3>& jacs,
                   const View<double, 1>& lengths, const View<double, 1>& out_costs) {
    std::vector<double> cuts;
    for (int64_t i = 0; i + 1 < points.shape[0]; ++i) {
        const double r0 = points(i, 0), c0 = points(i, 1);
        const double r1 = points(i + 1, 0), c1 = points(i + 1, 1);
        segment_cuts(r0, c0, r1, c1, cuts);
        for (size_t j = 0; j + 1 < cuts.size(); ++j) {
            const double share = cuts[j + 1] - cuts[j];
            if (share <= 0.0) continue;
            const double m = 0.5 * (cuts[j] + cuts[j + 1]);
            const auto r = static_cast<int64_t>(std::floor(r0 + m * (r1 - r0) + 0.5));
            const auto c = static_cast<int64_t>(std::floor(c0 + m * (c1 - c0) + 0.5));
            const int64_t k = row_class[r];
            const double dx = share * (jacs(k, 0, 0) * (c1 - c0) + jacs(k, 0, 1) * (r1 - r0));
            const double dy = share * (jacs(k, 1, 0) * (c1 - c0) + jacs(k, 1, 1) * (r1 - r0));
            const double f = costs.cost(r, c, dx, dy).f;
            const int64_t u = costs.units(r, c);
            lengths[u] += std::sqrt(dx * dx + dy * dy);
            out_costs[u] += f;
        }
    }
}

// Python's float modulo (the sign of the divisor).
inline double py_mod(double x, double y) {
    double m = std::fmod(x, y);
    if (m != 0.0) {
        if ((y < 0.0) != (m < 0.0)) m += y;
    } else {
        m = std::copysign(0.0, y);
    }
    return m;
}

// Per cell, the polygon vertex nearest to the move that reaches it (−1: none).
inline void arriving_directions(const View<const int8_t, 2>& edge, const View<const float, 2>& tpar,
                                const View<const int64_t, 2>& offsets, int64_t start_r,
                                int64_t start_c, const View<int8_t, 2>& out) {
    const int64_t rows = edge.shape[0], cols = edge.shape[1];
    const int64_t k_out = offsets.shape[0];
    constexpr double pi = std::numbers::pi;
    std::vector<double> angles(static_cast<size_t>(k_out));
    for (int64_t k = 0; k < k_out; ++k)
        angles[k] = std::atan2(static_cast<double>(offsets(k, 1)), static_cast<double>(offsets(k, 0)));
    for (int64_t r = 0; r < rows; ++r) {
        for (int64_t c = 0; c < cols; ++c) {
            const int64_t e = edge(r, c);
            if (e >= 0) {
                const EdgeEnds ends = edge_ends(e, k_out);
                const int64_t near = tpar(r, c) < 0.5 ? ends.b : ends.a;
                out(r, c) = static_cast<int8_t>((near + k_out / 2) % k_out);
            } else if (e == kFromStart) {
                int64_t best = -1;
                const double angle = std::atan2(static_cast<double>(r - start_r),
                                                static_cast<double>(c - start_c));
                double gap = kInf;
                for (int64_t k = 0; k < k_out; ++k) {
                    const double d = std::fabs(py_mod(angle - angles[k] + pi, 2 * pi) - pi);
                    if (d < gap) {
                        best = k;
                        gap = d;
                    }
                }
                out(r, c) = static_cast<int8_t>(best);
            } else {
                out(r, c) = -1;
            }
        }
    }
}

}  // namespace anisonav::eikonal
