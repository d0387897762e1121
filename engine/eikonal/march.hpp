// The semi-Lagrangian march: from the exact source patch, pop the least cell and update each
// cell whose polygon has it as a vertex, over the vertex and the two edges at it.
//
// Written once for a cost policy (per-unit or per-cell coefficients) and a queue (heap or
// bucket ring).  Per-unit cells far from any other unit take their costs from per-unit tables
// (the vertex costs, the weak closed forms, the tabulated minimisers); other moves are priced
// cell by cell (moves.hpp).  With `reopen` (a stencil not causal for the metric) closed cells
// are re-examined and reopened when an update lowers them.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <vector>

#include "core/views.hpp"
#include "eikonal/cost.hpp"
#include "eikonal/edge_solve.hpp"
#include "eikonal/moves.hpp"
#include "eikonal/order2.hpp"
#include "eikonal/prefetch.hpp"
#include "eikonal/queues.hpp"
#include "eikonal/straight.hpp"
#include "eikonal/tables.hpp"

namespace anisonav::eikonal {

// Units whose costs differ by more than this share: the kink of u across their boundary is
// too strong to interpolate across without a model of it (order 2).
inline constexpr double kUnlike = 0.1;

// Relative tolerance on f' of a strong unit's edge minimum (values change by ~1e-11).
inline constexpr double kUniformRtol = 1e-5;

struct MarchInputs {
    View<const bool, 1> passable;
    View<const int32_t, 1> row_class;
    View<const double, 3> jacs;
    double lx = 0.0, ly = 0.0;
    Polygon poly;
    View<const uint8_t, 2> interior;  // 1×1: no map
    View<const double, 3> vertex;     // (C, U, K)
    View<const double, 4> weak;       // (C, U, K, 7)
    View<const double, 4> guess;      // (C, U, K, S), S = 1: no table
    bool reopen = false;
    double width = 0.0;
    int64_t ring = 0;
    int64_t start = 0;
    double radius = 0.0;
    View<const int64_t, 1> goals;
    int order = 1;  // 2: the second-order update (order2.hpp)
};

struct MarchOutputs {
    View<double, 1> dist;
    View<int8_t, 1> edge;
    View<float, 1> tpar;
};

struct MarchCounts {
    int64_t popped = 0, reopened = 0;
};

template <class Costs, class Queue>
class March {
public:
    March(const Costs& costs, const MarchInputs& in, const MarchOutputs& out)
        : costs_(costs),
          in_(in),
          out_(out),
          rows_(costs.units.rows),
          cols_(costs.units.cols),
          poly_(in.poly),
          k_out_(poly_.size()),
          queue_(rows_ * cols_, in.width, in.ring),
          state_(static_cast<size_t>(rows_ * cols_), kUnseen),
          mover_(costs, poly_),
          cone_{costs, in.start / costs.units.cols, in.start % costs.units.cols,
                {in.jacs(in.row_class[in.start / costs.units.cols], 0, 0),
                 in.jacs(in.row_class[in.start / costs.units.cols], 0, 1),
                 in.jacs(in.row_class[in.start / costs.units.cols], 1, 0),
                 in.jacs(in.row_class[in.start / costs.units.cols], 1, 1)}} {
        for (int64_t c = 0; c < in.jacs.shape[0]; ++c)
            jacs_.push_back({in.jacs(c, 0, 0), in.jacs(c, 0, 1), in.jacs(c, 1, 0), in.jacs(c, 1, 1)});
        second_ = in.order == 2;
        if (second_) factored_.assign(static_cast<size_t>(rows_ * cols_), 0);
        mapped_ = in.interior.shape[0] == rows_ && in.interior.shape[1] == cols_;
        tabulated_ = in.guess.shape[3] > 1;
        for (int64_t k = 0; k < k_out_; ++k)
            reach_ = std::max({reach_, std::abs(poly_.offsets(k, 0)), std::abs(poly_.offsets(k, 1))});
        all_passable_ = true;
        for (int64_t r = 0; r < rows_ && all_passable_; ++r)
            for (int64_t c = 0; c < cols_; ++c)
                if (!in.passable[costs.units(r, c)]) {
                    all_passable_ = false;
                    break;
                }
    }

    MarchCounts run() {
        seed_source_patch();
        int64_t remaining = in_.reopen ? 0 : in_.goals.shape[0];
        while (!queue_.empty()) {
            const int64_t x = queue_.pop();
            state_[x] = kClosed;
            ++counts_.popped;
            if (remaining > 0) {
                for (int64_t g = 0; g < in_.goals.shape[0]; ++g)
                    if (in_.goals[g] == x) --remaining;
                if (remaining == 0) break;
            }
            update_neighbours(x);
        }
        return counts_;
    }

private:
    // Cells within the radius of the start take the exact cost of the straight segment.
    void seed_source_patch() {
        const int64_t start = in_.start;
        const int64_t r0 = start / cols_, c0 = start % cols_;
        const Jacobian& jac0 = jacs_[in_.row_class[r0]];
        const double radius = in_.radius;
        const auto rad = static_cast<int64_t>(std::floor(radius));
        for (int64_t r = std::max<int64_t>(0, r0 - rad); r < std::min(rows_, r0 + rad + 1); ++r) {
            for (int64_t c = std::max<int64_t>(0, c0 - rad); c < std::min(cols_, c0 + rad + 1); ++c) {
                const int64_t d2 = (r - r0) * (r - r0) + (c - c0) * (c - c0);
                if (static_cast<double>(d2) > radius * radius ||
                    !in_.passable[costs_.units(r, c)])
                    continue;
                const int64_t v = r * cols_ + c;
                const double value = v == start ? 0.0
                                                : straight_cost(costs_, in_.passable, jac0, in_.lx,
                                                                in_.ly, r0, c0, r, c);
                if (value < kInf) {
                    out_.dist[v] = value;
                    out_.edge[v] = v == start ? kNoEdge : kFromStart;
                    if (second_) factored_[v] = 1;
                    state_[v] = kQueued;
                    queue_.insert(v, value);
                }
            }
        }
    }

    bool closed_at(int64_t row, int64_t col, int64_t k) const {
        const int64_t r = row + poly_.offsets(k, 1);
        const int64_t c = col + poly_.offsets(k, 0);
        return 0 <= r && r < rows_ && 0 <= c && c < cols_ && state_[r * cols_ + c] == kClosed;
    }

    using Column = PolygonTables::Column;
    bool cells_passable(const Column& ptr, const Column& dcol, const Column& drow, int64_t k,
                        int64_t row, int64_t col) const {
        for (int64_t s = ptr[k]; s < ptr[k + 1]; ++s)
            if (!in_.passable[costs_.units(row + drow[s], col + dcol[s])]) return false;
        return true;
    }

    // The unit of every cell the segments of offsets ka and kb cross, or −1 if they differ.
    int64_t uniform_unit(int64_t ka, int64_t kb, int64_t row, int64_t col) const {
        if constexpr (Costs::per_cell) {
            return -1;
        } else {
            const PolygonTables& P = poly_;
            const int64_t first = costs_.units(row, col);
            for (int64_t s = P.seg_ptr[ka]; s < P.seg_ptr[ka + 1]; ++s)
                if (costs_.units(row + P.seg_drow[s], col + P.seg_dcol[s]) != first) return -1;
            if (kb != ka)
                for (int64_t s = P.seg_ptr[kb]; s < P.seg_ptr[kb + 1]; ++s)
                    if (costs_.units(row + P.seg_drow[s], col + P.seg_dcol[s]) != first) return -1;
            return first;
        }
    }

    // The rows within the polygon's reach of (rx, cx): the cells its updates price and read.
    void prefetch_around(int64_t rx, int64_t cx) const {
        const int64_t c0 = std::max<int64_t>(0, cx - reach_);
        const int64_t c1 = std::min(cols_ - 1, cx + reach_);
        const int64_t r1 = std::min(rows_ - 1, rx + reach_);
        for (int64_t r = std::max<int64_t>(0, rx - reach_); r <= r1; ++r) {
            const auto [begin, end] = costs_.row_span(r, c0, c1);
            prefetch_span(begin, end);
            prefetch_cells(&out_.dist[r * cols_], c0, c1);
            prefetch_cells(state_.data() + r * cols_, c0, c1);
            if (mapped_) prefetch_span(&in_.interior(r, c0), &in_.interior(r, c1) + 1);
        }
    }

    void update_neighbours(int64_t x) {
        const double ux = out_.dist[x];
        const int64_t rx = x / cols_, cx = x % cols_;
        prefetch_around(rx, cx);
        for (int64_t k = 0; k < k_out_; ++k) {
            const int64_t ry = rx - poly_.offsets(k, 1);
            const int64_t cy = cx - poly_.offsets(k, 0);
            if (ry < 0 || ry >= rows_ || cy < 0 || cy >= cols_) continue;
            update(ux, k, ry, cy);
        }
    }

    // The best update of y = (ry, cy) through its vertex k (the popped cell x) and the two
    // edges at it.
    void update(double ux, int64_t k, int64_t ry, int64_t cy) {
        const PolygonTables& P = poly_;
        const int64_t y = ry * cols_ + cy;
        // y's polygon: the 16-neighbour one (its offsets are the odd ones) or the 32 one
        const uint8_t mark = mapped_ ? in_.interior(ry, cy) : 0;
        const bool half = Costs::per_cell && (mark & kHalf) != 0;
        if (half && k % 2 == 0) return;
        const int64_t step = half ? 2 : 1;
        const bool inner = mark != 0;  // half cells are clear, too
        const bool fast = inner && !Costs::per_cell;
        const bool clear = all_passable_ || inner;  // no move from y can meet an impassable cell
        if (state_[y] == kClosed && !in_.reopen) return;
        const int64_t uy = costs_.units(ry, cy);
        if (!in_.passable[uy]) return;
        const int64_t klass = in_.row_class[ry];
        const typename Mover<Costs>::At at{jacs_[klass], in_.lx, in_.ly, ry, cy};
        double best = out_.dist[y];
        int64_t best_e = -1;
        double best_t = 0.0;
        bool best_factored = false;
        bool have_vk = false;  // the cost and gradient of y's move by offset k, once computed
        CostGrad vk{0.0, 0.0, 0.0};
        if (fast) {
            const double w = ux + in_.vertex(klass, uy, k);
            if (w < best) {
                best = w;
                best_e = k;
                best_t = 0.0;
                best_factored = second_ && factored_of(k, ry, cy);
            }
        } else if (clear || cells_passable(P.seg_ptr, P.seg_dcol, P.seg_drow, k, ry, cy)) {
            const int64_t unit = uniform_unit(k, k, ry, cy);
            double c;
            if (unit >= 0) {
                c = in_.vertex(klass, unit, k);
            } else if (Costs::per_cell && (closed_at(ry, cy, wrap(k + step, k_out_)) ||
                                           closed_at(ry, cy, wrap(k - step, k_out_)))) {
                // an edge at k will want this move's cost and gradient: one pricing for both
                vk = mover_.vertex_gradient(at, k);
                have_vk = true;
                const Jacobian& j = at.j;
                c = vk.f + in_.lx * (j.j00 * P.ox(k) + j.j01 * P.oy(k)) +
                    in_.ly * (j.j10 * P.ox(k) + j.j11 * P.oy(k));
            } else {
                c = mover_.vertex_cost(at, k);
            }
            if (ux + c < best) {
                best = ux + c;
                best_e = k;
                best_t = 0.0;
                best_factored = second_ && factored_of(k, ry, cy);
            }
        }
        for (int side = 0; side < 2; ++side) {
            // side 0: x is the edge's t = 0 end (edge k); side 1: its t = 1 end (edge k − step)
            int64_t e, ea, other;
            if (side == 0) {
                e = k;
                ea = k + step;
                if (ea >= k_out_) ea -= k_out_;
                other = ea;
            } else {
                ea = k;
                e = k - step;
                if (e < 0) e += k_out_;
                other = e;
            }
            const int64_t rz = ry + P.offsets(other, 1);
            const int64_t cz = cy + P.offsets(other, 0);
            if (rz < 0 || rz >= rows_ || cz < 0 || cz >= cols_) continue;
            const int64_t z = rz * cols_ + cz;
            if (state_[z] != kClosed || py_min(ux, out_.dist[z]) >= best) continue;
            const double ub = side == 0 ? ux : out_.dist[z];
            const double ua = side == 0 ? out_.dist[z] : ux;
            int64_t unit = uy;
            if (!fast) {
                if (!clear && !(cells_passable(P.tri_ptr, P.tri_dcol, P.tri_drow, e, ry, cy) &&
                                cells_passable(P.seg_ptr, P.seg_dcol, P.seg_drow, other, ry, cy)))
                    continue;
                unit = uniform_unit(e, ea, ry, cy);
            }
            EdgeMin m;
            if (unit >= 0 && !std::isnan(in_.weak(klass, unit, e, 0))) {
                const double* wt = &in_.weak(klass, unit, e, 0);
                const int64_t ws = in_.weak.stride[3];
                m = weak_table(wt, ws, ub, ua);
                if (second_ && m.value < kInf) {
                    const double a2 = wt[0], b1 = wt[ws], c0 = wt[2 * ws];
                    auto root_q = [&](double t) {
                        const double q = a2 * t * t + 2.0 * b1 * t + c0;
                        return root(q > 0.0 ? q : 0.0);
                    };
                    const double r = root_q(m.t);
                    m.curvature = r > 0.0 ? py_max(a2 * c0 - b1 * b1, 0.0) / (r * r * r) : 0.0;
                    m = refine(m, e, ea, ry, cy, uy, ub, ua, [&](double t) {
                        return ub + t * (ua - ub) + root_q(t) + wt[4 * ws] + t * wt[3 * ws];
                    });
                }
            } else if (unit >= 0) {
                const double flo = ua - ub + in_.weak(klass, unit, e, 5);
                const double fhi = ua - ub + in_.weak(klass, unit, e, 6);
                if (flo >= 0.0 || fhi <= 0.0) continue;
                if (tangent_bound(ub + in_.vertex(klass, unit, e), flo,
                                  ua + in_.vertex(klass, unit, ea), fhi) >= best)
                    continue;  // no point of the edge can beat the best update so far
                Guess g;
                if (tabulated_)
                    g = tabulated_guess(&in_.guess(klass, unit, e, 0), in_.guess.stride[3],
                                        in_.guess.shape[3], in_.weak(klass, unit, e, 5),
                                        in_.weak(klass, unit, e, 6), ua - ub);
                else
                    g = hermite_min(ub + in_.vertex(klass, unit, e), flo,
                                    ua + in_.vertex(klass, unit, ea), fhi);
                const UnitRow row = unit_row(costs_.unit_co, unit);
                m = uniform_solve(row, at.j, in_.lx, in_.ly, P, e, ea, ub, ua, flo, fhi, g.t,
                                  g.curvature, kUniformRtol);
                if (second_)
                    m = refine(m, e, ea, ry, cy, uy, ub, ua, [&](double t) {
                        return uniform_value(row, at.j, in_.lx, in_.ly, P, e, ea, ub, ua - ub, t);
                    });
            } else if (!Costs::per_cell && second_) {
                // units meet: the move's exact line integral (the interpolated shares of its
                // cells err by a share of the cost difference), then turning once where it
                // enters y's unit, searched over the whole edge.  Its value is never below
                // either end (second_order_search keeps it causal): an edge whose higher end
                // is no better than the best so far cannot win.
                if (py_max(ub, ua) >= best) continue;
                auto from = [&](double t) {
                    return std::pair{static_cast<double>(ry) + P.oy(e) + t * (P.oy(ea) - P.oy(e)),
                                     static_cast<double>(cy) + P.ox(e) + t * (P.ox(ea) - P.ox(e))};
                };
                const double du = ua - ub;
                const EdgeNodes n = nodes(e, ea, ry, cy, uy, ub, ua);
                const Kink kink = kink_of(n);
                // ends of two units of unlike costs, no model of the kink between and y in the
                // cheaper: no interpolation across it (it undercuts that concave kink), the
                // vertices alone
                if (kink.straddles && !kink.across && undercuts(kink, at.j, e, uy)) continue;
                m = second_order_search(
                    cone_, n, P, static_cast<double>(ry), static_cast<double>(cy),
                    [&](double t) {
                        // across a boundary u kinks: the two sides' lines, not the chord
                        if (!kink.across) return 0.0;
                        const double linear = (1.0 - t) * kink.wb + t * kink.wa;
                        return (t < kink.cross ? kink.wb + t * kink.slope_b
                                               : kink.wa + (t - 1.0) * kink.slope_a) - linear;
                    },
                    [&](double t) {
                        const auto [r0, c0] = from(t);
                        return ub + t * du +
                               segment_cost(costs_, in_.passable, at.j, in_.lx, in_.ly, r0, c0,
                                            static_cast<double>(ry), static_cast<double>(cy),
                                            cuts_);
                    },
                    [&](double t) {
                        const auto [r0, c0] = from(t);
                        Bent b = bent_cost(costs_, in_.passable, at.j, in_.lx, in_.ly, r0, c0,
                                           ry, cy, cuts_);
                        b.cost += ub + t * du;
                        return b;
                    });
            } else {
                if (!have_vk) {
                    vk = mover_.vertex_gradient(at, k);
                    have_vk = true;
                }
                const int64_t lk = half ? 2 : 0;
                m = mover_.triangle(at, e, ea, ub, ua, side, vk.f, vk.gx, vk.gy, lk);
                if (second_)
                    m = refine(m, e, ea, ry, cy, uy, ub, ua, [&](double t) {
                        return ub + t * (ua - ub) + mover_.move_cost(at, e, ea, -1, t, lk).value;
                    });
            }
            if (m.value < best) {
                best = m.value;
                best_e = m.edge >= 0 ? m.edge : half ? e + k_out_ : e;
                best_t = m.t;
                best_factored = m.factored;
            }
        }
        if (best_e < 0) return;
        const double old = out_.dist[y];
        if (state_[y] != kUnseen && !(best < old - 1e-12 * (std::fabs(old) + 1.0)))
            return;  // no real improvement: rounding must not reopen cells forever
        out_.dist[y] = best;
        out_.edge[y] = static_cast<int8_t>(best_e);
        out_.tpar[y] = static_cast<float>(best_t);
        if (second_) factored_[y] = best_factored ? 1 : 0;
        queue_.lower(y, best, state_[y]);
        if (state_[y] == kClosed) ++counts_.reopened;
        state_[y] = kQueued;
    }

    // Whether y's vertex k (a move from a cell centre) is a factored cell.
    bool factored_of(int64_t k, int64_t ry, int64_t cy) const {
        return factored_[(ry + poly_.offsets(k, 1)) * cols_ + cy + poly_.offsets(k, 0)] != 0;
    }

    // Whether (row, col) is a final cell of unit `unit` (the third node of a quadratic).
    bool closed_node(int64_t row, int64_t col, int64_t unit) const {
        return 0 <= row && row < rows_ && 0 <= col && col < cols_ &&
               state_[row * cols_ + col] == kClosed && costs_.units(row, col) == unit;
    }

    // w = u − T0 at a final cell.
    double factored(int64_t row, int64_t col) const {
        return out_.dist[row * cols_ + col] -
               cone_.value(static_cast<double>(row), static_cast<double>(col));
    }

    // The nodes of edge (e, ea) at y = (ry, cy) of unit uy for the second-order update: a
    // third node beyond the edge's lower end, else beyond the other, else none; whether the
    // start's cone is factored out.  Both ends, the third node and every cell between must be
    // of y's unit for a second difference.
    EdgeNodes nodes(int64_t e, int64_t ea, int64_t ry, int64_t cy, int64_t uy, double ub,
                    double ua) const {
        const PolygonTables& P = poly_;
        const int64_t rb = ry + P.offsets(e, 1), cb = cy + P.offsets(e, 0);
        const int64_t ra = ry + P.offsets(ea, 1), ca = cy + P.offsets(ea, 0);
        EdgeNodes n{static_cast<double>(rb), static_cast<double>(cb), static_cast<double>(ra),
                    static_cast<double>(ca), ub, ua, 0.0, 0.0, 0.0, false};
        if (costs_.units(rb, cb) != uy || costs_.units(ra, ca) != uy) return n;
        const int64_t rm = 2 * rb - ra, cm = 2 * cb - ca;  // t = −1
        const int64_t rp = 2 * ra - rb, cp = 2 * ca - cb;  // t = 2
        if (!same_unit_between(rb, cb, ra, ca, uy)) return n;
        bool below = closed_node(rm, cm, uy) && same_unit_between(rb, cb, rm, cm, uy);
        bool above = closed_node(rp, cp, uy) && same_unit_between(ra, ca, rp, cp, uy);
        if (!below && !above) {  // no second difference: factored where both ends were
            if (factored_[rb * cols_ + cb] && factored_[ra * cols_ + ca]) {
                n.tb = cone_.value(n.rb, n.cb);
                n.ta = cone_.value(n.ra, n.ca);
                n.factor = true;
            }
            return n;
        }
        if (below && above) {  // the node beyond the lower end
            if (ub <= ua)
                above = false;
            else
                below = false;
        }
        // the second differences of u and of w = u − T0 (each the minmod of the two stencils
        // where both nodes are final: an odd-even ripple, whose second differences alternate
        // in sign, is not fed back); the smoother of u and w is interpolated (T0 is the answer
        // near the start, not where other units or gains shape u)
        const double tb = cone_.value(n.rb, n.cb), ta = cone_.value(n.ra, n.ca);
        const double wb = ub - tb, wa = ua - ta;
        double plain = 0.0, cone = 0.0;
        if (below) {
            const double um = out_.dist[rm * cols_ + cm];
            const double tm = cone_.value(static_cast<double>(rm), static_cast<double>(cm));
            plain = um - 2.0 * ub + ua;
            cone = (um - tm) - 2.0 * wb + wa;
        }
        if (above) {
            const double up = out_.dist[rp * cols_ + cp];
            const double tp = cone_.value(static_cast<double>(rp), static_cast<double>(cp));
            const double plain_a = ub - 2.0 * ua + up, cone_a = wb - 2.0 * wa + (up - tp);
            plain = below ? minmod(plain, plain_a) : plain_a;
            cone = below ? minmod(cone, cone_a) : cone_a;
        }
        // factored where w is the smoother, or explains half of the cone's own curvature
        // (along a line through the start both are straight: rounding must not decide)
        const double own = std::fabs(plain - cone);  // the cone's second difference
        const double noise = 1e-9 * (std::fabs(ub) + std::fabs(ua));
        if (std::fabs(cone) <= py_max(std::fabs(plain), 0.5 * own) + noise) {
            n.tb = tb;
            n.ta = ta;
            n.sigma = cone;
            n.factor = true;
        } else {
            n.sigma = plain;
        }
        return n;
    }

    // An edge whose ends lie in different units: u kinks where it crosses their boundary, so
    // each side is modelled by its own line (through its end and the node beyond it, final and
    // of its unit), not by the chord across the kink.
    struct Kink {
        bool straddles = false, across = false;  // ends of two units; the model holds
        int64_t unit_b = -1, unit_a = -1;
        double wb = 0.0, wa = 0.0, slope_b = 0.0, slope_a = 0.0;  // slopes in t
        double cross = 0.0;  // where the two sides' lines meet
    };
    Kink kink_of(const EdgeNodes& n) const {
        Kink k;
        const auto rb = static_cast<int64_t>(n.rb), cb = static_cast<int64_t>(n.cb);
        const auto ra = static_cast<int64_t>(n.ra), ca = static_cast<int64_t>(n.ca);
        k.unit_b = costs_.units(rb, cb);
        k.unit_a = costs_.units(ra, ca);
        if (k.unit_b == k.unit_a) return k;
        k.straddles = true;
        // each side's line from its end and the node beyond (every cell between of the end's
        // unit); they must cross on the edge, else the model does not hold (thin features)
        const int64_t rm = 2 * rb - ra, cm = 2 * cb - ca, rp = 2 * ra - rb, cp = 2 * ca - cb;
        if (!closed_node(rm, cm, k.unit_b) || !same_unit_between(rb, cb, rm, cm, k.unit_b) ||
            !closed_node(rp, cp, k.unit_a) || !same_unit_between(ra, ca, rp, cp, k.unit_a))
            return k;
        k.wb = n.ub;
        k.wa = n.ua;
        k.slope_b = k.wb - out_.dist[rm * cols_ + cm];
        k.slope_a = out_.dist[rp * cols_ + cp] - k.wa;
        if (k.slope_b == k.slope_a) return k;
        k.cross = (k.wa - k.slope_a - k.wb) / (k.slope_b - k.slope_a);  // left(t) = right(t)
        k.across = 0.0 < k.cross && k.cross < 1.0;
        return k;
    }

    // Whether the chord of a straddling edge may undercut u: its two units differ in cost by
    // more than kUnlike along its first offset and y's unit (uy) is not the dearer.  Where a
    // move passes into dearer ground u's slope grows across the boundary (its kink is convex:
    // the chord lies above it, as on the rest of the edge); into cheaper ground it falls, and
    // the chord lies below.
    bool undercuts(const Kink& k, const Jacobian& j, int64_t e, int64_t uy) const {
        const double dx = -(j.j00 * poly_.ox(e) + j.j01 * poly_.oy(e));
        const double dy = -(j.j10 * poly_.ox(e) + j.j11 * poly_.oy(e));
        const double fb = unit_row(costs_.unit_co, k.unit_b).cost_only(dx, dy);
        const double fa = unit_row(costs_.unit_co, k.unit_a).cost_only(dx, dy);
        if (!(std::fabs(fb - fa) > kUnlike * py_max(std::fabs(fb), std::fabs(fa)))) return false;
        const int64_t dearer = fb > fa ? k.unit_b : k.unit_a;
        return uy != dearer;
    }

    // Whether the cells a quarter, half and three quarters of the way between two cells are of
    // `unit` (no thin feature of another unit between them).
    bool same_unit_between(int64_t r0, int64_t c0, int64_t r1, int64_t c1, int64_t unit) const {
        for (const double f : {0.25, 0.5, 0.75}) {
            const double r = static_cast<double>(r0) + f * static_cast<double>(r1 - r0);
            const double c = static_cast<double>(c0) + f * static_cast<double>(c1 - c0);
            if (costs_.units(static_cast<int64_t>(std::floor(r + 0.5)),
                             static_cast<int64_t>(std::floor(c + 0.5))) != unit)
                return false;
        }
        return true;
    }

    // The second-order update of edge (e, ea) from its first-order minimum m (order2.hpp).
    template <class ValueAt>
    EdgeMin refine(const EdgeMin& m, int64_t e, int64_t ea, int64_t ry, int64_t cy, int64_t uy,
                   double ub, double ua, ValueAt&& value_at) const {
        if (!(m.value < kInf) || !(0.0 < m.t && m.t < 1.0)) return m;
        return second_order(cone_, nodes(e, ea, ry, cy, uy, ub, ua), m, value_at);
    }

    const Costs& costs_;
    const MarchInputs& in_;
    const MarchOutputs& out_;
    int64_t rows_, cols_;
    PolygonTables poly_;
    int64_t k_out_;
    Queue queue_;
    std::vector<uint8_t> state_;
    Mover<Costs> mover_;
    Cone<Costs> cone_;
    bool second_ = false;
    std::vector<double> cuts_;  // segment_cost's scratch
    std::vector<uint8_t> factored_;  // order 2: whether a cell's update interpolated w, not u
    std::vector<Jacobian> jacs_;
    bool mapped_ = false, tabulated_ = false, all_passable_ = true;
    int64_t reach_ = 0;  // the polygon's largest offset (Chebyshev)
    MarchCounts counts_;
};

}  // namespace anisonav::eikonal
