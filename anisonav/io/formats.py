"""Output names against the formats written to them.

Each output option writes one format: ``--png`` a PNG, the rasters GeoTIFFs, ``--plot`` a PNG,
PDF or SVG by its suffix, ``-o`` GeoJSON or a vector file by its suffix.  A name whose
extension says another format (``--png routes.jpg``, ``--cost-raster cost.png``) would get
bytes its readers cannot open, so it is refused before any work (exit 2).  A name without an
extension (a device, a FIFO, ``/dev/stdout``) is written as it is.

Examples
--------
>>> check_output_name("--png", "routes.PNG")
>>> check_output_name("--png", "/dev/stdout")
>>> check_output_name("--png", "routes.jpg")
Traceback (most recent call last):
...
anisonav.errors.InputError: --png routes.jpg: the overlay is a PNG image: name it *.png (a .jpg name would hold PNG bytes)
>>> check_output_name("--cost-raster", "cost.png")
Traceback (most recent call last):
...
anisonav.errors.InputError: --cost-raster cost.png: the cost raster is a GeoTIFF: name it *.tif or *.tiff (a .png name would hold GeoTIFF bytes)
"""
from __future__ import annotations

import os

from ..errors import InputError

__all__ = ["OUTPUT_FORMATS", "PLOT_FORMATS", "check_output_name", "check_output_names",
           "plot_format"]

_GEOTIFF = ("GeoTIFF", (".tif", ".tiff"))

#: ``{option: (what it is, format, allowed suffixes)}``; ``-o`` is GeoJSON for any suffix but
#: those of raster and image formats (:data:`NOT_VECTOR`); ``--plot`` writes the format its
#: suffix names (:func:`plot_format`).
OUTPUT_FORMATS = {
    "--png": ("the overlay", "PNG image", (".png",)),
    "--overlay-tif": ("the overlay GeoTIFF", *_GEOTIFF),
    "--cost-raster": ("the cost raster", *_GEOTIFF),
    "--charge-raster": ("the charge raster", *_GEOTIFF),
    "--direction-raster": ("the direction raster", *_GEOTIFF),
    "--allocation-raster": ("the allocation raster", *_GEOTIFF),
    "compile -o": ("the tensor field", *_GEOTIFF),
    "--labels": ("the label raster", *_GEOTIFF),
    "--profile": ("the elevation profile", "PNG image", (".png",)),
}

#: Formats of ``--plot``, by file suffix.
PLOT_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}

#: Suffixes ``-o`` refuses: formats of rasters and images, which hold no paths.
NOT_VECTOR = (".tif", ".tiff", ".png", ".jpg", ".jpeg", ".gif", ".bmp", ".webp", ".pdf", ".svg",
              ".vrt", ".img", ".asc", ".nc")


def _suffix(path) -> str:
    name = os.path.basename(os.fspath(path))
    return os.path.splitext(name)[1].lower()


def check_output_name(option: str, path) -> None:
    """Refuse (:class:`InputError`) an output name whose extension says another format than
    ``option`` writes; names without an extension, and ``-``, pass."""
    if path is None or os.fspath(path) == "-":
        return
    suffix = _suffix(path)
    if not suffix:
        return
    if option in ("-o", "--output", "geojson"):
        if suffix in NOT_VECTOR:
            raise InputError(f"{option} {path}: the paths are GeoJSON or a vector file "
                             "(*.geojson, *.json, *.gpkg, *.fgb, *.shp), not a "
                             f"{suffix} file")
        return
    if option == "--plot":  # the figure's format follows the suffix: one list of them
        plot_format(path)
        return
    what, fmt, allowed = OUTPUT_FORMATS[option]
    if suffix not in allowed:
        names = " or ".join(f"*{s}" for s in allowed)
        raise InputError(f"{option} {path}: {what} is a {fmt}: name it {names} "
                         f"(a {suffix} name would hold {fmt.split(' ')[0]} bytes)")


def check_output_names(labelled) -> None:
    """:func:`check_output_name` for ``[(option, path)]`` pairs (a query's outputs)."""
    for option, path in labelled:
        check_output_name(option, path)


def plot_format(path) -> str:
    """The figure format of ``--plot PATH``, from its suffix (``.png``, ``.pdf``, ``.svg``).

    Raises
    ------
    InputError
        Another suffix (the bytes would not be what the name says).

    Examples
    --------
    >>> plot_format("cost.PDF")
    'pdf'
    """
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix not in PLOT_FORMATS:
        raise InputError(f"--plot {path}: unknown figure format {suffix or '(no suffix)'!r}; "
                         f"name it {', '.join('*' + s for s in PLOT_FORMATS)}")
    return PLOT_FORMATS[suffix]
