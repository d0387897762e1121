"""Cost surfaces: a raster of costs per metre used as it is (``anisonav plan --cost-surface``).

A friction map (GRASS ``r.cost``'s input, ArcGIS's cost raster) holds in each cell the cost of
crossing one metre of it, the same in every direction.  It needs no legend: it is read as a
label raster whose every data cell belongs to one isotropic unit, ``cost surface``, whose cost
per metre comes from the raster itself (``cost: {raster: cost}`` in legend terms), so it is
compiled and searched along the same path as any unit with per-cell costs
(:func:`anisonav.terrain.compile_terrain_field`).  Nodata cells are impassable; a data cell
whose cost is negative or not finite is an error naming the file and the cell (0 is a free
cell, as GRASS ``r.cost`` takes it).  With ``per_cell`` (``--friction-per-cell``) the values
are r.cost's: the cost of crossing one cell, divided by the cell's east-west size in metres,
so that the costs of paths and cost rasters equal r.cost's.

Frictions are kept as the raster holds them, one value per cell: float32 rasters (GRASS's
FCELL) and integers of up to 16 bits as float32, which widens them to float64 exactly, others
as float64; costs per cell crossed keep their values too, and the kernels divide each by its
row's cell size where they read it (:attr:`anisonav.field.Field.coefficient_divisor`), in
float64, as a float64 map would be divided ahead of time: the same costs, to the last bit, in
4 bytes per cell instead of 8.

Examples
--------
>>> import numpy as np
>>> field = cost_surface_field(np.array([[1.0, 2.0], [np.nan, 4.0]]), nodata=np.nan)
>>> field.names, field.coefficients[..., 0].tolist()
(('cost surface', 'nodata'), [[1.0, 2.0], [0.0, 4.0]])
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..io.raster import LabelRaster
from ..model.geometry import metres_per_degree, metres_per_unit
from ..model.legend import ISOTROPIC, Legend, RasterRef, RasterValues, Unit

__all__ = ["COST_SURFACE", "CostSurface", "cost_surface_legend", "read_cost_surface",
           "cost_surface_field", "friction_dtype"]

#: The name of the one unit of a cost surface, and of its raster.
COST_SURFACE = "cost surface"
_RASTER = "cost"
#: The largest cost per metre (as the legends' ``cost:``).
MAX_COST = 1e6
#: The label of a cost surface's cells with a cost, and of its nodata cells: the field's unit
#: indices (the surface's unit first, then nodata), so that one byte per cell serves as both.
SURFACE_LABEL, NODATA_LABEL = 0, 1


@dataclass(frozen=True, eq=False)
class CostSurface(LabelRaster):
    """A cost surface read as a label raster: ``labels`` 0 where the cell has a cost, 1 at
    nodata (``nodata`` 1), which is also the field's unit index (the surface's unit, then the
    nodata unit: :func:`surface_field` shares the array); ``costs`` the costs per metre (0 at
    nodata; float32 or float64,
    :func:`friction_dtype`), the very array the field prices cells with (:func:`surface_field`:
    not copied), or with ``divisor`` (one per row) the costs per cell crossed, which that divides
    into costs per metre."""

    costs: np.ndarray | None = None
    divisor: np.ndarray | None = None


def cost_surface_legend(source: str = "<cost surface>") -> Legend:
    """The legend of a cost surface: one isotropic unit whose cost per metre is the raster's."""
    unit = Unit(SURFACE_LABEL, COST_SURFACE, ISOTROPIC, (1.0, 1.0), 0.0, False, "#c8c8c8", 0,
                values=RasterValues((_RASTER,), of_costs=True))
    import os

    path = source if source.startswith("<") else os.path.abspath(source)
    return Legend((unit,), source=source, rasters=(RasterRef(_RASTER, path, 0),))


def _check_costs(costs, nodata, path, transform, what="costs per metre") -> None:
    """Every cell not marked ``nodata`` must hold a finite cost ≥ 0 of at most
    :data:`MAX_COST` (0: a free cell, as GRASS ``r.cost`` takes it)."""
    ok = costs >= 0  # NaN fails both comparisons; one byte per cell at a time beside it
    ok &= costs <= MAX_COST
    ok |= nodata
    if ok.all():
        return
    bad = ~ok
    rows, cols = np.nonzero(bad)
    row, col = int(rows[0]), int(cols[0])
    x, y = transform * (col + 0.5, row + 0.5)
    value = costs[row, col]
    why = (f"{what} must be ≥ 0 and finite (give cells that cannot be crossed the nodata "
           "value)" if not value >= 0 or value != value
           else f"costs must be at most {MAX_COST:g} per metre")
    raise InputError(f"{path}: cost {value:g} at cell (col {col}, row {row}), x={x:.10g} "
                     f"y={y:.10g}: {why} ({len(rows)} such cell(s))")


def cell_width(transform, crs, rows: int) -> np.ndarray:
    """The east-west ground size (metres; raster units without a CRS) of a cell in each row:
    what GRASS ``r.cost`` divides a move's length by (its ``EW_fac`` is 1)."""
    step = float(np.hypot(transform.a, transform.d))
    if crs is not None and crs.is_geographic:
        latitude = transform.f + transform.e * (np.arange(rows) + 0.5)
        return step * np.asarray(metres_per_degree(latitude)[0], dtype=float)
    return np.full(rows, step * metres_per_unit(crs))


def friction_dtype(dtype) -> np.dtype:
    """The dtype frictions of a raster's ``dtype`` are kept in: float32 for float32 and for
    integers of up to 16 bits (exact in float32's 24-bit significand), else float64 (wider
    integers, float64: their values kept exactly)."""
    dtype = np.dtype(dtype)
    exact = dtype == np.float32 or (dtype.kind in "iub" and dtype.itemsize <= 2)
    return np.dtype(np.float32 if exact else np.float64)


def read_cost_surface(path, per_cell: bool = False) -> CostSurface:
    """Read band 1 of a raster as costs per metre (``per_cell``: as costs per cell crossed,
    GRASS ``r.cost``'s friction, divided by the cell's east-west size, :func:`cell_width`, where
    the kernels read them).  Values are kept in :func:`friction_dtype` (float32 rasters as
    read, no copy).

    Raises
    ------
    InputError
        Unreadable file, no data cell, or a data cell whose cost is not a positive finite
        number (the message names the file, the cell and its map coordinates).
    """
    from ..io.raster import read_band, ungeoreferenced_transform

    band = read_band(path, "cost surface")
    # The band's mask (True at nodata) is the labels and the field's unit index (it is let go).
    nodata = np.ma.getmaskarray(band.values)
    if not nodata.flags.writeable:
        nodata = nodata.copy()
    # The band itself (float32) or one copy of it, made the field's costs in place (the band is
    # let go).
    values = np.ma.getdata(band.values)
    values = values.astype(friction_dtype(values.dtype), copy=False)
    transform, crs, georeferenced, dtype = band.transform, band.crs, band.georeferenced, band.dtype
    if band.nodata is not None and np.isnan(band.nodata):
        nodata |= np.isnan(values)
    del band
    if not georeferenced:
        transform, crs = ungeoreferenced_transform(values.shape[0]), None
    if values.size == 0 or nodata.all():
        raise InputError(f"{path}: every cell is nodata; nothing to plan on")
    _check_costs(values, nodata, path, transform,
                 "costs per cell crossed" if per_cell else "costs per metre")
    values[nodata] = 0.0
    divisor = cell_width(transform, crs, values.shape[0]) if per_cell else None
    return CostSurface(labels=nodata.view(np.uint8), transform=transform, crs=crs,
                       nodata=NODATA_LABEL,
                       path=str(path), georeferenced=georeferenced, dtype=dtype, costs=values,
                       divisor=divisor)


def cost_surface_field(costs, *, transform=None, crs=None, nodata=None, source="cost surface"):
    """The field of an array of costs per metre (``nodata`` and NaN cells impassable), kept in
    :func:`friction_dtype` (a float32 array as float32).

    The same field as a label raster with one isotropic unit ``cost: {raster: cost}``.
    """
    costs = np.asarray(costs)
    costs = costs.astype(friction_dtype(costs.dtype), copy=False)
    if nodata is None:
        cells = np.zeros(costs.shape, dtype=bool)  # without nodata, NaN is an error below
    else:
        cells = np.isnan(costs) if np.isnan(nodata) else costs == nodata
    if cells.all():
        raise InputError(f"{source}: every cell is nodata; nothing to plan on")
    _check_costs(costs, cells, source, transform if transform is not None else _pixels(costs))
    return _field(cells.view(np.uint8), np.where(cells, costs.dtype.type(0), costs), transform,
                  crs, source)


def surface_field(raster: CostSurface):
    """The field of a :class:`CostSurface` read by :func:`read_cost_surface`."""
    return _field(raster.labels, raster.costs, raster.transform, raster.crs, raster.path,
                  raster.divisor)


def _field(labels, costs, transform, crs, source, divisor=None):
    """What :func:`~anisonav.terrain.compile_terrain_field` makes of the cost-surface legend
    (the same costs), in one value per cell: its isotropic cost per metre (``costs``, 0 on
    nodata, viewed, not copied; with ``divisor``, per cell crossed), 4 or 8 bytes a cell where
    six coefficients (``W = c²·I``) would take 48; the kernels that read six (the eikonal
    solver, the overlays) expand them when they run
    (:meth:`anisonav.field.Field.per_metre_coefficients`)."""
    from ..field import compile_unit_field
    from ..model.geometry import row_jacobians

    # The unit tables from one cell of each label: the surface's unit (label 0) is unit 0, nodata
    # (label 1) unit 1, so the labels are the unit index itself, not a copy of it.
    field = compile_unit_field(np.array([[SURFACE_LABEL, NODATA_LABEL]], dtype=np.uint8),
                               cost_surface_legend(source), transform=transform, crs=crs,
                               nodata=NODATA_LABEL, source=source)
    assert field.names[SURFACE_LABEL] == COST_SURFACE and len(field.names) == 2
    jacobians, row_class = row_jacobians(transform, crs, *labels.shape)
    present = np.array([not labels.all(), bool(labels.any())])
    return dataclasses.replace(field, unit_index=labels, present=present,
                               jacobians=jacobians, row_class=row_class,
                               coefficients=costs[..., None], coefficient_divisor=divisor)


def _pixels(costs):
    from ..io.raster import ungeoreferenced_transform

    return ungeoreferenced_transform(costs.shape[0])
