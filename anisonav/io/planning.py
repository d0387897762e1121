"""The steps of one planning query, shared by ``anisonav plan``, ``check``, ``compile`` and
:func:`anisonav.batch`: load the inputs, compile the field, resolve and check the points, turn a
result into GeoJSON text and overlay PNG bytes, and write all outputs or none.

Keeping them in one place is what makes a batch job's outputs the same bytes as
``anisonav plan``'s for the same query.
"""
from __future__ import annotations

import contextlib
import math

import numpy as np

from ..errors import InputError, NegativeLoopError

__all__ = [
    "load_inputs", "compile_raster", "resolve_points", "check_passable", "loop_message",
    "loop_of", "geojson_text", "overlay_png", "loop_png", "overlay_tif", "write_all",
]


def load_inputs(raster_path, legend_path):
    """The legend, then the raster (each error names its file); no raster if its path is None."""
    from ..model.legend import load_legend
    from .raster import read_labels

    legend = load_legend(legend_path)
    raster = read_labels(raster_path) if raster_path is not None else None
    return legend, raster


def compile_raster(raster, legend, *, dem=None, rasters=None):
    """The field of ``raster`` under ``legend``; an all-nodata raster is bad input.

    A legend with terrain features (issue 7) reads its DEM and auxiliary rasters (``dem`` and
    ``rasters`` ``{name: path}`` override the legend's paths): see :mod:`anisonav.terrain`.
    """
    from ..field import compile_field

    if raster.nodata is not None and raster.nodata_mask.all():
        raise InputError(f"{raster.path}: every cell is nodata ({raster.nodata}); nothing to plan on")
    if legend.needs_terrain or dem is not None or rasters:
        from ..terrain import field_of_raster

        return field_of_raster(raster, legend, rasters=rasters, dem=dem)
    return compile_field(raster.labels, legend, transform=raster.transform, crs=raster.crs,
                         nodata=raster.nodata, source=raster.path)


def resolve_points(raster, start, goals, mode):
    """``(start Point or None, [goal Points])`` from their ``X,Y`` texts in ``mode``."""
    from .coords import resolve_point

    start_pt = resolve_point(raster, start, mode, "--start") if start is not None else None
    goal_pts = [resolve_point(raster, g, mode, "--goal") for g in goals]
    return start_pt, goal_pts


def check_passable(field, point) -> None:
    """A start or goal in an impassable or nodata cell is bad input, named as the user gave it."""
    from ..field import NODATA_NAME

    row, col = point.cell
    unit = int(field.unit_index[row, col])
    if field.passable[unit]:
        return
    name = field.names[unit]
    where = f"cell (col {col}, row {row})"
    if name == NODATA_NAME and field.legend.unit_named(NODATA_NAME) is None:
        raise InputError(f"{point.label} is in a nodata {where}, which the legend makes impassable")
    raise InputError(f"{point.label} is in impassable unit {name!r}, {where}")


def loop_message(raster, err: NegativeLoopError) -> str:
    """Where a negative loop is: cost, units, cells, map (and lon/lat) coordinates, the way out."""
    cells = [tuple(int(v) for v in c) for c in err.cells]
    parts = [f"the map holds a closed loop of negative cost {err.cost:.6g}"]
    if err.units:
        parts.append(f"through {', '.join(err.units)}")
    if cells:
        rows = [r for r, _ in cells]
        cols = [c for _, c in cells]
        shown = " → ".join(f"{c},{r}" for r, c in cells[:6]) + (" → …" if len(cells) > 6 else "")
        parts.append(f"over {len(cells)} cells (COL,ROW {shown}; cols {min(cols)}–{max(cols)}, "
                     f"rows {min(rows)}–{max(rows)})")
        if err.xy:
            x, y = err.xy[0]
            where = f"at x={x:.10g} y={y:.10g}"
            if raster is not None and raster.crs is not None:
                from .coords import map_to_lonlat

                lon, lat = map_to_lonlat(raster.crs, [x], [y])
                where += f" (lon {lon[0]:.6f}, lat {lat[0]:.6f})"
            parts.append(f"starting {where}")
    return (" ".join(parts) + ": gains there are unbounded, so no least-cost path exists; "
            "use --gains clamp to plan with negative arc costs set to zero")


def loop_of(err: NegativeLoopError):
    """The :class:`~anisonav.search.results.NegativeLoop` carried by a :class:`NegativeLoopError`."""
    from ..search.results import NegativeLoop

    cells = np.asarray(err.cells, dtype=np.int64).reshape(-1, 2)
    xy = np.asarray(err.xy, dtype=float).reshape(-1, 2)
    return NegativeLoop(cells=cells, xy=xy, units=list(err.units), cost=float(err.cost))


def geojson_text(result, raster, start, goals, *, neighbourhood, edge_cost, gains,
                 projected=False, precision=-1, indent=None, timings=False) -> str:
    """The GeoJSON FeatureCollection of a ``plan()`` result, serialised, with a final newline."""
    from .geojson import dumps, paths_collection

    collection = paths_collection(
        result, raster, start, goals, neighbourhood=neighbourhood, edge_cost=edge_cost,
        gains=gains, projected=projected, precision=precision, timings=timings)
    return dumps(collection, indent=indent) + "\n"


def _overlay_geometry(raster) -> dict:
    """What the overlays need of the raster besides its labels: grid, CRS, nodata, name."""
    import os

    return dict(nodata=raster.nodata, transform=raster.transform, crs=raster.crs,
                name=os.path.basename(raster.path) if raster.path else None)


def overlay_png(raster, legend, result, start, goals, max_size=1600, *, field=None,
                arrows=False, hillshade=None) -> bytes:
    """The overlay PNG of a result: terrain, path(s), the start and the goal(s)."""
    from ..render import render_overlay

    return render_overlay(raster.labels, legend, result.paths, [start.cell],
                          [g.cell for g in goals], max_size=max_size, field=field,
                          arrows=arrows, hillshade=hillshade, **_overlay_geometry(raster))


def loop_png(raster, legend, err, start, goals, max_size=1600, *, field=None, arrows=False,
             hillshade=None) -> bytes:
    """The overlay PNG of a map that holds a negative loop: the loop, the start and the goal(s)."""
    from ..render import render_overlay

    return render_overlay(raster.labels, legend, (), [start.cell], [g.cell for g in goals],
                          loop=loop_of(err), max_size=max_size,
                          title="negative-cost loop: no least-cost path", field=field,
                          arrows=arrows, hillshade=hillshade, **_overlay_geometry(raster))


def overlay_tif(raster, legend, paths, start, goals, max_size=1600, *, loop=None, field=None,
                arrows=False, hillshade=None) -> bytes:
    """The overlay as an RGBA GeoTIFF on the raster's grid and CRS (bytes of the file)."""
    from ..render import overlay_geotiff

    geometry = _overlay_geometry(raster)
    del geometry["name"]
    return overlay_geotiff(raster.labels, legend, paths, [start.cell], [g.cell for g in goals],
                           loop=loop_of(loop) if loop is not None else None,
                           max_size=max_size, field=field, arrows=arrows, hillshade=hillshade,
                           **geometry)


def write_all(outputs, like):
    """All outputs or none: each goes to a temporary name; all are renamed once all are written.

    ``outputs``: ``(kind, path, payload)`` with kind ``'bytes'`` (payload: bytes) or
    ``'geotiff'`` (payload: ``(arrays, band names, dtype)``, on ``like``'s grid).
    """
    from .atomic import atomic_output
    from .raster import write_geotiff

    with contextlib.ExitStack() as stack:
        for kind, path, payload in outputs:
            tmp = stack.enter_context(atomic_output(path))
            if kind == "geotiff":
                arrays, names, dtype = payload
                write_geotiff(tmp, arrays, names, like=like, dtype=dtype, nodata=math.nan,
                              atomic=False)
            else:
                tmp.write_bytes(payload)
