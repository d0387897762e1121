"""The segment rule for any straight segment: the cells it crosses and its exact cost.

One compiled traversal (:func:`anisonav.model.traversal.segment_pieces`) serves everything that
costs a segment: the stencil's arc tables, the refinement of paths and the accounting of refined
polylines (:mod:`anisonav.search.refine`).

Coordinates are pixel coordinates with cell ``(row, col)`` the unit square centred on
``(x, y) = (col, row)``.  A segment's cost is
``Σ fraction_i · |g|·F_i(ĝ)`` over the pieces, ``g`` the ground vector of ``Q − P`` (through the
Jacobian of ``P``'s row class, as the stencil's arcs) and ``F_i`` the cost per metre of the
piece's cell (``F**`` when relaxed).  A piece running exactly along a cell edge takes the
cheaper of the two passable cells beside it; a piece of positive length in an impassable cell,
or outside the raster, makes the segment impassable (``+inf``); touching a corner is allowed.
"""
from __future__ import annotations

import numpy as np

from .._jit import njit
from ..model.traversal import segment_pieces

#: Pieces shorter than this (pixels) in impassable cells are corner touches: they do not block.
TOUCH = 1e-9


# -- costs per metre ---------------------------------------------------------------------------
# ``model`` tuple (see :func:`model_arrays`): unit_index, passable, unit_coefficients (U, 6),
# cell_coefficients (rows, cols, 6) or a (1, 1, 6) stand-in, per_cell, gap_ptr, gaps, relax,
# jacobians, row_class, clamp.

@njit(cache=True, nogil=True, inline="always")
def coefficient_cost(w, i, ux, uy):
    """``sqrt(uᵀWu) + s(c + ⟨b, u⟩)`` of six coefficients ``w[i] = [w11, w12, w22, c, b1, b2]``."""
    q = w[i, 0] * ux * ux + 2.0 * w[i, 1] * ux * uy + w[i, 2] * uy * uy
    f = w[i, 3] + w[i, 4] * ux + w[i, 5] * uy
    weak = np.sqrt(q) if q > 0.0 else 0.0
    strong = np.sqrt(f) if f >= 0.0 else -np.sqrt(-f)
    return weak + strong


@njit(cache=True, nogil=True, inline="always")
def relaxed_cost(gap_ptr, gaps, unit, ux, uy, f):
    """``(F**, gap, a, b)`` of a unit along (ux, uy) given ``F``: the gap index (−1 if none) and
    the metres of each leg per metre of progress."""
    for g in range(gap_ptr[unit], gap_ptr[unit + 1]):
        u1x, u1y, u2x, u2y = gaps[g, 0], gaps[g, 1], gaps[g, 2], gaps[g, 3]
        det = u1x * u2y - u1y * u2x
        a = (ux * u2y - uy * u2x) / det
        b = (u1x * uy - u1y * ux) / det
        if a > 0.0 and b > 0.0:
            chord = a * gaps[g, 4] + b * gaps[g, 5]
            if chord < f:
                return chord, g, a, b
            return f, -1, 0.0, 0.0
    return f, -1, 0.0, 0.0


@njit(cache=True, nogil=True, inline="always")
def cell_cost(model, row, col, ux, uy):
    """``(F or F**, F, gap, a, b)`` of the cell along (ux, uy); ``+inf`` if impassable or outside."""
    unit_index, passable, unit_coefficients, cell_coefficients, per_cell, gap_ptr, gaps, \
        relax, jacobians, row_class, clamp = model
    rows, cols = unit_index.shape
    if row < 0 or row >= rows or col < 0 or col >= cols:
        return np.inf, np.inf, -1, 0.0, 0.0
    unit = unit_index[row, col]
    if not passable[unit]:
        return np.inf, np.inf, -1, 0.0, 0.0
    if per_cell:
        f = coefficient_cost(cell_coefficients[row], col, ux, uy)
        return f, f, -1, 0.0, 0.0
    f = coefficient_cost(unit_coefficients, unit, ux, uy)
    if relax:
        g, gap, a, b = relaxed_cost(gap_ptr, gaps, unit, ux, uy, f)
        return g, f, gap, a, b
    return f, f, -1, 0.0, 0.0


@njit(cache=True, nogil=True, inline="always")
def ground_vector(model, x0, y0, x1, y1):
    """Ground vector (metres) of a segment, through the Jacobian of its start's row class."""
    jacobians, row_class = model[8], model[9]
    row = min(max(int(np.floor(y0 + 0.5)), 0), len(row_class) - 1)
    j = jacobians[row_class[row]]
    dx, dy = x1 - x0, y1 - y0
    return j[0, 0] * dx + j[0, 1] * dy, j[1, 0] * dx + j[1, 1] * dy


@njit(cache=True, nogil=True, refcounts=False)
def piece_cost(model, row, col, edge, ux, uy):
    """``(F or F**, F, gap, a, b, row, col)`` of a piece and the cell that costs it: along an edge
    the cheaper of the two cells beside it."""
    f, plain, gap, a, b = cell_cost(model, row, col, ux, uy)
    if edge != 0:
        row2, col2 = (row, col - 1) if edge == 1 else (row - 1, col)
        f2, plain2, gap2, a2, b2 = cell_cost(model, row2, col2, ux, uy)
        if f2 < f:
            return f2, plain2, gap2, a2, b2, row2, col2
    return f, plain, gap, a, b, row, col


@njit(cache=True, nogil=True, refcounts=False)
def segment_cost(model, scratch, x0, y0, x1, y1):
    """Cost of the straight segment (x0, y0) → (x1, y1) under the segment rule (+inf: blocked).

    With ``gains='clamp'`` a negative segment costs 0.
    """
    cols, rows, fracs, edges = scratch
    gx, gy = ground_vector(model, x0, y0, x1, y1)
    length = np.sqrt(gx * gx + gy * gy)
    if length == 0.0:
        return 0.0
    ux, uy = gx / length, gy / length
    n = segment_pieces(x0, y0, x1, y1, cols, rows, fracs, edges)
    w = 0.0
    # the cost per metre depends on the cell only through its unit (per-unit fields): the
    # last unit's is reused, runs of cells of one unit being the rule
    unit_index, per_cell = model[0], model[4]
    last_unit, last_f = -1, 0.0
    for p in range(n):
        row, col = rows[p], cols[p]
        if per_cell or edges[p] != 0 or not (0 <= row < unit_index.shape[0]
                                             and 0 <= col < unit_index.shape[1]):
            f = cell_cost(model, row, col, ux, uy)[0]
            if edges[p] == 1:
                f = min(f, cell_cost(model, row, col - 1, ux, uy)[0])
            elif edges[p] == 2:
                f = min(f, cell_cost(model, row - 1, col, ux, uy)[0])
        else:
            unit = unit_index[row, col]
            if unit != last_unit:
                last_unit, last_f = unit, cell_cost(model, row, col, ux, uy)[0]
            f = last_f
        if f == np.inf:
            if fracs[p] * np.sqrt((x1 - x0) ** 2 + (y1 - y0) ** 2) < TOUCH:
                continue  # a corner touched
            return np.inf
        w += fracs[p] * (length * f)
    if model[10] and w < 0.0:
        return 0.0
    return w


@njit(cache=True, nogil=True)
def relaxed_unit_costs(model, ground):
    """``|g|·F**_u(ĝ)`` per (row class, unit, offset) of per-unit ground vectors (C, K, 2): the
    arc tables of a relaxed field, by the same code that costs refined segments."""
    unit_coefficients, passable, gap_ptr, gaps = model[2], model[1], model[5], model[6]
    n_class, n_offsets = ground.shape[0], ground.shape[1]
    out = np.zeros((n_class, len(passable), n_offsets))
    for c in range(n_class):
        for k in range(n_offsets):
            gx, gy = ground[c, k, 0], ground[c, k, 1]
            length = np.sqrt(gx * gx + gy * gy)
            for u in range(len(passable)):
                if passable[u]:
                    f = coefficient_cost(unit_coefficients, u, gx / length, gy / length)
                    out[c, u, k] = length * relaxed_cost(gap_ptr, gaps, u, gx / length,
                                                         gy / length, f)[0]
    return out


def scratch_for(shape) -> tuple:
    """Buffers :func:`segment_cost` needs for any segment inside a raster of ``shape``."""
    size = int(shape[0]) + int(shape[1]) + 8
    return (np.empty(size, np.int64), np.empty(size, np.int64), np.empty(size),
            np.empty(size, np.int64))


def unit_coefficients(field) -> np.ndarray:
    """Six coefficients ``[w11, w12, w22, c, b1, b2]`` per unit of a per-unit field (zeros if
    impassable): weak and isotropic ``W = A``; strong ``c = tr A/2``, ``b = ((a11 − a22)/2, a12)``."""
    from ..model.tensors import ANISOTROPY_CODES

    out = np.zeros((len(field.names), 6))
    for u, a in enumerate(field.matrices):
        if not field.passable[u]:
            continue
        if int(field.anisotropy[u]) == ANISOTROPY_CODES["strong"]:
            out[u, 3:] = 0.5 * (a[0, 0] + a[1, 1]), 0.5 * (a[0, 0] - a[1, 1]), a[0, 1]
        else:
            out[u, :3] = a[0, 0], a[0, 1], a[1, 1]
    return out


#: Stand-in for "no per-cell coefficients".
NO_CELL_COEFFICIENTS = np.zeros((1, 1, 6))


def model_arrays(field, relax: bool, clamp: bool, gap_ptr=None, gaps=None) -> tuple:
    """The ``model`` tuple of the segment kernels for a field.

    Relaxation needs the envelope's ``gap_ptr`` and ``gaps``
    (:func:`anisonav.model.envelope.gap_table`); per-cell fields are never relaxed.
    """
    per_cell = field.coefficients is not None
    if gap_ptr is None or per_cell:
        gap_ptr, gaps = np.zeros(len(field.names) + 1, np.int64), np.zeros((0, 6))
    return (
        field.unit_index, field.passable, unit_coefficients(field),
        field.coefficients if per_cell else NO_CELL_COEFFICIENTS, per_cell,
        gap_ptr, gaps, bool(relax and not per_cell), field.jacobians, field.row_class,
        bool(clamp),
    )
