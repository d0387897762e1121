"""Label rasters in (through rasterio, i.e. anything single-band GDAL reads), GeoTIFFs out.

Conventions
-----------
* The label raster has exactly one band of integer labels (a float band is accepted when every
  data value is a whole number).  Its nodata value, if any, marks cells without a label.
* An ungeoreferenced image (a PNG, a BMP, a TIFF without geotags: rasterio's
  ``NotGeoreferencedWarning``) is taken as **north-up with unit pixels**: column ``c`` and row ``r``
  span ``x ∈ [c, c+1]`` and ``y ∈ [H−r−1, H−r]``, i.e. the transform ``Affine(1, 0, 0, 0, −1, H)``
  with the origin at the lower-left corner and ``y`` growing northwards (up the image).  Its
  "map" coordinates are those x, y; it has no CRS, hence no lon/lat.
* A raster with a world file or GCP-free geotags keeps its own transform, rotated or
  non-square pixels included.
"""
from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from affine import Affine

from ..errors import InputError
from .atomic import atomic_output

__all__ = ["LabelRaster", "RasterBand", "read_band", "read_labels", "write_geotiff",
           "ungeoreferenced_transform"]


def ungeoreferenced_transform(height: int) -> Affine:
    """The north-up, unit-pixel transform given to an ungeoreferenced image of ``height`` rows."""
    return Affine(1.0, 0.0, 0.0, 0.0, -1.0, float(height))


@dataclass(frozen=True, eq=False)
class LabelRaster:
    """A single-band label raster and its geometry.

    Attributes
    ----------
    labels : (rows, cols) ndarray of int
        Label values, as stored (nodata cells hold ``nodata``).
    transform : affine.Affine
        Pixel (col, row) → map (x, y) of the cell corners.
    crs : rasterio.crs.CRS or None
    nodata : int or None
        The label value of cells without data.
    path : str
        Where it was read from.
    georeferenced : bool
        False for an image read with rasterio's ``NotGeoreferencedWarning``.
    """

    labels: np.ndarray
    transform: Affine
    crs: object = None
    nodata: int | None = None
    path: str = ""
    georeferenced: bool = True
    dtype: str = field(default="")

    @property
    def shape(self) -> tuple[int, int]:
        return tuple(self.labels.shape)

    @property
    def height(self) -> int:
        return int(self.labels.shape[0])

    @property
    def width(self) -> int:
        return int(self.labels.shape[1])

    @property
    def nodata_mask(self) -> np.ndarray:
        """True where a cell holds the nodata value."""
        if self.nodata is None:
            return np.zeros(self.labels.shape, dtype=bool)
        return self.labels == self.nodata

    def describe(self) -> str:
        """One line: size, CRS and pixel size."""
        crs = self.crs.to_string() if self.crs is not None else "no CRS (north-up unit pixels)"
        t = self.transform
        return f"{self.width}×{self.height} cells, {crs}, pixel {abs(t.a):g}×{abs(t.e):g}"


def _display(path) -> str:
    return os.fspath(path)


@dataclass(frozen=True, eq=False)
class RasterBand:
    """Band 1 of a raster as read, and its geometry (see :func:`read_band`)."""

    values: np.ndarray
    transform: Affine
    crs: object
    nodata: object
    dtype: str
    has_gcps: bool
    georeferenced: bool


def read_band(path, what: str | None = None) -> RasterBand:
    """Read band 1 of a raster, with the messages of the file it is (one line naming it).

    ``what`` None: a label raster, which must have exactly one band; else what the raster is
    for the messages (``"DEM"``, ``"raster 'furrows'"``), read masked at its nodata.
    """
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning, RasterioError

    name = _display(path)
    p = Path(name)
    if not p.exists() and "://" not in name and not name.startswith("/vsi"):
        raise InputError(f"{name}: no such file" + (f" (the {what})" if what else ""))
    if what is None and p.is_dir():
        raise InputError(f"{name}: is a directory, not a raster")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            with rasterio.open(name) as src:
                count = src.count
                if what is None and count != 1:
                    raise InputError(
                        f"{name}: has {count} bands; a label raster has exactly one "
                        "(extract one with `gdal_translate -b 1`)"
                    )
                band = src.read(1, masked=what is not None)
                transform = src.transform
                crs = src.crs
                nodata = src.nodata
                dtype = src.dtypes[0]
                has_gcps = bool(src.gcps[0]) if src.gcps else False
        except InputError:
            raise
        except (RasterioError, OSError, ValueError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            if what is not None:
                raise InputError(f"{name}: cannot read the {what} ({reason})") from None
            reason = reason.replace(f"'{name}' ", "").replace(f"{name}: ", "").rstrip(".")
            raise InputError(f"{name}: not a raster GDAL can read ({reason})") from None
    not_georef = any(issubclass(w.category, NotGeoreferencedWarning) for w in caught)
    georeferenced = not (not_georef or (crs is None and transform.is_identity))
    return RasterBand(band, transform, crs, nodata, str(dtype), has_gcps, georeferenced)


def read_labels(path) -> LabelRaster:
    """Read a single-band label raster.

    Raises
    ------
    InputError
        Missing file, not a raster, more than one band, non-integer labels; the message is one
        line naming the file.
    """
    name = _display(path)
    raw = read_band(name)
    band, transform, crs = raw.values, raw.transform, raw.crs
    if raw.has_gcps and crs is None:
        # GCPs but no geotransform: georeference the image first.
        raise InputError(f"{name}: georeferenced by GCPs only; warp it first (`gdalwarp`)")
    if not raw.georeferenced:
        transform = ungeoreferenced_transform(band.shape[0])
        crs = None
    if band.size == 0:
        raise InputError(f"{name}: has no cells")
    labels, nodata = _as_labels(band, raw.nodata, name)
    return LabelRaster(
        labels=labels,
        transform=transform,
        crs=crs,
        nodata=nodata,
        path=name,
        georeferenced=raw.georeferenced,
        dtype=raw.dtype,
    )


def _as_labels(band: np.ndarray, nodata, name: str):
    """Integer labels and an integer nodata value (or None)."""
    if np.issubdtype(band.dtype, np.integer):
        if nodata is None or not np.isfinite(nodata):
            return band, None
        if float(nodata) != int(nodata):
            return band, None  # a fractional nodata cannot match an integer cell
        return band, int(nodata)
    if np.issubdtype(band.dtype, np.bool_):
        return band.astype(np.uint8), (None if nodata is None else int(nodata))
    if not np.issubdtype(band.dtype, np.floating):
        raise InputError(f"{name}: band type {band.dtype} cannot hold integer labels")
    missing = ~np.isfinite(band)
    if nodata is not None:
        missing |= band == nodata if np.isfinite(nodata) else np.isnan(band)
    data = band[~missing]
    if data.size and not np.all(data == np.round(data)):
        bad = float(data[data != np.round(data)][0])
        raise InputError(f"{name}: labels must be whole numbers, found {bad:g}")
    if data.size and (data.min() < -(2**62) or data.max() > 2**62):
        raise InputError(f"{name}: label values out of range")
    labels = np.zeros(band.shape, dtype=np.int64)
    labels[~missing] = data.astype(np.int64)
    if not missing.any():
        return labels, (int(nodata) if nodata is not None and np.isfinite(nodata)
                        and float(nodata) == int(nodata) else None)
    if nodata is not None and np.isfinite(nodata) and float(nodata) == int(nodata):
        sentinel = int(nodata)
    else:  # NaN nodata (or NaN cells): pick an integer not used by any label
        sentinel = int(data.min()) - 1 if data.size else -1
    labels[missing] = sentinel
    return labels, sentinel


def write_geotiff(path, arrays, band_names, like: LabelRaster, dtype="float64", nodata=None,
                  atomic: bool = True):
    """Write bands on ``like``'s grid (same size, transform and CRS) as a GeoTIFF, atomically.

    Parameters
    ----------
    path : str or os.PathLike
    arrays : sequence of (rows, cols) arrays, or a (bands, rows, cols) array
    band_names : sequence of str
        Band descriptions (what GDAL and QGIS show as band names).
    like : LabelRaster
        The grid.
    dtype : str
        Output data type (one for all bands, as GeoTIFF requires).
    nodata : float or None
    atomic : bool
        Write to a temporary name and rename (the default); False writes ``path`` directly
        (for a caller that manages its own temporary file).
    """

    stack = np.asarray(arrays)
    if stack.ndim == 2:
        stack = stack[None]
    if len(band_names) != stack.shape[0]:
        raise ValueError("one band name per array")
    if stack.shape[1:] != like.shape:
        raise ValueError(f"arrays of shape {stack.shape[1:]} on a grid of {like.shape}")
    profile = dict(
        driver="GTiff",
        height=like.height,
        width=like.width,
        count=stack.shape[0],
        dtype=dtype,
        crs=like.crs,
        transform=like.transform,
        nodata=nodata,
        compress="deflate",
        interleave="band",
    )
    if like.height >= 256 and like.width >= 256:
        profile.update(tiled=True, blockxsize=256, blockysize=256)
    if not atomic:
        _write(path, stack, band_names, profile, dtype)
        return
    with atomic_output(path, suffix=".tif") as tmp:
        _write(tmp, stack, band_names, profile, dtype)


def _write(path, stack, band_names, profile, dtype):
    import rasterio

    with rasterio.Env(GDAL_PAM_ENABLED="NO"):
        with rasterio.open(path, "w", **profile) as dst:
            dst.write(stack.astype(dtype, copy=False))
            for i, name in enumerate(band_names, start=1):
                dst.set_band_description(i, name)
