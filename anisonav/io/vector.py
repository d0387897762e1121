"""Vector files through pyogrio (GDAL's OGR): paths out as GeoPackage, FlatGeobuf or shapefile
(points are read from files by :mod:`anisonav.io.points`).

**Out** (``anisonav plan -o FILE``): the format follows the extension, ``.gpkg`` (GeoPackage),
``.fgb`` (FlatGeobuf) or ``.shp`` (ESRI shapefile, with its ``.shx``, ``.dbf``, ``.prj`` and
``.cpg``); anything else is GeoJSON, written by :mod:`anisonav.io.geojson` as before.  One
LineString feature per goal in layer ``paths``, positions in the raster's CRS (the vector file
carries it), attributes the GeoJSON properties **flattened**: nested mappings joined with ``_``
(``units`` → ``units_road_length``, ``units_road_cost``), pairs of numbers named for what they
hold (``start`` → ``start_x``, ``start_y``, as given; ``start_cell`` → ``start_col``,
``start_row``; ``start_xy`` → ``start_cx``, ``start_cy``, the cell centre in the raster's CRS;
the same for ``goal``), other lists of numbers one column per item (``name_0``, ``name_1``),
lists of mappings as JSON text (``switchbacks``).  Shapefiles hold at most 10 characters per
column name: there the names are those of :data:`SHAPEFILE_NAMES` and the units become
``u0_name``, ``u0_len``, ``u0_cost``, ``u1_…`` (in the order the features first name them);
the other formats keep the full names.  Files are the same bytes for the same inputs: GeoPackage's
timestamp and the shapefile's DBF date are fixed.

"""
from __future__ import annotations

import json
import os
import struct

import numpy as np

__all__ = ["VECTOR_DRIVERS", "vector_driver", "flatten", "write_paths", "SHAPEFILE_NAMES",
           "shapefile_rows"]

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

#: The column names of a pair of numbers, by the property's name (others: ``_0``, ``_1``).
PAIR_NAMES = {"start": ("start_x", "start_y"), "goal": ("goal_x", "goal_y"),
              "start_cell": ("start_col", "start_row"), "goal_cell": ("goal_col", "goal_row"),
              "start_xy": ("start_cx", "start_cy"), "goal_xy": ("goal_cx", "goal_cy"),
              "start_given_cell": ("start_gcol", "start_grow"),
              "goal_given_cell": ("goal_gcol", "goal_grow")}

#: Shapefile column names (at most 10 characters) of the flattened properties longer than
#: that; the per-unit columns are ``u<k>_name``, ``u<k>_len``, ``u<k>_cost``.
SHAPEFILE_NAMES = {"ground_length": "ground_len", "length_unit": "len_unit",
                   "start_index": "start_idx", "neighbourhood": "neighbours",
                   "raster_crs": "raster_crs", "clamped_gain": "clamp_gain",
                   "elevation_cost": "elev_cost", "switchbacks": "switchback",
                   "start_snap_distance": "start_snap", "goal_snap_distance": "goal_snap"}

def flatten(properties: dict, prefix: str = "") -> dict:
    """GeoJSON properties as flat columns (see the module docstring).

    Examples
    --------
    >>> flatten({"cost": 2.5, "units": {"road": {"length": 3.0}}, "start_xy": [1.0, 2.0],
    ...          "switchbacks": [{"saved": 1.5}], "goal_cell": [4, 5], "bbox": [1, 2, 3]})
    {'cost': 2.5, 'units_road_length': 3.0, 'start_cx': 1.0, 'start_cy': 2.0, 'switchbacks': '[{"saved":1.5}]', 'goal_col': 4, 'goal_row': 5, 'bbox_0': 1, 'bbox_1': 2, 'bbox_2': 3}
    """
    out = {}
    for key, value in properties.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, f"{name}_"))
        elif isinstance(value, (list, tuple)) and all(
                isinstance(v, (int, float, str, bool)) or v is None for v in value):
            names = PAIR_NAMES.get(name) if len(value) == 2 else None
            out.update(dict(zip(names, value)) if names else
                       {f"{name}_{i}": v for i, v in enumerate(value)})
        elif isinstance(value, (list, tuple)):
            out[name] = json.dumps(value, separators=(",", ":"), ensure_ascii=False)
        else:
            out[name] = value
    return out


def shapefile_rows(properties: list) -> list:
    """Flattened rows with shapefile column names (see the module docstring).

    Examples
    --------
    >>> shapefile_rows([{"ground_length": 2.0, "units": {"lowland": {"length": 1.0, "cost": 3.0},
    ...                  "road": {"length": 1.0, "cost": 2.0}}}])
    [{'ground_len': 2.0, 'u0_name': 'lowland', 'u0_len': 1.0, 'u0_cost': 3.0, 'u1_name': 'road', 'u1_len': 1.0, 'u1_cost': 2.0}]
    """
    names = list(dict.fromkeys(str(n) for p in properties
                               for n in (p.get("units") if isinstance(p.get("units"), dict)
                                         else ())))
    rows = []
    for props in properties:
        units = props.get("units") if isinstance(props.get("units"), dict) else None
        flat = flatten({k: v for k, v in props.items() if not (k == "units" and units is not None)})
        row = {SHAPEFILE_NAMES.get(k, k): v for k, v in flat.items()}
        for k, name in enumerate(names):
            share = (units or {}).get(name)
            row[f"u{k}_name"] = name
            row[f"u{k}_len"] = share["length"] if share else 0.0
            row[f"u{k}_cost"] = share["cost"] if share else 0.0
        rows.append(row)
    return rows


def _linestring_wkb(coordinates) -> bytes:
    """A LineString's WKB (ISO LineString Z, type 1002, when positions have a height)."""
    dims = 3 if coordinates and len(coordinates[0]) == 3 else 2
    xy = np.asarray(coordinates, dtype="<f8").reshape(-1, dims)
    return struct.pack("<BII", 1, 2 if dims == 2 else 1002, len(xy)) + xy.tobytes()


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

    properties = [f.get("properties") or {} for f in features]
    rows = (shapefile_rows(properties) if driver == "ESRI Shapefile"
            else [flatten(p) for p in properties])
    names, arrays = _columns(rows)
    geometry = np.array([_linestring_wkb(f["geometry"]["coordinates"]) for f in features],
                        dtype=object)
    options = {}
    if driver == "GPKG":  # 1.2: what every GDAL ≥ 2.2 (QGIS, ogrinfo) reads without warning
        options["dataset_options"] = {"VERSION": "1.2"}
    if driver == "ESRI Shapefile":
        options["layer_options"] = {"DBF_DATE_LAST_UPDATE": _FIXED_DATE[:10],
                                    "ENCODING": "UTF-8"}
    has_z = any(f["geometry"]["coordinates"] and len(f["geometry"]["coordinates"][0]) == 3
                for f in features)
    before = pyogrio.get_gdal_config_option("OGR_CURRENT_DATE")
    pyogrio.set_gdal_config_options({"OGR_CURRENT_DATE": _FIXED_DATE})
    try:
        write(os.fspath(path), geometry, arrays, names, layer="paths", driver=driver,
              geometry_type="LineString Z" if has_z else "LineString", crs=crs_wkt, **options)
    finally:
        pyogrio.set_gdal_config_options({"OGR_CURRENT_DATE": before})
