// What one search is asked: its starts and goals, the potential its arcs are reduced by, the
// A* heuristic's scale, a cap on keys, and where its distances and parents go.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/views.hpp"

namespace anisonav {

struct SearchRequest {
    Dense<const double, 2> potential;  // (row classes, K) ⟨ℓ, g_k⟩ taken off every arc
    Dense<const double, 2> lower;      // (row classes, K) a lower bound of each reduced arc
    Dense<const int64_t, 1> starts;    // start cells, each seeded with its reduced cost
    Dense<const double, 1> seeds;
    Dense<const int64_t, 1> goals;     // none: the whole reachable field
    double hscale = 0.0;              // the heuristic's cost per metre (0: plain Dijkstra)
    Dense<const double, 2> jac;        // the ground Jacobian of a (col, row) step
    Dense<double, 1> dist;             // reduced distances, in: +inf (or a bound)
    Dense<int8_t, 1> parent;           // the arriving offset of each cell (-1: none)
    double limit = std::numeric_limits<double>::infinity();  // keys beyond are not settled
    // The fast path (astar/uniform.hpp): one bit per cell whose every arc lies inside its
    // unit and the raster, and those arcs' reduced costs per (row class, unit, offset),
    // computed as the rule computes them (the same bits); empty: no fast path.
    View<const uint8_t, 1> uniform;
    View<const double, 3> uniform_cost;

    bool fast(int64_t cells) const { return uniform.shape[0] == ((cells + 7) >> 3); }
    bool inside_one_unit(int64_t v) const { return ((uniform[v >> 3] >> (v & 7)) & 1) == 1; }
};

// The goals of a search and its admissible heuristic h(v) = hscale · min_goal |X_goal − X_v|.
class Goals {
public:
    Goals(const SearchRequest& q, int64_t cols)
        : goals_(q.goals), jac_(q.jac), hscale_(q.hscale), cols_(cols),
          remaining_(q.goals.shape[0]) {
        for (int64_t g = 0; g < goals_.shape[0]; ++g) {
            const int64_t gc = goals_[g] % cols, gr = goals_[g] / cols;
            x_.push_back(jac_(0, 0) * gc + jac_(0, 1) * gr);
            y_.push_back(jac_(1, 0) * gc + jac_(1, 1) * gr);
        }
    }

    double heuristic(int64_t v) const {
        if (hscale_ <= 0.0) return 0.0;
        const int64_t col = v % cols_, row = v / cols_;
        const double x = jac_(0, 0) * col + jac_(0, 1) * row;
        const double y = jac_(1, 0) * col + jac_(1, 1) * row;
        double best = std::numeric_limits<double>::infinity();
        for (size_t g = 0; g < x_.size(); ++g) {
            const double dx = x_[g] - x, dy = y_[g] - y;
            const double d = std::sqrt(dx * dx + dy * dy);
            if (d < best) best = d;
        }
        return hscale_ * best;
    }

    // Whether every goal is settled once u is (each cell settles once: counting is exact).
    bool all_settled_with(int64_t u) {
        if (remaining_ <= 0) return false;  // no goals: the whole field
        for (int64_t g = 0; g < goals_.shape[0]; ++g)
            if (goals_[g] == u) --remaining_;
        return remaining_ == 0;
    }

private:
    Dense<const int64_t, 1> goals_;
    Dense<const double, 2> jac_;
    double hscale_;
    int64_t cols_;
    int64_t remaining_;
    std::vector<double> x_, y_;
};

}  // namespace anisonav
