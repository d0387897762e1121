"""A* on reduced costs with the coarse heuristic of :mod:`.coarse`, inside a corridor of blocks.

One search on two queues.  The exact search runs on Dinitz's bucket queue (keys
``dist + (1 − ε)·h``; see :func:`bucket_queue`), as the margin A* does; the binary heap
serves weighted A* and maps whose arc costs spread too widely for a ring of buckets.

On the heap it is the binary-heap search of :mod:`..exact.dijkstra` with two changes: the heuristic is the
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

The kernels run in the compiled engine (``anisonav._engine.astar_bounded``, one search written
once over the arc-cost variant and the queue); every bound is computed once per cell, on first
sight, unless a second thread has priced it ahead of the search (:mod:`.prefetch`; the search
writes the key of each cell it closes into ``progress``, which paces that thread).
"""
from __future__ import annotations

import mmap
from contextlib import nullcontext

import numpy as np

from ... import _engine
from ..costs.arcs import SEGMENT, kernel_coefficients

#: ``state`` of a cell: not reached, queued, closed, or proven to reach no goal (+inf bound).
_UNSEEN, _QUEUED, _CLOSED, _DEAD = 0, 1, 2, 3


def uniform_cells(unit_index, passable, radius):
    """One bit per cell (flat, bit ``i & 7`` of byte ``i >> 3``): 1 where every cell of the
    ``(2·radius + 1)²`` box around a cell holds its (passable) unit and lies inside the
    raster, else 0.  Bits, not bytes: a 10,000² map's mask is written in 12.5 MB, not 100.

    Every arc out of such a cell lies inside that box, hence inside one unit: its cost is the
    unit's tabulated whole-arc cost (:func:`uniform_costs`), with no walk over the cells its
    segment crosses and no test of the raster's edges.  Runs of equal units along each row,
    then runs of such rows down each column: O(cells).
    """
    out = np.zeros((unit_index.size + 7) >> 3, dtype=np.uint8)
    _engine.astar_uniform_cells(np.ascontiguousarray(unit_index),
                                np.ascontiguousarray(passable, dtype=bool), int(radius), out)
    return out


def uniform_friction_cells(unit_index, passable, friction, radius, divisor=None):
    """The bits of :func:`uniform_cells` for a per-cell friction ``(rows, cols, 1)`` (float32 or
    float64; ``divisor``: its rows' divisors, :attr:`anisonav.field.Field.coefficient_divisor`):
    1 where every cell of the box is passable and costs what the cell costs per metre (equal
    values), so that every arc out of it costs its friction times the arc's length, computed as
    the rule computes it (the same bits), with no look at the box."""
    out = np.zeros((unit_index.size + 7) >> 3, dtype=np.uint8)
    _engine.astar_uniform_friction_cells(np.ascontiguousarray(unit_index),
                                         np.ascontiguousarray(passable, dtype=bool),
                                         kernel_coefficients(friction), int(radius), out,
                                         None if divisor is None
                                         else np.ascontiguousarray(divisor, dtype=float))
    return out


def uniform_costs(cost, seg_ptr, seg_frac, reduction, clamp, segment):
    """Reduced cost of every offset's arc inside one unit, (C, U, K).

    Computed as the arc-cost rule computes it (for ``segment`` the same sum over the crossed
    cells, in the same order, then clamping, then the potential), so that the fast path of
    uniform cells yields the very same bits as the rule.
    """
    out = np.empty(cost.shape)
    _engine.astar_uniform_costs(cost, seg_ptr, seg_frac,
                                np.ascontiguousarray(reduction, dtype=float), bool(clamp),
                                bool(segment), out)
    return out


def fast_arcs(field, tables, arrays, reduction):
    """``(uniform, costs)`` for the kernels' fast path (:func:`uniform_cells`,
    :func:`uniform_costs`); for per-cell frictions (one cost per metre per cell) the cells whose
    box holds one friction (:func:`uniform_friction_cells`), priced from their own; empty
    stand-ins for other per-cell coefficients (whose cells of one unit do not share costs)."""
    radius = int(np.abs(tables.offsets).max())
    if field.coefficients is not None:
        if arrays.coefficients.shape[-1] != 1:
            return np.zeros(0, dtype=np.uint8), np.zeros((1, 1, 1))
        uniform = uniform_friction_cells(field.unit_index, field.passable, arrays.coefficients,
                                         radius, field.coefficient_divisor)
        return uniform, np.zeros((1, 1, 1))
    uniform = uniform_cells(field.unit_index, field.passable, radius)
    costs = uniform_costs(tables.cost, tables.seg_ptr, tables.seg_frac,
                          np.ascontiguousarray(reduction, dtype=float), bool(tables.clamp),
                          tables.rule == SEGMENT)
    return uniform, costs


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
    ``(1 + share)·w`` (``h`` is consistent and ``|h(u) − h(v)| ≤ w``), so ``ring > (1 + share)·max w / width + 1``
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
    ``ahead``: a :class:`~anisonav.search.astar.prefetch.BoundPrefetch` of ``bound``, which prices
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
    exact_buckets = queue is not None and weight == 1.0
    width, ring, share = queue if exact_buckets else (0.0, 0, 1.0)
    scale = float(share) if exact_buckets else 1.0  # keys ≥ scale·(h_s + h)
    with ahead.running(dh, progress, scale, state, parent) if ahead is not None else nullcontext():
        settled = _engine.astar_bounded(
            arrays, variant_key, np.ascontiguousarray(reduction, dtype=float),
            np.ascontiguousarray(lower, dtype=float), int(start_node),
            np.ascontiguousarray(goal_nodes, dtype=np.int64), float(weight), float(width),
            int(ring), float(share), bound.args(), np.ascontiguousarray(allowed, dtype=bool),
            state, dh, parent, uniform, np.ascontiguousarray(ucost, dtype=float), progress)
    dist = dh[:, 0]
    for goal in np.asarray(goal_nodes).tolist():
        if state[goal] in (_UNSEEN, _DEAD):
            dist[goal] = np.inf
            parent[goal] = -1
    return dist, parent, int(settled)
