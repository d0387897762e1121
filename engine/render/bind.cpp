// The bindings of render/ (none yet: its kernels are still numba's).
#include "bindings.hpp"

namespace anisonav {

void bind_render(nanobind::module_& m) { (void)m; }

}  // namespace anisonav
