// Causality margins: the least ⟨∇G(p), a⟩, ⟨∇G(p), b⟩ over sample points of every edge, where
// G(p) = F(−Jp) + ⟨ℓ, Jp⟩ is the reduced cost of the move from y + p (≥ 0: Dijkstra order is
// exact, and it is the least rise of an update over the values it interpolates).
#pragma once

#include <cmath>
#include <cstdint>

#include "core/views.hpp"
#include "eikonal/cost.hpp"
#include "eikonal/edge_solve.hpp"
#include "eikonal/tables.hpp"

namespace anisonav::eikonal {

// `cost(dx, dy)` -> CostGrad: a unit's F** or a cell's F.
template <class Cost>
double causal_margin(const Cost& cost, const Jacobian& j, double lx, double ly,
                     const View<const int64_t, 2>& offsets, int64_t samples) {
    const int64_t k_out = offsets.shape[0];
    double least = kInf;
    for (int64_t e = 0; e < k_out; ++e) {
        const int64_t ea = (e + 1) % k_out;
        const double bx = static_cast<double>(offsets(e, 0)), by = static_cast<double>(offsets(e, 1));
        const double ax = static_cast<double>(offsets(ea, 0)), ay = static_cast<double>(offsets(ea, 1));
        for (int64_t i = 0; i < samples; ++i) {
            const double t = static_cast<double>(i) / (static_cast<double>(samples) - 1.0);
            const double px = bx + t * (ax - bx), py = by + t * (ay - by);
            const double dx = -(j.j00 * px + j.j01 * py);
            const double dy = -(j.j10 * px + j.j11 * py);
            const CostGrad g = cost(dx, dy);
            // ∇_p G = −Jᵀ∇F(d) + Jᵀℓ
            const double gx = -(j.j00 * g.gx + j.j10 * g.gy) + (j.j00 * lx + j.j10 * ly);
            const double gy = -(j.j01 * g.gx + j.j11 * g.gy) + (j.j01 * lx + j.j11 * ly);
            least = py_min(py_min(least, gx * ax + gy * ay), gx * bx + gy * by);
        }
    }
    return least;
}

inline Jacobian jacobian_of(const View<const double, 3>& jacs, int64_t klass) {
    return {jacs(klass, 0, 0), jacs(klass, 0, 1), jacs(klass, 1, 0), jacs(klass, 1, 1)};
}

// A cell's own six coefficients as a cost (with Relax, a strong cell's convex envelope, as the
// march prices it then).
template <bool Relax>
struct CellCoefficients {
    const double* k;
    int64_t s;
    CostGrad operator()(double dx, double dy) const {
        const CostGrad plain =
            cost_and_gradient(k[0], k[s], k[2 * s], k[3 * s], k[4 * s], k[5 * s], dx, dy);
        return cell_cost<Relax>(k, s, dx, dy, -1.0, plain);
    }
};

template <bool Relax>
CellCoefficients<Relax> cell_coefficients(const View<const double, 3>& cell_co, int64_t r,
                                          int64_t c) {
    return {&cell_co(r, c, 0), cell_co.stride[2]};
}

// The least margin over passable cells not marked kHalf in `skip` (1×1: no marks).
template <bool Relax>
double cells_causal(const UnitIndex& units, const View<const bool, 1>& passable,
                    const View<const double, 3>& cell_co, const View<const int32_t, 1>& row_class,
                    const View<const double, 3>& jacs, double lx, double ly,
                    const View<const int64_t, 2>& offsets, int64_t samples,
                    const View<const uint8_t, 2>& skip) {
    const int64_t rows = units.rows, cols = units.cols;
    const bool mapped = skip.shape[0] == rows && skip.shape[1] == cols;
    double least = kInf;
    for (int64_t r = 0; r < rows; ++r) {
        const Jacobian j = jacobian_of(jacs, row_class[r]);
        for (int64_t c = 0; c < cols; ++c)
            if (passable[units(r, c)] && !(mapped && (skip(r, c) & kHalf)))
                least = py_min(least, causal_margin(cell_coefficients<Relax>(cell_co, r, c), j,
                                                    lx, ly, offsets, samples));
    }
    return least;
}

// The least margin of the 16-neighbour polygon over the cells marked kHalf; cells where it is
// negative lose the mark.
template <bool Relax>
double half_causal(const View<uint8_t, 2>& interior, const View<const double, 3>& cell_co,
                   const View<const int32_t, 1>& row_class, const View<const double, 3>& jacs,
                   double lx, double ly, const View<const int64_t, 2>& offsets, int64_t samples) {
    double least = kInf;
    for (int64_t r = 0; r < interior.shape[0]; ++r) {
        const Jacobian j = jacobian_of(jacs, row_class[r]);
        for (int64_t c = 0; c < interior.shape[1]; ++c) {
            if (!(interior(r, c) & kHalf)) continue;
            const double m = causal_margin(cell_coefficients<Relax>(cell_co, r, c), j, lx, ly,
                                           offsets, samples);
            if (m < 0.0)
                interior(r, c) = static_cast<uint8_t>(interior(r, c) & (255 - kHalf));
            else
                least = py_min(least, m);
        }
    }
    return least;
}

}  // namespace anisonav::eikonal
