"""Paths as RFC 7946 GeoJSON: a FeatureCollection with one LineString Feature per goal.

* Positions are WGS84 ``[lon, lat]`` when the raster has a CRS (reprojected with
  ``rasterio.warp.transform``); with ``projected=True`` they stay in the raster's CRS (RFC 7946
  §4 allows this by prior arrangement; the CRS is named in the ``raster_crs`` property, never in a
  ``crs`` member); an ungeoreferenced raster yields its own north-up unit-pixel ``x, y``.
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


def _length_unit(raster) -> str:
    # Costs and lengths are ground metres for any CRS (the engine scales feet, degrees, ...).
    return "pixel" if raster.crs is None else "metre"


def positions(raster, xy, projected: bool = False, precision: int = -1) -> list[list[float]]:
    """GeoJSON positions of map points ``xy`` ((N, 2), the raster's CRS)."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if raster.crs is not None and not projected:
        xs, ys = map_to_lonlat(raster.crs, xy[:, 0], xy[:, 1])
    else:
        xs, ys = xy[:, 0], xy[:, 1]
    return [[_num(x, precision), _num(y, precision)] for x, y in zip(xs, ys)]


def _line(coords: list) -> dict:
    if len(coords) == 1:
        coords = [coords[0], list(coords[0])]
    return {"type": "LineString", "coordinates": coords}


def _point_props(prefix: str, point, precision: int) -> dict:
    return {
        prefix: [_num(v) for v in point.given],
        f"{prefix}_mode": point.mode,
        f"{prefix}_cell": [int(point.cell[1]), int(point.cell[0])],
        f"{prefix}_xy": [_num(v, precision) for v in point.xy],
    }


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
) -> dict:
    """One LineString Feature for an engine ``Path``.

    Properties, in this order: ``goal_index``, ``cost``, ``length``, ``length_unit``, ``start``
    (as given), ``start_mode``, ``start_cell`` (COL,ROW), ``start_xy`` (the cell centre in the
    raster's CRS), the same four for ``goal``, ``neighbourhood``, ``edge_cost``, ``gains``,
    ``method``, ``raster_crs``, ``clamped_gain`` (cost removed by ``gains=clamp``),
    ``elevation_cost`` (``k·(h_goal − h_start)`` of a terrain descent gain), ``units``
    (``{name: {length, cost}}``), ``relax`` and ``refine`` (whether costs are the convex
    envelope's and the geometry the refined polyline), ``graph_cost`` (the stencil graph path's
    cost; ``cost``, ``length`` and ``units`` are those of the geometry), ``switchbacks`` (per
    stretch: its first and last ``vertices`` in the geometry, the two leg ``azimuths`` in
    degrees clockwise from grid north, the ``shares`` of the length driven along each and the
    cost ``saved`` against driving straight) and, only when given, ``elapsed`` (seconds).
    """
    xy = np.asarray(path.xy, dtype=float).reshape(-1, 2)
    props = {"goal_index": int(goal_index), "cost": _num(path.cost), "length": _num(path.length),
             "length_unit": _length_unit(raster)}
    props.update(_point_props("start", start, precision))
    props.update(_point_props("goal", goal, precision))
    props.update(
        {
            "neighbourhood": int(neighbourhood),
            "edge_cost": str(edge_cost),
            "gains": str(gains),
            "method": None if method is None else str(method),
            "raster_crs": raster.crs.to_string() if raster.crs is not None else None,
            "clamped_gain": _num(getattr(path, "clamped_gain", 0.0) or 0.0),
            "elevation_cost": _num(getattr(path, "elevation_cost", 0.0) or 0.0),
            "units": {
                str(name): {"length": _num(share.length), "cost": _num(share.cost)}
                for name, share in dict(getattr(path, "per_unit", {}) or {}).items()
            },
            "relax": bool(relax),
            "refine": bool(getattr(path, "refined", False)),
            "graph_cost": _num(path.cost if getattr(path, "graph_cost", None) is None
                               else path.graph_cost),
            "switchbacks": [
                {"vertices": [int(sb.first_vertex), int(sb.last_vertex)],
                 "azimuths": [_num(a) for a in sb.azimuths],
                 "shares": [_num(v) for v in sb.shares], "saved": _num(sb.saved)}
                for sb in getattr(path, "switchbacks", ()) or ()
            ],
        }
    )
    if elapsed is not None:
        props["elapsed"] = _num(elapsed)
    return {
        "type": "Feature",
        "properties": props,
        "geometry": _line(positions(raster, xy, projected, precision)),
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
        "geometry": _line(coords),
    }


def feature_collection(features) -> dict:
    """An RFC 7946 FeatureCollection (no ``crs`` member, no foreign top-level members)."""
    return {"type": "FeatureCollection", "features": list(features)}


def paths_collection(result, raster, start, goals, *, neighbourhood, edge_cost, gains,
                     projected=False, precision=-1, timings=False, relax=False) -> dict:
    """The FeatureCollection of a ``plan()`` result: one Feature per goal, in the goals' order."""
    method = getattr(result, "method", None)
    elapsed = getattr(result, "elapsed", None) if timings else None
    features = [
        path_feature(
            path, raster, start, goal, goal_index=i, neighbourhood=neighbourhood,
            edge_cost=edge_cost, gains=gains, method=method, elapsed=elapsed,
            projected=projected, precision=precision, relax=relax,
        )
        for i, (path, goal) in enumerate(zip(result.paths, goals))
    ]
    return feature_collection(features)


def dumps(obj, indent: int | None = None) -> str:
    """Serialise deterministically: insertion key order, fixed separators, UTF-8, no NaN."""
    if indent is None:
        return json.dumps(obj, sort_keys=False, separators=(",", ":"), ensure_ascii=False,
                          allow_nan=False)
    return json.dumps(obj, sort_keys=False, indent=indent, separators=(",", ": "),
                      ensure_ascii=False, allow_nan=False)
