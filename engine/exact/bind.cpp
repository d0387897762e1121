// The bindings of exact/: the searches on the heap, the bucket ring and the label-correcting
// FIFO, the simple paths' slack, accounting and allocation.  Each takes the Python side's
// KernelArrays and variant key, picks the ArcCost once, and runs without the GIL.
#include <nanobind/nanobind.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <tuple>

#include "bindings.hpp"
#include "core/convert.hpp"
#include "costs/inputs_of.hpp"
#include "exact/accounting.hpp"
#include "exact/allocation.hpp"
#include "exact/battery.hpp"
#include "exact/battery_loops.hpp"
#include "exact/buckets.hpp"
#include "exact/dijkstra.hpp"
#include "exact/label_correcting.hpp"

namespace anisonav {

namespace nb = nanobind;

namespace {

SearchRequest search_request(nb::handle potential, nb::handle lower, nb::handle starts,
                             nb::handle seeds, nb::handle goals, double hscale, nb::handle jac,
                             nb::handle dist, nb::handle parent, double limit,
                             nb::handle uniform, nb::handle uniform_cost) {
    SearchRequest q;
    q.potential = dense_of<const double, 2>(potential, "potential");
    q.lower = dense_of<const double, 2>(lower, "lower");
    q.starts = dense_of<const int64_t, 1>(starts, "starts");
    q.seeds = dense_of<const double, 1>(seeds, "seeds");
    q.goals = dense_of<const int64_t, 1>(goals, "goals");
    q.hscale = hscale;
    q.jac = dense_of<const double, 2>(jac, "jac");
    q.dist = dense_of<double, 1>(dist, "dist");
    q.parent = dense_of<int8_t, 1>(parent, "parent");
    q.limit = limit;
    q.uniform = view_of<const uint8_t, 1>(uniform, "uniform");
    q.uniform_cost = view_of<const double, 3>(uniform_cost, "uniform_cost");
    if (q.seeds.shape[0] != q.starts.shape[0])
        throw nb::value_error("anisonav._engine: one seed per start");
    return q;
}

int64_t heap(nb::handle arrays, nb::handle variant, nb::handle potential, nb::handle lower,
             nb::handle starts, nb::handle seeds, nb::handle goals, double hscale, nb::handle jac,
             nb::handle dist, nb::handle parent, double limit, nb::handle uniform,
             nb::handle uniform_cost) {
    const ArcInputs in = arc_inputs_of(arrays);
    const VariantKey key = variant_of(variant);
    const SearchRequest q = search_request(potential, lower, starts, seeds, goals, hscale, jac,
                                           dist, parent, limit, uniform, uniform_cost);
    nb::gil_scoped_release unlocked;
    return with_arc_cost(in, key.rule, key.per_cell, key.slope, [&](auto cost) {
        return heap_search<decltype(cost)>(in, q);
    });
}

int64_t buckets(nb::handle arrays, nb::handle variant, nb::handle potential, nb::handle lower,
                double width, int64_t ring, nb::handle starts, nb::handle seeds, nb::handle goals,
                double hscale, nb::handle jac, nb::handle dist, nb::handle parent, double limit,
                nb::handle uniform, nb::handle uniform_cost) {
    const ArcInputs in = arc_inputs_of(arrays);
    const VariantKey key = variant_of(variant);
    const SearchRequest q = search_request(potential, lower, starts, seeds, goals, hscale, jac,
                                           dist, parent, limit, uniform, uniform_cost);
    if (!(width > 0.0) || ring < 2) throw nb::value_error("anisonav._engine: no usable bucket ring");
    nb::gil_scoped_release unlocked;
    return with_arc_cost(in, key.rule, key.per_cell, key.slope, [&](auto cost) {
        return bucket_search<decltype(cost)>(in, q, width, ring);
    });
}

std::pair<int64_t, int64_t> labels(nb::handle arrays, nb::handle variant, nb::handle potential,
                                   nb::handle starts, nb::handle seeds, double tolerance,
                                   nb::handle dist, nb::handle parent, double bound) {
    const ArcInputs in = arc_inputs_of(arrays);
    const VariantKey key = variant_of(variant);
    LabelRequest q;
    q.potential = dense_of<const double, 2>(potential, "potential");
    q.starts = dense_of<const int64_t, 1>(starts, "starts");
    q.seeds = dense_of<const double, 1>(seeds, "seeds");
    q.tolerance = tolerance;
    q.dist = dense_of<double, 1>(dist, "dist");
    q.parent = dense_of<int8_t, 1>(parent, "parent");
    q.bound = bound;
    nb::gil_scoped_release unlocked;
    return with_arc_cost(in, key.rule, key.per_cell, key.slope, [&](auto cost) {
        return label_correcting<decltype(cost)>(in, q);
    });
}

double slack(nb::handle arrays, nb::handle variant, nb::handle potential, nb::handle candidates) {
    const ArcInputs in = arc_inputs_of(arrays);
    const VariantKey key = variant_of(variant);
    const auto p = dense_of<const double, 2>(potential, "potential");
    const auto c = dense_of<const bool, 2>(candidates, "candidates");
    nb::gil_scoped_release unlocked;
    return with_arc_cost(in, key.rule, key.per_cell, key.slope, [&](auto cost) {
        return simple_path_slack<decltype(cost)>(in, p, c);
    });
}

std::tuple<double, int64_t, double, double> accounted(nb::handle arrays, nb::handle variant,
                                                      nb::handle cells, nb::handle ks,
                                                      nb::handle shares) {
    const ArcInputs in = arc_inputs_of(arrays);
    const VariantKey key = variant_of(variant);
    const auto c = dense_of<const int64_t, 2>(cells, "cells");
    const auto k = dense_of<const int64_t, 1>(ks, "ks");
    const auto s = dense_of<double, 2>(shares, "shares");
    nb::gil_scoped_release unlocked;
    const AccountTotals t = with_arc_cost(in, key.rule, key.per_cell, key.slope, [&](auto cost) {
        return account<decltype(cost)>(in, c, k, s);
    });
    return {t.clamped_gain, t.clamped_arcs, t.total, t.slope_total};
}

void allocated(nb::handle parent, nb::handle offsets, int64_t cols, nb::handle start_nodes,
               nb::handle out) {
    const auto p = dense_of<const int8_t, 1>(parent, "parent");
    const auto o = dense_of<const int64_t, 2>(offsets, "offsets");
    const auto s = dense_of<const int64_t, 1>(start_nodes, "start_nodes");
    const auto a = dense_of<int32_t, 1>(out, "out");
    nb::gil_scoped_release unlocked;
    allocate(p, o, cols, s, a);
}

BatteryRequest battery_request(nb::handle battery, nb::handle heights, nb::handle charge,
                               nb::handle parent) {
    // battery: (start, capacity, initial, reserve, height_gain, per_col, per_row, tolerance)
    auto t = nb::borrow<nb::tuple>(battery);
    if (t.size() != 8) throw nb::value_error("anisonav._engine: a battery is 8 numbers");
    BatteryRequest q;
    q.start = nb::cast<int64_t>(t[0]);
    q.capacity = nb::cast<double>(t[1]);
    q.initial = nb::cast<double>(t[2]);
    q.reserve = nb::cast<double>(t[3]);
    q.height_gain = nb::cast<double>(t[4]);
    q.per_col = nb::cast<double>(t[5]);
    q.per_row = nb::cast<double>(t[6]);
    q.tolerance = nb::cast<double>(t[7]);
    q.heights = dense_of<const double, 2>(heights, "heights");
    q.charge = dense_of<double, 1>(charge, "charge");
    q.parent = dense_of<int8_t, 1>(parent, "parent");
    if (q.height_gain != 0.0 && q.heights.shape[0] * q.heights.shape[1] != q.charge.shape[0])
        throw nb::value_error("anisonav._engine: a height gain needs the heights of every cell");
    if (q.start < 0 || q.start >= q.charge.shape[0])
        throw nb::value_error("anisonav._engine: the start is outside the raster");
    return q;
}

using LoopLists = std::tuple<int64_t, std::vector<int64_t>, std::vector<int64_t>,
                             std::vector<int64_t>, std::vector<double>, std::vector<double>>;

// (cells scanned, anchors, first, cells, tops, entries): the most charge at every cell into charge
// (-inf where unreached) and the arriving offsets into parent; the loops are the
// label-correcting search's (ordered: none).
LoopLists battery(nb::handle arrays, nb::handle variant, nb::handle battery, nb::handle heights,
                  nb::handle reduction, bool ordered, nb::handle goals, double hscale,
                  nb::handle jac, nb::handle charge, nb::handle parent) {
    const ArcInputs in = arc_inputs_of(arrays);
    const VariantKey key = variant_of(variant);
    const BatteryRequest q = battery_request(battery, heights, charge, parent);
    SearchRequest aim;
    aim.goals = dense_of<const int64_t, 1>(goals, "goals");
    aim.jac = dense_of<const double, 2>(jac, "jac");
    aim.hscale = hscale;
    const auto reduced = dense_of<const double, 2>(reduction, "reduction");
    nb::gil_scoped_release unlocked;
    return with_arc_cost(in, key.rule, key.per_cell, key.slope, [&](auto cost) -> LoopLists {
        if (ordered)
            return {battery_setting<decltype(cost)>(in, q, aim, reduced), {}, {0}, {}, {}, {}};
        ChargingLoops found = battery_correcting<decltype(cost)>(in, q);
        return {found.scanned, std::move(found.anchors), std::move(found.first),
                std::move(found.cells), std::move(found.top), std::move(found.entry)};
    });
}

// The energy of each arc cells[i] → ks[i] (the arc-cost policy's cost plus the height gain).
void arc_energies(nb::handle arrays, nb::handle variant, double height_gain, nb::handle heights,
                  nb::handle cells, nb::handle ks, nb::handle out) {
    const ArcInputs in = arc_inputs_of(arrays);
    const VariantKey key = variant_of(variant);
    BatteryRequest q;
    q.height_gain = height_gain;
    q.heights = dense_of<const double, 2>(heights, "heights");
    const auto c = dense_of<const int64_t, 2>(cells, "cells");
    const auto k = dense_of<const int64_t, 1>(ks, "ks");
    const auto o = dense_of<double, 1>(out, "out");
    if (c.shape[0] != k.shape[0] || o.shape[0] != k.shape[0])
        throw nb::value_error("anisonav._engine: one cell and one energy per arc");
    nb::gil_scoped_release unlocked;
    with_arc_cost(in, key.rule, key.per_cell, key.slope, [&](auto cost) {
        for (int64_t i = 0; i < k.shape[0]; ++i)
            o[i] = arc_energy<decltype(cost)>(in, q, c(i, 0), c(i, 1), k[i]);
        return 0;
    });
}

}  // namespace

void bind_exact(nb::module_& m) {
    m.def("exact_dijkstra", &heap, "Dijkstra / A* on the binary heap; the settled cells.");
    m.def("exact_buckets", &buckets, "Dijkstra / A* on Dinitz's bucket ring; the settled cells.");
    m.def("exact_label_correcting", &labels,
          "Label-correcting search: (u, k), u == -1 when final, else the arc closing a loop.");
    m.def("exact_slack", &slack, "The least reduced cost of a simple path.");
    m.def("exact_account", &accounted,
          "Per-unit shares of a path's arcs (added to shares); (clamped gain, clamped arcs, "
          "total, slope-model part).");
    m.def("exact_battery", &battery,
          "The most charge a finite battery arrives with at every cell: (scanned, anchors, "
          "first, cells, tops, entries) of the charging loops.");
    m.def("exact_arc_energies", &arc_energies, "The energy of each arc of a path.");
    m.def("exact_allocate", &allocated, "The start each cell of a multi-source search comes from.");
}

}  // namespace anisonav
