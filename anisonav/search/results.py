"""What a search returns: paths with their cost accounting, cost-to-go fields, loops."""
from __future__ import annotations

from dataclasses import dataclass
from dataclasses import field as dataclass_field
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class UnitShare:
    """Ground length (metres) and cost a path spends in one unit."""

    length: float
    cost: float


@dataclass(frozen=True)
class Switchback:
    """A stretch of a path where the relaxed cost ``F**`` is below ``F``: the vehicle zig-zags.

    Attributes
    ----------
    first_vertex, last_vertex : int
        The stretch is ``xy[first_vertex:last_vertex + 1]`` of its path.
    azimuths : (float, float)
        The two leg directions, degrees clockwise from grid north (as legend azimuths).
    shares : (float, float)
        The share of the stretch's driven length along each leg (they sum to 1).
    saved : float
        How much less the stretch costs than driving it straight.
    """

    first_vertex: int
    last_vertex: int
    azimuths: tuple
    shares: tuple
    saved: float


@dataclass(frozen=True, eq=False)
class Path:
    """A least-cost path from a start cell to a goal cell.

    Attributes
    ----------
    start, goal : (int, int)
        ``(row, col)`` cells.
    cells : (N, 2) int64
        ``(row, col)`` of every vertex of the graph path, start first.
    xy : (M, 2) float64
        The path's vertices in the raster's coordinates: the refined polyline's (only its
        vertices), or the graph path's cell centres when not refined.
    cost : float
        Total cost of the polyline ``xy``: ``sum(per_unit costs) + clamped_gain + elevation_cost + slope_cost``.
    length : float
        Ground length in metres: ``sum(per_unit lengths)``.
    per_unit : dict of str to UnitShare
        In legend order, only units the path spends length in.
    clamped_gain : float
        With ``gains='clamp'``, the gain removed by clamping negative arcs to zero (≥ 0).
    clamped_arcs : int
        How many of the path's arcs were clamped.
    elevation_cost : float
        ``k·(h_goal − h_start)`` of a potential-based descent gain (0 without one).
    slope_cost : float
        What an arc-slope model (a legend's ``slope_model:``) adds on its own: r.walk's or
        Tobler's walking time (0 without one; the units' shares carry its factor on their
        costs).
    pixels : (M, 2) float64 or None
        The vertices of ``xy`` in pixel coordinates ``(col, row)`` (cell ``(r, c)`` spans
        ``[c, c + 1] × [r, r + 1]``), for drawing on the raster.
    graph_cost : float or None
        The cost of the stencil graph's path (``cells``); equal to ``cost`` when not refined.
    switchbacks : tuple of Switchback
        Stretches of ``xy`` where the relaxed cost zig-zags (empty unless relaxed).
    refined : bool
        Whether ``xy`` is the refined polyline.
    points : (N, 2) float64 or None
        ``(row, col)`` of every vertex in pixel units when the path does not run through cell
        centres (the eikonal solver's paths; ``cells`` then holds the cells they lie in).
    battery : anisonav.search.exact.battery.BatteryUse or None
        How a finite battery's charge runs along the path (plans with a battery only).
    """

    start: tuple
    goal: tuple
    cells: np.ndarray
    xy: np.ndarray
    cost: float
    length: float
    per_unit: dict
    clamped_gain: float = 0.0
    clamped_arcs: int = 0
    elevation_cost: float = 0.0
    pixels: np.ndarray | None = None
    graph_cost: float | None = None
    switchbacks: tuple = ()
    refined: bool = False
    points: np.ndarray | None = None
    slope_cost: float = 0.0
    battery: object = None


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Paths from one start (or the nearest of several, ``starts``) to one or more goals, and
    how they were found.

    ``method`` is ``'astar'``, ``'dijkstra'`` (both on potential-reduced costs when
    ``potential`` is not None) or ``'label-correcting'``; ``heuristic`` says whether the search
    was aimed at the goals (A*): if not, its paths do not depend on which goals it was given.
    ``settled`` counts the cells the search closed; ``stats`` (a
    :class:`~anisonav.search.astar.corridor.SearchStats`, None for the other searches) says how much
    of the map an A* with coarse bounds touched.
    """

    paths: list
    method: str
    neighbourhood: int
    edge_cost: str
    gains: str
    potential: tuple | None
    elapsed: float
    settled: int = 0
    notes: list = dataclass_field(default_factory=list)
    heuristic: bool = False
    stats: object = None
    starts: tuple = ()


@dataclass(frozen=True, eq=False)
class CostToGo:
    """Accumulated cost from a start to every cell, and the arc that reaches each.

    Attributes
    ----------
    cost : (rows, cols) float64
        ``+inf`` where unreachable.
    direction : (rows, cols) int8
        Index into ``offsets`` of the arc arriving at the cell; -1 at the start and where
        unreachable.  The previous cell is ``(row - offsets[d, 1], col - offsets[d, 0])``.
    offsets : (K, 2) int64
        ``(dcol, drow)`` of the neighbourhood.
    starts : tuple of (int, int)
        Every start of a multi-source search (``start`` is the first); ``(start,)`` or empty
        for one.
    """

    start: tuple
    cost: np.ndarray
    direction: np.ndarray
    offsets: np.ndarray
    method: str
    elapsed: float
    starts: tuple = ()

    @cached_property
    def allocation(self) -> np.ndarray:
        """``(rows, cols)`` int32: the index in :attr:`starts` of each cell's nearest start
        (its least-cost path's), -1 where unreached (:mod:`anisonav.search.exact.allocation`)."""
        starts = self.starts or (self.start,)
        if len(starts) == 1:
            return np.where(np.isfinite(self.cost), 0, -1).astype(np.int32)
        from .exact.allocation import allocate

        return allocate(self.direction, self.offsets, starts)


@dataclass(frozen=True, eq=False)
class NegativeLoop:
    """A closed loop of negative total cost (cells in travel order, first not repeated)."""

    cells: np.ndarray
    xy: np.ndarray
    units: list
    cost: float

    def describe(self) -> str:
        first = self.xy[0]
        return (
            f"a loop of {len(self.cells)} cells with total cost {self.cost:.6g} through "
            f"{', '.join(self.units)}, starting at cell (col {self.cells[0][1]}, row "
            f"{self.cells[0][0]}), x={first[0]:.6g} y={first[1]:.6g}"
        )
