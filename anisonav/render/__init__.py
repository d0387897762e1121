"""Pictures: the PNG overlay of paths on the label raster, its GeoTIFF twin, the cost plot.

* :func:`render_overlay` (``plan --png``): drawn by anisonav itself — numpy and the compiled
  engine's kernels, text from a bitmap font shipped in the package (DejaVu Sans, ``fonts/``),
  written by its own PNG writer (:mod:`.png`). Its **pixels** depend only on anisonav and the inputs: the same on
  every platform, with any supported matplotlib, Pillow, FreeType or numpy. Its **bytes** are
  the same for the same zlib (the PNG has no time or text chunk).
* :func:`overlay_geotiff` (``plan --overlay-tif``): the same map, without text, as an RGBA
  GeoTIFF on the raster's grid and CRS, for a GIS.
* :func:`render_cost_plot` (``plan --plot``): a matplotlib figure of the cost-to-go field.
"""
from __future__ import annotations

from .costplot import PLOT_FORMATS, plot_format, render_cost_plot
from .geotiff import overlay_geotiff, overlay_rgba
from .numbers import format_number
from .overlay import legend_corner, overlay_image, render_overlay  # noqa: F401
from .png import encode_png
from .scene import LOOP_COLOUR, PATH_COLOURS, SWITCHBACK_COLOUR
from .terrain import (
    IMPASSABLE_COLOUR,
    NODATA_COLOURS,
    PSEUDO_COLOURS,
    UNIT_PALETTE,
    UNKNOWN_COLOUR,
    unit_colours,
)

__all__ = [
    "UNIT_PALETTE", "PATH_COLOURS", "IMPASSABLE_COLOUR", "NODATA_COLOURS", "UNKNOWN_COLOUR",
    "PSEUDO_COLOURS", "LOOP_COLOUR", "SWITCHBACK_COLOUR", "unit_colours", "render_overlay",
    "overlay_image", "overlay_geotiff", "overlay_rgba", "render_cost_plot", "encode_png",
    "format_number", "write_png", "plot_format", "PLOT_FORMATS",
]


def write_png(path, data: bytes) -> None:
    """Write PNG bytes atomically."""
    from ..io.atomic import write_bytes_atomic

    write_bytes_atomic(path, data)
