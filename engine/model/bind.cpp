// The bindings of model/: the segment traversal, the envelope's convex hull and gaps, and the C
// library's elementary functions over arrays.
#include <nanobind/nanobind.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/vector.h>

#include "bindings.hpp"
#include "core/convert.hpp"
#include "model/cell_envelope.hpp"
#include "model/envelope.hpp"
#include "model/hull.hpp"
#include "model/libm.hpp"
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

// The gaps as rows [first, second, F(first), F(second), saving], flattened; None where the unit
// admits gaining loops.
std::optional<std::vector<double>> gap_rows(const std::optional<std::vector<EnvelopeGap>>& gaps) {
    if (!gaps) return std::nullopt;
    std::vector<double> rows;
    for (const EnvelopeGap& g : *gaps)
        rows.insert(rows.end(), {g.first, g.second, g.cost_first, g.cost_second, g.saving});
    return rows;
}

std::optional<std::vector<double>> py_strong_gaps(double c, double r, int64_t samples,
                                                  int64_t potential_stride, double tolerance) {
    if (samples < 8 || samples > (int64_t{1} << 30) || potential_stride < 1 ||
        potential_stride > samples)
        throw nb::value_error("anisonav._engine: strong_gaps needs 8 <= samples <= 2^30 and "
                              "1 <= potential_stride <= samples");
    std::optional<std::vector<EnvelopeGap>> gaps;
    {
        nb::gil_scoped_release release;
        gaps = strong_gaps(c, r, samples, potential_stride, tolerance);
    }
    return gap_rows(gaps);
}

// The same for a unit of six coefficients [w11, w12, w22, c, b1, b2], in the ground frame.
std::optional<std::vector<double>> py_coefficient_gaps(std::vector<double> coefficients,
                                                       int64_t samples, int64_t potential_stride,
                                                       double tolerance) {
    if (coefficients.size() != 6 || samples < 8 || samples > (int64_t{1} << 30) ||
        potential_stride < 1 || potential_stride > samples)
        throw nb::value_error("anisonav._engine: coefficient_gaps needs six coefficients, "
                              "8 <= samples <= 2^30 and 1 <= potential_stride <= samples");
    std::optional<std::vector<EnvelopeGap>> gaps;
    {
        nb::gil_scoped_release release;
        gaps = coefficient_gaps(coefficients.data(), samples, potential_stride, tolerance);
    }
    return gap_rows(gaps);
}

void py_unary(int function, nb::handle x_obj, nb::handle out_obj) {
    const auto x = dense_of<const double, 1>(x_obj, "x");
    const auto out = dense_of<double, 1>(out_obj, "out");
    if (out.shape[0] != x.shape[0] || function < 0 || function > static_cast<int>(Unary::acos))
        throw nb::value_error("anisonav._engine: libm_unary needs a known function and x, out "
                              "of one length");
    nb::gil_scoped_release release;
    unary_loop(static_cast<Unary>(function), x, out);
}

void py_binary(int function, nb::handle a_obj, nb::handle b_obj, nb::handle out_obj) {
    const auto a = dense_of<const double, 1>(a_obj, "a");
    const auto b = dense_of<const double, 1>(b_obj, "b");
    const auto out = dense_of<double, 1>(out_obj, "out");
    if (b.shape[0] != a.shape[0] || out.shape[0] != a.shape[0] || function < 0 ||
        function > static_cast<int>(Binary::pow))
        throw nb::value_error("anisonav._engine: libm_binary needs a known function and a, b, "
                              "out of one length");
    nb::gil_scoped_release release;
    binary_loop(static_cast<Binary>(function), a, b, out);
}

// The per-cell envelope along unit vectors (ux[i], uy[i]) of six coefficients: rows [F**, kind,
// a, b, u1x, u1y, u2x, u2y] (kind −1: F itself, the rest zero).
void py_cell_envelope(std::vector<double> coefficients, nb::handle ux_obj, nb::handle uy_obj,
                      nb::handle out_obj) {
    const auto ux = dense_of<const double, 1>(ux_obj, "ux");
    const auto uy = dense_of<const double, 1>(uy_obj, "uy");
    const auto out = dense_of<double, 2>(out_obj, "out");
    if (coefficients.size() != 6 || uy.shape[0] != ux.shape[0] || out.shape[0] != ux.shape[0] ||
        out.shape[1] != 8)
        throw nb::value_error("anisonav._engine: cell_envelope needs six coefficients, ux, uy "
                              "of one length n and out of (n, 8)");
    nb::gil_scoped_release release;
    const double* w = coefficients.data();
    for (int64_t i = 0; i < ux.shape[0]; ++i) {
        const double f = tensor_cost_per_length(w[0], w[1], w[2], w[3], w[4], w[5], ux[i], uy[i]);
        const CellGap g = strong_cell_gap(w, ux[i], uy[i], f);
        const double row[8] = {g.kind < 0 ? f : g.f, static_cast<double>(g.kind), g.a, g.b,
                               g.u1x, g.u1y, g.u2x, g.u2y};
        for (int j = 0; j < 8; ++j) out(i, j) = row[j];
    }
}

// Per cell of (rows, cols, 6) coefficients: whether its envelope comes from the table.
void py_cell_envelopes(nb::handle coefficients_obj, nb::handle out_obj) {
    const auto w = dense_of<const double, 3>(coefficients_obj, "coefficients");
    const auto out = dense_of<bool, 2>(out_obj, "out");
    if (w.shape[2] != 6 || out.shape[0] != w.shape[0] || out.shape[1] != w.shape[1])
        throw nb::value_error("anisonav._engine: cell_envelopes needs (rows, cols, 6) "
                              "coefficients and out of (rows, cols)");
    nb::gil_scoped_release release;
    for (int64_t r = 0; r < w.shape[0]; ++r)
        for (int64_t c = 0; c < w.shape[1]; ++c) out(r, c) = has_cell_envelope(&w(r, c, 0));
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
    m.def("model_strong_gaps", &py_strong_gaps, "c"_a, "r"_a, "samples"_a, "potential_stride"_a,
          "tolerance"_a,
          "The gaps of F(psi) = s(c + r cos psi)'s convex envelope over samples directions, as "
          "flattened rows [first, second, F(first), F(second), saving]; None if the unit admits "
          "gaining loops.");
    m.def("model_coefficient_gaps", &py_coefficient_gaps, "coefficients"_a, "samples"_a,
          "potential_stride"_a, "tolerance"_a,
          "The gaps of the convex envelope of F(u) = sqrt(u'Wu) + s(c + <b, u>), six "
          "coefficients [w11, w12, w22, c, b1, b2], over samples directions from east, as "
          "flattened rows [first, second, F(first), F(second), saving]; None if the unit admits "
          "gaining loops.");
    m.def("model_cell_envelope", &py_cell_envelope, "coefficients"_a, "ux"_a, "uy"_a, "out"_a,
          "F** of a cell's six coefficients along unit vectors (the table of strong cells): "
          "rows [F**, gap kind (-1: none; 0, 1, 2: side above b, middle, side below), a, b, "
          "u1x, u1y, u2x, u2y].");
    m.def("model_cell_envelopes", &py_cell_envelopes, "coefficients"_a, "out"_a,
          "Per cell of (rows, cols, 6) C-contiguous coefficients, whether it costs its convex "
          "envelope F** (a strong cell with a negative eigenvalue and no gaining loop).");
    m.def("model_strong_contacts", &StrongEnvelopeTable::contacts, "t"_a,
          "The exact contacts (alpha1, alpha2, pi - beta) of s(t + cos psi)'s envelope, by "
          "Newton's method from the sampled hull (NaN: no such gap).");
    m.def("libm_unary", &py_unary, "function"_a, "x"_a, "out"_a,
          "out[i] = f(x[i]) with the C library's f (0 exp, 1 tan, 2 atan, 3 acos).");
    m.def("libm_binary", &py_binary, "function"_a, "a"_a, "b"_a, "out"_a,
          "out[i] = f(a[i], b[i]) with the C library's f (0 atan2, 1 pow).");
}

}  // namespace anisonav
