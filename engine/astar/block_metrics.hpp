// The plane each block's lengths are measured in (anisonav.search.coarse, "Block metrics"):
// a linear map of the ground plane per class of blocks, class 0 the ground itself.  The bound's
// argument holds block by block under any invertible map, the block's rate being the least
// reduced cost per unit of mapped length; a block of one weak unit measured in that unit's
// own ellipse then prices every direction at its cost instead of the cheapest one.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/views.hpp"

namespace anisonav {

struct BlockMetrics {
    View<const int32_t, 2> block_class;  // (nbr, nbc), or empty: every block of class 0
    View<const double, 3> transforms;    // (classes, 2, 2) ground → the class's plane

    int64_t classes() const { return transforms.shape[0] > 1 ? transforms.shape[0] : 1; }

    int64_t of(int64_t bi, int64_t bj) const {
        return block_class.shape[0] == 0 ? 0 : block_class(bi, bj);
    }

    // (x, y) ← the class's map of (x, y); class 0 leaves it.
    void apply(int64_t c, double& x, double& y) const {
        if (c == 0) return;
        const double nx = transforms(c, 0, 0) * x + transforms(c, 0, 1) * y;
        const double ny = transforms(c, 1, 0) * x + transforms(c, 1, 1) * y;
        x = nx;
        y = ny;
    }

    // The class's map composed with a pixel → ground metric, into out (2 × 2, row-major).
    void compose(int64_t c, const View<const double, 2>& metric, double* out) const {
        for (int i = 0; i < 2; ++i) {
            for (int j = 0; j < 2; ++j) {
                out[2 * i + j] = c == 0 ? metric(i, j)
                                        : transforms(c, i, 0) * metric(0, j) +
                                              transforms(c, i, 1) * metric(1, j);
            }
        }
    }

    // The largest stretch of any class's map (1 for the ground's).
    double stretch() const {
        double most = 1.0;
        for (int64_t c = 1; c < classes(); ++c) {
            const double a = transforms(c, 0, 0), b = transforms(c, 0, 1);
            const double d = transforms(c, 1, 0), e = transforms(c, 1, 1);
            const double f = a * a + b * b + d * d + e * e;  // Frobenius: ≥ the largest σ²
            most = std::max(most, std::sqrt(f));
        }
        return most;
    }
};

}  // namespace anisonav
