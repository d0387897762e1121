"""Terrain-derived fields: per-cell orientations, slope-dependent and mixed units, descent gain.

:func:`compile_terrain_field` starts from :func:`anisonav.field.compile_field` (the per-unit
table) and adds what varies from cell to cell:

* ``coefficients`` (rows, cols, 6) for every passable cell when a unit present varies per cell
  (fixed units too: weak/isotropic ``W = A``; strong ``(c, b) = (tr A/2, ((a11 − a22)/2,
  a12))``; mixed both); where none varies, a mixed unit of fixed parts is a per-unit unit of
  code 3 (its weak part in ``matrices``, its strong part in ``strong_matrices``), so that it
  takes every per-unit path: its convex envelope ``F**`` included;
* cells of a unit with ``max_slope`` that are steeper become the impassable pseudo-unit
  ``'too steep'``; cells without elevation where the DEM is needed become ``'no elevation'``;
* ``heights`` and ``descent_gain`` for the potential-based gain ``k·Δh``.

A legend with none of these features compiles to exactly what ``compile_field`` returns.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import InputError
from ..field import IMPASSABLE_CODE, compile_field, compile_unit_field
from ..model.legend import MIXED, STRONG, Legend
from ..model.loops import unit_admits_negative_loop
from ..model.tensors import ANISOTROPY_CODES
from .costs import (
    component_coefficients,
    part_azimuths,
    part_eigenvalues,
    raster_value_problems,
    strong_loop_cells,
)
from .dem import ground_gradient, slope_and_uphill

#: Names of the impassable pseudo-units that terrain compilation may add.
TOO_STEEP, NO_ELEVATION = "too steep", "no elevation"


def compile_terrain_field(labels, legend, *, transform=None, crs=None, nodata=None,
                          rasters=None, dem=None, source="raster"):
    """Compile a label raster against a legend with terrain-derived units.

    Parameters
    ----------
    labels : (rows, cols) array of int
    legend : anisonav.model.legend.Legend
    transform, crs, nodata, source :
        As for :func:`anisonav.field.compile_field`.
    rasters : dict, optional
        ``{name: (rows, cols) array}``: the auxiliary rasters the units name (azimuths in
        degrees clockwise from grid north; NaN where unknown).
    dem : (rows, cols) array, optional
        Elevations in metres (NaN where unknown), on the label raster's grid.

    Returns
    -------
    anisonav.field.Field

    Raises
    ------
    InputError
        A raster or the DEM is missing or not of the label raster's shape, a needed raster value
        is missing, a slope-dependent strong unit admits gaining loops at some cell, or no cell
        is left passable.
    """
    geometry = dict(transform=transform, crs=crs, nodata=nodata, source=source)
    if not legend.needs_terrain:
        return compile_field(labels, legend, **geometry)
    base = compile_unit_field(labels, _table_legend(legend), **geometry)
    rasters = _checked_rasters(legend, base, rasters or {}, source)
    slope, uphill, dem = _terrain(legend, base, dem, source)
    blocked = _blocked_cells(legend, base, slope, dem)
    if any(unit.varies and base.present[i] for i, unit in enumerate(legend.units)):
        coefficients = _coefficients(legend, base, slope, uphill, rasters, blocked, source)
        field = replace(base, legend=legend, coefficients=coefficients)
    else:
        field = _with_mixed_units(replace(base, legend=legend), legend)
    if dem is not None:
        heights = np.ascontiguousarray(np.where(np.isfinite(dem), dem, 0.0))  # row by row
        field = replace(field, heights=heights, heights_known=np.isfinite(dem),
                        descent_gain=float(legend.descent_gain))
    for name, mask in blocked.items():
        field = _with_impassable(field, mask, name)
    if not (field.present & field.passable).any():
        raise InputError(f"{source}: no passable cell (every cell is nodata, impassable, too "
                         "steep or without elevation)")
    return field


# -- inputs ------------------------------------------------------------------------------------

def _table_legend(legend: Legend) -> Legend:
    """The legend with each mixed unit standing in as its strong part, for the per-unit tables."""
    units = []
    for unit in legend.units:
        if unit.anisotropy == MIXED:
            strong = unit.components[1]
            unit = replace(unit, anisotropy=STRONG, eigenvalues=strong.eigenvalues,
                           azimuth=strong.azimuth, components=())
        units.append(unit)
    return replace(legend, units=tuple(units))


def _with_mixed_units(field, legend: Legend):
    """The per-unit field with each mixed unit (fixed parts) as code 3: its weak tensor in
    ``matrices``, its strong one in ``strong_matrices``."""
    mixed = [i for i, unit in enumerate(legend.units) if unit.anisotropy == MIXED]
    if not mixed:
        return field
    matrices, strong = field.matrices.copy(), np.zeros_like(field.matrices)
    codes = field.anisotropy.copy()
    for i in mixed:
        weak_part, strong_part = legend.units[i].components
        matrices[i], strong[i] = weak_part.matrix, strong_part.matrix
        codes[i] = ANISOTROPY_CODES[MIXED]
    return replace(field, matrices=matrices, strong_matrices=strong, anisotropy=codes)


def _checked_rasters(legend, base, rasters: dict, source: str) -> dict:
    """The auxiliary rasters that present units use, as float arrays of the label grid."""
    out = {}
    for i, unit in enumerate(legend.units):
        if not base.present[i]:
            continue
        for name in unit.rasters_used:
            if name not in rasters:
                raise InputError(f"{source}: unit {unit.name!r} takes its "
                                 f"{_raster_use(unit, name)} from raster {name!r}, which was "
                                 "not given")
            out[name] = _on_grid(rasters[name], base.shape, f"raster {name!r}", source)
    return out


def _raster_use(unit, name: str) -> str:
    uses = [what for part in unit.parts for what, names in (
        ("azimuth", (part.raster,)), ("costs", part.values.rasters if part.values else ()))
        if name in names]
    return " and ".join(dict.fromkeys(uses))


def _on_grid(array, shape, what: str, source: str) -> np.ndarray:
    array = np.asarray(array, dtype=float)
    if array.shape != tuple(shape):
        raise InputError(f"{source}: the {what} has shape {array.shape}, the label raster "
                         f"{tuple(shape)}: it must be on the same grid")
    return array


def _terrain(legend, base, dem, source):
    """``(slope°, uphill azimuth°, dem)``, or Nones when the legend needs no DEM."""
    if not legend.needs_dem:
        return None, None, None
    if dem is None:
        raise InputError(f"{source}: legend {legend.source} needs a DEM (uphill/downhill "
                         "azimuths, slope-dependent costs, max_slope, a descent gain or a "
                         "slope_model), and none was given")
    dem = _on_grid(dem, base.shape, "DEM", source)
    slope, uphill = slope_and_uphill(*ground_gradient(dem, base.jacobians, base.row_class))
    return slope, uphill, dem


def _blocked_cells(legend, base, slope, dem) -> dict:
    """``{pseudo-unit name: mask}`` of passable cells that terrain makes impassable."""
    if slope is None:
        return {}
    steep = np.zeros(base.shape, dtype=bool)
    no_elevation = np.zeros(base.shape, dtype=bool)
    needs_all = legend.descent_gain > 0 or legend.slope_model is not None
    for i, unit in enumerate(legend.units):
        if unit.impassable or not base.present[i] or not (needs_all or unit.uses_dem):
            continue
        cells = base.unit_index == i
        no_elevation |= cells & (np.isnan(slope) | np.isnan(dem))
        if unit.max_slope is not None:
            steep |= cells & (slope > unit.max_slope)
    return {TOO_STEEP: steep, NO_ELEVATION: no_elevation}


# -- coefficients ------------------------------------------------------------------------------

def _coefficients(legend, base, slope, uphill, rasters, blocked, source) -> np.ndarray:
    """``[w11, w12, w22, c, b1, b2]`` of every passable cell (zeros elsewhere)."""
    out = np.zeros(base.shape + (6,))
    usable = np.ones(base.shape, dtype=bool)
    for mask in blocked.values():
        usable &= ~mask
    for i, unit in enumerate(legend.units):
        if unit.impassable or not base.present[i]:
            continue
        rows, cols = np.nonzero((base.unit_index == i) & usable)
        for part in unit.parts:
            out[rows, cols] += _part_coefficients(unit, part, rows, cols, slope, uphill,
                                                  rasters, source)
    return out


def _part_coefficients(unit, part, rows, cols, slope, uphill, rasters, source) -> np.ndarray:
    cell_slope = slope[rows, cols] if slope is not None else np.zeros(len(rows))
    if part.values is not None:
        lam = _raster_eigenvalues(unit, part, rows, cols, rasters, source)
    else:
        lam = part_eigenvalues(part, cell_slope)
    if part.anisotropy == STRONG and part.slope_model is not None:
        _check_strong_cells(unit, lam, rows, cols, cell_slope, source)
    values = None
    if part.raster is not None:
        values = rasters[part.raster][rows, cols]
        _check_values(unit, part.raster, values, rows, cols, source)
    cell_uphill = uphill[rows, cols] if uphill is not None else np.zeros(len(rows))
    return component_coefficients(part.anisotropy, lam, part_azimuths(part, cell_uphill, values))


def _raster_eigenvalues(unit, part, rows, cols, rasters, source) -> np.ndarray:
    """Eigenvalues ``(N, 2)`` of a component whose values come from rasters, checked per cell
    as the legend checks fixed ones (finite, in range, the unit's shape)."""
    values = part.values
    columns = []
    for item in values.items:
        if isinstance(item, str):
            column = rasters[item][rows, cols]
            _check_values(unit, item, column, rows, cols, source, what="costs")
        else:
            column = np.full(len(rows), float(item))
        columns.append(np.sign(column) * column * column if values.of_costs else column)
    lam = np.stack(columns * 2 if len(columns) == 1 else columns, axis=-1)
    bad, reason = raster_value_problems(part.anisotropy, lam)
    if bad.any():
        k = int(np.nonzero(bad)[0][0])
        shown = ", ".join(f"{rasters[i][rows[k], cols[k]]:.6g}" if isinstance(i, str) else
                          f"{i:g}" for i in values.items)
        kind = "costs" if values.of_costs else "eigenvalues"
        raise InputError(
            f"{source}: unit {unit.name!r} at cell (col {cols[k]}, row {rows[k]}): {kind} "
            f"({shown}) from raster(s) {', '.join(map(repr, values.rasters))} {reason} "
            f"({int(bad.sum())} such cell(s))")
    return lam


def _check_strong_cells(unit, lam, rows, cols, slope, source) -> None:
    """A slope-dependent strong component must not admit gaining loops alone at any cell."""
    bad = np.nonzero(strong_loop_cells(lam))[0]
    if len(bad) == 0:
        return
    k = int(bad[0])
    reason = unit_admits_negative_loop(STRONG, lam[k]) or "it admits gaining loops"
    raise InputError(
        f"{source}: unit {unit.name!r} at cell (col {cols[k]}, row {rows[k]}), slope "
        f"{slope[k]:.6g}°: eigenvalues ({lam[k, 0]:.6g}, {lam[k, 1]:.6g}) let the unit alone run "
        f"closed loops of negative cost: {reason} ({len(bad)} such cell(s))")


def _check_values(unit, name, values, rows, cols, source, what="azimuth") -> None:
    missing = np.nonzero(~np.isfinite(values))[0]
    if len(missing):
        k = int(missing[0])
        raise InputError(f"{source}: raster {name!r} has no value at cell (col {cols[k]}, row "
                         f"{rows[k]}) of unit {unit.name!r}, which takes its {what} from it "
                         f"({len(missing)} such cell(s))")


# -- impassable pseudo-units ---------------------------------------------------------------------

def _with_impassable(field, mask, name: str):
    """``field`` with the passable cells of ``mask`` moved to a new impassable unit ``name``."""
    mask = mask & field.passable[field.unit_index]
    if not mask.any():
        return field
    while name in field.names:
        name += "*"
    index = len(field.names)
    unit_index = field.unit_index.astype(np.uint16 if index > 255 else field.unit_index.dtype)
    unit_index[mask] = index
    names = field.names + (name,)
    coefficients = field.coefficients
    if coefficients is not None:
        coefficients = np.where(mask[..., None], 0.0, coefficients)
    return replace(
        field,
        unit_index=unit_index,
        names=names,
        matrices=np.concatenate([field.matrices, np.zeros((1, 2, 2))]),
        strong_matrices=(None if field.strong_matrices is None
                         else np.concatenate([field.strong_matrices, np.zeros((1, 2, 2))])),
        anisotropy=np.append(field.anisotropy, np.uint8(IMPASSABLE_CODE)).astype(np.uint8),
        passable=np.append(field.passable, False),
        present=np.bincount(unit_index.ravel(), minlength=len(names)) > 0,
        coefficients=coefficients,
    )
