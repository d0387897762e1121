// Allocation: which start of a multi-source search each cell is nearest.  Every cell inherits
// the start of its parent in the search tree; each cell is walked up to the first cell whose
// start is known and the walk filled in: O(cells) in all.
#pragma once

#include <cstdint>
#include <vector>

#include "core/views.hpp"

namespace anisonav {

inline constexpr int32_t kUnreached = -1;

inline void allocate(const Dense<const int8_t, 1>& parent, const Dense<const int64_t, 2>& offsets,
                     int64_t cols, const Dense<const int64_t, 1>& start_nodes,
                     const Dense<int32_t, 1>& out) {
    constexpr int32_t unknown = -2;
    const int64_t n = parent.shape[0];
    for (int64_t v = 0; v < n; ++v) out[v] = unknown;
    for (int64_t i = 0; i < start_nodes.shape[0]; ++i) {
        const int64_t s = start_nodes[i];
        if (parent[s] < 0 && out[s] == unknown) out[s] = static_cast<int32_t>(i);
    }
    std::vector<int64_t> walk;
    for (int64_t v = 0; v < n; ++v) {
        if (out[v] != unknown) continue;
        walk.clear();
        int64_t x = v;
        while (out[x] == unknown && parent[x] >= 0) {
            walk.push_back(x);
            const int64_t k = parent[x];
            x = x - offsets(k, 1) * cols - offsets(k, 0);
        }
        if (out[x] == unknown) out[x] = kUnreached;  // no parent and not a start
        for (const int64_t y : walk) out[y] = out[x];
    }
}

}  // namespace anisonav
