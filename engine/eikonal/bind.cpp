// The bindings of eikonal/: the march, its tables' helpers, the checks and the paths.
//
// Arrays come from anisonav.search.eikonal* as they are built there (outputs preallocated by
// the caller); each kernel runs without the GIL once its views are taken.
#include <nanobind/nanobind.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/tuple.h>

#include <cstdint>
#include <tuple>
#include <type_traits>
#include <utility>

#include "bindings.hpp"
#include "core/convert.hpp"
#include "eikonal/cells.hpp"
#include "eikonal/checks.hpp"
#include "eikonal/cost.hpp"
#include "eikonal/edge_solve.hpp"
#include "eikonal/march.hpp"
#include "eikonal/paths.hpp"
#include "eikonal/straight.hpp"
#include "eikonal/unit_grid.hpp"

namespace anisonav {

namespace {

using namespace eikonal;

Polygon polygon_of(nb::handle tables) {
    Polygon p;
    p.offsets = attr_view<const int64_t, 2>(tables, "offsets");
    p.seg_ptr = attr_view<const int64_t, 1>(tables, "seg_ptr");
    p.seg_dcol = attr_view<const int64_t, 1>(tables, "seg_dcol");
    p.seg_drow = attr_view<const int64_t, 1>(tables, "seg_drow");
    p.seg_frac = attr_view<const double, 1>(tables, "seg_frac");
    p.seg_link = attr_view<const int64_t, 2>(tables, "seg_link");
    p.tri_ptr = attr_view<const int64_t, 1>(tables, "tri_ptr");
    p.tri_dcol = attr_view<const int64_t, 1>(tables, "tri_dcol");
    p.tri_drow = attr_view<const int64_t, 1>(tables, "tri_drow");
    return p;
}

View<const double, 1> vector2(nb::handle obj, const char* name) {
    auto v = view_of<const double, 1>(obj, name);
    if (v.shape[0] != 2)
        throw nb::value_error((std::string("anisonav._engine: ") + name + " must have 2 values").c_str());
    return v;
}

// Calls f.template operator()<Relax>() with relax_cells as a constant.
template <class F>
decltype(auto) with_relax(bool relax_cells, F&& f) {
    if (relax_cells) return f.template operator()<true>();
    return f.template operator()<false>();
}

// Run `body(costs)` with the cost policy of the field: per-cell coefficients (relax_cells:
// strong cells by their envelope), or per unit.
template <class Body>
auto with_costs(nb::handle unit_index, nb::handle unit_co, nb::handle cell_co, bool relax_cells,
                Body&& body) {
    const UnitIndex index = unit_index_of(unit_index, "unit_index");
    const auto unit_rows = view_of<const double, 2>(unit_co, "unit_co");
    if (!cell_co.is_none()) {
        const auto cells = view_of<const double, 3>(cell_co, "cell_co");
        if (cells.shape[2] != 6)
            throw nb::value_error("anisonav._engine: the eikonal solver reads six coefficients "
                                  "per cell");
        return with_unit_grid(index, [&](const auto& units) {
            return with_relax(relax_cells, [&]<bool Relax>() {
                const CellCosts<std::decay_t<decltype(units)>, Relax> costs{units, unit_rows,
                                                                            cells};
                return body(costs);
            });
        });
    }
    return with_unit_grid(index, [&](const auto& units) {
        const UnitCosts<std::decay_t<decltype(units)>> costs{units, unit_rows};
        return body(costs);
    });
}

template <class Costs>
MarchCounts run_march(const Costs& costs, const MarchInputs& in, const MarchOutputs& out) {
    if (in.width > 0.0) return March<Costs, RingQueue>(costs, in, out).run();
    return March<Costs, HeapQueue>(costs, in, out).run();
}

std::pair<int64_t, int64_t> march(nb::handle field, nb::handle tables, nb::handle interior,
                                  nb::handle vertex, nb::handle weak, nb::handle guess,
                                  nb::handle potential, bool reopen, double width, int64_t ring,
                                  int64_t start, double radius, nb::handle goals, nb::handle dist,
                                  nb::handle edge, nb::handle tpar, int order) {
    MarchInputs in;
    in.passable = attr_view<const bool, 1>(field, "passable");
    in.row_class = attr_view<const int32_t, 1>(field, "row_class");
    in.jacs = attr_view<const double, 3>(field, "jacobians");
    const auto ell = vector2(potential, "potential");
    in.lx = ell[0];
    in.ly = ell[1];
    in.poly = polygon_of(tables);
    in.interior = view_of<const uint8_t, 2>(interior, "interior");
    in.vertex = view_of<const double, 3>(vertex, "vertex");
    in.weak = view_of<const double, 4>(weak, "weak");
    in.guess = view_of<const double, 4>(guess, "guess");
    in.reopen = reopen;
    in.width = width;
    in.ring = ring;
    in.start = start;
    in.radius = radius;
    in.goals = view_of<const int64_t, 1>(goals, "goals");
    if (order != 1 && order != 2) throw nb::value_error("anisonav._engine: order must be 1 or 2");
    in.order = order;
    MarchOutputs out{view_of<double, 1>(dist, "dist"), view_of<int8_t, 1>(edge, "edge"),
                     view_of<float, 1>(tpar, "tpar")};
    const UnitIndex units = unit_index_of(field.attr("unit_index"), "unit_index");
    const int64_t cells = units.rows * units.cols;
    if (out.dist.shape[0] != cells || out.edge.shape[0] != cells || out.tpar.shape[0] != cells)
        throw nb::value_error("anisonav._engine: dist, edge and tpar must hold one value per cell");
    if (width > 0.0 && ring <= 0)
        throw nb::value_error("anisonav._engine: a bucket width needs a ring of buckets");
    nb::handle cell_co = field.attr("coefficients");
    const bool relax_cells = nb::cast<bool>(tables.attr("relax_cells"));
    return with_costs(field.attr("unit_index"), tables.attr("unit_coefficients"), cell_co,
                      relax_cells, [&](const auto& costs) {
                          nb::gil_scoped_release release;
                          const MarchCounts n = run_march(costs, in, out);
                          return std::make_pair(n.popped, n.reopened);
                      });
}

std::tuple<double, double, double> unit_cost(nb::handle unit_co, int64_t u, double dx, double dy) {
    const auto co = view_of<const double, 2>(unit_co, "unit_co");
    const CostGrad g = unit_row(co, u).cost(dx, dy);
    return {g.f, g.gx, g.gy};
}

double straight(nb::handle unit_index, nb::handle passable, nb::handle unit_co, nb::handle cell_co,
                nb::handle jac, nb::handle ell, int64_t r0, int64_t c0, int64_t r1, int64_t c1,
                bool relax_cells) {
    const auto p = view_of<const bool, 1>(passable, "passable");
    const auto j = view_of<const double, 2>(jac, "jac");
    const auto l = vector2(ell, "ell");
    const Jacobian jacobian{j(0, 0), j(0, 1), j(1, 0), j(1, 1)};
    return with_costs(unit_index, unit_co, cell_co, relax_cells, [&](const auto& costs) {
        return straight_cost(costs, p, jacobian, l[0], l[1], r0, c0, r1, c1);
    });
}

void minimisers(nb::handle unit_co, nb::handle jacs, nb::handle ell, nb::handle offsets,
                nb::handle vertex, nb::handle weak, nb::handle units, nb::handle out) {
    const auto co = view_of<const double, 2>(unit_co, "unit_co");
    const auto j = view_of<const double, 3>(jacs, "jacs");
    const auto l = vector2(ell, "ell");
    Polygon poly;
    poly.offsets = view_of<const int64_t, 2>(offsets, "offsets");
    const auto v = view_of<const double, 3>(vertex, "vertex");
    const auto w = view_of<const double, 4>(weak, "weak");
    const auto u = view_of<const bool, 1>(units, "units");
    const auto o = view_of<double, 4>(out, "out");
    nb::gil_scoped_release release;
    edge_minimisers(co, j, l[0], l[1], poly, v, w, u, o);
}

void interior(nb::handle unit_index, nb::handle passable, int64_t radius, nb::handle out) {
    const UnitIndex units = unit_index_of(unit_index, "unit_index");
    const auto p = view_of<const bool, 1>(passable, "passable");
    const auto o = view_of<uint8_t, 2>(out, "out");
    nb::gil_scoped_release release;
    interior_cells(units, p, radius, o);
}

void clear(nb::handle unit_index, nb::handle passable, int64_t radius, nb::handle out) {
    const UnitIndex units = unit_index_of(unit_index, "unit_index");
    const auto p = view_of<const bool, 1>(passable, "passable");
    const auto o = view_of<uint8_t, 2>(out, "out");
    nb::gil_scoped_release release;
    clear_cells(units, p, radius, o);
}

int64_t half_cells(nb::handle unit_index, nb::handle passable, nb::handle interior, int64_t radius) {
    const UnitIndex units = unit_index_of(unit_index, "unit_index");
    const auto p = view_of<const bool, 1>(passable, "passable");
    const auto i = view_of<uint8_t, 2>(interior, "interior");
    nb::gil_scoped_release release;
    return half_polygon_cells(units, p, i, radius);
}

double causal(nb::handle co, nb::handle jac, nb::handle ell, nb::handle offsets, int64_t samples) {
    const auto row = view_of<const double, 1>(co, "co");
    const auto j = view_of<const double, 2>(jac, "jac");
    const auto l = vector2(ell, "ell");
    const auto o = view_of<const int64_t, 2>(offsets, "offsets");
    const Jacobian jacobian{j(0, 0), j(0, 1), j(1, 0), j(1, 1)};
    if (row.shape[0] > 6) {  // a unit's row: its convex envelope
        const UnitRow unit{row.data, row.stride[0]};
        return causal_margin([&](double dx, double dy) { return unit.cost(dx, dy); }, jacobian,
                             l[0], l[1], o, samples);
    }
    if (row.shape[0] < 6) throw nb::value_error("anisonav._engine: co must hold six coefficients");
    const CellCoefficients<false> cell{row.data, row.stride[0]};
    return causal_margin(cell, jacobian, l[0], l[1], o, samples);
}

double cells_causal_margin(nb::handle unit_index, nb::handle passable, nb::handle cell_co,
                           nb::handle row_class, nb::handle jacs, nb::handle ell, nb::handle offsets,
                           int64_t samples, nb::handle skip, bool relax_cells) {
    const UnitIndex units = unit_index_of(unit_index, "unit_index");
    const auto p = view_of<const bool, 1>(passable, "passable");
    const auto cc = view_of<const double, 3>(cell_co, "cell_co");
    const auto rc = view_of<const int32_t, 1>(row_class, "row_class");
    const auto j = view_of<const double, 3>(jacs, "jacs");
    const auto l = vector2(ell, "ell");
    const auto o = view_of<const int64_t, 2>(offsets, "offsets");
    const auto s = view_of<const uint8_t, 2>(skip, "skip");
    nb::gil_scoped_release release;
    return with_relax(relax_cells, [&]<bool Relax>() {
        return cells_causal<Relax>(units, p, cc, rc, j, l[0], l[1], o, samples, s);
    });
}

double half_causal_margin(nb::handle interior, nb::handle cell_co, nb::handle row_class,
                          nb::handle jacs, nb::handle ell, nb::handle offsets, int64_t samples,
                          bool relax_cells) {
    const auto i = view_of<uint8_t, 2>(interior, "interior");
    const auto cc = view_of<const double, 3>(cell_co, "cell_co");
    const auto rc = view_of<const int32_t, 1>(row_class, "row_class");
    const auto j = view_of<const double, 3>(jacs, "jacs");
    const auto l = vector2(ell, "ell");
    const auto o = view_of<const int64_t, 2>(offsets, "offsets");
    nb::gil_scoped_release release;
    return with_relax(relax_cells, [&]<bool Relax>() {
        return half_causal<Relax>(i, cc, rc, j, l[0], l[1], o, samples);
    });
}

bool passable_segment(nb::handle unit_index, nb::handle passable, double r0, double c0, double r1,
                      double c1) {
    const UnitIndex units = unit_index_of(unit_index, "unit_index");
    const auto p = view_of<const bool, 1>(passable, "passable");
    std::vector<double> cuts;
    return segment_passable(units, p, r0, c0, r1, c1, cuts);
}

Field2 field_of(nb::handle dist, nb::handle edge, nb::handle tpar, nb::handle offsets) {
    return {view_of<const double, 2>(dist, "dist"), view_of<const int8_t, 2>(edge, "edge"),
            view_of<const float, 2>(tpar, "tpar"), view_of<const int64_t, 2>(offsets, "offsets")};
}

std::pair<int64_t, bool> back_track(nb::handle dist, nb::handle edge, nb::handle tpar,
                                    nb::handle offsets, nb::handle unit_index, nb::handle passable,
                                    int64_t start_r, int64_t start_c, int64_t goal_r,
                                    int64_t goal_c, double step, int64_t max_steps, bool nearest,
                                    nb::handle points) {
    const Field2 f = field_of(dist, edge, tpar, offsets);
    const UnitIndex units = unit_index_of(unit_index, "unit_index");
    const auto p = view_of<const bool, 1>(passable, "passable");
    const auto pts = view_of<double, 2>(points, "points");
    if (pts.shape[0] < max_steps + 4 || pts.shape[1] != 2)
        throw nb::value_error("anisonav._engine: points must have max_steps + 4 rows of 2");
    nb::gil_scoped_release release;
    const Traced t = trace(f, units, p, start_r, start_c, goal_r, goal_c, step, max_steps, nearest, pts);
    return {t.points, t.ok};
}

void line_integral(nb::handle points, nb::handle unit_index, nb::handle unit_co, nb::handle cell_co,
                   nb::handle row_class, nb::handle jacs, nb::handle lengths, nb::handle costs,
                   bool relax_cells) {
    const auto pts = view_of<const double, 2>(points, "points");
    const auto rc = view_of<const int32_t, 1>(row_class, "row_class");
    const auto j = view_of<const double, 3>(jacs, "jacs");
    const auto len = view_of<double, 1>(lengths, "lengths");
    const auto out = view_of<double, 1>(costs, "costs");
    with_costs(unit_index, unit_co, cell_co, relax_cells, [&](const auto& policy) {
        nb::gil_scoped_release release;
        polyline_cost(policy, pts, rc, j, len, out);
        return 0;
    });
}

void directions(nb::handle edge, nb::handle tpar, nb::handle offsets, int64_t start_r,
                int64_t start_c, nb::handle out) {
    const auto e = view_of<const int8_t, 2>(edge, "edge");
    const auto t = view_of<const float, 2>(tpar, "tpar");
    const auto o = view_of<const int64_t, 2>(offsets, "offsets");
    const auto d = view_of<int8_t, 2>(out, "out");
    nb::gil_scoped_release release;
    arriving_directions(e, t, o, start_r, start_c, d);
}

}  // namespace

void bind_eikonal(nb::module_& m) {
    m.def("eikonal_march", &march,
          "The march from `start` over a field and its EikonalTables: fills dist, edge, tpar; "
          "returns (popped, reopened); order 2: the second-order update.");
    m.def("eikonal_unit_cost", &unit_cost, "F**(d) of unit u and its gradient: (f, gx, gy).");
    m.def("eikonal_straight_cost", &straight, nb::arg("unit_index"), nb::arg("passable"),
          nb::arg("unit_co"), nb::arg("cell_co").none(), nb::arg("jac"), nb::arg("ell"),
          nb::arg("r0"), nb::arg("c0"), nb::arg("r1"), nb::arg("c1"),
          nb::arg("relax_cells") = false,
          "Reduced cost of the straight segment between two cell centres (cell_co None: per "
          "unit; relax_cells: strong cells by their convex envelope).");
    m.def("eikonal_edge_minimisers", &minimisers, "Fill the table of edge minimisers `out`.");
    m.def("eikonal_interior_cells", &interior, "Mark one-unit neighbourhoods in `out` (zeros).");
    m.def("eikonal_clear_cells", &clear, "Clear the cells near impassable ones in `out` (ones).");
    m.def("eikonal_half_polygon_cells", &half_cells,
          "Mark the 16-neighbour polygon's cells in `interior`; returns how many.");
    m.def("eikonal_causal", &causal, "The causality margin of one row of coefficients.");
    m.def("eikonal_cells_causal", &cells_causal_margin,
          "The least causality margin over a per-cell field's cells not marked in `skip`.");
    m.def("eikonal_half_causal", &half_causal_margin,
          "The 16-neighbour polygon's least margin over marked cells (drops negative marks).");
    m.def("eikonal_segment_passable", &passable_segment,
          "Whether every cell the segment crosses with positive length is passable.");
    m.def("eikonal_trace", &back_track,
          "Back-track from the goal into `points`: (number of points, ok).");
    m.def("eikonal_polyline_cost", &line_integral, nb::arg("points"), nb::arg("unit_index"),
          nb::arg("unit_co"), nb::arg("cell_co").none(), nb::arg("row_class"), nb::arg("jacs"),
          nb::arg("lengths"), nb::arg("costs"), nb::arg("relax_cells") = false,
          "Per-unit lengths and costs of a polyline, added into `lengths` and `costs` "
          "(relax_cells: strong cells by their convex envelope).");
    m.def("eikonal_arriving_directions", &directions,
          "Each cell's polygon vertex nearest to its arriving move, into `out`.");
}

}  // namespace anisonav
