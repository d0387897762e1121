// The bindings of refine/: segment costs, refinement of polylines and their accounting.
//
// Each takes the Python side's model tuple (anisonav.search.segments.model_arrays), chooses
// the cost policy once and runs the kernel without the GIL.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>

#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "bindings.hpp"
#include "core/convert.hpp"
#include "refine/accounting.hpp"
#include "refine/refine.hpp"

namespace anisonav {

namespace {

using Array1 = nb::ndarray<nb::numpy, double, nb::ndim<1>>;

// The model tuple: unit_index, passable, unit_coefficients, cell_coefficients (float32 ones:
// frictions), per_cell, gap_ptr, gaps, relax, jacobians, row_class, clamp, heights,
// slope_params, part_length, zigzags, divisor, relax_cells.
SegmentModel model_of(nb::handle model) {
    nb::tuple t = nb::cast<nb::tuple>(model);
    if (t.size() != 17) throw nb::type_error("anisonav._engine: model must be a 17-tuple");
    SegmentModel m;
    m.unit_index = unit_index_of(t[0], "unit_index");
    m.passable = view_of<const bool, 1>(t[1], "passable");
    m.unit_coefficients = view_of<const double, 2>(t[2], "unit_coefficients");
    if (single_precision(t[3]))
        m.cell_frictions32 = view_of<const float, 3>(t[3], "cell_coefficients");
    else
        m.cell_coefficients = view_of<const double, 3>(t[3], "cell_coefficients");
    m.divisor = view_of<const double, 1>(t[15], "divisor");
    if (m.divisor.shape[0] != 0 && m.divisor.shape[0] != m.unit_index.rows)
        throw nb::value_error("anisonav._engine: divisor must be empty or one per row");
    m.per_cell = nb::cast<bool>(t[4]);
    m.gap_ptr = view_of<const int64_t, 1>(t[5], "gap_ptr");
    m.gaps = view_of<const double, 2>(t[6], "gaps");
    m.relax = nb::cast<bool>(t[7]);
    m.jacobians = view_of<const double, 3>(t[8], "jacobians");
    m.row_class = view_of<const int32_t, 1>(t[9], "row_class");
    m.clamp = nb::cast<bool>(t[10]);
    m.heights = view_of<const double, 2>(t[11], "heights");
    m.slope_params = view_of<const double, 1>(t[12], "slope_params");
    m.slope_code = m.slope_params.shape[0] > 0 ? static_cast<int64_t>(m.slope_params[0]) : 0;
    m.part_length = nb::cast<double>(t[13]);
    m.zigzags = nb::cast<bool>(t[14]);
    m.relax_cells = nb::cast<bool>(t[16]) && m.per_cell && !m.frictions();
    if (m.slope_code != 0 && !(m.part_length > 0.0))
        throw nb::value_error("anisonav._engine: part_length must be > 0");
    return m;
}

// A 1-d float64 numpy array that owns the vector's storage.
Array1 to_numpy(std::vector<double>&& values) {
    auto* owned = new std::vector<double>(std::move(values));
    nb::capsule owner(owned, [](void* p) noexcept { delete static_cast<std::vector<double>*>(p); });
    return Array1(owned->data(), {owned->size()}, owner);
}

std::tuple<double, double, int64_t, double, double> as_tuple(const CellCost& c) {
    return {c.f, c.plain, c.gap, c.a, c.b};
}

double py_segment_cost(nb::handle model, double x0, double y0, double x1, double y1) {
    const SegmentModel m = model_of(model);
    nb::gil_scoped_release release;
    return with_segment_model(m, [&]<class Cost, class Slope>() {
        PieceBuffers pieces(pieces_needed(x0, y0, x1, y1));
        return segment_cost<Cost, Slope>(m, pieces, x0, y0, x1, y1);
    });
}

std::tuple<double, double, int64_t, double, double> py_cell_cost(nb::handle model, int64_t row,
                                                                 int64_t col, double ux, double uy) {
    const SegmentModel m = model_of(model);
    return as_tuple(with_cost_model(
        m, [&]<class Cost>() { return cell_cost<Cost>(m, row, col, ux, uy); }));
}

std::tuple<double, double, int64_t, double, double, int64_t, int64_t> py_piece_cost(
    nb::handle model, int64_t row, int64_t col, int64_t edge, double ux, double uy) {
    const SegmentModel m = model_of(model);
    const PieceCost p = with_cost_model(
        m, [&]<class Cost>() { return piece_cost<Cost>(m, row, col, edge, ux, uy); });
    return {p.cost.f, p.cost.plain, p.cost.gap, p.cost.a, p.cost.b, p.row, p.col};
}

double py_local_cost(nb::handle model, double x, double y, double dx, double dy) {
    const SegmentModel m = model_of(model);
    return with_segment_model(
        m, [&]<class Cost, class Slope>() { return local_cost<Cost, Slope>(m, x, y, dx, dy); });
}

std::tuple<double, double> py_ground_vector(nb::handle model, double x0, double y0, double x1,
                                            double y1) {
    const Ground g = ground_vector(model_of(model), x0, y0, x1, y1);
    return {g.x, g.y};
}

double py_coefficient_cost(nb::handle w, int64_t i, double ux, double uy) {
    return unit_coefficient_cost(view_of<const double, 2>(w, "w"), i, ux, uy);
}

std::tuple<double, int64_t, double, double> py_relaxed_cost(nb::handle gap_ptr, nb::handle gaps,
                                                            int64_t unit, double ux, double uy,
                                                            double f) {
    const CellCost c = relaxed_cost(view_of<const int64_t, 1>(gap_ptr, "gap_ptr"),
                                    view_of<const double, 2>(gaps, "gaps"), unit, ux, uy, f);
    return {c.f, c.gap, c.a, c.b};
}

// |g|·F**_u(ĝ) per (row class, unit, offset) of ground vectors (C, K, 2), into out (C, U, K).
void py_relaxed_unit_costs(nb::handle model, nb::handle ground_obj, nb::handle out_obj) {
    const SegmentModel m = model_of(model);
    const auto ground = view_of<const double, 3>(ground_obj, "ground");
    const auto out = view_of<double, 3>(out_obj, "out");
    const int64_t units = m.passable.shape[0];
    if (out.shape[0] != ground.shape[0] || out.shape[1] != units || out.shape[2] != ground.shape[1])
        throw nb::value_error("anisonav._engine: out must have shape (C, U, K)");
    nb::gil_scoped_release release;
    for (int64_t c = 0; c < ground.shape[0]; ++c) {
        for (int64_t k = 0; k < ground.shape[1]; ++k) {
            const double gx = ground(c, k, 0), gy = ground(c, k, 1);
            const double length = std::sqrt(gx * gx + gy * gy);
            for (int64_t u = 0; u < units; ++u) {
                out(c, u, k) = 0.0;
                if (!m.passable[u]) continue;
                const double ux = gx / length, uy = gy / length;
                const double f = unit_coefficient_cost(m.unit_coefficients, u, ux, uy);
                out(c, u, k) = length * relaxed_cost(m.gap_ptr, m.gaps, u, ux, uy, f).f;
            }
        }
    }
}

double py_polyline_cost(nb::handle model, nb::handle px_obj, nb::handle py_obj) {
    const SegmentModel m = model_of(model);
    const auto vx = view_of<const double, 1>(px_obj, "px");
    const auto vy = view_of<const double, 1>(py_obj, "py");
    const double* px = vx.data;
    const double* py = vy.data;
    const int64_t n = std::min(vx.shape[0], vy.shape[0]);
    nb::gil_scoped_release release;
    return with_segment_model(m, [&]<class Cost, class Slope>() {
        return PolylineRefiner<Cost, Slope>(m).polyline_cost(px, py, n);
    });
}

std::tuple<Array1, Array1> py_refine_polyline(nb::handle model, nb::handle px_obj,
                                              nb::handle py_obj) {
    const SegmentModel m = model_of(model);
    const auto vx = view_of<const double, 1>(px_obj, "px");
    const auto vy = view_of<const double, 1>(py_obj, "py");
    if (vx.shape[0] != vy.shape[0] || vx.shape[0] < 3)
        throw nb::value_error("anisonav._engine: px and py must have one length of 3 or more");
    const double* px = vx.data;
    const double* py = vy.data;
    Polyline refined;
    {
        nb::gil_scoped_release release;
        refined = with_segment_model(m, [&]<class Cost, class Slope>() {
            return PolylineRefiner<Cost, Slope>(m).refine(px, py, vx.shape[0]);
        });
    }
    return {to_numpy(std::move(refined.x)), to_numpy(std::move(refined.y))};
}

void py_account_polyline(nb::handle model, nb::handle px_obj, nb::handle py_obj,
                         nb::handle lengths, nb::handle costs, nb::handle segment,
                         nb::handle saved, nb::handle gap, nb::handle leg1, nb::handle leg2,
                         nb::handle slope) {
    const SegmentModel m = model_of(model);
    const auto vx = view_of<const double, 1>(px_obj, "px");
    const auto vy = view_of<const double, 1>(py_obj, "py");
    const double* px = vx.data;
    const double* py = vy.data;
    const int64_t points = vx.shape[0];
    const PolylineAccount out{view_of<double, 1>(lengths, "lengths"),
                              view_of<double, 1>(costs, "costs"),
                              view_of<double, 1>(segment, "segment"),
                              view_of<double, 1>(saved, "saved"),
                              view_of<int64_t, 1>(gap, "gap"),
                              view_of<double, 1>(leg1, "leg1"),
                              view_of<double, 1>(leg2, "leg2"),
                              view_of<double, 1>(slope, "slope")};
    const int64_t segments = std::max<int64_t>(points - 1, 0);
    if (vy.shape[0] != points || out.costs.shape[0] != out.lengths.shape[0] ||
        out.lengths.shape[0] < m.passable.shape[0] || out.segment.shape[0] != segments ||
        out.saved.shape[0] != segments || out.gap.shape[0] != segments ||
        out.leg1.shape[0] != segments || out.leg2.shape[0] != segments ||
        out.slope.shape[0] != segments)
        throw nb::value_error("anisonav._engine: account_polyline's outputs do not fit the polyline");
    nb::gil_scoped_release release;
    with_segment_model(m, [&]<class Cost, class Slope>() {
        account_polyline<Cost, Slope>(m, px, py, points, out);
    });
}

}  // namespace

void bind_refine(nb::module_& m) {
    using namespace nb::literals;
    m.def("refine_segment_cost", &py_segment_cost, "model"_a, "x0"_a, "y0"_a, "x1"_a, "y1"_a,
          "Cost of a straight segment under the segment rule (+inf: blocked).");
    m.def("refine_cell_cost", &py_cell_cost, "model"_a, "row"_a, "col"_a, "ux"_a, "uy"_a,
          "(F or F**, F, gap, a, b) of a cell along (ux, uy).");
    m.def("refine_piece_cost", &py_piece_cost, "model"_a, "row"_a, "col"_a, "edge"_a, "ux"_a,
          "uy"_a, "(F or F**, F, gap, a, b, row, col) of a piece and the cell that costs it.");
    m.def("refine_local_cost", &py_local_cost, "model"_a, "x"_a, "y"_a, "dx"_a, "dy"_a,
          "Cost of the vector (dx, dy) at (x, y) by the model alone (the cell's F, the DEM's "
          "tangent plane).");
    m.def("refine_ground_vector", &py_ground_vector, "model"_a, "x0"_a, "y0"_a, "x1"_a, "y1"_a,
          "Ground vector (metres) of a segment.");
    m.def("refine_coefficient_cost", &py_coefficient_cost, "w"_a, "i"_a, "ux"_a, "uy"_a,
          "sqrt(uᵀWu) + s(c + ⟨b, u⟩) of the six coefficients w[i].");
    m.def("refine_relaxed_cost", &py_relaxed_cost, "gap_ptr"_a, "gaps"_a, "unit"_a, "ux"_a,
          "uy"_a, "f"_a, "(F**, gap, a, b) of a unit given F.");
    m.def("refine_relaxed_unit_costs", &py_relaxed_unit_costs, "model"_a, "ground"_a, "out"_a,
          "|g|·F** per (row class, unit, offset) into out (C, U, K).");
    m.def("refine_polyline_cost", &py_polyline_cost, "model"_a, "px"_a, "py"_a,
          "Total segment-rule cost of a polyline.");
    m.def("refine_polyline", &py_refine_polyline, "model"_a, "px"_a, "py"_a,
          "Shortcut and relax a polyline of 3 or more vertices: (x, y) of the refined one.");
    m.def("refine_account_polyline", &py_account_polyline, "model"_a, "px"_a, "py"_a,
          "lengths"_a, "costs"_a, "segment"_a, "saved"_a, "gap"_a, "leg1"_a, "leg2"_a, "slope"_a,
          "Exact accounting of a polyline into the preallocated outputs.");
}

}  // namespace anisonav
