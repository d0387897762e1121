// The bindings of costs/: whole-map passes over per-cell coefficients.
#include <nanobind/nanobind.h>

#include "bindings.hpp"
#include "core/convert.hpp"
#include "costs/inputs_of.hpp"
#include "costs/ranges.hpp"

namespace anisonav {

namespace nb = nanobind;

void bind_costs(nb::module_& m) {
    m.def("costs_cell_cost_range",
          [](nb::handle unit_index, nb::handle passable, nb::handle row_class,
             nb::handle coefficients, nb::handle ground, nb::handle least, nb::handle greatest,
             nb::handle divisor, bool relax) {
              const auto index = dense_unit_index_of(unit_index, "unit_index");
              const auto p = dense_of<const bool, 1>(passable, "passable");
              const auto rc = dense_of<const int32_t, 1>(row_class, "row_class");
              const auto g = dense_of<const double, 3>(ground, "ground");
              const auto lo = dense_of<double, 2>(least, "least");
              const auto hi = dense_of<double, 2>(greatest, "greatest");
              if (one_per_cell(coefficients)) {
                  with_frictions<Dense>(coefficients, divisor, [&](const auto& friction) {
                      nb::gil_scoped_release unlocked;
                      friction_cost_range(index, p, rc, friction, lo, hi);
                  });
                  return;
              }
              const auto w = dense_of<const double, 3>(coefficients, "coefficients");
              nb::gil_scoped_release unlocked;
              cell_cost_range(index, p, rc, w, g, lo, hi, relax);
          },
          nb::arg("unit_index"), nb::arg("passable"), nb::arg("row_class"),
          nb::arg("coefficients"), nb::arg("ground"), nb::arg("least"), nb::arg("greatest"),
          nb::arg("divisor") = nb::none(), nb::arg("relax") = false,
          "Least and greatest cost per metre of per-cell coefficients (a friction: float32 or "
          "float64, and its rows' divisors; relax: tensors by F**), per (row class, offset).");
    m.def("costs_isotropic_costs",
          [](nb::handle coefficients, nb::handle passable_cells, nb::handle out) {
              const auto w = dense_of<const double, 3>(coefficients, "coefficients");
              const auto p = dense_of<const bool, 2>(passable_cells, "passable_cells");
              const auto o = dense_of<double, 3>(out, "out");
              nb::gil_scoped_release unlocked;
              return isotropic_costs(w, p, o);
          },
          "Each passable cell's isotropic cost per metre into out; False if one is not isotropic.");
}

}  // namespace anisonav
