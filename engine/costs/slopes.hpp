// Arc-slope cost models: an arc's cost m·w + t from the units' cost w and the elevation
// difference dh of its two ends (r.walk, Tobler, ArcGIS's vertical-factor table), and the
// model-free finish of an arc's cost (the gains' clamping only).
//
// params layout (anisonav.search.slopes): model, a, b, c, d, slope_factor, λ, α, surface, n,
// then angles[n], factors[n], and each of the n − 1 segments' start factor and slope.
#pragma once

#include <cmath>
#include <cstdint>
#include <utility>

#include "costs/arc_inputs.hpp"
#include "costs/rules.hpp"

namespace anisonav {

inline constexpr int64_t kSlopeHead = 10;
inline constexpr double kToblerSecondsPerMetre = 3.6 / 6.0;
inline constexpr double kToblerDecay = 3.5;
inline constexpr double kToblerOffset = 0.05;
inline constexpr double kDegreesPerRadian = 180.0 / 3.141592653589793;

// No model: the rule's cost, clamped at 0 where gains are.
struct NoSlope {
    static constexpr int code = 0;
    static double finish(const ArcInputs& in, double w, int64_t, int64_t, int64_t) {
        return in.clamp && w < 0.0 ? 0.0 : w;
    }
};

// The models' (m, t) of an arc or segment of horizontal length L (and 1/L) rising by dh, from
// the parameters p (the layout above); each model's finish in the graph is SlopeFinish below.
struct RWalk {
    static constexpr int code = 1;
    static constexpr bool constant_factor = true;  // m = λ on every arc
    // r.walk's t = a·L + rate·dh, the rate of the arc's gradient class.
    static std::pair<double, double> terms(const double* p, double dh, double length, double) {
        double rate = p[3];
        if (dh < p[5] * length) rate = p[4];
        if (dh >= 0.0) rate = p[2];
        return {p[6], length * p[1] + rate * dh};
    }
};

struct Tobler {
    static constexpr int code = 2;
    static constexpr bool constant_factor = true;
    // Tobler's t = L / v: seconds at v = 6·exp(−3.5·|dh/L + 0.05|) km/h.
    static std::pair<double, double> terms(const double* p, double dh, double length,
                                           double inverse) {
        const double t = length * kToblerSecondsPerMetre *
                         std::exp(kToblerDecay * std::fabs(dh * inverse + kToblerOffset));
        return {p[6], t};
    }
};

struct VerticalFactor {
    static constexpr int code = 3;
    static constexpr bool constant_factor = false;  // m from each arc's angle
    // VF(angle): linear interpolation in the table; inf outside it or at negative factors.
    static double table_factor(const double* p, double angle) {
        const int64_t n = static_cast<int64_t>(p[9]);
        if (!(angle >= p[kSlopeHead] && angle <= p[kSlopeHead + n - 1])) return kInf;
        int64_t i = 0;
        for (int64_t j = 1; j < n - 1; ++j) i += angle > p[kSlopeHead + j];
        const int64_t start = kSlopeHead + 2 * n + i;  // the segment's start factor
        return p[start] + (angle - p[kSlopeHead + i]) * p[start + n - 1];
    }
    static std::pair<double, double> terms(const double* p, double dh, double,
                                           double inverse) {
        const double g = dh * inverse;
        double factor = table_factor(p, std::atan(g) * kDegreesPerRadian);
        if (p[8] != 0.0) factor *= std::sqrt(1.0 + g * g);
        return {factor, 0.0};
    }
};

// The elevation difference of an arc's ends.
inline double arc_rise(const ArcInputs& in, int64_t row, int64_t col, int64_t k) {
    return in.heights(row + in.offsets(k, 1), col + in.offsets(k, 0)) - in.heights(row, col);
}

// A model's arc cost m·w + t (+inf if it does not exist), clamped at 0 if the gains are, less
// the search's height potential α·dh.
template <class Model>
struct SlopeFinish {
    using Terms = Model;
    static constexpr int code = Model::code;
    static double finish(const ArcInputs& in, double w, int64_t row, int64_t col, int64_t k) {
        const int64_t klass = in.row_class[row];
        const double dh = arc_rise(in, row, col, k);
        const auto [m, t] =
            Model::terms(in.params.data, dh, in.lengths(klass, k, 0), in.lengths(klass, k, 1));
        double total = m * w + t;
        if (in.clamp && total < 0.0) total = 0.0;
        total -= in.params[7] * dh;
        return (w == kInf || m == kInf) ? kInf : total;
    }
};

}  // namespace anisonav
