"""Coarse bounds priced ahead of the fine search, on a second thread.

The bounded A* (:mod:`.bounded`) prices each cell's coarse bound ``h`` (:func:`.coarse.cell_bound`)
when it first reaches the cell.  Inside the search loop that is about 40 % of the search's time on
a 10,000² road grid, far more than the bounds cost on their own: the bound's tables are read for
blocks scattered along the front, while the search's own state competes for the same caches.  A
second thread prices them instead, block by block, into the search's ``dh[:, 1]`` (the cached
bound); the search reads that slot and prices a bound itself only where it is still 0.

Order.  A* with the consistent bound closes a cell ``x`` at key ``g(x) + h(x) ≥ h_s(x) + h(x)``,
``h_s`` the coarse bound from the start, so a block whose least ``h_s + h`` (:meth:`CoarseBound.through
<anisonav.search.coarse.CoarseBound.through>`) is low is reached early and a block whose least sum
exceeds the optimum is never closed: the thread prices blocks in increasing order of that sum, the
blocks the search needs first and the blocks it never needs last.  It keeps within
:data:`LOOKAHEAD` of the key the search closed last (which the search writes down for it), and
stops when the search ends.

Why the race between the two threads is harmless.  A bound is a pure function of the cell and the
coarse tables, so both threads compute the very same bits; each is written as one aligned 8-byte
store, which x86-64 and AArch64 never tear, so the search reads either 0 (not yet priced: it prices
the cell itself) or the final value.  The search therefore runs exactly as it would alone, and its
output is the same byte for byte whatever the threads' timing (tested).  The only value 0 a bound
takes is at a goal, which the search then prices again: the same value.
"""
from __future__ import annotations

import os
import threading
import time
from contextlib import contextmanager

import numpy as np

from .._jit import njit
from .coarse import cell_bound

#: Blocks priced per call of the kernel: between calls the thread checks whether to stop and
#: how far the search has got (a few milliseconds of work for blocks of 16² cells).
CHUNK = 64
#: How far ahead of the search the thread prices: blocks whose least key is within this share
#: of the search's first key above the key it closed last.  Enough for the thread to stay ahead
#: of the search (it prices bounds 2–3 times as fast as the search uses them), little enough not
#: to price much of what the search will never reach.
LOOKAHEAD = 0.005
#: Seconds the thread waits when it is that far ahead.
PAUSE = 0.0005


@njit(cache=True, nogil=True)
def fill_bounds(rho, metric, k, geom, pos, val, src_rows, src_cols, rows, cols, blocks, first,
                last, dh):
    """Price the bound of every cell of ``blocks[first:last]`` (flat block indices of a
    ``rows × cols`` grid) into ``dh[:, 1]`` where it is still 0; returns the cells priced."""
    nbc = rho.shape[1]
    priced = 0
    for i in range(first, last):
        bi, bj = blocks[i] // nbc, blocks[i] % nbc
        for r in range(bi * k, min((bi + 1) * k, rows)):
            for c in range(bj * k, min((bj + 1) * k, cols)):
                v = r * cols + c
                if dh[v, 1] == 0.0:  # the search may have priced it already
                    dh[v, 1] = cell_bound(rho, metric, k, geom, pos, val, src_rows, src_cols,
                                          r, c)
                    priced += 1
    return priced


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

    ``with prefetch.running(dh, progress):`` starts the thread on the search state ``dh`` (paced
    by the search's ``progress``) and stops it, and waits for it, when the block ends;
    :attr:`priced` then counts the cells it priced.

    Examples
    --------
    >>> from anisonav.model.legend import parse_legend
    >>> from anisonav.field import compile_field
    >>> from anisonav.search.arcs import build_arc_tables
    >>> from anisonav.search.coarse import build_grid, coarse_bound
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
        self._keys = np.asarray(keys, dtype=float)
        self._chunk = int(chunk)
        self._stop = threading.Event()
        self._error = None
        self.priced = 0

    def _run(self, dh, progress, scale):
        """Price blocks in order while the search's last closed key (``progress[0]``, written
        by the search's thread) is within :data:`LOOKAHEAD` of their ``scale·(h_s + h)``."""
        try:
            done, n, ahead = 0, self._blocks.shape[0], None
            while done < n:
                reach = float(progress[0])
                if reach > 0.0 and ahead is None:
                    ahead = LOOKAHEAD * reach
                limit = (reach + (ahead or 0.0)) / scale
                last = min(done + self._chunk, int(np.searchsorted(self._keys, limit, "right")))
                idle = last <= done  # far enough ahead of the search, or it has not started
                if not idle:
                    self.priced += int(fill_bounds(*self._args, self._blocks, done, last, dh))
                    done = last
                if self._stop.is_set():
                    break
                if idle:
                    time.sleep(PAUSE)
        except BaseException as error:  # re-raised by the searching thread
            self._error = error

    @contextmanager
    def running(self, dh, progress, scale=1.0):
        """Price into ``dh`` on a thread, paced by ``progress`` (see :meth:`_run`), until the
        ``with`` block ends; ``scale``: the search's keys are at least ``scale·(h_s + h)``."""
        self._stop.clear()
        thread = threading.Thread(target=self._run, args=(dh, progress, float(scale)),
                                  name="anisonav-bounds", daemon=True)
        thread.start()
        try:
            yield self
        finally:
            self._stop.set()
            thread.join()
        if self._error is not None:
            raise self._error
