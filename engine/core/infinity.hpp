// +inf: the cost of what does not exist (an impassable arc, an unreached cell).
#pragma once

#include <limits>

namespace anisonav {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace anisonav
