"""Shared test helpers and fixtures.

The helpers are imported by the test modules (``from conftest import write_raster``: pytest puts
this directory on ``sys.path``, as for ``legends.py``).
"""
from __future__ import annotations

import os
import signal
import warnings
from fractions import Fraction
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


def default_signals():
    """A ``preexec_fn`` giving the child SIGINT and SIGHUP at their defaults, as a command
    started from a terminal has them, even when the suite itself runs in the background (a
    script's ``&`` or ``nohup`` makes them ignored, and anisonav rightly keeps them so)."""
    for signum in (signal.SIGINT, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)


@pytest.fixture
def samples() -> Path:
    """The bundled sample maps (``sample_maps/``)."""
    return SAMPLES


def as_nobody(func, *args):
    """``func(*args)`` in a forked child running as the unprivileged user ``nobody`` (root
    bypasses permissions); its return value (a string) comes back through a pipe."""
    if os.geteuid() != 0:
        return func(*args)
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: drop privileges, run, report, never return into pytest
        try:
            os.close(read)
            os.setgroups([])
            os.setgid(65534)
            os.setuid(65534)
            out = str(func(*args))
        except BaseException as err:  # noqa: BLE001 - reported to the parent
            out = f"child raised {type(err).__name__}: {err}"
        os.write(write, out.encode())
        os._exit(0)
    os.close(write)
    with os.fdopen(read) as fh:
        out = fh.read()
    os.waitpid(pid, 0)
    return out


def clip_fraction(p0, p1, cell):
    """Exact fraction of the segment p0→p1 (pixel coordinates, cell centres at integers) inside
    a cell: the clipping the oracles' explicit graphs charge each crossed cell by."""
    t0, t1 = Fraction(0), Fraction(1)
    for axis in range(2):
        lo, hi = Fraction(2 * cell[axis] - 1, 2), Fraction(2 * cell[axis] + 1, 2)
        d = p1[axis] - p0[axis]
        if d == 0:
            if not lo <= p0[axis] <= hi:
                return Fraction(0)
            continue
        a, b = (lo - p0[axis]) / d, (hi - p0[axis]) / d
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    return max(Fraction(0), t1 - t0)
