// The C library's elementary functions over whole arrays.
//
// numpy evaluates exp, tan, arctan, arctan2, arccos and power with SIMD code of its own where
// the CPU has it (AVX-512), whose last bits differ from the C library's: a model computed with
// them would differ from one CPU to the next.  These loops call the C library one element at a
// time, the same functions the scalar `math` module and the engine's own kernels use.
#pragma once

#include <cmath>
#include <cstdint>

#include "core/views.hpp"

namespace anisonav {

enum class Unary : int { exp, tan, atan, acos };
enum class Binary : int { atan2, pow };

inline double apply_unary(Unary f, double x) {
    switch (f) {
        case Unary::exp: return std::exp(x);
        case Unary::tan: return std::tan(x);
        case Unary::atan: return std::atan(x);
        case Unary::acos: return std::acos(x);
    }
    return x;
}

inline double apply_binary(Binary f, double a, double b) {
    switch (f) {
        case Binary::atan2: return std::atan2(a, b);
        case Binary::pow: return std::pow(a, b);
    }
    return a;
}

inline void unary_loop(Unary f, Dense<const double, 1> x, Dense<double, 1> out) {
    for (int64_t i = 0; i < x.shape[0]; ++i) out[i] = apply_unary(f, x[i]);
}

inline void binary_loop(Binary f, Dense<const double, 1> a, Dense<const double, 1> b,
                        Dense<double, 1> out) {
    for (int64_t i = 0; i < a.shape[0]; ++i) out[i] = apply_binary(f, a[i], b[i]);
}

}  // namespace anisonav
