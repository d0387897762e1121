"""Elevation along a path: heights interpolated bilinearly from the DEM, climb, descent, the
steepest grade, and the samples of a profile.

Heights are the DEM's at cell centres, interpolated bilinearly between the four centres around
a point; a centre where the DEM has no value is left out and the weights of the others
renormalised (a point whose four centres have none gets NaN).  A path is sampled at its
vertices and, between them, at steps of at most half a cell, so that climbs and grades within a
long straight leg are seen; ``climb`` and ``descent`` are the sums of the rises and falls from
sample to sample, ``max_grade`` the largest ``|Δh| / Δd`` between consecutive samples, in
percent (``Δd`` the ground distance, metres).

Examples
--------
A plane rising 1 m per metre eastwards on 10 m cells, walked 40 m east then 20 m back west:

>>> import numpy as np
>>> from affine import Affine
>>> t = Affine(10, 0, 0, 0, -10, 100)
>>> heights = np.tile(np.arange(10) * 10.0 + 5.0, (10, 1))
>>> xy = np.array([[15.0, 55.0], [55.0, 55.0], [35.0, 55.0]])
>>> s = elevation_stats(heights, None, t, None, xy)
>>> round(s.climb, 9), round(s.descent, 9), round(s.max_grade, 9)
(40.0, 20.0, 100.0)
>>> [round(float(v), 9) for v in heights_at(heights, None, t, xy)]
[15.0, 55.0, 35.0]
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..model.geometry import heights_at, metres_per_degree, metres_per_unit

__all__ = ["heights_at", "sample_path", "elevation_stats", "ElevationStats"]


class ElevationStats(NamedTuple):
    climb: float
    descent: float
    max_grade: float
    distance: np.ndarray    # (S,) ground distance from the start, metres
    height: np.ndarray      # (S,) interpolated heights
    points: np.ndarray      # (S, 2) map coordinates of the samples
    vertex_heights: np.ndarray | None = None  # (M,) heights at the path's own vertices


def _ground_steps(transform, crs, xy) -> np.ndarray:
    """Ground lengths (metres; map units without a CRS) of the segments between points."""
    d = np.diff(xy, axis=0)
    if crs is not None and crs.is_geographic:
        middle = (xy[1:, 1] + xy[:-1, 1]) / 2.0
        per_lon, per_lat = metres_per_degree(middle)
        return np.hypot(d[:, 0] * per_lon, d[:, 1] * per_lat)
    return np.hypot(d[:, 0], d[:, 1]) * metres_per_unit(crs)


def sample_path(transform, xy) -> np.ndarray:
    """The path's vertices and, between them, points at most half a cell apart."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(xy) < 2:
        return xy
    if transform is None:
        cell = 1.0
    else:
        cell = min(math.hypot(transform.a, transform.d), math.hypot(transform.b, transform.e))
    step = cell / 2.0 if cell > 0 else 1.0
    out = [xy[:1]]
    for a, b in zip(xy[:-1], xy[1:]):
        n = max(1, int(math.ceil(math.hypot(*(b - a)) / step)))
        t = (np.arange(1, n + 1) / n)[:, None]
        out.append(a + (b - a) * t)
    return np.concatenate(out)


def elevation_stats(heights, known, transform, crs, xy) -> ElevationStats:
    """Climb, descent (metres, both ≥ 0) and the steepest grade (percent) along the polyline
    through map points ``xy``, and its samples."""
    points = sample_path(transform, xy)
    h = heights_at(heights, known, transform, points)
    steps = _ground_steps(transform, crs, points) if len(points) > 1 else np.zeros(0)
    distance = np.concatenate([[0.0], np.cumsum(steps)])
    dh = np.diff(h)
    finite = np.isfinite(dh)
    climb = float(dh[finite & (dh > 0)].sum())
    descent = float(-dh[finite & (dh < 0)].sum())
    moving = finite & (steps > 0)
    grade = float(np.max(np.abs(dh[moving]) / steps[moving]) * 100.0) if moving.any() else 0.0
    vertex_heights = _filled(heights_at(heights, known, transform, xy))
    return ElevationStats(climb, descent, grade, distance, h, points, vertex_heights)


def _filled(h: np.ndarray) -> np.ndarray | None:
    """Heights with the vertices the DEM does not cover given their neighbours' (linearly,
    along the vertex index); None if no vertex is covered."""
    h = np.asarray(h, dtype=float)
    ok = np.isfinite(h)
    if not ok.any():
        return None
    if ok.all():
        return h
    index = np.arange(len(h))
    return np.interp(index, index[ok], h[ok])
