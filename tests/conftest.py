"""Shared test helpers and fixtures.

The helpers are imported by the test modules (``from conftest import write_raster``: pytest puts
this directory on ``sys.path``, as for ``legends.py``).
"""
from __future__ import annotations

import functools
import os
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


_DEFAULT_SIGNALS_EXEC = ("import os, signal, sys\n"
                         "for signum in (signal.SIGINT, signal.SIGHUP):\n"
                         "    signal.signal(signum, signal.SIG_DFL)\n"
                         "os.execv(sys.argv[1], sys.argv[1:])\n")


def default_signals(argv) -> list:
    """``argv`` started with SIGINT and SIGHUP at their defaults, as a command started from a
    terminal has them, even when the suite itself runs in the background (a script's ``&`` or
    ``nohup`` makes them ignored, and anisonav rightly keeps them so).

    A fresh interpreter resets them and ``exec`` s the command (same process id): no
    ``preexec_fn``, which would run Python in a fork of this process (that has used GDAL and may
    hold threads)."""
    import sys

    argv = [os.fspath(a) for a in argv]
    return [sys.executable, "-c", _DEFAULT_SIGNALS_EXEC, *argv]


@pytest.fixture
def samples() -> Path:
    """The bundled sample maps (``sample_maps/``)."""
    return SAMPLES


_AS_NOBODY = """\
import importlib, json, os, sys
sys.path.insert(0, sys.argv[1])
spec = json.loads(sys.argv[2])
module = importlib.import_module(spec["module"])
for args in spec["warmup"]:  # as root: every module they import is loaded before the drop
    getattr(module, spec["func"])(*args)
os.setgroups([])
os.setgid(65534)
os.setuid(65534)
try:
    out = str(getattr(module, spec["func"])(*spec["args"]))
except BaseException as err:  # reported to the parent
    out = f"child raised {type(err).__name__}: {err}"
sys.stdout.write(out)
sys.stdout.flush()
os._exit(0)
"""


def as_nobody(func, *args, warmup=()):
    """``func(*args)`` as the unprivileged user ``nobody`` (root bypasses permissions), in a
    **fresh interpreter** (never a fork of this one: a forked child of a process that has used
    GDAL or started threads may crash); its return value (a string) comes back on stdout.

    ``func`` is a module-level function of a test module and its arguments are JSON (paths are
    sent as strings).  The child imports as root and drops its privileges just before the call
    (root's Python installation may be unreadable to ``nobody``): ``warmup`` lists argument
    tuples ``func`` is called with first, as root, so that everything it imports lazily is
    loaded by then."""
    if os.geteuid() != 0:
        return func(*args)
    import json
    import subprocess
    import sys

    spec = {"module": func.__module__, "func": func.__name__, "args": list(args),
            "warmup": [list(a) for a in warmup]}
    done = subprocess.run([sys.executable, "-c", _AS_NOBODY, str(Path(__file__).parent),
                           json.dumps(spec, default=os.fspath)],
                          capture_output=True, text=True, timeout=900)
    if done.returncode != 0 or not done.stdout:
        return f"child exited {done.returncode}: {done.stderr.strip()[-2000:]}"
    return done.stdout


@functools.lru_cache(maxsize=None)
def offset_cells(dcol, drow) -> tuple:
    """``(drow, dcol, fraction)`` of every cell an arc of offset ``(dcol, drow)`` crosses, from
    its tail, row by row as the oracles walk its box: :func:`clip_fraction` is exact, so the
    fractions do not depend on where the arc starts and are computed once per offset."""
    cells = []
    for rr in range(min(0, drow), max(0, drow) + 1):
        for cc in range(min(0, dcol), max(0, dcol) + 1):
            frac = clip_fraction((0, 0), (dcol, drow), (cc, rr))
            if frac != 0:
                cells.append((rr, cc, float(frac)))
    return tuple(cells)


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
