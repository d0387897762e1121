"""Vector files through pyogrio (GDAL's OGR): paths out as GeoPackage, FlatGeobuf or shapefile
(points are read from files by :mod:`anisonav.io.points`).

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

"""
from __future__ import annotations

import json
import os
import struct

import numpy as np

__all__ = ["VECTOR_DRIVERS", "vector_driver", "flatten", "write_paths"]

#: OGR drivers of the vector outputs, by extension (others are GeoJSON, written by anisonav).
VECTOR_DRIVERS = {".gpkg": "GPKG", ".fgb": "FlatGeobuf", ".shp": "ESRI Shapefile"}
#: The files a shapefile is made of (besides the ``.shp``).
SHAPEFILE_SIDECARS = (".shx", ".dbf", ".prj", ".cpg")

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
