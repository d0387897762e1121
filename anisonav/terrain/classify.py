"""A legend's ``classify:`` rules applied: RASTER (the DEM, or a declared raster such as land
cover) turned into a label raster, one unit value per cell (docs/legend.md, *Legends that
classify*).

The first rule whose conditions all hold gives a cell its unit, the ``default`` the cells no
rule takes; cells where RASTER has no value are nodata (the legend's ``nodata:`` says what they
are).  Slope (degrees) and aspect (the downhill direction, degrees clockwise from grid north)
come from the DEM by Horn's method in ground units (:func:`anisonav.terrain.slope_aspect`), as
the legends' ``uphill`` azimuths and ``max_slope`` do.

Examples
--------
>>> import numpy as np
>>> from anisonav.model.legend import parse_legend
>>> legend = parse_legend('''
... classify:
...   rules:
...     - {unit: water, elevation: {max: 0}}
...     - {unit: steep, elevation: {min: 40}}
...   default: ground
... units:
...   - {value: 1, name: ground, anisotropy: isotropic, eigenvalue: 1}
...   - {value: 2, name: steep, anisotropy: isotropic, eigenvalue: 9}
...   - {value: 3, name: water, impassable: true}
... ''')
>>> dem = np.array([[-1.0, 0.0, 5.0, 50.0], [-1.0, 0.0, 5.0, 50.0]])
>>> classify_cells(legend.classify, dem, None, None).tolist()
[[3, 3, 1, 2], [3, 3, 1, 2]]
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError

__all__ = ["classify_cells", "classify_raster", "NODATA_LABEL"]

#: The label of the cells where RASTER has no value (a value no unit may take: 0..65534).
NODATA_LABEL = 65535


def _within(values, bounds):
    ok = np.isfinite(values)
    if bounds.low is not None:
        ok &= values >= bounds.low
    if bounds.high is not None:
        ok &= values <= bounds.high
    return ok


def _aspect_within(aspect, slope, bounds):
    ok = np.isfinite(aspect) & (slope > 0)
    low = 0.0 if bounds.low is None else bounds.low
    high = 360.0 if bounds.high is None else bounds.high
    if low <= high:
        return ok & (aspect >= low) & (aspect <= high)
    return ok & ((aspect >= low) | (aspect <= high))  # through north


def classify_cells(classify, dem, transform, crs, rasters=None, data=None) -> np.ndarray:
    """The unit value of every cell (uint16; :data:`NODATA_LABEL` where ``data`` is False).

    ``dem``: the elevations (NaN unknown; None if no rule needs them), ``rasters``: ``{name:
    array}`` of the rules' rasters, ``data``: the cells that have a value (default: all).
    """
    from .dem import slope_aspect

    rasters = rasters or {}
    shape = (dem if dem is not None else next(iter(rasters.values()))).shape
    labels = np.full(shape, classify.default_value, dtype=np.uint16)
    taken = np.zeros(shape, dtype=bool)
    slope = aspect = None
    if any(r.slope is not None or r.aspect is not None for r in classify.rules):
        slope, uphill = slope_aspect(dem, transform, crs)
        aspect = (uphill + 180.0) % 360.0
    for rule in classify.rules:
        ok = ~taken
        if rule.elevation is not None:
            ok &= _within(dem, rule.elevation)
        if rule.slope is not None:
            ok &= _within(slope, rule.slope)
        if rule.aspect is not None:
            ok &= _aspect_within(aspect, slope, rule.aspect)
        if rule.raster is not None:
            values = rasters[rule.raster]
            if rule.codes is not None:
                ok &= np.isin(values, np.asarray(rule.codes)) & np.isfinite(values)
            else:
                ok &= _within(values, rule.range)
        labels[ok] = rule.value
        taken |= ok
    if data is not None:
        labels[~data] = NODATA_LABEL
    return labels


def classify_raster(legend, raster_path, terrain=None):
    """The label raster of ``raster_path`` under ``legend.classify`` (a
    :class:`~anisonav.io.raster.LabelRaster` whose ``labels`` are unit values, nodata
    :data:`NODATA_LABEL`) and the DEM's path when RASTER is the DEM (else None)."""
    from ..io.raster import LabelRaster, read_band, ungeoreferenced_transform
    from .load import read_on_grid

    rules = legend.classify
    if any(u.value == NODATA_LABEL for u in legend.units):
        raise InputError(f"{legend.source}: a unit's value is {NODATA_LABEL}, the label of "
                         "cells without a value in a classified raster: use another value")
    what = "DEM" if rules.input == "dem" else f"raster {rules.input!r}"
    band = read_band(raster_path, what)
    values = np.ma.filled(band.values.astype(float), np.nan)
    data = np.isfinite(values)
    if not data.any():
        raise InputError(f"{raster_path}: every cell is nodata; nothing to classify")
    transform = band.transform if band.georeferenced else ungeoreferenced_transform(len(values))
    crs = band.crs if band.georeferenced else None
    like = LabelRaster(labels=np.zeros(values.shape, dtype=np.uint16), transform=transform,
                       crs=crs, nodata=NODATA_LABEL, path=str(raster_path),
                       georeferenced=band.georeferenced, dtype="uint16")
    overrides = dict(terrain.rasters) if terrain is not None else {}
    paths = {**legend.raster_paths, **overrides}
    rasters = {}
    for name in sorted(rules.rasters_used - {rules.input}):
        rasters[name] = read_on_grid(paths[name], like, f"raster {name!r}")
    dem, dem_path = None, None
    if rules.input == "dem":
        dem, dem_path = values, str(raster_path)
    else:
        rasters[rules.input] = values
        if rules.needs_dem:
            dem_path = (terrain.dem if terrain is not None and terrain.dem else legend.dem_path)
            if dem_path is None:
                raise InputError(f"{legend.source}: classify: rules on elevation, slope or "
                                 "aspect need the DEM: terrain: {dem: PATH} or --dem")
            dem = read_on_grid(dem_path, like, "DEM")
            dem_path = None  # the legend's own (or --dem), as for any terrain legend
    labels = classify_cells(rules, dem, transform if band.georeferenced else None, crs,
                            rasters, data)
    import dataclasses

    return dataclasses.replace(like, labels=labels), dem_path
