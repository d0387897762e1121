"""A* on reduced costs with the coarse heuristic of :mod:`.coarse`, inside a corridor of blocks.

The kernel is the binary-heap search of :mod:`.dijkstra` with two changes: the heuristic is the
coarse bound ``h`` (computed once per cell, on first sight, and kept), and cells of blocks outside
the corridor — or whose bound is +inf, which proves they reach no goal — are never queued.
``weight > 1`` turns it into weighted A* (``g + weight·h``): not exact, but a quick feasible path
whose cost is an upper bound for the corridor (:mod:`.corridor`).

With ``weight = 1`` the heuristic is consistent, so every cell is closed once at its final
distance and the result is exact (see :mod:`.coarse`).  Ties: the heap orders equal keys by cell
index, as the plain search does, but the keys differ from its keys, so where several paths share
the optimal cost this search may return another one of them than the plain A*.

Search state per cell: ``dist`` 8 bytes, ``parent`` 1, heap position 4, cached bound 8.
"""
from __future__ import annotations

import numpy as np

from .._jit import njit
from .arcs import (
    ORIGIN,
    SEGMENT,
    origin_cell_cost,
    origin_table_cost,
    reduced_cost,
    segment_cell_cost,
    segment_table_cost,
)
from .coarse import cell_bound, portal_table
from .dijkstra import _sift_down, _sift_up, goals_left

_UNSEEN, _CLOSED = -1, -2


@njit(nogil=True, inline="always")
def _bound(hcache, v, r, c, cols, rho, points, metric, delta, k, along, rows, phi, sides, src_rows,
           src_cols, ids):
    h = hcache[v]
    if np.isnan(h):
        h = cell_bound(rho, points, metric, delta, k, along, rows, cols, phi, sides, src_rows,
                       src_cols, ids, r, c)
        hcache[v] = h
    return h


@njit(nogil=True, inline="always")
def _bounded(inside_cost, arrays, potential, lower, start, goals, weight, rho, points, metric,
             delta, k, along, phi, sides, src_rows, src_cols, allowed, dist, parent, hcache):
    """A* from ``start`` until every goal is closed; returns the number of closed cells."""
    unit_index, row_class, offsets = arrays[0], arrays[3], arrays[4]
    rows, cols = unit_index.shape
    n = rows * cols
    pos = np.full(n, _UNSEEN, dtype=np.int32)
    capacity = 1024
    key = np.empty(capacity, dtype=np.float64)
    node = np.empty(capacity, dtype=np.int32)
    ids = portal_table(rho.shape[0], rho.shape[1], rows, cols, k, along)
    remaining = goals.shape[0]
    dist[start] = 0.0
    block_row = (np.arange(rows) // k).astype(np.int32)  # no integer division per arc
    block_col = (np.arange(cols) // k).astype(np.int32)
    h0 = _bound(hcache, start, start // cols, start % cols, cols, rho, points, metric, delta, k,
                along, rows, phi, sides,
                src_rows, src_cols, ids)
    if not h0 < np.inf:
        return 0
    _sift_up(key, node, pos, 0, weight * h0, start)
    size = 1
    settled = 0
    n_offsets = offsets.shape[0]
    while size > 0:
        u = np.int64(node[0])
        size -= 1
        if size > 0:
            _sift_down(key, node, pos, 0, size, key[size], node[size])
        pos[u] = _CLOSED
        settled += 1
        remaining = goals_left(goals, u, remaining)
        if remaining == 0:
            break
        row = u // cols
        col = u % cols
        du = dist[u]
        klass = row_class[row]
        for kk in range(n_offsets):
            r2 = row + offsets[kk, 1]
            c2 = col + offsets[kk, 0]
            if r2 < 0 or r2 >= rows or c2 < 0 or c2 >= cols:
                continue
            v = r2 * cols + c2
            if pos[v] == _CLOSED or not du + lower[klass, kk] < dist[v]:
                continue
            if not allowed[block_row[r2], block_col[c2]]:
                continue
            w = reduced_cost(inside_cost, arrays, potential, klass, row, col, kk)
            if w == np.inf:
                continue
            nd = du + w
            if nd < dist[v]:
                h = _bound(hcache, v, r2, c2, cols, rho, points, metric, delta, k, along, rows, phi,
                           sides, src_rows, src_cols, ids)
                if not h < np.inf:
                    continue  # proven to reach no goal
                dist[v] = nd
                parent[v] = kk
                f = nd + weight * h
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


# One cached kernel per arc-cost variant (see anisonav.search.dijkstra).

@njit(cache=True, nogil=True)
def _bounded_segment_table(arrays, potential, lower, start, goals, weight, rho, points, metric,
                           delta, k, along, phi, sides, src_rows, src_cols, allowed, dist, parent, hcache):
    return _bounded(segment_table_cost, arrays, potential, lower, start, goals, weight, rho,
                    points, metric, delta, k, along, phi, sides, src_rows, src_cols, allowed, dist, parent,
                    hcache)


@njit(cache=True, nogil=True)
def _bounded_origin_table(arrays, potential, lower, start, goals, weight, rho, points, metric,
                          delta, k, along, phi, sides, src_rows, src_cols, allowed, dist, parent, hcache):
    return _bounded(origin_table_cost, arrays, potential, lower, start, goals, weight, rho,
                    points, metric, delta, k, along, phi, sides, src_rows, src_cols, allowed, dist, parent,
                    hcache)


@njit(cache=True, nogil=True)
def _bounded_segment_cell(arrays, potential, lower, start, goals, weight, rho, points, metric,
                          delta, k, along, phi, sides, src_rows, src_cols, allowed, dist, parent, hcache):
    return _bounded(segment_cell_cost, arrays, potential, lower, start, goals, weight, rho,
                    points, metric, delta, k, along, phi, sides, src_rows, src_cols, allowed, dist, parent,
                    hcache)


@njit(cache=True, nogil=True)
def _bounded_origin_cell(arrays, potential, lower, start, goals, weight, rho, points, metric,
                         delta, k, along, phi, sides, src_rows, src_cols, allowed, dist, parent, hcache):
    return _bounded(origin_cell_cost, arrays, potential, lower, start, goals, weight, rho,
                    points, metric, delta, k, along, phi, sides, src_rows, src_cols, allowed, dist, parent,
                    hcache)


#: The bounded A* kernel of each variant, keyed like :func:`anisonav.search.arcs.variant`.
BOUNDED = {
    (SEGMENT, False, False): _bounded_segment_table,
    (ORIGIN, False, False): _bounded_origin_table,
    (SEGMENT, True, False): _bounded_segment_cell,
    (ORIGIN, True, False): _bounded_origin_cell,
}


def run_bounded(kernel, arrays, reduction, lower, start_node, goal_nodes, bound, allowed,
                weight=1.0):
    """Run a :data:`BOUNDED` kernel; returns ``(dist, parent, settled)`` as flat arrays."""
    rows, cols = bound.grid.shape
    dist = np.full(rows * cols, np.inf)
    parent = np.full(rows * cols, -1, dtype=np.int8)
    hcache = np.full(rows * cols, np.nan)
    g = bound.grid
    settled = kernel(arrays, reduction, lower, int(start_node), goal_nodes, float(weight), g.rho,
                     g.points, g.metric, g.delta, g.k, g.along, bound.phi, bound.sides,
                     bound.sources[:, 0].copy(), bound.sources[:, 1].copy(), allowed, dist,
                     parent, hcache)
    return dist, parent, int(settled)
