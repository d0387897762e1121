// The stencil polygon's tables (EikonalTables on the Python side) and the field's geometry.
#pragma once

#include <cstdint>

#include "core/views.hpp"

namespace anisonav::eikonal {

struct Jacobian {
    double j00, j01, j10, j11;
};

// Offsets sorted by angle, and the cells each offset's segment and each edge's triangle cross.
struct Polygon {
    View<const int64_t, 2> offsets;  // (K, 2): (dcol, drow)
    View<const int64_t, 1> seg_ptr, seg_dcol, seg_drow;
    View<const double, 1> seg_frac;
    View<const int64_t, 2> seg_link;  // (4, S)
    View<const int64_t, 1> tri_ptr, tri_dcol, tri_drow;

    int64_t size() const { return offsets.shape[0]; }
    double ox(int64_t k) const { return static_cast<double>(offsets(k, 0)); }
    double oy(int64_t k) const { return static_cast<double>(offsets(k, 1)); }
    int64_t longest_segment() const {
        int64_t longest = 0;
        for (int64_t k = 0; k < size(); ++k) {
            const int64_t n = seg_ptr[k + 1] - seg_ptr[k];
            if (n > longest) longest = n;
        }
        return longest;
    }
};

// Python's modulo for a possibly negative offset index.
inline int64_t wrap(int64_t k, int64_t k_out) {
    const int64_t m = k % k_out;
    return m < 0 ? m + k_out : m;
}

// The offsets (b, a) of edge code e >= 0: (e, e + 1), or (e - K, e - K + 2) for an edge of the
// 16-neighbour polygon inside the 32 one.
struct EdgeEnds {
    int64_t b, a;
};
inline EdgeEnds edge_ends(int64_t e, int64_t k_out) {
    if (e >= k_out) return {e - k_out, (e - k_out + 2) % k_out};
    return {e, (e + 1) % k_out};
}

// Bit of the interior byte marking a per-cell field's cell that takes the 16-neighbour polygon.
inline constexpr uint8_t kHalf = 2;

// Edge codes besides an edge index.
inline constexpr int8_t kNoEdge = -1;
inline constexpr int8_t kFromStart = -2;

}  // namespace anisonav::eikonal
