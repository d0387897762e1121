"""Vector files through pyogrio (GDAL's OGR): paths out as GeoPackage, FlatGeobuf or shapefile,
points in from vector or CSV files.

**Out** (``anisonav plan -o FILE``): the format follows the extension, ``.gpkg`` (GeoPackage),
``.fgb`` (FlatGeobuf) or ``.shp`` (ESRI shapefile, with its ``.shx``, ``.dbf``, ``.prj`` and
``.cpg``); anything else is GeoJSON, written by :mod:`anisonav.io.geojson` as before.  One
LineString feature per goal in layer ``paths``, positions in the raster's CRS (the vector file
carries it), attributes the GeoJSON properties **flattened**: nested mappings joined with ``_``
(``units`` → ``units_road_length``, ``units_road_cost``), lists of numbers one column per item
(``start_xy`` → ``start_xy_0``, ``start_xy_1``), lists of mappings as JSON text
(``switchbacks``).  Shapefiles cut column names to 10 characters (GDAL makes them unique);
the other formats keep them.  Files are the same bytes for the same inputs: GeoPackage's
timestamp and the shapefile's DBF date are fixed.

**In** (:func:`read_points`): the points of a vector file (any OGR format with Point or MultiPoint
geometries: GeoJSON, GeoPackage, shapefile, FlatGeobuf, …), reprojected to a given CRS when the
file has another one; or a CSV file of ``x,y`` rows (a header naming the columns ``x``/``y``,
``lon``/``lat``, ``col``/``row`` or ``easting``/``northing`` is optional).
"""
from __future__ import annotations

import csv
import json
import os
import struct

import numpy as np

from ..errors import InputError

__all__ = ["VECTOR_DRIVERS", "vector_driver", "flatten", "write_paths", "read_points",
           "POINT_FILE_SUFFIXES"]

#: OGR drivers of the vector outputs, by extension (others are GeoJSON, written by anisonav).
VECTOR_DRIVERS = {".gpkg": "GPKG", ".fgb": "FlatGeobuf", ".shp": "ESRI Shapefile"}
#: The files a shapefile is made of (besides the ``.shp``).
SHAPEFILE_SIDECARS = (".shx", ".dbf", ".prj", ".cpg")
#: Extensions of files that :func:`read_points` reads (a point option naming such an existing
#: file reads its points).
POINT_FILE_SUFFIXES = (".csv", ".txt", ".geojson", ".json", ".gpkg", ".shp", ".fgb", ".kml",
                       ".gml", ".gpx", ".sqlite")

#: A fixed timestamp for GeoPackage's gpkg_contents and the DBF header: outputs are the same
#: bytes for the same inputs.
_FIXED_DATE = "2000-01-01T00:00:00Z"


def vector_driver(path) -> str | None:
    """The OGR driver an output path's extension chooses, or None (GeoJSON)."""
    if path is None or path == "-":
        return None
    return VECTOR_DRIVERS.get(os.path.splitext(os.fspath(path))[1].lower())


# -- out ---------------------------------------------------------------------------------------

def flatten(properties: dict, prefix: str = "") -> dict:
    """GeoJSON properties as flat columns (see the module docstring).

    Examples
    --------
    >>> flatten({"cost": 2.5, "units": {"road": {"length": 3.0}}, "start_xy": [1.0, 2.0],
    ...          "switchbacks": [{"saved": 1.5}]})
    {'cost': 2.5, 'units_road_length': 3.0, 'start_xy_0': 1.0, 'start_xy_1': 2.0, 'switchbacks': '[{"saved":1.5}]'}
    """
    out = {}
    for key, value in properties.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, f"{name}_"))
        elif isinstance(value, (list, tuple)) and all(
                isinstance(v, (int, float, str, bool)) or v is None for v in value):
            out.update({f"{name}_{i}": v for i, v in enumerate(value)})
        elif isinstance(value, (list, tuple)):
            out[name] = json.dumps(value, separators=(",", ":"), ensure_ascii=False)
        else:
            out[name] = value
    return out


def _linestring_wkb(coordinates) -> bytes:
    xy = np.asarray(coordinates, dtype="<f8").reshape(-1, 2)
    return struct.pack("<BII", 1, 2, len(xy)) + xy.tobytes()


def _columns(rows: list) -> tuple[list, list]:
    """``(names, arrays)`` of the union of the flattened rows' keys, in first-seen order; a
    number column is float64 (NaN where a row lacks it), the others text (empty)."""
    names = list(dict.fromkeys(k for row in rows for k in row))
    arrays = []
    for name in names:
        values = [row.get(name) for row in rows]
        present = [v for v in values if v is not None]
        if present and all(isinstance(v, bool) for v in present):
            arrays.append(np.array([int(bool(v)) if v is not None else 0 for v in values],
                                   dtype=np.int32))
        elif present and all(isinstance(v, int) and not isinstance(v, bool) for v in present) \
                and len(present) == len(values):
            arrays.append(np.array(values, dtype=np.int64))
        elif present and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                             for v in present):
            arrays.append(np.array([np.nan if v is None else float(v) for v in values]))
        else:
            arrays.append(np.array(["" if v is None else str(v) for v in values], dtype=object))
    return names, arrays


def write_paths(path, features: list, crs_wkt: str | None, driver: str) -> None:
    """Write GeoJSON LineString features (positions in the raster's CRS) as layer ``paths`` of
    a vector file, attributes flattened."""
    import pyogrio
    from pyogrio.raw import write

    rows = [flatten(f.get("properties") or {}) for f in features]
    names, arrays = _columns(rows)
    geometry = np.array([_linestring_wkb(f["geometry"]["coordinates"]) for f in features],
                        dtype=object)
    options = {}
    if driver == "GPKG":  # 1.2: what every GDAL ≥ 2.2 (QGIS, ogrinfo) reads without warning
        options["dataset_options"] = {"VERSION": "1.2"}
    if driver == "ESRI Shapefile":
        options["layer_options"] = {"DBF_DATE_LAST_UPDATE": _FIXED_DATE[:10],
                                    "ENCODING": "UTF-8"}
    before = pyogrio.get_gdal_config_option("OGR_CURRENT_DATE")
    pyogrio.set_gdal_config_options({"OGR_CURRENT_DATE": _FIXED_DATE})
    try:
        write(os.fspath(path), geometry, arrays, names, layer="paths", driver=driver,
              geometry_type="LineString", crs=crs_wkt, **options)
    finally:
        pyogrio.set_gdal_config_options({"OGR_CURRENT_DATE": before})


# -- in ----------------------------------------------------------------------------------------

def is_point_file(text) -> bool:
    """Whether a point option's value names a file of points (an existing file with one of
    :data:`POINT_FILE_SUFFIXES`), not ``X,Y``."""
    text = os.fspath(text)
    return os.path.splitext(text)[1].lower() in POINT_FILE_SUFFIXES and os.path.isfile(text)


def read_points(path, crs=None) -> list:
    """The points of a vector or CSV file, as ``[(x, y), ...]`` in file order.

    Parameters
    ----------
    path : str
    crs : rasterio.crs.CRS or str, optional
        Reproject a vector file's points from its own CRS to this one (a file without a CRS,
        and CSV files, are taken as they are).

    Raises
    ------
    InputError
        Unreadable file, geometries other than points, no point, unparsable CSV rows; one line
        naming the file (and the row or feature).

    Examples
    --------
    >>> import os, tempfile
    >>> name = os.path.join(tempfile.mkdtemp(), "p.csv")
    >>> _ = open(name, "w").write("x,y\\n1.5,2\\n3,4\\n")
    >>> read_points(name)
    [(1.5, 2.0), (3.0, 4.0)]
    """
    name = os.fspath(path)
    if not os.path.isfile(name):
        raise InputError(f"{name}: no such file (points)")
    if os.path.splitext(name)[1].lower() in (".csv", ".txt"):
        points = _csv_points(name)
    else:
        points = _vector_points(name, crs)
    if not points:
        raise InputError(f"{name}: holds no point")
    return points


_XY_HEADERS = (("x", "y"), ("lon", "lat"), ("longitude", "latitude"), ("col", "row"),
               ("easting", "northing"), ("east", "north"))


def _csv_points(name: str) -> list:
    try:
        with open(name, encoding="utf-8-sig", newline="") as fh:
            rows = [(i + 1, r) for i, r in enumerate(csv.reader(fh))
                    if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise InputError(f"{name}: cannot read the points: {err}") from None
    if not rows:
        return []
    columns = (0, 1)
    header = [c.strip().lower() for c in rows[0][1]]
    if not _numbers(rows[0][1][:2]):
        for x_name, y_name in _XY_HEADERS:
            if x_name in header and y_name in header:
                columns = (header.index(x_name), header.index(y_name))
                break
        else:
            if len(header) != 2:
                raise InputError(f"{name}:{rows[0][0]}: a header must name the columns x and y "
                                 f"(or lon/lat, col/row), got {', '.join(header)}")
        rows = rows[1:]
    points = []
    for line, row in rows:
        try:
            values = [row[columns[0]], row[columns[1]]]
        except IndexError:
            raise InputError(f"{name}:{line}: expected {max(columns) + 1} columns, got "
                             f"{len(row)}") from None
        xy = _numbers(values)
        if xy is None:
            raise InputError(f"{name}:{line}: expected two numbers, got {', '.join(values)}")
        points.append(xy)
    return points


def _numbers(values):
    import math

    try:
        x, y = (float(v) for v in values)
    except (TypeError, ValueError):
        return None
    return (x, y) if math.isfinite(x) and math.isfinite(y) else None


def _vector_points(name: str, crs) -> list:
    import pyogrio
    from pyogrio.errors import DataLayerError, DataSourceError

    try:
        meta, _, geometry, _ = pyogrio.raw.read(name, columns=[], force_2d=True)
    except (DataSourceError, DataLayerError, OSError) as err:
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise InputError(f"{name}: cannot read the points: {reason}") from None
    points = []
    for i, wkb in enumerate(geometry, start=1):
        if wkb is None:
            raise InputError(f"{name}: feature {i} has no geometry")
        points += _wkb_points(bytes(wkb), name, i)
    file_crs = meta.get("crs")
    if crs is not None and file_crs and points:
        points = _reprojected(points, file_crs, crs)
    return points


def _wkb_points(wkb: bytes, name: str, index: int) -> list:
    """``[(x, y)]`` of a 2-D Point or MultiPoint WKB."""
    order = "<" if wkb[0] == 1 else ">"
    kind = struct.unpack(order + "I", wkb[1:5])[0] % 1000
    if kind == 1:
        return [struct.unpack(order + "dd", wkb[5:21])]
    if kind == 4:
        count = struct.unpack(order + "I", wkb[5:9])[0]
        return [p for k in range(count) for p in _wkb_points(wkb[9 + 21 * k: 30 + 21 * k],
                                                              name, index)]
    kinds = {2: "a LineString", 3: "a Polygon", 5: "a MultiLineString", 6: "a MultiPolygon",
             7: "a GeometryCollection"}
    raise InputError(f"{name}: feature {index} is {kinds.get(kind, f'geometry type {kind}')}; "
                     "points are read from Point or MultiPoint features")


def _reprojected(points, src, dst) -> list:
    from rasterio.crs import CRS
    from rasterio.warp import transform

    src, dst = CRS.from_user_input(src), CRS.from_user_input(dst)
    if src == dst:
        return [(float(x), float(y)) for x, y in points]
    xs, ys = transform(src, dst, [p[0] for p in points], [p[1] for p in points])
    return [(float(x), float(y)) for x, y in zip(xs, ys)]
