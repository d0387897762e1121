"""A* on reduced costs with the coarse heuristic of :mod:`.coarse`, inside a corridor of blocks.

Two kernels.  The exact search runs on Dinitz's bucket queue (:func:`_bounded_buckets`, keys
``dist + (1 − ε)·h``; see :func:`bucket_queue`), as the margin A* does; the binary heap below
serves weighted A* and maps whose arc costs spread too widely for a ring of buckets.

The heap kernel is the binary-heap search of :mod:`.dijkstra` with two changes: the heuristic is the
coarse bound ``h`` (computed once per cell, on first sight, and kept), and cells of blocks outside
the corridor — or whose bound is +inf, which proves they reach no goal — are never queued.
``weight > 1`` turns it into weighted A* (``g + weight·h``): not exact, but a quick feasible path
whose cost is an upper bound for the corridor (:mod:`.corridor`).

With ``weight = 1`` the heuristic is consistent, so every cell is closed once at its final
distance and the result is exact (see :mod:`.coarse`).  Ties: the heap orders equal keys by cell
index, as the plain search does, but the keys differ from its keys, so where several paths share
the optimal cost this search may return another one of them than the plain A*.

Search state per cell: a state byte, ``dist`` and the cached bound side by side (16 bytes),
``parent`` 1, and heap position 4 (heap) or the bucket links 8 (buckets), all written only
where the search reaches (:func:`lazy_zeros`); one bit more marks the cells whose arcs all lie
in one unit (:func:`uniform_cells`), priced from a table instead of by the rule.  Bucket ties
are settled first in, first out, so the paths returned among equal-cost ones may differ from
the heap's.

Speed: each array is used where it is bound, and the arc relaxation (:func:`_relax`) and the
bound's kernel count no references, so no arc pays an atomic increment and decrement per
array (numba's reference counting, see docs/architecture.md); every bound is computed once
per cell, on first sight, unless a second thread has priced it ahead of the search
(:mod:`.prefetch`; the kernels write the key of each cell they close into ``progress``, which
paces that thread).
"""
from __future__ import annotations

import mmap
from contextlib import nullcontext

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
from .dijkstra import _sift_down, _sift_up, goals_left

#: ``state`` of a cell: not reached, queued, closed, or proven to reach no goal (+inf bound).
_UNSEEN, _QUEUED, _CLOSED, _DEAD = 0, 1, 2, 3


@njit(cache=True, nogil=True)
def uniform_cells(unit_index, passable, radius):
    """One bit per cell (flat, bit ``i & 7`` of byte ``i >> 3``): 1 where every cell of the
    ``(2·radius + 1)²`` box around a cell holds its (passable) unit and lies inside the
    raster, else 0.  Bits, not bytes: a 10,000² map's mask is written in 12.5 MB, not 100.

    Every arc out of such a cell lies inside that box, hence inside one unit: its cost is the
    unit's tabulated whole-arc cost (:func:`uniform_costs`), with no walk over the cells its
    segment crosses and no test of the raster's edges.  Runs of equal units along each row,
    then runs of such rows down each column: O(cells).
    """
    rows, cols = unit_index.shape
    out = np.zeros((rows * cols + 7) >> 3, dtype=np.uint8)
    span = 2 * radius + 1
    line = np.zeros(cols, dtype=np.bool_)  # this row: cells c − radius .. c + radius agree
    run = np.zeros(cols, dtype=np.int64)  # consecutive rows ending here, agreeing in column c
    for r in range(rows):
        line[:] = False
        same = 0
        for c in range(cols):
            same = same + 1 if c > 0 and unit_index[r, c] == unit_index[r, c - 1] else 1
            if same >= span and passable[unit_index[r, c]]:
                line[c - radius] = True
        for c in range(cols):
            if not line[c]:
                run[c] = 0
            elif run[c] > 0 and unit_index[r, c] == unit_index[r - 1, c]:
                run[c] += 1
            else:
                run[c] = 1
            if run[c] >= span:
                i = (r - radius) * cols + c
                out[i >> 3] |= np.uint8(1 << (i & 7))
    return out


@njit(cache=True, nogil=True)
def uniform_costs(cost, seg_ptr, seg_frac, reduction, clamp, segment):
    """Reduced cost of every offset's arc inside one unit, (C, U, K).

    Computed as the arc-cost rule computes it (for ``segment`` the same sum over the crossed
    cells, in the same order, then clamping, then the potential), so that the fast path of
    uniform cells yields the very same bits as the rule.
    """
    n_class, n_units, n_offsets = cost.shape
    out = np.empty((n_class, n_units, n_offsets))
    for c in range(n_class):
        for u in range(n_units):
            for k in range(n_offsets):
                w = 0.0
                if segment:
                    for s in range(seg_ptr[k], seg_ptr[k + 1]):
                        w += seg_frac[s] * cost[c, u, k]
                else:
                    w = cost[c, u, k]
                if clamp and w < 0.0:
                    w = 0.0
                w -= reduction[c, k]
                out[c, u, k] = w if w > 0.0 else 0.0
    return out


def fast_arcs(field, tables, arrays, reduction):
    """``(uniform, costs)`` for the kernels' fast path (:func:`uniform_cells`,
    :func:`uniform_costs`), or empty stand-ins for fields with per-cell coefficients (whose
    cells of one unit do not share costs)."""
    if field.coefficients is not None:
        return np.zeros(0, dtype=np.uint8), np.zeros((1, 1, 1))
    radius = int(np.abs(tables.offsets).max())
    uniform = uniform_cells(field.unit_index, field.passable, radius)
    costs = uniform_costs(tables.cost, tables.seg_ptr, tables.seg_frac,
                          np.ascontiguousarray(reduction, dtype=float), bool(tables.clamp),
                          tables.rule == SEGMENT)
    return uniform, costs


@njit(nogil=True, refcounts=False)
def _relax(inside_cost, arrays, potential, lower, allowed, cut, state, dh, block_row, block_col,
           ucost, inside, unit, klass, row, col, r2, c2, rows, cols, du, kk):
    """``(v, nd, seen)``: the arc ``kk`` from (row, col) to (r2, c2) improves cell ``v`` to the
    reduced distance ``nd`` (``seen`` its state), or ``v = -1``: the arc leaves the raster or the
    corridor, is impassable, or reaches a closed cell or none better than its queued distance.

    ``inside``: every arc out of the cell lies inside one unit and the raster (its cost is
    tabulated in ``ucost``); else the cheap tests come first and the rule prices the arc only
    where its least possible cost (``lower``) could improve the head.

    Both kernels call it for every arc.  Compiled without reference counting (it allocates
    nothing), it adds no atomic operation per array and arc, and LLVM inlines it: the
    kernels' LLVM IR counts ``NRT_incref`` in their entry block only (numba's own
    ``inline="always"`` counted the 22 arrays it takes on every arc, in the loop).
    """
    if inside:
        v = r2 * cols + c2
        seen = state[v]
        if seen >= _CLOSED:
            return -1, 0.0, seen
        nd = du + ucost[klass, unit, kk]
        if seen == _QUEUED and not nd < dh[v, 0]:
            return -1, 0.0, seen
        if cut and not allowed[block_row[r2], block_col[c2]]:
            return -1, 0.0, seen
        return v, nd, seen
    if r2 < 0 or r2 >= rows or c2 < 0 or c2 >= cols:
        return -1, 0.0, np.uint8(_UNSEEN)
    v = r2 * cols + c2
    seen = state[v]
    if seen >= _CLOSED or (seen == _QUEUED and not du + lower[klass, kk] < dh[v, 0]):
        return -1, 0.0, seen
    if not allowed[block_row[r2], block_col[c2]]:
        return -1, 0.0, seen
    w = reduced_cost(inside_cost, arrays, potential, klass, row, col, kk)
    if w == np.inf:
        return -1, 0.0, seen
    nd = du + w
    if seen == _QUEUED and not nd < dh[v, 0]:
        return -1, 0.0, seen
    return v, nd, seen


@njit(nogil=True)
def _cuts(rho, allowed):
    """Whether ``allowed`` leaves out a block with passable cells (a corridor).  If not, an arc
    out of a cell whose arcs all lie in one passable unit cannot leave it: no test per arc."""
    for bi in range(rho.shape[0]):
        for bj in range(rho.shape[1]):
            if rho[bi, bj] < np.inf and not allowed[bi, bj]:
                return True
    return False


@njit(nogil=True, refcounts=False)
def _bound(rho, metric, k, geom, spos, val, src_rows, src_cols, dh, v, row, col):
    """The coarse bound of cell ``v`` at (row, col): ``dh[v, 1]`` where a helper thread priced it
    already (:mod:`.prefetch`; 0 there means not yet), else priced here."""
    h = dh[v, 1]
    if h == 0.0:
        h = cell_bound(rho, metric, k, geom, spos, val, src_rows, src_cols, row, col)
    return h


@njit(nogil=True, inline="always")
def _bounded(inside_cost, arrays, potential, lower, start, goals, weight, rho, metric, k,
             geom, spos, val, src_rows, src_cols, allowed, state, dh, parent, uniform, ucost,
             progress):
    """A* from ``start`` until every goal is closed; returns the number of closed cells.

    ``state``, ``dh`` (distance, bound) and ``parent`` as :func:`run_bounded` makes them: only
    the entries of cells the search reaches are read or written.
    """
    unit_index, row_class, offsets = arrays.unit_index, arrays.row_class, arrays.offsets
    rows, cols = unit_index.shape
    n = rows * cols
    fast = uniform.shape[0] == (n + 7) >> 3  # one bit per cell (uniform_cells)
    pos = np.empty(n, dtype=np.int32)  # heap positions of queued cells only (never filled)
    capacity = 1024
    key = np.empty(capacity, dtype=np.float64)
    node = np.empty(capacity, dtype=np.int32)
    remaining = goals.shape[0]
    block_row = (np.arange(rows) // k).astype(np.int32)  # no integer division per arc
    block_col = (np.arange(cols) // k).astype(np.int32)
    cut = _cuts(rho, allowed)
    h0 = cell_bound(rho, metric, k, geom, spos, val, src_rows, src_cols, start // cols,
                    start % cols)
    if not h0 < np.inf:
        state[start] = _DEAD
        return 0
    state[start] = _QUEUED
    dh[start, 0] = 0.0
    dh[start, 1] = h0
    parent[start] = -1
    _sift_up(key, node, pos, 0, weight * h0, start)
    progress[0] = weight * h0
    size = 1
    settled = 0
    n_offsets = offsets.shape[0]
    while size > 0:
        u = np.int64(node[0])
        size -= 1
        if size > 0:
            _sift_down(key, node, pos, 0, size, key[size], node[size])
        state[u] = _CLOSED
        settled += 1
        remaining = goals_left(goals, u, remaining)
        if remaining == 0:
            break
        row = u // cols
        col = u % cols
        du = dh[u, 0]
        progress[0] = du + weight * dh[u, 1]  # the key closed: see run_bounded
        klass = row_class[row]
        inside = fast and (uniform[u >> 3] >> (u & 7)) & 1 == 1
        unit = unit_index[row, col]
        for kk in range(n_offsets):
            r2 = row + offsets[kk, 1]
            c2 = col + offsets[kk, 0]
            v, nd, seen = _relax(inside_cost, arrays, potential, lower, allowed, cut, state, dh,
                                 block_row, block_col, ucost, inside, unit, klass, row, col, r2,
                                 c2, rows, cols, du, kk)
            if v < 0:
                continue
            if seen == _UNSEEN:
                h = _bound(rho, metric, k, geom, spos, val, src_rows, src_cols, dh, v, r2, c2)
                if not h < np.inf:
                    state[v] = _DEAD  # proven to reach no goal
                    continue
                dh[v, 1] = h
            dh[v, 0] = nd
            parent[v] = kk
            f = nd + weight * dh[v, 1]
            if seen == _UNSEEN:
                state[v] = _QUEUED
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


@njit(nogil=True, inline="always")
def _bounded_buckets(inside_cost, arrays, potential, lower, width, ring, share, start, goals, rho,
                     metric, k, geom, spos, val, src_rows, src_cols, allowed,
                     state, dh, parent, uniform, ucost, progress):
    """Exact A* on Dinitz's bucket queue with ``share`` × the coarse bound as heuristic.

    Keys ``dist + share·h``.  ``h`` is consistent and, by the same argument, ``|h(u) − h(v)|``
    is at most an arc's reduced cost ``w``, so every arc raises a key by at least
    ``(1 − share)·w ≥ width`` and at most ``(1 + share)·w``: cells of the lowest bucket are
    final (see :mod:`.buckets`), settled first in, first out.  Returns the number of closed cells.

    The arrays held per cell (``state``, ``dh``, ``parent`` and the bucket links) are read and
    written only where the search reaches: see :func:`run_bounded`.  Each array is used where
    it was bound or handed to a helper that counts no references (:func:`_relax`, the
    bound's kernel): no atomic operation per arc (see docs/architecture.md).
    """
    unit_index, row_class, offsets = arrays.unit_index, arrays.row_class, arrays.offsets
    rows, cols = unit_index.shape
    n = rows * cols
    fast = uniform.shape[0] == (n + 7) >> 3  # one bit per cell (uniform_cells)
    link = np.empty((n, 2), dtype=np.int32)  # next, previous in the cell's bucket (queued cells)
    head = np.full(ring, -1, dtype=np.int32)
    tail = np.full(ring, -1, dtype=np.int32)
    block_row = (np.arange(rows) // k).astype(np.int32)  # no integer division per arc
    block_col = (np.arange(cols) // k).astype(np.int32)
    cut = _cuts(rho, allowed)
    remaining = goals.shape[0]
    h0 = cell_bound(rho, metric, k, geom, spos, val, src_rows, src_cols, start // cols,
                    start % cols)
    if not h0 < np.inf:
        state[start] = _DEAD
        return 0
    dh[start, 0] = 0.0
    dh[start, 1] = h0
    parent[start] = -1
    state[start] = _QUEUED
    link[start, 0] = -1
    link[start, 1] = -1
    per_width = 1.0 / width  # one product per bucket index, not a division
    current = np.int64(share * h0 * per_width)
    progress[0] = share * h0
    mask = ring - 1  # ring: a power of two (bucket_queue), bucket indices ≥ 0
    head[current & mask] = start
    tail[current & mask] = start
    queued = 1
    settled = 0
    n_offsets = offsets.shape[0]
    while queued > 0:
        slot = current & mask
        while head[slot] < 0:
            current += 1
            slot = current & mask
        u = np.int64(head[slot])
        after = link[u, 0]
        head[slot] = after
        if after >= 0:
            link[after, 1] = -1
        else:
            tail[slot] = -1
        queued -= 1
        state[u] = _CLOSED
        settled += 1
        remaining = goals_left(goals, u, remaining)
        if remaining == 0:
            break
        row = u // cols
        col = u % cols
        du = dh[u, 0]
        progress[0] = du + share * dh[u, 1]  # the key closed: see run_bounded
        klass = row_class[row]
        inside = fast and (uniform[u >> 3] >> (u & 7)) & 1 == 1
        unit = unit_index[row, col]
        for kk in range(n_offsets):
            r2 = row + offsets[kk, 1]
            c2 = col + offsets[kk, 0]
            v, nd, seen = _relax(inside_cost, arrays, potential, lower, allowed, cut, state, dh,
                                 block_row, block_col, ucost, inside, unit, klass, row, col, r2,
                                 c2, rows, cols, du, kk)
            if v < 0:
                continue
            if seen == _QUEUED:  # unlink v from its old bucket
                hv = dh[v, 1] * share
                old = np.int64((dh[v, 0] + hv) * per_width) & mask
                before, after = link[v, 1], link[v, 0]
                if before >= 0:
                    link[before, 0] = after
                else:
                    head[old] = after
                if after >= 0:
                    link[after, 1] = before
                else:
                    tail[old] = before
            else:
                h = _bound(rho, metric, k, geom, spos, val, src_rows, src_cols, dh, v, r2, c2)
                if not h < np.inf:
                    state[v] = _DEAD  # proven to reach no goal
                    continue
                dh[v, 1] = h
                hv = h * share
                queued += 1
                state[v] = _QUEUED
            dh[v, 0] = nd
            parent[v] = kk
            slot = np.int64((nd + hv) * per_width) & mask
            last = tail[slot]
            link[v, 0] = -1
            link[v, 1] = last
            if last >= 0:
                link[last, 0] = v
            else:
                head[slot] = v
            tail[slot] = v
    return settled


# One cached kernel per arc-cost variant (see anisonav.search.dijkstra).

@njit(cache=True, nogil=True)
def _bounded_segment_table(arrays, potential, lower, start, goals, weight, rho, metric, k, geom, spos,
        val, src_rows, src_cols, allowed, state, dh, parent, uniform, ucost, progress):
    return _bounded(segment_table_cost, arrays, potential, lower, start, goals, weight, rho, metric,
                    k, geom, spos, val, src_rows, src_cols, allowed, state, dh, parent,
                    uniform, ucost, progress)


@njit(cache=True, nogil=True)
def _bounded_origin_table(arrays, potential, lower, start, goals, weight, rho, metric, k, geom, spos,
        val, src_rows, src_cols, allowed, state, dh, parent, uniform, ucost, progress):
    return _bounded(origin_table_cost, arrays, potential, lower, start, goals, weight, rho, metric,
                    k, geom, spos, val, src_rows, src_cols, allowed, state, dh, parent,
                    uniform, ucost, progress)


@njit(cache=True, nogil=True)
def _bounded_segment_cell(arrays, potential, lower, start, goals, weight, rho, metric, k, geom, spos,
        val, src_rows, src_cols, allowed, state, dh, parent, uniform, ucost, progress):
    return _bounded(segment_cell_cost, arrays, potential, lower, start, goals, weight, rho, metric,
                    k, geom, spos, val, src_rows, src_cols, allowed, state, dh, parent,
                    uniform, ucost, progress)


@njit(cache=True, nogil=True)
def _bounded_origin_cell(arrays, potential, lower, start, goals, weight, rho, metric, k, geom, spos,
        val, src_rows, src_cols, allowed, state, dh, parent, uniform, ucost, progress):
    return _bounded(origin_cell_cost, arrays, potential, lower, start, goals, weight, rho, metric,
                    k, geom, spos, val, src_rows, src_cols, allowed, state, dh, parent,
                    uniform, ucost, progress)


#: The bounded A* kernel of each variant, keyed like :func:`anisonav.search.arcs.variant`.
BOUNDED = {
    (SEGMENT, False, 0): _bounded_segment_table,
    (ORIGIN, False, 0): _bounded_origin_table,
    (SEGMENT, True, 0): _bounded_segment_cell,
    (ORIGIN, True, 0): _bounded_origin_cell,
}


@njit(cache=True, nogil=True)
def _buckets_segment_table(arrays, potential, lower, width, ring, share, start, goals, rho, metric, k,
        geom, spos, val, src_rows, src_cols, allowed, state, dh, parent, uniform, ucost,
        progress):
    return _bounded_buckets(segment_table_cost, arrays, potential, lower, width, ring, share,
                            start, goals, rho, metric, k, geom, spos, val, src_rows, src_cols,
                            allowed, state, dh, parent, uniform, ucost, progress)


@njit(cache=True, nogil=True)
def _buckets_origin_table(arrays, potential, lower, width, ring, share, start, goals, rho, metric, k,
        geom, spos, val, src_rows, src_cols, allowed, state, dh, parent, uniform, ucost,
        progress):
    return _bounded_buckets(origin_table_cost, arrays, potential, lower, width, ring, share,
                            start, goals, rho, metric, k, geom, spos, val, src_rows, src_cols,
                            allowed, state, dh, parent, uniform, ucost, progress)


@njit(cache=True, nogil=True)
def _buckets_segment_cell(arrays, potential, lower, width, ring, share, start, goals, rho, metric, k,
        geom, spos, val, src_rows, src_cols, allowed, state, dh, parent, uniform, ucost,
        progress):
    return _bounded_buckets(segment_cell_cost, arrays, potential, lower, width, ring, share,
                            start, goals, rho, metric, k, geom, spos, val, src_rows, src_cols,
                            allowed, state, dh, parent, uniform, ucost, progress)


@njit(cache=True, nogil=True)
def _buckets_origin_cell(arrays, potential, lower, width, ring, share, start, goals, rho, metric, k,
        geom, spos, val, src_rows, src_cols, allowed, state, dh, parent, uniform, ucost,
        progress):
    return _bounded_buckets(origin_cell_cost, arrays, potential, lower, width, ring, share,
                            start, goals, rho, metric, k, geom, spos, val, src_rows, src_cols,
                            allowed, state, dh, parent, uniform, ucost, progress)


#: The bucket-queue variant of :data:`BOUNDED` (exact searches with a shared heuristic).
BOUNDED_BUCKETS = {
    (SEGMENT, False, 0): _buckets_segment_table,
    (ORIGIN, False, 0): _buckets_origin_table,
    (SEGMENT, True, 0): _buckets_segment_cell,
    (ORIGIN, True, 0): _buckets_origin_cell,
}


#: Least and greatest share of the coarse bound kept out of the bucket-queue search's keys.
#: The keys are ``dist + (1 − ε)·h``; every arc then raises a key by at least ``ε`` × the least
#: reduced arc cost (the buckets' width).  What ``ε`` gives away grows with ``h``: cells up to
#: ``ε·h / (2 × the dear rate)`` off an optimal road are closed too, 73 cells for ε = 0.02 on a
#: 10,000² road grid, 4 for ε = 0.001, 1 for ε = 0.00025 (4.7 % fewer cells closed than with
#: 0.001 there).  The ring grows as 1 / ε: ``ε`` is the least that keeps it within
#: :data:`RING`, and beyond ``MAX_EPSILON`` the heap serves.
MIN_EPSILON, MAX_EPSILON = 2.5e-4, 0.05
#: Most slots in the bounded search's ring (2 MB of bucket heads and tails at most).
RING = 1 << 18


def bucket_queue(lower, greatest):
    """``(width, ring, share)`` of the bucket queue for the coarse heuristic, or None (heap).

    ``lower`` and ``greatest``: the least and greatest reduced cost of each offset's arcs.
    Every arc raises a key ``dist + share·h`` by at least ``(1 − share)·w ≥ width`` and at most
    ``(1 + share)·w`` (:func:`_bounded_buckets`), so ``ring > (1 + share)·max w / width + 1``
    slots hold every queued cell; ``ring`` is rounded up to a power of two, so that a bucket's
    slot is a mask of its index, not a division (one per queued arc).
    """
    least, top = float(np.min(lower)), float(np.max(greatest))
    if not (least > 0.0 and np.isfinite(top)):
        return None
    epsilon = max(MIN_EPSILON, 2.0 * top / (least * (RING - 4)))
    if epsilon > MAX_EPSILON:
        return None
    share = 1.0 - epsilon
    width = epsilon * least * (1.0 - 1e-9)
    ring = int(np.ceil((1.0 + share) * top / width)) + 2
    ring = 1 << (ring - 1).bit_length()
    return (width, ring, share) if ring <= RING else None


def lazy_zeros(shape, dtype) -> np.ndarray:
    """A zeroed array whose memory the operating system provides page by page, when written.

    Anonymous memory of its own, in pages of 4 KB: numpy asks for 2 MB pages for large arrays
    (``MADV_HUGEPAGE``), so that writing one cell of a 2 MB stretch of a search's state makes
    the whole stretch resident, and a search that reaches a sixth of a large map, spread over
    all its rows, pays for the memory of all of it.  Writing a fresh page costs a page fault
    and, on virtual machines, the host's allocation of the page: 5.5 s per GB measured on the
    benchmark's machine.  Small arrays come from numpy.
    """
    size = int(np.prod(shape)) * np.dtype(dtype).itemsize
    if size < 1 << 22 or not hasattr(mmap, "MAP_ANONYMOUS"):  # Windows: numpy's own
        return np.zeros(shape, dtype)
    buffer = mmap.mmap(-1, size, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
    if hasattr(mmap, "MADV_NOHUGEPAGE"):
        buffer.madvise(mmap.MADV_NOHUGEPAGE)  # even where the kernel would use 2 MB pages
    return np.frombuffer(buffer, dtype=dtype).reshape(shape)


def run_bounded(variant_key, arrays, reduction, lower, start_node, goal_nodes, bound, allowed,
                weight=1.0, queue=None, fast=None, ahead=None):
    """Run the bounded search; returns ``(dist, parent, settled)`` as flat arrays.

    ``queue``: ``(width, ring, share)`` of :func:`bucket_queue` for the exact bucket-queue search
    (``weight`` must be 1), or None for the binary heap (any ``weight`` ≥ 1).  ``fast``: the
    ``(uniform, costs)`` of :func:`fast_arcs` (None: every arc costed by its rule).
    ``ahead``: a :class:`~anisonav.search.prefetch.BoundPrefetch` of ``bound``, which prices
    cells' bounds on a second thread while the search runs (the result is the same without it).

    ``dist`` and ``parent`` hold the reduced distance and arriving offset of every cell the
    search reached (-1: the start); an unreached goal has +inf and -1, other cells it did not
    reach 0.  The search state (:func:`lazy_zeros`) is written only where the search reaches,
    so that a search closing a sixth of a large map does not pay for the memory of all of it.
    """
    rows, cols = bound.grid.shape
    n = rows * cols
    state = lazy_zeros(n, np.uint8)  # _UNSEEN …: see the kernels
    dh = lazy_zeros((n, 2), np.float64)  # distance and coarse bound, side by side
    parent = lazy_zeros(n, np.int8)
    progress = np.zeros(1)  # the key of the cell closed last, for the helper's pace
    uniform, ucost = fast if fast is not None else (np.zeros(0, dtype=np.uint8),
                                                    np.zeros((1, 1, 1)))
    g = bound.grid
    common = (g.rho, g.metric, int(g.k), bound.geom, bound.pos, bound.val,
              bound.sources[:, 0].copy(), bound.sources[:, 1].copy(), allowed, state, dh, parent,
              uniform, ucost, progress)
    exact_buckets = queue is not None and weight == 1.0
    scale = float(queue[2]) if exact_buckets else 1.0  # keys ≥ scale·(h_s + h)
    with ahead.running(dh, progress, scale) if ahead is not None else nullcontext():
        if exact_buckets:
            width, ring, share = queue
            settled = BOUNDED_BUCKETS[variant_key](arrays, reduction, lower, float(width),
                                                   int(ring), float(share), int(start_node),
                                                   goal_nodes, *common)
        else:
            settled = BOUNDED[variant_key](arrays, reduction, lower, int(start_node), goal_nodes,
                                           float(weight), *common)
    dist = dh[:, 0]
    for goal in np.asarray(goal_nodes).tolist():
        if state[goal] in (_UNSEEN, _DEAD):
            dist[goal] = np.inf
            parent[goal] = -1
    return dist, parent, int(settled)
