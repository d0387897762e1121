// The cost per metre of six coefficients [w11, w12, w22, c, b1, b2] along a unit vector: the one
// formula every per-cell kernel and the envelope's sampling share.
#pragma once

#include <cmath>

namespace anisonav {

// The weak norm sqrt(uᵀWu) plus the strong closed form s(c + ⟨b, u⟩); a pure unit has the other
// part zero, a mixed unit both.
inline double tensor_cost_per_length(double w11, double w12, double w22, double c, double b1,
                                     double b2, double ux, double uy) {
    const double q = w11 * ux * ux + 2.0 * w12 * ux * uy + w22 * uy * uy;
    const double f = c + b1 * ux + b2 * uy;
    const double weak = q > 0.0 ? std::sqrt(q) : 0.0;
    if (f == 0.0) return weak;  // no strong part (friction maps, weak units): spare a root
    const double strong = f > 0.0 ? std::sqrt(f) : -std::sqrt(-f);
    return weak + strong;
}

}  // namespace anisonav
