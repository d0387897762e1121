"""What a path or a loop found by a search costs, unit by unit, on the compiled arc costs.

The searches return parents (the arc reaching each cell); here they become cells, and every arc
of a path is priced again by the very rule the search used (``segment_rule`` or ``origin_rule``
of :mod:`anisonav.search.costs.arcs`: one implementation of each rule), this time keeping the ground
length and cost each piece of the arc spends in its unit.  Tracing a path back is a Python loop over the path's cells, never
over the raster.
"""
from __future__ import annotations

import numpy as np

from ... import _engine
from ..results import NegativeLoop, Path, UnitShare

__all__ = ["trace", "arc_indices", "account", "path_of", "path_along", "loop_of"]


def trace(parent, offsets, start, goal) -> np.ndarray:
    """``(N, 2)`` cells from ``start`` to ``goal`` following the back-directions ``parent``
    (``start`` None: back to the first cell without a parent, the start of a search from
    several starts that reached the goal)."""
    cells = [goal]
    while (cells[-1] != start) if start is not None else parent[cells[-1]] >= 0:
        r, c = cells[-1]
        k = parent[r, c]
        cells.append((r - int(offsets[k, 1]), c - int(offsets[k, 0])))
    return np.array(cells[::-1], dtype=np.int64).reshape(-1, 2)


def arc_indices(offsets, cells) -> np.ndarray:
    """The stencil index of each step ``cells[i] → cells[i + 1]``."""
    steps = np.diff(np.asarray(cells, dtype=np.int64), axis=0)  # (drow, dcol)
    radius = int(np.abs(offsets).max())
    side = 2 * radius + 1
    table = np.full(side * side, -1, dtype=np.int64)
    table[(offsets[:, 1] + radius) * side + offsets[:, 0] + radius] = np.arange(len(offsets))
    ks = table[(steps[:, 0] + radius) * side + steps[:, 1] + radius]
    if (ks < 0).any():
        raise ValueError("consecutive cells that no arc of the stencil joins")
    return ks


def account(variant, arrays, field, cells):
    """``(shares (U, 2), clamped_gain, clamped_arcs, total, slope_cost)`` of the arcs along
    ``cells`` priced by the arc costs of ``variant`` (:func:`anisonav.search.costs.arcs.variant`;
    ``slope_cost``: the arc-slope model's own terms, 0 without one)."""
    cells = np.ascontiguousarray(cells, dtype=np.int64).reshape(-1, 2)
    ks = arc_indices(arrays.offsets, cells)
    shares = np.zeros((len(field.names), 2))
    gain, arcs, total, slope = _engine.exact_account(arrays, variant, cells[:-1], ks, shares)
    return shares, float(gain), int(arcs), float(total), float(slope)


def path_of(planner, start, goal, parent) -> Path:
    """The :class:`Path` from ``start`` to ``goal`` in a search's ``parent`` array, accounted
    (``start`` None: from whichever start of a multi-source search reached the goal)."""
    return path_along(planner, trace(parent, planner.tables.offsets, start, goal))


def path_along(planner, cells) -> Path:
    """The :class:`Path` through ``cells`` (``(N, 2)`` row, col; consecutive cells joined by
    arcs of the stencil), accounted."""
    field = planner.field
    start, goal = tuple(int(v) for v in cells[0]), tuple(int(v) for v in cells[-1])
    shares, clamped_gain, clamped_arcs, _, slope_cost = account(
        planner.variant, planner.arrays, field, cells)
    lengths, costs = shares[:, 0], shares[:, 1]
    per_unit = {field.names[u]: UnitShare(float(lengths[u]), float(costs[u]))
                for u in np.nonzero(lengths > 0)[0]}
    elevation = 0.0
    if field.descent_gain:
        heights = field.heights
        elevation = float(field.descent_gain * (heights[goal] - heights[start]))
    return Path(
        start=start, goal=goal, cells=cells, xy=field.cell_xy(cells[:, 0], cells[:, 1]),
        cost=float(costs.sum() + clamped_gain + elevation + slope_cost),
        length=float(lengths.sum()), per_unit=per_unit, clamped_gain=clamped_gain,
        clamped_arcs=clamped_arcs, elevation_cost=elevation, slope_cost=slope_cost,
    )


def loop_of(planner, u, k, parent) -> NegativeLoop:
    """The loop a label-correcting search found: the arc ``u → u + offsets[k]`` closes the chain
    of parents from its head back to ``u``."""
    field = planner.field
    cols = field.shape[1]
    offsets = planner.tables.offsets
    flat_parent = parent.reshape(-1)
    head = (u // cols + int(offsets[k, 1])) * cols + u % cols + int(offsets[k, 0])
    nodes = [u]
    while nodes[-1] != head:
        p = int(flat_parent[nodes[-1]])
        x = nodes[-1]
        nodes.append((x // cols - int(offsets[p, 1])) * cols + x % cols - int(offsets[p, 0]))
    nodes = nodes[::-1]  # head ... u, then the arc u -> head closes it
    cells = np.array([(n // cols, n % cols) for n in nodes], dtype=np.int64)
    closed = np.concatenate([cells, cells[:1]])
    _, _, _, total, _ = account(planner.variant, planner.arrays, field, closed)
    units = []
    for r, c in cells.tolist():
        name = field.names[int(field.unit_index[r, c])]
        if name not in units:
            units.append(name)
    return NegativeLoop(cells=cells, xy=field.cell_xy(cells[:, 0], cells[:, 1]), units=units,
                        cost=total)
