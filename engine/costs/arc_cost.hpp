// An arc-cost variant: a rule, a pricing and a slope model, as one policy type that every
// search is instantiated over; and the one list of the variants (with_arc_cost).
//
// Adding a cost model is one policy type and one line in with_arc_cost.
#pragma once

#include <cstdint>
#include <stdexcept>

#include "costs/arc_inputs.hpp"
#include "costs/pricing.hpp"
#include "costs/rules.hpp"
#include "costs/slopes.hpp"

namespace anisonav {

inline constexpr int kSegment = 0;  // anisonav.search.choices.SEGMENT
inline constexpr int kOrigin = 1;   // anisonav.search.choices.ORIGIN

template <class RuleT, class PricingT, class SlopeT>
struct ArcCost {
    using Rule = RuleT;
    using Pricing = PricingT;
    using Slope = SlopeT;

    // The cost of an arc whose head is inside the raster (+inf: no such arc).
    static double inside(const ArcInputs& in, int64_t row, int64_t col, int64_t k) {
        const double w = Rule::template cost<Pricing, false>(in, row, col, k, nullptr);
        return Slope::finish(in, w, row, col, k);
    }

    // w − potential[class, k], clipped at 0: on reduced costs that a potential makes ≥ 0 up
    // to rounding (Dijkstra).
    template <class Potential>
    static double reduced(const ArcInputs& in, const Potential& potential, int64_t klass,
                          int64_t row, int64_t col, int64_t k) {
        return reduce(inside(in, row, col, k), potential, klass, k);
    }

    // The cost per metre of a cell whose stencil box holds one friction (per-cell frictions'
    // fast path, astar/uniform.hpp), read once for all its arcs: frictions cost the same in
    // every direction (no tensor takes the fast path).
    static double uniform_friction(const ArcInputs& in, int64_t row, int64_t col) {
        return Pricing::value(in, row, col, 0, 0, 0, 0.0, 0.0);
    }

    // reduced() of an arc out of such a cell, f its uniform_friction: the same bits, without
    // reading the box.
    template <class Potential>
    static double uniform_reduced(const ArcInputs& in, const Potential& potential, int64_t klass,
                                  int64_t row, int64_t col, int64_t k, double f) {
        const double w = Rule::uniform_cost(in, klass, k, f);
        return reduce(Slope::finish(in, w, row, col, k), potential, klass, k);
    }

    template <class Potential>
    static double reduce(double w, const Potential& potential, int64_t klass, int64_t k) {
        if (w == kInf) return w;
        w -= potential(klass, k);
        return w > 0.0 ? w : 0.0;
    }
};

namespace detail {

template <class Rule, class Pricing, class F>
decltype(auto) with_slope(int slope, F&& f) {
    switch (slope) {
        case 0: return f(ArcCost<Rule, Pricing, NoSlope>{});
        case 1: return f(ArcCost<Rule, Pricing, SlopeFinish<RWalk>>{});
        case 2: return f(ArcCost<Rule, Pricing, SlopeFinish<Tobler>>{});
        case 3: return f(ArcCost<Rule, Pricing, SlopeFinish<VerticalFactor>>{});
    }
    throw std::invalid_argument("unknown arc-slope model code");
}

template <class Rule, class F>
decltype(auto) with_pricing(const ArcInputs& in, bool per_cell, int slope, F&& f) {
    if (!per_cell) return with_slope<Rule, TablePricing>(slope, f);
    if (in.coefficients32.data != nullptr) return with_slope<Rule, FrictionPricing<float>>(slope, f);
    if (in.coefficients.shape[2] == 1) return with_slope<Rule, FrictionPricing<double>>(slope, f);
    if (!in.relax_cells) return with_slope<Rule, TensorPricing>(slope, f);
    // relaxed cells take no arc-slope model: its switchbacks are the refinement's
    if (slope != 0) throw std::invalid_argument("relaxed per-cell tensors take no arc-slope model");
    return f(ArcCost<Rule, RelaxedTensorPricing, NoSlope>{});
}

}  // namespace detail

// Call f with the ArcCost of a variant (rule, per-cell coefficients, slope model code): the
// one place the variants are listed.  Per-cell coefficients of one value per cell are
// frictions (float32 ones read as they are stored), of six tensors (by F** where relaxed).
template <class F>
decltype(auto) with_arc_cost(const ArcInputs& in, int rule, bool per_cell, int slope, F&& f) {
    if (rule == kSegment) return detail::with_pricing<SegmentRule>(in, per_cell, slope, f);
    if (rule == kOrigin) return detail::with_pricing<OriginRule>(in, per_cell, slope, f);
    throw std::invalid_argument("unknown arc-cost rule");
}

}  // namespace anisonav
