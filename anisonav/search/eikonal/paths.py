"""Paths from an eikonal field: back-tracking along its characteristics, costed exactly.

Every cell the solver reached knows its upwind point ``y + p`` (an edge of the stencil
polygon and the parameter ``t``).  A path is traced from the goal back to the start by steps
of ``STEP`` cells along the upwind direction interpolated bilinearly between the four cells
around the current point (the discrete characteristic, Sethian 1999 §"back-propagation").
Within the exact source patch it ends with the straight segment to the start.  A step whose
segment would touch an impassable cell is replaced by the cell's own upwind move (to the cell
centre, then to its upwind point), which the solver only allowed through passable cells; so no
path crosses an impassable cell.

The path's cost is its exact line integral over the cells it crosses (per-cell costs are
constant inside a cell), so the GeoJSON cost is the cost of the returned polyline, and it
agrees with the field's value at the goal to the solver's accuracy.
"""
from __future__ import annotations

import numpy as np

from ... import _engine

#: Back-tracking step, in cells.
STEP = 0.5


def segment_passable(unit_index, passable, r0, c0, r1, c1):
    """Whether every cell the segment (r0, c0)–(r1, c1) crosses with positive length is passable."""
    return _engine.eikonal_segment_passable(unit_index, passable, float(r0), float(c0), float(r1),
                                            float(c1))


def trace(dist, edge, tpar, offsets, unit_index, passable, start_r, start_c, goal_r, goal_c,
          step, max_steps, nearest):
    """Back-track from the goal to the start: ``(points (N, 2) as (row, col), ok)``.

    ``nearest``: follow the upwind direction of the cell containing the point instead of the
    bilinear blend of the four around it (sharper in features a few cells wide).
    """
    points = np.empty((int(max_steps) + 4, 2))
    n, ok = _engine.eikonal_trace(dist, edge, tpar, offsets, unit_index, passable, int(start_r),
                                  int(start_c), int(goal_r), int(goal_c), float(step),
                                  int(max_steps), bool(nearest), points)
    return points[:n], ok


def polyline_cost(points, unit_index, unit_co, cell_co, per_cell, row_class, jacs, n_units,
                  relax_cells=False):
    """Exact line integral of the per-cell cost (``relax_cells``: strong cells by their convex
    envelope, as the march prices them) along a polyline of (row, col) points.

    Returns per-unit ground lengths and costs, ``(lengths (U,), costs (U,))``.
    """
    lengths = np.zeros(n_units)
    costs = np.zeros(n_units)
    _engine.eikonal_polyline_cost(np.asarray(points, dtype=float), unit_index, unit_co,
                                  cell_co if per_cell else None, row_class, jacs, lengths, costs,
                                  bool(relax_cells))
    return lengths, costs


def simplify(points, unit_index, passable, tolerance=1e-3):
    """Drop vertices within ``tolerance`` cells of the line through their neighbours.

    A vertex stays when the shortcut would touch an impassable cell.
    """
    if len(points) <= 2:
        return points
    keep = [0]
    for i in range(1, len(points) - 1):
        a, b, c = points[keep[-1]], points[i], points[i + 1]
        ab, ac = b - a, c - a
        cross = abs(ab[0] * ac[1] - ab[1] * ac[0]) / max(np.hypot(*ac), 1e-300)
        if cross > tolerance or not segment_passable(unit_index, passable, a[0], a[1], c[0], c[1]):
            keep.append(i)
    keep.append(len(points) - 1)
    return points[keep]
