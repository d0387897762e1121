"""Coarse bounds priced ahead of the fine search, on a second (C++) thread.

The bounded A* (:mod:`.bounded`) prices each cell's coarse bound ``h`` (:func:`.coarse.cell_bound`)
when it first reaches the cell.  Inside the search loop that is about 40 % of the search's time on
a 10,000² road grid, far more than the bounds cost on their own: the bound's tables are read for
blocks scattered along the front, while the search's own state competes for the same caches.  A
second thread prices them instead, block by block, into the search's ``dh[:, 1]`` (the cached
bound); the search reads that slot and prices a bound itself only where it is still 0.

Order.  A* with the consistent bound closes a cell ``x`` at key ``g(x) + h(x) ≥ h_s(x) + h(x)``,
``h_s`` the coarse bound from the start, so a block whose least ``h_s + h`` (:meth:`CoarseBound.through
<anisonav.search.astar.coarse.CoarseBound.through>`) is low is reached early and a block whose least sum
exceeds the optimum is never closed: the thread prices blocks in increasing order of that sum, the
blocks the search needs first and the blocks it never needs last.  It keeps within
:data:`LOOKAHEAD` of the key the search closed last (which the search writes down for it), and
stops when the search ends.

Why the race between the two threads is harmless.  A bound is a pure function of the cell and the
coarse tables, so both threads compute the very same bits; each is written as one relaxed atomic
8-byte store (a plain aligned store on x86-64 and AArch64), so the search reads either 0 (not yet priced: it prices
the cell itself) or the final value.  The search therefore runs exactly as it would alone, and its
output is the same byte for byte whatever the threads' timing (tested).  The only value 0 a bound
takes is at a goal, which the search then prices again: the same value.
"""
from __future__ import annotations

import os
from contextlib import contextmanager

import numpy as np

from ... import _engine

#: Blocks priced per step of the thread: between steps it checks whether to stop and how far
#: the search has got (a few milliseconds of work for blocks of 16² cells).
CHUNK = 64
#: How far ahead of the search the thread prices: blocks whose least key is within this share
#: of the search's first key above the key it closed last.  Enough for the thread to stay ahead
#: of the search (it prices bounds 2–3 times as fast as the search uses them), little enough not
#: to price much of what the search will never reach.
LOOKAHEAD = 0.005
#: Seconds the thread waits when it is that far ahead.
PAUSE = 0.0005


def fill_bounds(rho, metric, k, geom, pos, val, src_rows, src_cols, rows, cols, blocks, first,
                last, dh):
    """Price the bound of every cell of ``blocks[first:last]`` (flat block indices of a
    ``rows × cols`` grid) into ``dh[:, 1]`` where it is still 0; returns the cells priced."""
    bound = (rho, metric, int(k), geom, pos, val, src_rows, src_cols)
    return int(_engine.astar_fill_bounds(bound, int(rows), int(cols),
                                         np.ascontiguousarray(blocks, dtype=np.int64),
                                         int(first), int(last), dh))


def block_order(forward, back, allowed):
    """``(blocks, keys)``: flat indices of the ``allowed`` blocks in increasing order of their
    least ``h_s + h`` (ties by index) and those sums, blocks proven to reach no goal (+inf) left
    out."""
    through = np.where(allowed, forward.through(back), np.inf).ravel()
    order = np.argsort(through, kind="stable")
    order = order[np.isfinite(through[order])]
    return order.astype(np.int64), through[order]


def helper_cores() -> bool:
    """Whether this process may use a second core (its CPU affinity allows two or more)."""
    try:
        return len(os.sched_getaffinity(0)) >= 2
    except AttributeError:  # macOS, Windows
        return (os.cpu_count() or 1) >= 2


class BoundPrefetch:
    """Prices a bound's cells block by block, in a given order, on a thread, while a search runs.

    ``with prefetch.running(dh, progress):`` starts the engine's thread (a ``std::thread`` owned
    by ``_engine.astar_BoundPrefetch``, which never takes the GIL) on the search state ``dh``
    (paced by the search's ``progress``) and stops it, and waits for it, when the block ends;
    :attr:`priced` then counts the cells it priced.

    Examples
    --------
    >>> from anisonav.model.legend import parse_legend
    >>> from anisonav.field import compile_field
    >>> from anisonav.search.costs.arcs import build_arc_tables
    >>> from anisonav.search.astar.coarse import build_grid, coarse_bound
    >>> legend = parse_legend("units: [{value: 1, name: g, anisotropy: isotropic, eigenvalue: 4}]")
    >>> field = compile_field(np.ones((40, 40), int), legend)
    >>> grid = build_grid(field, build_arc_tables(field, 8), np.zeros(2), k=16)
    >>> back = coarse_bound(grid, [(39, 39)])
    >>> blocks, keys = np.arange(9), np.zeros(9)
    >>> prefetch, dh, progress = BoundPrefetch(back, blocks, keys), np.zeros((1600, 2)), np.ones(1)
    >>> with prefetch.running(dh, progress):
    ...     pass
    >>> prefetch.priced <= 40 * 40
    True
    """

    def __init__(self, bound, blocks, keys, chunk: int = CHUNK):
        self._args = (*bound.args(), *bound.grid.shape)
        self._blocks = np.ascontiguousarray(blocks, dtype=np.int64)
        self._keys = np.ascontiguousarray(keys, dtype=float)
        self._chunk = int(chunk)
        self._helper = None
        self.priced = 0

    @contextmanager
    def running(self, dh, progress, scale=1.0, state=None, parent=None):
        """Price into ``dh`` on a C++ thread, paced by ``progress`` (the key of the cell the
        search closed last, written by the search), until the ``with`` block ends, then wait
        for the thread (an error on it is raised here); ``scale``: the search's keys are at
        least ``scale·(h_s + h)``.  The thread prices blocks in order while their
        ``scale·(h_s + h)`` is within :data:`LOOKAHEAD` of the search's key, and makes the
        pages of ``dh`` and of the search's byte arrays ``state`` and ``parent`` that hold a
        block's cells resident as it prices the block, so that the search, which reads a cell
        before it writes it, does not first map them read-only (engine/astar/prefetch.hpp)."""
        *bound, rows, cols = self._args
        # The engine object holds views of these arrays: they live as long as self does.
        self._helper = _engine.astar_BoundPrefetch(tuple(bound), int(rows), int(cols),
                                                   self._blocks, self._keys, self._chunk,
                                                   LOOKAHEAD, PAUSE)
        self._helper.start(dh, progress, float(scale), state, parent)
        try:
            yield self
        finally:
            try:
                self.priced += int(self._helper.join())
            finally:
                self._helper = None
