"""Points from files: one reader for every option that takes a file of points.

``--start FILE``, ``--goal FILE``, ``--starts FILE`` and the batch ``starts`` column all read
their files with :func:`read_points`, under the same rules:

* **GeoJSON** (``.geojson``, ``.json``, or a file starting with ``{``): the Point and MultiPoint
  geometries of a FeatureCollection, a Feature or a bare geometry, in file order.  Positions are
  WGS84 longitude, latitude (RFC 7946) unless the object has a ``crs`` member (the 2008 form GDAL
  writes, and anisonav's ``--projected`` output): positions in the CRS it names, or, when it
  names a local CRS (anisonav's ``--projected`` output of a raster without one), in the
  raster's own x, y (and so for a name that is no CRS at all, such as ``raster``); an
  authority code PROJ does not know (``EPSG:99999``) is refused (exit 2), naming the file.
* **Other vector files** (GeoPackage, shapefile, FlatGeobuf, KML, GML, GPX, SQLite: any format
  GDAL's OGR reads, through pyogrio): the Point and MultiPoint features, in the file's CRS.
* **CSV** (any other file): one point per row; blank rows and rows starting with ``#`` are
  skipped; the separator is the first of ``,`` ``;`` tab found in the first row.  A header is
  optional: without one (the first row holds two numbers) the first two columns are the
  coordinates; a header names them, ignoring case: ``x``/``y``, ``easting``/``northing``,
  ``east``/``north`` or ``col``/``row`` hold coordinates read like the command line's points
  (map coordinates, cells with ``--pixel``, lon/lat with ``--lonlat``); ``lon``/``lat``,
  ``lng``/``lat`` or ``longitude``/``latitude`` hold WGS84 longitude, latitude whatever the
  flags; a header of two other names is taken as x, y.  Other columns are ignored.

Vector points (GeoJSON included) are reprojected to the CRS given (the raster's): they are map
coordinates then, whatever ``--pixel``/``--lonlat`` say.  A file without a CRS, or a raster
without one, keeps the file's numbers as map coordinates.

Every error is one line naming the file and the line (CSV) or feature (vector files).

Examples
--------
>>> import os, tempfile
>>> path = os.path.join(tempfile.mkdtemp(), "starts.csv")
>>> _ = open(path, "w").write("name,X,Y\\nhut,500010,4999990\\n")
>>> [(p.xy, p.mode, p.where.endswith(":2")) for p in read_points(path)]
[((500010.0, 4999990.0), None, True)]
"""
from __future__ import annotations

import csv
import json
import math
import os
import re
import struct
from dataclasses import dataclass

from ..errors import InputError
from ..model.numbers import number_of

__all__ = ["FilePoint", "read_points", "is_point_file", "POINT_FILE_SUFFIXES"]

#: Extensions of the files a point option (``--start``, ``--goal``) reads as files of points
#: when such a file exists (otherwise the value is ``X,Y``).
POINT_FILE_SUFFIXES = (".csv", ".txt", ".geojson", ".json", ".gpkg", ".shp", ".fgb", ".kml",
                       ".gml", ".gpx", ".sqlite")
_CSV_SUFFIXES = (".csv", ".txt", ".tsv")
_GEOJSON_SUFFIXES = (".geojson", ".json")
#: CSV headers: columns read like the command line's points, and WGS84 columns.
_GIVEN_COLUMNS = (("x", "y"), ("easting", "northing"), ("east", "north"), ("col", "row"))
_LONLAT_COLUMNS = (("lon", "lat"), ("lng", "lat"), ("longitude", "latitude"))


@dataclass(frozen=True)
class FilePoint:
    """A point read from a file.

    Attributes
    ----------
    x, y : float
    mode : {'map', 'lonlat'} or None
        How to read the numbers: ``'map'`` coordinates in the CRS :func:`read_points` was
        given (vector files), ``'lonlat'`` WGS84 (CSV ``lon``/``lat`` columns), None like the
        command line's points (CSV ``x``/``y`` columns).
    where : str
        ``path:line`` (CSV) or ``path: feature N`` (vector files), for messages.
    """

    x: float
    y: float
    mode: str | None
    where: str

    @property
    def xy(self) -> tuple:
        return (self.x, self.y)

    @property
    def lonlat(self) -> bool:
        """Whether the file says these are WGS84 longitude, latitude."""
        return self.mode == "lonlat"


def is_point_file(text) -> bool:
    """Whether a point option's value names a file of points (an existing file with one of
    :data:`POINT_FILE_SUFFIXES`), not ``X,Y``."""
    text = os.fspath(text)
    return os.path.splitext(text)[1].lower() in POINT_FILE_SUFFIXES and os.path.isfile(text)


def read_points(path, crs=None) -> list[FilePoint]:
    """The points of a GeoJSON, vector or CSV file (module docstring), in file order.

    Parameters
    ----------
    path : str or os.PathLike
    crs : rasterio.crs.CRS or str, optional
        The CRS vector points are reprojected to (the raster's).

    Raises
    ------
    InputError
        A missing or unreadable file, a malformed one (the message names the line or the
        feature), geometries other than points, or a file without points.
    """
    name = os.fspath(path)
    if not os.path.isfile(name):
        raise InputError(f"{name}: no such file (a file of points)")
    ext = os.path.splitext(name)[1].lower()
    if ext in POINT_FILE_SUFFIXES and ext not in _CSV_SUFFIXES + _GEOJSON_SUFFIXES:
        points = _vector_points(name, crs)
    else:
        text = _text(name)
        if ext in _GEOJSON_SUFFIXES or (ext not in _CSV_SUFFIXES and text.lstrip()[:1] == "{"):
            points = _geojson_points(name, text, crs)
        else:
            points = _csv_points(name, text)
    if not points:
        raise InputError(f"{name}: no points in the file")
    return points


def _text(name: str) -> str:
    try:
        with open(name, encoding="utf-8-sig", newline="") as fh:
            return fh.read()
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or "not a UTF-8 text file"
        raise InputError(f"{name}: cannot read the points: {reason}") from None


def _number(value, where: str) -> float:
    try:
        number = number_of(value)
    except ValueError:
        raise InputError(f"{where}: {value!r} is not a number") from None
    if not math.isfinite(number):
        raise InputError(f"{where}: coordinates must be finite numbers, got {value!r}")
    return number


# -- CSV ---------------------------------------------------------------------------------------

def _csv_points(name: str, text: str) -> list[FilePoint]:
    lines = [(n, line) for n, line in enumerate(text.splitlines(), start=1)
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        return []
    delimiter = next((d for d in ",;\t" if d in lines[0][1]), ",")
    try:
        rows = list(csv.reader([line for _, line in lines], delimiter=delimiter))
    except csv.Error as err:
        raise InputError(f"{name}: not a CSV file ({err})") from None
    numbered = [(n, row) for (n, _), row in zip(lines, rows)]
    columns, mode = (0, 1), None
    if not _are_numbers(numbered[0][1][:2]):  # a header
        line, header = numbered.pop(0)
        columns, mode = _columns(header, f"{name}:{line}")
    points = []
    for line, row in numbered:
        where = f"{name}:{line}"
        if len(row) <= max(columns):
            raise InputError(f"{where}: expected {max(columns) + 1} columns or more, got "
                             f"{len(row)}")
        points.append(FilePoint(_number(row[columns[0]], where), _number(row[columns[1]], where),
                                mode, where))
    return points


def _are_numbers(values) -> bool:
    try:
        return len(values) == 2 and all(math.isfinite(float(v)) for v in values)
    except ValueError:
        return False


def _columns(header, where: str):
    """``((x index, y index), mode)`` of a CSV header."""
    names = [h.strip().lower() for h in header]
    for pairs, mode in ((_GIVEN_COLUMNS, None), (_LONLAT_COLUMNS, "lonlat")):
        for x, y in pairs:
            if x in names and y in names:
                return (names.index(x), names.index(y)), mode
    if len(names) == 2:
        return (0, 1), None
    raise InputError(f"{where}: no coordinate columns in the header ({', '.join(header)}): a "
                     "header must name the columns x and y (or easting,northing or col,row, "
                     "read like the command line's points; lon,lat for WGS84)")


# -- GeoJSON -----------------------------------------------------------------------------------

def _geojson_points(name: str, text: str, crs) -> list[FilePoint]:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"{name}:{err.lineno}: not valid JSON ({err.msg})") from None
    if not isinstance(data, dict):
        raise InputError(f"{name}: expected a GeoJSON object, got {type(data).__name__}")
    if data.get("type") == "FeatureCollection":
        features = data.get("features")
        if not isinstance(features, list):
            raise InputError(f"{name}: a FeatureCollection needs a 'features' list")
        geometries = [f.get("geometry") if isinstance(f, dict) else f for f in features]
    elif data.get("type") == "Feature":
        geometries = [data.get("geometry")]
    else:
        geometries = [data]
    found = []
    for i, geometry in enumerate(geometries, start=1):
        where = f"{name}: feature {i}"
        if not isinstance(geometry, dict):
            raise InputError(f"{where} has no geometry; points are read from Point or "
                             "MultiPoint features")
        kind = geometry.get("type")
        if kind not in ("Point", "MultiPoint"):
            raise InputError(f"{where} is {_article(kind)}; points are read from Point or "
                             "MultiPoint features")
        coords = geometry.get("coordinates")
        positions = [coords] if kind == "Point" else coords
        if not isinstance(positions, list):
            raise InputError(f"{where}: 'coordinates' must be a list")
        for position in positions:
            if not isinstance(position, list) or len(position) < 2:
                raise InputError(f"{where}: a position must be [x, y], got {position!r}")
            found.append((_number(position[0], where), _number(position[1], where), where))
    return _in_crs(found, _geojson_crs(data, name), crs)


def _article(kind) -> str:
    if not isinstance(kind, str):
        return f"geometry type {kind!r}"
    return f"{'an' if kind[:1] in 'AEIOU' else 'a'} {kind}"


def _geojson_crs(data, name: str = "the points file"):
    """The CRS of a GeoJSON object: WGS84 without a ``crs`` member; the one it names; None
    (the raster's) for a local CRS (anisonav's ``--projected`` output of a raster without
    one); an :class:`InputError` naming the file and its CRS for a name PROJ does not know."""
    import rasterio
    from rasterio.crs import CRS
    from rasterio.errors import CRSError

    member = data.get("crs")
    if member is None:
        return CRS.from_epsg(4326)
    named = member.get("properties", {}).get("name") if isinstance(member, dict) else None
    if not isinstance(named, str) or named.lstrip().upper().startswith(("LOCAL_CS", "ENGCRS",
                                                                       "ENGINEERINGCRS")):
        return None
    try:
        with rasterio.Env():  # PROJ's complaint goes to the exception, not to stderr
            return CRS.from_user_input(named)
    except CRSError:
        if not _AUTHORITY_CODE.match(named.strip()):
            return None  # a name that is no CRS ("raster"): the raster's, as documented
        raise InputError(f"{name}: its crs {named!r} is not a CRS that PROJ knows: give the "
                         "points in a known CRS (e.g. EPSG:32632), or drop the crs member "
                         "for WGS84 longitude, latitude") from None


#: An authority's code (``EPSG:99999``, ``urn:ogc:def:crs:EPSG::99999``, ``ESRI:1``): a name
#: meant as a CRS, refused when PROJ does not know it rather than read as the raster's CRS.
_AUTHORITY_CODE = re.compile(r"(?i)^(urn:ogc:def:crs:)?[a-z][\w.-]*:{1,2}[\w.:-]*\d[\w.-]*$")


# -- other vector files ------------------------------------------------------------------------

def _vector_points(name: str, crs) -> list[FilePoint]:
    import pyogrio
    from pyogrio.errors import DataLayerError, DataSourceError

    try:
        meta, _, geometry, _ = pyogrio.raw.read(name, columns=[], force_2d=True)
    except (DataSourceError, DataLayerError, OSError) as err:
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise InputError(f"{name}: cannot read the points: {reason}") from None
    found = []
    for i, wkb in enumerate(geometry, start=1):
        where = f"{name}: feature {i}"
        if wkb is None:
            raise InputError(f"{where} has no geometry; points are read from Point or "
                             "MultiPoint features")
        found += [(x, y, where) for x, y in _wkb_points(bytes(wkb), where)]
    return _in_crs(found, meta.get("crs"), crs)


def _wkb_points(wkb: bytes, where: str) -> list:
    """``[(x, y)]`` of a 2-D Point or MultiPoint WKB."""
    order = "<" if wkb[0] == 1 else ">"
    kind = struct.unpack(order + "I", wkb[1:5])[0] % 1000
    if kind == 1:
        return [struct.unpack(order + "dd", wkb[5:21])]
    if kind == 4:
        count = struct.unpack(order + "I", wkb[5:9])[0]
        return [p for k in range(count) for p in _wkb_points(wkb[9 + 21 * k: 30 + 21 * k],
                                                              where)]
    kinds = {2: "LineString", 3: "Polygon", 5: "MultiLineString", 6: "MultiPolygon",
             7: "GeometryCollection"}
    raise InputError(f"{where} is {_article(kinds.get(kind, kind))}; points are read from "
                     "Point or MultiPoint features")


def _in_crs(found, src, dst) -> list[FilePoint]:
    """``[(x, y, where)]`` in ``src`` as FilePoints in ``dst`` (map coordinates); as they are
    when either CRS is missing."""
    if src is not None and dst is not None and found:
        from rasterio.crs import CRS
        from rasterio.warp import transform

        src, dst = CRS.from_user_input(src), CRS.from_user_input(dst)
        if src != dst:
            xs, ys = transform(src, dst, [p[0] for p in found], [p[1] for p in found])
            found = [(x, y, p[2]) for x, y, p in zip(xs, ys, found)]
    for x, y, where in found:
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InputError(f"{where}: cannot be projected to the raster's CRS")
    return [FilePoint(float(x), float(y), "map", where) for x, y, where in found]
