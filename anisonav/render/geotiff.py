"""The overlay as an RGBA GeoTIFF on the raster's grid and CRS (``plan --overlay-tif``).

The same scene as the PNG (terrain colours, relief, arrows, paths, loop, markers), without the
title and legend box, drawn in the raster's own grid (column right, row down) so that a GIS
puts it in place: rotated rasters keep their transform. Small rasters are drawn with a whole
number of pixels per cell (the transform is the raster's with pixels that much smaller);
pixels off the raster's data (nodata) are transparent.
"""
from __future__ import annotations

import numpy as np

from .overlay import build_scene
from .scene import Geometry, paint

__all__ = ["overlay_rgba", "overlay_geotiff"]


def overlay_rgba(labels, legend, paths=(), starts=(), goals=(), loop=None, nodata=None,
                 max_size: int = 1600, *, transform=None, field=None, arrows=False,
                 hillshade=None):
    """``(rgba, transform)``: the overlay on the raster's grid, ``k`` pixels per cell with
    ``k = max(1, max_size // longest side)``, and its affine transform."""
    from affine import Affine

    labels = np.asarray(labels)
    rows, cols = labels.shape
    t = transform if transform is not None else Affine(1.0, 0.0, 0.0, 0.0, -1.0, float(rows))
    k = max(1, int(max_size) // max(rows, cols))
    scene = build_scene(labels, legend, paths, starts, goals, loop, nodata, transform=t,
                        field=field, arrows=arrows, hillshade=hillshade)
    geo = Geometry(rows * k, cols * k, ((float(k), 0.0, 0.0), (0.0, float(k), 0.0)))
    rgb, inside = paint(scene, geo, transparent_nodata=True)
    alpha = np.where(inside, 255, 0).astype(np.uint8)
    return np.dstack([rgb, alpha]), t * Affine.scale(1.0 / k)


def overlay_geotiff(labels, legend, paths=(), starts=(), goals=(), loop=None, nodata=None,
                    max_size: int = 1600, *, transform=None, crs=None, field=None,
                    arrows=False, hillshade=None) -> bytes:
    """The GeoTIFF file's bytes: 4 bands uint8, colour interpretation red, green, blue, alpha,
    deflate-compressed, the raster's CRS and (scaled) transform, no timestamps."""
    from rasterio.enums import ColorInterp
    from rasterio.io import MemoryFile

    rgba, out_transform = overlay_rgba(labels, legend, paths, starts, goals, loop, nodata,
                                       max_size, transform=transform, field=field,
                                       arrows=arrows, hillshade=hillshade)
    height, width = rgba.shape[:2]
    profile = dict(driver="GTiff", height=height, width=width, count=4, dtype="uint8",
                   crs=crs, transform=out_transform, photometric="RGB", alpha="YES",
                   compress="deflate", interleave="pixel")
    if height >= 256 and width >= 256:
        profile.update(tiled=True, blockxsize=256, blockysize=256)
    import rasterio

    with rasterio.Env(GDAL_PAM_ENABLED="NO"), MemoryFile() as memory:
        with memory.open(**profile) as dst:
            dst.write(np.moveaxis(rgba, -1, 0))
            dst.colorinterp = (ColorInterp.red, ColorInterp.green, ColorInterp.blue,
                               ColorInterp.alpha)
        return bytes(memory.read())
