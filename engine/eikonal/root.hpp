// The square root of the kernels: IEEE's correctly rounded sqrt, the same value as std::sqrt,
// as one instruction.
//
// std::sqrt must set errno for a negative argument, so the compiler keeps a call to the library
// beside each root and cannot schedule the roots of the innermost loops freely; the value is
// the same either way (IEEE 754 rounds the square root correctly).
#pragma once

#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace anisonav::eikonal {

inline double root(double x) {
#if defined(__SSE2__)
    return _mm_cvtsd_f64(_mm_sqrt_sd(_mm_setzero_pd(), _mm_set_sd(x)));
#else
    return std::sqrt(x);
#endif
}

}  // namespace anisonav::eikonal
