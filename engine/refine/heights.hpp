// Heights anywhere in the raster: the DEM interpolated bilinearly between cell centres.
//
// Pixel coordinates as the segment kernels' (cell (row, col) centred on (x, y) = (col, row)).
// At a cell centre the value is the DEM's own, bit for bit (weights of exactly 0 and 1 are
// skipped, so an unknown neighbour never leaks in); in the outer half cells the border patches
// extend linearly, so a plane stays a plane up to the raster's edge.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "core/views.hpp"

namespace anisonav {

struct Patch {
    int64_t first;  // the patch lies between centres first and first + 1
    double t;       // the position between them (outside [0, 1] in the outer half cells)
};

// The patch of coordinate v along an axis of n centres.
inline Patch patch_of(double v, int64_t n) {
    if (n < 2) return {0, 0.0};
    const int64_t first = std::clamp(static_cast<int64_t>(std::floor(v)), int64_t{0}, n - 2);
    return {first, v - static_cast<double>(first)};
}

inline double mix(double a, double b, double t) {
    if (t == 0.0) return a;
    if (t == 1.0) return b;
    return (1.0 - t) * a + t * b;
}

struct BilinearHeights {
    View<const double, 2> h;  // (rows, cols); NaN where the DEM has no value

    // The interpolated height at (x, y); where a patch corner it needs is unknown, the height
    // of the cell holding (x, y) (NaN if that one is unknown too).
    double at(double x, double y) const {
        const Patch px = patch_of(x, h.shape[1]), py = patch_of(y, h.shape[0]);
        const double low = row_value(py.first, px);
        const double value = py.t == 0.0 ? low : mix(low, row_value(py.first + 1, px), py.t);
        if (!std::isnan(value)) return value;
        return h(nearest(y, h.shape[0]), nearest(x, h.shape[1]));
    }

    // (∂h/∂x, ∂h/∂y) per pixel of the patch holding (x, y).
    std::pair<double, double> gradient(double x, double y) const {
        const Patch px = patch_of(x, h.shape[1]), py = patch_of(y, h.shape[0]);
        const int64_t c0 = px.first, c1 = std::min(c0 + 1, h.shape[1] - 1);
        const int64_t r0 = py.first, r1 = std::min(r0 + 1, h.shape[0] - 1);
        const double along_x = mix(h(r0, c1) - h(r0, c0), h(r1, c1) - h(r1, c0), py.t);
        const double along_y = mix(h(r1, c0) - h(r0, c0), h(r1, c1) - h(r0, c1), px.t);
        return {c1 > c0 ? along_x : 0.0, r1 > r0 ? along_y : 0.0};
    }

private:
    double row_value(int64_t row, const Patch& px) const {
        if (px.t == 0.0 || h.shape[1] < 2) return h(row, px.first);
        return mix(h(row, px.first), h(row, px.first + 1), px.t);
    }

    static int64_t nearest(double v, int64_t n) {
        return std::clamp(static_cast<int64_t>(std::floor(v + 0.5)), int64_t{0}, n - 1);
    }
};

}  // namespace anisonav
