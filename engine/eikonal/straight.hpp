// The exact reduced cost of a straight segment between two cell centres (the source patch).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <utility>
#include <vector>

#include "core/views.hpp"
#include "eikonal/edge_solve.hpp"
#include "eikonal/tables.hpp"

namespace anisonav::eikonal {

// The line integral of the per-cell cost from the point (r0, c0) of the grid (cell centres at
// integers) to (r1, c1): the segment is cut where it crosses cell boundaries and
// each piece costs its cell's F of the whole displacement times its share (+inf through an
// impassable cell).  `cuts` is scratch space.
template <class Costs>
double segment_cost(const Costs& costs, const View<const bool, 1>& passable, const Jacobian& jac,
                    double lx, double ly, double r0, double c0, double r1, double c1,
                    std::vector<double>& cuts) {
    const double pc = c1 - c0, pr = r1 - r0;
    const double dx = jac.j00 * pc + jac.j01 * pr;
    const double dy = jac.j10 * pc + jac.j11 * pr;
    // the crossings of each family of lines (columns, then rows), each ascending, merged
    auto crossings = [&](double from, double delta) {
        if (delta == 0.0) return;
        const auto begin = static_cast<std::ptrdiff_t>(cuts.size());
        const double lo = std::min(from, from + delta), hi = std::max(from, from + delta);
        for (double m = std::floor(lo - 0.5); m <= hi; m += 1.0) {
            const double tc = (m + 0.5 - from) / delta;
            if (0.0 < tc && tc < 1.0) cuts.push_back(tc);
        }
        if (delta < 0.0) std::reverse(cuts.begin() + begin, cuts.end());
    };
    cuts.clear();
    cuts.push_back(0.0);
    crossings(c0, pc);
    const auto rows_begin = static_cast<std::ptrdiff_t>(cuts.size());
    crossings(r0, pr);
    std::inplace_merge(cuts.begin() + 1, cuts.begin() + rows_begin, cuts.end());
    cuts.push_back(1.0);
    double total = 0.0;
    // with per-unit costs a piece's cost depends only on its unit: runs of one unit reuse it
    int64_t last_unit = -1;
    double last_f = 0.0;
    for (size_t i = 0; i + 1 < cuts.size(); ++i) {
        const double share = cuts[i + 1] - cuts[i];
        if (share <= 0.0) continue;
        const double mid = 0.5 * (cuts[i] + cuts[i + 1]);
        const auto r = static_cast<int64_t>(std::floor(r0 + mid * pr + 0.5));
        const auto c = static_cast<int64_t>(std::floor(c0 + mid * pc + 0.5));
        const int64_t unit = costs.units(r, c);
        if (!passable[unit]) return kInf;
        if constexpr (Costs::per_cell) {
            total += share * costs.cost(r, c, dx, dy).f;
        } else {
            if (unit != last_unit) last_unit = unit, last_f = costs.cost(r, c, dx, dy).f;
            total += share * last_f;
        }
    }
    return total - (lx * dx + ly * dy);
}

// segment_cost between two cell centres (the source patch).
template <class Costs>
double straight_cost(const Costs& costs, const View<const bool, 1>& passable, const Jacobian& jac,
                     double lx, double ly, int64_t r0, int64_t c0, int64_t r1, int64_t c1) {
    std::vector<double> cuts;
    cuts.reserve(static_cast<size_t>(2 * (std::llabs(c1 - c0) + std::llabs(r1 - r0)) + 4));
    return segment_cost(costs, passable, jac, lx, ly, static_cast<double>(r0),
                        static_cast<double>(c0), static_cast<double>(r1),
                        static_cast<double>(c1), cuts);
}

// Golden-section search for the least of g on [lo, hi] in `steps` steps: (g, x) there.
template <class G>
std::pair<double, double> golden_min(G&& g, double lo, double hi, int steps) {
    constexpr double kRatio = 0.6180339887498949;
    double x1 = hi - kRatio * (hi - lo), x2 = lo + kRatio * (hi - lo);
    double f1 = g(x1), f2 = g(x2);
    for (int i = 0; i < steps; ++i) {
        if (f1 < f2) {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - kRatio * (hi - lo);
            f1 = g(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + kRatio * (hi - lo);
            f2 = g(x2);
        }
    }
    return f1 < f2 ? std::pair{f1, x1} : std::pair{f2, x2};
}

// Steps of the search for a bent move's turning point (a final bracket of a sixth of a cell),
// and how far along its cell boundary it may move (cells).
inline constexpr int kBendSteps = 5;
inline constexpr double kBendReach = 1.5;

// The least cost of a move from (r0, c0) to the centre of (r1, c1) that may turn once, on the
// cell boundary where the straight segment last enters another unit (Snell's law there): a
// straight move across an interface costs more than the refracted one by an amount that does
// not shrink with the cells.
struct Bent {
    double cost;
    double r, c;  // where the move's last leg starts: its turning point, or (r0, c0)
};

template <class Costs>
Bent bent_cost(const Costs& costs, const View<const bool, 1>& passable, const Jacobian& jac,
               double lx, double ly, double r0, double c0, int64_t r1, int64_t c1,
               std::vector<double>& cuts) {
    const double er = static_cast<double>(r1), ec = static_cast<double>(c1);
    const double straight = segment_cost(costs, passable, jac, lx, ly, r0, c0, er, ec, cuts);
    // the cut where the unit last changes (cuts are sorted; pieces by their midpoints)
    const double pc = ec - c0, pr = er - r0;
    const int64_t target = costs.units(r1, c1);
    double turn = -1.0;
    for (size_t i = cuts.size() - 1; i > 0; --i) {
        const double mid = 0.5 * (cuts[i - 1] + cuts[i]);
        const auto r = static_cast<int64_t>(std::floor(r0 + mid * pr + 0.5));
        const auto c = static_cast<int64_t>(std::floor(c0 + mid * pc + 0.5));
        if (costs.units(r, c) != target) {
            turn = cuts[i];
            break;
        }
    }
    if (!(0.0 < turn && turn < 1.0)) return {straight, r0, c0};
    const double qr = r0 + turn * pr, qc = c0 + turn * pc;
    // on a column boundary (col = m + 1/2) the turning point moves along the column
    const double frac = qc - std::floor(qc);
    const bool vertical = std::fabs(frac - 0.5) < 1e-9;
    // a turning point beyond the raster's edge (cells span ±1/2 round their centres) is no move
    const double rows = static_cast<double>(costs.units.rows);
    const double cols = static_cast<double>(costs.units.cols);
    auto through = [&](double lambda) {
        const double tr = vertical ? qr + lambda : qr, tc = vertical ? qc : qc + lambda;
        if (!(-0.5 < tr && tr < rows - 0.5 && -0.5 < tc && tc < cols - 0.5)) return kInf;
        return segment_cost(costs, passable, jac, lx, ly, r0, c0, tr, tc, cuts) +
               segment_cost(costs, passable, jac, lx, ly, tr, tc, er, ec, cuts);
    };
    const auto [bent, at] = golden_min(through, -kBendReach, kBendReach, kBendSteps);
    if (!(bent < straight)) return {straight, r0, c0};
    return {bent, vertical ? qr + at : qr, vertical ? qc : qc + at};
}

}  // namespace anisonav::eikonal
