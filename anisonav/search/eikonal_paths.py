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

from .._jit import njit
from .eikonal import FROM_START, NO_EDGE, _cell_cost, edge_ends

#: Back-tracking step, in cells.
STEP = 0.5


@njit(cache=True, nogil=True)
def _cuts(r0, c0, r1, c1):
    """Sorted parameters in [0, 1] where the segment crosses cell boundaries (k + 1/2)."""
    nr = int(abs(np.floor(r1 + 0.5) - np.floor(r0 + 0.5))) + 1
    nc = int(abs(np.floor(c1 + 0.5) - np.floor(c0 + 0.5))) + 1
    cuts = np.empty(nr + nc + 2)
    n = 0
    cuts[n] = 0.0
    cuts[n + 1] = 1.0
    n = 2
    for a, b in ((r0, r1), (c0, c1)):
        if a == b:
            continue
        lo, hi = min(a, b), max(a, b)
        k = np.floor(lo + 0.5) + 0.5
        while k < hi:
            if k > lo:
                cuts[n] = (k - a) / (b - a)
                n += 1
            k += 1.0
    return np.sort(cuts[:n])


@njit(cache=True, nogil=True)
def segment_passable(unit_index, passable, r0, c0, r1, c1):
    """Whether every cell the segment (r0, c0)–(r1, c1) crosses with positive length is passable."""
    rows, cols = unit_index.shape
    cuts = _cuts(r0, c0, r1, c1)
    for i in range(cuts.shape[0] - 1):
        if cuts[i + 1] - cuts[i] <= 1e-12:
            continue
        m = 0.5 * (cuts[i] + cuts[i + 1])
        r = int(np.floor(r0 + m * (r1 - r0) + 0.5))
        c = int(np.floor(c0 + m * (c1 - c0) + 0.5))
        if r < 0 or r >= rows or c < 0 or c >= cols or not passable[unit_index[r, c]]:
            return False
    return True


@njit(cache=True, nogil=True, inline="always")
def _upwind(dist, edge, tpar, offsets, start_r, start_c, r, c):
    """Unit upwind direction (drow, dcol) of cell (r, c), or (0, 0) if it has none."""
    e = edge[r, c]
    if not np.isfinite(dist[r, c]) or e == NO_EDGE:
        return 0.0, 0.0
    if e == FROM_START:
        dr, dc = float(start_r - r), float(start_c - c)
    else:
        e, ea = edge_ends(e, offsets.shape[0])
        t = tpar[r, c]
        dc = offsets[e, 0] + t * (offsets[ea, 0] - offsets[e, 0])
        dr = offsets[e, 1] + t * (offsets[ea, 1] - offsets[e, 1])
    n = np.sqrt(dr * dr + dc * dc)
    return dr / n, dc / n


@njit(cache=True, nogil=True)
def trace(dist, edge, tpar, offsets, unit_index, passable, start_r, start_c, goal_r, goal_c,
          step, max_steps, nearest):
    """Back-track from the goal to the start: ``(points (N, 2) as (row, col), ok)``.

    ``nearest``: follow the upwind direction of the cell containing the point instead of the
    bilinear blend of the four around it (sharper in features a few cells wide).
    """
    rows, cols = unit_index.shape
    pts = np.empty((max_steps + 4, 2))
    pts[0, 0], pts[0, 1] = goal_r, goal_c
    n = 1
    x_r, x_c = float(goal_r), float(goal_c)
    while n < max_steps:
        yr = int(np.floor(x_r + 0.5))
        yc = int(np.floor(x_c + 0.5))
        if yr == start_r and yc == start_c or edge[yr, yc] == FROM_START:
            if segment_passable(unit_index, passable, x_r, x_c, start_r, start_c):
                pts[n, 0], pts[n, 1] = start_r, start_c
                return pts[:n + 1], True
        # bilinear weights of the four cells around x
        r0 = int(np.floor(x_r))
        c0 = int(np.floor(x_c))
        fr, fc = x_r - r0, x_c - c0
        vr, vc, wsum = 0.0, 0.0, 0.0
        for i in range(2):
            for j in range(2):
                r, c = r0 + i, c0 + j
                if r < 0 or r >= rows or c < 0 or c >= cols:
                    continue
                w = (fr if i else 1.0 - fr) * (fc if j else 1.0 - fc)
                if nearest:
                    w = 1.0 if (r == yr and c == yc) else 0.0
                if w <= 0.0:
                    continue
                ur, uc = _upwind(dist, edge, tpar, offsets, start_r, start_c, r, c)
                if ur == 0.0 and uc == 0.0:
                    continue
                vr += w * ur
                vc += w * uc
                wsum += w
        norm = np.sqrt(vr * vr + vc * vc)
        moved = False
        if wsum > 0.0 and norm > 1e-6 * wsum:
            nr, nc = x_r + step * vr / norm, x_c + step * vc / norm
            if segment_passable(unit_index, passable, x_r, x_c, nr, nc):
                x_r, x_c = nr, nc
                moved = True
        if not moved:
            # the cell's own upwind move: to its centre, then to its upwind point
            e = edge[yr, yc]
            if e < 0:
                return pts[:n], False
            if x_r != yr or x_c != yc:
                pts[n, 0], pts[n, 1] = yr, yc
                n += 1
            e, ea = edge_ends(e, offsets.shape[0])
            t = tpar[yr, yc]
            x_c = yc + offsets[e, 0] + t * (offsets[ea, 0] - offsets[e, 0])
            x_r = yr + offsets[e, 1] + t * (offsets[ea, 1] - offsets[e, 1])
        pts[n, 0], pts[n, 1] = x_r, x_c
        n += 1
    return pts[:n], False


@njit(cache=True, nogil=True)
def polyline_cost(points, unit_index, unit_co, cell_co, per_cell, row_class, jacs, n_units):
    """Exact line integral of the per-cell cost along a polyline of (row, col) points.

    Returns per-unit ground lengths and costs, ``(lengths (U,), costs (U,))``.
    """
    lengths = np.zeros(n_units)
    costs = np.zeros(n_units)
    for i in range(points.shape[0] - 1):
        r0, c0 = points[i, 0], points[i, 1]
        r1, c1 = points[i + 1, 0], points[i + 1, 1]
        cuts = _cuts(r0, c0, r1, c1)
        for j in range(cuts.shape[0] - 1):
            share = cuts[j + 1] - cuts[j]
            if share <= 0.0:
                continue
            m = 0.5 * (cuts[j] + cuts[j + 1])
            r = int(np.floor(r0 + m * (r1 - r0) + 0.5))
            c = int(np.floor(c0 + m * (c1 - c0) + 0.5))
            jac = jacs[row_class[r]]
            dx = share * (jac[0, 0] * (c1 - c0) + jac[0, 1] * (r1 - r0))
            dy = share * (jac[1, 0] * (c1 - c0) + jac[1, 1] * (r1 - r0))
            f, _, _ = _cell_cost(unit_index, unit_co, cell_co, per_cell, r, c, dx, dy)
            u = unit_index[r, c]
            lengths[u] += np.sqrt(dx * dx + dy * dy)
            costs[u] += f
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
