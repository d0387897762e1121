// The bindings of eikonal/ (none yet: its kernels are still numba's).
#include "bindings.hpp"

namespace anisonav {

void bind_eikonal(nanobind::module_& m) { (void)m; }

}  // namespace anisonav
