"""Dijkstra / A* on non-negative (reduced) arc costs, as one compiled kernel.

Reduced costs ``w − π[k]`` come from the linear potential of :mod:`anisonav.model.loops`; they
are ≥ 0 by construction, so Dijkstra is exact on them.  With goals, the search stops once all
are settled and uses the admissible, consistent heuristic ``h(v) = m · min_goal |X_goal − X_v|``
(``m`` the least reduced cost per metre).  Ties in the queue go to the lower cell index.

Search state per cell: ``dist`` (8 bytes), ``parent`` (1 byte, the arriving offset) and the heap
position (4 bytes); the heap itself holds only the frontier and grows on demand.
"""
from __future__ import annotations

import numpy as np

from .. import _engine
from .._jit import njit

_UNSEEN, _CLOSED = -1, -2

# The numba heap below serves the eikonal kernels, not yet compiled ahead of time; the
# searches of this module run in anisonav._engine.


@njit(cache=True, nogil=True, inline="always")
def _before(fa, va, fb, vb):
    """Queue order: smaller key first, then the lower cell index (the fixed tie-break rule)."""
    return fa < fb or (fa == fb and va < vb)


@njit(cache=True, nogil=True, inline="always")
def _sift_up(key, node, pos, i, f, v):
    """Place (f, v) at hole i or above, moving larger parents down (one write per level)."""
    while i > 0:
        up = (i - 1) >> 1
        if not _before(f, v, key[up], node[up]):
            break
        key[i] = key[up]
        node[i] = node[up]
        pos[node[i]] = i
        i = up
    key[i] = f
    node[i] = v
    pos[v] = i


@njit(cache=True, nogil=True, inline="always")
def _sift_down(key, node, pos, i, size, f, v):
    """Place (f, v) at hole i or below, moving smaller children up."""
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        best = left
        if left + 1 < size and _before(key[left + 1], node[left + 1], key[left], node[left]):
            best = left + 1
        if not _before(key[best], node[best], f, v):
            break
        key[i] = key[best]
        node[i] = node[best]
        pos[node[i]] = i
        i = best
    key[i] = f
    node[i] = v
    pos[v] = i


def dijkstra(arrays, variant, potential, lower, starts, seeds, goals, hscale, jac, dist, parent,
             limit=np.inf) -> int:
    """Dijkstra / A* of a variant (:func:`anisonav.search.arcs.variant`) on the heap: reduced
    distances into ``dist``, arriving offsets into ``parent``; the number of settled cells."""
    return _engine.exact_dijkstra(arrays, variant, potential, lower, starts, seeds, goals,
                                  float(hscale), jac, dist, parent, float(limit))
