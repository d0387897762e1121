"""The elementary functions the model is computed with give the same bits on every CPU.

numpy's own SIMD versions of exp, tan, arctan, arctan2, arccos and power (AVX-512) differ in their
last bits from the C library's; ``anisonav.model.libm`` evaluates the C library's, which the
``math`` module calls too, so each value here must equal ``math``'s exactly, on any CPU.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from anisonav.model import libm
from anisonav.model.geometry import metres_per_degree
from anisonav.terrain.dem import slope_and_uphill

PACKAGE = Path(__file__).resolve().parents[1] / "anisonav"
# numpy's functions with SIMD code of their own (numpy/_core/src/umath/*.dispatch.*)
DISPATCHED = re.compile(r"\bnp\.(exp|exp2|expm1|log|log2|log10|log1p|tan|arctan|arctan2|arcsin|"
                        r"arccos|sinh|cosh|tanh|arcsinh|arccosh|arctanh|power|float_power|"
                        r"cbrt)\(")

rng = np.random.default_rng(20261224)
X = rng.uniform(-30.0, 30.0, 5000)
Y = rng.uniform(-30.0, 30.0, 5000)


def _bits(values):
    return np.asarray(values, dtype=np.float64).view(np.uint64)


@pytest.mark.parametrize("name, scalar, domain", [
    ("exp", math.exp, X), ("tan", math.tan, X), ("arctan", math.atan, X),
    ("arccos", math.acos, X / 30.0)])
def test_unary_functions_are_the_c_librarys(name, scalar, domain):
    got = getattr(libm, name)(domain.reshape(50, 100))
    assert got.shape == (50, 100)
    np.testing.assert_array_equal(_bits(got.reshape(-1)), _bits([scalar(v) for v in domain]))
    assert getattr(libm, name)(float(domain[7])) == scalar(float(domain[7]))


def test_binary_functions_are_the_c_librarys():
    np.testing.assert_array_equal(_bits(libm.arctan2(Y, X)),
                                  _bits([math.atan2(y, x) for y, x in zip(Y, X)]))
    base = np.abs(X) / 3.0
    np.testing.assert_array_equal(_bits(libm.power(base, 3.0)),
                                  _bits([math.pow(b, 3.0) for b in base]))
    assert libm.arctan2(np.zeros((2, 3)), -1.0).shape == (2, 3)


def test_ieee_values_where_math_raises():
    assert math.isnan(libm.arccos(2.0)) and math.isnan(libm.power(-2.0, 0.5))
    assert libm.exp(1000.0) == math.inf and libm.exp(-1000.0) == 0.0


def test_metres_per_degree_and_slopes_are_the_c_librarys():
    latitudes = rng.uniform(-89.0, 89.0, 200)
    _, per_lat = metres_per_degree(latitudes)
    a, e2 = 6378137.0, 6.69437999014e-3
    expected = []
    for lat in latitudes:
        w = math.sqrt(1.0 - e2 * math.sin(math.radians(lat)) ** 2)
        expected.append(math.pi / 180.0 * a * (1.0 - e2) / math.pow(w, 3.0))
    np.testing.assert_array_equal(_bits(per_lat), _bits(expected))
    slope, uphill = slope_and_uphill(X[:100] / 30.0, Y[:100] / 30.0)
    np.testing.assert_array_equal(_bits(slope), _bits(
        [math.degrees(math.atan(math.hypot(x, y))) for x, y in zip(X[:100] / 30, Y[:100] / 30)]))


def test_the_package_calls_no_dispatched_numpy_function():
    found = [f"{path.relative_to(PACKAGE.parent)}:{n}: {line.strip()}"
             for path in sorted(PACKAGE.rglob("*.py"))
             for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
             if DISPATCHED.search(line)]
    assert not found, "use anisonav.model.libm instead:\n" + "\n".join(found)
