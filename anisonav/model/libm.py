"""Elementary functions whose results do not depend on the CPU's SIMD extensions.

numpy evaluates ``exp``, ``tan``, ``arctan``, ``arctan2``, ``arccos`` and ``power`` (also ``x**3``)
with SIMD code of its own where the CPU has it (AVX-512), and those results differ in their last
bits from the C library's, which numpy uses elsewhere.  A model computed with them (a geographic
raster's metres per degree, slopes from a DEM, Tobler's eigenvalues) would then differ from one
CPU to the next, and a plan whose refinement meets a near tie would land elsewhere.  These
functions evaluate the C library's, element by element in the engine (the functions of the
``math`` module, with IEEE results where ``math`` raises: NaN, inf), so that the same inputs give the same bits on every CPU of an architecture.
numpy's ``sqrt``, ``hypot``, ``sin``, ``cos``, arithmetic and reductions are the same everywhere
and stay numpy's.  ``tests/test_libm.py`` keeps numpy's dispatched functions out of the package.
"""
from __future__ import annotations

import numpy as np

from .. import _engine

_UNARY = {"exp": 0, "tan": 1, "arctan": 2, "arccos": 3}
_BINARY = {"arctan2": 0, "power": 1}


def _result(out, scalar: bool):
    return float(out.reshape(-1)[0]) if scalar else out


def _unary(name: str, x):
    scalar = np.ndim(x) == 0
    x = np.ascontiguousarray(x, dtype=np.float64)
    out = np.empty_like(x)
    _engine.libm_unary(_UNARY[name], x.reshape(-1), out.reshape(-1))
    return _result(out, scalar)


def _binary(name: str, a, b):
    scalar = np.ndim(a) == 0 and np.ndim(b) == 0
    a, b = (np.ascontiguousarray(v, dtype=np.float64) for v in np.broadcast_arrays(a, b))
    out = np.empty_like(a)
    _engine.libm_binary(_BINARY[name], a.reshape(-1), b.reshape(-1), out.reshape(-1))
    return _result(out, scalar)


def exp(x):
    """``e**x`` (numpy's ``exp``)."""
    return _unary("exp", x)


def tan(x):
    """The tangent of ``x`` radians."""
    return _unary("tan", x)


def arctan(x):
    """The arc tangent, in radians."""
    return _unary("arctan", x)


def arccos(x):
    """The arc cosine, in radians (NaN outside [-1, 1])."""
    return _unary("arccos", x)


def arctan2(y, x):
    """The angle of ``(x, y)`` in radians, in [-π, π], as numpy's ``arctan2(y, x)``."""
    return _binary("arctan2", y, x)


def power(x, p):
    """``x**p``."""
    return _binary("power", x, p)
