// The convex hull of points sorted by angle around an interior origin (the envelope's unit ball).
#pragma once

#include <cstdint>

namespace anisonav {

// Indices of the hull's vertices, written to stack (n + 1 entries); returns how many.
// A Graham scan started at the farthest point (certainly a vertex); collinear points dropped.
template <class Reals, class Ints>
int64_t hull_vertices(const Reals& px, const Reals& py, int64_t n, Ints&& stack) {
    int64_t start = 0;
    double best = -1.0;
    for (int64_t i = 0; i < n; ++i) {
        const double d = px[i] * px[i] + py[i] * py[i];
        if (d > best) best = d, start = i;
    }
    int64_t top = 0;
    for (int64_t step = 0; step < n + 1; ++step) {
        const int64_t i = (start + step) % n;
        while (top >= 2) {
            const int64_t a = stack[top - 2], b = stack[top - 1];
            const double cross =
                (px[b] - px[a]) * (py[i] - py[a]) - (py[b] - py[a]) * (px[i] - px[a]);
            if (cross > 0.0) break;
            --top;
        }
        stack[top] = i;
        ++top;
    }
    return top - 1;  // the last entry is the start again
}

}  // namespace anisonav
