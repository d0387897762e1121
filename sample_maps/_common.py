"""Shared helpers of the sample-map generators: grid geometry and deterministic output.

Every sample map is a small uint8 label raster georeferenced the same way:

* CRS EPSG:32632 (WGS 84 / UTM zone 32N), north-up, 10 m square pixels;
* upper-left corner at (640000, 4930000), a patch of countryside south-west of Bologna;
* nodata 255 (never used inside the maps), LZW compression, one strip per block of rows.

The files are written with no date/time tag and no software-dependent metadata, so a run of
``python sample_maps/make_all.py`` reproduces the committed bytes exactly (``check_identical``
in ``make_all.py`` verifies it).  Geometry is pure: a cell belongs to a shape when its centre
does; there is no randomness.

Pixel coordinates follow the command line's ``--pixel`` convention: ``(col, row)``, 0-based,
``row`` growing southwards; a cell centre is at ``(col, row)`` in these units.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

CRS = "EPSG:32632"
ORIGIN = (640000.0, 4930000.0)  # x (easting) and y (northing) of the upper-left corner, metres
PIXEL = 10.0                     # metres per pixel, both axes
NODATA = 255

HERE = Path(__file__).resolve().parent


# --------------------------------------------------------------------------- geometry

def grid(cols: int, rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Cell-centre coordinates ``(x, y)`` in pixel units: ``x`` = column, ``y`` = row (south)."""
    y, x = np.mgrid[0:rows, 0:cols].astype(float)
    return x, y


def polygon(x: np.ndarray, y: np.ndarray, vertices) -> np.ndarray:
    """Cells whose centre lies inside the polygon ``vertices`` [(col, row), ...] (even-odd rule).

    Centres exactly on an edge are decided by the half-open crossing test, consistently for
    shared edges, so two polygons with a common edge never both claim a cell.
    """
    v = np.asarray(vertices, dtype=float)
    inside = np.zeros(x.shape, dtype=bool)
    n = len(v)
    for i in range(n):
        x0, y0 = v[i]
        x1, y1 = v[(i + 1) % n]
        if y0 == y1:
            continue
        crosses = (y0 <= y) != (y1 <= y)
        xs = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (x < xs)
    return inside


def segment_distance(x: np.ndarray, y: np.ndarray, p, q) -> np.ndarray:
    """Distance of every cell centre from the segment ``p``–``q`` (pixel units)."""
    px, py = map(float, p)
    qx, qy = map(float, q)
    dx, dy = qx - px, qy - py
    t = ((x - px) * dx + (y - py) * dy) / (dx * dx + dy * dy)
    t = np.clip(t, 0.0, 1.0)
    return np.hypot(x - (px + t * dx), y - (py + t * dy))


def band(x: np.ndarray, y: np.ndarray, points, half_width: float) -> np.ndarray:
    """Cells within ``half_width`` of the polyline through ``points``."""
    mask = np.zeros(x.shape, dtype=bool)
    for p, q in zip(points[:-1], points[1:]):
        mask |= segment_distance(x, y, p, q) <= half_width
    return mask


def disc(x: np.ndarray, y: np.ndarray, centre, radius: float) -> np.ndarray:
    """Cells whose centre is within ``radius`` of ``centre``."""
    return np.hypot(x - centre[0], y - centre[1]) <= radius


# --------------------------------------------------------------------------- output

def _atomic_write_bytes(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600 files; use the usual permissions
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_text(path, text: str) -> None:
    """Write a text file atomically, LF line endings, UTF-8."""
    _atomic_write_bytes(Path(path), text.encode("utf-8"))


def write_labels(path, labels: np.ndarray) -> None:
    """Write a label raster as a deterministic, georeferenced, LZW-compressed uint8 GeoTIFF.

    The file is produced in memory (GDAL's ``/vsimem``) and then moved into place atomically;
    no TIFFTAG_DATETIME, TIFFTAG_SOFTWARE or other run-dependent tag is written.
    """
    import rasterio
    from rasterio.io import MemoryFile
    from rasterio.transform import from_origin

    labels = np.ascontiguousarray(labels, dtype=np.uint8)
    rows, cols = labels.shape
    profile = dict(
        driver="GTiff",
        width=cols,
        height=rows,
        count=1,
        dtype="uint8",
        crs=rasterio.crs.CRS.from_string(CRS),
        transform=from_origin(ORIGIN[0], ORIGIN[1], PIXEL, PIXEL),
        nodata=NODATA,
        compress="lzw",
        tiled=False,
        blockysize=16,
        interleave="band",
    )
    with rasterio.Env(GDAL_PAM_ENABLED="NO", GTIFF_WRITE_TOWGS84="NO"):
        with MemoryFile() as mem:
            with mem.open(**profile) as dst:
                dst.write(labels, 1)
            data = mem.read()
    _atomic_write_bytes(Path(path), data)


def yaml_point(p) -> str:
    return f"[{int(p[0])}, {int(p[1])}]"


def write_queries(path, title: str, queries) -> None:
    """Write ``queries.yaml``: named start/goal pairs in pixel ``[col, row]`` (0-based).

    ``queries`` is a list of dicts with ``name``, ``start``, ``goal``, ``note``.
    """
    lines = [
        f"# {title}",
        "# Start/goal pairs in PIXEL coordinates [col, row], 0-based, row growing southwards:",
        "# use them with `anisonav plan MAP.tif --legend legend.yaml --pixel --start C,R --goal C,R`.",
        "# Generated by make_map.py; edit the generator, not this file.",
        "queries:",
    ]
    for q in queries:
        note = q["note"].replace('"', "'")
        lines.append(
            f"  - {{name: {q['name']}, start: {yaml_point(q['start'])}, "
            f"goal: {yaml_point(q['goal'])}, note: \"{note}\"}}"
        )
    write_text(path, "\n".join(lines) + "\n")


def check_queries(labels: np.ndarray, queries, passable_values) -> None:
    """Every query point lies inside the map, on a passable unit (generators call this)."""
    rows, cols = labels.shape
    for q in queries:
        for key in ("start", "goal"):
            c, r = q[key]
            if not (0 <= c < cols and 0 <= r < rows):
                raise ValueError(f"query {q['name']}: {key} {c},{r} is outside the {cols}x{rows} map")
            if int(labels[r, c]) not in passable_values:
                raise ValueError(f"query {q['name']}: {key} {c},{r} is on label {labels[r, c]}")
