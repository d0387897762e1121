"""Label rasters read by windows: only the cells a windowed plan asks for are read.

A tiled GeoTIFF, COG or VRT is opened with rasterio and windows of it are read (whole tiles at
a time, by GDAL).  The plan that chooses the windows is :mod:`anisonav.search.astar.windowed`.
"""
from __future__ import annotations

import os
import warnings

import numpy as np

from ..errors import InputError


class WindowedRaster:
    """A single-band label raster read window by window.

    Parameters
    ----------
    path : str or os.PathLike

    Examples
    --------
    >>> import tempfile, rasterio
    >>> from affine import Affine
    >>> path = tempfile.mkdtemp() + "/labels.tif"
    >>> with rasterio.open(path, "w", driver="GTiff", width=40, height=30, count=1,
    ...                    dtype="uint8", transform=Affine(10, 0, 0, 0, -10, 300)) as dst:
    ...     dst.write(np.arange(1200, dtype=np.uint8).reshape(1, 30, 40) % 3)
    >>> from anisonav.search.astar.windowed import Window
    >>> with WindowedRaster(path) as raster:
    ...     raster.shape, raster.read(Window(2, 4, 5, 8)).tolist()
    ((30, 40), [[1, 2, 0], [2, 0, 1]])
    """

    def __init__(self, path):
        import rasterio
        from rasterio.errors import NotGeoreferencedWarning, RasterioError

        self.path = os.fspath(path)
        if not os.path.exists(self.path) and "://" not in self.path \
                and not self.path.startswith("/vsi"):
            raise InputError(f"{self.path}: no such file")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                self._src = rasterio.open(self.path)
            except (RasterioError, OSError) as exc:
                from .raster import gdal_reason

                raise InputError(f"{self.path}: {gdal_reason(exc, self.path)}") from None
        if self._src.count != 1:
            self._src.close()
            raise InputError(f"{self.path}: has {self._src.count} bands; a label raster has "
                             "exactly one")
        if not np.issubdtype(np.dtype(self._src.dtypes[0]), np.integer):
            self._src.close()
            raise InputError(f"{self.path}: windowed reading needs an integer label band, "
                             f"not {self._src.dtypes[0]}")
        not_georef = any(issubclass(w.category, NotGeoreferencedWarning) for w in caught)
        self.georeferenced = not (not_georef or (self._src.crs is None
                                                 and self._src.transform.is_identity))
        self.shape = (self._src.height, self._src.width)
        nodata = self._src.nodata
        self.nodata = int(nodata) if nodata is not None and np.isfinite(nodata) \
            and float(nodata) == int(nodata) else None
        if self.georeferenced:
            self.transform, self.crs = self._src.transform, self._src.crs
        else:
            from .raster import ungeoreferenced_transform

            self.transform, self.crs = ungeoreferenced_transform(self.shape[0]), None
        self.itemsize = np.dtype(self._src.dtypes[0]).itemsize
        self.cells_read = 0
        from ..model.geometry import check_latitudes

        try:
            check_latitudes(self.transform, self.crs, self.shape[0], self.shape[1], self.path)
        except InputError:
            self._src.close()
            raise

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        self._src.close()

    def window_transform(self, window):
        """The affine transform of a window's pixel grid."""
        return self.transform * self.transform.translation(window.col0, window.row0)

    def read(self, window) -> np.ndarray:
        """The labels of a window (rows ``row0:row1``, columns ``col0:col1``), as stored."""
        from rasterio.errors import RasterioError
        from rasterio.windows import Window as RioWindow

        self.cells_read += window.cells
        try:
            return self._src.read(1, window=RioWindow(window.col0, window.row0,
                                                      window.col1 - window.col0,
                                                      window.row1 - window.row0))
        except (RasterioError, OSError) as exc:  # a damaged or truncated file: bad input
            from .raster import gdal_reason

            raise InputError(f"{self.path}: {gdal_reason(exc, self.path)}") from None
