"""Compiled fields: the layout the kernels rely on."""
from __future__ import annotations

import numpy as np

from anisonav import compile_field, parse_legend


def test_compiled_unit_index_is_row_major_whatever_the_labels_layout():
    """Kernels walk the unit index row by row: labels in column-major order (a transposed or
    fancy-indexed array) still compile to a C-contiguous index, with the same units."""
    legend = parse_legend("units: [{value: 1, name: a, anisotropy: isotropic, eigenvalue: 4},"
                   " {value: 2, name: b, anisotropy: isotropic, eigenvalue: 9}]")
    labels = np.asfortranarray(np.random.default_rng(0).integers(1, 3, (30, 41)))
    field = compile_field(labels, legend)
    assert field.unit_index.flags["C_CONTIGUOUS"]
    assert np.array_equal(field.unit_index, compile_field(np.ascontiguousarray(labels),
                                                          legend).unit_index)
