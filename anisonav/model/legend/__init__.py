"""The legend: YAML ground units → an immutable, validated :class:`Legend` (docs/legend.md).

A legend maps the label values of a raster to ground units::

    units:
      - value: 1              # label value in the raster
        name: road
        colour: "#7f7f7f"     # overlay colour (quote it: '#' starts a YAML comment)
        anisotropy: strong    # isotropic | weak | strong
        eigenvalues: [5, -3]  # [along, across (weak) / opposite (strong)]; or costs: [c1, c2]
        azimuth: 45           # degrees clockwise from grid north, of `along`
      - value: 2
        name: orchard
        anisotropy: isotropic
        eigenvalue: 50        # or cost: c (eigenvalue = c²)
      - value: 3
        name: lake
        impassable: true
    nodata: impassable        # or the name of a unit

Terrain-derived units (issue 7, ``docs/legend.md``) add two top-level keys and per-unit forms::

    rasters: {furrows: furrows.tif}      # auxiliary rasters on the label grid, paths relative
    terrain:                             # to the legend file
      dem: dem.tif                       # elevations in metres
      gain_per_metre_of_descent: 2       # every arc costs + k·Δh (a potential: no loop gains)
    units:
      - {value: 1, name: hill, anisotropy: strong, azimuth: uphill,
         eigenvalues: {function: tobler}, max_slope: 35}
      - {value: 2, name: field, anisotropy: weak, eigenvalues: [4, 9],
         azimuth: {raster: furrows}}
      - value: 3
        name: ploughed hillside
        anisotropy: mixed                # cost = weak part + strong part
        weak: {eigenvalues: [4, 9], azimuth: {raster: furrows}}
        strong: {eigenvalues: {slope_table: [[0, [1, 1]], [20, [9, 0.5]]]}, azimuth: uphill}

Every problem is collected (not just the first) and raised at once as a
:class:`~anisonav.errors.LegendError` whose lines read ``file:line: unit: what is wrong``.  Line
numbers come from the composed YAML node tree, so each key and value knows where it is.

The package, one idea a module: :mod:`.keys` (the format's keywords), :mod:`.types` (the
dataclasses), :mod:`.yamlnodes` (composing, line numbers, problems), :mod:`.fields` (converters of
single values), :mod:`.azimuths` and :mod:`.slopes` (the terrain forms of a unit's values),
:mod:`.reader` and :mod:`.units` (reading one unit), :mod:`.terrain` (the ``rasters:`` and
``terrain:`` keys), :mod:`.arcslope` (the ``slope_model:`` key), :mod:`.parse` (the whole legend) and :mod:`.schema` (the JSON Schema).
"""
from __future__ import annotations

from ...errors import InputError, LegendError
from ..tensors import ISOTROPIC, STRONG, WEAK
from .keys import (  # noqa: F401 - the key sets are re-exported (tests read them)
    ANISOTROPIES,
    DOWNHILL,
    FUNCTION_KEYS,
    IMPASSABLE,
    MIXED,
    SLOPE_FUNCTIONS,
    TABLE_KEYS,
    TERRAIN_KEYS,
    TOP_KEYS,
    UNIT_KEYS,
    UPHILL,
)
from .parse import load_legend, parse_legend
from .schema import legend_schema
from .types import (
    ArcSlopeModel,
    Component,
    Legend,
    RasterRef,
    RasterValues,
    SlopeFunction,
    SlopeTable,
    Terrain,
    Unit,
)

__all__ = [
    "ANISOTROPIES", "ArcSlopeModel", "DOWNHILL", "IMPASSABLE", "ISOTROPIC", "MIXED", "SLOPE_FUNCTIONS", "STRONG",
    "UPHILL", "WEAK", "Component", "InputError", "Legend", "LegendError", "RasterRef",
    "RasterValues", "SlopeFunction", "SlopeTable", "Terrain", "Unit", "legend_schema",
    "load_legend", "parse_legend",
]
