// Which classes occur on the map (the legend box lists only those).
#pragma once

#include <cstdint>
#include <type_traits>
#include <vector>

#include "core/views.hpp"

namespace anisonav::render {

// Marks in `seen` every class of `index`; false when a class is out of `seen`'s range.
//
// One- and two-byte classes are first marked in a table of every value the type holds, which
// nothing else can alias (marks straight into `seen` would each be a store the compiler must
// order against the next load of the index): then a class out of range is only a table entry.
template <class Index>
bool mark_present(View<const Index, 2> index, View<bool, 1> seen) {
    const int64_t k = seen.shape[0];
    if constexpr (std::is_unsigned_v<Index> && sizeof(Index) <= 2) {
        std::vector<uint8_t> marks(size_t{1} << (8 * sizeof(Index)), 0);
        uint8_t* table = marks.data();
        const int64_t cols = index.shape[1], step = index.stride[1];
        for (int64_t r = 0; r < index.shape[0]; ++r) {
            const Index* row = index.data + r * index.stride[0];
            if (step == 1) {
                // Unrolled: the loop is one load and one store per cell, its overhead no less.
#pragma GCC unroll 8
                for (int64_t c = 0; c < cols; ++c) table[row[c]] = 1;
            } else {
                for (int64_t c = 0; c < cols; ++c) table[row[c * step]] = 1;
            }
        }
        bool in_range = true;
        for (int64_t v = 0; v < static_cast<int64_t>(marks.size()); ++v) {
            if (!marks[static_cast<size_t>(v)]) continue;
            if (v < k) {
                seen[v] = true;
            } else {
                in_range = false;
            }
        }
        return in_range;
    } else {
        bool in_range = true;
        for (int64_t r = 0; r < index.shape[0]; ++r) {
            for (int64_t c = 0; c < index.shape[1]; ++c) {
                const int64_t v = static_cast<int64_t>(index(r, c));
                if (v >= 0 && v < k) {
                    seen[v] = true;
                } else {
                    in_range = false;
                }
            }
        }
        return in_range;
    }
}

}  // namespace anisonav::render
