// The cost of a move from a point of the polygon to its cell, and the edge minimisation of
// moves that mix cells (or per-cell fields), for a cost policy (UnitCosts or CellCosts).
//
// A move by p_t = b + t(a − b) prices each cell its offsets' segments cross at the one
// displacement d = −J p_t, weighted by the segments' fractions interpolated in t.  Cells two
// adjacent offsets' segments share are priced once (seg_link), through a small cache:
// row 0 the popped cell's own segment (vertex_gradient), rows 3–5 the far end's costs and
// gradients (move_cost, move_end).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "eikonal/cost.hpp"
#include "eikonal/edge_solve.hpp"
#include "eikonal/tables.hpp"

namespace anisonav::eikonal {

// Relative tolerance on f' of moves that mix cells (an error of the scheme's own size).
inline constexpr double kMixedRtol = 1e-3;

struct Slope {
    double value, slope;
};

template <class Costs>
class Mover {
public:
    Mover(const Costs& costs, const PolygonTables& poly)
        : costs_(costs), poly_(poly), width_(poly.longest_segment()), cache_(6 * width_) {}

    // Where a move ends: cell (row, col), the Jacobian and potential of its row.
    struct At {
        Jacobian j;
        double lx, ly;
        int64_t row, col;
    };

    // Reduced cost of the move from y + p_t to y and its t-derivative (see module comment);
    // unit >= 0: every cell crossed is of that unit.  lk: seg_link's rows (0, or 2 for an
    // edge of the 16-neighbour polygon).
    Slope move_cost(const At& at, int64_t e, int64_t ea, int64_t unit, double t,
                    int64_t lk) {
        const Jacobian& j = at.j;
        const double bx = poly_.ox(e), by = poly_.oy(e);
        const double ex = poly_.ox(ea) - bx, ey = poly_.oy(ea) - by;
        const double px = bx + t * ex, py = by + t * ey;
        const double dx = -(j.j00 * px + j.j01 * py);
        const double dy = -(j.j10 * px + j.j11 * py);
        const double n = root(dx * dx + dy * dy);
        const double inv_n = n > 0.0 ? 1.0 / n : 0.0;
        const double gx = -(j.j00 * ex + j.j01 * ey);
        const double gy = -(j.j10 * ex + j.j11 * ey);
        double total, slope;
        if (unit >= 0) {
            const CostGrad cg = unit_row(costs_.unit_co, unit).cost(dx, dy);
            total = cg.f;
            slope = cg.gx * gx + cg.gy * gy;
        } else {
            total = 0.0;
            slope = 0.0;
            const auto& P = poly_;
            const int64_t base = P.seg_ptr[ea];
            for (int64_t s = P.seg_ptr[ea]; s < P.seg_ptr[ea + 1]; ++s) {
                const CostGrad cg = costs_.cost_at(n, inv_n, at.row + P.seg_drow[s],
                                                   at.col + P.seg_dcol[s], dx, dy);
                cache(3, s - base) = cg.f;
                cache(4, s - base) = cg.gx;
                cache(5, s - base) = cg.gy;
                total += t * P.seg_frac[s] * cg.f;
                slope += P.seg_frac[s] * (cg.f + t * (cg.gx * gx + cg.gy * gy));
            }
            for (int64_t s = P.seg_ptr[e]; s < P.seg_ptr[e + 1]; ++s) {
                const int64_t i = P.seg_link(lk + 1, s);
                CostGrad cg;
                if (i >= 0)
                    cg = {cache(3, i), cache(4, i), cache(5, i)};
                else
                    cg = costs_.cost_at(n, inv_n, at.row + P.seg_drow[s], at.col + P.seg_dcol[s],
                                        dx, dy);
                total += (1.0 - t) * P.seg_frac[s] * cg.f;
                slope += P.seg_frac[s] * (-cg.f + (1.0 - t) * (cg.gx * gx + cg.gy * gy));
            }
        }
        return {total - (at.lx * dx + at.ly * dy), slope - (at.lx * gx + at.ly * gy)};
    }

    // Reduced cost of the whole move by offset k.
    double vertex_cost(const At& at, int64_t k) const {
        const Jacobian& j = at.j;
        const double dx = -(j.j00 * poly_.ox(k) + j.j01 * poly_.oy(k));
        const double dy = -(j.j10 * poly_.ox(k) + j.j11 * poly_.oy(k));
        const double n = root(dx * dx + dy * dy);
        double total = 0.0;
        for (int64_t s = poly_.seg_ptr[k]; s < poly_.seg_ptr[k + 1]; ++s)
            total += poly_.seg_frac[s] * costs_.cost_only_at(n, at.row + poly_.seg_drow[s],
                                                             at.col + poly_.seg_dcol[s], dx, dy);
        return total - (at.lx * dx + at.ly * dy);
    }

    // (C, ∇C) of the move by offset k, unreduced; each cell's cost kept in cache row 0.
    CostGrad vertex_gradient(const At& at, int64_t k) {
        const Jacobian& j = at.j;
        const double dx = -(j.j00 * poly_.ox(k) + j.j01 * poly_.oy(k));
        const double dy = -(j.j10 * poly_.ox(k) + j.j11 * poly_.oy(k));
        const double n = root(dx * dx + dy * dy);
        const double inv_n = n > 0.0 ? 1.0 / n : 0.0;
        double total = 0.0, gx = 0.0, gy = 0.0;
        const int64_t base = poly_.seg_ptr[k];
        for (int64_t s = base; s < poly_.seg_ptr[k + 1]; ++s) {
            const CostGrad cg = costs_.cost_at(n, inv_n, at.row + poly_.seg_drow[s],
                                               at.col + poly_.seg_dcol[s], dx, dy);
            cache(0, s - base) = cg.f;
            total += poly_.seg_frac[s] * cg.f;
            gx += poly_.seg_frac[s] * cg.gx;
            gy += poly_.seg_frac[s] * cg.gy;
        }
        return {total, gx, gy};
    }

    // acc plus sign × the fraction-weighted costs of offset far's segment cells, one by one;
    // a cell the near segment shares (seg_link row `link`) takes its cost from cache row
    // `cached`.
    double far_segment_sum(double acc, double sign, int64_t link, int cached, int64_t far,
                           double n, const At& at, double dx, double dy) {
        for (int64_t s = poly_.seg_ptr[far]; s < poly_.seg_ptr[far + 1]; ++s) {
            const int64_t i = poly_.seg_link(link, s);
            const double f = i >= 0 ? cache(cached, i)
                                    : costs_.cost_only_at(n, at.row + poly_.seg_drow[s],
                                                          at.col + poly_.seg_dcol[s], dx, dy);
            acc += sign * poly_.seg_frac[s] * f;
        }
        return acc;
    }

    // move_cost at an end of the edge (t = 1 if at_a, else 0): the far segment enters the
    // slope by its costs alone.
    Slope move_end(const At& at, int64_t e, int64_t ea, bool at_a, int64_t lk) {
        const Jacobian& j = at.j;
        const double bx = poly_.ox(e), by = poly_.oy(e);
        const double ex = poly_.ox(ea) - bx, ey = poly_.oy(ea) - by;
        const double px = at_a ? bx + ex : bx, py = at_a ? by + ey : by;
        const double dx = -(j.j00 * px + j.j01 * py);
        const double dy = -(j.j10 * px + j.j11 * py);
        const double n = root(dx * dx + dy * dy);
        const double inv_n = n > 0.0 ? 1.0 / n : 0.0;
        const double gx = -(j.j00 * ex + j.j01 * ey);
        const double gy = -(j.j10 * ex + j.j11 * ey);
        const int64_t near = at_a ? ea : e, far = at_a ? e : ea;
        double total = 0.0, slope = 0.0;
        const int64_t base = poly_.seg_ptr[near];
        for (int64_t s = base; s < poly_.seg_ptr[near + 1]; ++s) {
            const CostGrad cg = costs_.cost_at(n, inv_n, at.row + poly_.seg_drow[s],
                                               at.col + poly_.seg_dcol[s], dx, dy);
            cache(3, s - base) = cg.f;
            total += poly_.seg_frac[s] * cg.f;
            const double along = cg.gx * gx + cg.gy * gy;
            slope += poly_.seg_frac[s] * (!at_a ? along - cg.f : cg.f + along);
        }
        const int64_t link = lk + (at_a ? 1 : 0);  // far is near's previous offset (at_a) or next
        slope = far_segment_sum(slope, at_a ? -1.0 : 1.0, link, 3, far, n, at, dx, dy);
        return {total - (at.lx * dx + at.ly * dy), slope - (at.lx * gx + at.ly * gy)};
    }

    // Least f(t) = u_b + t(u_a − u_b) + C(t) over the open edge, for moves that mix cells:
    // (inf, −1) when the minimum is at an end.  The popped cell is the edge's t = 0 end
    // (side 0) or its t = 1 end; vk, (gkx, gky) its own segment's cost and gradient.
    EdgeMin triangle(const At& at, int64_t e, int64_t ea, double ub, double ua, int side,
                     double vk, double gkx, double gky, int64_t lk) {
        const Jacobian& j = at.j;
        const int64_t unit = -1;
        const double du = ua - ub;
        const int64_t k = side == 0 ? e : ea, far = side == 0 ? ea : e;
        const double dx = -(j.j00 * poly_.ox(k) + j.j01 * poly_.oy(k));
        const double dy = -(j.j10 * poly_.ox(k) + j.j11 * poly_.oy(k));
        const double n = root(dx * dx + dy * dy);
        const double ex = poly_.ox(ea) - poly_.ox(e), ey = poly_.oy(ea) - poly_.oy(e);
        const double gx = -(j.j00 * ex + j.j01 * ey);
        const double gy = -(j.j10 * ex + j.j11 * ey);
        const int64_t link = lk + (side == 0 ? 0 : 1);  // far is k's next offset or its previous
        const double other = far_segment_sum(0.0, 1.0, link, 0, far, n, at, dx, dy);
        const double ck = vk - (at.lx * dx + at.ly * dy);
        const double along = gkx * gx + gky * gy - (at.lx * gx + at.ly * gy);
        double c0, s0, c1, s1, flo, fhi;
        if (side == 0) {
            c0 = ck;
            s0 = other - vk + along;
            flo = du + s0;
            if (flo >= 0.0) return {kInf, -1.0};
            const Slope end = move_end(at, e, ea, true, lk);
            c1 = end.value;
            s1 = end.slope;
            fhi = du + s1;
            if (fhi <= 0.0) return {kInf, -1.0};
        } else {
            c1 = ck;
            s1 = vk - other + along;
            fhi = du + s1;
            if (fhi <= 0.0) return {kInf, -1.0};
            const Slope end = move_end(at, e, ea, false, lk);
            c0 = end.value;
            s0 = end.slope;
            flo = du + s0;
            if (flo >= 0.0) return {kInf, -1.0};
        }
        // from the cubic through the end data, safeguarded secant steps on f' (f need not be
        // convex here)
        const Guess g = hermite_min(ub + c0, flo, ua + c1, fhi);
        double t = g.t;
        double lo = 0.0, hi = 1.0;
        double t_prev = -1.0, fp_prev = -1.0;
        double c = c0, fp = 0.0;
        const double scale = kMixedRtol * (std::fabs(s0) + std::fabs(s1) + std::fabs(du));
        auto evaluate = [&] {
            const Slope m = move_cost(at, e, ea, unit, t, lk);
            c = m.value;
            fp = du + m.slope;
        };
        bool stale = true;  // whether c and fp are not yet t's
        for (int i = 0; i < 60; ++i) {
            evaluate();
            stale = false;
            if (fp < 0.0)
                lo = t;
            else
                hi = t;
            if (hi - lo < 1e-9 || std::fabs(fp) <= scale) break;
            const double nt = next_t(t, fp, t_prev, fp_prev, g.curvature, lo, hi);
            t_prev = t;
            fp_prev = fp;
            t = nt;
            stale = true;
        }
        if (stale) evaluate();  // the value is t's own, also where the iterations ran out
        return {ub + t * du + c, t, secant_curvature(t, fp, t_prev, fp_prev, g.curvature), -1,
                false, fp};
    }

private:
    double& cache(int row, int64_t i) { return cache_[row * width_ + i]; }

    const Costs& costs_;
    const PolygonTables& poly_;
    int64_t width_;
    std::vector<double> cache_;
};

}  // namespace anisonav::eikonal
