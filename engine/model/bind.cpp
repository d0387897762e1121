// The bindings of model/ (none yet: its kernels are still numba's).
#include "bindings.hpp"

namespace anisonav {

void bind_model(nanobind::module_& m) { (void)m; }

}  // namespace anisonav
