// The bindings of refine/ (none yet: its kernels are still numba's).
#include "bindings.hpp"

namespace anisonav {

void bind_refine(nanobind::module_& m) { (void)m; }

}  // namespace anisonav
