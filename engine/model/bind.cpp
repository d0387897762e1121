// The bindings of model/: the segment traversal and the envelope's convex hull.
#include <nanobind/nanobind.h>

#include "bindings.hpp"
#include "core/convert.hpp"
#include "model/hull.hpp"
#include "model/traversal.hpp"

namespace anisonav {

namespace {

int64_t py_segment_pieces(double x0, double y0, double x1, double y1, nb::handle cols_obj,
                          nb::handle rows_obj, nb::handle fracs_obj, nb::handle edges_obj) {
    const auto cols = view_of<int64_t, 1>(cols_obj, "cols");
    const auto rows = view_of<int64_t, 1>(rows_obj, "rows");
    const auto fracs = view_of<double, 1>(fracs_obj, "fracs");
    const auto edges = view_of<int64_t, 1>(edges_obj, "edges");
    const int64_t needed = pieces_needed(x0, y0, x1, y1);
    if (cols.shape[0] < needed || rows.shape[0] < needed || fracs.shape[0] < needed ||
        edges.shape[0] < needed)
        throw nb::value_error("anisonav._engine: segment_pieces needs |dx| + |dy| + 3 entries");
    nb::gil_scoped_release release;
    return segment_pieces(x0, y0, x1, y1, cols, rows, fracs, edges);
}

int64_t py_hull_vertices(nb::handle px_obj, nb::handle py_obj, nb::handle stack_obj) {
    const auto px = view_of<const double, 1>(px_obj, "px");
    const auto py = view_of<const double, 1>(py_obj, "py");
    const auto stack = view_of<int64_t, 1>(stack_obj, "stack");
    const int64_t n = px.shape[0];
    if (py.shape[0] != n || stack.shape[0] < n + 1)
        throw nb::value_error("anisonav._engine: hull_vertices needs px, py of one length n "
                              "and a stack of n + 1");
    if (n == 0) return 0;
    nb::gil_scoped_release release;
    return hull_vertices(px, py, n, stack);
}

}  // namespace

void bind_model(nb::module_& m) {
    using namespace nb::literals;
    m.def("model_segment_pieces", &py_segment_pieces, "x0"_a, "y0"_a, "x1"_a, "y1"_a, "cols"_a,
          "rows"_a, "fracs"_a, "edges"_a,
          "Cells crossed by a segment, in order, their length fractions and edge codes: "
          "fills the buffers, returns how many.");
    m.def("model_hull_vertices", &py_hull_vertices, "px"_a, "py"_a, "stack"_a,
          "Indices of the convex hull's vertices of points sorted by angle around an interior "
          "origin, into stack (n + 1 entries); returns how many.");
}

}  // namespace anisonav
