"""Reading the DEM and auxiliary rasters of a terrain legend, on the label raster's grid."""
from __future__ import annotations

import os

import numpy as np

from ..errors import InputError
from .compile import compile_terrain_field


def load_terrain_field(raster_path, legend, rasters=None, dem=None):
    """Read a label raster and compile it with the legend's DEM and auxiliary rasters.

    Parameters
    ----------
    raster_path : str or os.PathLike
        The label raster.
    legend : anisonav.model.legend.Legend
    rasters : dict, optional
        ``{name: path}`` overriding (or giving) the paths of the legend's ``rasters:``; every
        name must be declared there.
    dem : str or os.PathLike, optional
        Path overriding the legend's ``terrain: dem``.

    Returns
    -------
    anisonav.field.Field

    Raises
    ------
    InputError
        Unreadable files, rasters not on the label raster's grid (the message names the file),
        overrides of rasters the legend does not declare or use.
    """
    from ..io.raster import read_labels

    return field_of_raster(read_labels(raster_path), legend, rasters=rasters, dem=dem)


def field_of_raster(labels, legend, *, rasters=None, dem=None):
    """Compile a :class:`~anisonav.io.raster.LabelRaster` with the legend's terrain inputs.

    The command line's hook (``compile_raster``): the same as :func:`load_terrain_field` for a
    label raster already read.  A legend without terrain features (and no override) compiles
    to exactly what :func:`anisonav.field.compile_field` returns.
    """
    paths = _raster_paths(legend, rasters or {})
    dem_path = _dem_path(legend, dem)
    arrays = {name: read_on_grid(path, labels, f"raster {name!r}") for name, path in paths.items()}
    dem_array = read_on_grid(dem_path, labels, "DEM") if dem_path is not None else None
    return compile_terrain_field(labels.labels, legend, transform=labels.transform,
                                 crs=labels.crs, nodata=labels.nodata, rasters=arrays,
                                 dem=dem_array, source=labels.path)


def _raster_paths(legend, overrides: dict) -> dict:
    """``{name: path}`` of the auxiliary rasters the units use, overrides applied."""
    declared = legend.raster_paths
    for name in overrides:
        if name not in declared:
            known = ", ".join(declared) if declared else "none"
            raise InputError(f"--raster {name}=...: legend {legend.source} declares no raster "
                             f"{name!r} under 'rasters:' (declared: {known})")
    used = {name for unit in legend.units for name in unit.rasters_used}
    return {name: os.fspath(overrides.get(name, path)) for name, path in declared.items()
            if name in used}


def _dem_path(legend, override):
    if override is not None and not legend.needs_dem:
        raise InputError(f"--dem: legend {legend.source} uses no DEM (no uphill/downhill "
                         "azimuth, slope-dependent cost, max_slope, descent gain or "
                         "slope_model)")
    if not legend.needs_dem:
        return None
    return os.fspath(override) if override is not None else legend.dem_path


def read_on_grid(path, like, what: str) -> np.ndarray:
    """Band 1 of a raster as float64 (NaN at nodata), checked to be on ``like``'s grid.

    Parameters
    ----------
    path : str
    like : anisonav.io.raster.LabelRaster
        The label raster whose size, transform and CRS the raster must share (an
        ungeoreferenced raster only needs the same size).
    what : str
        What the raster is, for the messages (``"DEM"``, ``"raster 'furrows'"``).
    """
    from ..io.raster import read_band

    band = read_band(path, what)
    values = np.ma.filled(band.values.astype(float), np.nan)
    transform = band.transform if band.georeferenced else None
    _check_grid(path, what, values.shape, transform, band.crs, like)
    return values


def _check_grid(path, what, shape, transform, crs, like) -> None:
    if tuple(shape) != tuple(like.shape):
        raise InputError(f"{path}: the {what} is {shape[1]}×{shape[0]} cells, the label raster "
                         f"{like.path} {like.width}×{like.height}: it must be on the same grid")
    if transform is None or not like.georeferenced:
        return
    ours = np.array(transform[:6], dtype=float)
    theirs = np.array(like.transform[:6], dtype=float)
    tolerance = 1e-6 * max(abs(theirs[[0, 1, 3, 4]]).max(), 1e-300)
    if np.abs(ours - theirs).max() > tolerance:
        raise InputError(f"{path}: the {what}'s transform ({_fmt(ours)}) differs from the label "
                         f"raster's ({_fmt(theirs)}): it must be on the same grid (resample it, "
                         "e.g. with gdalwarp -te/-ts)")
    if crs is not None and like.crs is not None and crs != like.crs:
        raise InputError(f"{path}: the {what}'s CRS {crs.to_string()} differs from the label "
                         f"raster's {like.crs.to_string()}: it must be on the same grid")


def _fmt(coefficients) -> str:
    return ", ".join(f"{v:.10g}" for v in coefficients)
