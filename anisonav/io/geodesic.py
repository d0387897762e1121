"""Geodesic lengths on the WGS84 ellipsoid (Vincenty's inverse formula, vectorised in numpy).

A path's ``length`` is measured in the raster's grid: in a projected CRS, metres *of the map
plane*, which differ from metres on the ground by the projection's scale factor (0.9996 on a UTM
central meridian, up to 1.001 at a zone's edge).  ``ground_length`` is the same path measured on
the ellipsoid: the sum of the geodesic lengths of its segments between WGS84 positions.

Vincenty (1975) iterates on the auxiliary sphere; for the short segments of a path (metres to
kilometres) it converges in a few iterations and is accurate to well below a millimetre.  It can
fail to converge only for nearly antipodal points, which no path segment is; there the last
iterate is used.

References
----------
T. Vincenty, "Direct and inverse solutions of geodesics on the ellipsoid with application of
nested equations", Survey Review 23 (176), 1975.
"""
from __future__ import annotations

import numpy as np

from ..model import libm

__all__ = ["WGS84_A", "WGS84_F", "geodesic_distance", "line_length"]

#: WGS84 semi-major axis (m) and flattening.
WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563


def geodesic_distance(lon1, lat1, lon2, lat2, a: float = WGS84_A, f: float = WGS84_F,
                      tol: float = 1e-12, max_iter: int = 200) -> np.ndarray:
    """Geodesic distances (metres) between points given in degrees (arrays broadcast).

    Examples
    --------
    One degree of longitude on the equator is ``a·π/180``:

    >>> round(float(geodesic_distance(0, 0, 1, 0)), 6)
    111319.490793
    >>> float(geodesic_distance(10, 45, 10, 45))
    0.0
    """
    lon1, lat1, lon2, lat2 = np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                                   for v in (lon1, lat1, lon2, lat2)))
    b = a * (1.0 - f)
    u1 = libm.arctan((1.0 - f) * libm.tan(np.radians(lat1)))
    u2 = libm.arctan((1.0 - f) * libm.tan(np.radians(lat2)))
    big_l = np.radians(((lon2 - lon1) + 180.0) % 360.0 - 180.0)
    sin_u1, cos_u1, sin_u2, cos_u2 = np.sin(u1), np.cos(u1), np.sin(u2), np.cos(u2)
    lam = big_l.copy()
    for _ in range(max_iter):
        sin_lam, cos_lam = np.sin(lam), np.cos(lam)
        sin_sigma = np.hypot(cos_u2 * sin_lam, cos_u1 * sin_u2 - sin_u1 * cos_u2 * cos_lam)
        cos_sigma = sin_u1 * sin_u2 + cos_u1 * cos_u2 * cos_lam
        sigma = libm.arctan2(sin_sigma, cos_sigma)
        with np.errstate(invalid="ignore", divide="ignore"):
            sin_alpha = np.where(sin_sigma == 0, 0.0, cos_u1 * cos_u2 * sin_lam / sin_sigma)
            cos2_alpha = 1.0 - sin_alpha ** 2
            cos_2sm = np.where(cos2_alpha == 0, 0.0,
                               cos_sigma - 2.0 * sin_u1 * sin_u2 / cos2_alpha)
        c = f / 16.0 * cos2_alpha * (4.0 + f * (4.0 - 3.0 * cos2_alpha))
        previous = lam
        lam = big_l + (1.0 - c) * f * sin_alpha * (
            sigma + c * sin_sigma * (cos_2sm + c * cos_sigma * (-1.0 + 2.0 * cos_2sm ** 2)))
        if np.all(np.abs(lam - previous) <= tol):
            break
    u_sq = cos2_alpha * (a * a - b * b) / (b * b)
    big_a = 1.0 + u_sq / 16384.0 * (4096.0 + u_sq * (-768.0 + u_sq * (320.0 - 175.0 * u_sq)))
    big_b = u_sq / 1024.0 * (256.0 + u_sq * (-128.0 + u_sq * (74.0 - 47.0 * u_sq)))
    delta_sigma = big_b * sin_sigma * (cos_2sm + big_b / 4.0 * (
        cos_sigma * (-1.0 + 2.0 * cos_2sm ** 2)
        - big_b / 6.0 * cos_2sm * (-3.0 + 4.0 * sin_sigma ** 2) * (-3.0 + 4.0 * cos_2sm ** 2)))
    return np.where(sin_sigma == 0, 0.0, b * big_a * (sigma - delta_sigma))


def line_length(lons, lats) -> float:
    """Geodesic length (metres) of the polyline through WGS84 ``(lon, lat)`` vertices (degrees).

    Examples
    --------
    >>> round(line_length([0, 0.5, 1], [0, 0, 0]), 6)
    111319.490793
    """
    lons = np.asarray(lons, dtype=float).ravel()
    lats = np.asarray(lats, dtype=float).ravel()
    if lons.size < 2:
        return 0.0
    return float(geodesic_distance(lons[:-1], lats[:-1], lons[1:], lats[1:]).sum())
