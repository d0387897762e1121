"""Arc costs of the stencil graph, evaluated on the fly by compiled kernels.

An arc goes from a cell centre P by one stencil offset to the centre Q.  Its cost is
``|g| · F(ĝ)`` for the ground vector ``g`` of the offset and the cost per unit length ``F`` of

* ``origin`` (the paper's rule): the unit at P;
* ``segment`` (default): every unit the segment P→Q crosses, weighted by the fraction of the
  segment inside its cell.  Fractions are the same in pixel and ground space (the transform is
  linear), so they are tabulated once per offset.

Per (row class, unit, offset) the table ``cost`` holds ``|g|·F(ĝ)``; nothing of size
cells × neighbours is stored.  An arc starting, ending or (``segment``) passing in an impassable
cell does not exist (``+inf``).
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ... import _engine
from ...model.envelope import any_relaxed_cell, gap_table
from ...model.stencils import segment_cells, stencil
from ...model.tensors import MIXED, cost_per_length
from ..choices import EDGE_COST_RULES, GAINS_POLICIES, ORIGIN, SEGMENT  # noqa: F401 - re-exported
from ..refine.segments import coefficient_divisor, model_arrays, relaxed_unit_costs
from .slopes import NO_HEIGHTS, NO_LENGTHS, NO_PARAMS


@dataclass(frozen=True, eq=False)
class ArcTables:
    """Everything a kernel needs to cost any arc of a field's stencil graph.

    Attributes
    ----------
    offsets : (K, 2) int64
        ``(dcol, drow)`` of each arc.
    ground : (C, K, 2) float64
        Ground vector (metres, east/north) of each offset, per row class.
    cost : (C, U, K) float64
        Cost of a whole arc inside one unit: ``|g|·F_unit(ĝ)`` (0 for impassable units).
    seg_ptr, seg_dcol, seg_drow, seg_frac :
        Cells crossed by each offset's segment, CSR-style: for offset k, entries
        ``seg_ptr[k]:seg_ptr[k+1]``.
    rule : int
        ``SEGMENT`` or ``ORIGIN``.
    clamp : bool
        Negative arc costs are set to zero (``gains='clamp'``).
    relax : bool
        Costs are those of each unit's convex envelope ``F**`` (:mod:`anisonav.model.envelope`);
        fields with per-cell coefficients keep ``F`` in these tables (see ``relax_cells``).
    gap_ptr, gaps :
        The envelope's gaps per unit (:func:`anisonav.model.envelope.gap_table`); empty unless
        relaxed.
    unrelaxed : tuple of str
        Units present that keep ``F`` although relaxation was asked for (gaining loops on their
        own, or mixed units with per-cell coefficients).
    relax_cells : bool
        Per-cell tensors are costed by the envelope ``F**`` of every strong cell, computed where
        it is needed from the cell's own coefficients (``engine/model/cell_envelope.hpp``); set
        only where some passable cell has one, so that other per-cell fields price ``F`` alone.
    """

    offsets: np.ndarray
    ground: np.ndarray
    cost: np.ndarray
    seg_ptr: np.ndarray
    seg_dcol: np.ndarray
    seg_drow: np.ndarray
    seg_frac: np.ndarray
    rule: int
    clamp: bool
    relax: bool = False
    gap_ptr: np.ndarray | None = None
    gaps: np.ndarray | None = None
    unrelaxed: tuple = ()
    relax_cells: bool = False

    @property
    def directions(self) -> np.ndarray:
        """Unit ground directions, (C, K, 2)."""
        return self.ground / np.linalg.norm(self.ground, axis=-1, keepdims=True)

    def unit_costs_per_length(self) -> np.ndarray:
        """Cost per unit length of every unit along every offset, (C, U, K)."""
        return self.cost / np.linalg.norm(self.ground, axis=-1)[:, None, :]


def segment_table(offsets):
    """The cells each offset's segment crosses, as CSR lists ``(ptr, dcol, drow, frac)``: the
    cells of offset ``k`` are ``ptr[k]:ptr[k + 1]``, each its ``(dcol, drow)`` from the arc's
    tail and the share ``frac`` of the segment inside it."""
    ptr, dcol, drow, frac = [0], [], [], []
    for dc, dr in offsets:
        for cell_dc, cell_dr, f in segment_cells(int(dc), int(dr)):
            dcol.append(cell_dc)
            drow.append(cell_dr)
            frac.append(f)
        ptr.append(len(frac))
    return (
        np.array(ptr, dtype=np.int64),
        np.array(dcol, dtype=np.int64),
        np.array(drow, dtype=np.int64),
        np.array(frac, dtype=np.float64),
    )


def build_arc_tables(field, neighbourhood: int = 32, edge_cost: str = "segment", gains: str = "exact",
                     relax: bool = False):
    """Tabulate the arc costs of ``field`` for a neighbourhood, arc-cost rule and gains policy.

    Parameters
    ----------
    field : anisonav.field.Field
    neighbourhood : {4, 8, 16, 32, 48}
    edge_cost : {'segment', 'origin'}
    gains : {'exact', 'clamp'}
    relax : bool
        Cost arcs by each unit's convex envelope ``F**`` (switchbacks) instead of ``F``.  Fields
        with per-cell tensors (terrain legends) get the envelope of each strong cell; their mixed
        units keep ``F``.

    Returns
    -------
    ArcTables
    """
    from ...errors import InputError

    if edge_cost not in EDGE_COST_RULES:
        raise InputError(f"edge cost rule must be one of {sorted(EDGE_COST_RULES)}, not {edge_cost!r}")
    if gains not in GAINS_POLICIES:
        raise InputError(f"gains policy must be one of {list(GAINS_POLICIES)}, not {gains!r}")
    try:
        offsets = stencil(neighbourhood)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    ground = np.einsum("cij,kj->cki", field.jacobians, offsets.astype(float))
    length = np.linalg.norm(ground, axis=-1)
    directions = ground / length[..., None]
    n_units = len(field.names)
    cost = np.zeros((len(ground), n_units, len(offsets)))
    for u in range(n_units):
        if field.passable[u]:
            cost[:, u, :] = length * cost_per_length(*field.unit_tensor(u), directions)
    seg_ptr, seg_dcol, seg_drow, seg_frac = segment_table(offsets)
    gap_ptr = gaps = None
    unrelaxed = ()
    if relax and field.coefficients is None:
        gap_ptr, gaps, unrelaxed = gap_table(field)
        cost = relaxed_unit_costs(model_arrays(field, True, False, gap_ptr, gaps), ground)
    relax_cells = bool(relax) and per_cell_tensors(field) and any_relaxed_cell(field)
    if relax and field.coefficients is not None:
        mixed = {unit.name for unit in field.legend.units if unit.anisotropy == MIXED}
        unrelaxed = tuple(n for n, p, q in zip(field.names, field.passable, field.present)
                          if p and q and n in mixed)
    return ArcTables(
        offsets=offsets,
        ground=ground,
        cost=cost,
        seg_ptr=seg_ptr,
        seg_dcol=seg_dcol,
        seg_drow=seg_drow,
        seg_frac=seg_frac,
        rule=EDGE_COST_RULES[edge_cost],
        clamp=gains == "clamp",
        relax=bool(relax) and field.coefficients is None,
        gap_ptr=gap_ptr,
        gaps=gaps,
        unrelaxed=tuple(unrelaxed),
        relax_cells=relax_cells,
    )


def per_cell_tensors(field) -> bool:
    """Whether a field's per-cell coefficients are tensors (six per cell) rather than frictions."""
    return field.coefficients is not None and field.coefficients.shape[-1] == 6


def tensor_cost_per_length(w11, w12, w22, c, b1, b2, ux, uy):
    """Cost per metre along unit vector (ux, uy) of per-cell coefficients
    ``[w11, w12, w22, c, b1, b2]``: the weak norm ``sqrt(uᵀWu)`` plus the strong closed form
    ``s(c + ⟨b, u⟩)``; a pure unit has the other part zero, a mixed unit both (issue 7).

    Scalars, in the arithmetic of the engine's ``tensor_cost_per_length``
    (engine/costs/pricing.hpp), which the searches use: for checks and small tables.
    """
    q = w11 * ux * ux + 2.0 * w12 * ux * uy + w22 * uy * uy
    f = c + b1 * ux + b2 * uy
    weak = math.sqrt(q) if q > 0.0 else 0.0
    if f == 0.0:  # no strong part (friction maps, weak units)
        return weak
    strong = math.sqrt(f) if f > 0.0 else -math.sqrt(-f)
    return weak + strong


def cell_cost_per_length(coefficients, row, col, ux, uy):
    """Cost per metre along unit vector (ux, uy) in a cell with per-cell coefficients
    (:func:`tensor_cost_per_length`).  Coefficients of one value per cell are isotropic costs
    per metre (:func:`isotropic_costs`): the cost is that value, in every direction.
    """
    w = coefficients[row, col]
    if coefficients.shape[2] == 1:  # a friction map
        return float(w[0])
    return tensor_cost_per_length(*(float(x) for x in w[:6]), float(ux), float(uy))


# The arc-cost rules themselves (segment, origin; per-unit tables, per-cell coefficients,
# arc-slope models) are the engine's policy types (engine/costs/arc_cost.hpp); this module
# builds the tables and arrays they read.

def variant(field, tables, slope=None) -> tuple[int, bool, int]:
    """Which specialised kernel serves a field and tables: ``(rule, per-cell coefficients,
    arc-slope model code)`` (0: no model; :mod:`anisonav.search.costs.slopes`)."""
    return tables.rule, field.coefficients is not None, 0 if slope is None else slope.code


def cell_cost_range(unit_index, passable, row_class, coefficients, ground, divisor=None,
                    relax=False):
    """Least and greatest cost per metre over all passable cells, per (row class, offset)
    (``divisor``: frictions per cell crossed, :attr:`anisonav.field.Field.coefficient_divisor`;
    ``relax``: tensors by their envelope ``F**``)."""
    shape = ground.shape[:2]
    least, greatest = np.full(shape, np.inf), np.full(shape, -np.inf)
    _engine.costs_cell_cost_range(np.ascontiguousarray(unit_index),
                                  np.ascontiguousarray(passable, dtype=bool),
                                  np.ascontiguousarray(row_class, dtype=np.int32),
                                  kernel_coefficients(coefficients),
                                  np.ascontiguousarray(ground, dtype=np.float64), least, greatest,
                                  None if divisor is None else np.ascontiguousarray(divisor,
                                                                                    dtype=float),
                                  bool(relax))
    return least, greatest


def kernel_coefficients(coefficients) -> np.ndarray:
    """Per-cell coefficients as the kernels read them, C-contiguous: frictions (one value per
    cell) float32 or float64 as they are stored, six coefficients float64."""
    keep = coefficients.dtype == np.float32 and coefficients.shape[-1] == 1
    return np.ascontiguousarray(coefficients, dtype=np.float32 if keep else np.float64)


#: Stand-in for "no per-cell coefficients": the kernels then use the per-unit table.
NO_COEFFICIENTS = np.zeros((1, 1, 6))


#: Each field's per-cell arrays as the kernels read them (cell_coefficients), made once.
_CELL_COEFFICIENTS = weakref.WeakKeyDictionary()


def cell_coefficients(field):
    """The per-cell coefficients the kernels read for a field with per-cell coefficients: its
    :func:`isotropic_costs` where every passable cell is isotropic (one value per cell), else
    its six coefficients; made once per field (the searches, the graph's cost ranges and the
    coarse bounds all read the same array)."""
    if field.coefficients is None:
        return None
    if field not in _CELL_COEFFICIENTS:
        costs = isotropic_costs(field)
        _CELL_COEFFICIENTS[field] = (kernel_coefficients(field.coefficients) if costs is None
                                     else costs)
    return _CELL_COEFFICIENTS[field]


def isotropic_costs(field):
    """The cost per metre of every cell, ``(rows, cols, 1)``, when every passable cell of a
    field with per-cell coefficients is isotropic (friction maps, ``cost: {raster: NAME}``);
    else None.  The search kernels then read one value per crossed cell instead of six, and
    take no square roots: 8 bytes per cell beside the coefficients' 48.  A field's own
    frictions are returned as they are stored (float32 ones, and frictions per cell crossed,
    which the kernels divide by :attr:`~anisonav.field.Field.coefficient_divisor`)."""
    if field.coefficients is None:
        return None
    if field.coefficients.shape[-1] == 1:
        return kernel_coefficients(field.coefficients)
    out = np.empty(field.shape + (1,))
    ok = _engine.costs_isotropic_costs(np.ascontiguousarray(field.coefficients),
                                       field.passable[field.unit_index], out)
    return out if ok else None


class KernelArrays(NamedTuple):
    """The arrays every arc-cost function and search kernel takes first (a named tuple: the
    kernels read each one by name where they use it)."""

    unit_index: np.ndarray  # (rows, cols) unit of each cell
    passable: np.ndarray  # (units,) bool
    cost: np.ndarray  # (row classes, units, K) a unit's cost of each arc
    row_class: np.ndarray  # (rows,) the row's Jacobian class
    offsets: np.ndarray  # (K, 2) (dcol, drow) of each arc
    seg_ptr: np.ndarray  # (K + 1,) each arc's cells in the seg_* arrays
    seg_dcol: np.ndarray
    seg_drow: np.ndarray
    seg_frac: np.ndarray  # the share of the arc inside each of its cells
    clamp: np.ndarray
    coefficients: np.ndarray  # per-cell tensors or costs (terrain, friction maps; float32 kept)
    ground: np.ndarray  # (row classes, K, 2) each arc's ground vector
    heights: np.ndarray  # the slope rules' DEM, parameters and arc lengths
    params: np.ndarray
    lengths: np.ndarray
    divisor: np.ndarray  # (rows,) frictions per cell crossed ÷ this, or empty
    relax_cells: bool  # per-cell tensors by their strong cells' envelope F**


def kernel_arrays(field, tables, slope=None) -> KernelArrays:
    """The arrays every arc-cost function and search kernel takes first (``slope``: the
    prepared :class:`~anisonav.search.costs.slopes.SlopeArcs`, if any)."""
    coefficients = cell_coefficients(field) if field.coefficients is not None else NO_COEFFICIENTS
    heights, params, lengths = ((NO_HEIGHTS, NO_PARAMS, NO_LENGTHS) if slope is None
                                else (slope.heights, slope.params, slope.lengths))
    dense = np.ascontiguousarray  # the compiled kernels view C-contiguous arrays only
    return KernelArrays(
        dense(field.unit_index), dense(field.passable), dense(tables.cost),
        dense(field.row_class), dense(tables.offsets), tables.seg_ptr, tables.seg_dcol,
        tables.seg_drow, tables.seg_frac, tables.clamp, dense(coefficients), dense(tables.ground),
        dense(heights), dense(params), dense(lengths), coefficient_divisor(field),
        bool(tables.relax_cells),
    )
