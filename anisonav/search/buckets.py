"""Dinitz's bucket queue: exact Dijkstra without a heap when every arc costs at least Δ > 0.

Buckets of width ``Δ ≤ min arc cost`` partition the tentative distances.  A cell in the lowest
non-empty bucket is final, because any arc out of its bucket-mates adds at least Δ and so
lands in a later bucket (Dinitz 1978; Dial's algorithm for real weights).  Cells of one bucket
can therefore be settled in any fixed order: here first in, first out.  Inserting, moving and
removing a cell are O(1) on doubly linked lists, against O(log n) sifts in a binary heap.

The buckets live on a ring of ``B > max arc / Δ + 1`` slots, enough to hold every queued cell
at once.  Search state per cell: ``dist`` 8 bytes, ``parent`` 1, the links 8 and a state byte.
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
from .dijkstra import goal_positions, goals_left, heuristic
from .slopes import RWALK, TOBLER, VERTICAL_FACTOR

_UNSEEN, _QUEUED, _SETTLED = 0, 1, 2


@njit(cache=True, nogil=True, inline="always")
def _queue_starts(starts, seeds, start_keys, order, pending, queued, current, width, ring, dist,
                  parent, state, nxt, prv, head, tail):
    """Queue the pending starts whose bucket lies within the ring above ``current`` (a start
    already reached at no more than its seed is left as it is); ``(pending, queued)``."""
    while pending < starts.shape[0]:
        i = order[pending]
        bucket = np.int64(start_keys[i] / width)
        if bucket >= current + ring:
            break
        pending += 1
        v = np.int64(starts[i])
        if state[v] == _SETTLED or not seeds[i] < dist[v]:
            continue
        if state[v] == _QUEUED:
            old = np.int64((dist[v] + start_keys[i] - seeds[i]) / width) % ring
            if prv[v] >= 0:
                nxt[prv[v]] = nxt[v]
            else:
                head[old] = nxt[v]
            if nxt[v] >= 0:
                prv[nxt[v]] = prv[v]
            else:
                tail[old] = prv[v]
        else:
            queued += 1
            state[v] = _QUEUED
        dist[v] = seeds[i]
        parent[v] = -1
        slot = bucket % ring
        nxt[v] = -1
        prv[v] = tail[slot]
        if tail[slot] >= 0:
            nxt[tail[slot]] = v
        else:
            head[slot] = v
        tail[slot] = v
    return pending, queued


@njit(nogil=True, inline="always")
def _bucket_search(inside_cost, arrays, potential, lower, width, ring, starts, seeds, goals,
                   hscale, jac, dist, parent, limit):
    """Shortest reduced distances from the ``starts`` (each seeded with ``seeds[i]``), stopping
    once every goal is settled, or once the lowest non-empty bucket starts above ``limit``
    (every key ≤ ``limit`` settled).

    Cells are queued by ``dist + h``, ``h`` the A* heuristic of :mod:`.dijkstra` scaled by
    ``hscale`` (0: plain Dijkstra); every arc must raise that key by at least ``width``.
    Starts are queued lazily, in the order of their keys, once their bucket is within the ring
    (the seeds of several starts may lie further apart than the ring spans).
    Returns the number of settled cells.  ``goals`` empty: the whole reachable field.
    """
    unit_index, row_class, offsets = arrays.unit_index, arrays.row_class, arrays.offsets
    rows, cols = unit_index.shape
    n = rows * cols
    goal_xy = goal_positions(goals, cols, jac)
    state = np.zeros(n, dtype=np.uint8)
    nxt = np.empty(n, dtype=np.int32)
    prv = np.empty(n, dtype=np.int32)
    head = np.full(ring, -1, dtype=np.int32)
    tail = np.full(ring, -1, dtype=np.int32)
    remaining = goals.shape[0]
    n_starts = starts.shape[0]
    start_keys = np.empty(n_starts)
    for i in range(n_starts):
        start_keys[i] = seeds[i] + heuristic(np.int64(starts[i]), cols, jac, goal_xy, hscale)
    order = np.argsort(start_keys, kind="mergesort")
    pending = 0  # starts order[:pending] are queued (or were dominated)
    current = np.int64(start_keys[order[0]] / width)
    queued = 0  # ``current``: absolute index of the lowest bucket that may be non-empty
    pending, queued = _queue_starts(starts, seeds, start_keys, order, pending, queued, current,
                                    width, ring, dist, parent, state, nxt, prv, head, tail)
    settled = 0
    n_offsets = offsets.shape[0]
    while queued > 0 or pending < n_starts:
        if queued == 0:  # the next start lies beyond the ring: jump to it
            current = max(current, np.int64(start_keys[order[pending]] / width))
            pending, queued = _queue_starts(starts, seeds, start_keys, order, pending, queued,
                                            current, width, ring, dist, parent, state, nxt, prv,
                                            head, tail)
            continue
        slot = current % ring
        while head[slot] < 0:
            current += 1
            slot = current % ring
            if pending < n_starts:
                pending, queued = _queue_starts(starts, seeds, start_keys, order, pending,
                                                queued, current, width, ring, dist, parent,
                                                state, nxt, prv, head, tail)
        if current * width > limit:
            break
        u = np.int64(head[slot])
        head[slot] = nxt[u]
        if nxt[u] >= 0:
            prv[nxt[u]] = -1
        else:
            tail[slot] = -1
        queued -= 1
        state[u] = _SETTLED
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
            if v < 0 or state[v] == _SETTLED or not du + lower[klass, k] < dist[v]:
                continue
            w = reduced_cost(inside_cost, arrays, potential, klass, row, col, k)
            if w == np.inf:
                continue
            nd = du + w
            if not nd < dist[v]:
                continue
            hv = heuristic(v, cols, jac, goal_xy, hscale)
            if state[v] == _QUEUED:  # unlink v from its old bucket
                old = np.int64((dist[v] + hv) / width) % ring
                if prv[v] >= 0:
                    nxt[prv[v]] = nxt[v]
                else:
                    head[old] = nxt[v]
                if nxt[v] >= 0:
                    prv[nxt[v]] = prv[v]
                else:
                    tail[old] = prv[v]
            else:
                queued += 1
                state[v] = _QUEUED
            dist[v] = nd
            parent[v] = k
            slot = np.int64((nd + hv) / width) % ring
            nxt[v] = -1
            prv[v] = tail[slot]
            if tail[slot] >= 0:
                nxt[tail[slot]] = v
            else:
                head[slot] = v
            tail[slot] = v
    return settled


# One cached kernel per arc-cost variant (see anisonav.search.dijkstra).

@njit(cache=True, nogil=True)
def _buckets_segment_table(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
                  jac, dist, parent, limit=np.inf):
    return _bucket_search(segment_table_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_origin_table(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
                  jac, dist, parent, limit=np.inf):
    return _bucket_search(origin_table_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_segment_cell(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
                  jac, dist, parent, limit=np.inf):
    return _bucket_search(segment_cell_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_origin_cell(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
                  jac, dist, parent, limit=np.inf):
    return _bucket_search(origin_cell_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_segment_table_rwalk(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
        jac, dist, parent, limit=np.inf):
    return _bucket_search(segment_table_rwalk_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_segment_table_tobler(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
        jac, dist, parent, limit=np.inf):
    return _bucket_search(segment_table_tobler_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_segment_table_vf(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
        jac, dist, parent, limit=np.inf):
    return _bucket_search(segment_table_vf_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_origin_table_rwalk(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
        jac, dist, parent, limit=np.inf):
    return _bucket_search(origin_table_rwalk_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_origin_table_tobler(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
        jac, dist, parent, limit=np.inf):
    return _bucket_search(origin_table_tobler_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_origin_table_vf(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
        jac, dist, parent, limit=np.inf):
    return _bucket_search(origin_table_vf_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_segment_cell_rwalk(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
        jac, dist, parent, limit=np.inf):
    return _bucket_search(segment_cell_rwalk_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_segment_cell_tobler(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
        jac, dist, parent, limit=np.inf):
    return _bucket_search(segment_cell_tobler_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_segment_cell_vf(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
        jac, dist, parent, limit=np.inf):
    return _bucket_search(segment_cell_vf_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_origin_cell_rwalk(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
        jac, dist, parent, limit=np.inf):
    return _bucket_search(origin_cell_rwalk_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_origin_cell_tobler(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
        jac, dist, parent, limit=np.inf):
    return _bucket_search(origin_cell_tobler_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


@njit(cache=True, nogil=True)
def _buckets_origin_cell_vf(arrays, potential, lower, width, ring, starts, seeds, goals, hscale,
        jac, dist, parent, limit=np.inf):
    return _bucket_search(origin_cell_vf_cost, arrays, potential, lower, width, ring, starts, seeds,
                          goals, hscale, jac, dist, parent, limit)


#: The bucket-queue kernel of each variant, keyed like :func:`anisonav.search.arcs.variant`.
BUCKETS = {
    (SEGMENT, False, 0): _buckets_segment_table,
    (ORIGIN, False, 0): _buckets_origin_table,
    (SEGMENT, True, 0): _buckets_segment_cell,
    (ORIGIN, True, 0): _buckets_origin_cell,
    (SEGMENT, False, RWALK): _buckets_segment_table_rwalk,
    (SEGMENT, False, TOBLER): _buckets_segment_table_tobler,
    (SEGMENT, False, VERTICAL_FACTOR): _buckets_segment_table_vf,
    (ORIGIN, False, RWALK): _buckets_origin_table_rwalk,
    (ORIGIN, False, TOBLER): _buckets_origin_table_tobler,
    (ORIGIN, False, VERTICAL_FACTOR): _buckets_origin_table_vf,
    (SEGMENT, True, RWALK): _buckets_segment_cell_rwalk,
    (SEGMENT, True, TOBLER): _buckets_segment_cell_tobler,
    (SEGMENT, True, VERTICAL_FACTOR): _buckets_segment_cell_vf,
    (ORIGIN, True, RWALK): _buckets_origin_cell_rwalk,
    (ORIGIN, True, TOBLER): _buckets_origin_cell_tobler,
    (ORIGIN, True, VERTICAL_FACTOR): _buckets_origin_cell_vf,
}

#: Largest ring of buckets worth using (max arc / Δ); beyond it the binary heap serves better.
MAX_RING = 1 << 16

#: Share of the A* heuristic used with buckets: a full one could leave arcs that do not raise
#: the key at all (Δ = 0); this share keeps Δ ≥ (1 − share) × the least reduced arc cost.
HEURISTIC_SHARE = 0.9


def bucket_search(arrays, variant, potential, lower, width, ring, starts, seeds, goals, hscale,
                  jac, dist, parent, limit=np.inf) -> int:
    """Dijkstra / A* of a variant on Dinitz's bucket queue of ``ring`` buckets of ``width``:
    reduced distances into ``dist``, arriving offsets into ``parent``; the settled cells."""
    return int(BUCKETS[variant](arrays, potential, lower, width, ring, starts, seeds, goals,
                                hscale, jac, dist, parent, limit))
