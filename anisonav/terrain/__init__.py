"""Terrain-derived anisotropy (issue 7): orientations and costs from a DEM and rasters.

* :mod:`~anisonav.terrain.dem` — slope and uphill azimuth with Horn's stencil, in ground units;
* :mod:`~anisonav.terrain.costs` — Tobler's hiking function, slope tables, per-cell coefficients;
* :mod:`~anisonav.terrain.compile` — :func:`compile_terrain_field` (arrays → Field);
* :mod:`~anisonav.terrain.load` — :func:`load_terrain_field` (files → Field, with rasterio).

The legend format is documented in ``docs/legend.md``.
"""
from .compile import NO_ELEVATION, TOO_STEEP, compile_terrain_field
from .costs import slope_eigenvalues, tobler_relative_cost, tobler_speed
from .dem import ground_gradient, horn_derivatives, slope_and_uphill, slope_aspect
from .load import field_of_raster, load_terrain_field, read_on_grid

__all__ = [
    "NO_ELEVATION", "TOO_STEEP", "compile_terrain_field", "field_of_raster", "ground_gradient",
    "horn_derivatives", "load_terrain_field", "read_on_grid", "slope_and_uphill", "slope_aspect",
    "slope_eigenvalues", "tobler_relative_cost", "tobler_speed",
]
