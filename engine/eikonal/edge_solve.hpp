// Minimising an update over one edge of the polygon inside one unit: the weak closed form,
// the tangent bound, the cubic's first guess, safeguarded secant steps, the tabulated guess.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/infinity.hpp"
#include "core/views.hpp"
#include "eikonal/cost.hpp"
#include "eikonal/tables.hpp"

namespace anisonav::eikonal {

struct EdgeMin {
    double value, t;
    double curvature = 0.0;  // f''(t) where known (the last secant of f'), else 0
    int64_t edge = -1;       // the edge whose point at t gives the upwind direction, if not this one
    bool factored = false;   // order 2: whether w = u − T0 was interpolated
    double slope = 0.0;      // f'(t) left by an iterative minimisation (0: exact)
};

// Python's min / max of two floats (the first unless the second is strictly beyond it).
inline double py_min(double a, double b) { return b < a ? b : a; }
inline double py_max(double a, double b) { return b > a ? b : a; }

// The closed form of a weak unit's edge from tabulated (A, B, C, ⟨ℓ̃, e⟩, ⟨ℓ̃, b⟩, s0, s1).
inline EdgeMin weak_table(const double* wt, int64_t step, double ub, double ua) {
    const double du = ua - ub;
    // the end slopes f'(0) = du + s0, f'(1) = du + s1 decide first (no root to take)
    if (du + wt[5 * step] >= 0.0 || du + wt[6 * step] <= 0.0) return {kInf, -1.0};
    const double a2 = wt[0], b1 = wt[step], c0 = wt[2 * step], lin_e = wt[3 * step],
                 lin_b = wt[4 * step];
    const double s = -(du + lin_e);
    if (s * s >= a2) return {kInf, -1.0};
    double disc = a2 * c0 - b1 * b1;
    if (disc < 0.0) disc = 0.0;
    const double t = (-b1 + s * root(disc / (a2 - s * s))) / a2;
    if (!(0.0 < t && t < 1.0)) return {kInf, -1.0};
    const double q = a2 * t * t + 2.0 * b1 * t + c0;
    return {ub + t * (ua - ub) + root(q > 0.0 ? q : 0.0) + lin_b + t * lin_e, t};
}

// A lower bound of a convex f on [0, 1] from its end values and slopes s0 < 0 < s1.
inline double tangent_bound(double f0, double s0, double f1, double s1) {
    double t = (f1 - s1 - f0) / (s0 - s1);
    t = py_min(py_max(t, 0.0), 1.0);
    return f0 + s0 * t;
}

struct Guess {
    double t, curvature;
};

// The minimiser in (0, 1) of the cubic with values f0, f1 and slopes s0 < 0 < s1 at 0 and 1,
// and that cubic's second derivative there.
inline Guess hermite_min(double f0, double s0, double f1, double s1) {
    const double d = f1 - f0;
    const double a = 3.0 * (s0 + s1) - 6.0 * d;  // h'(t) = a t² + b t + s0
    const double b = 6.0 * d - 4.0 * s0 - 2.0 * s1;
    double t = s0 / (s0 - s1);  // the secant of the slopes (the quadratic model's)
    if (a != 0.0) {
        const double disc = b * b - 4.0 * a * s0;
        if (disc >= 0.0) {
            const double q = -0.5 * (b + (b >= 0.0 ? root(disc) : -root(disc)));
            // the root where h' rises through zero (exactly one in (0, 1))
            const double r1 = q / a;
            const double r2 = q != 0.0 ? s0 / q : -1.0;
            if (0.0 < r1 && r1 < 1.0 && 2.0 * a * r1 + b > 0.0)
                t = r1;
            else if (0.0 < r2 && r2 < 1.0)
                t = r2;
        }
    } else if (b != 0.0) {
        t = py_min(py_max(-s0 / b, 0.0), 1.0);
    }
    if (!(0.0 < t && t < 1.0)) t = 0.5;
    return {t, 2.0 * a * t + b};
}

// A safeguarded step towards f' = 0: secant on the last two iterates (Newton with the cubic's
// curvature first), bisection where it leaves the bracket (lo, hi).
inline double next_t(double t, double fp, double t_prev, double fp_prev, double curvature,
                     double lo, double hi) {
    double step;
    if (t_prev >= 0.0 && fp != fp_prev)
        step = fp * (t - t_prev) / (fp - fp_prev);
    else if (curvature > 0.0)
        step = fp / curvature;
    else
        step = 2.0 * (hi - lo);  // no model: bisect
    double nt = t - step;
    if (!(lo < nt && nt < hi)) nt = 0.5 * (lo + hi);
    return nt;
}

// f'' from the last two iterates of f' (the secant), else the model's `fallback`.
inline double secant_curvature(double t, double fp, double t_prev, double fp_prev,
                               double fallback) {
    if (t_prev >= 0.0 && t != t_prev) {
        const double c = (fp - fp_prev) / (t - t_prev);
        if (c > 0.0) return c;
    }
    return fallback;
}

// Least f(t) over an edge inside one unit given the end slopes flo < 0 < fhi, from the first
// guess t (and f'' there): f is convex, secant steps until |f'| <= rtol·(|flo| + |fhi|).
template <class Poly>
EdgeMin uniform_solve(const UnitRow& unit, const Jacobian& j, double lx, double ly,
                      const Poly& poly, int64_t e, int64_t ea, double ub, double ua, double flo,
                      double fhi, double t, double curvature, double rtol) {
    const double bx = poly.ox(e), by = poly.oy(e);
    const double ex = poly.ox(ea) - bx, ey = poly.oy(ea) - by;
    const double gx = -(j.j00 * ex + j.j01 * ey);
    const double gy = -(j.j10 * ex + j.j11 * ey);
    const double lin = lx * gx + ly * gy;
    const double du = ua - ub;
    double lo = 0.0, hi = 1.0;
    double t_prev = -1.0, fp_prev = -1.0;
    double f = 0.0, fp = 0.0;
    const double scale = rtol * (std::fabs(flo) + std::fabs(fhi));
    auto evaluate = [&] {
        const double px = bx + t * ex, py = by + t * ey;
        const CostGrad cg = unit.cost(-(j.j00 * px + j.j01 * py), -(j.j10 * px + j.j11 * py));
        f = cg.f;
        fp = du + cg.gx * gx + cg.gy * gy - lin;
    };
    bool stale = true;  // whether f and fp are not yet t's
    for (int i = 0; i < 40; ++i) {
        evaluate();
        stale = false;
        if (fp < 0.0)
            lo = t;
        else
            hi = t;
        if (std::fabs(fp) <= scale || hi - lo < 1e-12) break;
        const double nt = next_t(t, fp, t_prev, fp_prev, curvature, lo, hi);
        t_prev = t;
        fp_prev = fp;
        t = nt;
        stale = true;
    }
    // the value is t's own, also where the iterations ran out (where F** is linear along the
    // edge, f' is constant and only bisection closes in on the minimiser)
    if (stale) evaluate();
    const double px = bx + t * ex, py = by + t * ey;
    const double dx = -(j.j00 * px + j.j01 * py);
    const double dy = -(j.j10 * px + j.j11 * py);
    return {ub + t * du + f - (lx * dx + ly * dy), t,
            secant_curvature(t, fp, t_prev, fp_prev, curvature), -1, false, fp};
}

// ub + t·du + the reduced cost of the move from p_t inside one unit: an edge's f(t).
template <class Poly>
double uniform_value(const UnitRow& unit, const Jacobian& j, double lx, double ly,
                     const Poly& poly, int64_t e, int64_t ea, double ub, double du, double t) {
    const double px = poly.ox(e) + t * (poly.ox(ea) - poly.ox(e));
    const double py = poly.oy(e) + t * (poly.oy(ea) - poly.oy(e));
    const double dx = -(j.j00 * px + j.j01 * py);
    const double dy = -(j.j10 * px + j.j11 * py);
    return ub + t * du + unit.cost_only(dx, dy) - (lx * dx + ly * dy);
}

// t* and f'' there, interpolated from the table of minimisers; du inside (-s1, -s0).
inline Guess tabulated_guess(const double* row, int64_t row_step, int64_t samples, double s0,
                             double s1, double du) {
    const double x = (du + s1) / (s1 - s0) * static_cast<double>(samples - 1);
    const int64_t i = std::min<int64_t>(std::max<int64_t>(static_cast<int64_t>(x), 0), samples - 2);
    const double w = x - static_cast<double>(i);
    const double ti = row[i * row_step], tj = row[(i + 1) * row_step];
    const double drop = ti - tj;  // t* falls as δ rises: dt*/dδ = −1/f''(t*)
    return {(1.0 - w) * ti + w * tj,
            drop > 0.0 ? (s1 - s0) / static_cast<double>(samples - 1) / drop : 0.0};
}

// Per (row class, unit, edge), the minimiser t* of a move inside one unit at `samples`
// equidistant differences δ = u_a − u_b of the edge's end values (only `units` are filled).
inline void edge_minimisers(const View<const double, 2>& unit_co, const View<const double, 3>& jacs,
                            double lx, double ly, const Polygon& poly,
                            const View<const double, 3>& vertex, const View<const double, 4>& weak,
                            const View<const bool, 1>& units, const View<double, 4>& out) {
    const int64_t n_class = vertex.shape[0], n_units = vertex.shape[1], k_out = vertex.shape[2];
    const int64_t samples = out.shape[3];
    for (int64_t klass = 0; klass < n_class; ++klass) {
        const Jacobian j{jacs(klass, 0, 0), jacs(klass, 0, 1), jacs(klass, 1, 0), jacs(klass, 1, 1)};
        for (int64_t u = 0; u < n_units; ++u) {
            if (!units[u]) continue;
            const UnitRow row = unit_row(unit_co, u);
            for (int64_t e = 0; e < k_out; ++e) {
                const int64_t ea = (e + 1) % k_out;
                const double s0 = weak(klass, u, e, 5), s1 = weak(klass, u, e, 6);
                out(klass, u, e, 0) = 1.0;
                if (!(s0 < s1)) continue;
                for (int64_t i = 1; i < samples - 1; ++i) {
                    const double du = -s1 + (s1 - s0) * static_cast<double>(i) /
                                                static_cast<double>(samples - 1);
                    const double flo = du + s0, fhi = du + s1;
                    const Guess g = hermite_min(vertex(klass, u, e), flo,
                                                du + vertex(klass, u, ea), fhi);
                    out(klass, u, e, i) = uniform_solve(row, j, lx, ly, poly, e, ea, 0.0, du, flo,
                                                        fhi, g.t, g.curvature, 1e-13)
                                              .t;
                }
            }
        }
    }
}

}  // namespace anisonav::eikonal
