// Coverage masks (0..1 per pixel) of strokes and filled polygons, in canvas pixels.
//
// Pixel (i, j) covers [j, j+1) × [i, i+1). Only + − × ÷ and sqrt are used, which IEEE 754
// rounds exactly, and each expression keeps the order and association of the numpy reference,
// so the masks are the same to the last bit on every machine.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "core/views.hpp"

namespace anisonav::render {

// The first canvas row/column whose pixel can be touched by a shape reaching down to `low`,
// and one past the last one reaching up to `high`, clipped to [0, size).
inline int64_t first_index(double low) {
    return std::max<int64_t>(0, static_cast<int64_t>(std::floor(low)));
}
inline int64_t end_index(double high, int64_t size) {
    return std::min<int64_t>(size, static_cast<int64_t>(std::floor(high)) + 1);
}

// A segment (x0, y0)-(x0 + dx, y0 + dy) with round caps, `half_width` pixels either side.
struct Segment {
    double x0, y0, dx, dy, length2, half_width;
};

// Max-combine the segment's coverage into pixels [j0, j1) of a row (centre height py),
// anti-aliased over one pixel. `step` is the row's stride, a compile-time 1 for the usual
// contiguous mask (no multiplication per pixel).
template <class Step>
inline void stroke_row(double* row, Step step, int64_t j0, int64_t j1, double py,
                       const Segment s) {
    for (int64_t j = j0; j < j1; ++j) {
        const double px = static_cast<double>(j) + 0.5;
        double t = 0.0;
        if (s.length2 > 0.0) {
            t = ((px - s.x0) * s.dx + (py - s.y0) * s.dy) / s.length2;
            t = std::min(1.0, std::max(0.0, t));
        }
        const double ex = px - (s.x0 + t * s.dx);
        const double ey = py - (s.y0 + t * s.dy);
        double c = s.half_width + 0.5 - std::sqrt(ex * ex + ey * ey);
        if (c > 1.0) c = 1.0;
        double& cell = row[j * step];
        if (c > cell) cell = c;  // written only where it grows: no cache line dirtied in vain
    }
}

// Max-combine into `cov` the coverage of segment (x0, y0)-(x1, y1) (a point when they are
// equal) with round caps, `half_width` pixels either side, anti-aliased over one pixel.
inline void stroke_segment(View<double, 2> cov, double x0, double y0, double x1, double y1,
                           double half_width) {
    const double reach = half_width + 1.0;
    const double dx = x1 - x0, dy = y1 - y0;
    const Segment s{x0, y0, dx, dy, dx * dx + dy * dy, half_width};
    const int64_t i0 = first_index(std::min(y0, y1) - reach);
    const int64_t i1 = end_index(std::max(y0, y1) + reach, cov.shape[0]);
    const int64_t j0 = first_index(std::min(x0, x1) - reach);
    const int64_t j1 = end_index(std::max(x0, x1) + reach, cov.shape[1]);
    for (int64_t i = i0; i < i1; ++i) {
        const double py = static_cast<double>(i) + 0.5;
        double* row = cov.data + i * cov.stride[0];
        if (cov.stride[1] == 1) {
            stroke_row(row, std::integral_constant<int64_t, 1>{}, j0, j1, py, s);
        } else {
            stroke_row(row, cov.stride[1], j0, j1, py, s);
        }
    }
}

// A round-capped, round-joined polyline (one point: a disc); its segments max-combine, so
// joins are not covered twice.
inline void stroke_polyline(View<double, 2> cov, View<const double, 1> xs,
                            View<const double, 1> ys, double half_width) {
    const int64_t n = xs.shape[0];
    for (int64_t k = 0; k < std::max<int64_t>(n - 1, 1); ++k) {
        const bool single = n <= 1;
        stroke_segment(cov, xs[k], ys[k], single ? xs[k] : xs[k + 1], single ? ys[k] : ys[k + 1],
                       half_width);
    }
}

inline double smallest(const View<const double, 1>& v) {
    double m = v[0];
    for (int64_t k = 1; k < v.shape[0]; ++k) {
        if (std::isnan(m)) break;
        if (std::isnan(v[k]) || v[k] < m) m = v[k];
    }
    return m;
}

inline double largest(const View<const double, 1>& v) {
    double m = v[0];
    for (int64_t k = 1; k < v.shape[0]; ++k) {
        if (std::isnan(m)) break;
        if (std::isnan(v[k]) || v[k] > m) m = v[k];
    }
    return m;
}

// The abscissae where the polygon's edges cross the horizontal line y = py, ascending: a
// point (px, py) is inside by the even-odd rule when an odd number of them are right of it
// (px < x). Each crossing is the reference's expression, so the same points are inside; it
// is computed once per line of samples rather than once per sample.
inline void edge_crossings(const View<const double, 1>& xs, const View<const double, 1>& ys,
                           double py, std::vector<double>& crossings) {
    const int64_t n = xs.shape[0];
    crossings.clear();
    for (int64_t k = 0; k < n; ++k) {
        const int64_t next = k + 1 < n ? k + 1 : 0;
        const double xa = xs[k], ya = ys[k], xb = xs[next], yb = ys[next];
        if ((ya > py) != (yb > py)) {
            const double x = xa + (py - ya) * (xb - xa) / (yb - ya);
            if (!std::isnan(x)) crossings.push_back(x);  // NaN: px < x is never true
        }
    }
    std::sort(crossings.begin(), crossings.end());
}

// Add into `cov` the even-odd fill of a closed polygon (at least one vertex), sampled
// `samples` × `samples` times per pixel. Each sample row of a pixel row is added in turn, as
// the reference does: the sums keep its order.
inline void fill_polygon(View<double, 2> cov, View<const double, 1> xs, View<const double, 1> ys,
                         int64_t samples) {
    const int64_t i0 = first_index(smallest(ys));
    const int64_t i1 = end_index(largest(ys), cov.shape[0]);
    const int64_t j0 = first_index(smallest(xs));
    const int64_t j1 = end_index(largest(xs), cov.shape[1]);
    const double weight = 1.0 / static_cast<double>(samples * samples);
    const double n_samples = static_cast<double>(samples);
    std::vector<double> crossings;
    crossings.reserve(static_cast<size_t>(xs.shape[0]));
    for (int64_t i = i0; i < i1; ++i) {
        for (int64_t si = 0; si < samples; ++si) {
            const double py = static_cast<double>(i) + (static_cast<double>(si) + 0.5) / n_samples;
            edge_crossings(xs, ys, py, crossings);
            // Samples go left to right (px never decreases), so the crossings left of them
            // (not px < x) grow as a prefix of the sorted list.
            size_t passed = 0;
            for (int64_t j = j0; j < j1; ++j) {
                int64_t hits = 0;
                for (int64_t sj = 0; sj < samples; ++sj) {
                    const double px =
                        static_cast<double>(j) + (static_cast<double>(sj) + 0.5) / n_samples;
                    while (passed < crossings.size() && !(px < crossings[passed])) ++passed;
                    if ((crossings.size() - passed) % 2 == 1) ++hits;
                }
                cov(i, j) += static_cast<double>(hits) * weight;
            }
        }
    }
}

}  // namespace anisonav::render
