// Python's integer floor division, which the overlay's integer arithmetic is written in.
//
// C++ truncates towards zero; Python (and so the numba kernels this code replaced) rounds
// towards minus infinity. The two differ only for a negative quotient, which a weight above
// 255 (an opacity above 1) can produce: the same pixels either way needs Python's rule.
#pragma once

#include <cstdint>

namespace anisonav::render {

inline int64_t floor_div(int64_t a, int64_t b) {
    const int64_t q = a / b;
    return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

}  // namespace anisonav::render
