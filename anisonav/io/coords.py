"""Points: parsing ``X,Y`` options and converting map ↔ pixel ↔ lon/lat (WGS84).

* **map**: ``x, y`` in the raster's CRS (for an ungeoreferenced image, its north-up unit-pixel
  frame, see :mod:`anisonav.io.raster`).
* **pixel**: ``COL,ROW``, 0-based cell indices (column first, as GDAL and image tools say it).
  A map point belongs to the cell containing it.
* **lonlat**: WGS84 longitude, latitude in degrees (reprojected with ``rasterio.warp``).

Internally cells are ``(row, col)``, as the engine takes them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model.geometry import apply
from ..model.geometry import cell_centres as _centres

__all__ = [
    "MODES",
    "Point",
    "parse_xy",
    "resolve_point",
    "cell_of_map",
    "cell_centre",
    "cell_centres",
    "map_to_lonlat",
    "lonlat_to_map",
    "check_inside",
]

MODES = ("map", "pixel", "lonlat")
WGS84 = "EPSG:4326"


def parse_xy(text: str, option: str = "point") -> tuple[float, float]:
    """Two finite numbers from ``"X,Y"`` (spaces around them are allowed).

    Examples
    --------
    >>> parse_xy("500010.5, 4999990")
    (500010.5, 4999990.0)
    >>> parse_xy("12;3", "--start")
    Traceback (most recent call last):
    ...
    anisonav.errors.InputError: --start '12;3': expected X,Y (two numbers separated by a comma)
    """
    parts = str(text).split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = (float(p.strip()) for p in parts)
    except ValueError:
        raise InputError(
            f"{option} {text!r}: expected X,Y (two numbers separated by a comma)"
        ) from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"{option} {text!r}: coordinates must be finite numbers")
    return x, y


def _require_crs(raster, what: str):
    if raster.crs is None:
        raise InputError(
            f"{what}: {raster.path or 'the raster'} has no CRS, so it has no longitude/latitude; "
            "give map coordinates or --pixel"
        )


def map_to_lonlat(crs, xs, ys):
    """Map coordinates in ``crs`` → WGS84 ``(lon, lat)`` arrays."""
    return _transform(crs, WGS84, xs, ys)


def lonlat_to_map(crs, lons, lats):
    """WGS84 ``(lon, lat)`` → map coordinates in ``crs``."""
    return _transform(WGS84, crs, lons, lats)


def _transform(source, target, xs, ys):
    from rasterio.warp import transform

    xs = np.atleast_1d(np.asarray(xs, dtype=float))
    ys = np.atleast_1d(np.asarray(ys, dtype=float))
    if xs.size == 0:
        return xs.copy(), ys.copy()
    xs, ys = transform(source, target, xs.tolist(), ys.tolist())
    return np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)


def cell_of_map(transform, x: float, y: float) -> tuple[int, int]:
    """``(row, col)`` of the cell containing the map point ``(x, y)`` (may be outside the raster)."""
    col_f, row_f = apply(~transform, x, y)
    # Snap values within rounding noise of a cell edge, so that an edge given in map units
    # (e.g. the raster's west edge) belongs to the cell it starts.
    col_r, row_r = round(col_f), round(row_f)
    if abs(col_f - col_r) < 1e-9:
        col_f = col_r
    if abs(row_f - row_r) < 1e-9:
        row_f = row_r
    return int(math.floor(row_f)), int(math.floor(col_f))


def cell_centre(transform, row: int, col: int) -> tuple[float, float]:
    """Map coordinates of the centre of cell ``(row, col)``."""
    x, y = _centres(transform, [row], [col])[0]
    return float(x), float(y)


def cell_centres(transform, cells) -> np.ndarray:
    """``(N, 2)`` map coordinates of the centres of ``(N, 2)`` ``(row, col)`` cells."""
    cells = np.asarray(cells, dtype=float).reshape(-1, 2)
    return _centres(transform, cells[:, 0], cells[:, 1])


def check_inside(raster, row: int, col: int, what: str) -> None:
    """Raise :class:`InputError` naming ``what`` unless ``(row, col)`` is a cell of ``raster``."""
    h, w = raster.labels.shape
    if not (0 <= row < h and 0 <= col < w):
        t = raster.transform
        west, north = apply(t, 0, 0)
        east, south = apply(t, w, h)
        extent = (
            f"x {min(west, east):.10g}…{max(west, east):.10g}, "
            f"y {min(south, north):.10g}…{max(south, north):.10g}"
        )
        raise InputError(
            f"{what} is outside the raster: cell (col {col}, row {row}) is not among its "
            f"{w} columns × {h} rows (extent {extent})"
        )


@dataclass(frozen=True)
class Point:
    """A start or goal as the user gave it, and where it lands.

    Attributes
    ----------
    option : str
        ``--start`` or ``--goal``.
    text : str
        The value as given.
    mode : {'map', 'pixel', 'lonlat'}
    given : (float, float)
        The parsed numbers.
    cell : (int, int)
        ``(row, col)``.
    xy : (float, float)
        Map coordinates of the cell's centre (where the path starts or ends).
    value : float or None
        A start raster's value at the cell (``--start-raster``'s starts; None for the others).
    snapped_from : (int, int) or None
        With ``--snap``: the ``(row, col)`` the point was given in, when it was moved from it
        to ``cell`` (:mod:`anisonav.io.snap`); None when it was not moved.
    snap_distance : float
        How far it was moved (ground metres; raster units without a CRS).
    """

    option: str
    text: str
    mode: str
    given: tuple
    cell: tuple
    xy: tuple
    value: float | None = None
    snapped_from: tuple | None = None
    snap_distance: float = 0.0

    @property
    def label(self) -> str:
        """How to name the point in messages, e.g. ``--goal 120,40 (pixel)``."""
        unit = {"map": "map", "pixel": "pixel COL,ROW", "lonlat": "lon,lat"}[self.mode]
        return f"{self.option} {self.text} ({unit})"

    @property
    def pixel(self) -> tuple[int, int]:
        """``(col, row)``."""
        return self.cell[1], self.cell[0]


def _inside(raster, row, col) -> bool:
    h, w = raster.labels.shape
    return 0 <= row < h and 0 <= col < w


def _other_mode_hint(raster, x: float, y: float, mode: str) -> str:
    """For a map point outside the raster: the flag under which the same numbers fall inside
    (``--lonlat`` for numbers that look like degrees on a projected raster, ``--pixel`` for
    whole numbers within the raster's columns and rows)."""
    degrees = raster.crs is not None and not raster.crs.is_geographic and \
        -180.0 <= x <= 180.0 and -90.0 <= y <= 90.0
    if degrees:
        try:
            mx, my = lonlat_to_map(raster.crs, [x], [y])
        except Exception:  # noqa: BLE001 - a hint only
            mx = my = [float("nan")]
        if np.isfinite(mx[0]) and np.isfinite(my[0]) and \
                _inside(raster, *cell_of_map(raster.transform, float(mx[0]), float(my[0]))):
            return "; as longitude, latitude it lies inside the raster: add --lonlat"
    if x == int(x) and y == int(y) and _inside(raster, int(y), int(x)):
        return "; as COL,ROW it is a cell of the raster: add --pixel"
    if degrees:
        return ("; if these numbers are longitude, latitude, add --lonlat (map coordinates are "
                f"in {raster.crs.to_string()})")
    return ""


def resolve_point(raster, text: str, mode: str = "map", option: str = "point") -> Point:
    """Parse ``text`` in ``mode`` and find its cell in ``raster`` (which it must lie in).

    Raises
    ------
    InputError
        Malformed text, a fractional pixel index, ``lonlat`` without a CRS, or a point outside
        the raster; each message names the option and the value.
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}")
    x, y = parse_xy(text, option)
    unit = {"map": "map", "pixel": "pixel COL,ROW", "lonlat": "lon,lat"}[mode]
    what = f"{option} {text} ({unit})"
    if mode == "pixel":
        if x != int(x) or y != int(y):
            raise InputError(f"{what}: pixel indices must be whole numbers")
        row, col = int(y), int(x)
    elif mode == "map":
        row, col = cell_of_map(raster.transform, x, y)
    else:
        _require_crs(raster, what)
        if not (-180.0 <= x <= 180.0 and -90.0 <= y <= 90.0):
            raise InputError(f"{what}: longitude must be in [-180, 180] and latitude in [-90, 90]")
        mx, my = lonlat_to_map(raster.crs, [x], [y])
        if not (np.isfinite(mx[0]) and np.isfinite(my[0])):
            raise InputError(f"{what}: cannot be projected to {raster.crs.to_string()}")
        row, col = cell_of_map(raster.transform, float(mx[0]), float(my[0]))
    try:
        check_inside(raster, row, col, what)
    except InputError as err:
        hint = _other_mode_hint(raster, x, y, mode) if mode == "map" else ""
        raise InputError(f"{err}{hint}") from None
    return Point(
        option=option,
        text=str(text),
        mode=mode,
        given=(x, y),
        cell=(row, col),
        xy=cell_centre(raster.transform, row, col),
    )
