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

// Blends one pixel's three channels with weight a; `Bounded`: a is known to be within 0..255,
// so the numerator is never negative and C++'s division is already Python's.
template <bool Bounded>
inline void blend_pixel(uint8_t* pixel, int64_t channel_step, const int64_t rgb[3], int64_t a) {
    for (int ch = 0; ch < 3; ++ch) {
        uint8_t& v = pixel[ch * channel_step];
        const int64_t mixed = static_cast<int64_t>(v) * (255 - a) + rgb[ch] * a + 127;
        v = static_cast<uint8_t>(Bounded ? mixed / 255 : floor_div(mixed, 255));
    }
}

inline bool skippable(const double* c, int64_t step) {
    return (c[0] <= 0.0) & (c[step] <= 0.0) & (c[2 * step] <= 0.0) & (c[3 * step] <= 0.0);
}

// The loop reads every pointer and stride from locals: the canvas is bytes, which C++ lets
// alias anything, so values read through views would be read again after every byte written.
template <bool Bounded>
void blend_rows(const View<uint8_t, 3>& canvas, const View<const double, 2>& coverage,
                const int64_t rgb[3], double scale) {
    const int64_t h = coverage.shape[0], w = coverage.shape[1];
    const double* const weights = coverage.data;
    const int64_t weight_row = coverage.stride[0], weight_col = coverage.stride[1];
    uint8_t* const pixels = canvas.data;
    const int64_t pixel_row = canvas.stride[0], pixel_col = canvas.stride[1];
    const int64_t channel = canvas.stride[2];
    const int64_t colour[3] = {rgb[0], rgb[1], rgb[2]};
    for (int64_t i = 0; i < h; ++i) {
        const double* const row = weights + i * weight_row;
        for (int64_t j = 0; j < w; ++j) {
            const double c = row[j * weight_col];
            if (c <= 0.0) {
                // Most of a shape's window is uncovered: past an uncovered weight, skip the
                // next ones four at a time, tested without a branch each.
                while (j + 4 < w && skippable(row + (j + 1) * weight_col, weight_col)) j += 4;
                continue;
            }
            const int64_t a = static_cast<int64_t>(std::floor(std::min(c, 1.0) * scale + 0.5));
            if (a == 0) continue;
            blend_pixel<Bounded>(pixels + i * pixel_row + j * pixel_col, channel, colour, a);
        }
    }
}

// `scale` is 255 × opacity.
inline void blend(const View<uint8_t, 3>& canvas, const View<const double, 2>& coverage,
                  const View<const int64_t, 1>& colour, double scale) {
    const int64_t rgb[3] = {colour[0], colour[1], colour[2]};
    // Weights are min(c, 1) · scale rounded, for 0 < c: within 0..255 while scale is.
    if (scale >= 0.0 && scale <= 255.0) {
        blend_rows<true>(canvas, coverage, rgb, scale);
    } else {
        blend_rows<false>(canvas, coverage, rgb, scale);
    }
}

}  // namespace anisonav::render
