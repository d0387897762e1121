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

from .._jit import njit
from .arcs import (
    ORIGIN,
    SEGMENT,
    arc_head,
    origin_cell_cost,
    origin_cell_rwalk_cost,
    origin_cell_tobler_cost,
    origin_cell_vf_cost,
    origin_table_cost,
    origin_table_rwalk_cost,
    origin_table_tobler_cost,
    origin_table_vf_cost,
    reduced_cost,
    segment_cell_cost,
    segment_cell_rwalk_cost,
    segment_cell_tobler_cost,
    segment_cell_vf_cost,
    segment_table_cost,
    segment_table_rwalk_cost,
    segment_table_tobler_cost,
    segment_table_vf_cost,
)
from .slopes import RWALK, TOBLER, VERTICAL_FACTOR

_UNSEEN, _CLOSED = -1, -2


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


@njit(cache=True, nogil=True, inline="always")
def goals_left(goals, u, remaining):
    """Goals still unsettled once cell u settles (each cell settles once, so counting is exact)."""
    for g in range(goals.shape[0]):
        if goals[g] == u:
            remaining -= 1
    return remaining


@njit(cache=True, nogil=True, inline="always")
def goal_positions(goals, cols, jac):
    """Ground positions ``J @ (col, row)`` of goal cells, for the heuristic."""
    goal_xy = np.empty((goals.shape[0], 2))
    for g in range(goals.shape[0]):
        gc, gr = goals[g] % cols, goals[g] // cols
        goal_xy[g, 0] = jac[0, 0] * gc + jac[0, 1] * gr
        goal_xy[g, 1] = jac[1, 0] * gc + jac[1, 1] * gr
    return goal_xy


@njit(cache=True, nogil=True, inline="always")
def heuristic(v, cols, jac, goal_xy, hscale):
    if hscale <= 0.0:
        return 0.0
    col = v % cols
    row = v // cols
    x = jac[0, 0] * col + jac[0, 1] * row
    y = jac[1, 0] * col + jac[1, 1] * row
    best = np.inf
    for g in range(goal_xy.shape[0]):
        d = np.sqrt((goal_xy[g, 0] - x) ** 2 + (goal_xy[g, 1] - y) ** 2)
        if d < best:
            best = d
    return hscale * best


@njit(nogil=True, inline="always")
def _dijkstra(inside_cost, arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
              parent, limit):
    """Shortest reduced distances from the ``starts`` into ``dist``; arriving offsets into
    ``parent``.  Start ``i`` is seeded with the reduced distance ``seeds[i]`` (a multi-source
    search: 0 for a single start; the potential's value at each start otherwise), its parent
    left at -1.

    The search stops when the least key in the queue exceeds ``limit`` (``inf``: never): every
    cell whose key is at most ``limit`` is then settled, the others are not final.

    ``inside_cost(arrays, row, col, k)`` costs an arc whose head is inside the raster.

    ``lower[c, k]`` bounds every reduced cost of offset k from below: an arc that could not
    improve its head even at that cost is skipped without being costed.  Returns the number of
    settled cells.  ``goals`` empty: the whole reachable field.
    """
    unit_index, row_class, offsets = arrays.unit_index, arrays.row_class, arrays.offsets
    rows, cols = unit_index.shape
    n = rows * cols
    pos = np.full(n, _UNSEEN, dtype=np.int32)
    capacity = 1024
    key = np.empty(capacity, dtype=np.float64)
    node = np.empty(capacity, dtype=np.int32)
    goal_xy = goal_positions(goals, cols, jac)
    remaining = goals.shape[0]
    size = 0
    for i in range(starts.shape[0]):  # every start seeded at its own (reduced) cost
        s = np.int64(starts[i])
        if not seeds[i] < dist[s]:
            continue
        dist[s] = seeds[i]
        f = seeds[i] + heuristic(s, cols, jac, goal_xy, hscale)
        if pos[s] == _UNSEEN:
            if size == capacity:
                capacity *= 2
                key2 = np.empty(capacity, dtype=np.float64)
                node2 = np.empty(capacity, dtype=np.int32)
                key2[:size] = key[:size]
                node2[:size] = node[:size]
                key, node = key2, node2
            size += 1
            _sift_up(key, node, pos, size - 1, f, s)
        else:
            _sift_up(key, node, pos, pos[s], f, s)
    settled = 0
    n_offsets = offsets.shape[0]
    while size > 0:
        if key[0] > limit:
            break
        u = np.int64(node[0])
        size -= 1
        if size > 0:
            _sift_down(key, node, pos, 0, size, key[size], node[size])
        pos[u] = _CLOSED
        settled += 1
        if remaining > 0:
            remaining = goals_left(goals, u, remaining)
            if remaining == 0:
                break
        row = u // cols
        col = u % cols
        du = dist[u]
        klass = row_class[row]
        for k in range(n_offsets):
            v = arc_head(offsets, rows, cols, row, col, k)
            if v < 0 or pos[v] == _CLOSED or not du + lower[klass, k] < dist[v]:
                continue  # settled, or hopeless: decided before costing the arc
            w = reduced_cost(inside_cost, arrays, potential, klass, row, col, k)
            if w == np.inf:
                continue
            nd = du + w
            if nd < dist[v]:
                dist[v] = nd
                parent[v] = k
                f = nd + heuristic(v, cols, jac, goal_xy, hscale)
                if pos[v] == _UNSEEN:
                    if size == capacity:
                        capacity *= 2
                        key2 = np.empty(capacity, dtype=np.float64)
                        node2 = np.empty(capacity, dtype=np.int32)
                        key2[:size] = key[:size]
                        node2[:size] = node[:size]
                        key, node = key2, node2
                    size += 1
                    _sift_up(key, node, pos, size - 1, f, v)
                else:
                    _sift_up(key, node, pos, pos[v], f, v)
    return settled


# One cached kernel per arc-cost variant (a kernel taking the cost function as an argument
# would be recompiled by every process: numba cannot cache such signatures).

@njit(cache=True, nogil=True)
def _dijkstra_segment_table(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
                  parent, limit=np.inf):
    return _dijkstra(segment_table_cost, arrays, potential, lower, starts, seeds, goals, hscale,
                     jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_origin_table(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
                  parent, limit=np.inf):
    return _dijkstra(origin_table_cost, arrays, potential, lower, starts, seeds, goals, hscale,
                     jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_segment_cell(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
                  parent, limit=np.inf):
    return _dijkstra(segment_cell_cost, arrays, potential, lower, starts, seeds, goals, hscale,
                     jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_origin_cell(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
                  parent, limit=np.inf):
    return _dijkstra(origin_cell_cost, arrays, potential, lower, starts, seeds, goals, hscale,
                     jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_segment_table_rwalk(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
        parent, limit=np.inf):
    return _dijkstra(segment_table_rwalk_cost, arrays, potential, lower, starts, seeds, goals, hscale, jac,
                     dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_segment_table_tobler(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
        parent, limit=np.inf):
    return _dijkstra(segment_table_tobler_cost, arrays, potential, lower, starts, seeds, goals, hscale, jac,
                     dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_segment_table_vf(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
        parent, limit=np.inf):
    return _dijkstra(segment_table_vf_cost, arrays, potential, lower, starts, seeds, goals, hscale, jac,
                     dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_origin_table_rwalk(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
        parent, limit=np.inf):
    return _dijkstra(origin_table_rwalk_cost, arrays, potential, lower, starts, seeds, goals, hscale, jac,
                     dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_origin_table_tobler(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
        parent, limit=np.inf):
    return _dijkstra(origin_table_tobler_cost, arrays, potential, lower, starts, seeds, goals, hscale, jac,
                     dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_origin_table_vf(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
        parent, limit=np.inf):
    return _dijkstra(origin_table_vf_cost, arrays, potential, lower, starts, seeds, goals, hscale, jac,
                     dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_segment_cell_rwalk(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
        parent, limit=np.inf):
    return _dijkstra(segment_cell_rwalk_cost, arrays, potential, lower, starts, seeds, goals, hscale, jac,
                     dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_segment_cell_tobler(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
        parent, limit=np.inf):
    return _dijkstra(segment_cell_tobler_cost, arrays, potential, lower, starts, seeds, goals, hscale, jac,
                     dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_segment_cell_vf(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
        parent, limit=np.inf):
    return _dijkstra(segment_cell_vf_cost, arrays, potential, lower, starts, seeds, goals, hscale, jac,
                     dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_origin_cell_rwalk(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
        parent, limit=np.inf):
    return _dijkstra(origin_cell_rwalk_cost, arrays, potential, lower, starts, seeds, goals, hscale, jac,
                     dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_origin_cell_tobler(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
        parent, limit=np.inf):
    return _dijkstra(origin_cell_tobler_cost, arrays, potential, lower, starts, seeds, goals, hscale, jac,
                     dist, parent, limit)


@njit(cache=True, nogil=True)
def _dijkstra_origin_cell_vf(arrays, potential, lower, starts, seeds, goals, hscale, jac, dist,
        parent, limit=np.inf):
    return _dijkstra(origin_cell_vf_cost, arrays, potential, lower, starts, seeds, goals, hscale, jac,
                     dist, parent, limit)


#: The Dijkstra / A* kernel of each variant, keyed like :func:`anisonav.search.arcs.variant`.
DIJKSTRA = {
    (SEGMENT, False, 0): _dijkstra_segment_table,
    (ORIGIN, False, 0): _dijkstra_origin_table,
    (SEGMENT, True, 0): _dijkstra_segment_cell,
    (ORIGIN, True, 0): _dijkstra_origin_cell,
    (SEGMENT, False, RWALK): _dijkstra_segment_table_rwalk,
    (SEGMENT, False, TOBLER): _dijkstra_segment_table_tobler,
    (SEGMENT, False, VERTICAL_FACTOR): _dijkstra_segment_table_vf,
    (ORIGIN, False, RWALK): _dijkstra_origin_table_rwalk,
    (ORIGIN, False, TOBLER): _dijkstra_origin_table_tobler,
    (ORIGIN, False, VERTICAL_FACTOR): _dijkstra_origin_table_vf,
    (SEGMENT, True, RWALK): _dijkstra_segment_cell_rwalk,
    (SEGMENT, True, TOBLER): _dijkstra_segment_cell_tobler,
    (SEGMENT, True, VERTICAL_FACTOR): _dijkstra_segment_cell_vf,
    (ORIGIN, True, RWALK): _dijkstra_origin_cell_rwalk,
    (ORIGIN, True, TOBLER): _dijkstra_origin_cell_tobler,
    (ORIGIN, True, VERTICAL_FACTOR): _dijkstra_origin_cell_vf,
}


def dijkstra(arrays, variant, potential, lower, starts, seeds, goals, hscale, jac, dist, parent,
             limit=np.inf) -> int:
    """Dijkstra / A* of a variant (:func:`anisonav.search.arcs.variant`) on the heap: reduced
    distances into ``dist``, arriving offsets into ``parent``; the number of settled cells."""
    return int(DIJKSTRA[variant](arrays, potential, lower, starts, seeds, goals, hscale, jac,
                                 dist, parent, limit))
