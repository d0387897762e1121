// The stencil polygon's tables (EikonalTables on the Python side) and the field's geometry.
#pragma once

#include <cstdint>
#include <vector>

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

// The polygon's tables copied into contiguous arrays for the march (a few hundred entries,
// read in the innermost loops without the views' strides).
struct PolygonTables {
    struct Column {
        std::vector<int64_t> values;
        int64_t operator[](int64_t i) const { return values[i]; }
    };
    struct Offsets {
        std::vector<int64_t> values;  // (dcol, drow) pairs
        int64_t operator()(int64_t k, int64_t i) const { return values[2 * k + i]; }
    };
    struct Links {
        std::vector<int64_t> values;
        int64_t width = 0;
        int64_t operator()(int64_t row, int64_t s) const { return values[row * width + s]; }
    };
    struct Fractions {
        std::vector<double> values;
        double operator[](int64_t i) const { return values[i]; }
    };

    explicit PolygonTables(const Polygon& p) {
        const int64_t k_out = p.size();
        for (int64_t k = 0; k < k_out; ++k) {
            offsets.values.push_back(p.offsets(k, 0));
            offsets.values.push_back(p.offsets(k, 1));
            dx.push_back(p.ox(k));
            dy.push_back(p.oy(k));
        }
        copy(p.seg_ptr, seg_ptr);
        copy(p.seg_dcol, seg_dcol);
        copy(p.seg_drow, seg_drow);
        copy(p.tri_ptr, tri_ptr);
        copy(p.tri_dcol, tri_dcol);
        copy(p.tri_drow, tri_drow);
        for (int64_t i = 0; i < p.seg_frac.shape[0]; ++i) seg_frac.values.push_back(p.seg_frac[i]);
        seg_link.width = p.seg_link.shape[1];
        for (int64_t r = 0; r < p.seg_link.shape[0]; ++r)
            for (int64_t s = 0; s < seg_link.width; ++s) seg_link.values.push_back(p.seg_link(r, s));
        longest = p.longest_segment();
    }

    int64_t size() const { return static_cast<int64_t>(dx.size()); }
    double ox(int64_t k) const { return dx[k]; }
    double oy(int64_t k) const { return dy[k]; }
    int64_t longest_segment() const { return longest; }

    Offsets offsets;
    std::vector<double> dx, dy;
    Column seg_ptr, seg_dcol, seg_drow;
    Fractions seg_frac;
    Links seg_link;
    Column tri_ptr, tri_dcol, tri_drow;
    int64_t longest = 0;

private:
    static void copy(const View<const int64_t, 1>& from, Column& to) {
        for (int64_t i = 0; i < from.shape[0]; ++i) to.values.push_back(from[i]);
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
