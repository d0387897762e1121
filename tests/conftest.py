"""Shared test helpers and fixtures.

The helpers are imported by the test modules (``from conftest import write_raster``: pytest puts
this directory on ``sys.path``, as for ``legends.py``).
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from rasterio.transform import from_origin

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "sample_maps"
UTM = "EPSG:32632"
ORIGIN = (500000.0, 5000000.0)


def write_raster(path, labels, crs=UTM, transform=None, nodata=None, dtype=None, driver="GTiff",
                 count=1):
    """Write ``labels`` as a raster (10 m UTM pixels from ``ORIGIN`` unless told otherwise;
    ``crs=None`` and no transform: an ungeoreferenced image); returns the path as a str."""
    import rasterio

    labels = np.asarray(labels)
    if transform is None and crs is not None:
        transform = from_origin(*ORIGIN, 10, 10)
    kwargs = dict(driver=driver, height=labels.shape[-2], width=labels.shape[-1], count=count,
                  dtype=dtype or labels.dtype)
    if crs is not None:
        kwargs["crs"] = crs
    if transform is not None:
        kwargs["transform"] = transform
    if nodata is not None:
        kwargs["nodata"] = nodata
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with rasterio.open(path, "w", **kwargs) as dst:
            if labels.ndim == 2:
                for b in range(1, count + 1):
                    dst.write(labels.astype(kwargs["dtype"]), b)
            else:
                dst.write(labels.astype(kwargs["dtype"]))
    return str(path)


@pytest.fixture
def samples() -> Path:
    """The bundled sample maps (``sample_maps/``)."""
    return SAMPLES
