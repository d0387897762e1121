"""Geo I/O: label rasters, atomic outputs, points (map ↔ pixel ↔ lon/lat) and GeoJSON."""
from __future__ import annotations

import json
import math
import os
import warnings

import numpy as np
import pytest
import rasterio
from affine import Affine
from conftest import ORIGIN, UTM, write_raster  # noqa: F401 - shared helpers
from rasterio.transform import from_origin

from anisonav.errors import InputError
from anisonav.io.atomic import atomic_output, write_text_atomic
from anisonav.io.coords import (
    cell_centre,
    cell_centres,
    cell_of_map,
    lonlat_to_map,
    map_to_lonlat,
    parse_xy,
    resolve_point,
)
from anisonav.io.geojson import dumps, feature_collection, loop_feature, path_feature, positions
from anisonav.io.raster import LabelRaster, read_labels, write_geotiff


def labels_3x4():
    return np.array([[1, 1, 2, 2], [1, 3, 3, 2], [1, 1, 2, 9]], dtype=np.uint8)


# -- read_labels --------------------------------------------------------------------------------

def test_read_geotiff(tmp_path):
    path = write_raster(tmp_path / "m.tif", labels_3x4(), nodata=9)
    r = read_labels(path)
    assert isinstance(r, LabelRaster)
    assert r.shape == (3, 4) and r.width == 4 and r.height == 3
    assert r.labels.dtype == np.uint8 and r.labels.tolist() == labels_3x4().tolist()
    assert r.crs.to_epsg() == 32632
    assert r.transform == from_origin(*ORIGIN, 10, 10)
    assert r.nodata == 9 and r.nodata_mask.sum() == 1
    assert r.georeferenced and r.path == path
    assert "EPSG:32632" in r.describe()


def test_read_png_is_north_up_unit_pixels(tmp_path):
    import imageio.v3 as iio

    path = tmp_path / "m.png"
    iio.imwrite(path, labels_3x4())
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no NotGeoreferencedWarning leaks out
        r = read_labels(path)
    assert not r.georeferenced and r.crs is None
    assert r.transform == Affine(1, 0, 0, 0, -1, 3)
    # north-up: the top row is the northernmost, y grows up the image
    assert cell_centre(r.transform, 0, 0) == (0.5, 2.5)
    assert cell_centre(r.transform, 2, 3) == (3.5, 0.5)
    assert r.labels.tolist() == labels_3x4().tolist()


def test_read_float_labels_with_nan_nodata(tmp_path):
    a = labels_3x4().astype("float32")
    a[0, 0] = np.nan
    r = read_labels(write_raster(tmp_path / "f.tif", a, nodata=float("nan")))
    assert np.issubdtype(r.labels.dtype, np.integer)
    assert r.nodata is not None and r.labels[0, 0] == r.nodata
    assert r.nodata not in set(labels_3x4().ravel().tolist()[1:])
    assert r.nodata_mask.sum() == 1


def test_read_float_labels_must_be_whole(tmp_path):
    a = labels_3x4().astype("float32") + 0.5
    with pytest.raises(InputError, match=r"f\.tif: labels must be whole numbers"):
        read_labels(write_raster(tmp_path / "f.tif", a))


def test_rotated_non_square_transform_kept(tmp_path):
    t = Affine.translation(*ORIGIN) @ Affine.rotation(30) @ Affine.scale(10, -5)
    r = read_labels(write_raster(tmp_path / "r.tif", labels_3x4(), transform=t))
    assert r.transform.almost_equals(t)
    x, y = cell_centre(r.transform, 1, 2)
    assert cell_of_map(r.transform, x, y) == (1, 2)


@pytest.mark.parametrize("make, message", [
    (lambda d: d / "missing.tif", r"missing\.tif: no such file"),
    (lambda d: d, r"is a directory"),
])
def test_read_missing(tmp_path, make, message):
    with pytest.raises(InputError, match=message):
        read_labels(make(tmp_path))


def test_read_garbage_and_text(tmp_path):
    garbage = tmp_path / "garbage.tif"
    garbage.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(InputError, match=r"garbage\.tif: not a raster GDAL can read") as info:
        read_labels(garbage)
    assert "\n" not in str(info.value)
    text = tmp_path / "legend.yaml"
    text.write_text("units: []\n")
    with pytest.raises(InputError, match=r"legend\.yaml: not a raster"):
        read_labels(text)


def test_read_multiband_rejected(tmp_path):
    path = write_raster(tmp_path / "rgb.tif", labels_3x4(), count=3)
    with pytest.raises(InputError, match=r"rgb\.tif: has 3 bands; a label raster has exactly one"):
        read_labels(path)


# -- write_geotiff / atomic ---------------------------------------------------------------------

def test_write_geotiff_same_grid(tmp_path):
    like = read_labels(write_raster(tmp_path / "m.tif", labels_3x4(), nodata=9))
    out = tmp_path / "o.tif"
    a = np.arange(12, dtype=float).reshape(3, 4)
    write_geotiff(out, [a, -a], ["one", "two"], like=like, dtype="float64", nodata=math.nan)
    with rasterio.open(out) as src:
        assert src.count == 2 and src.descriptions == ("one", "two")
        assert src.crs == like.crs and src.transform == like.transform
        assert src.dtypes == ("float64", "float64") and math.isnan(src.nodata)
        assert np.array_equal(src.read(2), -a)
    assert sorted(os.listdir(tmp_path)) == ["m.tif", "o.tif"]


def test_write_geotiff_ungeoreferenced_keeps_north_up_frame(tmp_path):
    import imageio.v3 as iio

    iio.imwrite(tmp_path / "m.png", labels_3x4())
    like = read_labels(tmp_path / "m.png")
    write_geotiff(tmp_path / "o.tif", [labels_3x4()], ["x"], like=like, dtype="uint8")
    back = read_labels(tmp_path / "o.tif")
    assert back.transform == like.transform and back.crs is None


def test_atomic_output_success_and_failure(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_output(target) as tmp:
            tmp.write_text("partial")
            raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["out.txt"]
    write_text_atomic(target, "new")
    assert target.read_text() == "new" and os.listdir(tmp_path) == ["out.txt"]


def test_atomic_output_missing_directory(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        with atomic_output(tmp_path / "nope" / "x.txt"):
            pass


def test_atomic_output_nothing_written(tmp_path):
    with pytest.raises(RuntimeError, match="nothing was written"):
        with atomic_output(tmp_path / "x.txt"):
            pass
    assert os.listdir(tmp_path) == []


# -- points ---------------------------------------------------------------------------------

def test_parse_xy():
    assert parse_xy("1,2") == (1.0, 2.0)
    assert parse_xy(" -1.5 , 2e3 ") == (-1.5, 2000.0)
    for bad in ("1", "1,2,3", "a,b", "1;2", "", "nan,1", "inf,2"):
        with pytest.raises(InputError, match="--goal"):
            parse_xy(bad, "--goal")


@pytest.fixture()
def utm_raster(tmp_path):
    return read_labels(write_raster(tmp_path / "m.tif", labels_3x4()))


def test_map_pixel_agreement(utm_raster):
    r = utm_raster
    for row in range(3):
        for col in range(4):
            x, y = cell_centre(r.transform, row, col)
            assert (x, y) == (ORIGIN[0] + 10 * col + 5, ORIGIN[1] - 10 * row - 5)
            assert cell_of_map(r.transform, x, y) == (row, col)
            # any point inside the cell belongs to it; corners belong to the cell they start
            assert cell_of_map(r.transform, x - 4.99, y + 4.99) == (row, col)
            assert cell_of_map(r.transform, x - 5, y + 5) == (row, col)
    assert np.array_equal(cell_centres(r.transform, [(0, 0), (2, 3)]),
                          [[500005, 4999995], [500035, 4999975]])


def test_resolve_point_modes_agree(utm_raster):
    r = utm_raster
    p = resolve_point(r, "2,1", "pixel", "--start")
    assert p.cell == (1, 2) and p.pixel == (2, 1) and p.xy == (500025.0, 4999985.0)
    m = resolve_point(r, "500021,4999981", "map", "--start")
    assert m.cell == p.cell and m.xy == p.xy
    lon, lat = map_to_lonlat(r.crs, [500021.0], [4999981.0])
    assert 8.99 < lon[0] < 9.01 and 45.0 < lat[0] < 45.2  # UTM 32N, central meridian 9°E
    ll = resolve_point(r, f"{float(lon[0])!r},{float(lat[0])!r}", "lonlat", "--start")
    assert ll.cell == p.cell
    x, y = lonlat_to_map(r.crs, lon, lat)
    assert abs(x[0] - 500021.0) < 1e-6 and abs(y[0] - 4999981.0) < 1e-6
    assert "--start 2,1 (pixel COL,ROW)" == p.label


def test_resolve_point_errors(utm_raster, tmp_path):
    r = utm_raster
    with pytest.raises(InputError, match=r"--goal 4,0 \(pixel COL,ROW\) is outside the raster.*"
                                         r"4 columns × 3 rows"):
        resolve_point(r, "4,0", "pixel", "--goal")
    with pytest.raises(InputError, match=r"--goal 0,-1 \(pixel"):
        resolve_point(r, "0,-1", "pixel", "--goal")
    with pytest.raises(InputError, match="whole numbers"):
        resolve_point(r, "0.5,1", "pixel", "--goal")
    with pytest.raises(InputError, match=r"--start 499999,4999995 \(map\) is outside"):
        resolve_point(r, "499999,4999995", "map", "--start")
    with pytest.raises(InputError, match="longitude must be in"):
        resolve_point(r, "200,45", "lonlat", "--start")
    with pytest.raises(InputError, match="outside"):
        resolve_point(r, "10,45", "lonlat", "--start")
    import imageio.v3 as iio

    iio.imwrite(tmp_path / "p.png", labels_3x4())
    png = read_labels(tmp_path / "p.png")
    with pytest.raises(InputError, match="has no CRS"):
        resolve_point(png, "9,45", "lonlat", "--start")
    assert resolve_point(png, "3.2,0.7", "map", "--goal").cell == (2, 3)


def test_geographic_raster_points(tmp_path):
    t = from_origin(9.0, 45.01, 0.001, 0.001)
    r = read_labels(write_raster(tmp_path / "g.tif", labels_3x4(), crs="EPSG:4326", transform=t))
    p = resolve_point(r, "9.0025,45.0085", "lonlat", "--start")
    assert p.cell == (1, 2)
    assert resolve_point(r, "9.0025,45.0085", "map", "--start").cell == (1, 2)
    lon, lat = map_to_lonlat(r.crs, [p.xy[0]], [p.xy[1]])
    assert abs(lon[0] - 9.0025) < 1e-12 and abs(lat[0] - 45.0085) < 1e-12


# -- GeoJSON --------------------------------------------------------------------------------

class FakePath:
    def __init__(self, cells, xy, cost=3.5, length=20.0):
        self.cells = np.asarray(cells)
        self.xy = np.asarray(xy, dtype=float)
        self.cost = cost
        self.length = length
        self.clamped_gain = 0.0

        class Share:
            def __init__(self, length, cost):
                self.length, self.cost = length, cost

        self.per_unit = {"road": Share(length, cost)}


def assert_rfc7946(doc, geographic=True):
    """The RFC 7946 rules a consumer relies on."""
    assert doc["type"] == "FeatureCollection"
    assert "crs" not in doc
    for f in doc["features"]:
        assert f["type"] == "Feature" and "crs" not in f and isinstance(f["properties"], dict)
        g = f["geometry"]
        assert "crs" not in g
        assert g["type"] == "LineString" and len(g["coordinates"]) >= 2
        for pos in g["coordinates"]:
            assert len(pos) == 2 and all(isinstance(v, float) and math.isfinite(v) for v in pos)
            if geographic:
                assert -180 <= pos[0] <= 180 and -90 <= pos[1] <= 90


def test_path_feature_wgs84_and_projected(utm_raster):
    r = utm_raster
    start = resolve_point(r, "0,0", "pixel", "--start")
    goal = resolve_point(r, "3,2", "pixel", "--goal")
    cells = [(0, 0), (1, 1), (2, 3)]
    path = FakePath(cells, cell_centres(r.transform, cells))
    f = path_feature(path, r, start, goal, neighbourhood=16, edge_cost="origin", gains="clamp",
                     method="dijkstra")
    doc = feature_collection([f])
    assert_rfc7946(doc)
    props = f["properties"]
    assert list(props) == [
        "goal_index", "cost", "length", "ground_length", "length_unit", "start", "start_mode",
        "start_cell",
        "start_xy", "goal", "goal_mode", "goal_cell", "goal_xy", "neighbourhood", "edge_cost",
        "gains", "method", "raster_crs", "clamped_gain", "elevation_cost", "units", "relax",
        "refine", "graph_cost", "switchbacks"]
    assert props["cost"] == 3.5 and props["length"] == 20.0 and props["length_unit"] == "metre"
    assert props["start_cell"] == [0, 0] and props["goal_cell"] == [3, 2]
    assert props["goal_xy"] == [500035.0, 4999975.0] and props["raster_crs"] == "EPSG:32632"
    assert props["units"] == {"road": {"length": 20.0, "cost": 3.5}}
    assert props["graph_cost"] == 3.5 and props["switchbacks"] == [] and not props["refine"]
    assert "elapsed" not in props
    lon, lat = map_to_lonlat(r.crs, path.xy[:, 0], path.xy[:, 1])
    assert f["geometry"]["coordinates"] == [[a, b] for a, b in zip(lon.tolist(), lat.tolist())]
    fp = path_feature(path, r, start, goal, projected=True, elapsed=0.25)
    assert fp["geometry"]["coordinates"][0] == [500005.0, 4999995.0]
    assert fp["properties"]["elapsed"] == 0.25


def test_start_equals_goal_repeats_the_point(utm_raster):
    r = utm_raster
    p = resolve_point(r, "1,1", "pixel", "--start")
    path = FakePath([(1, 1)], [p.xy], cost=0.0, length=0.0)
    f = path_feature(path, r, p, p)
    assert len(f["geometry"]["coordinates"]) == 2
    assert f["geometry"]["coordinates"][0] == f["geometry"]["coordinates"][1]


def test_precision_rounds_coordinates(utm_raster):
    r = utm_raster
    xy = cell_centres(r.transform, [(0, 0), (2, 3)])
    pos = positions(r, xy, precision=5)
    for lon, lat in pos:
        assert round(lon, 5) == lon and round(lat, 5) == lat
    assert positions(r, xy, projected=True, precision=0) == [[500005.0, 4999995.0],
                                                             [500035.0, 4999975.0]]


def test_ungeoreferenced_positions_are_own_xy(tmp_path):
    import imageio.v3 as iio

    iio.imwrite(tmp_path / "p.png", labels_3x4())
    r = read_labels(tmp_path / "p.png")
    assert positions(r, [[0.5, 2.5]]) == [[0.5, 2.5]]


def test_loop_feature_closed(utm_raster):
    r = utm_raster
    f = loop_feature(r, [(0, 0), (0, 1), (1, 1)], -2.5, ["a", "b"])
    coords = f["geometry"]["coordinates"]
    assert coords[0] == coords[-1] and len(coords) == 4
    assert f["properties"]["cost"] == -2.5 and f["properties"]["units"] == ["a", "b"]
    assert f["properties"]["cells"] == [[0, 0], [1, 0], [1, 1]]
    assert_rfc7946(feature_collection([f]))


def test_dumps_deterministic_and_strict():
    obj = {"b": 1, "a": [0.1, 2.0]}
    assert dumps(obj) == '{"b":1,"a":[0.1,2.0]}'
    assert json.loads(dumps(obj, indent=2)) == obj
    with pytest.raises(ValueError):
        dumps({"x": float("nan")})
