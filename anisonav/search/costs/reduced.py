"""The reduced graph: the potential that makes a field's arcs non-negative, and its bounds.

For a field, its arc tables and its arc-slope model (if any), :func:`reduce_graph` finds the
linear potential ``ℓ`` maximising the least reduced cost per metre ``m`` over the stencil's
directions and the units present (:func:`~anisonav.model.loops.max_margin_potential`), and
derives what every search of the field reuses: each offset's reduction ``⟨ℓ, g_k⟩``, lower and
upper bounds of its reduced arcs, whether Dijkstra is exact on them (``m ≥ 0``), the A*
heuristic's scale, and the bucket rings.  Built once per planner; a frozen value.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...model.loops import max_margin_potential
from ..exact.buckets import HEURISTIC_SHARE, MAX_RING
from .arcs import cell_coefficients, cell_cost_range


@dataclass(frozen=True, eq=False)
class ReducedGraph:
    """A field's arcs reduced by a potential, and the bounds the searches prune with.

    Attributes
    ----------
    potential : (2,) float64
        ``ℓ`` (per metre east, north); zeros where none is used.
    reduction : (C, K) float64
        ``⟨ℓ, g_k⟩`` taken off every arc of offset k in row class c.
    lower, greatest_arc : (C, K) float64
        Least (≥ 0, shaded by rounding) and greatest reduced cost of each offset's arcs.
    least, greatest : (C, K) float64
        Least and greatest cost per metre of the cells present, per offset.
    margin : float
        The least reduced cost per metre (``-inf`` when Dijkstra is not exact).
    exact_dijkstra : bool
        Every reduced arc is ≥ 0: Dijkstra (and A*) are exact; else label-correcting.
    hscale : float
        The A* heuristic's cost per metre (0: no heuristic).
    rings : dict
        ``{astar: (width, slots)}`` of the bucket queue for plain Dijkstra (False) and for A*
        with :data:`~anisonav.search.exact.buckets.HEURISTIC_SHARE` of the heuristic (True); ``(0, 0)``
        where buckets do not serve.
    """

    potential: np.ndarray
    reduction: np.ndarray
    lower: np.ndarray
    greatest_arc: np.ndarray
    least: np.ndarray
    greatest: np.ndarray
    margin: float
    exact_dijkstra: bool
    hscale: float
    rings: dict

    @property
    def uses_buckets(self) -> bool:
        """Whether whole-field searches run on Dinitz's bucket queue (else a binary heap)."""
        return self.exact_dijkstra and self.rings[False][1] > 0


def cost_range_per_length(field, tables):
    """Least and greatest cost per metre over the cells present, per (row class, offset)."""
    if field.coefficients is not None:
        least, greatest = cell_cost_range(field.unit_index, field.passable, field.row_class,
                                          cell_coefficients(field), tables.ground,
                                          field.coefficient_divisor, tables.relax_cells)
    else:
        usable = field.present & field.passable
        per_length = tables.unit_costs_per_length()[:, usable, :]
        least, greatest = per_length.min(axis=1), per_length.max(axis=1)
    if tables.clamp:
        least, greatest = np.maximum(least, 0.0), np.maximum(greatest, 0.0)
    return least, greatest


def tolerance_per_metre(least) -> float:
    """The rounding a margin of zero may carry."""
    return 1e-12 * max(1.0, float(np.abs(least).max()))


def _potential(field, tables, least):
    if field.uniform:
        ell, margin = max_margin_potential(tables.directions[0], least[0])
        return np.asarray(ell, dtype=float), float(margin)
    # Per-row geometry (geographic rasters): no exact linear potential; plain costs.
    return np.zeros(2), float(least.min())


def _without_slope(tables, least, greatest, potential, margin, length):
    exact = margin >= -tolerance_per_metre(least)
    reduction = tables.ground @ potential  # (C, K): ⟨ℓ, g_k⟩
    # Least reduced cost of each offset's arcs, for pruning hopeless relaxations.
    lower = np.maximum(length * least - reduction, 0.0) * (1.0 - 1e-12)
    greatest_arc = length * greatest - reduction
    return potential, reduction, lower, greatest_arc, margin, bool(exact)


def _with_slope(tables, slope, least, greatest, potential, margin, length):
    """The units' reduced costs scaled by ``λ`` plus the model's reduced part (additive
    models), or the units' costs times the vertical factor (no potential)."""
    tol = tolerance_per_metre(least)
    if slope.scale is None or tables.clamp or slope.scale == 0.0:
        potential = np.zeros(2)
    if slope.scale is None:  # vertical factor: m·w ≥ 0 iff every unit costs ≥ 0
        exact = bool(least.min() >= -tol) or tables.clamp
        tensor_low = np.maximum(length * least, 0.0)
        lower = slope.lower * tensor_low
        greatest_arc = slope.greatest * np.maximum(length * greatest, 0.0)
    else:
        lam = slope.scale
        potential = lam * potential
        exact = slope.exact and (lam == 0.0 or tables.clamp or margin >= -tol)
        reduction = tables.ground @ potential
        tensor_low = np.maximum(lam * length * least - reduction, 0.0)
        lower = tensor_low + np.maximum(slope.lower, 0.0)
        greatest_arc = lam * length * greatest - reduction + slope.greatest
    reduction = tables.ground @ potential
    if tables.clamp:
        lower = np.zeros_like(lower)  # a clamped arc may cost 0
    lower = lower * (1.0 - 1e-12)
    margin = float((lower / length).min()) if exact else -np.inf
    return potential, reduction, lower, greatest_arc, margin, bool(exact)


def _bucket_ring(lower, greatest_arc, length, hscale):
    """Width Δ and ring size of Dinitz's bucket queue (0, 0: unusable).

    Every arc raises a cell's key ``dist + hscale·|X_goal − X|`` by at least
    ``lower − hscale·|g|`` (the triangle inequality) and at most ``greatest + hscale·|g|``.
    """
    width = float((lower - hscale * length).min()) * (1.0 - 1e-9)
    greatest = float((greatest_arc + hscale * length).max())
    if not (width > 0.0 and np.isfinite(greatest)) or greatest / width + 2 > MAX_RING:
        return 0.0, 0
    return width, int(np.ceil(greatest / width)) + 2


def reduce_graph(field, tables, slope=None) -> ReducedGraph:
    """The :class:`ReducedGraph` of a field's arc tables (and arc-slope model, if any)."""
    least, greatest = cost_range_per_length(field, tables)
    potential, margin = _potential(field, tables, least)
    length = np.linalg.norm(tables.ground, axis=-1)
    if slope is None:
        reduced = _without_slope(tables, least, greatest, potential, margin, length)
    else:
        reduced = _with_slope(tables, slope, least, greatest, potential, margin, length)
    potential, reduction, lower, greatest_arc, margin, exact = reduced
    hscale = margin * (1.0 - 1e-9) if field.uniform and margin > 0 else 0.0
    rings = {False: _bucket_ring(lower, greatest_arc, length, 0.0),
             True: _bucket_ring(lower, greatest_arc, length, HEURISTIC_SHARE * hscale)}
    return ReducedGraph(potential=potential, reduction=reduction, lower=lower,
                        greatest_arc=greatest_arc, least=least, greatest=greatest, margin=margin,
                        exact_dijkstra=exact, hscale=hscale, rings=rings)


# -- the potentials added back, and the cap on reduced keys -------------------------------

def height_gain(field, slope) -> float:
    """``k + α``: the descent gain and the search's height potential, per metre of rise."""
    alpha = slope.alpha if slope is not None else 0.0
    return float(field.descent_gain) + alpha


def start_seeds(graph, field, slope, starts):
    """The starts' reduced costs (each start costs 0: less the potentials taken off the
    search, relative to the first start), shifted by their least, and that shift."""
    if len(starts) == 1:
        return np.zeros(1), 0.0
    cells = np.asarray(starts, dtype=np.int64)
    drow = (cells[:, 0] - cells[0, 0]).astype(float)
    dcol = (cells[:, 1] - cells[0, 1]).astype(float)
    value = np.zeros(len(cells))
    if graph.potential.any():
        alpha, beta = graph.potential @ field.jacobians[0]
        value += alpha * dcol + beta * drow
    gain = height_gain(field, slope)
    if gain:
        heights = field.heights
        value += gain * (heights[cells[:, 0], cells[:, 1]] - heights[tuple(cells[0])])
    seeds = -value
    shift = float(seeds.min())
    return seeds - shift, shift


def unreduce(graph, field, slope, dist, start, shift=0.0):
    """Add the potentials back: ``D = D_reduced + ⟨ℓ, X − X_start⟩ + k·(h − h_start)``
    (``+ α·(h − h_start)`` with an arc-slope model's height potential, ``+ shift`` of the
    seeds of several starts, ``start`` the first)."""
    if shift:
        dist += shift
    if field.descent_gain:
        heights = field.heights
        dist += field.descent_gain * (heights - heights[start])
    if slope is not None and slope.alpha:
        heights = field.heights
        dist += slope.alpha * (heights - heights[start])
    if not graph.potential.any():
        return dist
    jac = field.jacobians[0]
    alpha, beta = graph.potential @ jac  # per column step, per row step
    rows, cols = dist.shape
    dist += alpha * (np.arange(cols) - start[1])[None, :]
    dist += beta * (np.arange(rows) - start[0])[:, None]
    return dist


def key_limit(graph, field, slope, max_cost, starts, shift=0.0) -> float:
    """The bound on reduced keys beyond which no cell costs at most ``max_cost``:
    ``max_cost − shift − min_v φ(v)``, ``φ`` the potential added back by :func:`unreduce`
    (relative to the first start; ``shift`` that of the seeds of several starts)."""
    if max_cost is None:
        return np.inf
    start = starts[0]
    rows, cols = field.shape
    least = 0.0
    if graph.potential.any():
        alpha, beta = graph.potential @ field.jacobians[0]
        least += min(alpha * -start[1], alpha * (cols - 1 - start[1]))
        least += min(beta * -start[0], beta * (rows - 1 - start[0]))
    gain = height_gain(field, slope)
    if gain:
        heights = field.heights
        least += min(gain * (float(heights.min()) - float(heights[start])),
                     gain * (float(heights.max()) - float(heights[start])))
    limit = max_cost - shift - least
    return limit + 1e-9 * max(abs(limit), abs(max_cost), 1.0)  # rounding: keep C itself
