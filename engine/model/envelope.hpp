// The gaps of a unit's lower convex envelope F** (anisonav/model/envelope.py says what they
// mean): F sampled at ψ_k = k·2π/N, the envelope's unit ball the convex hull of the points
// u(ψ_k)/G(ψ_k) with G = F − ⟨ℓ, u⟩ > 0 for a linear potential ℓ. One algorithm, two ways in:
// a strong unit in its own frame, F(ψ) = s(c + r·cos ψ), whose best potential lies on its axis
// (ℓ = (t, 0): one golden-section search), and any unit of six coefficients [w11, w12, w22, c,
// b1, b2] in the ground frame (a mixed unit has no axis: ℓ by nested golden sections). Every
// sample is taken: in compiled code the full scan costs a few milliseconds, so no sparser pass
// is needed to find the contacts.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <optional>
#include <utility>
#include <vector>

#include "costs/tensor_cost.hpp"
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

// A coordinate of the sampled points u/G of the envelope's unit ball, G = F − tx·cos ψ −
// ty·sin ψ, computed where it is read rather than stored.
struct BallCoordinate {
    const Circle& circle;
    const double* coordinate;  // circle.cos for x, circle.sin for y
    double tx, ty;
    double operator[](int64_t k) const {
        return coordinate[k] / (circle.cost[k] - tx * circle.cos[k] - ty * circle.sin[k]);
    }
};

// The maximum of a concave function over [lo, hi] by golden sections: (argument, value).
template <class F>
std::pair<double, double> golden_maximum(F&& f, double lo, double hi, int steps) {
    const double ratio = (std::sqrt(5.0) - 1.0) / 2.0;
    double a = hi - ratio * (hi - lo), b = lo + ratio * (hi - lo);
    double fa = f(a), fb = f(b);
    for (int step = 0; step < steps; ++step) {
        if (fa < fb) {
            lo = a, a = b, fa = fb;
            b = lo + ratio * (hi - lo);
            fb = f(b);
        } else {
            hi = b, b = a, fb = fa;
            a = hi - ratio * (hi - lo);
            fa = f(a);
        }
    }
    const double t = 0.5 * (lo + hi);
    return {t, f(t)};
}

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
    const auto [t, best] = golden_maximum(margin, -scale, scale, 80);
    return {t, best};
}

// The best linear potential ℓ over the given samples and its margin min F − ⟨ℓ, u⟩: the margin
// is jointly concave in ℓ, so its maximum over ℓy is concave in ℓx (nested golden sections over
// |ℓ| ≤ max |F|: no potential with a positive margin lies outside).
struct PlanarPotential {
    double x, y, margin;
};

inline PlanarPotential planar_potential(const double* cost, const double* cos_psi,
                                        const double* sin_psi, int64_t n, int steps) {
    double scale = 0.0;
    for (int64_t k = 0; k < n; ++k) scale = std::max(scale, std::fabs(cost[k]));
    const auto margin = [&](double x, double y) {
        double least = INFINITY;
        for (int64_t k = 0; k < n; ++k)
            least = std::min(least, cost[k] - x * cos_psi[k] - y * sin_psi[k]);
        return least;
    };
    const auto best_y = [&](double x) {
        return golden_maximum([&](double y) { return margin(x, y); }, -scale, scale, steps);
    };
    const double x = golden_maximum([&](double x) { return best_y(x).second; }, -scale, scale,
                                    steps).first;
    const auto [y, best] = best_y(x);
    return {x, y, best};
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

// The gaps of the hull of the points u/G, G = F − ⟨(tx, ty), u⟩ > 0 on every sample, sorted by
// their first contact, those whose saving is at most tolerance × scale dropped.
inline std::vector<EnvelopeGap> hull_gaps(const Circle& circle, int64_t samples, double tx,
                                          double ty, double tolerance, double scale) {
    std::vector<int32_t> stack(samples + 1);
    const int64_t count = hull_vertices(BallCoordinate{circle, circle.cos, tx, ty},
                                        BallCoordinate{circle, circle.sin, tx, ty}, samples, stack);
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

// The least G = F − ⟨(tx, ty), u⟩ over every sample.
inline double least_g(const Circle& circle, int64_t samples, double tx, double ty) {
    double least = INFINITY;
    for (int64_t k = 0; k < samples; ++k)
        least = std::min(least, circle.cost[k] - tx * circle.cos[k] - ty * circle.sin[k]);
    return least;
}

// The unit circle's samples ψ_k = k·2π/N, and every stride-th of them (the potential's ring).
inline void sample_circle(Circle& circle, int64_t samples) {
    const double step = 2.0 * std::numbers::pi / static_cast<double>(samples);
    for (int64_t k = 0; k < samples; ++k) {
        const double psi = static_cast<double>(k) * step;
        circle.cos[k] = std::cos(psi);
        circle.sin[k] = std::sin(psi);
    }
}

// The gaps of a strong unit in its own frame, F(ψ) = s(c + r·cos ψ); nullopt where no potential
// makes G > 0 (the unit admits gaining loops). potential_stride: the potential is first sought
// on every potential_stride-th sample, and on all of them only where that one fails somewhere.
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
    sample_circle(circle, samples);
    for (int64_t k = 0; k < samples; ++k) circle.cost[k] = strong_cost(c, r, circle.cos[k]);
    if (!(least_g(circle, samples, t, 0.0) > 1e-9 * scale)) {
        const AxisPotential best = axis_potential(circle.cost, circle.cos, samples);
        if (!(best.margin > 1e-9 * scale)) return std::nullopt;
        t = best.t;
    }
    return hull_gaps(circle, samples, t, 0.0, tolerance, scale);
}

// Golden-section steps of each level of the planar potential: the interval shrinks 0.618^60 ≈
// 3e-13 times, far below what G > 0 needs.
inline constexpr int kPlanarSteps = 60;

// The gaps of any unit of six coefficients w = [w11, w12, w22, c, b1, b2] (F = sqrt(uᵀWu) +
// s(c + ⟨b, u⟩)) in the ground frame (ψ from east, counter-clockwise); nullopt where no
// potential makes G > 0. potential_stride as for strong_gaps.
inline std::optional<std::vector<EnvelopeGap>> coefficient_gaps(const double* w, int64_t samples,
                                                                int64_t potential_stride,
                                                                double tolerance) {
    Circle circle(samples);
    sample_circle(circle, samples);
    double scale = 1e-300;
    for (int64_t k = 0; k < samples; ++k) {
        circle.cost[k] = tensor_cost_per_length(w[0], w[1], w[2], w[3], w[4], w[5], circle.cos[k],
                                                circle.sin[k]);
        scale = std::max(scale, std::fabs(circle.cost[k]));
    }
    std::vector<double> ring_cost, ring_cos, ring_sin;
    for (int64_t k = 0; k < samples; k += potential_stride) {
        ring_cost.push_back(circle.cost[k]);
        ring_cos.push_back(circle.cos[k]);
        ring_sin.push_back(circle.sin[k]);
    }
    PlanarPotential p = planar_potential(ring_cost.data(), ring_cos.data(), ring_sin.data(),
                                         ring_cost.size(), kPlanarSteps);
    if (!(least_g(circle, samples, p.x, p.y) > 1e-9 * scale)) {
        p = planar_potential(circle.cost, circle.cos, circle.sin, samples, kPlanarSteps);
        if (!(p.margin > 1e-9 * scale)) return std::nullopt;
    }
    return hull_gaps(circle, samples, p.x, p.y, tolerance, scale);
}

}  // namespace anisonav
