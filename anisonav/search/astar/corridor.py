"""Exact corridors: point-to-point searches that touch only the blocks an optimum can use.

1. Coarse bounds from the goals (the A* heuristic) and, for a corridor, from the start
   (:mod:`.coarse`).
2. An upper bound ``U``: the cost of a quick feasible path, found by weighted A*
   (``g + 2·h``) on the fine grid.
3. The corridor: every block whose best start → block → goal bound is at most ``U``
   (:func:`~anisonav.search.astar.coarse.block_through`); any optimal path lies inside it, since each
   of its cells ``x`` has ``h_start(x) + h_goal(x) ≤ C* ≤ U``.
4. Exact A* with the goal bound, restricted to the corridor.

:func:`bounded_search` returns the fine search state plus how much of the map it touched.
"""
from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from ..choices import COARSE_GAIN
from .bounded import bucket_queue, fast_arcs, run_bounded
from .coarse import build_grid, coarse_bound
from .prefetch import BoundPrefetch, block_order, helper_cores

#: Weight of the heuristic in the upper-bound pass (weighted A*: cost ≤ weight × optimum).
UPPER_WEIGHT = 2.0
#: Relative slack on the upper bound, against rounding in the block bounds.
SLACK = 1e-9
#: Cells from which the fast-path mask is built on a second thread while the coarse search
#: runs (below, a thread costs more than it saves).
SPLIT_CELLS = 1 << 20


@dataclass(frozen=True)
class SearchStats:
    """How much of the map a bounded search touched.

    Attributes
    ----------
    cells : int
        Cells of the grid searched (the field, or the window of a windowed search).
    settled : int
        Cells the exact search closed.
    upper_settled : int
        Cells the upper-bound pass closed (0 without a corridor).
    corridor : float
        Share of the grid's blocks inside the corridor (1.0 without one).
    block : int
        Block size ``k`` of the coarse grid.
    upper_bound : float
        Reduced cost of the upper-bound path (+inf without a corridor).
    elapsed : dict
        Seconds spent in each stage: ``coarse``, ``upper``, ``search``.
    queue : str
        ``'buckets'`` or ``'heap'``: the exact search's priority queue.
    priced_ahead : int
        Cells whose coarse bound a second thread priced ahead of the exact search
        (:mod:`~anisonav.search.astar.prefetch`; 0: no second thread).
    """

    cells: int
    settled: int
    upper_settled: int
    corridor: float
    block: int
    upper_bound: float
    elapsed: dict
    queue: str = "heap"
    priced_ahead: int = 0

    @property
    def share(self) -> float:
        """Share of the grid's cells closed by the exact search."""
        return self.settled / self.cells if self.cells else 0.0


def bounded_search(field, tables, arrays, potential, reduction, lower, variant_key, start, goals,
                   *, corridor=False, k=None, greatest=None, upper=None, grid=None, margin=None):
    """Exact point-to-point search with the coarse heuristic (and optionally a corridor).

    Parameters
    ----------
    field, tables, arrays :
        The field, its :class:`~anisonav.search.costs.arcs.ArcTables` and kernel arrays.
    potential : (2,) float64
        The linear potential ``ℓ`` (reduced costs ``w − ⟨ℓ, g⟩`` must be ≥ 0).
    reduction, lower : (C, K) float64
        ``⟨ℓ, g_k⟩`` and the least reduced cost of each offset (as :class:`Planner` holds them).
    variant_key : tuple
        :func:`~anisonav.search.costs.arcs.variant` of the field and tables.
    start : (int, int)
    goals : list of (int, int)
    corridor : bool
        Restrict the exact search to the corridor of an upper bound (computed by weighted A*
        unless ``upper`` is given).
    k : int, optional
        Block size (default: :func:`~anisonav.search.astar.coarse.choose_block`).
    greatest : (C, K) float64, optional
        The greatest reduced cost of each offset's arcs: the exact search then runs on a bucket
        queue (:func:`~anisonav.search.astar.bounded.bucket_queue`) when it can, else on a binary heap.
    upper : float, optional
        A known upper bound of the reduced cost to every goal (a corridor then needs no pass of
        its own).
    grid : CoarseGrid, optional
        The coarse grid of ``field`` when the caller has built it already.
    margin : float, optional
        The margin heuristic's least reduced cost per metre: given, the search runs only if the
        coarse bound at the start is at least :data:`~anisonav.search.choices.COARSE_GAIN`
        times the margin's (``margin × distance`` to the nearest goal), and None is returned
        otherwise (the caller's margin A* is then the faster).

    Returns
    -------
    None, or
    dist, parent : (rows, cols) arrays
        Reduced distances and arriving offsets of the cells the search reached (-1: the
        start); +inf and -1 at goals it did not reach, 0 at other cells it did not reach (its
        state is written only where it reaches: :func:`~anisonav.search.astar.bounded.run_bounded`).
    stats : SearchStats
    """
    rows, cols = field.shape
    t0 = time.perf_counter()
    threads = rows * cols >= SPLIT_CELLS and helper_cores()
    grid, back, forward, fast = _coarse_stage(field, tables, arrays, potential, reduction, start,
                                              goals, k, grid, threads or corridor)
    if margin is not None and not coarse_pays(field, back, start, goals, margin):
        return None
    start_node = start[0] * cols + start[1]
    goal_nodes = np.array([g[0] * cols + g[1] for g in goals], dtype=np.int64)
    allowed = np.isfinite(grid.rho)
    t1 = time.perf_counter()
    upper = np.inf if upper is None else float(upper)
    upper_settled = 0
    if corridor:
        if not np.isfinite(upper):
            dist, _, upper_settled = run_bounded(variant_key, arrays, reduction, lower,
                                                 start_node, goal_nodes, back, allowed,
                                                 weight=UPPER_WEIGHT, fast=fast)
            upper = float(dist[goal_nodes].max())
        if np.isfinite(upper):
            allowed = allowed & corridor_blocks(forward, back, upper)
            for r, c in [start, *goals]:
                allowed[r // grid.k, c // grid.k] = True
    t2 = time.perf_counter()
    queue = None if greatest is None else bucket_queue(lower, greatest)
    ahead = BoundPrefetch(back, *block_order(forward, back, allowed)) if threads else None
    dist, parent, settled = run_bounded(variant_key, arrays, reduction, lower, start_node,
                                        goal_nodes, back, allowed, queue=queue, fast=fast,
                                        ahead=ahead)
    t3 = time.perf_counter()
    stats = SearchStats(
        cells=rows * cols, settled=settled, upper_settled=upper_settled,
        corridor=float(allowed.mean()) if corridor else 1.0, block=grid.k, upper_bound=upper,
        elapsed={"coarse": t1 - t0, "upper": t2 - t1, "search": t3 - t2},
        queue="buckets" if queue is not None else "heap",
        priced_ahead=ahead.priced if ahead is not None else 0,
    )
    return dist.reshape(rows, cols), parent.reshape(rows, cols), stats


def coarse_pays(field, back, start, goals, margin) -> bool:
    """Whether the coarse bound ``back`` at the start is at least
    :data:`~anisonav.search.choices.COARSE_GAIN` times the margin heuristic's."""
    jacobian = field.jacobians[0]
    ground = [jacobian @ np.array([g[1] - start[1], g[0] - start[0]], dtype=float)
              for g in goals]
    by_margin = margin * min(float(np.hypot(*d)) for d in ground)
    return not back.at(*start) < COARSE_GAIN * by_margin


def _coarse_stage(field, tables, arrays, potential, reduction, start, goals, k, grid, forward):
    """``(grid, goal bound, start bound or None, fast-path arcs)``; the start bound only when
    ``forward`` asks for it.

    On large maps with a second core, that core builds the fast-path mask
    (:func:`~anisonav.search.astar.bounded.fast_arcs`) and then runs the coarse search from the
    start, while this thread builds the grid and runs it from the goals.  The tasks share no
    output and read only the field and grid, and their kernels release the GIL: the results are
    those of running them one after the other, on one core or two.
    """
    rows, cols = field.shape
    if rows * cols < SPLIT_CELLS or not helper_cores():
        if grid is None:
            grid = build_grid(field, tables, potential, k=k)
        back = coarse_bound(grid, goals)
        ahead = coarse_bound(grid, [start]) if forward else None
        return grid, back, ahead, fast_arcs(field, tables, arrays, reduction)
    with ThreadPoolExecutor(max_workers=1) as pool:
        mask = pool.submit(fast_arcs, field, tables, arrays, reduction)
        if grid is None:
            grid = build_grid(field, tables, potential, k=k)
        ahead = pool.submit(coarse_bound, grid, [start]) if forward else None
        back = coarse_bound(grid, goals)
        return grid, back, None if ahead is None else ahead.result(), mask.result()


def corridor_blocks(forward, back, upper):
    """Blocks whose bound of ``h_start + h_goal`` does not exceed ``upper`` (with a slack against
    rounding); any path of reduced cost ≤ ``upper`` stays inside them."""
    return forward.through(back) <= upper * (1.0 + SLACK) + 1e-12
