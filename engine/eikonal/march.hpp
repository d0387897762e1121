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
#include "eikonal/prefetch.hpp"
#include "eikonal/queues.hpp"
#include "eikonal/straight.hpp"
#include "eikonal/tables.hpp"

namespace anisonav::eikonal {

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
          mover_(costs, poly_) {
        for (int64_t c = 0; c < in.jacs.shape[0]; ++c)
            jacs_.push_back({in.jacs(c, 0, 0), in.jacs(c, 0, 1), in.jacs(c, 1, 0), in.jacs(c, 1, 1)});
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
        bool have_vk = false;  // the cost and gradient of y's move by offset k, once computed
        CostGrad vk{0.0, 0.0, 0.0};
        if (fast) {
            const double w = ux + in_.vertex(klass, uy, k);
            if (w < best) {
                best = w;
                best_e = k;
                best_t = 0.0;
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
                m = weak_table(&in_.weak(klass, unit, e, 0), in_.weak.stride[3], ub, ua);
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
                m = uniform_solve(unit_row(costs_.unit_co, unit), at.j, in_.lx, in_.ly, P, e, ea,
                                  ub, ua, flo, fhi, g.t, g.curvature, kUniformRtol);
            } else {
                if (!have_vk) {
                    vk = mover_.vertex_gradient(at, k);
                    have_vk = true;
                }
                m = mover_.triangle(at, e, ea, ub, ua, side, vk.f, vk.gx, vk.gy, half ? 2 : 0);
            }
            if (m.value < best) {
                best = m.value;
                best_e = half ? e + k_out_ : e;
                best_t = m.t;
            }
        }
        if (best_e < 0) return;
        const double old = out_.dist[y];
        if (state_[y] != kUnseen && !(best < old - 1e-12 * (std::fabs(old) + 1.0)))
            return;  // no real improvement: rounding must not reopen cells forever
        out_.dist[y] = best;
        out_.edge[y] = static_cast<int8_t>(best_e);
        out_.tpar[y] = static_cast<float>(best_t);
        queue_.lower(y, best, state_[y]);
        if (state_[y] == kClosed) ++counts_.reopened;
        state_[y] = kQueued;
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
    std::vector<Jacobian> jacs_;
    bool mapped_ = false, tabulated_ = false, all_passable_ = true;
    int64_t reach_ = 0;  // the polygon's largest offset (Chebyshev)
    MarchCounts counts_;
};

}  // namespace anisonav::eikonal
