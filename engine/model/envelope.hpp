// The gaps of a strong unit's lower convex envelope F** in its own frame (anisonav/model/
// envelope.py says what they mean): F(ψ) = s(c + r·cos ψ) sampled at ψ_k = k·2π/N, the envelope's
// unit ball the convex hull of the points u(ψ_k)/G(ψ_k) with G = F − t·cos ψ > 0 for the unit's
// best potential (t, 0) on its axis. Every sample is taken: in compiled code the full scan costs
// a few milliseconds, so no sparser pass is needed to find the contacts.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <optional>
#include <vector>

#include "model/hull.hpp"

namespace anisonav {

struct EnvelopeGap {
    double first, second;           // contact angles, first < second < first + π
    double cost_first, cost_second;  // F along each leg
    double saving;                   // the largest F − F** inside the gap
};

// s(c + r·cos ψ), given cos ψ.
inline double strong_cost(double c, double r, double cos_psi) {
    const double x = c + r * cos_psi;
    return x > 0.0 ? std::sqrt(x) : x < 0.0 ? -std::sqrt(-x) : 0.0;
}

// F, cos ψ and sin ψ at every sample: one allocation, left uninitialised (every entry is written
// before it is read).
struct Circle {
    explicit Circle(int64_t samples)
        : storage(new double[3 * samples]),
          cost(storage.get()),
          cos(cost + samples),
          sin(cos + samples) {}
    std::unique_ptr<double[]> storage;
    double *cost, *cos, *sin;
};

// A coordinate of the sampled points u/G of the envelope's unit ball, G = F − t·cos ψ, computed
// where it is read rather than stored.
struct BallCoordinate {
    const Circle& circle;
    const double* coordinate;  // circle.cos for x, circle.sin for y
    double t;
    double operator[](int64_t k) const {
        return coordinate[k] / (circle.cost[k] - t * circle.cos[k]);
    }
};

// The best potential t on the unit's axis over the given samples, and its margin
// min F − t·cos ψ: the margin is concave in t, so a golden-section search over |t| ≤ max |F|.
struct AxisPotential {
    double t, margin;
};

inline AxisPotential axis_potential(const double* cost, const double* cos_psi, int64_t n) {
    double scale = 0.0;
    for (int64_t k = 0; k < n; ++k) scale = std::max(scale, std::fabs(cost[k]));
    const auto margin = [&](double t) {
        double least = INFINITY;
        for (int64_t k = 0; k < n; ++k) least = std::min(least, cost[k] - t * cos_psi[k]);
        return least;
    };
    const double ratio = (std::sqrt(5.0) - 1.0) / 2.0;
    double lo = -scale, hi = scale;
    double a = hi - ratio * (hi - lo), b = lo + ratio * (hi - lo);
    double fa = margin(a), fb = margin(b);
    for (int step = 0; step < 80; ++step) {
        if (fa < fb) {
            lo = a, a = b, fa = fb;
            b = lo + ratio * (hi - lo);
            fb = margin(b);
        } else {
            hi = b, b = a, fb = fa;
            a = hi - ratio * (hi - lo);
            fa = margin(a);
        }
    }
    const double t = 0.5 * (lo + hi);
    return {t, margin(t)};
}

// The envelope between contact samples i and j (width samples apart): its saving over every
// sample inside, the legs' metres per metre of progress at ψ being sin(ψ2 − ψ)/sin(ψ2 − ψ1) and
// sin(ψ − ψ1)/sin(ψ2 − ψ1) (expanded on the samples' sines and cosines: no sine per sample).
inline EnvelopeGap gap_between(int64_t i, int64_t j, int64_t samples, const Circle& circle) {
    const double step = 2.0 * std::numbers::pi / static_cast<double>(samples);
    const int64_t width = ((j - i) % samples + samples) % samples;
    const double first = static_cast<double>(i) * step;
    const double second = first + static_cast<double>(width) * step;
    const double sin_first = std::sin(first), cos_first = std::cos(first);
    const double sin_second = std::sin(second), cos_second = std::cos(second);
    const double det = std::sin(second - first);
    const double cost_first = circle.cost[i], cost_second = circle.cost[j];
    double saving = width > 1 ? -INFINITY : 0.0;
    for (int64_t k = i + 1; k < i + width; ++k) {
        const int64_t at = k % samples;
        const double to_second = sin_second * circle.cos[at] - cos_second * circle.sin[at];
        const double from_first = circle.sin[at] * cos_first - circle.cos[at] * sin_first;
        const double legs = to_second / det * cost_first + from_first / det * cost_second;
        saving = std::max(saving, circle.cost[at] - legs);
    }
    return {first, second, cost_first, cost_second, saving};
}

// The gaps, sorted by their first contact, those whose saving is at most tolerance × the unit's
// cost scale dropped; nullopt where no potential makes G > 0 (the unit admits gaining loops).
// potential_stride: the potential is first sought on every potential_stride-th sample, and on
// all of them only where that one fails somewhere.
inline std::optional<std::vector<EnvelopeGap>> strong_gaps(double c, double r, int64_t samples,
                                                           int64_t potential_stride,
                                                           double tolerance) {
    const double step = 2.0 * std::numbers::pi / static_cast<double>(samples);
    const double scale =
        std::max(std::max(std::fabs(strong_cost(c, r, 1.0)), std::fabs(strong_cost(c, r, -1.0))),
                 1e-300);
    std::vector<double> ring_cost, ring_cos;
    for (int64_t k = 0; k < samples; k += potential_stride) {
        ring_cos.push_back(std::cos(static_cast<double>(k) * step));
        ring_cost.push_back(strong_cost(c, r, ring_cos.back()));
    }
    double t = axis_potential(ring_cost.data(), ring_cos.data(), ring_cost.size()).t;
    Circle circle(samples);
    for (int64_t k = 0; k < samples; ++k) {
        const double psi = static_cast<double>(k) * step;
        circle.cos[k] = std::cos(psi);
        circle.sin[k] = std::sin(psi);
        circle.cost[k] = strong_cost(c, r, circle.cos[k]);
    }
    const auto least_g = [&] {
        double least = INFINITY;
        for (int64_t k = 0; k < samples; ++k)
            least = std::min(least, circle.cost[k] - t * circle.cos[k]);
        return least;
    };
    if (!(least_g() > 1e-9 * scale)) {
        const AxisPotential best = axis_potential(circle.cost, circle.cos, samples);
        if (!(best.margin > 1e-9 * scale)) return std::nullopt;
        t = best.t;
    }
    std::vector<int32_t> stack(samples + 1);
    const int64_t count = hull_vertices(BallCoordinate{circle, circle.cos, t},
                                        BallCoordinate{circle, circle.sin, t}, samples, stack);
    std::vector<EnvelopeGap> gaps;
    for (int64_t v = 0; v < count; ++v) {
        const int64_t i = stack[v], j = stack[(v + 1) % count];
        if (((j - i) % samples + samples) % samples <= 1) continue;
        const EnvelopeGap gap = gap_between(i, j, samples, circle);
        if (gap.saving > tolerance * scale) gaps.push_back(gap);
    }
    std::stable_sort(gaps.begin(), gaps.end(),
                     [](const EnvelopeGap& a, const EnvelopeGap& b) { return a.first < b.first; });
    return gaps;
}

}  // namespace anisonav
