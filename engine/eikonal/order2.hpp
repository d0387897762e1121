// The second-order update of one edge, from its first-order minimum.
//
// The first-order update interpolates u linearly between the edge's ends b and a; its error,
// (t² − t)/2 times the second difference of u along the edge, is what makes the scheme first
// order.  Two changes make it second order:
//
// * the start's cone T0 (the cost of the straight segment from the start in the start cell's
//   cost, the exact answer of a uniform map) may be factored out: the value at y + p_t is then
//   T0(y + p_t) plus the interpolated w = u − T0, which is smooth where u is singular (at the
//   start; Fomel, Luo & Zhao 2009 factor the eikonal equation the same way).  The march
//   factors where w is the smoother of the two (EdgeNodes::factor);
// * u or w is interpolated quadratically, with a third node on the edge's line beyond its
//   lower end (2b − a or 2a − b, a cell of the grid), when that cell is final and of the unit.
//
// The update φ(t) = f1(t) + κ(t) + σ(t² − t)/2 (f1 the first-order one, κ the cone's own
// interpolation error, σ the second difference) is minimised by one Newton step from the
// first-order minimiser t1, evaluated exactly.  Moves where units meet are searched over the
// whole edge instead (second_order_search).  It keeps the march causal: a value below either
// end falls back to the first-order one.
#pragma once

#include <cmath>
#include <cstdint>
#include <utility>

#include "eikonal/cost.hpp"
#include "eikonal/edge_solve.hpp"
#include "eikonal/straight.hpp"
#include "eikonal/tables.hpp"

namespace anisonav::eikonal {

// The straight cost from the start (r0, c0) in the start cell's cost: T0 at a point (row, col)
// of the grid, and its gradient in (col, row).
template <class Costs>
struct Cone {
    const Costs& costs;
    int64_t r0, c0;
    Jacobian j;

    double value(double row, double col) const {
        const double pc = col - static_cast<double>(c0), pr = row - static_cast<double>(r0);
        return costs.value(r0, c0, j.j00 * pc + j.j01 * pr, j.j10 * pc + j.j11 * pr);
    }

    CostGrad gradient(double row, double col) const {
        const double pc = col - static_cast<double>(c0), pr = row - static_cast<double>(r0);
        const CostGrad g = costs.cost(r0, c0, j.j00 * pc + j.j01 * pr, j.j10 * pc + j.j11 * pr);
        return {g.f, j.j00 * g.gx + j.j10 * g.gy, j.j01 * g.gx + j.j11 * g.gy};
    }
};

// One edge's nodes: b = y + ob, a = y + oa (row, col), their values and the second difference
// of w along the edge (0: linear).
struct EdgeNodes {
    double rb, cb, ra, ca;
    double ub, ua, tb, ta;  // u and T0 at b and a (0 when not factored)
    double sigma;
    bool factor;  // whether w = u − T0 is interpolated (else u)
};

// The argument of least magnitude if both have the same sign, else 0.
inline double minmod(double x, double y) {
    if (!((x > 0.0 && y > 0.0) || (x < 0.0 && y < 0.0))) return 0.0;
    return std::fabs(x) < std::fabs(y) ? x : y;
}

// `best` if it is not below either end of the edge (causal), else the first-order m.
inline EdgeMin causal_or(const EdgeMin& best, const EdgeNodes& n, const EdgeMin& m);

// Step of the Newton correction's second derivative of T0, in edge lengths.
inline constexpr double kConeStep = 0.25;

// The second-order value of the edge's update given its first-order minimum m (m.value
// finite, 0 < m.t < 1) and f1(t) = `value_at(t)`.
template <class Costs, class ValueAt>
EdgeMin second_order(const Cone<Costs>& cone, const EdgeNodes& n, const EdgeMin& m,
                     ValueAt&& value_at) {
    const double er = n.ra - n.rb, ec = n.ca - n.cb;
    const double sigma = n.sigma;
    // κ(t) and φ(t) from f1(t)
    auto phi = [&](double t, double f1, double t0) {
        const double kappa = t0 - ((1.0 - t) * n.tb + t * n.ta);
        return f1 + kappa + 0.5 * sigma * (t * t - t);
    };
    if (!n.factor && sigma == 0.0) return causal_or(m, n, m);  // the first-order update
    auto cone_at = [&](double t) { return n.factor ? cone.value(n.rb + t * er, n.cb + t * ec) : 0.0; };
    const double t1 = m.t;
    const double r1 = n.rb + t1 * er, c1 = n.cb + t1 * ec;
    const CostGrad g1 = n.factor ? cone.gradient(r1, c1) : CostGrad{0.0, 0.0, 0.0};
    const double phi1 = phi(t1, m.value, g1.f);
    EdgeMin best{phi1, t1, m.curvature, -1, n.factor};
    // Newton's step from t1 (where f1' is what its minimisation left)
    const double slope = m.slope + 0.5 * sigma * (2.0 * t1 - 1.0) + (g1.gx * ec + g1.gy * er) -
                         (n.ta - n.tb);
    const double h = kConeStep;
    const double cone2 = n.factor ? (cone_at(t1 + h) - 2.0 * g1.f + cone_at(t1 - h)) / (h * h) : 0.0;
    const double curvature = m.curvature + cone2 + sigma;
    if (m.curvature > 0.0 && curvature > 0.0) {
        double t2 = t1 - slope / curvature;
        t2 = py_min(py_max(t2, 0.0), 1.0);
        const double phi2 = phi(t2, value_at(t2), cone_at(t2));
        if (phi2 < best.value) best = {phi2, t2, m.curvature, -1, n.factor};
    }
    return causal_or(best, n, m);
}

// `best` if it is not below either end of the edge (causal), else the first-order m.
inline EdgeMin causal_or(const EdgeMin& best, const EdgeNodes& n, const EdgeMin& m) {
    if (!(best.value >= py_max(n.ub, n.ua)) || !std::isfinite(best.value)) return m;
    return best;
}

// The polygon's edge and parameter of its point in the direction (dr, dc) from its centre
// (the polygon is star-shaped: one edge's cone holds every direction).
template <class Poly>
std::pair<int64_t, double> edge_towards(const Poly& poly, double dr, double dc) {
    const int64_t k_out = poly.size();
    for (int64_t e = 0; e < k_out; ++e) {
        const int64_t ea = e + 1 == k_out ? 0 : e + 1;
        const double br = poly.oy(e), bc = poly.ox(e);
        const double er = poly.oy(ea) - br, ec = poly.ox(ea) - bc;
        // s·(dr, dc) = b + t·(a − b), s > 0, t in [0, 1]
        const double det = dc * er - dr * ec;
        if (std::fabs(det) < 1e-15) continue;
        const double t = (dr * bc - dc * br) / det;
        const double s = (bc * er - br * ec) / det;
        if (s > 0.0 && t >= 0.0 && t <= 1.0) return {e, t};
    }
    return {-1, 0.0};
}

// Golden-section steps of the search below over the whole edge (a final bracket of 1 % of it:
// finer ones lower refraction errors by a tenth at half again the time of maps where many
// units meet).
inline constexpr int kEdgeSteps = 8;

// second_order for moves that mix units, whose first-order cost is only an approximation (the
// shares of their cells are interpolated between the edge's ends): φ(t) = f1(t) + κ(t) +
// `beyond(t)` (w's model less its linear interpolation), with f1(t) = `straight(t)` the
// exact line integral of the move, minimised by golden-section search over the whole edge,
// then priced with f1(t) = `bent(t).cost` there (the move may turn where it enters y's unit).  Its upwind direction is that of the move's last leg from y = (ry, cy), where
// back-tracking goes: a point of the polygon `poly`, on this edge or another.
template <class Costs, class Poly, class Beyond, class Straight, class BentMove>
EdgeMin second_order_search(const Cone<Costs>& cone, const EdgeNodes& n, const Poly& poly,
                            double ry, double cy, Beyond&& beyond, Straight&& straight,
                            BentMove&& bent) {
    const double er = n.ra - n.rb, ec = n.ca - n.cb;
    auto phi = [&](double t, double f1) {
        const double t0 = n.factor ? cone.value(n.rb + t * er, n.cb + t * ec) : 0.0;
        return f1 + t0 - ((1.0 - t) * n.tb + t * n.ta) + beyond(t);
    };
    const auto [v1, t1] = golden_min([&](double t) { return phi(t, straight(t)); }, 0.0, 1.0,
                                     kEdgeSteps);
    (void)v1;
    const double t2 = t1;
    const Bent last = bent(t2);
    EdgeMin best = causal_or({phi(t2, last.cost), t2, 0.0}, n, {kInf, -1.0});
    if (best.value < kInf && (last.r != n.rb + t2 * er || last.c != n.cb + t2 * ec)) {
        const auto [edge, t] = edge_towards(poly, last.r - ry, last.c - cy);
        if (edge >= 0) {
            best.edge = edge;
            best.t = t;
        }
    }
    return best;
}

}  // namespace anisonav::eikonal
