"""Point-to-point plans on rasters larger than memory, reading only windows of them.

The labels come from a :class:`WindowSource` (the application layer's: a raster read by windows,
:mod:`anisonav.io.windows`, compiled into fields); only windows around the start and the goals
are asked for.  :func:`plan_windowed` plans in two steps:

1. **An upper bound.**  A first window, the points' bounding box grown by a margin, is read and
   a quick feasible path found in it by weighted A* (:mod:`anisonav.search.astar.corridor`): its
   reduced cost ``U_i`` to each goal bounds the optimum of the *whole raster* from above.
2. **The ellipse window.**  No path of reduced cost ``≤ U_i`` leaves the ellipse
   ``|X − X_s| + |X − X_g| ≤ U_i / m`` (``m`` the least reduced cost per metre of the legend's
   units; :mod:`anisonav.search.astar.ellipse`).  The bounding box of the ellipses is read (or cut
   from the first window when it lies inside) and the exact coarse-bounded A* runs there,
   restricted to the corridor of blocks whose bound ``h_start + h_goal`` does not exceed
   ``U``.  Its optimum is the whole raster's: the ellipse *is* the certificate, known before
   the labels are read, so the window never has to grow.

When the ellipse window would exceed ``max_memory`` (a cheap unit far below the others makes
``m`` small), or the raster is geographic (one Jacobian per row), the plan falls back to growing
windows: a path that leaves a window must first reach a cell ``x`` within the stencil radius of
its edge and, after its last return, leave a cell ``y`` of the same band, so it costs at least

    min_band h_start(x) + min_band h_goal(y)

(coarse bounds of the window, on reduced costs, which are ≥ 0 outside as well: the potential is
solved over every passable unit of the legend, present in the window or not).  When that bound
does not exceed the cost found, the window grows (the margin by half) and the search runs again;
a window that would need more than ``max_memory`` raises
:class:`~anisonav.errors.MemoryLimitError` before reading it.

"""
from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ...errors import InputError, MemoryLimitError, UnreachableError

#: Bytes per cell of a windowed search besides the labels: unit index 1 and the exact search's
#: state 26 on the bucket queue (distance 8, parent 1, cached bound 8, links 8, state 1; 21 on
#: the heap), or, before it, the label lookup's transient 4 + slack.
BYTES_PER_CELL = 30
#: How much the margin grows when the certificate fails.
GROWTH = 1.5
#: Default share of the machine's memory a windowed search may use.
MEMORY_SHARE = 0.5


def size_text(n: float) -> str:
    return f"{n / 1e9:.2f} GB" if n >= 1e9 else f"{n / 1e6:.1f} MB"


def machine_memory() -> int:
    """Physical memory of the machine in bytes (0 if unknown)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return 0


def default_max_memory() -> int:
    """:data:`MEMORY_SHARE` of the machine's memory (4 GB if it cannot be found)."""
    total = machine_memory()
    return int(MEMORY_SHARE * total) if total else 4 * 10**9


@dataclass(frozen=True)
class Window:
    """Rows ``row0:row1`` and columns ``col0:col1`` of a raster."""

    row0: int
    row1: int
    col0: int
    col1: int

    @property
    def shape(self) -> tuple[int, int]:
        return self.row1 - self.row0, self.col1 - self.col0

    @property
    def cells(self) -> int:
        return self.shape[0] * self.shape[1]

    def local(self, cell) -> tuple[int, int]:
        return int(cell[0]) - self.row0, int(cell[1]) - self.col0

    def around(cells, margin: int, shape) -> "Window":
        """The bounding box of ``cells`` grown by ``margin`` cells, clipped to ``shape``."""
        rows = [c[0] for c in cells]
        cols = [c[1] for c in cells]
        return Window(max(min(rows) - margin, 0), min(max(rows) + margin + 1, shape[0]),
                      max(min(cols) - margin, 0), min(max(cols) + margin + 1, shape[1]))

    around = staticmethod(around)


class WindowSource(Protocol):
    """The labels of a raster, window by window, compiled into fields (what a windowed plan reads).

    ``path`` names the raster in messages; ``itemsize`` is the bytes per label; ``cells_read``
    counts the label cells read so far; ``crs`` is the raster's (None if not georeferenced).
    """

    path: str
    shape: tuple
    itemsize: int
    crs: object
    cells_read: int

    def probe_field(self):
        """A field holding every unit of the legend once (its potential covers them all)."""

    def field(self, window, labels=None) -> tuple:
        """``(labels, field)`` of a window: ``labels`` read, unless given (cut from a larger
        window already read)."""


@dataclass(frozen=True)
class WindowedResult:
    """What :func:`plan_windowed` returns: the plan and how it got there.

    Attributes
    ----------
    result : anisonav.search.results.PlanResult
        Paths in the whole raster's cells and coordinates.
    window : Window
        The final window.
    windows : int
        How many windows were read and searched (the first one, then the ellipse or the grown
        ones).
    cells_read : int
        Label cells read from the file, over all windows.
    certified : bool
        True when a certificate proved the window's optimum global (False only when the
        window is the whole raster, which needs no proof).
    certificate : str
        ``'ellipse'``, ``'band'`` (the grown windows' coarse bound) or ``'whole raster'``.
    upper_bound : float
        The largest reduced cost of the first window's feasible paths (+inf if none).
    elapsed : dict
        Seconds spent reading and compiling labels (``read``), in the upper-bound pass
        (``upper``) and in the exact search (``search``, coarse bounds included).
    """

    result: object
    window: Window
    windows: int
    cells_read: int
    certified: bool
    certificate: str = ""
    upper_bound: float = float("inf")
    elapsed: dict = dataclasses.field(default_factory=dict)


class _Session:
    """One windowed plan's state: the source, the probe's tables, the points, the clock."""

    def __init__(self, raster, probe, start, goals, options, max_memory):
        self.raster, self.probe = raster, probe
        self.start, self.goals = start, goals
        self.options = options  # neighbourhood, edge_cost, gains, relax
        self.max_memory = max_memory
        self.windows = 0
        self.elapsed = {"read": 0.0, "upper": 0.0, "search": 0.0}

    def fits(self, window) -> bool:
        return window.cells * (BYTES_PER_CELL + self.raster.itemsize) <= self.max_memory

    def refuse(self, window):
        need = window.cells * (BYTES_PER_CELL + self.raster.itemsize)
        raise MemoryLimitError(
            f"{self.raster.path}: the plan needs a window of {window.shape[1]} × "
            f"{window.shape[0]} cells (about {size_text(need)}), more than the "
            f"{size_text(self.max_memory)} allowed (--max-memory)")

    def load(self, window, labels=None):
        """Read (or take) a window's labels; ``(field, source planner, start, goals)`` local."""
        from ..api import Planner

        if not self.fits(window):
            self.refuse(window)
        t0 = time.perf_counter()
        self.windows += 1
        labels, field = self.raster.field(window, labels)
        s_local = field.check_cell(window.local(self.start), "start")
        g_local = [field.check_cell(window.local(g), f"goal {i + 1}")
                   for i, g in enumerate(self.goals)]
        # Projected rasters share one Jacobian: the probe's tables and potential serve every
        # window.  Geographic ones have a Jacobian per row (and no potential, ℓ = 0): the
        # window's own tables.
        source = self.probe if field.uniform else Planner(field, *self.options, refine=False)
        self.elapsed["read"] += time.perf_counter() - t0
        return labels, field, source, s_local, g_local

    def search(self, field, source, s_local, g_local, *, corridor, upper=None, weighted=False):
        """The exact search (or, ``weighted``, only the upper-bound pass) on a window."""
        from ..costs.arcs import kernel_arrays, variant
        from .bounded import run_bounded
        from .coarse import build_grid, coarse_bound
        from .corridor import UPPER_WEIGHT, bounded_search

        arrays = kernel_arrays(field, source.tables)
        key = variant(field, source.tables)
        t0 = time.perf_counter()
        if weighted:
            cols = field.shape[1]
            grid = build_grid(field, source.tables, source.potential)
            back = coarse_bound(grid, g_local)
            goal_nodes = np.array([g[0] * cols + g[1] for g in g_local], dtype=np.int64)
            dist, _, settled = run_bounded(key, arrays, source.graph.reduction, source.graph.lower,
                                           s_local[0] * cols + s_local[1], goal_nodes, back,
                                           np.isfinite(grid.rho), weight=UPPER_WEIGHT)
            self.elapsed["upper"] += time.perf_counter() - t0
            return [float(dist[n]) for n in goal_nodes], settled
        out = bounded_search(field, source.tables, arrays, source.potential, source.graph.reduction,
                             source.graph.lower, key, s_local, g_local, corridor=corridor,
                             greatest=source.graph.greatest_arc, upper=upper)
        self.elapsed["search"] += time.perf_counter() - t0
        return out


def _cut(labels, outer, inner):
    """The labels of window ``inner`` from those of ``outer``, which holds it."""
    return labels[inner.row0 - outer.row0:inner.row1 - outer.row0,
                  inner.col0 - outer.col0:inner.col1 - outer.col0]


def _inside(inner, outer) -> bool:
    return (outer.row0 <= inner.row0 and inner.row1 <= outer.row1
            and outer.col0 <= inner.col0 and inner.col1 <= outer.col1)


def plan_windowed(raster, start, goals, *, neighbourhood=32, edge_cost="segment",
                  gains="exact", relax=True, refine=True, max_memory=None, margin=None,
                  corridor=True, ellipse=True):
    """Least-cost paths from ``start`` to ``goals`` reading only windows of the raster.

    Parameters
    ----------
    raster : WindowSource
        The raster's labels by windows (:func:`anisonav.app.windowed.plan_on_windows` builds
        one from a file and a legend).
    start, goals : (row, col) and list of (row, col)
        Cells of the whole raster.
    neighbourhood, edge_cost, gains, relax, refine :
        As for :class:`~anisonav.search.api.Planner`.
    max_memory : int, optional
        Bytes a window may take (:data:`BYTES_PER_CELL` per cell); default
        :func:`default_max_memory`.
    margin : int, optional
        Margin of the first window around the bounding box of the points, in cells (default:
        a quarter of its larger side, at least 64).
    corridor : bool
        Restrict the exact search to the corridor of the upper bound
        (:mod:`anisonav.search.astar.corridor`).
    ellipse : bool
        Plan on the ellipse window of the first window's upper bound (module docstring);
        False: grow windows until the band certificate holds (slower; for comparison).

    Returns
    -------
    WindowedResult

    Raises
    ------
    InputError
        Unreadable labels, points outside the raster or impassable.
    MemoryLimitError
        The window the certificate asks for would need more than ``max_memory``.
    UnreachableError
        No path within the whole raster.
    NegativeLoopError / InputError
        The legend admits no potential (windowed plans need one; plan the whole raster).
    """
    from ..api import Planner
    from ..assembly import plan_result
    from .ellipse import ellipse_window, least_rate

    max_memory = int(default_max_memory() if max_memory is None else max_memory)
    goals = [tuple(int(v) for v in g) for g in goals]
    start = tuple(int(v) for v in start)
    options = (neighbourhood, edge_cost, gains, relax)
    _check_inside(raster.shape, start, goals)
    probe = Planner(raster.probe_field(), *options, refine=False)
    if not probe.exact_dijkstra:
        raise InputError("windowed plans need a legend whose units admit a linear "
                         "potential (no gains that could loop); plan the whole raster")
    session = _Session(raster, probe, start, goals, options, max_memory)
    points = [start, *goals]
    span = max(max(p[0] for p in points) - min(p[0] for p in points),
               max(p[1] for p in points) - min(p[1] for p in points))
    margin = int(margin if margin is not None else max(64, span // 4))
    found = None
    geographic = raster.crs is not None and raster.crs.is_geographic  # a Jacobian per row
    if ellipse and not geographic:
        found = _plan_in_ellipse(session, points, margin, corridor, ellipse_window,
                                 least_rate(probe.field, probe.tables, probe.potential))
    if found is None:
        found = _plan_by_growing(session, points, margin, corridor)
    window, field, s_local, g_local, parent, stats, certificate, upper = found
    unreachable = [g for g, gl in zip(goals, g_local) if g != start and parent[gl] < 0]
    if unreachable:
        raise UnreachableError.for_goals(unreachable)
    # Accounting (and refinement) on the window's field; then cells in the whole raster.
    local = Planner(field, neighbourhood, edge_cost, gains, relax, refine)
    local_result = plan_result(local, [s_local], g_local, parent, "astar", stats.settled,
                               sum(session.elapsed.values()), None, stats)
    result = dataclasses.replace(
        _in_raster(local_result, window, start, goals),
        potential=tuple(probe.potential.tolist()) if probe.potential.any() else None)
    return WindowedResult(result=result, window=window, windows=session.windows,
                          cells_read=raster.cells_read,
                          certified=certificate != "whole raster", certificate=certificate,
                          upper_bound=upper, elapsed=dict(session.elapsed))


def _check_inside(shape, start, goals):
    rows, cols = shape
    for what, (r, c) in [("start", start)] + [(f"goal {i + 1}", g) for i, g in enumerate(goals)]:
        if not (0 <= r < rows and 0 <= c < cols):
            raise InputError(f"{what} (col {c}, row {r}) is outside the raster ({cols} "
                             f"columns × {rows} rows)")


def _in_raster(local_result, window, start, goals):
    """A window's plan with its paths' cells and pixels in the whole raster's."""
    offset = np.array([window.row0, window.col0])
    shift = np.array([window.col0, window.row0], dtype=float)
    paths = [dataclasses.replace(
        p, start=start, goal=goal, cells=p.cells + offset,
        pixels=None if p.pixels is None else p.pixels + shift)
        for p, goal in zip(local_result.paths, goals)]
    return dataclasses.replace(local_result, paths=paths)


def _plan_in_ellipse(session, points, margin, corridor, ellipse_window, rate):
    """Steps 1 and 2 of the module docstring; None when the ellipse window cannot be used."""
    raster = session.raster
    shape = raster.shape
    window = Window.around(points, margin, shape)
    while True:  # a first window holding a path to every goal
        if not session.fits(window):
            return None
        labels, field, source, s_local, g_local = session.load(window)
        uppers, _ = session.search(field, source, s_local, g_local, corridor=False,
                                   weighted=True)
        if all(np.isfinite(uppers)):
            break
        if window.shape == shape:  # some goal is unreachable: the exact search says which
            dist, parent, stats = session.search(field, source, s_local, g_local,
                                                 corridor=False)
            return window, field, s_local, g_local, parent, stats, "whole raster", np.inf
        margin *= 2
        window = Window.around(points, margin, shape)
    box = ellipse_window(session.start, session.goals, uppers, rate,
                         session.probe.field.jacobians[0], shape)
    if box is None:  # unreachable within the whole raster, or a unit of zero cost
        return None
    final = Window(*box)
    if not session.fits(final):
        return None
    if _inside(final, window):
        labels, field, source, s_local, g_local = session.load(final, _cut(labels, window, final))
    else:
        del labels, field
        labels, field, source, s_local, g_local = session.load(final)
    upper = max(uppers)
    dist, parent, stats = session.search(field, source, s_local, g_local, corridor=corridor,
                                         upper=upper)
    return final, field, s_local, g_local, parent, stats, "ellipse", upper


def _plan_by_growing(session, points, margin, corridor):
    """Grow windows until the band certificate (module docstring) holds."""
    from .coarse import band_minimum, build_grid, coarse_bound

    raster = session.raster
    rows, cols = raster.shape
    radius = int(np.abs(session.probe.tables.offsets).max())
    while True:
        window = Window.around(points, margin, raster.shape)
        _, field, source, s_local, g_local = session.load(window)
        dist, parent, stats = session.search(field, source, s_local, g_local,
                                             corridor=corridor)
        if window.shape == raster.shape:
            return window, field, s_local, g_local, parent, stats, "whole raster", np.inf
        found = max(float(dist[g]) for g in g_local)
        grid = build_grid(field, source.tables, source.potential, k=stats.block)
        edges = (window.row0 > 0, window.row1 < rows, window.col0 > 0, window.col1 < cols)
        exit_start = band_minimum(coarse_bound(grid, [s_local]), radius, edges)
        exit_goal = band_minimum(coarse_bound(grid, g_local), radius, edges)
        if exit_start + exit_goal >= found:
            return window, field, s_local, g_local, parent, stats, "band", np.inf
        margin = int(margin * GROWTH) + 1
