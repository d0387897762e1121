// The least reduced cost per metre of the cells that cost arcs inside each block (ρ_B of
// anisonav.search.coarse): per cell for per-cell coefficients, then minima over blocks grown
// by the cells whose arcs reach into them.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/views.hpp"
#include "costs/pricing.hpp"

namespace anisonav {

// A friction costs the same in every direction, and f − x falls as x grows (rounding too): its
// least reduced rate over the directions is f less the greatest ⟨ℓ, u_k⟩, found once.
inline double greatest_potential_rate(const View<const double, 3>& ground,
                                      const View<const double, 1>& potential) {
    double greatest = -std::numeric_limits<double>::infinity();
    for (int64_t c = 0; c < ground.shape[0]; ++c) {
        for (int64_t k = 0; k < ground.shape[1]; ++k) {
            const double gx = ground(c, k, 0), gy = ground(c, k, 1);
            const double length = std::sqrt(gx * gx + gy * gy);
            greatest = std::max(greatest, (potential[0] * gx + potential[1] * gy) / length);
        }
    }
    return greatest;
}

// The least reduced rate of a cell of a friction (costs/frictions.hpp; +inf: impassable).
template <class Friction>
double friction_rate(const UnitIndex& unit_index, const View<const bool, 1>& passable,
                     const Friction& friction, bool clamp, double greatest, int64_t row,
                     int64_t col) {
    if (!passable[unit_index(row, col)]) return std::numeric_limits<double>::infinity();
    double f = friction(row, col);
    if (clamp && f < 0.0) f = 0.0;
    return f - greatest;
}

// Per-cell least reduced rate of a friction into out.
template <class Friction>
void friction_rates(const UnitIndex& unit_index, const View<const bool, 1>& passable,
                    const Friction& friction, const View<const double, 3>& ground,
                    const View<const double, 1>& potential, bool clamp, const View<double, 2>& out) {
    const double greatest = greatest_potential_rate(ground, potential);
    for (int64_t row = 0; row < unit_index.rows; ++row)
        for (int64_t col = 0; col < unit_index.cols; ++col)
            out(row, col) = friction_rate(unit_index, passable, friction, clamp, greatest, row, col);
}

// Per-cell least reduced rate F(u_k) − ⟨ℓ, u_k⟩ over the stencil directions and row classes of
// six coefficients per cell (tensors; relax: F**) into out (+inf: impassable).
inline void coefficient_rates(const UnitIndex& unit_index, const View<const bool, 1>& passable,
                              const View<const double, 3>& coefficients,
                              const View<const double, 3>& ground,
                              const View<const double, 1>& potential, bool clamp, bool relax,
                              const View<double, 2>& out) {
    const double inf = std::numeric_limits<double>::infinity();
    const int64_t n_class = ground.shape[0], n_offsets = ground.shape[1];
    for (int64_t row = 0; row < unit_index.rows; ++row) {
        for (int64_t col = 0; col < unit_index.cols; ++col) {
            out(row, col) = inf;
            if (!passable[unit_index(row, col)]) continue;
            double best = inf;
            for (int64_t c = 0; c < n_class; ++c) {
                for (int64_t k = 0; k < n_offsets; ++k) {
                    const double gx = ground(c, k, 0), gy = ground(c, k, 1);
                    const double length = std::sqrt(gx * gx + gy * gy);
                    double f = cell_cost_per_length(coefficients, row, col, gx / length,
                                                    gy / length, relax);
                    if (clamp && f < 0.0) f = 0.0;
                    f -= (potential[0] * gx + potential[1] * gy) / length;
                    if (f < best) best = f;
                }
            }
            out(row, col) = best;
        }
    }
}

// Calls visit(bi, bj, r0, r1, c0, c1) for each block (bi, bj) of a blocks_rows × blocks_cols
// grid of k × k blocks, with the rows r0:r1 and columns c0:c1 of the block grown by grow cells
// on every side (clipped to the raster).
template <class Visit>
void for_each_grown_block(int64_t rows, int64_t cols, int64_t k, int64_t grow,
                          int64_t blocks_rows, int64_t blocks_cols, Visit&& visit) {
    for (int64_t bi = 0; bi < blocks_rows; ++bi) {
        const int64_t r0 = std::max<int64_t>(bi * k - grow, 0);
        const int64_t r1 = std::min((bi + 1) * k + grow, rows);
        for (int64_t bj = 0; bj < blocks_cols; ++bj) {
            const int64_t c0 = std::max<int64_t>(bj * k - grow, 0);
            const int64_t c1 = std::min((bj + 1) * k + grow, cols);
            visit(bi, bj, r0, r1, c0, c1);
        }
    }
}

// Least of value(r, c) over each block grown by grow cells on every side, into out.
template <class Value>
void block_minima(int64_t rows, int64_t cols, int64_t k, int64_t grow, Value&& value,
                  const View<double, 2>& out) {
    const double inf = std::numeric_limits<double>::infinity();
    for_each_grown_block(rows, cols, k, grow, out.shape[0], out.shape[1],
                         [&](int64_t bi, int64_t bj, int64_t r0, int64_t r1, int64_t c0,
                             int64_t c1) {
                             double best = inf;
                             for (int64_t r = r0; r < r1; ++r)
                                 for (int64_t c = c0; c < c1; ++c)
                                     best = std::min(best, value(r, c));
                             out(bi, bj) = best;
                         });
}

// The one passable unit of the cells of each block grown by grow cells, into out: -1 where
// there are several, -2 where there is none (what decides a block's plane: block_metrics.hpp).
inline void block_single_units(const UnitIndex& unit_index, const View<const bool, 1>& passable,
                               int64_t k, int64_t grow, const View<int32_t, 2>& out) {
    for_each_grown_block(
        unit_index.rows, unit_index.cols, k, grow, out.shape[0], out.shape[1],
        [&](int64_t bi, int64_t bj, int64_t r0, int64_t r1, int64_t c0, int64_t c1) {
            int64_t unit = -2;
            for (int64_t r = r0; r < r1 && unit != -1; ++r) {
                for (int64_t c = c0; c < c1; ++c) {
                    const int64_t u = unit_index(r, c);
                    if (!passable[u] || u == unit) continue;
                    if (unit != -2) {
                        unit = -1;  // a second unit: the block is mixed
                        break;
                    }
                    unit = u;
                }
            }
            out(bi, bj) = static_cast<int32_t>(unit);
        });
}

// The least of friction_rates over each block grown by grow cells, into out: the same minima,
// with no per-cell array (8 bytes per cell).
template <class Friction>
void friction_block_rates(const UnitIndex& unit_index, const View<const bool, 1>& passable,
                          const Friction& friction, const View<const double, 3>& ground,
                          const View<const double, 1>& potential, bool clamp, int64_t k,
                          int64_t grow, const View<double, 2>& out) {
    const double greatest = greatest_potential_rate(ground, potential);
    block_minima(unit_index.rows, unit_index.cols, k, grow,
                 [&](int64_t row, int64_t col) {
                     return friction_rate(unit_index, passable, friction, clamp, greatest, row, col);
                 },
                 out);
}

}  // namespace anisonav
