// The bindings of render/: the overlay's rasteriser (coverage masks, blending, cells).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstdint>
#include <string>

#include "bindings.hpp"
#include "core/convert.hpp"
#include "render/blend.hpp"
#include "render/cells.hpp"
#include "render/coverage.hpp"
#include "render/presence.hpp"

namespace anisonav {

namespace {

void require(bool condition, const char* what) {
    if (!condition) throw nb::value_error((std::string("anisonav._engine: ") + what).c_str());
}

template <class A, class B>
bool same_shape(const A& a, const B& b) {
    return a.shape[0] == b.shape[0] && a.shape[1] == b.shape[1];
}

// Calls `run(view)` with `obj` viewed as a 2-D array of its own integer dtype: class indices
// come as one or two bytes per cell (a field's unit index), or as int32/int64.
template <class Run>
void with_class_index(nb::handle obj, const char* name, Run&& run) {
    nb::ndarray<nb::ro, nb::device::cpu> array;  // read-only accepted: the index is only read
    if (!nb::try_cast(obj, array, false)) {
        throw nb::type_error((std::string("anisonav._engine: ") + name + " must be a numpy array")
                                 .c_str());
    }
    const nb::dlpack::dtype dtype = array.dtype();
    if (dtype == nb::dtype<uint8_t>()) return run(view_of<const uint8_t, 2>(obj, name));
    if (dtype == nb::dtype<uint16_t>()) return run(view_of<const uint16_t, 2>(obj, name));
    if (dtype == nb::dtype<int32_t>()) return run(view_of<const int32_t, 2>(obj, name));
    if (dtype == nb::dtype<int64_t>()) return run(view_of<const int64_t, 2>(obj, name));
    throw nb::type_error((std::string("anisonav._engine: ") + name +
                          " must be a uint8, uint16, int32 or int64 array")
                             .c_str());
}

void stroke(nb::handle cov, nb::handle xs, nb::handle ys, double half_width) {
    const auto c = view_of<double, 2>(cov, "cov");
    const auto x = view_of<const double, 1>(xs, "xs");
    const auto y = view_of<const double, 1>(ys, "ys");
    require(x.shape[0] == y.shape[0], "xs and ys differ in length");
    if (x.shape[0] == 0) return;
    nb::gil_scoped_release unlocked;
    render::stroke_polyline(c, x, y, half_width);
}

void polygon(nb::handle cov, nb::handle xs, nb::handle ys, int64_t samples) {
    const auto c = view_of<double, 2>(cov, "cov");
    const auto x = view_of<const double, 1>(xs, "xs");
    const auto y = view_of<const double, 1>(ys, "ys");
    require(x.shape[0] == y.shape[0], "xs and ys differ in length");
    if (x.shape[0] == 0 || samples < 1) return;
    nb::gil_scoped_release unlocked;
    render::fill_polygon(c, x, y, samples);
}

void blend(nb::handle canvas, nb::handle coverage, nb::handle colour, double scale) {
    const auto out = view_of<uint8_t, 3>(canvas, "canvas");
    const auto cov = view_of<const double, 2>(coverage, "coverage");
    const auto rgb = view_of<const int64_t, 1>(colour, "colour");
    require(out.shape[0] >= cov.shape[0] && out.shape[1] >= cov.shape[1] && out.shape[2] >= 3 &&
                rgb.shape[0] >= 3,
            "canvas, coverage and colour do not match");
    nb::gil_scoped_release unlocked;
    render::blend(out, cov, rgb, scale);
}

void paint_cells(nb::handle out, nb::handle mask, nb::handle index, nb::handle rows,
                 nb::handle cols, nb::handle inside, nb::handle palette, nb::handle hatched,
                 nb::handle nodata, nb::handle outside, bool transparent_nodata,
                 nb::handle relief, int64_t step) {
    const auto canvas = view_of<uint8_t, 3>(out, "out");
    const auto on_raster = view_of<bool, 2>(mask, "mask");
    const render::PixelCells pixels{view_of<const int64_t, 2>(rows, "rows"),
                                    view_of<const int64_t, 2>(cols, "cols"),
                                    view_of<const bool, 2>(inside, "inside")};
    const render::CellStyle style{view_of<const int64_t, 2>(palette, "palette"),
                                  view_of<const bool, 1>(hatched, "hatched"),
                                  view_of<const bool, 1>(nodata, "nodata"),
                                  view_of<const int64_t, 1>(outside, "outside"),
                                  transparent_nodata};
    require(canvas.shape[2] >= 3 && same_shape(canvas, on_raster) &&
                same_shape(pixels.row, on_raster) && same_shape(pixels.col, on_raster) &&
                same_shape(pixels.inside, on_raster),
            "out, mask, rows, cols and inside must have the same rows and columns");
    require(style.palette.shape[1] >= 3 && style.hatched.shape[0] == style.palette.shape[0] &&
                style.nodata.shape[0] == style.palette.shape[0] && style.outside.shape[0] >= 3,
            "palette, hatched, nodata and outside do not match");
    render::Relief shade;
    if (!relief.is_none()) {
        shade.factor = view_of<const int64_t, 2>(relief, "relief");
        shade.step = step;
        shade.shaded = true;
        require(step >= 1, "step must be at least 1");
    }
    with_class_index(index, "index", [&](const auto& classes) {
        nb::gil_scoped_release unlocked;
        render::paint_cells(canvas, on_raster, classes, pixels, style, shade);
    });
}

void present(nb::handle index, nb::handle seen) {
    const auto marks = view_of<bool, 1>(seen, "seen");
    bool in_range = true;
    with_class_index(index, "index", [&](const auto& classes) {
        nb::gil_scoped_release unlocked;
        in_range = render::mark_present(classes, marks);
    });
    if (!in_range) throw nb::index_error("anisonav._engine: a class index is out of range");
}

}  // namespace

void bind_render(nb::module_& m) {
    m.def("render_stroke", &stroke, nb::arg("cov"), nb::arg("xs"), nb::arg("ys"),
          nb::arg("half_width"),
          "Max-combine into cov (float64, (h, w)) a round-capped polyline of half_width pixels.");
    m.def("render_polygon", &polygon, nb::arg("cov"), nb::arg("xs"), nb::arg("ys"),
          nb::arg("samples"),
          "Add into cov (float64, (h, w)) the even-odd fill of a closed polygon, samples² "
          "points per pixel.");
    m.def("render_blend", &blend, nb::arg("canvas"), nb::arg("coverage"), nb::arg("colour"),
          nb::arg("scale"),
          "Paint colour (int64, (3,)) over canvas (uint8, (h, w, 3)) weighted by coverage × "
          "scale.");
    m.def("render_paint_cells", &paint_cells, nb::arg("out"), nb::arg("mask"), nb::arg("index"),
          nb::arg("rows"), nb::arg("cols"), nb::arg("inside"), nb::arg("palette"),
          nb::arg("hatched"), nb::arg("nodata"), nb::arg("outside"),
          nb::arg("transparent_nodata"), nb::arg("relief").none(), nb::arg("step"),
          "Per pixel, the colour of the cell (rows, cols) under its centre, shaded by relief "
          "(None: flat), hatched, nodata as a checkerboard, outside off the raster.");
    m.def("render_present", &present, nb::arg("index"), nb::arg("seen"),
          "Set seen[k] (bool) for every class k occurring in index.");
}

}  // namespace anisonav
