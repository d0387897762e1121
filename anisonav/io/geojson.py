"""Paths as GeoJSON: a FeatureCollection with one LineString Feature per goal.

* With a CRS and without ``projected``, positions are WGS84 ``[lon, lat]`` (reprojected with
  ``rasterio.warp.transform``) and the output is plain RFC 7946: no ``crs`` member.
* With ``projected=True`` positions stay in the raster's CRS.  That is **outside RFC 7946**
  (which knows WGS84 only), so the collection names the CRS the way GDAL, QGIS and most GIS read
  it, the ``crs`` member of the 2008 GeoJSON specification:
  ``{"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32632"}}`` (the CRS's WKT
  when it has no EPSG code).
* A raster without a CRS yields its own ``x, y`` (map units of its transform, or the north-up
  unit pixels of an ungeoreferenced image): not RFC 7946 either; the ``crs`` member names a local
  engineering CRS, so that a GIS does not take the numbers for longitudes and latitudes.
* ``length`` is the path's length in the raster's grid (metres of the map plane for a projected
  CRS, which differ from ground metres by the projection's scale factor; map units without a
  CRS, see ``length_unit``); ``ground_length`` is the geodesic length on the WGS84 ellipsoid of
  the same vertices (null without a CRS).  Costs are per grid length unit.
* Every LineString has at least two positions: a path whose start is its goal repeats the point.
* Output is deterministic: fixed key order, fixed separators, no running time unless asked for
  (``elapsed``, the ``--timings`` flag), so that two runs give the same bytes.
"""
from __future__ import annotations

import json
import math

import numpy as np

from .coords import map_to_lonlat

__all__ = [
    "positions",
    "path_feature",
    "loop_feature",
    "feature_collection",
    "paths_collection",
    "dumps",
]


def _num(v, precision: int = -1):
    v = float(v)
    if not math.isfinite(v):
        return None
    if precision is not None and precision >= 0:
        v = round(v, precision)
        if v == 0.0:
            v = 0.0  # no "-0.0"
    return v


def net_cost(path) -> float:
    """A path's cost, with rounding noise shown as 0.

    A path whose gains and charges cancel (a cost of exactly 0) comes out of a float sum as
    ±1e-12 or so; a cost smaller than 10⁻¹¹ of the sum of the magnitudes it is made of (the
    units' costs, the clamped gain, the elevation cost) is that noise, and is reported as 0.
    """
    cost = float(path.cost)
    parts = [getattr(share, "cost", 0.0) for share in
             dict(getattr(path, "per_unit", {}) or {}).values()]
    parts += [getattr(path, "clamped_gain", 0.0) or 0.0, getattr(path, "elevation_cost", 0.0) or 0.0,
              getattr(path, "slope_cost", 0.0) or 0.0]
    scale = sum(abs(float(v)) for v in parts if math.isfinite(float(v)))
    return 0.0 if math.isfinite(cost) and abs(cost) <= 1e-11 * scale else cost


def _length_unit(raster) -> str:
    """``metre`` with a CRS (the engine scales feet and degrees to metres); without one, the
    transform's ``map unit``, or ``pixel`` for an ungeoreferenced image."""
    if raster.crs is not None:
        return "metre"
    return "map unit" if getattr(raster, "georeferenced", True) else "pixel"


def crs_member(raster, projected: bool) -> dict | None:
    """The ``crs`` member for positions that are not WGS84 (None for RFC 7946 output).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from rasterio.crs import CRS
    >>> crs_member(SimpleNamespace(crs=CRS.from_epsg(32632)), projected=True)
    {'type': 'name', 'properties': {'name': 'urn:ogc:def:crs:EPSG::32632'}}
    >>> crs_member(SimpleNamespace(crs=CRS.from_epsg(32632)), projected=False) is None
    True
    """
    crs = raster.crs
    if crs is not None and not projected:
        return None
    if crs is None:
        unit = "pixel" if not getattr(raster, "georeferenced", True) else "map unit"
        name = (f'LOCAL_CS["no CRS: the raster grid\'s own x, y ({unit}s)",UNIT["{unit}",1],'
                'AXIS["x",EAST],AXIS["y",NORTH]]')
    else:
        authority = crs.to_authority() if hasattr(crs, "to_authority") else None
        name = (f"urn:ogc:def:crs:{authority[0]}::{authority[1]}" if authority
                else crs.to_wkt())
    return {"type": "name", "properties": {"name": name}}


def _rounded(xs, ys, precision: int, zs=None) -> list[list[float]]:
    """Positions rounded to ``precision`` decimals (-1: none).

    Rounding may make consecutive vertices equal: the repeats are dropped, so that the line
    keeps only distinct vertices (a coarser line, as the precision asked).  A line whose distinct
    vertices would all merge into one is refused: it would no longer say where the path goes.
    """
    out = [[_num(x, precision), _num(y, precision)] for x, y in zip(xs, ys)]
    if zs is not None:  # LineString Z: the height after x and y (not rounded: metres)
        for position, z in zip(out, zs):
            position.append(_num(z))
    if precision is None or precision < 0 or len(out) < 2:
        return out
    kept = [out[0]] + [p for q, p in zip(out, out[1:]) if p[:2] != q[:2]]
    distinct = len({(x, y) for x, y in zip(xs, ys)}) > 1
    if len(kept) == 1 and distinct:
        from ..errors import InputError

        raise InputError(
            f"--precision {precision} is too coarse: every position of the path rounds to "
            f"{kept[0][:2]}; use --precision {_needed_precision(xs, ys, precision)} or more "
            "(-1 keeps full precision)")
    return kept


def _needed_precision(xs, ys, precision: int) -> int:
    """The smallest number of decimals that keeps the first and last positions apart."""
    for p in range(precision + 1, 16):
        if (round(xs[0], p), round(ys[0], p)) != (round(xs[-1], p), round(ys[-1], p)):
            return p
    return 15


def positions(raster, xy, projected: bool = False, precision: int = -1,
              lonlat=None, zs=None) -> list[list[float]]:
    """GeoJSON positions of map points ``xy`` ((N, 2), the raster's CRS).

    ``lonlat``: the points' WGS84 ``(lons, lats)`` if already known.  With ``precision ≥ 0``,
    consecutive points that round to the same position are given once; a line all of whose
    points would round to one position is refused (:class:`~anisonav.errors.InputError`
    naming the precision needed).
    """
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if raster.crs is not None and not projected:
        xs, ys = lonlat if lonlat is not None else map_to_lonlat(raster.crs, xy[:, 0], xy[:, 1])
    else:
        xs, ys = xy[:, 0], xy[:, 1]
    return _rounded(list(map(float, xs)), list(map(float, ys)), precision,
                    None if zs is None else list(map(float, zs)))


def ground_length(raster, xy, lonlat=None) -> float | None:
    """Geodesic length (metres, WGS84 ellipsoid) of the polyline through map points ``xy``;
    None without a CRS."""
    from .geodesic import line_length

    if raster.crs is None:
        return None
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    lons, lats = lonlat if lonlat is not None else map_to_lonlat(raster.crs, xy[:, 0], xy[:, 1])
    return line_length(lons, lats)


def line_of(coords: list) -> dict:
    if len(coords) == 1:
        coords = [coords[0], list(coords[0])]
    return {"type": "LineString", "coordinates": coords}


def _point_props(prefix: str, point, precision: int, snap: bool = False) -> dict:
    props = {
        prefix: [_num(v) for v in point.given],
        f"{prefix}_mode": point.mode,
        f"{prefix}_cell": [int(point.cell[1]), int(point.cell[0])],
        f"{prefix}_xy": [_num(v, precision) for v in point.xy],
    }
    if snap:  # --snap: the cell the point was given in, and how far it moved from it
        given = getattr(point, "snapped_from", None) or point.cell
        props[f"{prefix}_given_cell"] = [int(given[1]), int(given[0])]
        props[f"{prefix}_snap_distance"] = _num(getattr(point, "snap_distance", 0.0) or 0.0)
    return props


def path_feature(
    path,
    raster,
    start,
    goal,
    *,
    goal_index: int = 0,
    neighbourhood: int = 32,
    edge_cost: str = "segment",
    gains: str = "exact",
    method: str | None = None,
    elapsed: float | None = None,
    projected: bool = False,
    precision: int = -1,
    relax: bool = False,
    start_index: int | None = None,
    snap: bool = False,
    elevation=None,
    zs=None,
) -> dict:
    """One LineString Feature for an engine ``Path``.

    Properties, in this order: ``goal_index``, ``cost``, ``length`` (in the grid),
    ``ground_length`` (geodesic, WGS84 ellipsoid; null without a CRS), ``length_unit``, ``start``
    (as given; preceded by ``start_index``, its index among the starts, when there are
    several), ``start_mode``, ``start_cell`` (COL,ROW), ``start_xy`` (the cell centre in the
    raster's CRS), with ``snap`` (``--snap``) ``start_given_cell`` (COL,ROW of the cell the
    point was given in) and ``start_snap_distance`` (how far it moved to ``start_cell``: ground
    metres, raster units without a CRS; 0 when not moved), the same for ``goal``, ``neighbourhood``, ``edge_cost``, ``gains``,
    ``method``, ``raster_crs``, ``clamped_gain`` (cost removed by ``gains=clamp``),
    ``elevation_cost`` (``k·(h_goal − h_start)`` of a terrain descent gain), ``slope_cost``
    (an arc-slope model's own terms, when it has one), with ``elevation`` (a DEM is known:
    :func:`anisonav.terrain.profile.elevation_stats`) ``climb`` and ``descent`` (metres) and
    ``max_grade`` (percent), ``units``
    (``{name: {length, cost}}``), ``relax`` and ``refine`` (whether costs are the convex
    envelope's and the geometry the refined polyline), ``graph_cost`` (the stencil graph path's
    cost, null for the eikonal solver's paths; ``cost``, ``length`` and ``units`` are those of the geometry), ``switchbacks`` (per
    stretch: its first and last ``vertices`` in the geometry, the two leg ``azimuths`` in
    degrees clockwise from grid north, the ``shares`` of the length driven along each and the
    cost ``saved`` against driving straight) and, only when given, ``elapsed`` (seconds).
    """
    xy = np.asarray(path.xy, dtype=float).reshape(-1, 2)
    lonlat = map_to_lonlat(raster.crs, xy[:, 0], xy[:, 1]) if raster.crs is not None else None
    ground = ground_length(raster, xy, lonlat)
    props = {"goal_index": int(goal_index), "cost": _num(net_cost(path)),
             "length": _num(path.length),
             "ground_length": None if ground is None else _num(ground),
             "length_unit": _length_unit(raster)}
    if start_index is not None:  # several starts: which one the path comes from
        props["start_index"] = int(start_index)
    props.update(_point_props("start", start, precision, snap))
    props.update(_point_props("goal", goal, precision, snap))
    props.update(
        {
            "neighbourhood": int(neighbourhood),
            "edge_cost": str(edge_cost),
            "gains": str(gains),
            "method": None if method is None else str(method),
            "raster_crs": raster.crs.to_string() if raster.crs is not None else None,
            "clamped_gain": _num(getattr(path, "clamped_gain", 0.0) or 0.0),
            "elevation_cost": _num(getattr(path, "elevation_cost", 0.0) or 0.0),
            **({"slope_cost": _num(path.slope_cost)} if getattr(path, "slope_cost", 0.0) else {}),
            **({} if elevation is None else {
                "climb": _num(elevation.climb), "descent": _num(elevation.descent),
                "max_grade": _num(elevation.max_grade)}),
            "units": {
                str(name): {"length": _num(share.length), "cost": _num(share.cost)}
                for name, share in dict(getattr(path, "per_unit", {}) or {}).items()
            },
            "relax": bool(relax),
            "refine": bool(getattr(path, "refined", False)),
            "graph_cost": _graph_cost(path, method),
            "switchbacks": [
                {"vertices": [int(sb.first_vertex), int(sb.last_vertex)],
                 "azimuths": [_num(a) for a in sb.azimuths],
                 "shares": [_num(v) for v in sb.shares], "saved": _num(sb.saved)}
                for sb in getattr(path, "switchbacks", ()) or ()
            ],
        }
    )
    if getattr(path, "battery", None) is not None:
        props.update(battery_properties(path))
    if elapsed is not None:
        props["elapsed"] = _num(elapsed)
    return {
        "type": "Feature",
        "properties": props,
        "geometry": line_of(positions(raster, xy, projected, precision, lonlat, zs)),
    }


def _graph_cost(path, method):
    """The stencil graph path's cost: the path's own when not refined, null for the eikonal
    solver's paths (no graph path was searched)."""
    if method == "eikonal":
        return None
    return _num(path.cost if getattr(path, "graph_cost", None) is None else path.graph_cost)


def battery_properties(path) -> dict:
    """A battery plan's properties of a path (docs/battery.md): ``charge_start``,
    ``charge_end``, ``energy_used`` (``charge_start − charge_end``), ``min_charge`` and
    ``min_charge_at`` (its first ``vertex`` in the geometry and ``cell`` COL,ROW),
    ``wasted_gain`` (regeneration lost to a full battery), ``charge_profile`` (the charge at
    every vertex) and ``charging_loops`` (per loop driven: its ``vertices`` (first, last) in
    the geometry, one lap's ``cells`` COL,ROW from where it starts, ``laps`` and
    ``charge_gained``)."""
    use = path.battery
    low = int(use.min_vertex)
    row, col = (int(v) for v in use.min_cell)
    return {
        "charge_start": _num(use.charge_start), "charge_end": _num(use.charge_end),
        "energy_used": _num(use.energy_used), "min_charge": _num(use.min_charge),
        "min_charge_at": {"vertex": low, "cell": [col, row]},
        "wasted_gain": _num(use.wasted_gain),
        "charge_profile": [_num(float(b)) for b in use.charge_profile],
        "charging_loops": [
            {"vertices": [int(loop.first_vertex), int(loop.last_vertex)],
             "cells": [[int(c), int(r)] for r, c in np.asarray(loop.cells).tolist()],
             "laps": int(loop.laps), "charge_gained": _num(loop.gained)}
            for loop in use.charging_loops],
    }


def loop_feature(raster, cells, cost, units, xy=None, projected: bool = False,
                 precision: int = -1) -> dict:
    """A closed LineString Feature tracing a negative-cost loop (first position repeated)."""
    from .coords import cell_centres

    cells = np.asarray(cells, dtype=int).reshape(-1, 2)
    if xy is None or len(xy) != len(cells):
        xy = cell_centres(raster.transform, cells)
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    coords = positions(raster, xy, projected, precision)
    if coords and coords[0] != coords[-1]:
        coords.append(list(coords[0]))
    return {
        "type": "Feature",
        "properties": {
            "kind": "negative_loop",
            "cost": _num(cost),
            "units": [str(u) for u in units],
            "cells": [[int(c), int(r)] for r, c in cells],
            "raster_crs": raster.crs.to_string() if raster.crs is not None else None,
        },
        "geometry": line_of(coords),
    }


def feature_collection(features, crs: dict | None = None) -> dict:
    """A FeatureCollection: RFC 7946 when ``crs`` is None, else with that ``crs`` member
    (:func:`crs_member`: positions that are not WGS84)."""
    collection = {"type": "FeatureCollection"}
    if crs is not None:
        collection["crs"] = crs
    collection["features"] = list(features)
    return collection


def paths_collection(result, raster, start, goals, *, neighbourhood, edge_cost, gains,
                     projected=False, precision=-1, timings=False, relax=False,
                     snap=False, elevations=None, z=False) -> dict:
    """The FeatureCollection of a ``plan()`` result: one Feature per goal, in the goals' order."""
    method = getattr(result, "method", None)
    if method == "eikonal":  # its polygon, which the solver may have widened
        neighbourhood = result.neighbourhood
    elapsed = getattr(result, "elapsed", None) if timings else None
    features = []
    for i, (path, goal) in enumerate(zip(result.paths, goals)):
        # One start Point, or per path ``(index, Point)`` of its nearest start (several).
        index, point = start[i] if isinstance(start, list) else (None, start)
        stats = elevations[i] if elevations is not None else None
        features.append(path_feature(
            path, raster, point, goal, goal_index=i, neighbourhood=neighbourhood,
            edge_cost=edge_cost, gains=gains, method=method, elapsed=elapsed,
            projected=projected, precision=precision, relax=relax, start_index=index,
            snap=snap, elevation=stats,
            zs=getattr(stats, "vertex_heights", None) if z and stats is not None else None,
        ))
    return feature_collection(features, crs_member(raster, projected))


def dumps(obj, indent: int | None = None) -> str:
    """Serialise deterministically: insertion key order, fixed separators, UTF-8, no NaN."""
    if indent is None:
        return json.dumps(obj, sort_keys=False, separators=(",", ":"), ensure_ascii=False,
                          allow_nan=False)
    return json.dumps(obj, sort_keys=False, indent=indent, separators=(",", ": "),
                      ensure_ascii=False, allow_nan=False)
