// The map's cells on the canvas: per pixel, the colour of the cell under its centre.
//
// The class colour, times the hillshade's 10-bit factor (1024 on flat ground), darkened on
// hatch stripes (8-pixel period, impassable classes), a grey checkerboard on nodata, and the
// `outside` colour off the raster; integers only.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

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

// A 2-D view's row i, walked along its columns.
template <class T>
struct Row {
    T* data;
    int64_t step;
    T& operator[](int64_t j) const { return data[j * step]; }
};

template <class T>
Row<T> row_of(const View<T, 2>& v, int64_t i) {
    return {v.data + i * v.stride[0], v.stride[1]};
}

// What a class looks like: its colour on flat ground, plain and on a hatch stripe (the same
// integers the pixel loop would compute, computed once), and whether it is nodata.
struct ClassLook {
    std::array<uint8_t, 3> plain, striped;
    bool nodata, hatched;
};

inline std::vector<ClassLook> class_looks(const CellStyle& style) {
    std::vector<ClassLook> looks(static_cast<size_t>(style.palette.shape[0]));
    for (size_t c = 0; c < looks.size(); ++c) {
        const auto k = static_cast<int64_t>(c);
        for (int ch = 0; ch < 3; ++ch) {
            const int64_t v = style.palette(k, ch);
            looks[c].plain[ch] = static_cast<uint8_t>(v);
            looks[c].striped[ch] = static_cast<uint8_t>(floor_div(v * 2, 5));
        }
        looks[c].nodata = style.nodata[k];
        looks[c].hatched = style.hatched[k];
    }
    return looks;
}

// Class k's colour shaded by the relief factor f, darkened on a hatch stripe.
inline void shaded_colour(const int64_t* palette, int64_t k_offset, int64_t channel_step,
                          int64_t f, bool stripe, uint8_t rgb[3]) {
    for (int ch = 0; ch < 3; ++ch) {
        int64_t v = shaded_channel(palette[k_offset + ch * channel_step], f);
        if (stripe) v = floor_div(v * 2, 5);
        rgb[ch] = static_cast<uint8_t>(v);
    }
}

// The loop reads every pointer and stride from locals: the canvas is bytes, which C++ lets
// alias anything, so values read through views would be read again after every byte written.
template <bool Shaded, class Index>
void paint_rows(const View<uint8_t, 3>& out, const View<bool, 2>& mask,
                const View<const Index, 2>& index, const PixelCells& pixels,
                const CellStyle& style, const Relief& relief) {
    const int64_t h = mask.shape[0], w = mask.shape[1];
    const std::vector<ClassLook> table = class_looks(style);
    const ClassLook* const looks = table.data();
    const std::array<uint8_t, 3> outside{static_cast<uint8_t>(style.outside[0]),
                                         static_cast<uint8_t>(style.outside[1]),
                                         static_cast<uint8_t>(style.outside[2])};
    const bool transparent_nodata = style.transparent_nodata;
    const Index* const classes = index.data;
    const int64_t class_row = index.stride[0], class_col = index.stride[1];
    uint8_t* const canvas = out.data;
    const int64_t out_row = out.stride[0], out_col = out.stride[1], out_ch = out.stride[2];
    const int64_t* const palette = style.palette.data;
    const int64_t palette_row = style.palette.stride[0], palette_ch = style.palette.stride[1];
    const int64_t* const factor = relief.factor.data;
    const int64_t factor_row = relief.factor.stride[0], factor_col = relief.factor.stride[1];
    const int64_t step = relief.step;
    for (int64_t i = 0; i < h; ++i) {
        const Row<const bool> inside = row_of(pixels.inside, i);
        const Row<const int64_t> rows = row_of(pixels.row, i), cols = row_of(pixels.col, i);
        const Row<bool> on_raster = row_of(mask, i);
        uint8_t* const pixel_row = canvas + i * out_row;
        for (int64_t j = 0; j < w; ++j) {
            std::array<uint8_t, 3> rgb;
            if (!inside[j]) {
                rgb = outside;
                on_raster[j] = false;
            } else {
                const int64_t r = rows[j], c = cols[j];
                const ClassLook& look = looks[classes[r * class_row + c * class_col]];
                on_raster[j] = !(transparent_nodata && look.nodata);
                const bool stripe = look.hatched && ((i + j) % 8) < 2;
                if (look.nodata) {
                    rgb.fill(checker_grey(i, j));
                } else if constexpr (Shaded) {
                    const int64_t f = factor[floor_div(r, step) * factor_row +
                                             floor_div(c, step) * factor_col];
                    const auto k = static_cast<int64_t>(&look - looks);
                    shaded_colour(palette, k * palette_row, palette_ch, f, stripe, rgb.data());
                } else {
                    rgb = stripe ? look.striped : look.plain;
                }
            }
            uint8_t* const pixel = pixel_row + j * out_col;
            for (int ch = 0; ch < 3; ++ch) pixel[ch * out_ch] = rgb[static_cast<size_t>(ch)];
        }
    }
}

template <class Index>
void paint_cells(View<uint8_t, 3> out, View<bool, 2> mask, View<const Index, 2> index,
                 PixelCells pixels, CellStyle style, Relief relief) {
    if (relief.shaded) {
        paint_rows<true>(out, mask, index, pixels, style, relief);
    } else {
        paint_rows<false>(out, mask, index, pixels, style, relief);
    }
}

}  // namespace anisonav::render
