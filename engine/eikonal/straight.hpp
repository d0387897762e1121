// The exact reduced cost of a straight segment between two cell centres (the source patch).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "core/views.hpp"
#include "eikonal/edge_solve.hpp"
#include "eikonal/tables.hpp"

namespace anisonav::eikonal {

// The line integral of the per-cell cost: the segment is cut where it crosses cell boundaries
// and each piece costs its cell's F of the whole displacement times its share (+inf through an
// impassable cell).
template <class Costs>
double straight_cost(const Costs& costs, const View<const bool, 1>& passable, const Jacobian& jac,
                     double lx, double ly, int64_t r0, int64_t c0, int64_t r1, int64_t c1) {
    const double pc = static_cast<double>(c1 - c0), pr = static_cast<double>(r1 - r0);
    const double dx = jac.j00 * pc + jac.j01 * pr;
    const double dy = jac.j10 * pc + jac.j11 * pr;
    std::vector<double> cuts;
    cuts.reserve(static_cast<size_t>(2 * (std::llabs(c1 - c0) + std::llabs(r1 - r0)) + 4));
    cuts.push_back(0.0);
    cuts.push_back(1.0);
    for (const int64_t delta : {c1 - c0, r1 - r0}) {
        if (delta == 0) continue;
        for (int64_t m = -std::llabs(delta); m <= std::llabs(delta); ++m) {
            const double tc = (static_cast<double>(m) + 0.5) / static_cast<double>(delta);
            if (0.0 < tc && tc < 1.0) cuts.push_back(tc);
        }
    }
    std::sort(cuts.begin(), cuts.end());
    double total = 0.0;
    for (size_t i = 0; i + 1 < cuts.size(); ++i) {
        const double share = cuts[i + 1] - cuts[i];
        if (share <= 0.0) continue;
        const double mid = 0.5 * (cuts[i] + cuts[i + 1]);
        const auto r = static_cast<int64_t>(std::floor(static_cast<double>(r0) + mid * pr + 0.5));
        const auto c = static_cast<int64_t>(std::floor(static_cast<double>(c0) + mid * pc + 0.5));
        if (!passable[costs.units(r, c)]) return kInf;
        total += share * costs.cost(r, c, dx, dy).f;
    }
    return total - (lx * dx + ly * dy);
}

}  // namespace anisonav::eikonal
