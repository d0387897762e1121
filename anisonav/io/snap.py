"""``--snap DISTANCE``: a start or goal on an impassable or nodata cell moved to the nearest
passable cell within a distance.

The distance is in metres on the ground (``50``, ``50m``, ``50 m``: through the raster's
transform, the CRS's linear unit, or metres per degree for a geographic CRS; raster units for
an ungeoreferenced raster), or in cells (``3cells``, ``3 cells``: between cell centres, in
cell steps).  "Nearest" is the least distance between cell centres; cells at the same distance
are taken in row-major order (the first row, then the first column), so the result does not
depend on anything else.  A point on a passable cell is never moved; one with no passable cell
within the distance keeps the error it had, which then says how far was searched.

Examples
--------
>>> parse_snap("50"), parse_snap("2.5 m"), parse_snap("3cells"), parse_snap(" 1 Cell ")
((50.0, 'm'), (2.5, 'm'), (3.0, 'cells'), (1.0, 'cells'))
>>> parse_snap("-1")
Traceback (most recent call last):
...
anisonav.errors.InputError: --snap '-1': expected a distance ≥ 0 in metres (50, 50m) or in cells (3cells)
"""
from __future__ import annotations

import dataclasses
import math
import re

import numpy as np

from ..errors import InputError
from ..model.geometry import metres_per_degree, metres_per_unit

__all__ = ["parse_snap", "normalise_snap", "snap_cell", "snap_point", "ground_offsets"]

_SNAP = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*(m|metres?|meters?|cells?)?\s*$",
                   re.IGNORECASE)


def parse_snap(text) -> tuple[float, str]:
    """``(distance, 'm' | 'cells')`` of a ``--snap`` value (:class:`InputError` if malformed)."""
    match = _SNAP.match(str(text)) if not isinstance(text, bool) else None
    value = float(match.group(1)) if match else -1.0
    if match is None or not math.isfinite(value) or value < 0:
        raise InputError(f"--snap {str(text)!r}: expected a distance ≥ 0 in metres (50, 50m) "
                         "or in cells (3cells)")
    unit = (match.group(2) or "m").lower()
    return value, ("cells" if unit.startswith("cell") else "m")


def normalise_snap(text) -> str:
    """The canonical text of a ``--snap`` value: ``'50 m'``, ``'3 cells'``.

    >>> normalise_snap("50"), normalise_snap("3cell")
    ('50 m', '3 cells')
    """
    value, unit = parse_snap(text)
    return f"{value:g} {unit}"


def ground_offsets(transform, crs, row: int, drow: np.ndarray, dcol: np.ndarray) -> np.ndarray:
    """Ground distances (metres; raster units without a CRS) of cell offsets from a cell of
    ``row``, through the affine transform (rotated and non-square pixels included)."""
    if transform is None:
        return np.hypot(drow, dcol)
    dx = transform.a * dcol + transform.b * drow
    dy = transform.d * dcol + transform.e * drow
    if crs is not None and crs.is_geographic:
        latitude = transform.f + transform.e * (row + 0.5) + transform.d * 0.5
        per_lon, per_lat = metres_per_degree(latitude)
        dx, dy = dx * float(per_lon), dy * float(per_lat)
    elif crs is not None and crs.is_projected:
        factor = metres_per_unit(crs)
        dx, dy = dx * factor, dy * factor
    return np.hypot(dx, dy)


def snap_cell(passable, cell, distance: float, unit: str, transform=None, crs=None):
    """``((row, col), distance)`` of the passable cell nearest ``cell`` within ``distance``
    (``unit`` ``'m'`` or ``'cells'``), or None.  ``passable``: a boolean raster, or
    ``(unit_index, passable_units)`` (only the window around the cell is looked up)."""
    if isinstance(passable, tuple):
        index, units = passable
        units = np.asarray(units, dtype=bool)

        def window_of(rlo, rhi, clo, chi):
            return units[np.asarray(index[rlo:rhi, clo:chi])]

        rows, cols = index.shape
    else:
        def window_of(rlo, rhi, clo, chi):
            return passable[rlo:rhi, clo:chi]

        rows, cols = passable.shape
    r0, c0 = int(cell[0]), int(cell[1])
    if window_of(r0, r0 + 1, c0, c0 + 1)[0, 0]:
        return (r0, c0), 0.0
    if unit == "cells" or transform is None:
        reach = int(math.floor(distance))
    else:
        step = min(ground_offsets(transform, crs, r0, np.array([1.0, 0.0]),
                                  np.array([0.0, 1.0])))
        reach = int(math.floor(distance / step)) if step > 0 else 0
    reach = min(reach, max(rows, cols))
    if reach < 1:
        return None
    rlo, rhi = max(0, r0 - reach), min(rows, r0 + reach + 1)
    clo, chi = max(0, c0 - reach), min(cols, c0 + reach + 1)
    window = window_of(rlo, rhi, clo, chi)
    rr, cc = np.nonzero(window)
    if len(rr) == 0:
        return None
    drow = (rr + rlo - r0).astype(float)
    dcol = (cc + clo - c0).astype(float)
    if unit == "cells" or transform is None:
        far = np.hypot(drow, dcol)
    else:
        far = ground_offsets(transform, crs, r0, drow, dcol)
    inside = far <= distance * (1 + 1e-12)
    if not inside.any():
        return None
    # the least distance; ties in row-major order (np.nonzero's order, a stable sort)
    order = np.argsort(np.where(inside, far, np.inf), kind="stable")
    k = int(order[0])
    return (int(rr[k] + rlo), int(cc[k] + clo)), float(far[k])


def snap_point(field, point, snap: str, passable: np.ndarray | None = None):
    """``point`` moved to the nearest passable cell of ``field`` within ``snap`` (a ``--snap``
    value), with ``snapped_from`` (its cell as given) and ``snap_distance`` (ground units) set;
    itself when its cell is passable; None when no passable cell is close enough."""
    from .coords import cell_centre

    distance, unit = parse_snap(snap)
    if passable is None:
        passable = (field.unit_index, np.asarray(field.passable, dtype=bool))
    found = snap_cell(passable, point.cell, distance, unit, field.transform,
                      getattr(field, "crs", None))
    if found is None:
        return None
    cell, _ = found
    if tuple(cell) == tuple(point.cell):
        return point
    # the distance moved on the ground (metres, or raster units), whatever unit --snap used
    drow = np.array([float(cell[0] - point.cell[0])])
    dcol = np.array([float(cell[1] - point.cell[1])])
    ground = (float(np.hypot(drow, dcol)[0]) if field.transform is None else
              float(ground_offsets(field.transform, getattr(field, "crs", None), point.cell[0],
                                   drow, dcol)[0]))
    return dataclasses.replace(point, cell=tuple(cell),
                               xy=cell_centre(field.transform, cell[0], cell[1]),
                               snapped_from=tuple(point.cell), snap_distance=ground)
