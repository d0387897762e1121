// What the arcs of a path or a loop cost, unit by unit: each arc priced again by the rule the
// search used, keeping the ground length and cost each piece spends in its unit.
#pragma once

#include <cstdint>
#include <vector>

#include "costs/arc_cost.hpp"

namespace anisonav {

struct AccountTotals {
    double clamped_gain = 0.0;  // what clamping the gains removed
    int64_t clamped_arcs = 0;
    double total = 0.0;         // the arcs' cost after clamping
    double slope_total = 0.0;   // the arc-slope model's own terms t
};

// shares: (units, 2) [length, cost] per unit, added to (the slope model's factor m applied to
// the costs); cells[i] → ks[i] the arcs.
template <class Cost>
AccountTotals account(const ArcInputs& in, const Dense<const int64_t, 2>& cells,
                      const Dense<const int64_t, 1>& ks, const Dense<double, 2>& shares) {
    using Rule = typename Cost::Rule;
    using Pricing = typename Cost::Pricing;
    using Slope = typename Cost::Slope;
    const int64_t units = shares.shape[0];
    std::vector<double> flat(static_cast<size_t>(2 * units), 0.0), arc(flat.size(), 0.0);
    AccountTotals out;
    for (int64_t i = 0; i < ks.shape[0]; ++i) {
        const int64_t row = cells(i, 0), col = cells(i, 1), k = ks[i];
        double w;
        if constexpr (Slope::code == 0) {
            w = Rule::template cost<Pricing, true>(in, row, col, k, flat.data());
        } else {
            std::fill(arc.begin(), arc.end(), 0.0);
            w = Rule::template cost<Pricing, true>(in, row, col, k, arc.data());
            const int64_t klass = in.row_class[row];
            const auto [m, t] = Slope::Terms::terms(in.params.data, arc_rise(in, row, col, k),
                                                    in.lengths(klass, k, 0), in.lengths(klass, k, 1));
            for (int64_t j = 0; j < units; ++j) {
                flat[2 * j] += arc[2 * j];
                flat[2 * j + 1] += m * arc[2 * j + 1];
            }
            w = m * w + t;
            out.slope_total += t;
        }
        if (in.clamp && w < 0.0) {
            out.clamped_gain -= w;
            ++out.clamped_arcs;
            w = 0.0;
        }
        out.total += w;
    }
    for (int64_t j = 0; j < units; ++j) {
        shares(j, 0) += flat[2 * j];
        shares(j, 1) += flat[2 * j + 1];
    }
    return out;
}

}  // namespace anisonav
