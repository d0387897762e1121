"""Bidirectional A* on two threads: forward from the start, backward from the goal, exact.

Both searches run on one reduced graph (the *average potential* of Ikeda et al. and Goldberg &
Harrelson): with ``h_t`` the coarse bound towards the goal and ``h_s`` the one towards the start
(:mod:`.coarse`), both consistent, ``p = share·(h_t − h_s)/2`` changes every arc's reduced cost
``w`` to ``w' = w − p(u) + p(v) ≥ (1 − share)·w``, in both directions.  The forward search runs
Dijkstra on ``w'`` from the start (keys ``g_f(v) + p(v) − p(s)``), the backward one on the
reversed arcs from the goal (keys ``g_b(v) − p(v) + p(t)``), each on Dinitz's bucket queue
(:mod:`.buckets`).  ``μ``, the least ``g_f(v) + g_b(v)`` seen, is the cost of a real path.

Stopping rule (bidirectional Dijkstra's): once ``top_f + top_b + p(s) − p(t) ≥ μ``, ``top`` the
lower edge of each search's lowest non-empty bucket, no path cheaper than ``μ`` exists.  Proof:
on an optimal path ``P`` of cost ``C < μ`` every vertex ``v`` has ``k*_f(v) + k*_b(v) =
C − p(s) + p(t) < top_f + top_b``, so one of its keys is below its search's top: ``v`` was
scanned by that search.  ``s`` is scanned forward and ``t`` backward, so some arc ``(x, y)`` of
``P`` has ``x`` scanned forward and ``y`` scanned backward; scanning ``x`` left
``g_f(y) ≤ g*_f(x) + w(x, y)``, and ``g_b(y) = g*_b(y)``: ``g_f(y) + g_b(y) = C``.

The two searches are numba kernels that release the GIL, one per thread.  They share ``μ`` and
each one's top through a small array; a stale value read from the other thread only delays the
stop (tops only grow, ``μ`` only falls).  Exactness does not rest on these racy reads: once
both threads are joined, :func:`meeting` takes the least ``g_f + g_b`` over all cells, which by
the argument above is ``C`` — the path runs forward to that cell and backward from it.

Search state: two of everything the one-way search keeps (``dist``, ``parent``, the bucket
links, a state byte), and the two cached bounds ``h_t``, ``h_s`` shared by both threads.
"""
from __future__ import annotations

import threading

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
from .coarse import cell_bound

# Slots of the array the two threads share.
_MU_F, _MU_B, _TOP_F, _TOP_B, _STOP = 0, 1, 2, 3, 4


@njit(nogil=True, inline="always")
def _cached(cache, v, r, c, rho, metric, k, bound):
    h = cache[v]
    if np.isnan(h):  # both threads may compute it: the same value, written whole
        geom, spos, val, src_rows, src_cols = bound
        h = cell_bound(rho, metric, k, geom, spos, val, src_rows, src_cols, r, c)
        cache[v] = h
    return h


@njit(nogil=True, inline="always")
def _side(inside_cost, arrays, potential, lower, queue, backward, source, target, grid,
          bound_t, bound_s, allowed, dist, parent, cache_t, cache_s, other, shared, uniform,
          ucost):
    """One direction of the search (``backward``: over reversed arcs, from the goal).

    ``parent[v]``: forward, the offset that reached ``v``; backward, the offset of the arc
    from ``v`` towards the goal.  Returns the number of cells scanned.
    """
    unit_index, row_class, offsets = arrays.unit_index, arrays.row_class, arrays.offsets
    width, ring, share = queue
    rho, metric, k = grid
    rows, cols = unit_index.shape
    n = rows * cols
    fast = uniform.shape[0] == (n + 7) >> 3  # one bit per cell (uniform_cells)
    state = np.zeros(n, dtype=np.uint8)  # 0 unseen, 1 queued, 2 closed
    nxt = np.empty(n, dtype=np.int32)
    prv = np.empty(n, dtype=np.int32)
    head = np.full(ring, -1, dtype=np.int32)
    tail = np.full(ring, -1, dtype=np.int32)
    block_row = (np.arange(rows) // k).astype(np.int32)
    block_col = (np.arange(cols) // k).astype(np.int32)
    sign, mine, theirs, my_top, their_top = 1.0, _MU_F, _MU_B, _TOP_F, _TOP_B
    s, t = source, target
    if backward:
        sign, mine, theirs, my_top, their_top = -1.0, _MU_B, _MU_F, _TOP_B, _TOP_F
        s, t = target, source
    ps = 0.5 * share * (_cached(cache_t, s, s // cols, s % cols, rho, metric, k, bound_t)
                        - _cached(cache_s, s, s // cols, s % cols, rho, metric, k, bound_s))
    pt = 0.5 * share * (_cached(cache_t, t, t // cols, t % cols, rho, metric, k, bound_t)
                        - _cached(cache_s, t, t // cols, t % cols, rho, metric, k, bound_s))
    if not (np.isfinite(ps) and np.isfinite(pt)):
        shared[_STOP] = 1.0
        return 0
    base = pt if backward else ps  # the key of the search's own source is 0
    offset = ps - pt  # cost of a path = key_f + key_b + offset
    dist[source] = 0.0
    state[source] = 1
    nxt[source] = -1
    prv[source] = -1
    head[0] = source
    tail[0] = source
    current = np.int64(0)
    queued = 1
    scanned = 0
    n_offsets = offsets.shape[0]
    mu = np.inf  # this side's least g_f + g_b (published in shared[mine] when it falls)
    checked = np.int64(-1)
    while queued > 0:
        slot = current % ring
        while head[slot] < 0:
            current += 1
            slot = current % ring
        if current != checked:  # the shared slots are read and written once per bucket only
            checked = current
            shared[my_top] = current * width
            if shared[_STOP] != 0.0:
                break
            if current * width + shared[their_top] + offset >= min(mu, shared[theirs]):
                shared[_STOP] = 1.0
                break
        u = np.int64(head[slot])
        head[slot] = nxt[u]
        if nxt[u] >= 0:
            prv[nxt[u]] = -1
        else:
            tail[slot] = -1
        queued -= 1
        state[u] = 2
        if u == target:
            shared[_STOP] = 1.0
            break
        scanned += 1
        row = u // cols
        col = u % cols
        du = dist[u]
        for kk in range(n_offsets):
            if backward:  # the arc x → u of offset kk, costed at its tail x
                r2 = row - offsets[kk, 1]
                c2 = col - offsets[kk, 0]
                if r2 < 0 or r2 >= rows or c2 < 0 or c2 >= cols:
                    continue
                v = r2 * cols + c2
                klass = row_class[r2]
                if state[v] == 2 or not allowed[block_row[r2], block_col[c2]]:
                    continue
                if fast and (uniform[v >> 3] >> (v & 7)) & 1 == 1:
                    nd = du + ucost[klass, unit_index[r2, c2], kk]
                else:
                    if not du + lower[klass, kk] < dist[v]:
                        continue
                    w = reduced_cost(inside_cost, arrays, potential, klass, r2, c2, kk)
                    if w == np.inf:
                        continue
                    nd = du + w
            else:
                r2 = row + offsets[kk, 1]
                c2 = col + offsets[kk, 0]
                if r2 < 0 or r2 >= rows or c2 < 0 or c2 >= cols:
                    continue
                v = r2 * cols + c2
                klass = row_class[row]
                if state[v] == 2 or not allowed[block_row[r2], block_col[c2]]:
                    continue
                if fast and (uniform[u >> 3] >> (u & 7)) & 1 == 1:
                    nd = du + ucost[klass, unit_index[row, col], kk]
                else:
                    if not du + lower[klass, kk] < dist[v]:
                        continue
                    w = reduced_cost(inside_cost, arrays, potential, klass, row, col, kk)
                    if w == np.inf:
                        continue
                    nd = du + w
            if not nd < dist[v]:
                continue
            ht = _cached(cache_t, v, r2, c2, rho, metric, k, bound_t)
            hs = _cached(cache_s, v, r2, c2, rho, metric, k, bound_s)
            if not (ht < np.inf and hs < np.inf):
                continue  # proven off every start-to-goal path
            pv = sign * 0.5 * share * (ht - hs) - sign * base
            if state[v] == 1:  # unlink v from its old bucket
                old = np.int64((dist[v] + pv) / width) % ring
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
                state[v] = 1
            dist[v] = nd
            parent[v] = kk
            through = nd + other[v]
            if through < mu:
                mu = through
                shared[mine] = mu
            slot = np.int64((nd + pv) / width) % ring
            nxt[v] = -1
            prv[v] = tail[slot]
            if tail[slot] >= 0:
                nxt[tail[slot]] = v
            else:
                head[slot] = v
            tail[slot] = v
    if queued == 0:
        shared[my_top] = np.inf
    return scanned


@njit(cache=True, nogil=True)
def meeting(dist_f, dist_b):
    """The cell of least ``dist_f + dist_b`` (-1: none reached by both) and that sum."""
    best, at = np.inf, -1
    for v in range(dist_f.shape[0]):
        total = dist_f[v] + dist_b[v]
        if total < best:
            best, at = total, v
    return at, best


@njit(cache=True, nogil=True)
def _side_segment_table(arrays, potential, lower, queue, backward, source, target, grid, bound_t,
        bound_s, allowed, dist, parent, cache_t, cache_s, other, shared, uniform, ucost):
    return _side(segment_table_cost, arrays, potential, lower, queue, backward, source, target, grid,
                 bound_t, bound_s, allowed, dist, parent, cache_t, cache_s, other, shared,
                 uniform, ucost)


@njit(cache=True, nogil=True)
def _side_origin_table(arrays, potential, lower, queue, backward, source, target, grid, bound_t,
        bound_s, allowed, dist, parent, cache_t, cache_s, other, shared, uniform, ucost):
    return _side(origin_table_cost, arrays, potential, lower, queue, backward, source, target, grid,
                 bound_t, bound_s, allowed, dist, parent, cache_t, cache_s, other, shared,
                 uniform, ucost)


@njit(cache=True, nogil=True)
def _side_segment_cell(arrays, potential, lower, queue, backward, source, target, grid, bound_t,
        bound_s, allowed, dist, parent, cache_t, cache_s, other, shared, uniform, ucost):
    return _side(segment_cell_cost, arrays, potential, lower, queue, backward, source, target, grid,
                 bound_t, bound_s, allowed, dist, parent, cache_t, cache_s, other, shared,
                 uniform, ucost)


@njit(cache=True, nogil=True)
def _side_origin_cell(arrays, potential, lower, queue, backward, source, target, grid, bound_t,
        bound_s, allowed, dist, parent, cache_t, cache_s, other, shared, uniform, ucost):
    return _side(origin_cell_cost, arrays, potential, lower, queue, backward, source, target, grid,
                 bound_t, bound_s, allowed, dist, parent, cache_t, cache_s, other, shared,
                 uniform, ucost)


#: One direction of the bidirectional search per variant (keyed like
#: :func:`anisonav.search.arcs.variant`).
SIDES = {
    (SEGMENT, False, 0): _side_segment_table,
    (ORIGIN, False, 0): _side_origin_table,
    (SEGMENT, True, 0): _side_segment_cell,
    (ORIGIN, True, 0): _side_origin_cell,
}


def join_parents(offsets, cols, parent_f, parent_b, at, target):
    """One forward parent array for the path start → ``at`` → ``target``: the forward tree up to
    ``at``, then the backward chain written as forward parents.  Where the backward chain
    crosses the forward path, the path jumps to the crossing (a loop of reduced cost ≥ 0 cut
    out), so that tracing back from the target ends at the start."""
    out = parent_f.copy()
    on_forward = set()
    v = at
    while True:
        on_forward.add(v)
        k = int(out[v])
        if k < 0:
            break
        v -= int(offsets[k, 1]) * cols + int(offsets[k, 0])
    chain = [at]
    v = at
    while v != target:
        k = int(parent_b[v])
        v += int(offsets[k, 1]) * cols + int(offsets[k, 0])
        chain.append(v)
    cut = max(i for i, c in enumerate(chain) if c in on_forward)
    for i in range(cut, len(chain) - 1):
        out[chain[i + 1]] = parent_b[chain[i]]
    return out


def run_bidirectional(variant_key, arrays, reduction, lower, queue, start_node, goal_node, back,
                      forward, allowed, fast):
    """Both directions on two threads; returns ``(dist, parent, scanned)`` as flat arrays:
    ``dist`` the reduced distance of the goal (and of the cells on the forward side),
    ``parent`` the forward parents of a least-cost path (:func:`join_parents`)."""
    rows, cols = back.grid.shape
    n = rows * cols
    width, ring, share = queue
    g = back.grid
    dist_f, dist_b = np.full(n, np.inf), np.full(n, np.inf)
    parent_f = np.full(n, -1, dtype=np.int8)
    parent_b = np.full(n, -1, dtype=np.int8)
    cache_t, cache_s = np.full(n, np.nan), np.full(n, np.nan)
    shared = np.full(8, np.inf)
    shared[_TOP_F] = shared[_TOP_B] = 0.0
    shared[_STOP] = 0.0
    dist_f[start_node] = 0.0
    dist_b[goal_node] = 0.0
    uniform, ucost = fast
    kernel = SIDES[variant_key]
    grid = (g.rho, g.metric, int(g.k))
    bound_t, bound_s = ((b.geom, b.pos, b.val, b.sources[:, 0].copy(), b.sources[:, 1].copy())
                        for b in (back, forward))
    queue = (float(width), int(ring), float(share))
    scanned = [0, 0]

    def go(i, backward, source, target, dist, parent, other):
        scanned[i] = kernel(arrays, reduction, lower, queue, backward, int(source), int(target),
                            grid, bound_t, bound_s, allowed, dist, parent, cache_t, cache_s,
                            other, shared, uniform, ucost)

    threads = [threading.Thread(target=go, args=(0, False, start_node, goal_node, dist_f,
                                                 parent_f, dist_b)),
               threading.Thread(target=go, args=(1, True, goal_node, start_node, dist_b,
                                                 parent_b, dist_f))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    at, best = meeting(dist_f, dist_b)
    parent = np.full(n, -1, dtype=np.int8)
    if at >= 0:
        parent = join_parents(arrays.offsets, cols, parent_f, parent_b, int(at), goal_node)
        dist_f[goal_node] = best
    return dist_f, parent, scanned[0] + scanned[1]
