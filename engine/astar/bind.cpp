// The bindings of astar/: the coarse grid and its bounds, the bounded A* (each arc-cost
// variant, heap or bucket ring) and the helper thread that prices bounds ahead of it.  Every
// function takes numpy arrays the Python side allocated, views them and runs without the GIL.
#include <nanobind/nanobind.h>
#include <nanobind/stl/pair.h>

#include <utility>

#include "astar/block_rates.hpp"
#include "astar/bound_tables.hpp"
#include "astar/bounded.hpp"
#include "astar/portal_lengths.hpp"
#include "astar/portal_search.hpp"
#include "astar/portals.hpp"
#include "astar/prefetch.hpp"
#include "astar/uniform.hpp"
#include "bindings.hpp"
#include "core/convert.hpp"
#include "costs/inputs_of.hpp"

namespace anisonav {

namespace nb = nanobind;

namespace {

// The tuple CoarseBound.args() gives: (rho, metric, k, geom, pos, val, source rows, source cols).
CoarseBoundTables bound_of(nb::handle args) {
    auto t = nb::borrow<nb::tuple>(args);
    if (t.size() != 8) throw nb::value_error("anisonav._engine: a bound is 8 arrays and k");
    CoarseBoundTables b;
    b.rho = view_of<const double, 2>(t[0], "rho");
    b.metric = view_of<const double, 2>(t[1], "metric");
    b.k = nb::cast<int64_t>(t[2]);
    b.geom = view_of<const double, 4>(t[3], "geom");
    b.pos = view_of<const double, 4>(t[4], "pos");
    b.val = view_of<const double, 4>(t[5], "val");
    b.source_rows = view_of<const int64_t, 1>(t[6], "source_rows");
    b.source_cols = view_of<const int64_t, 1>(t[7], "source_cols");
    if (b.k < 1) throw nb::value_error("anisonav._engine: block size must be ≥ 1");
    if (b.geom.shape[3] != 6 && b.geom.shape[3] != 10)
        throw nb::value_error("anisonav._engine: geom must have 6 columns, 10 with block planes");
    return b;
}

// Block classes (nbr, nbc) int32, or an empty array (every block in the ground's plane), and
// one ground → plane map per class (class 0 the identity).
BlockMetrics block_metrics_of(nb::handle block_class, nb::handle transforms, int64_t nbr,
                              int64_t nbc) {
    BlockMetrics m;
    m.block_class = view_of<const int32_t, 2>(block_class, "block_class");
    m.transforms = view_of<const double, 3>(transforms, "transforms");
    if (m.block_class.size() == 0) {
        m.block_class = {};
        return m;
    }
    if (m.block_class.shape[0] != nbr || m.block_class.shape[1] != nbc ||
        m.transforms.shape[1] != 2 || m.transforms.shape[2] != 2)
        throw nb::value_error("anisonav._engine: block_class or transforms do not fit the grid");
    for (int64_t bi = 0; bi < nbr; ++bi)
        for (int64_t bj = 0; bj < nbc; ++bj)
            if (m.block_class(bi, bj) < 0 || m.block_class(bi, bj) >= m.transforms.shape[0])
                throw nb::value_error("anisonav._engine: a block class has no transform");
    return m;
}

// The arrays every binding of per-cell rates reads, and the rates' output.
struct RateInputs {
    UnitIndex index;
    View<const bool, 1> passable;
    View<const double, 3> ground;
    View<const double, 1> potential;
    View<double, 2> out;
};

RateInputs rate_inputs(nb::handle unit_index, nb::handle passable, nb::handle ground,
                       nb::handle potential, nb::handle out) {
    return {unit_index_of(unit_index, "unit_index"), view_of<const bool, 1>(passable, "passable"),
            view_of<const double, 3>(ground, "ground"),
            view_of<const double, 1>(potential, "potential"), view_of<double, 2>(out, "out")};
}

PortalGrid grid_of(int64_t rows, int64_t cols, int64_t k, nb::handle along) {
    const auto a = view_of<const double, 1>(along, "along");
    if (k < 1 || a.shape[0] < 2) throw nb::value_error("anisonav._engine: no usable portal grid");
    return PortalGrid(rows, cols, k, a);
}

void bind_grid(nb::module_& m) {
    m.def("astar_coefficient_rates",
          [](nb::handle unit_index, nb::handle passable, nb::handle coefficients,
             nb::handle ground, nb::handle potential, bool clamp, nb::handle out,
             nb::handle divisor, bool relax) {
              const RateInputs r = rate_inputs(unit_index, passable, ground, potential, out);
              if (one_per_cell(coefficients)) {
                  with_frictions<View>(coefficients, divisor, [&](const auto& friction) {
                      nb::gil_scoped_release unlocked;
                      friction_rates(r.index, r.passable, friction, r.ground, r.potential, clamp,
                                     r.out);
                  });
                  return;
              }
              const auto w = view_of<const double, 3>(coefficients, "coefficients");
              nb::gil_scoped_release unlocked;
              coefficient_rates(r.index, r.passable, w, r.ground, r.potential, clamp, relax,
                                r.out);
          },
          nb::arg("unit_index"), nb::arg("passable"), nb::arg("coefficients"),
          nb::arg("ground"), nb::arg("potential"), nb::arg("clamp"), nb::arg("out"),
          nb::arg("divisor") = nb::none(), nb::arg("relax") = false,
          "Per-cell least reduced rate of a per-cell coefficient field (a friction: float32 or "
          "float64, and its rows' divisors; relax: tensors by F**) into out.");
    m.def("astar_friction_block_rates",
          [](nb::handle unit_index, nb::handle passable, nb::handle friction, nb::handle divisor,
             nb::handle ground, nb::handle potential, bool clamp, int64_t k, int64_t grow,
             nb::handle out) {
              const RateInputs r = rate_inputs(unit_index, passable, ground, potential, out);
              if (k < 1 || r.out.shape[0] != (r.index.rows + k - 1) / k ||
                  r.out.shape[1] != (r.index.cols + k - 1) / k)
                  throw nb::value_error("anisonav._engine: out must be one entry per block");
              with_frictions<View>(friction, divisor, [&](const auto& f) {
                  nb::gil_scoped_release unlocked;
                  friction_block_rates(r.index, r.passable, f, r.ground, r.potential, clamp, k,
                                       grow, r.out);
              });
          },
          "Least reduced rate of a friction (float32 or float64, and its rows' divisors) over "
          "each block grown by grow cells, into out.");
    m.def("astar_block_min_units",
          [](nb::handle unit_index, nb::handle rates, int64_t k, int64_t grow, nb::handle out) {
              const auto index = unit_index_of(unit_index, "unit_index");
              const auto r = view_of<const double, 1>(rates, "rates");
              const auto o = view_of<double, 2>(out, "out");
              nb::gil_scoped_release unlocked;
              block_minima(index.rows, index.cols, k, grow,
                           [&](int64_t row, int64_t col) { return r[index(row, col)]; }, o);
          },
          "Least unit rate over each block grown by grow cells, into out.");
    m.def("astar_block_single_units",
          [](nb::handle unit_index, nb::handle passable, int64_t k, int64_t grow,
             nb::handle out) {
              const auto index = unit_index_of(unit_index, "unit_index");
              const auto p = view_of<const bool, 1>(passable, "passable");
              const auto o = view_of<int32_t, 2>(out, "out");
              if (o.shape[0] != (index.rows + k - 1) / k || o.shape[1] != (index.cols + k - 1) / k)
                  throw nb::value_error("anisonav._engine: out must be one entry per block");
              nb::gil_scoped_release unlocked;
              block_single_units(index, p, k, grow, o);
          },
          "The one passable unit of each block grown by grow cells (-1: several, -2: none).");
    m.def("astar_block_min_cells",
          [](nb::handle values, int64_t k, int64_t grow, nb::handle out) {
              const auto v = view_of<const double, 2>(values, "values");
              const auto o = view_of<double, 2>(out, "out");
              nb::gil_scoped_release unlocked;
              block_minima(v.shape[0], v.shape[1], k, grow,
                           [&](int64_t row, int64_t col) { return v(row, col); }, o);
          },
          "Least cell value over each block grown by grow cells, into out.");
    m.def("astar_portal_points",
          [](int64_t rows, int64_t cols, int64_t k, nb::handle along, nb::handle out) {
              const PortalGrid g = grid_of(rows, cols, k, along);
              const auto o = view_of<double, 2>(out, "out");
              if (o.shape[0] != g.portal_count() || o.shape[1] != 2)
                  throw nb::value_error("anisonav._engine: out must be (portals, 2)");
              nb::gil_scoped_release unlocked;
              portal_points(g, o);
          },
          "Pixel positions of all portals into out (unused ids left as they are).");
    m.def("astar_block_portals",
          [](int64_t bi, int64_t bj, int64_t rows, int64_t cols, int64_t k, nb::handle along,
             nb::handle out) {
              const PortalGrid g = grid_of(rows, cols, k, along);
              const auto o = view_of<int64_t, 1>(out, "out");
              if (o.shape[0] != g.entries() || bi < 0 || bi >= g.nbr || bj < 0 || bj >= g.nbc)
                  throw nb::value_error("anisonav._engine: no such block, or out not 4·(slots + 1)");
              g.block_portals(bi, bj, o.data);
          },
          "The portals on block (bi, bj)'s sides into out (-1: the raster's edge).");
    m.def("astar_portal_blocks",
          [](int64_t q, int64_t rows, int64_t cols, int64_t k, nb::handle along) {
              const PortalGrid g = grid_of(rows, cols, k, along);
              int64_t bi0, bi1, bj0, bj1;
              g.portal_blocks(q, bi0, bi1, bj0, bj1);
              return nb::make_tuple(bi0, bi1, bj0, bj1);
          },
          "(bi0, bi1, bj0, bj1): the ranges of blocks portal q lies on.");
    m.def("astar_portal_entries",
          [](int64_t q, int64_t bi, int64_t bj, int64_t rows, int64_t cols, int64_t k,
             nb::handle along) {
              const PortalGrid g = grid_of(rows, cols, k, along);
              int64_t first, second;
              g.portal_entries(q, bi, bj, first, second);
              return std::make_pair(first, second);
          },
          "The entries of portal q on block (bi, bj): its side's and, at a corner, another.");
    m.def("astar_to_ground",
          [](nb::handle points, nb::handle metric) {
              const auto p = view_of<double, 2>(points, "points");
              const auto mt = view_of<const double, 2>(metric, "metric");
              nb::gil_scoped_release unlocked;
              to_ground(p, mt);
          },
          "points ← points · metricᵀ, in place.");
    m.def("astar_portal_table",
          [](int64_t rows, int64_t cols, int64_t k, nb::handle along, nb::handle out) {
              const PortalGrid g = grid_of(rows, cols, k, along);
              const auto o = view_of<int32_t, 3>(out, "out");
              if (o.shape[0] != g.nbr || o.shape[1] != g.nbc || o.shape[2] != g.entries())
                  throw nb::value_error("anisonav._engine: out must be (nbr, nbc, 4·(slots + 1))");
              nb::gil_scoped_release unlocked;
              const std::vector<int32_t> table = portal_table(g);
              std::copy(table.begin(), table.end(), o.data);
          },
          "The portals on every block's sides into out.");
    m.def("astar_arc_length_tables",
          [](int64_t rows, int64_t cols, int64_t k, nb::handle along, nb::handle metric,
             nb::handle out) {
              const auto a = view_of<const double, 1>(along, "along");
              const auto mt = view_of<const double, 2>(metric, "metric");
              const auto o = view_of<double, 3>(out, "out");
              const int64_t e = 4 * a.shape[0];
              if (o.shape[0] != 4 || o.shape[1] != e || o.shape[2] != e)
                  throw nb::value_error("anisonav._engine: out must be (4, E, E)");
              nb::gil_scoped_release unlocked;
              arc_length_tables(rows, cols, k, a, mt, o);
          },
          "The portal graph's arc lengths of full and partial blocks into out.");
    m.def("astar_portal_ring",
          [](nb::handle rho, nb::handle lengths, int64_t k, nb::handle metric) {
              const auto r = view_of<const double, 2>(rho, "rho");
              const auto l = view_of<const double, 3>(lengths, "lengths");
              const auto mt = view_of<const double, 2>(metric, "metric");
              double width;
              int64_t ring;
              portal_ring(r, l, k, mt, width, ring);
              return std::make_pair(width, ring);
          },
          "(width, ring) of the portal graph's bucket queue, or (0, 0) for a heap.");
    m.def("astar_portal_distances",
          [](nb::handle rho, nb::handle points, nb::handle metric, int64_t k, nb::handle along,
             int64_t rows, int64_t cols, nb::handle source_rows, nb::handle source_cols,
             bool buckets, nb::handle phi, nb::handle block_class, nb::handle transforms) {
              const PortalGrid g = grid_of(rows, cols, k, along);
              const auto r = view_of<const double, 2>(rho, "rho");
              const auto p = view_of<const double, 2>(points, "points");
              const auto mt = view_of<const double, 2>(metric, "metric");
              const PortalSources src{view_of<const int64_t, 1>(source_rows, "source_rows"),
                                      view_of<const int64_t, 1>(source_cols, "source_cols")};
              const auto f = view_of<double, 1>(phi, "phi");
              if (f.shape[0] != p.shape[0] || r.shape[0] != g.nbr || r.shape[1] != g.nbc)
                  throw nb::value_error("anisonav._engine: phi, points and rho disagree");
              const BlockMetrics blocks = block_metrics_of(block_class, transforms, g.nbr, g.nbc);
              nb::gil_scoped_release unlocked;
              portal_distances(g, r, p, mt, src, buckets, f, blocks);
          },
          "Φ, the portal graph's distances from the sources, into phi (+inf on entry).");
}

void bind_bounds(nb::module_& m) {
    m.def("astar_side_tables",
          [](nb::handle points, int64_t k, nb::handle along, int64_t rows, int64_t cols,
             nb::handle phi, nb::handle geom, nb::handle pos, nb::handle val,
             nb::handle block_class, nb::handle transforms, nb::handle metric) {
              const PortalGrid g = grid_of(rows, cols, k, along);
              const auto p = view_of<const double, 2>(points, "points");
              const auto f = view_of<const double, 1>(phi, "phi");
              const auto mt = view_of<const double, 2>(metric, "metric");
              const SideTables out{view_of<double, 4>(geom, "geom"), view_of<double, 4>(pos, "pos"),
                                   view_of<double, 4>(val, "val")};
              const BlockMetrics blocks = block_metrics_of(block_class, transforms, g.nbr, g.nbc);
              if (out.geom.shape[3] != (blocks.block_class.shape[0] == 0 ? 6 : 10))
                  throw nb::value_error("anisonav._engine: geom must have 6 columns, 10 with "
                                        "block planes");
              nb::gil_scoped_release unlocked;
              side_tables(g, p, f, blocks, mt, out);
          },
          "What the bound reads of each block side, into geom, pos and val.");
    m.def("astar_cell_bound",
          [](nb::handle bound, int64_t row, int64_t col) {
              const CoarseBoundTables b = bound_of(bound);
              return cell_bound(b, row, col);
          },
          "h of one cell.");
    m.def("astar_field_bound",
          [](nb::handle bound, nb::handle out) {
              const CoarseBoundTables b = bound_of(bound);
              const auto o = view_of<double, 2>(out, "out");
              nb::gil_scoped_release unlocked;
              field_bound(b, o);
          },
          "h of every cell into out.");
    m.def("astar_block_through",
          [](nb::handle rho, int64_t k, nb::handle along, int64_t rows, int64_t cols,
             nb::handle phi_a, nb::handle phi_b, nb::handle out) {
              const PortalGrid g = grid_of(rows, cols, k, along);
              const auto r = view_of<const double, 2>(rho, "rho");
              const auto a = view_of<const double, 1>(phi_a, "phi_a");
              const auto b = view_of<const double, 1>(phi_b, "phi_b");
              const auto o = view_of<double, 2>(out, "out");
              nb::gil_scoped_release unlocked;
              block_through(g, r, a, b, o);
          },
          "Per block, a lower bound of h_a + h_b over its cells, into out.");
    m.def("astar_band_minimum",
          [](nb::handle bound, int64_t rows, int64_t cols, int64_t width, bool top, bool bottom,
             bool left, bool right) {
              const CoarseBoundTables b = bound_of(bound);
              nb::gil_scoped_release unlocked;
              return band_minimum(b, rows, cols, width, OpenEdges{top, bottom, left, right});
          },
          "Least h over the cells within width of the open edges.");
}

BoundedRequest bounded_request(nb::handle potential, nb::handle lower, int64_t start,
                               nb::handle goals, nb::handle allowed, nb::handle state,
                               nb::handle dh, nb::handle parent, nb::handle uniform,
                               nb::handle ucost, nb::handle progress, int64_t cells) {
    BoundedRequest q;
    q.potential = view_of<const double, 2>(potential, "potential");
    q.lower = view_of<const double, 2>(lower, "lower");
    q.start = start;
    q.goals = view_of<const int64_t, 1>(goals, "goals");
    q.allowed = view_of<const bool, 2>(allowed, "allowed");
    q.state = view_of<uint8_t, 1>(state, "state");
    q.dh = view_of<double, 2>(dh, "dh");
    q.parent = view_of<int8_t, 1>(parent, "parent");
    q.uniform = view_of<const uint8_t, 1>(uniform, "uniform");
    q.ucost = view_of<const double, 3>(ucost, "ucost");
    q.progress = view_of<double, 1>(progress, "progress");
    if (q.state.shape[0] != cells || q.dh.shape[0] != cells || q.dh.shape[1] != 2 ||
        q.parent.shape[0] != cells || q.progress.shape[0] < 1 || start < 0 || start >= cells)
        throw nb::value_error("anisonav._engine: the search state does not fit the raster");
    return q;
}

int64_t bounded(nb::handle arrays, nb::handle variant, nb::handle potential, nb::handle lower,
                int64_t start, nb::handle goals, double weight, double width, int64_t ring,
                double share, nb::handle bound, nb::handle allowed, nb::handle state,
                nb::handle dh, nb::handle parent, nb::handle uniform, nb::handle ucost,
                nb::handle progress) {
    const ArcInputs in = arc_inputs_of(arrays);
    const VariantKey key = variant_of(variant);
    const CoarseBoundTables b = bound_of(bound);
    const int64_t cells = in.rows() * in.cols();
    const BoundedRequest q = bounded_request(potential, lower, start, goals, allowed, state, dh,
                                             parent, uniform, ucost, progress, cells);
    if (q.allowed.shape[0] != b.rho.shape[0] || q.allowed.shape[1] != b.rho.shape[1])
        throw nb::value_error("anisonav._engine: allowed must be one flag per block");
    const bool buckets = ring > 0;
    if (buckets && (!(width > 0.0) || (ring & (ring - 1)) != 0))
        throw nb::value_error("anisonav._engine: the ring must be a power of two of width > 0");
    nb::gil_scoped_release unlocked;
    return with_arc_cost(in, key.rule, key.per_cell, key.slope, [&](auto cost) -> int64_t {
        using Cost = decltype(cost);
        if (buckets) {
            bounded_detail::BucketKeys keys(cells, width, ring, share);
            return bounded_search<Cost>(in, b, q, keys);
        }
        bounded_detail::HeapKeys keys(cells, weight);
        return bounded_search<Cost>(in, b, q, keys);
    });
}

void bind_search(nb::module_& m) {
    m.def("astar_uniform_cells",
          [](nb::handle unit_index, nb::handle passable, int64_t radius, nb::handle out) {
              const auto index = unit_index_of(unit_index, "unit_index");
              const auto p = view_of<const bool, 1>(passable, "passable");
              const auto o = view_of<uint8_t, 1>(out, "out");
              if (o.shape[0] != (index.rows * index.cols + 7) / 8)
                  throw nb::value_error("anisonav._engine: out must hold one bit per cell");
              nb::gil_scoped_release unlocked;
              uniform_cells(index, p, radius, o);
          },
          "One bit per cell whose stencil box holds its own passable unit, into out (zeros).");
    m.def("astar_uniform_friction_cells",
          [](nb::handle unit_index, nb::handle passable, nb::handle friction, int64_t radius,
             nb::handle out, nb::handle divisor) {
              const auto index = unit_index_of(unit_index, "unit_index");
              const auto p = view_of<const bool, 1>(passable, "passable");
              const auto o = view_of<uint8_t, 1>(out, "out");
              with_frictions<View>(friction, divisor, [&](const auto& f) {
                  if (o.shape[0] != (index.rows * index.cols + 7) / 8 ||
                      f.values.shape[0] != index.rows || f.values.shape[1] != index.cols ||
                      f.values.shape[2] != 1 ||
                      (f.divisor.shape[0] != 0 && f.divisor.shape[0] != index.rows))
                      throw nb::value_error("anisonav._engine: friction must be (rows, cols, 1), "
                                            "divisor empty or (rows,) and out hold one bit per "
                                            "cell");
                  nb::gil_scoped_release unlocked;
                  uniform_friction_cells(index, p, f, radius, o);
              });
          },
          nb::arg("unit_index"), nb::arg("passable"), nb::arg("friction"), nb::arg("radius"),
          nb::arg("out"), nb::arg("divisor") = nb::none(),
          "One bit per cell whose stencil box holds passable cells of one cost per metre "
          "(float32 or float64 frictions, and their rows' divisors), into out (zeros).");
    m.def("astar_uniform_costs",
          [](nb::handle cost, nb::handle seg_ptr, nb::handle seg_frac, nb::handle reduction,
             bool clamp, bool segment, nb::handle out) {
              const auto c = view_of<const double, 3>(cost, "cost");
              const auto sp = view_of<const int64_t, 1>(seg_ptr, "seg_ptr");
              const auto sf = view_of<const double, 1>(seg_frac, "seg_frac");
              const auto r = view_of<const double, 2>(reduction, "reduction");
              const auto o = view_of<double, 3>(out, "out");
              nb::gil_scoped_release unlocked;
              uniform_costs(c, sp, sf, r, clamp, segment, o);
          },
          "Reduced cost of every offset's arc inside one unit, into out (C, U, K).");
    m.def("astar_bounded", &bounded,
          "Bounded A* (heap with weight, or bucket ring when ring > 0); the closed cells.");
    m.def("astar_fill_bounds",
          [](nb::handle bound, int64_t rows, int64_t cols, nb::handle blocks, int64_t first,
             int64_t last, nb::handle dh) {
              const CoarseBoundTables b = bound_of(bound);
              const auto bl = view_of<const int64_t, 1>(blocks, "blocks");
              const auto d = view_of<double, 2>(dh, "dh");
              if (first < 0 || last > bl.shape[0] || d.shape[0] != rows * cols)
                  throw nb::value_error("anisonav._engine: blocks or dh do not fit");
              nb::gil_scoped_release unlocked;
              return fill_bounds(b, rows, cols, bl, first, last, d);
          },
          "Price the bounds of blocks[first:last] into dh[:, 1] where 0; the cells priced.");
}

void bind_prefetch(nb::module_& m) {
    nb::class_<BoundPrefetch>(m, "astar_BoundPrefetch",
                              "A C++ thread pricing a bound's blocks ahead of a search.")
        .def("__init__",
             [](BoundPrefetch* self, nb::handle bound, int64_t rows, int64_t cols,
                nb::handle blocks, nb::handle keys, int64_t chunk, double lookahead,
                double pause) {
                 const auto bl = view_of<const int64_t, 1>(blocks, "blocks");
                 const auto ks = view_of<const double, 1>(keys, "keys");
                 if (ks.shape[0] != bl.shape[0] || chunk < 1)
                     throw nb::value_error("anisonav._engine: one key per block, chunk ≥ 1");
                 new (self) BoundPrefetch(bound_of(bound), rows, cols, bl, ks,
                                          PrefetchPace{chunk, lookahead, pause});
             })
        .def("start",
             [](BoundPrefetch& self, nb::handle dh, nb::handle progress, double scale,
                nb::handle state, nb::handle parent) {
                 const auto d = view_of<double, 2>(dh, "dh");
                 const auto p = view_of<double, 1>(progress, "progress");
                 if (!(scale > 0.0)) throw nb::value_error("anisonav._engine: scale must be > 0");
                 std::vector<PagePopulator::Array> arrays{
                     {reinterpret_cast<const char*>(d.data), 2 * int64_t{sizeof(double)}}};
                 auto add = [&](const auto& a) {
                     if (a.shape[0] != d.shape[0])
                         throw nb::value_error("anisonav._engine: one state byte per cell");
                     arrays.push_back({reinterpret_cast<const char*>(a.data), 1});
                 };
                 if (!state.is_none()) add(view_of<const uint8_t, 1>(state, "state"));
                 if (!parent.is_none()) add(view_of<const int8_t, 1>(parent, "parent"));
                 self.start(d, p, scale, PagePopulator(std::move(arrays), d.shape[0]));
             },
             nb::arg("dh"), nb::arg("progress"), nb::arg("scale"),
             nb::arg("state").none() = nb::none(), nb::arg("parent").none() = nb::none(),
             "Start the thread on the search state dh, paced by progress[0]; the pages of dh "
             "and of the byte arrays state and parent (one per cell) are made resident block "
             "by block ahead of the search.")
        .def("join",
             [](BoundPrefetch& self) {
                 nb::gil_scoped_release unlocked;
                 return self.join();
             },
             "Stop the thread and wait for it; the cells it has priced (its error raised here).")
        .def_prop_ro("priced", &BoundPrefetch::priced);
}

}  // namespace

void bind_astar(nb::module_& m) {
    bind_grid(m);
    bind_bounds(m);
    bind_search(m);
    bind_prefetch(m);
}

}  // namespace anisonav
