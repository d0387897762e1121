"""Queries on rasters too large for memory: planned on a window
(:mod:`anisonav.search.astar.windowed` over a raster read by windows, :mod:`anisonav.io.windows`).

:func:`too_large` decides from the raster's header alone: the whole-raster plan would hold
about :data:`WHOLE_BYTES_PER_CELL` bytes per cell plus the labels; above the query's
``max_memory`` (default: half the machine's memory) :func:`plan_windowed_query` plans on a
window instead.  Only the GeoJSON can be written then: overlays and cost rasters need the
whole raster.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["RasterInfo", "RasterWindows", "plan_on_windows", "too_large", "plan_windowed_query",
           "WHOLE_BYTES_PER_CELL"]

#: Bytes per cell of a whole-raster plan besides the labels: unit index 1, the label lookup's
#: index 4, A* with coarse bounds 21 and the reshaped copies.
WHOLE_BYTES_PER_CELL = 30


@dataclass(frozen=True, eq=False)
class RasterInfo:
    """What the outputs need of a raster read by windows: its grid, not its labels (``labels``
    is a zero-byte stand-in of the right shape)."""

    labels: np.ndarray
    transform: object
    crs: object
    nodata: object
    path: str
    georeferenced: bool

    @property
    def shape(self):
        return tuple(self.labels.shape)

    def describe(self) -> str:
        crs = self.crs.to_string() if self.crs is not None else "no CRS (north-up unit pixels)"
        t = self.transform
        rows, cols = self.shape
        return f"{cols}×{rows} cells, {crs}, pixel {abs(t.a):g}×{abs(t.e):g} (read by windows)"


class RasterWindows:
    """A label raster read by windows and compiled with a legend: the
    :class:`~anisonav.search.astar.windowed.WindowSource` a windowed plan reads."""

    def __init__(self, raster, legend):
        self.raster, self.legend = raster, legend
        self.path, self.shape, self.crs = raster.path, raster.shape, raster.crs
        self.itemsize = raster.itemsize

    @property
    def cells_read(self) -> int:
        return self.raster.cells_read

    def probe_field(self):
        from ..field import compile_field

        values = np.array([[u.value for u in self.legend.units]], dtype=np.int64)
        return compile_field(values, self.legend, transform=self.raster.transform, crs=self.crs)

    def field(self, window, labels=None):
        from ..field import compile_field

        raster = self.raster
        if labels is None:
            labels = raster.read(window)
        return labels, compile_field(labels, self.legend,
                                     transform=raster.window_transform(window), crs=raster.crs,
                                     nodata=raster.nodata, source=raster.path)


def plan_on_windows(path, legend, start, goals, **options):
    """:func:`~anisonav.search.astar.windowed.plan_windowed` on the label raster at ``path`` read by
    windows, compiled with ``legend`` (which takes no terrain inputs)."""
    from ..io.windows import WindowedRaster
    from ..search.astar.windowed import plan_windowed

    if legend.needs_terrain:
        raise InputError("windowed reading supports legends without terrain inputs (DEM, "
                         "rasters) only; plan without --max-memory")
    with WindowedRaster(path) as raster:
        return plan_windowed(RasterWindows(raster, legend), start, goals, **options)


def _limit(query) -> int:
    from ..search.astar.windowed import default_max_memory

    return query.search.max_memory or default_max_memory()


def too_large(query) -> bool:
    """Whether the query's raster would not fit in its ``max_memory`` as a whole."""
    import rasterio
    from rasterio.errors import RasterioError

    if query.raster is None:
        return False
    try:
        with warnings.catch_warnings():  # NotGeoreferencedWarning: the reading says it, or not
            warnings.simplefilter("ignore")
            with rasterio.open(query.raster) as src:
                cells = src.width * src.height
                itemsize = np.dtype(src.dtypes[0]).itemsize
    except (RasterioError, OSError, TypeError, ValueError):
        return False  # the normal reading reports the problem
    need = cells * (WHOLE_BYTES_PER_CELL + itemsize)
    if query.terrain.cost_surface and need > _limit(query):
        from ..errors import MemoryLimitError
        from ..search.astar.windowed import size_text

        raise MemoryLimitError(f"{query.raster}: a cost surface of {cells:,} cells needs about "
                               f"{size_text(need)} as a whole, more than the {size_text(_limit(query))} "
                               "allowed (--max-memory); cost surfaces are not planned by windows "
                               "(a label raster and a legend are)")
    return need > _limit(query)


def plan_windowed_query(query, notify):
    """Run a query on a window of its raster; an :class:`~anisonav.app.run.Outcome`."""
    from ..io.windows import WindowedRaster
    from ..model.legend import load_legend
    from .inputs import locate_points
    from .run import Outcome

    legend = load_legend(query.legend)
    out = query.output
    limit = _limit(query)
    if out.png or out.wants_cost_to_go:
        raise InputError(f"{query.raster}: too large for --max-memory {limit / 1e9:.2f} GB as a "
                         "whole; it is planned on a window, which writes the GeoJSON only "
                         "(drop --png, --cost-raster, --direction-raster and --plot)")
    if len(query.points.starts) > 1 or query.points.starts_file is not None:
        raise InputError(f"{query.raster}: too large for --max-memory {limit / 1e9:.2f} GB as a "
                         "whole, and windowed reading plans from one start only")
    if legend.needs_terrain or query.terrain.given:
        raise InputError(f"{query.raster}: too large for --max-memory {limit / 1e9:.2f} GB as a "
                         "whole, and windowed reading does not take terrain inputs yet")
    with WindowedRaster(query.raster) as raster:
        info = RasterInfo(labels=np.broadcast_to(np.zeros((), np.uint8), raster.shape),
                          transform=raster.transform, crs=raster.crs, nodata=raster.nodata,
                          path=raster.path, georeferenced=raster.georeferenced)
    notify("info", f"{info.path}: {info.describe()}")
    start, goals = locate_points(info, query.points)
    notify("progress", "planning on a window of the raster")
    s = query.search
    from ..search.assembly import check_max_cost

    windowed = plan_on_windows(query.raster, legend, start.cell, [g.cell for g in goals],
                               neighbourhood=s.neighbourhood, edge_cost=s.edge_cost,
                               gains=s.gains, relax=s.relax, refine=s.refine, max_memory=limit)
    check_max_cost(s.max_cost, [g.cell for g in goals], windowed.result.paths)
    w = windowed.window
    notify("info", f"window rows {w.row0}–{w.row1}, cols {w.col0}–{w.col1} after "
                   f"{windowed.windows} search(es); {windowed.cells_read} label cells read")
    return Outcome(query, legend, info, None, start, goals, result=windowed.result)


