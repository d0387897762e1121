"""Label rasters read by windows: point-to-point plans on rasters larger than memory.

A tiled GeoTIFF, COG or VRT is opened with rasterio and only a window around the start and the
goals is read (whole tiles at a time, by GDAL).  :func:`plan_windowed` plans inside the window
with the coarse-bounded A* (:mod:`anisonav.search.corridor`) and then *proves* the window was
large enough: a path that leaves it must first reach a cell ``x`` within the stencil radius of
its edge and, after its last return, leave a cell ``y`` of the same band, so it costs at least

    min_band h_start(x) + min_band h_goal(y)

(coarse bounds of the window, on reduced costs, which are ≥ 0 outside as well: the potential is
solved over every passable unit of the legend, present in the window or not).  When that
certificate does not exceed the cost found, the window grows (the margin by half) and the search
runs again; a window that would need more than ``max_memory`` raises
:class:`MemoryLimitError` before reading it.

Legends with terrain inputs (DEM, auxiliary rasters) are not read by windows yet.
"""
from __future__ import annotations

import dataclasses
import os
import time
import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import AnisonavError, InputError, UnreachableError

#: Bytes per cell of a windowed search besides the labels: unit index 1, A* state 21 (distance
#: 8, parent 1, heap position 4, cached bound 8), the label lookup's transient 4 + slack.
BYTES_PER_CELL = 30
#: How much the margin grows when the certificate fails.
GROWTH = 1.5
#: Default share of the machine's memory a windowed search may use.
MEMORY_SHARE = 0.5


class MemoryLimitError(AnisonavError):
    """The window a plan needs would not fit in the memory allowed (exit 1)."""


def _size(n: float) -> str:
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


class WindowedRaster:
    """A single-band label raster read window by window.

    Parameters
    ----------
    path : str or os.PathLike

    Examples
    --------
    >>> import tempfile, rasterio
    >>> from affine import Affine
    >>> path = tempfile.mkdtemp() + "/labels.tif"
    >>> with rasterio.open(path, "w", driver="GTiff", width=40, height=30, count=1,
    ...                    dtype="uint8", transform=Affine(10, 0, 0, 0, -10, 300)) as dst:
    ...     dst.write(np.arange(1200, dtype=np.uint8).reshape(1, 30, 40) % 3)
    >>> with WindowedRaster(path) as raster:
    ...     raster.shape, raster.read(Window(2, 4, 5, 8)).tolist()
    ((30, 40), [[1, 2, 0], [2, 0, 1]])
    """

    def __init__(self, path):
        import rasterio
        from rasterio.errors import NotGeoreferencedWarning, RasterioError

        self.path = os.fspath(path)
        if not os.path.exists(self.path) and "://" not in self.path \
                and not self.path.startswith("/vsi"):
            raise InputError(f"{self.path}: no such file")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                self._src = rasterio.open(self.path)
            except (RasterioError, OSError) as exc:
                reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                raise InputError(f"{self.path}: not a raster GDAL can read ({reason})") from None
        if self._src.count != 1:
            self._src.close()
            raise InputError(f"{self.path}: has {self._src.count} bands; a label raster has "
                             "exactly one")
        if not np.issubdtype(np.dtype(self._src.dtypes[0]), np.integer):
            self._src.close()
            raise InputError(f"{self.path}: windowed reading needs an integer label band, "
                             f"not {self._src.dtypes[0]}")
        not_georef = any(issubclass(w.category, NotGeoreferencedWarning) for w in caught)
        self.georeferenced = not (not_georef or (self._src.crs is None
                                                 and self._src.transform.is_identity))
        self.shape = (self._src.height, self._src.width)
        nodata = self._src.nodata
        self.nodata = int(nodata) if nodata is not None and np.isfinite(nodata) \
            and float(nodata) == int(nodata) else None
        if self.georeferenced:
            self.transform, self.crs = self._src.transform, self._src.crs
        else:
            from .raster import ungeoreferenced_transform

            self.transform, self.crs = ungeoreferenced_transform(self.shape[0]), None
        self.itemsize = np.dtype(self._src.dtypes[0]).itemsize
        self.cells_read = 0

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        self._src.close()

    def window_transform(self, window: Window):
        """The affine transform of a window's pixel grid."""
        return self.transform * self.transform.translation(window.col0, window.row0)

    def read(self, window: Window) -> np.ndarray:
        """The labels of a window, (rows, cols), as stored."""
        from rasterio.windows import Window as RioWindow

        self.cells_read += window.cells
        return self._src.read(1, window=RioWindow(window.col0, window.row0,
                                                  window.col1 - window.col0,
                                                  window.row1 - window.row0))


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
        How many windows were searched (1 + the number of times it grew).
    cells_read : int
        Label cells read from the file, over all windows.
    certified : bool
        True when the certificate proved the window's optimum global (False only when the
        window is the whole raster, which needs no proof).
    """

    result: object
    window: Window
    windows: int
    cells_read: int
    certified: bool


def _probe_planner(legend, transform, crs, shape, neighbourhood, edge_cost, gains, relax):
    """A Planner whose potential covers every passable unit of the legend (a 1-row field)."""
    from ..field import compile_field
    from ..search.api import Planner

    values = np.array([[u.value for u in legend.units]], dtype=np.int64)
    return Planner(compile_field(values, legend, transform=transform, crs=crs),
                   neighbourhood, edge_cost, gains, relax=relax, refine=False)


def plan_windowed(path, legend, start, goals, *, neighbourhood=32, edge_cost="segment",
                  gains="exact", relax=True, refine=True, max_memory=None, margin=None,
                  corridor=False):
    """Least-cost paths from ``start`` to ``goals`` reading only a window of the raster.

    Parameters
    ----------
    path : str or os.PathLike
        A single-band integer label raster (tiled GeoTIFFs and COGs read fastest).
    legend : anisonav.model.legend.Legend
        Without terrain inputs.
    start, goals : (row, col) and list of (row, col)
        Cells of the whole raster.
    neighbourhood, edge_cost, gains, relax, refine :
        As for :class:`~anisonav.search.api.Planner`.
    max_memory : int, optional
        Bytes a window may take (:data:`BYTES_PER_CELL` per cell); default
        :func:`default_max_memory`.
    margin : int, optional
        First margin around the bounding box of the points, in cells (default: half its larger
        side, at least 64).
    corridor : bool
        Restrict the fine search to the corridor (see :mod:`anisonav.search.corridor`).

    Returns
    -------
    WindowedResult

    Raises
    ------
    InputError
        Unreadable raster, points outside it or impassable, a terrain legend.
    MemoryLimitError
        The window the certificate asks for would need more than ``max_memory``.
    UnreachableError
        No path within the whole raster.
    NegativeLoopError / InputError
        The legend admits no potential (windowed plans need one; plan the whole raster).
    """
    from ..field import compile_field
    from ..search.api import Planner
    from ..search.arcs import kernel_arrays, variant
    from ..search.coarse import band_minimum, build_grid, coarse_bound
    from ..search.corridor import bounded_search

    if legend.needs_terrain:
        raise InputError("windowed reading supports legends without terrain inputs (DEM, "
                         "rasters) only; plan without --max-memory")
    max_memory = int(default_max_memory() if max_memory is None else max_memory)
    goals = [tuple(int(v) for v in g) for g in goals]
    start = tuple(int(v) for v in start)
    with WindowedRaster(path) as raster:
        rows, cols = raster.shape
        for what, (r, c) in [("start", start)] + [(f"goal {i + 1}", g) for i, g in
                                                  enumerate(goals)]:
            if not (0 <= r < rows and 0 <= c < cols):
                raise InputError(f"{what} (col {c}, row {r}) is outside the raster ({cols} "
                                 f"columns × {rows} rows)")
        probe = _probe_planner(legend, raster.transform, raster.crs, raster.shape,
                               neighbourhood, edge_cost, gains, relax)
        if not probe.exact_dijkstra:
            raise InputError("windowed plans need a legend whose units admit a linear "
                             "potential (no gains that could loop); plan the whole raster")
        points = [start, *goals]
        span = max(max(p[0] for p in points) - min(p[0] for p in points),
                   max(p[1] for p in points) - min(p[1] for p in points))
        margin = int(margin if margin is not None else max(64, span // 2))
        radius = int(np.abs(probe.tables.offsets).max())
        windows = 0
        while True:
            window = Window.around(points, margin, raster.shape)
            need = window.cells * (BYTES_PER_CELL + raster.itemsize)
            if need > max_memory:
                raise MemoryLimitError(
                    f"{raster.path}: the plan needs a window of {window.shape[1]} × "
                    f"{window.shape[0]} cells (about {_size(need)}), more than the "
                    f"{_size(max_memory)} allowed (--max-memory)")
            windows += 1
            labels = raster.read(window)
            field = compile_field(labels, legend, transform=raster.window_transform(window),
                                  crs=raster.crs, nodata=raster.nodata, source=raster.path)
            s_local = field.check_cell(window.local(start), "start")
            g_local = [field.check_cell(window.local(g), f"goal {i + 1}")
                       for i, g in enumerate(goals)]
            # Projected rasters share one Jacobian: the probe's tables and potential serve every
            # window.  Geographic ones have a Jacobian per row (and no potential, ℓ = 0): the
            # window's own tables.
            source = probe if field.uniform else Planner(field, neighbourhood, edge_cost, gains,
                                                         relax=relax, refine=False)
            tables = source.tables
            arrays = kernel_arrays(field, tables)
            t0 = time.perf_counter()
            dist, parent, stats = bounded_search(
                field, tables, arrays, source.potential, source._reduction, source._lower,
                variant(field, tables), s_local, g_local, corridor=corridor)
            elapsed = time.perf_counter() - t0
            whole = window.shape == raster.shape
            found = max(float(dist[g]) for g in g_local)
            if whole:
                certified = False
                break
            grid = build_grid(field, tables, source.potential, k=stats.block)
            edges = (window.row0 > 0, window.row1 < rows, window.col0 > 0, window.col1 < cols)
            exit_start = band_minimum(coarse_bound(grid, [s_local]), radius, edges)
            exit_goal = band_minimum(coarse_bound(grid, g_local), radius, edges)
            if exit_start + exit_goal >= found:
                certified = True
                break
            margin = int(margin * GROWTH) + 1
        unreachable = [g for g, gl in zip(goals, g_local) if g != start and parent[gl] < 0]
        if unreachable:
            shown = ", ".join(f"(col {c}, row {r})" for r, c in unreachable)
            raise UnreachableError(f"no path from the start reaches goal cell(s) {shown}",
                                   unreachable)
        # Accounting (and refinement) on the window's field; then cells in the whole raster.
        local = Planner(field, neighbourhood, edge_cost, gains, relax, refine)
        local_result = local._result([s_local], g_local, parent, "astar", stats.settled, elapsed,
                                     None, stats)
        offset = np.array([window.row0, window.col0])
        shift = np.array([window.col0, window.row0], dtype=float)
        paths = [dataclasses.replace(
            p, start=start, goal=goal, cells=p.cells + offset,
            pixels=None if p.pixels is None else p.pixels + shift)
            for p, goal in zip(local_result.paths, goals)]
        result = dataclasses.replace(
            local_result, paths=paths,
            potential=tuple(probe.potential.tolist()) if probe.potential.any() else None)
        return WindowedResult(result=result, window=window, windows=windows,
                              cells_read=raster.cells_read, certified=certified)
