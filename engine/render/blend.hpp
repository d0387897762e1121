// Compositing a colour over an 8-bit RGB canvas, weighted by a coverage mask.
//
// The weight is quantised to a in 0..255 (more for an opacity above 1) and each channel
// becomes (old·(255 − a) + new·a + 127) // 255: integers only, the same everywhere.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/views.hpp"
#include "render/python_int.hpp"

namespace anisonav::render {

// `scale` is 255 × opacity.
inline void blend(const View<uint8_t, 3>& canvas, const View<const double, 2>& coverage,
                  const View<const int64_t, 1>& colour, double scale) {
    const int64_t h = coverage.shape[0], w = coverage.shape[1];
    for (int64_t i = 0; i < h; ++i) {
        for (int64_t j = 0; j < w; ++j) {
            const double c = coverage(i, j);
            if (c <= 0.0) continue;
            const int64_t a = static_cast<int64_t>(std::floor(std::min(c, 1.0) * scale + 0.5));
            if (a == 0) continue;
            for (int64_t ch = 0; ch < 3; ++ch) {
                uint8_t& v = canvas(i, j, ch);
                const int64_t mixed = static_cast<int64_t>(v) * (255 - a) + colour[ch] * a + 127;
                v = static_cast<uint8_t>(floor_div(mixed, 255));
            }
        }
    }
}

}  // namespace anisonav::render
