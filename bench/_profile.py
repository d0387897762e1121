"""A profile of the engine's Dijkstra kernel: how much of a search is arc-cost evaluation.

For every cell it settles, the engine's Dijkstra tests the raster bounds and then costs the arc
through the arc-cost function of its variant (here ``arcs.segment_table_cost``).  Here the same
call is made for *every* arc of the map in a plain compiled loop with no queue, which isolates
the arc-cost share of a search.

``specialised_all_arcs`` computes exactly the same sums with a hand-written segment-rule,
per-unit-table loop without run-time branches: a reference for what the arithmetic alone costs
(an engine with a run-time ``rule`` / per-cell-coefficient branch in the inner loop was 10×
slower than it).  It is not engine code.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from anisonav.search import arcs as _arcs


@njit(cache=True)
def engine_all_arcs(arrays):
    """Every arc once through the engine's segment-rule, per-unit-table arc-cost function,
    after the same bounds test its Dijkstra makes."""
    unit_index, offsets = arrays[0], arrays[4]
    rows, cols = unit_index.shape
    total = 0.0
    count = 0
    for row in range(rows):
        for col in range(cols):
            for k in range(offsets.shape[0]):
                row2 = row + offsets[k, 1]
                col2 = col + offsets[k, 0]
                if row2 < 0 or row2 >= rows or col2 < 0 or col2 >= cols:
                    continue
                w = _arcs.segment_table_cost(arrays, row, col, k)
                if w != np.inf:
                    total += w
                    count += 1
    return total, count


ENGINE_FUNCTION = "arcs.segment_table_cost"


@njit(cache=True, inline="always")
def _segment_cost(unit_index, passable, cost, seg_ptr, seg_drow, seg_dcol, seg_frac, row, col, k):
    w = 0.0
    for s in range(seg_ptr[k], seg_ptr[k + 1]):
        unit = unit_index[row + seg_drow[s], col + seg_dcol[s]]
        if not passable[unit]:
            return np.inf
        w += seg_frac[s] * cost[0, unit, k]
    return w


@njit(cache=True)
def specialised_all_arcs(unit_index, passable, cost, offsets, seg_ptr, seg_dcol, seg_drow,
                         seg_frac):
    """The same sums: segment rule, per-unit table, one row class, no run-time rule flags."""
    rows, cols = unit_index.shape
    total = 0.0
    count = 0
    for row in range(rows):
        for col in range(cols):
            for k in range(offsets.shape[0]):
                row2 = row + offsets[k, 1]
                col2 = col + offsets[k, 0]
                if row2 < 0 or row2 >= rows or col2 < 0 or col2 >= cols:
                    continue
                w = _segment_cost(unit_index, passable, cost, seg_ptr, seg_drow, seg_dcol,
                                  seg_frac, row, col, k)
                if w != np.inf:
                    total += w
                    count += 1
    return total, count
