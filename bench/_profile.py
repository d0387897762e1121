"""A profile of the engine's Dijkstra kernel: how much of a search is arc-cost evaluation.

For every cell it settles, the engine's Dijkstra tests the raster bounds and then costs the arc
through its arc-cost function (the specialised one that ``kernel_args`` passes first, or
``inside_arc_cost`` in older versions).  Here the same call is made for *every* arc of the map
in a plain compiled loop with no queue, which isolates the arc-cost share of a search.

``specialised_all_arcs`` computes exactly the same sums with a hand-written segment-rule,
per-unit-table loop without run-time branches: a reference for what the arithmetic alone costs
(an engine with a run-time ``rule`` / per-cell-coefficient branch in the inner loop was 10×
slower than it).  It is not engine code.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from anisonav.search import arcs as _arcs

#: The engine's arc-cost function for arcs whose head is inside the raster, for engine versions
#: whose ``kernel_args`` does not start with the (specialised) arc-cost function itself.
ENGINE_ARC_COST = getattr(_arcs, "inside_arc_cost", _arcs.arc_cost)


def _layout(args):
    """``(callee, offset)``: how to call the engine's arc cost with ``kernel_args``.

    Newer engines put the specialised arc-cost function first (``args[0]``) and the arrays
    after it; older ones pass only arrays to ``inside_arc_cost``.
    """
    if isinstance(args[0], np.ndarray):
        return None, 0
    return args[0], 1


def engine_function_name(args) -> str:
    callee, _ = _layout(args)
    return getattr(callee if callee is not None else ENGINE_ARC_COST, "__name__", "?")


def engine_all_arcs_kernel(args):
    """A compiled loop over every (cell, offset) calling the engine's arc-cost function the
    way its Dijkstra does (bounds test, then the inside-the-raster cost).

    Generated for the number and layout of the arguments ``kernel_args`` returns, because numba
    cannot inline a call made with ``*args``.
    """
    n_args = len(args)
    callee, first = _layout(args)
    names = ", ".join(f"a{i}" for i in range(n_args))
    if callee is None:
        call = f"ARC_COST({names}, row, col, k)"
    else:
        call = "a0(" + ", ".join(f"a{i}" for i in range(1, n_args)) + ", row, col, k)"
    src = f'''
def engine_all_arcs({names}):
    rows, cols = a{first}.shape
    offsets = a{first + 4}
    total = 0.0
    count = 0
    for row in range(rows):
        for col in range(cols):
            for k in range(offsets.shape[0]):
                row2 = row + offsets[k, 1]
                col2 = col + offsets[k, 0]
                if row2 < 0 or row2 >= rows or col2 < 0 or col2 >= cols:
                    continue
                w = {call}
                if w != np.inf:
                    total += w
                    count += 1
    return total, count
'''
    scope = {"np": np, "ARC_COST": ENGINE_ARC_COST}
    exec(compile(src, "<bench engine_all_arcs>", "exec"), scope)  # noqa: S102 (fixed template)
    return njit(scope["engine_all_arcs"])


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
