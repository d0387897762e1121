// The Python side's KernelArrays (anisonav.search.arcs) → ArcInputs, for the bindings only.
#pragma once

#include <nanobind/nanobind.h>

#include "core/convert.hpp"
#include "costs/arc_inputs.hpp"
#include "costs/frictions.hpp"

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
    const nanobind::handle coefficients = arrays.attr("coefficients");
    if (single_precision(coefficients))
        in.coefficients32 = dense_of<const float, 3>(coefficients, "coefficients");
    else
        in.coefficients = dense_of<const double, 3>(coefficients, "coefficients");
    in.divisor = attr_dense<const double, 1>(arrays, "divisor");
    in.relax_cells = PyObject_IsTrue(arrays.attr("relax_cells").ptr()) == 1;
    if ((in.divisor.shape[0] != 0 && in.divisor.shape[0] != in.rows()) ||
        (in.coefficients32.data != nullptr &&
         (in.coefficients32.shape[0] != in.rows() || in.coefficients32.shape[1] != in.cols() ||
          in.coefficients32.shape[2] != 1)))
        throw nanobind::value_error("anisonav._engine: float32 coefficients must be (rows, cols, "
                                    "1) and divisor empty or one per row");
    in.ground = attr_dense<const double, 3>(arrays, "ground");
    in.heights = attr_dense<const double, 2>(arrays, "heights");
    in.params = attr_dense<const double, 1>(arrays, "params");
    in.lengths = attr_dense<const double, 3>(arrays, "lengths");
    return in;
}

// Calls f with the Frictions (costs/frictions.hpp) of a (rows, cols, 1) float32 or float64 array
// and its row divisors (None or empty: costs per metre), viewed as V (Dense or View).
template <template <class, int> class V, class F>
decltype(auto) with_frictions(nanobind::handle values, nanobind::handle divisor, F&& f) {
    const auto d = divisor.is_none() ? V<const double, 1>{}
                                     : detail::viewed<V, const double, 1>(divisor, "divisor");
    if (single_precision(values))
        return f(Frictions<float, V>{detail::viewed<V, const float, 3>(values, "frictions"), d});
    return f(Frictions<double, V>{detail::viewed<V, const double, 3>(values, "frictions"), d});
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
