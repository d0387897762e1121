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
    nodata_label: str = ""

    @property
    def nodata_description(self) -> str:
        """How the file marks its nodata cells: ``-9999``, ``NaN``, ``-9999 and NaN``."""
        return self.nodata_label or ("" if self.nodata is None else str(self.nodata))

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
                lossy = lossy_compression(src) if what is None else None
                if lossy:
                    raise InputError(
                        f"{name}: its cells are {lossy}-compressed, a lossy compression that "
                        "alters label values (blending them at unit borders): they cannot be "
                        "trusted as labels; save the labels without loss (GeoTIFF with "
                        "`gdal_translate -co COMPRESS=DEFLATE`, or PNG)")
                band = src.read(1, masked=what is not None)
                transform = src.transform
                crs = src.crs
                nodata = src.nodata
                dtype = src.dtypes[0]
                has_gcps = bool(src.gcps[0]) if src.gcps else False
        except InputError:
            raise
        except (RasterioError, OSError, ValueError) as exc:
            reason = gdal_reason(exc, name)
            if what is not None:
                raise InputError(f"{name}: cannot read the {what}: {reason}") from None
            raise InputError(f"{name}: {reason}") from None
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
    from ..model.geometry import check_latitudes

    check_latitudes(transform, crs, band.shape[0], band.shape[1], name)
    labels, nodata = _as_labels(band, raw.nodata, name)
    return LabelRaster(
        nodata_label=_nodata_label(band, raw.nodata),
        labels=labels,
        transform=transform,
        crs=crs,
        nodata=nodata,
        path=name,
        georeferenced=raw.georeferenced,
        dtype=raw.dtype,
    )


#: Lossy codecs of GDAL (GTiff COMPRESS= and whole-file drivers); lossless variants are told
#: apart by GDAL's COMPRESSION_REVERSIBILITY where it reports one.
_LOSSY_CODECS = {"JPEG": "JPEG", "WEBP": "WebP", "JXL": "JPEG XL", "LERC": "LERC",
                 "LERC_DEFLATE": "LERC", "LERC_ZSTD": "LERC", "JP2OPENJPEG": "JPEG 2000",
                 "JPEG2000": "JPEG 2000", "JP2KAK": "JPEG 2000", "JP2ECW": "JPEG 2000",
                 "ECW": "ECW", "MRSID": "MrSID"}


def lossy_compression(src) -> str | None:
    """The name of the lossy codec the dataset's cells went through, or None."""
    structure = {k.upper(): str(v).upper() for k, v in src.tags(ns="IMAGE_STRUCTURE").items()}
    reversibility = structure.get("COMPRESSION_REVERSIBILITY", "")
    if reversibility.startswith("LOSSLESS"):
        return None
    codec = structure.get("COMPRESSION", "")
    if codec == "LERC" or codec.startswith("LERC"):  # lossless unless MAX_Z_ERROR > 0
        error = structure.get("MAX_Z_ERROR", "0")
        try:
            return "LERC" if float(error) > 0 else None
        except ValueError:
            return None
    if reversibility == "LOSSY":
        return _LOSSY_CODECS.get(codec, codec or src.driver)
    for key in (codec, str(src.driver).upper()):
        if key in _LOSSY_CODECS and not key.startswith("LERC"):
            return _LOSSY_CODECS[key]
    return None


def gdal_reason(exc, name: str) -> str:
    """What GDAL found wrong, from the innermost error of the chain ("See previous exception"
    is not a reason): ``not a raster GDAL can read (…)`` or ``damaged: …``."""
    messages, seen = [], set()
    link = exc
    while link is not None and len(messages) < 8:
        text = (str(link).splitlines() or [""])[0].strip()
        for prefix in (f"'{name}' ", f"{name}: ", f"{name}, ", f"{name}:", name):
            text = text.replace(prefix, "")
        text = text.strip(" .,:")
        if text and "see previous exception" not in text.lower() and text not in seen:
            seen.add(text)
            messages.append(text)
        link = link.__cause__ or link.__context__
    if not messages:
        messages = [type(exc).__name__]
    messages = [m for m in messages if not any(m != other and m in other for other in messages)]
    reason = "; ".join(reversed(messages))  # innermost (the cause) first
    if any(word in str(exc).lower() for word in ("read failed", "ireadblock")) or \
            any("ireadblock" in m.lower() or "decode" in m.lower() for m in messages):
        return f"damaged or truncated: its cells cannot be decoded ({reason})"
    return f"not a raster GDAL can read ({reason})"


def _nodata_label(band: np.ndarray, nodata) -> str:
    """``NaN`` (or ``V and NaN``) when NaN cells of a float band are nodata; else empty."""
    if not np.issubdtype(band.dtype, np.floating):
        return ""
    nan_nodata = nodata is not None and not np.isfinite(nodata)
    if nan_nodata:
        return "NaN" if np.isnan(nodata) else f"{nodata:g}"
    if not np.isnan(band).any():
        return ""
    return "NaN" if nodata is None else f"{nodata:g} and NaN"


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
        raise InputError(f"{name}: labels must be whole numbers, found {bad:g} (a DEM or another "
                         "continuous raster? a legend with a classify: section derives the "
                         "units from it, docs/legend.md)")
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

    # band by band, as given: no stacked copy of the whole raster (a large one's memory)
    bands = [arrays] if isinstance(arrays, np.ndarray) and arrays.ndim == 2 else list(arrays)
    if len(band_names) != len(bands):
        raise ValueError("one band name per array")
    for band in bands:
        if np.shape(band) != like.shape:
            raise ValueError(f"arrays of shape {np.shape(band)} on a grid of {like.shape}")
    profile = dict(
        driver="GTiff",
        height=like.height,
        width=like.width,
        count=len(bands),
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
        _write(path, bands, band_names, profile, dtype)
        return
    with atomic_output(path, suffix=".tif") as tmp:
        _write(tmp, bands, band_names, profile, dtype)


def _write(path, bands, band_names, profile, dtype):
    import rasterio

    with rasterio.Env(GDAL_PAM_ENABLED="NO"):
        with rasterio.open(path, "w", **profile) as dst:
            for i, (band, name) in enumerate(zip(bands, band_names), start=1):
                dst.write(np.asarray(band).astype(dtype, copy=False), i)
                dst.set_band_description(i, name)
