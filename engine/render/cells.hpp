// The map's cells on the canvas: per pixel, the colour of the cell under its centre.
//
// The class colour, times the hillshade's 10-bit factor (1024 on flat ground), darkened on
// hatch stripes (8-pixel period, impassable classes), a grey checkerboard on nodata, and the
// `outside` colour off the raster; integers only.
#pragma once

#include <algorithm>
#include <cstdint>

#include "core/views.hpp"
#include "render/python_int.hpp"

namespace anisonav::render {

// What is painted on the cells, per class and for the pixels off the raster.
struct CellStyle {
    View<const int64_t, 2> palette;  // (classes, 3) RGB
    View<const bool, 1> hatched;
    View<const bool, 1> nodata;
    View<const int64_t, 1> outside;  // RGB
    bool transparent_nodata = false;
};

// The hillshade, one factor every `step` cells (none: flat).
struct Relief {
    View<const int64_t, 2> factor;
    int64_t step = 1;
    bool shaded = false;
};

// Which cell each pixel shows: its row and column (clipped to the raster) and whether its
// centre is on the raster at all.
struct PixelCells {
    View<const int64_t, 2> row, col;
    View<const bool, 2> inside;
};

inline uint8_t checker_grey(int64_t i, int64_t j) {
    return ((j / 8 + i / 8) % 2) == 1 ? 0xBD : 0xF0;
}

inline int64_t shaded_channel(int64_t v, int64_t f) {
    return std::min<int64_t>(floor_div(v * (358 + floor_div(666 * f, 1024)) + 512, 1024), 255);
}

// The colour of class k's cell (r, c) at pixel (i, j) in `rgb`.
inline void cell_colour(const CellStyle& style, const Relief& relief, int64_t k, int64_t r,
                        int64_t c, int64_t i, int64_t j, uint8_t rgb[3]) {
    if (style.nodata[k]) {
        rgb[0] = rgb[1] = rgb[2] = checker_grey(i, j);
        return;
    }
    const bool stripe = style.hatched[k] && ((i + j) % 8) < 2;
    const int64_t f =
        relief.shaded ? relief.factor(floor_div(r, relief.step), floor_div(c, relief.step)) : 0;
    for (int ch = 0; ch < 3; ++ch) {
        int64_t v = style.palette(k, ch);
        if (relief.shaded) v = shaded_channel(v, f);
        if (stripe) v = floor_div(v * 2, 5);
        rgb[ch] = static_cast<uint8_t>(v);
    }
}

// Everything is taken by value: the canvas is bytes, which C++ lets alias anything, so views
// held behind references would be reloaded after every pixel written.
template <class Index>
void paint_cells(View<uint8_t, 3> out, View<bool, 2> mask, View<const Index, 2> index,
                 PixelCells pixels, CellStyle style, Relief relief) {
    const int64_t h = mask.shape[0], w = mask.shape[1];
    uint8_t outside[3];
    for (int ch = 0; ch < 3; ++ch) outside[ch] = static_cast<uint8_t>(style.outside[ch]);
    for (int64_t i = 0; i < h; ++i) {
        for (int64_t j = 0; j < w; ++j) {
            uint8_t rgb[3];
            if (!pixels.inside(i, j)) {
                std::copy(outside, outside + 3, rgb);
                mask(i, j) = false;
            } else {
                const int64_t r = pixels.row(i, j), c = pixels.col(i, j);
                const int64_t k = static_cast<int64_t>(index(r, c));
                mask(i, j) = !(style.transparent_nodata && style.nodata[k]);
                cell_colour(style, relief, k, r, c, i, j, rgb);
            }
            for (int ch = 0; ch < 3; ++ch) out(i, j, ch) = rgb[ch];
        }
    }
}

}  // namespace anisonav::render
