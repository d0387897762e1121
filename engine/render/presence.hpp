// Which classes occur on the map (the legend box lists only those).
#pragma once

#include <cstdint>

#include "core/views.hpp"

namespace anisonav::render {

// Marks in `seen` every class of `index`; false when a class is out of `seen`'s range.
template <class Index>
bool mark_present(const View<const Index, 2>& index, const View<bool, 1>& seen) {
    const int64_t k = seen.shape[0];
    bool in_range = true;
    for (int64_t r = 0; r < index.shape[0]; ++r) {
        for (int64_t c = 0; c < index.shape[1]; ++c) {
            const int64_t v = static_cast<int64_t>(index(r, c));
            if (v < 0 || v >= k) {
                in_range = false;
                continue;
            }
            seen[v] = true;
        }
    }
    return in_range;
}

}  // namespace anisonav::render
