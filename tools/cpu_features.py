#!/usr/bin/env python
"""Print, comma-separated, the SIMD features numpy dispatches to on this CPU beyond its baseline.

``make test-cpu-features`` sets ``NPY_DISABLE_CPU_FEATURES`` to this list, so that numpy takes
the code paths of an older CPU (its baseline).  numpy refuses (RuntimeError at import) to
disable a baseline feature and warns about a feature it does not dispatch or the CPU lacks,
so the list is exactly numpy's dispatched features that this CPU has: e.g. ``X86_V3`` (AVX2,
FMA3, …) on an AVX2 machine with numpy 2.4, ``X86_V3,X86_V4,AVX512_ICL`` with AVX-512, or
``AVX,F16C,FMA3,AVX2`` with numpy 1.x.  Nothing is printed where numpy dispatches to nothing
beyond its baseline on this CPU.
"""
from __future__ import annotations

import os
import sys


def dispatched_features() -> list:
    try:
        from numpy._core import _multiarray_umath as umath  # numpy >= 2
    except ImportError:  # numpy 1.x
        from numpy.core import _multiarray_umath as umath
    have = umath.__cpu_features__
    baseline = set(umath.__cpu_baseline__)
    return [f for f in umath.__cpu_dispatch__ if have.get(f) and f not in baseline]


if __name__ == "__main__":
    if os.environ.get("NPY_DISABLE_CPU_FEATURES") or os.environ.get("NPY_ENABLE_CPU_FEATURES"):
        sys.exit("unset NPY_DISABLE_CPU_FEATURES / NPY_ENABLE_CPU_FEATURES first")
    print(",".join(dispatched_features()))
