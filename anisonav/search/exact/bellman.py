"""Label-correcting search for arcs of any sign, with negative-loop detection.

Bellman–Ford–Moore with a FIFO queue and Tarjan's subtree disassembly (Cherkassky & Goldberg,
*Negative-cycle detection algorithms*, 1996: "BFCT").  The shortest-path tree is kept as a
threaded preorder list (a cell follows its parent, so a subtree is the run of cells after its
root whose parents lie in it: no depths needed).  When a cell ``v`` improves, its subtree is cut
out of the tree (its labels are stale; its cells are dropped from the queue) and if the scanning
cell ``u`` lies in that subtree, the tree path ``v → … → u`` plus the arc ``u → v`` is a loop of
negative cost: reported at once, in ``O(n)`` per disassembly amortised.

Search state per cell: ``dist`` 8 bytes, ``parent`` 1, the thread (next, prev) 8, the FIFO 4
and two flags: 23 bytes.

**A cost cap** (``max_cost``: ``limit``, a bound on reduced labels beyond which no cell is
within the cap).  Arcs may be negative here, so a label above ``limit`` can still lead to a cell
below it; but a least-cost path is simple, and a simple path leaves each cell at most once, so
its reduced cost is at least ``slack``, the sum over the cells of their cheapest outgoing arc's
reduced cost where that is negative.  A relaxation to a label above ``limit − slack`` can thus
lead to no cell within the cap, and is not made: the search stops at the cap plus the largest
gain any simple path can make.  A pass over the arcs of the cells that may have a negative one
computes ``slack``, once per prepared graph (:data:`SLACK`; the planner passes the cells near
units with a negative reduced arc, and prunes nothing where those are many: the bound would
be loose, and the pass as dear as a search).  The bound is tight only where gaining cells are
few (its size grows with their number): there most of the map beyond the cap is never
labelled.  Cells within the
cap keep their exact labels: every label on their least-cost path is at most
``limit − slack``.  A negative loop with a cell the search reaches within the cap is still
reported (going round it from there keeps labels below ``limit − slack``, since each part of
it is a simple path); one reachable only beyond the cap is not looked for.
"""
from __future__ import annotations

import numpy as np

from ... import _engine
from ..choices import ORIGIN

NO_LOOP = -1


def label_correcting(arrays, variant, potential, starts, seeds, tolerance, dist, parent,
                     bound=np.inf):
    """The label-correcting search of a variant: ``(u, k)``, ``u == NO_LOOP`` when the
    distances in ``dist`` are final, else the arc closing a negative loop."""
    return _engine.exact_label_correcting(arrays, variant, potential, starts, seeds,
                                          float(tolerance), dist, parent, float(bound))


def simple_path_slack(arrays, variant, potential, candidates) -> float:
    """The least reduced cost a simple path can have (module docstring), over the cells of the
    boolean mask ``candidates``."""
    return _engine.exact_slack(arrays, variant, potential,
                               np.ascontiguousarray(candidates, dtype=bool))


def gaining_cells(field, tables, slope, reduction):
    """The cells whose arcs may have a negative reduced cost (those near a unit with one),
    or None when they are many (a quarter of the map: the bound would be loose and its pass
    as dear as a search) or not known from the tables (per-cell coefficients, arc-slope
    models)."""
    if field.coefficients is not None or slope is not None:
        return None
    fractions = np.add.reduceat(tables.seg_frac, tables.seg_ptr[:-1]) \
        if tables.rule != ORIGIN else np.ones(len(tables.offsets))
    if not np.allclose(fractions, 1.0, rtol=0, atol=1e-12):
        return None  # an arc's cost is then not a mean of its units' (never expected)
    reduced = tables.cost - reduction[:, None, :]  # (C, U, K): whole arcs in a unit
    gaining = (reduced < 0).any(axis=(0, 2)) & field.passable
    mask = gaining[field.unit_index]
    radius = int(np.abs(tables.offsets).max())  # an arc crosses cells this close to its start
    for axis in (0, 1):
        grown = mask.copy()
        for step in range(1, radius + 1):
            lead = [slice(None)] * 2
            lag = [slice(None)] * 2
            lead[axis], lag[axis] = slice(step, None), slice(None, -step)
            grown[tuple(lag)] |= mask[tuple(lead)]
            grown[tuple(lead)] |= mask[tuple(lag)]
        mask = grown
    if mask.sum() > 0.25 * mask.size:
        return None
    return mask


def least_simple_path_cost(planner) -> float:
    """The least reduced cost a simple path of the planner's graph can have (-inf: no cheap
    bound, the gaining cells being many or unknown)."""
    candidates = gaining_cells(planner.field, planner.tables, planner.slope,
                               planner.graph.reduction)
    if candidates is None:
        return -np.inf
    return float(simple_path_slack(planner.arrays, planner.variant, planner.graph.reduction,
                                   candidates))


def label_cap(limit, slack) -> float:
    """The cap on reduced labels for a cap ``limit`` on the reported ones: ``limit − slack``,
    kept a hair above by rounding (the cells within ``limit`` must stay); inf without one."""
    if limit == np.inf or slack == -np.inf:
        return np.inf
    bound = limit - slack
    return bound + 1e-9 * max(abs(bound), abs(slack), 1.0)


def negative_loop(planner, cells):
    """A loop of negative cost reachable from ``cells`` (anywhere if none) in the planner's
    graph, or None."""
    from .accounting import loop_of

    rows, cols = planner.field.shape
    dist = np.full(rows * cols, np.inf)
    parent = np.full(rows * cols, -1, dtype=np.int8)
    nodes = np.array([r * cols + c for r, c in cells], dtype=np.int64)
    u, k = label_correcting(planner.arrays, planner.variant, planner.graph.reduction, nodes,
                            np.zeros(len(nodes)), planner.arc_tolerance(), dist, parent)
    return None if u == NO_LOOP else loop_of(planner, u, k, parent)
