// Coverage masks (0..1 per pixel) of strokes and filled polygons, in canvas pixels.
//
// Pixel (i, j) covers [j, j+1) × [i, i+1). Only + − × ÷ and sqrt are used, which IEEE 754
// rounds exactly, and each expression keeps the order and association of the numpy reference,
// so the masks are the same to the last bit on every machine.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/views.hpp"

namespace anisonav::render {

// The first canvas row/column whose pixel can be touched by a shape reaching down to `low`,
// and one past the last one reaching up to `high`, clipped to [0, size).
inline int64_t first_index(double low) { return std::max<int64_t>(0, static_cast<int64_t>(std::floor(low))); }
inline int64_t end_index(double high, int64_t size) {
    return std::min<int64_t>(size, static_cast<int64_t>(std::floor(high)) + 1);
}

// Max-combine into `cov` the coverage of segment (x0, y0)-(x1, y1) (a point when they are
// equal) with round caps, `half_width` pixels either side, anti-aliased over one pixel.
inline void stroke_segment(const View<double, 2>& cov, double x0, double y0, double x1,
                           double y1, double half_width) {
    const double reach = half_width + 1.0;
    const double dx = x1 - x0, dy = y1 - y0;
    const double length2 = dx * dx + dy * dy;
    const int64_t i0 = first_index(std::min(y0, y1) - reach);
    const int64_t i1 = end_index(std::max(y0, y1) + reach, cov.shape[0]);
    const int64_t j0 = first_index(std::min(x0, x1) - reach);
    const int64_t j1 = end_index(std::max(x0, x1) + reach, cov.shape[1]);
    for (int64_t i = i0; i < i1; ++i) {
        const double py = static_cast<double>(i) + 0.5;
        for (int64_t j = j0; j < j1; ++j) {
            const double px = static_cast<double>(j) + 0.5;
            double t = 0.0;
            if (length2 > 0.0) {
                t = ((px - x0) * dx + (py - y0) * dy) / length2;
                t = std::min(1.0, std::max(0.0, t));
            }
            const double ex = px - (x0 + t * dx);
            const double ey = py - (y0 + t * dy);
            double c = half_width + 0.5 - std::sqrt(ex * ex + ey * ey);
            if (c > 1.0) c = 1.0;
            double& cell = cov(i, j);
            if (c > cell) cell = c;
        }
    }
}

// A round-capped, round-joined polyline (one point: a disc); its segments max-combine, so
// joins are not covered twice.
inline void stroke_polyline(const View<double, 2>& cov, const View<const double, 1>& xs,
                            const View<const double, 1>& ys, double half_width) {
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

// Whether (px, py) is inside the closed polygon by the even-odd rule (edges crossing the
// horizontal line through the point, to its right).
inline bool inside_even_odd(const View<const double, 1>& xs, const View<const double, 1>& ys,
                            double px, double py) {
    const int64_t n = xs.shape[0];
    bool inside = false;
    for (int64_t k = 0; k < n; ++k) {
        const int64_t next = (k + 1) % n;
        const double xa = xs[k], ya = ys[k], xb = xs[next], yb = ys[next];
        if ((ya > py) != (yb > py)) {
            if (px < xa + (py - ya) * (xb - xa) / (yb - ya)) inside = !inside;
        }
    }
    return inside;
}

// Add into `cov` the even-odd fill of a closed polygon (at least one vertex), sampled
// `samples` × `samples` times per pixel. Each sample row of a pixel row is added in turn, as
// the reference does: the sums keep its order.
inline void fill_polygon(const View<double, 2>& cov, const View<const double, 1>& xs,
                         const View<const double, 1>& ys, int64_t samples) {
    const int64_t i0 = first_index(smallest(ys));
    const int64_t i1 = end_index(largest(ys), cov.shape[0]);
    const int64_t j0 = first_index(smallest(xs));
    const int64_t j1 = end_index(largest(xs), cov.shape[1]);
    const double per_pixel = static_cast<double>(samples * samples);
    const double weight = 1.0 / per_pixel;
    const double n_samples = static_cast<double>(samples);
    for (int64_t i = i0; i < i1; ++i) {
        for (int64_t si = 0; si < samples; ++si) {
            const double py = static_cast<double>(i) + (static_cast<double>(si) + 0.5) / n_samples;
            for (int64_t j = j0; j < j1; ++j) {
                int64_t hits = 0;
                for (int64_t sj = 0; sj < samples; ++sj) {
                    const double px =
                        static_cast<double>(j) + (static_cast<double>(sj) + 0.5) / n_samples;
                    if (inside_even_odd(xs, ys, px, py)) ++hits;
                }
                cov(i, j) += static_cast<double>(hits) * weight;
            }
        }
    }
}

}  // namespace anisonav::render
