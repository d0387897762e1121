"""Dijkstra / A* on non-negative (reduced) arc costs, on the engine's binary heap.

Reduced costs ``w − π[k]`` come from the linear potential of :mod:`anisonav.model.loops`; they
are ≥ 0 by construction, so Dijkstra is exact on them.  With goals, the search stops once all
are settled and uses the admissible, consistent heuristic ``h(v) = m · min_goal |X_goal − X_v|``
(``m`` the least reduced cost per metre).  Ties in the queue go to the lower cell index.

Search state per cell: ``dist`` (8 bytes), ``parent`` (1 byte, the arriving offset) and the heap
position (4 bytes); the heap itself holds only the frontier and grows on demand.  The kernel is
``engine/exact/dijkstra.hpp``, one template over the arc-cost variants.
"""
from __future__ import annotations

import numpy as np

from ... import _engine

#: No fast path: every arc is priced by its rule.
NO_FAST_ARCS = (np.zeros(0, dtype=np.uint8), np.zeros((1, 1, 1)))


def dijkstra(arrays, variant, potential, lower, starts, seeds, goals, hscale, jac, dist, parent,
             limit=np.inf, fast=NO_FAST_ARCS) -> int:
    """Dijkstra / A* of a variant (:func:`anisonav.search.costs.arcs.variant`) on the heap: reduced
    distances into ``dist``, arriving offsets into ``parent``; the number of settled cells.

    ``fast``: ``(uniform, costs)`` of :func:`anisonav.search.astar.bounded.fast_arcs`, the cells
    whose arcs all lie in one unit priced from a table (the same bits as the rule)."""
    return _engine.exact_dijkstra(arrays, variant, potential, lower, starts, seeds, goals,
                                  float(hscale), jac, dist, parent, float(limit), *fast)
