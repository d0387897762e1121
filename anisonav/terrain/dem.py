"""Slope and aspect of a DEM with Horn's 3×3 stencil, in ground units (issue 7).

Horn (1981) estimates the two pixel-space derivatives from the eight neighbours of a cell,
weighting the edge-adjacent ones twice::

    a b c        ∂z/∂col = ((c + 2f + i) − (a + 2d + g)) / 8
    d e f        ∂z/∂row = ((g + 2h + i) − (a + 2b + c)) / 8
    g h i

(per pixel step; rows grow southwards on a north-up raster).  With the ground Jacobian ``J`` of
the cell's row, ``(east, north) = J @ (dcol, drow)``, the elevation change of a pixel step is
``∇z_ground · J d``, so ``(∂z/∂col, ∂z/∂row) = Jᵀ ∇z_ground`` and ``∇z_ground = J⁻ᵀ (∂z/∂col,
∂z/∂row)``: non-square, rotated and sheared pixels are exact, and geographic rasters use each
row's metres per degree (:func:`anisonav.model.geometry.row_jacobians`).

Edges: the raster is extended by one cell with linear extrapolation (``2·z_edge − z_inner``,
as GDAL's ``-compute_edges``), so that planes keep their exact gradient up to the border; a
missing (NaN) neighbour takes the centre cell's value; a cell without elevation has no gradient
(NaN).
"""
from __future__ import annotations

import numpy as np

from ..model import libm
from ..model.geometry import row_jacobians


def _extend(z: np.ndarray) -> np.ndarray:
    """``z`` padded by one cell on every side, by linear extrapolation (replication if 1 wide)."""
    for axis in (0, 1):
        widths = [(0, 0), (0, 0)]
        widths[axis] = (1, 1)
        if z.shape[axis] >= 2:
            z = np.pad(z, widths, mode="reflect", reflect_type="odd")
        else:
            z = np.pad(z, widths, mode="edge")
    return z


def horn_derivatives(dem) -> tuple[np.ndarray, np.ndarray]:
    """Horn's ``(∂z/∂col, ∂z/∂row)`` per pixel step, for every cell of a DEM.

    Parameters
    ----------
    dem : (rows, cols) array of float
        Elevations; NaN where unknown.

    Returns
    -------
    dz_dcol, dz_drow : (rows, cols) float64
        NaN where the cell itself has no elevation.

    Examples
    --------
    >>> z = np.add.outer(3.0 * np.arange(4), 2.0 * np.arange(5))   # z = 3·row + 2·col
    >>> [np.unique(d).tolist() for d in horn_derivatives(z)]
    [[2.0], [3.0]]
    """
    z = np.asarray(dem, dtype=float)
    if z.ndim != 2 or z.size == 0:
        raise ValueError(f"a DEM is a non-empty 2-D array, got shape {z.shape}")
    rows, cols = z.shape
    padded = _extend(z)

    def neighbour(drow: int, dcol: int) -> np.ndarray:
        window = padded[1 + drow:1 + drow + rows, 1 + dcol:1 + dcol + cols]
        return np.where(np.isnan(window), z, window)

    a, b, c = neighbour(-1, -1), neighbour(-1, 0), neighbour(-1, 1)
    d, f = neighbour(0, -1), neighbour(0, 1)
    g, h, i = neighbour(1, -1), neighbour(1, 0), neighbour(1, 1)
    dz_dcol = ((c + 2.0 * f + i) - (a + 2.0 * d + g)) / 8.0
    dz_drow = ((g + 2.0 * h + i) - (a + 2.0 * b + c)) / 8.0
    unknown = np.isnan(z)
    dz_dcol[unknown] = np.nan
    dz_drow[unknown] = np.nan
    return dz_dcol, dz_drow


def ground_gradient(dem, jacobians, row_class) -> tuple[np.ndarray, np.ndarray]:
    """The DEM's gradient ``(∂z/∂east, ∂z/∂north)`` in ground units (metres per metre).

    Parameters
    ----------
    dem : (rows, cols) array of float
    jacobians : (C, 2, 2) array
        Ground Jacobians, ``(east, north) = J @ (dcol, drow)`` (:func:`row_jacobians`).
    row_class : (rows,) array of int
        The Jacobian of each row.
    """
    dz_dcol, dz_drow = horn_derivatives(dem)
    inverse_t = np.linalg.inv(np.asarray(jacobians, dtype=float)).transpose(0, 2, 1)
    m = inverse_t[np.asarray(row_class)]  # (rows, 2, 2)
    east = m[:, 0, 0, None] * dz_dcol + m[:, 0, 1, None] * dz_drow
    north = m[:, 1, 0, None] * dz_dcol + m[:, 1, 1, None] * dz_drow
    return east, north


def slope_and_uphill(east, north) -> tuple[np.ndarray, np.ndarray]:
    """Slope (degrees) and uphill azimuth (degrees clockwise from grid north, in [0, 360)).

    The uphill azimuth is the gradient's direction; on flat cells (zero gradient) it is 0.
    """
    slope = np.degrees(libm.arctan(np.hypot(east, north)))
    uphill = np.degrees(libm.arctan2(east, north)) % 360.0
    return slope, np.where(uphill == 360.0, 0.0, uphill)


def slope_aspect(dem, transform=None, crs=None) -> tuple[np.ndarray, np.ndarray]:
    """Slope and uphill azimuth of a DEM on a georeferenced grid.

    Parameters
    ----------
    dem : (rows, cols) array of float
        Elevations in metres (NaN where unknown).
    transform : affine.Affine, optional
        Pixel → map transform; None: north-up unit pixels.
    crs : rasterio.crs.CRS, optional
        A geographic CRS scales each row to metres.

    Returns
    -------
    slope_deg, uphill_azimuth_deg : (rows, cols) float64
        The downslope direction (the usual GIS "aspect") is ``(uphill + 180) % 360``.

    Examples
    --------
    A plane rising 1 m per metre towards the east, on 10 m × 5 m pixels:

    >>> from affine import Affine
    >>> x = 10.0 * np.arange(6)[None, :] + np.zeros((4, 1))
    >>> slope, uphill = slope_aspect(x, Affine(10, 0, 0, 0, -5, 0))
    >>> float(slope[0, 0]), float(uphill[3, 5])
    (45.0, 90.0)
    """
    z = np.asarray(dem, dtype=float)
    jacobians, row_class = row_jacobians(transform, crs, *z.shape)
    return slope_and_uphill(*ground_gradient(z, jacobians, row_class))
