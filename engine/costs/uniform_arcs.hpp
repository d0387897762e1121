// The per-cell frictions' fast path, memoised: the arcs out of a cell whose stencil box holds one
// friction cost what that friction, the row class and the offset give (ArcCost::uniform_reduced).
#pragma once

#include <cstdint>
#include <limits>
#include <type_traits>

#include "costs/arc_cost.hpp"

namespace anisonav {

// The reduced costs of the arcs out of a cell of the per-cell frictions' fast path, kept for the
// last friction and row class seen: each is a function of these and the offset alone, and the
// cells a search settles one after another mostly share them (friction maps of land-cover
// classes hold few values, smooth ones are alike nearby).  Each arc's is computed when it is
// first wanted (an arc most searches skip costs nothing), by uniform_reduced: the same bits.
template <class Cost>
class UniformArcs {
public:
    // Whether the cost policy's fast-path arcs depend on the friction and row class alone.
    static constexpr bool applies =
        Cost::Pricing::per_cell && std::is_same_v<typename Cost::Slope, NoSlope>;
    static constexpr int64_t kMaxArcs = 64;

    // Start on the arcs of a cell (row, col) of friction f in row class klass.
    void cell(double f, int64_t klass) {
        if (f == friction_ && klass == klass_) return;
        friction_ = f;
        klass_ = klass;
        known_ = 0;
    }

    template <class Potential>
    double cost(const ArcInputs& in, const Potential& potential, int64_t row, int64_t col,
                int64_t k) {
        if (k >= kMaxArcs) return Cost::uniform_reduced(in, potential, klass_, row, col, k, friction_);
        const uint64_t bit = uint64_t{1} << k;
        if (!(known_ & bit)) {
            cost_[k] = Cost::uniform_reduced(in, potential, klass_, row, col, k, friction_);
            known_ |= bit;
        }
        return cost_[k];
    }

private:
    double friction_ = std::numeric_limits<double>::quiet_NaN();
    int64_t klass_ = -1;
    uint64_t known_ = 0;
    double cost_[kMaxArcs];
};

}  // namespace anisonav
