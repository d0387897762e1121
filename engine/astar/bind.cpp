// The bindings of astar/ (none yet: its kernels are still numba's).
#include "bindings.hpp"

namespace anisonav {

void bind_astar(nanobind::module_& m) { (void)m; }

}  // namespace anisonav
