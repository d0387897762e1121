"""The segment rule for any straight segment: the cells it crosses and its exact cost.

One compiled traversal (the engine's ``engine/model/traversal.hpp``, which
:func:`anisonav.model.traversal.segment_pieces` exposes) serves everything that costs a
segment: the stencil's arc tables, the refinement of paths and the accounting of refined
polylines (:mod:`anisonav.search.refine.any_angle`).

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

from ... import _engine
from ..costs.slopes import NO_HEIGHTS

# ``model`` tuple (see :func:`model_arrays`): unit_index, passable, unit_coefficients (U, 6),
# cell_coefficients (rows, cols, 6 or 1; one: a friction, float32 or float64) or a (1, 1, 6)
# stand-in, per_cell, gap_ptr, gaps, relax, jacobians, row_class, clamp, heights (NaN where
# unknown) or a (1, 1) stand-in, the arc-slope model's params (empty: none), part_length,
# zigzags, and the frictions' row divisors (:func:`coefficient_divisor`).  The kernels are the engine's
# (engine/refine/): pieces shorter than 1e-9 pixels in impassable cells are corner touches
# there, they do not block.


def coefficient_cost(w, i, ux, uy) -> float:
    """``sqrt(uᵀWu) + s(c + ⟨b, u⟩)`` of six coefficients ``w[i] = [w11, w12, w22, c, b1, b2]``."""
    return _engine.refine_coefficient_cost(w, i, ux, uy)


def relaxed_cost(gap_ptr, gaps, unit, ux, uy, f) -> tuple:
    """``(F**, gap, a, b)`` of a unit along (ux, uy) given ``F``: the gap index (−1 if none) and
    the metres of each leg per metre of progress."""
    return _engine.refine_relaxed_cost(gap_ptr, gaps, unit, ux, uy, f)


def cell_cost(model, row, col, ux, uy) -> tuple:
    """``(F or F**, F, gap, a, b)`` of the cell along (ux, uy); ``+inf`` if impassable or outside."""
    return _engine.refine_cell_cost(model, row, col, ux, uy)


def ground_vector(model, x0, y0, x1, y1) -> tuple:
    """Ground vector (metres) of a segment, through the Jacobian of its start's row class."""
    return _engine.refine_ground_vector(model, x0, y0, x1, y1)


def piece_cost(model, row, col, edge, ux, uy) -> tuple:
    """``(F or F**, F, gap, a, b, row, col)`` of a piece and the cell that costs it: along an edge
    the cheaper of the two cells beside it."""
    return _engine.refine_piece_cost(model, row, col, edge, ux, uy)


def local_cost(model, x, y, dx, dy) -> float:
    """Cost of the vector (dx, dy) (pixels) driven at (x, y) by the model alone: the cell's
    ``F`` and, under an arc-slope model, the rise of the DEM's tangent plane there."""
    return _engine.refine_local_cost(model, x, y, dx, dy)


def segment_cost(model, scratch, x0, y0, x1, y1) -> float:
    """Cost of the straight segment (x0, y0) → (x1, y1) under the segment rule and the arc-slope
    model if any (+inf: blocked).

    With ``gains='clamp'`` a negative segment costs 0.  ``scratch`` is kept for the callers
    (the engine walks the segment in buffers of its own).
    """
    return _engine.refine_segment_cost(model, x0, y0, x1, y1)


def relaxed_unit_costs(model, ground) -> np.ndarray:
    """``|g|·F**_u(ĝ)`` per (row class, unit, offset) of per-unit ground vectors (C, K, 2): the
    arc tables of a relaxed field, by the same code that costs refined segments."""
    ground = np.ascontiguousarray(ground, dtype=np.float64)
    out = np.zeros((ground.shape[0], len(model[1]), ground.shape[1]))
    _engine.refine_relaxed_unit_costs(model, ground, out)
    return out


def scratch_for(shape) -> tuple:
    """Buffers :func:`segment_cost` needs for any segment inside a raster of ``shape``."""
    size = int(shape[0]) + int(shape[1]) + 8
    return (np.empty(size, np.int64), np.empty(size, np.int64), np.empty(size),
            np.empty(size, np.int64))


def unit_coefficients(field) -> np.ndarray:
    """Six coefficients ``[w11, w12, w22, c, b1, b2]`` per unit of a per-unit field (zeros if
    impassable; :meth:`anisonav.field.Field.unit_coefficients`)."""
    return field.unit_coefficients()


#: Stand-ins for "no per-cell coefficients" and "no arc-slope model".
NO_CELL_COEFFICIENTS = np.zeros((1, 1, 6))
NO_SLOPE_MODEL = np.zeros(0)
#: Stand-in for "no row divisors": the coefficients are costs per metre.
NO_DIVISOR = np.zeros(0)


def coefficient_divisor(field) -> np.ndarray:
    """The row divisors of a field's frictions as the kernels read them
    (:attr:`anisonav.field.Field.coefficient_divisor`; empty: none)."""
    if field.coefficient_divisor is None:
        return NO_DIVISOR
    return np.ascontiguousarray(field.coefficient_divisor, dtype=np.float64)


def slope_arrays(field, slope, offsets) -> tuple:
    """``(heights, params, part_length)`` of an arc-slope model (``SlopeArcs`` or None) for the
    segment kernels: the DEM with NaN where it has no value, the model's parameters and the
    longest arc of the stencil ``offsets`` (pixels), the longest segment costed in one part."""
    if slope is None:
        return NO_HEIGHTS, NO_SLOPE_MODEL, 1.0
    heights = slope.heights
    if field.heights_known is not None and not field.heights_known.all():
        heights = np.where(field.heights_known, heights, np.nan)
    longest = float(np.sqrt((np.asarray(offsets, dtype=float) ** 2).sum(axis=1)).max())
    return np.ascontiguousarray(heights, dtype=np.float64), slope.params, longest


def model_arrays(field, relax: bool, clamp: bool, gap_ptr=None, gaps=None, slope=None,
                 offsets=None, zigzags=False, relax_cells=False) -> tuple:
    """The ``model`` tuple of the segment kernels for a field.

    Relaxation needs the envelope's ``gap_ptr`` and ``gaps``
    (:func:`anisonav.model.envelope.gap_table`); per-cell fields are never relaxed.  An
    arc-slope model (``slope``, :class:`~anisonav.search.costs.slopes.SlopeArcs`) needs the
    stencil's ``offsets``.  ``zigzags``: where the tables keep ``F`` (per-cell coefficients, an
    arc-slope model), the refinement puts a zig-zag wherever the model at a segment's midpoint
    drives cheaper as one (the relaxation that the tables cannot hold).  ``relax_cells``:
    per-cell tensors cost their strong cells' envelope ``F**`` (``ArcTables.relax_cells``).
    """
    per_cell = field.coefficients is not None
    if gap_ptr is None or per_cell:
        gap_ptr, gaps = np.zeros(len(field.names) + 1, np.int64), np.zeros((0, 6))
    # the engine reads C-contiguous arrays only (these are, unless a caller sliced them)
    c = np.ascontiguousarray
    return (
        c(field.unit_index), c(field.passable), unit_coefficients(field),
        c(field.coefficients) if per_cell else NO_CELL_COEFFICIENTS, per_cell,
        c(gap_ptr), c(gaps), bool(relax and not per_cell), c(field.jacobians),
        c(field.row_class), bool(clamp), *slope_arrays(field, slope, offsets), bool(zigzags),
        coefficient_divisor(field), bool(relax_cells and per_cell),
    )
