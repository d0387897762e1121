"""An outcome's outputs, as bytes or arrays, and writing them all or none.

Everything is computed before anything is written: a failure leaves no partial output.
"""
from __future__ import annotations

import threading
from typing import NamedTuple

import numpy as np

from ..model import libm

__all__ = ["Output", "outputs", "write", "geojson_text", "overlay_png", "loop_png", "allocation",
           "allocation_payload", "overlay_tif", "direction_bands", "RENDER_LOCK"]

#: Nodata of the allocation raster (cells no start reaches).
ALLOCATION_NODATA = -1

#: Matplotlib is not thread-safe (Dask workers may run tasks in threads): one cost plot at a
#: time. The overlays are anisonav's own drawing and need no lock.
RENDER_LOCK = threading.Lock()


class Output(NamedTuple):
    """One output file: ``kind`` ``'bytes'`` (``payload``: bytes) or ``'geotiff'``
    (``payload``: ``(arrays, band names, dtype)`` on the raster's grid)."""

    kind: str
    path: str
    payload: object


def _silent(level, message):
    return None


def geojson_text(outcome) -> str:
    """The GeoJSON FeatureCollection of an outcome's paths, serialised, with a final newline."""
    from ..io.geojson import dumps, paths_collection

    query = outcome.query
    out = query.output
    starts = outcome.all_starts
    start = outcome.start if len(starts) <= 1 else [outcome.start_of(p) for p in outcome.result.paths]
    collection = paths_collection(
        outcome.result, outcome.raster, start, outcome.goals,
        neighbourhood=query.search.neighbourhood, edge_cost=query.search.edge_cost,
        gains=query.search.gains, projected=out.projected, precision=out.precision,
        timings=out.timings, relax=query.search.relax, snap=query.points.snap is not None,
        elevations=elevations(outcome), z=out.z)
    return dumps(collection, indent=out.indent) + "\n"


def elevations(outcome) -> list | None:
    """Per path its :class:`~anisonav.terrain.profile.ElevationStats` when a DEM is known (the
    legend uses one), else None; ``--z`` or ``--profile`` without a DEM is bad input."""
    field = outcome.field
    out = outcome.query.output
    if field is None or field.heights is None:
        if out.z or out.profile:
            from ..errors import InputError

            what = "--z" if out.z else "--profile"
            raise InputError(f"{what} needs a DEM: a legend that uses one (dem: in the legend, "
                             "or --dem); this one has no elevation")
        return None
    cached = getattr(outcome, "_elevations", None)
    if cached is not None:
        return cached
    from ..terrain.profile import elevation_stats

    stats = [elevation_stats(field.heights, field.heights_known, field.transform, field.crs,
                             path.xy) for path in outcome.result.paths]
    object.__setattr__(outcome, "_elevations", stats)
    return stats


def _overlay_args(outcome) -> tuple:
    """What both overlays draw: ``(args, keyword args)`` of the renderers."""
    raster, out = outcome.raster, outcome.query.output
    extra = dict(nodata=raster.nodata, max_size=out.png_size, transform=raster.transform,
                 field=outcome.field, arrows=out.arrows, hillshade=out.hillshade)
    paths = ()
    if outcome.loop is not None:
        extra.update(loop=outcome.loop)
    else:
        paths = outcome.result.paths
    args = (raster.labels, outcome.legend, paths, [s.cell for s in outcome.all_starts],
            [g.cell for g in outcome.goals])
    return args, extra


def overlay_png(outcome) -> bytes:
    """The overlay PNG of an outcome: terrain, path(s) or the negative loop, start, goal(s),
    a title naming the raster, a legend with a scale bar and a north arrow."""
    import os

    from ..render import render_overlay

    args, extra = _overlay_args(outcome)
    if outcome.loop is not None:
        extra.update(title="negative-cost loop: no least-cost path")
    path = outcome.raster.path
    return render_overlay(*args, crs=outcome.raster.crs,
                          name=os.path.basename(path) if path else None,
                          route=_route(outcome), **extra)


def _route(outcome):
    """The title's points in the coordinates the user gave them (None: the cells, which are
    what ``--pixel`` gave)."""
    from ..render.overlay import route_text

    starts, goals = outcome.all_starts, outcome.goals
    if not starts or not goals or all(getattr(p, "mode", "pixel") == "pixel"
                                      for p in (starts[0], *goals)):
        return None
    start = starts[0]
    return route_text(_given(start), [_given(g) for g in goals])


def _given(point) -> tuple:
    """``(text, mode)`` of a Point, its text as typed (spaces dropped)."""
    return "".join(str(point.text).split()), point.mode


def profile_samples(outcome) -> list:
    """Per path ``(distance, height, cost)`` at its samples: ground distance from the start,
    the DEM's height (bilinear), the cost field from the start(s) at the sample's cell."""
    field, ctg = outcome.field, outcome.cost_to_go
    out = []
    for stats in elevations(outcome) or []:
        cost = np.full(len(stats.points), np.nan)
        if ctg is not None:
            from ..io.coords import cell_of_map

            rows, cols = ctg.cost.shape
            for k, (x, y) in enumerate(stats.points):
                r, c = cell_of_map(field.transform, float(x), float(y)) \
                    if field.transform is not None else (int(y), int(x))
                r, c = min(max(r, 0), rows - 1), min(max(c, 0), cols - 1)
                value = float(ctg.cost[r, c])
                cost[k] = value if np.isfinite(value) else np.nan
        out.append((stats.distance, stats.height, cost))
    return out


def profile_png(outcome) -> bytes:
    """The elevation profile PNG of an outcome (:mod:`anisonav.render.profile`)."""
    import os

    from ..render.profile import render_profile

    path = outcome.raster.path
    parts = [os.path.basename(path)] if path else []
    route = _route(outcome)
    if route:
        parts.append(route)
    unit = "m" if outcome.raster.crs is not None else "raster units"
    with RENDER_LOCK:
        return render_profile(profile_samples(outcome), "  ·  ".join(parts) or None, unit)


def overlay_tif(outcome) -> bytes:
    """The overlay as an RGBA GeoTIFF on the raster's grid and CRS, without text (bytes)."""
    from ..render import overlay_geotiff

    args, extra = _overlay_args(outcome)
    return overlay_geotiff(*args, crs=outcome.raster.crs, **extra)


def loop_png(outcome) -> bytes:
    """The overlay PNG of an outcome whose map holds a negative loop (see :func:`overlay_png`)."""
    return overlay_png(outcome)


def direction_bands(field, ctg):
    """Back-direction bands: azimuth (° clockwise from grid north) and the pixel step back."""
    d = np.asarray(ctg.direction)
    valid = d >= 0
    offsets = np.asarray(ctg.offsets, dtype=float)
    k = np.where(valid, d, 0).astype(np.int64)
    back_dcol = np.where(valid, -offsets[k, 0], np.nan) + 0.0  # no -0.0
    back_drow = np.where(valid, -offsets[k, 1], np.nan) + 0.0
    jac = np.asarray(field.jacobians)[np.asarray(field.row_class)]  # (rows, 2, 2)
    east = jac[:, None, 0, 0] * back_dcol + jac[:, None, 0, 1] * back_drow
    north = jac[:, None, 1, 0] * back_dcol + jac[:, None, 1, 1] * back_drow
    azimuth = np.where(valid, np.degrees(libm.arctan2(east, north)) % 360.0, np.nan)
    return [azimuth, back_dcol, back_drow], ["back_azimuth", "back_dcol", "back_drow"]


def allocation(outcome) -> np.ndarray:
    """The index of each cell's nearest start in the order the starts were given (the search
    numbers the distinct start cells), -1 where none reaches it."""
    ctg = outcome.cost_to_go
    first = {}
    for i, point in enumerate(outcome.all_starts):
        first.setdefault(tuple(point.cell), i)  # a cell given twice keeps its first index
    searched = list(ctg.starts) or [ctg.start]
    lookup = np.array([first[tuple(cell)] for cell in searched] + [ALLOCATION_NODATA],
                      dtype=np.int32)
    return lookup[ctg.allocation]  # -1 indexes the appended nodata


def allocation_payload(outcome) -> tuple:
    """``(arrays, band names, dtype, nodata)`` of the allocation raster its query asks for.

    ``allocation_values`` ``'index'``: :func:`allocation`, int32, nodata -1.  ``'start-raster'``:
    the start raster's value at each cell's nearest start, in the start raster's data type
    and with its nodata (NaN for a float raster without one), as ``r.cost nearest=`` writes."""
    index = allocation(outcome)
    if outcome.query.output.allocation_values == "index":
        return [index], ["nearest_start"], "int32", ALLOCATION_NODATA
    import rasterio

    with rasterio.open(outcome.query.points.start_raster) as src:
        dtype, nodata = src.dtypes[0], src.nodata
    nodata = np.nan if nodata is None else nodata
    values = np.array([p.value for p in outcome.all_starts] + [nodata], dtype=np.float64)
    return [values[index].astype(dtype)], ["nearest_start"], dtype, nodata


def outputs(outcome, notify=None, direction_bands=direction_bands) -> list:
    """The :class:`Output` s an outcome's query asks for, in the order they are written.

    A negative loop has only its overlay (showing where the loop is).  ``direction_bands``
    encodes the back-directions (:func:`direction_bands` by default).
    """
    say = notify or _silent
    out = outcome.query.output
    if outcome.loop is not None:  # the overlays only, showing where the loop is
        return ([Output("bytes", out.png, overlay_png(outcome))] if out.png else []) + (
            [Output("bytes", out.overlay_tif, overlay_tif(outcome))] if out.overlay_tif else [])
    items = []
    if out.z or out.profile:
        elevations(outcome)  # --z or --profile without a DEM: bad input, before any file
    ctg = outcome.cost_to_go
    if out.charge_raster:
        items.append(Output("geotiff", out.charge_raster,
                            ([outcome.charge.charge_raster], ["charge"], "float64")))
    if out.cost_raster:
        cost = np.where(np.isfinite(ctg.cost), ctg.cost, np.nan)
        items.append(Output("geotiff", out.cost_raster, ([cost], ["cost"], "float64")))
    if out.direction_raster and out.direction_format == "grass":
        from ..io.directions import grass_direction_band

        items.append(Output("geotiff", out.direction_raster,
                            ([grass_direction_band(ctg)], ["direction"], "float32")))
    elif out.direction_raster:
        bands, names = direction_bands(outcome.field, ctg)
        items.append(Output("geotiff", out.direction_raster, (bands, names, "float32")))
    if out.allocation_raster:
        items.append(Output("geotiff", out.allocation_raster, allocation_payload(outcome)))
    if out.plot:
        from ..render import plot_format, render_cost_plot

        with RENDER_LOCK:
            items.append(Output("bytes", out.plot, render_cost_plot(
                ctg.cost, outcome.result.paths, [s.cell for s in outcome.all_starts],
                [g.cell for g in outcome.goals], transform=outcome.raster.transform,
                units_label="cost from the start", fmt=plot_format(out.plot),
                crs=outcome.raster.crs)))
    if out.profile:
        items.append(Output("bytes", out.profile, profile_png(outcome)))
    if out.png:
        say("progress", "rendering the overlay")
        items.append(Output("bytes", out.png, overlay_png(outcome)))
    if out.overlay_tif:
        items.append(Output("bytes", out.overlay_tif, overlay_tif(outcome)))
    if out.geojson and out.geojson != "-":
        items.append(geojson_output(outcome))
    return items


def geojson_output(outcome) -> Output:
    """The paths' file: GeoJSON bytes, or a vector file (GeoPackage, FlatGeobuf, shapefile) when
    the extension says so (:mod:`anisonav.io.vector`), in the raster's CRS."""
    from ..io.vector import vector_driver

    out = outcome.query.output
    driver = vector_driver(out.geojson)
    if driver is None:
        return Output("bytes", out.geojson, geojson_text(outcome).encode("utf-8"))
    from ..io.geojson import paths_collection

    query = outcome.query
    collection = paths_collection(
        outcome.result, outcome.raster, outcome.start, outcome.goals,
        neighbourhood=query.search.neighbourhood, edge_cost=query.search.edge_cost,
        gains=query.search.gains, projected=True, precision=-1, timings=out.timings,
        relax=query.search.relax, snap=query.points.snap is not None,
        elevations=elevations(outcome), z=out.z)
    crs = outcome.raster.crs
    return Output("vector", out.geojson,
                  (collection["features"], crs.to_wkt() if crs is not None else None, driver))


def write(items, like) -> None:
    """All outputs or none (see :func:`anisonav.io.atomic.write_all`); ``like``: the raster
    whose grid GeoTIFF outputs are on."""
    from ..io.atomic import write_all

    write_all(items, like)
