"""Exact corridors: point-to-point searches that touch only the blocks an optimum can use.

1. Coarse bounds from the goals (the A* heuristic) and, for a corridor, from the start
   (:mod:`.coarse`).
2. An upper bound ``U``: the cost of a quick feasible path, found by weighted A*
   (``g + 2·h``) on the fine grid.
3. The corridor: every block whose best start → block → goal bound is at most ``U``
   (:func:`~anisonav.search.coarse.block_through`); any optimal path lies inside it, since each
   of its cells ``x`` has ``h_start(x) + h_goal(x) ≤ C* ≤ U``.
4. Exact A* with the goal bound, restricted to the corridor.

:func:`bounded_search` returns the fine search state plus how much of the map it touched.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .bounded import BOUNDED, run_bounded
from .coarse import build_grid, coarse_bound

#: Weight of the heuristic in the upper-bound pass (weighted A*: cost ≤ weight × optimum).
UPPER_WEIGHT = 2.0
#: Relative slack on the upper bound, against rounding in the block bounds.
SLACK = 1e-9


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
    """

    cells: int
    settled: int
    upper_settled: int
    corridor: float
    block: int
    upper_bound: float
    elapsed: dict

    @property
    def share(self) -> float:
        """Share of the grid's cells closed by the exact search."""
        return self.settled / self.cells if self.cells else 0.0


def bounded_search(field, tables, arrays, potential, reduction, lower, variant_key, start, goals,
                   *, corridor=False, k=None):
    """Exact point-to-point search with the coarse heuristic (and optionally a corridor).

    Parameters
    ----------
    field, tables, arrays :
        The field, its :class:`~anisonav.search.arcs.ArcTables` and kernel arrays.
    potential : (2,) float64
        The linear potential ``ℓ`` (reduced costs ``w − ⟨ℓ, g⟩`` must be ≥ 0).
    reduction, lower : (C, K) float64
        ``⟨ℓ, g_k⟩`` and the least reduced cost of each offset (as :class:`Planner` holds them).
    variant_key : tuple
        :func:`~anisonav.search.arcs.variant` of the field and tables.
    start : (int, int)
    goals : list of (int, int)
    corridor : bool
        Compute an upper bound and restrict the exact search to the corridor.
    k : int, optional
        Block size (default: :func:`~anisonav.search.coarse.choose_block`).

    Returns
    -------
    dist, parent : (rows, cols) arrays
        Reduced distances (+inf where not reached) and arriving offsets (-1: none).
    stats : SearchStats
    """
    rows, cols = field.shape
    kernel = BOUNDED[variant_key]
    t0 = time.perf_counter()
    grid = build_grid(field, tables, potential, k=k)
    back = coarse_bound(grid, goals)
    start_node = start[0] * cols + start[1]
    goal_nodes = np.array([g[0] * cols + g[1] for g in goals], dtype=np.int64)
    allowed = np.isfinite(grid.rho)
    t1 = time.perf_counter()
    upper, upper_settled = np.inf, 0
    if corridor:
        forward = coarse_bound(grid, [start])
        dist, _, upper_settled = run_bounded(kernel, arrays, reduction, lower, start_node,
                                             goal_nodes, back, allowed, weight=UPPER_WEIGHT)
        upper = float(dist[goal_nodes].max())
        if np.isfinite(upper):
            through = forward.through(back)
            allowed = allowed & (through <= upper * (1.0 + SLACK) + 1e-12)
            for r, c in [start, *goals]:
                allowed[r // grid.k, c // grid.k] = True
    t2 = time.perf_counter()
    dist, parent, settled = run_bounded(kernel, arrays, reduction, lower, start_node, goal_nodes,
                                        back, allowed)
    t3 = time.perf_counter()
    stats = SearchStats(
        cells=rows * cols, settled=settled, upper_settled=upper_settled,
        corridor=float(allowed.mean()) if corridor else 1.0, block=grid.k, upper_bound=upper,
        elapsed={"coarse": t1 - t0, "upper": t2 - t1, "search": t3 - t2},
    )
    return dist.reshape(rows, cols), parent.reshape(rows, cols), stats
