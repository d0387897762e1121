// The Python side's KernelArrays (anisonav.search.arcs) → ArcInputs, for the bindings only.
#pragma once

#include <nanobind/nanobind.h>

#include "core/convert.hpp"
#include "costs/arc_inputs.hpp"

namespace anisonav {

inline ArcInputs arc_inputs_of(nanobind::handle arrays) {
    ArcInputs in;
    in.unit_index = dense_unit_index_of(arrays.attr("unit_index"), "unit_index");
    in.passable = attr_dense<const bool, 1>(arrays, "passable");
    in.cost = attr_dense<const double, 3>(arrays, "cost");
    in.row_class = attr_dense<const int32_t, 1>(arrays, "row_class");
    in.offsets = attr_dense<const int64_t, 2>(arrays, "offsets");
    in.seg_ptr = attr_dense<const int64_t, 1>(arrays, "seg_ptr");
    in.seg_dcol = attr_dense<const int64_t, 1>(arrays, "seg_dcol");
    in.seg_drow = attr_dense<const int64_t, 1>(arrays, "seg_drow");
    in.seg_frac = attr_dense<const double, 1>(arrays, "seg_frac");
    in.clamp = PyObject_IsTrue(arrays.attr("clamp").ptr()) == 1;
    in.coefficients = attr_dense<const double, 3>(arrays, "coefficients");
    in.ground = attr_dense<const double, 3>(arrays, "ground");
    in.heights = attr_dense<const double, 2>(arrays, "heights");
    in.params = attr_dense<const double, 1>(arrays, "params");
    in.lengths = attr_dense<const double, 3>(arrays, "lengths");
    return in;
}

// A variant key (rule, per-cell coefficients, slope model code) from its Python tuple.
struct VariantKey {
    int rule;
    bool per_cell;
    int slope;
};

inline VariantKey variant_of(nanobind::handle key) {
    auto t = nanobind::borrow<nanobind::tuple>(key);
    return {nanobind::cast<int>(t[0]), PyObject_IsTrue(t[1].ptr()) == 1, nanobind::cast<int>(t[2])};
}

}  // namespace anisonav
