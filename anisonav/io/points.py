"""Points from files: GeoJSON and CSV (``--starts FILE``).

* **GeoJSON**: Point and MultiPoint geometries of a FeatureCollection, a Feature or a bare
  geometry, in file order.  Positions are WGS84 longitude, latitude (RFC 7946), unless the
  object has a ``crs`` member (the pre-RFC form GDAL writes for other CRSs, and anisonav's
  ``--projected`` output), in which case they are map coordinates of the raster's CRS.
* **CSV**: a header row, then one point per row (blank rows and rows starting with ``#``
  skipped; comma, semicolon or tab separated).  The columns are recognised by name, ignoring
  case: ``x``/``y``, ``easting``/``northing`` or ``east``/``north`` hold coordinates read like
  the command line's points (map coordinates, or cells with ``--pixel``, or lon/lat with
  ``--lonlat``); ``lon``/``lat``, ``lng``/``lat`` or ``longitude``/``latitude`` hold WGS84
  longitude, latitude.  Other columns are ignored.

Examples
--------
>>> import os, tempfile
>>> path = os.path.join(tempfile.mkdtemp(), "starts.csv")
>>> _ = open(path, "w").write("name,X,Y\\nhut,500010,4999990\\n")
>>> [(p.x, p.y, p.lonlat, p.where.endswith(":2")) for p in read_points(path)]
[(500010.0, 4999990.0, False, True)]
"""
from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import dataclass

from ..errors import InputError

__all__ = ["FilePoint", "read_points"]

_MAP_COLUMNS = (("x", "y"), ("easting", "northing"), ("east", "north"))
_LONLAT_COLUMNS = (("lon", "lat"), ("lng", "lat"), ("longitude", "latitude"))


@dataclass(frozen=True)
class FilePoint:
    """A point read from a file.

    Attributes
    ----------
    x, y : float
    lonlat : bool
        The file says these are WGS84 longitude, latitude; otherwise they are read like the
        command line's points.
    where : str
        ``path:line`` (CSV) or ``path: feature N`` (GeoJSON), for messages.
    """

    x: float
    y: float
    lonlat: bool
    where: str


def read_points(path) -> list[FilePoint]:
    """The points of a GeoJSON (``.geojson``, ``.json``) or CSV file (any other name), in order.

    Raises
    ------
    InputError
        An unreadable file, a malformed one (the message names the line or feature), or one
        without points.
    """
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8-sig") as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"{path}: cannot read the points: {getattr(err, 'strerror', None) or err}"
                         ) from None
    geojson = path.lower().endswith((".geojson", ".json")) or text.lstrip().startswith("{")
    points = _geojson_points(path, text) if geojson else _csv_points(path, text)
    if not points:
        raise InputError(f"{path}: no points in the file")
    return points


def _number(value, where: str) -> float:
    try:
        if isinstance(value, bool):
            raise ValueError
        number = float(value.strip() if isinstance(value, str) else value)
    except (TypeError, ValueError):
        raise InputError(f"{where}: {value!r} is not a number") from None
    if not math.isfinite(number):
        raise InputError(f"{where}: coordinates must be finite numbers, got {value!r}")
    return number


def _geojson_points(path: str, text: str) -> list[FilePoint]:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"{path}:{err.lineno}: not valid JSON ({err.msg})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a GeoJSON object, got {type(data).__name__}")
    lonlat = "crs" not in data
    if data.get("type") == "FeatureCollection":
        features = data.get("features")
        if not isinstance(features, list):
            raise InputError(f"{path}: a FeatureCollection needs a 'features' list")
        geometries = [(f.get("geometry") if isinstance(f, dict) else None, f"feature {i + 1}")
                      for i, f in enumerate(features)]
    elif data.get("type") == "Feature":
        geometries = [(data.get("geometry"), "feature 1")]
    else:
        geometries = [(data, "geometry")]
    points = []
    for geometry, label in geometries:
        where = f"{path}: {label}"
        if not isinstance(geometry, dict) or geometry.get("type") not in ("Point", "MultiPoint"):
            kind = geometry.get("type") if isinstance(geometry, dict) else geometry
            raise InputError(f"{where}: expected a Point or MultiPoint geometry, got {kind!r}")
        coords = geometry.get("coordinates")
        positions = [coords] if geometry["type"] == "Point" else coords
        if not isinstance(positions, list):
            raise InputError(f"{where}: 'coordinates' must be a list")
        for position in positions:
            if not isinstance(position, list) or len(position) < 2:
                raise InputError(f"{where}: a position must be [x, y], got {position!r}")
            points.append(FilePoint(_number(position[0], where), _number(position[1], where),
                                    lonlat, where))
    return points


def _columns(header, path: str):
    """``(x index, y index, lonlat)`` of a CSV header."""
    names = [h.strip().lower() for h in header]
    for pairs, lonlat in ((_MAP_COLUMNS, False), (_LONLAT_COLUMNS, True)):
        for x, y in pairs:
            if x in names and y in names:
                return names.index(x), names.index(y), lonlat
    raise InputError(f"{path}: no coordinate columns in the header {header!r}: expected x,y "
                     "(or easting,northing) for coordinates read like the command line's, or "
                     "lon,lat (or longitude,latitude) for WGS84")


def _csv_points(path: str, text: str) -> list[FilePoint]:
    lines = [(n, line) for n, line in enumerate(text.splitlines(), start=1)
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        return []
    first = lines[0][1]
    delimiter = next((d for d in ",;\t" if d in first), ",")
    rows = csv.reader([line for _, line in lines], delimiter=delimiter)
    header = next(rows)
    xi, yi, lonlat = _columns(header, f"{path}:{lines[0][0]}")
    points = []
    for (number, _), row in zip(lines[1:], rows):
        where = f"{path}:{number}"
        if len(row) <= max(xi, yi):
            raise InputError(f"{where}: expected {len(header)} columns, got {len(row)}")
        points.append(FilePoint(_number(row[xi], where), _number(row[yi], where), lonlat,
                                where))
    return points
