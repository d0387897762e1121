// The bindings of exact/ (none yet: its kernels are still numba's).
#include "bindings.hpp"

namespace anisonav {

void bind_exact(nanobind::module_& m) { (void)m; }

}  // namespace anisonav
