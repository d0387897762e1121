"""Ground geometry: cell centres, and how a pixel offset becomes a ground vector in metres.

For a projected CRS the affine transform's linear part ``[[a, b], [d, e]]`` maps ``(dcol, drow)``
to ``(east, north)`` in CRS units (scaled to metres).  For a geographic CRS the same part gives
degrees, turned into metres with the local scale of each row's latitude on the WGS84 ellipsoid.
"""
from __future__ import annotations

import numpy as np

from . import libm

__all__ = ["apply", "cell_centres", "metres_per_degree", "metres_per_unit", "row_jacobians",
           "is_uniform", "check_latitudes", "heights_at"]

_WGS84_A = 6378137.0
_WGS84_E2 = 6.69437999014e-3


def apply(transform, x, y):
    """``transform`` applied to ``(x, y)`` (scalars or arrays), for every affine version."""
    try:
        return transform @ (x, y)
    except TypeError:  # affine < 2.4
        return transform * (x, y)


def cell_centres(transform, rows, cols) -> np.ndarray:
    """``(N, 2)`` map coordinates of the centres of cells ``(rows[i], cols[i])``; pixel
    coordinates ``(col + ½, row + ½)`` when ``transform`` is None (an array with no geometry).

    Examples
    --------
    >>> from affine import Affine
    >>> cell_centres(Affine(10, 0, 500000, 0, -10, 5000000), [0, 2], [0, 1]).tolist()
    [[500005.0, 4999995.0], [500015.0, 4999975.0]]
    """
    rows = np.asarray(rows, dtype=float) + 0.5
    cols = np.asarray(cols, dtype=float) + 0.5
    if transform is None:
        return np.stack([cols, rows], axis=-1)
    x, y = apply(transform, cols, rows)
    return np.stack([np.asarray(x, float), np.asarray(y, float)], axis=-1)


def metres_per_degree(latitude_deg):
    """Metres per degree of ``(longitude, latitude)`` at a latitude, on the WGS84 ellipsoid.

    Examples
    --------
    >>> [round(float(v)) for v in metres_per_degree(0.0)]
    [111319, 110574]
    """
    phi = np.deg2rad(latitude_deg)
    w = np.sqrt(1.0 - _WGS84_E2 * np.sin(phi) ** 2)
    per_lon = np.pi / 180.0 * _WGS84_A * np.cos(phi) / w
    per_lat = np.pi / 180.0 * _WGS84_A * (1.0 - _WGS84_E2) / libm.power(w, 3.0)
    return per_lon, per_lat


def metres_per_unit(crs) -> float:
    """Metres in one linear unit of a projected CRS (1 without a CRS, for a geographic one, or
    where the CRS names no linear unit: distances are then in its own units)."""
    if crs is None or not crs.is_projected:
        return 1.0
    try:
        return float(crs.linear_units_factor[1])
    except Exception:  # noqa: BLE001 - a CRS without a linear unit: its own units
        return 1.0


def _linear_part(transform) -> np.ndarray:
    return np.array([[transform.a, transform.b], [transform.d, transform.e]], dtype=float)


def check_latitudes(transform, crs, height: int, width: int, name: str = "the raster") -> None:
    """Refuse (``InputError``, exit 2) a raster in a geographic CRS whose cells reach beyond
    latitude ±90°: its georeferencing is wrong (a flipped or shifted origin), and the metres
    per degree of such rows are meaningless.

    Examples
    --------
    >>> from rasterio.crs import CRS
    >>> from rasterio.transform import from_origin
    >>> check_latitudes(from_origin(-10, 95, 0.5, 0.5), CRS.from_epsg(4326), 10, 10, "m.tif")
    Traceback (most recent call last):
    ...
    anisonav.errors.InputError: m.tif: its cells reach latitude 95° (rows 0–9 span 90° to 95°), beyond ±90°, in the geographic CRS EPSG:4326: check its georeferencing
    """
    if transform is None or crs is None or not crs.is_geographic:
        return
    cols = np.array([0.0, width, 0.0, width])
    rows = np.array([0.0, 0.0, height, height])
    _, lat = apply(transform, cols, rows)
    lat = np.asarray(lat, dtype=float)
    worst = float(lat[np.argmax(np.abs(lat))])
    if np.all(np.isfinite(lat)) and np.abs(lat).max() <= 90.0 + 1e-9:
        return
    from ..errors import InputError

    raise InputError(f"{name}: its cells reach latitude {worst:g}° (rows 0–{height - 1} span "
                     f"{lat.min():g}° to {lat.max():g}°), beyond ±90°, in the geographic CRS "
                     f"{crs.to_string()}: check its georeferencing")


def row_jacobians(transform, crs, height: int, width: int):
    """Ground Jacobians, ``(east, north) = J @ (dcol, drow)``, and the row → Jacobian map.

    Parameters
    ----------
    transform : affine.Affine or None
        Pixel → map transform; None for an ungeoreferenced raster (north-up, unit pixels).
    crs : rasterio.crs.CRS or None
    height, width : int
        Raster size, used for the latitude of each row of a geographic raster.

    Returns
    -------
    jacobians : (C, 2, 2) float64
        One Jacobian for a projected raster; one per row for a geographic one.
    row_class : (height,) int32
        Index into ``jacobians`` of each row.
    """
    if transform is None:
        return np.array([[[1.0, 0.0], [0.0, -1.0]]]), np.zeros(height, dtype=np.int32)
    linear = _linear_part(transform)
    if crs is None or not crs.is_geographic:
        scale = 1.0
        if crs is not None and crs.is_projected:
            scale = float(crs.linear_units_factor[1])
        return (linear * scale)[None], np.zeros(height, dtype=np.int32)
    check_latitudes(transform, crs, height, width)
    # Latitude of each row at the raster's central column.
    rows = np.arange(height) + 0.5
    _, lat = transform @ (np.full(height, width / 2.0), rows)
    per_lon, per_lat = metres_per_degree(np.asarray(lat))
    scale = np.zeros((height, 2, 2))
    scale[:, 0, 0] = per_lon
    scale[:, 1, 1] = per_lat
    return scale @ linear, np.arange(height, dtype=np.int32)


def is_uniform(jacobians) -> bool:
    """True when every row shares one ground Jacobian (projected or ungeoreferenced rasters)."""
    return len(jacobians) == 1


def heights_at(heights, known, transform, xy) -> np.ndarray:
    """Heights at map points ``xy`` ((N, 2)), interpolated bilinearly between the four cell
    centres around each (pixel coordinates when ``transform`` is None: centres at +0.5); a
    centre without a value (not finite, or not ``known``) is left out and the others' weights
    renormalised; NaN where none of the four has one."""
    heights = np.asarray(heights, dtype=float)
    rows, cols = heights.shape
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if transform is None:
        col, row = xy[:, 0], xy[:, 1]
    else:
        inverse = ~transform
        col = inverse.a * xy[:, 0] + inverse.b * xy[:, 1] + inverse.c
        row = inverse.d * xy[:, 0] + inverse.e * xy[:, 1] + inverse.f
    # centres are at +0.5: the four around a point
    u, v = col - 0.5, row - 0.5
    c0, r0 = np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)
    fu, fv = u - c0, v - r0
    total = np.zeros(len(xy))
    weight = np.zeros(len(xy))
    for dr, dc, w in ((0, 0, (1 - fu) * (1 - fv)), (0, 1, fu * (1 - fv)),
                      (1, 0, (1 - fu) * fv), (1, 1, fu * fv)):
        r = np.clip(r0 + dr, 0, rows - 1)
        c = np.clip(c0 + dc, 0, cols - 1)
        ok = np.isfinite(heights[r, c])
        if known is not None:
            ok &= np.asarray(known)[r, c]
        w = np.where(ok, w, 0.0)
        total += w * np.where(ok, heights[r, c], 0.0)
        weight += w
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(weight > 1e-12, total / np.maximum(weight, 1e-300), np.nan)
