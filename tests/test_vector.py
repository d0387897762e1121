"""Vector files: paths written as GeoPackage, FlatGeobuf and shapefile (read back with pyogrio and,
where installed, GDAL's ogrinfo), and start/goal points read from vector and CSV files."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyogrio
import pytest
from conftest import ORIGIN, write_raster
from rasterio.crs import CRS

from anisonav import InputError
from anisonav.io.points import read_points

CLI = [str(Path(sys.executable).with_name("anisonav"))]
OGRINFO = shutil.which("ogrinfo")
LEGEND = """
units:
  - {value: 1, name: meadow, anisotropy: isotropic, cost: 1}
  - {value: 2, name: ploughed field, anisotropy: weak, costs: [1, 3], azimuth: 30}
"""
START = (ORIGIN[0] + 15, ORIGIN[1] - 15)
GOALS = [(ORIGIN[0] + 285, ORIGIN[1] - 195), (ORIGIN[0] + 105, ORIGIN[1] - 235)]


def run(*args, cwd=None):
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True, cwd=cwd)


@pytest.fixture
def terrain(tmp_path):
    labels = np.ones((25, 30), np.uint8)
    labels[5:20, 10:20] = 2
    raster = write_raster(tmp_path / "map.tif", labels)
    legend = tmp_path / "legend.yaml"
    legend.write_text(LEGEND)
    return raster, legend


def xy(point):
    return "%r,%r" % point


def plan(tmp_path, raster, legend, output, *extra):
    args = ["plan", raster, "--legend", legend, "--start", xy(START)]
    for goal in GOALS:
        args += ["--goal", xy(goal)]
    return run(*args, "-o", output, *extra)


@pytest.mark.parametrize("ext, driver", [("gpkg", "GPKG"), ("fgb", "FlatGeobuf"),
                                         ("shp", "ESRI Shapefile")])
def test_paths_as_vector_files_read_back(tmp_path, terrain, ext, driver):
    raster, legend = terrain
    done = plan(tmp_path, raster, legend, tmp_path / "ref.geojson", "--projected")
    assert done.returncode == 0, done.stderr
    reference = json.loads((tmp_path / "ref.geojson").read_text())["features"]
    out = tmp_path / f"paths.{ext}"
    done = plan(tmp_path, raster, legend, out)
    assert done.returncode == 0, done.stderr
    info = pyogrio.read_info(out)
    assert info["driver"] == driver and info["features"] == 2
    assert info["geometry_type"] == "LineString"
    assert CRS.from_user_input(info["crs"]) == CRS.from_epsg(32632)
    meta, _, geometry, fields = pyogrio.raw.read(out)
    names = list(meta["fields"])
    for k, feature in enumerate(reference):
        wkb = bytes(geometry[k])
        n = int.from_bytes(wkb[5:9], "little")
        coords = np.frombuffer(wkb[9:9 + 16 * n], "<f8").reshape(-1, 2)
        np.testing.assert_array_equal(coords, feature["geometry"]["coordinates"])
        props = feature["properties"]
        assert fields[names.index("cost")][k] == props["cost"]
        assert fields[names.index("goal_index")][k] == props["goal_index"]
        # pairs named for what they hold, in every format
        for column, key, i in (("start_x", "start", 0), ("start_y", "start", 1),
                               ("goal_col", "goal_cell", 0), ("goal_row", "goal_cell", 1),
                               ("start_cx", "start_xy", 0), ("goal_cy", "goal_xy", 1)):
            assert fields[names.index(column)][k] == props[key][i], column
        if ext == "shp":  # the documented 10-character names, the units by number
            assert all(len(n) <= 10 for n in names)
            assert fields[names.index("ground_len")][k] == props["ground_length"]
            slots = {fields[names.index(n)][k]: n[:-5] for n in names if n.endswith("_name")}
            j = slots["meadow"]
            assert fields[names.index(f"{j}_len")][k] == props["units"]["meadow"]["length"]
            assert fields[names.index(f"{j}_cost")][k] == props["units"]["meadow"]["cost"]
        else:
            assert fields[names.index("units_meadow_length")][k] == \
                props["units"]["meadow"]["length"]
            for key, value in props.items():  # lists of mappings: JSON text
                if isinstance(value, list) and value and isinstance(value[0], dict):
                    assert json.loads(fields[names.index(key)][k]) == value
    expected = {f"paths.{ext}"} | ({f"paths.{s}" for s in ("shx", "dbf", "prj", "cpg")}
                                   if ext == "shp" else set())
    assert {p.name for p in tmp_path.iterdir()} == {"map.tif", "legend.yaml", "ref.geojson"} \
        | expected  # no temporary file left
    # the same inputs give the same bytes
    again = tmp_path / "again"
    again.mkdir()
    done = plan(tmp_path, raster, legend, again / out.name)
    assert done.returncode == 0, done.stderr
    for name in expected:
        assert (again / name).read_bytes() == (tmp_path / name).read_bytes(), name


@pytest.mark.skipif(OGRINFO is None, reason="GDAL's ogrinfo (gdal-bin) is not installed")
@pytest.mark.parametrize("ext", ["gpkg", "fgb", "shp"])
def test_ogrinfo_reads_the_vector_files(tmp_path, terrain, ext):
    raster, legend = terrain
    out = tmp_path / f"paths.{ext}"
    assert plan(tmp_path, raster, legend, out).returncode == 0
    done = subprocess.run([OGRINFO, "-ro", "-al", "-so", str(out)], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr
    assert "Feature Count: 2" in done.stdout
    assert "Line String" in done.stdout
    assert "32632" in done.stdout
    assert "Warning" not in done.stderr


def test_geojson_is_still_what_it_was(tmp_path, terrain):
    """-o x.geojson (or any other extension) writes the GeoJSON text, the same bytes as stdout."""
    raster, legend = terrain
    out = tmp_path / "paths.geojson"
    assert plan(tmp_path, raster, legend, out).returncode == 0
    done = run("plan", raster, "--legend", legend, "--start", xy(START), "--goal", xy(GOALS[0]),
               "--goal", xy(GOALS[1]))
    assert done.stdout.encode() == out.read_bytes()
    assert json.loads(done.stdout)["type"] == "FeatureCollection"


# -- points from files ---------------------------------------------------------------------------

def write_points(path, points, crs="EPSG:32632", driver=None):
    import struct

    wkb = np.array([struct.pack("<BIdd", 1, 1, x, y) for x, y in points], dtype=object)
    pyogrio.raw.write(str(path), wkb, [np.arange(len(points))], ["id"], geometry_type="Point",
                      crs=CRS.from_user_input(crs).to_wkt() if crs else None, driver=driver)
    return path


def test_goals_and_start_from_files(tmp_path, terrain):
    raster, legend = terrain
    reference = tmp_path / "ref.geojson"
    assert plan(tmp_path, raster, legend, reference).returncode == 0
    # goals as WGS84 GeoJSON points (reprojected to the raster's CRS), the start from a GeoPackage
    from rasterio.warp import transform

    lons, lats = transform("EPSG:32632", "EPSG:4326", [g[0] for g in GOALS],
                           [g[1] for g in GOALS])
    goals = write_points(tmp_path / "goals.geojson", list(zip(lons, lats)), crs="EPSG:4326")
    start = write_points(tmp_path / "start.gpkg", [START])
    out = tmp_path / "files.geojson"
    done = run("plan", raster, "--legend", legend, "--start", start, "--goal", goals, "-o", out)
    assert done.returncode == 0, done.stderr
    ours = json.loads(out.read_text())["features"]
    theirs = json.loads(reference.read_text())["features"]
    assert [f["geometry"] for f in ours] == [f["geometry"] for f in theirs]
    assert [f["properties"]["cost"] for f in ours] == [f["properties"]["cost"] for f in theirs]
    # goals from a CSV file, in the mode of the command line (pixel COL,ROW here)
    csv = tmp_path / "goals.csv"
    csv.write_text("col,row,name\n28,19,a\n10,23,b\n")
    done = run("plan", raster, "--legend", legend, "--pixel", "--start", "1,1", "--goal", csv,
               "-o", tmp_path / "csv.geojson")
    assert done.returncode == 0, done.stderr
    assert [f["geometry"] for f in json.loads((tmp_path / "csv.geojson").read_text())[
        "features"]] == [f["geometry"] for f in theirs]


def test_several_starts_in_a_file_are_several_starts(tmp_path, terrain):
    """A --start file of several points is a multi-source search: the same paths as --start
    given once per point, in the file's order (each goal's from its nearest start)."""
    raster, legend = terrain
    starts = write_points(tmp_path / "starts.gpkg", [START, GOALS[0]])
    done = run("plan", raster, "--legend", legend, "--start", starts, "--goal", xy(GOALS[1]),
               "-o", tmp_path / "p.geojson")
    assert done.returncode == 0, done.stderr
    given = run("plan", raster, "--legend", legend, "--start", xy(START), "--start",
                xy(GOALS[0]), "--goal", xy(GOALS[1]), "-o", tmp_path / "q.geojson")
    assert given.returncode == 0, given.stderr
    ours = json.loads((tmp_path / "p.geojson").read_text())["features"]
    theirs = json.loads((tmp_path / "q.geojson").read_text())["features"]
    assert ours == theirs and "start_index" in ours[0]["properties"]


def test_read_points(tmp_path):
    def xy(path, **kw):
        return [p.xy for p in read_points(path, **kw)]

    csv = tmp_path / "p.csv"
    csv.write_text("# a comment\n1,2\n3.5,-4\n")
    assert xy(csv) == [(1.0, 2.0), (3.5, -4.0)]
    assert [p.mode for p in read_points(csv)] == [None, None]  # read like the command line
    assert [p.where for p in read_points(csv)] == [f"{csv}:2", f"{csv}:3"]
    csv.write_text("lat,lon\n45,7\n")
    (point,) = read_points(csv)
    assert point.xy == (7.0, 45.0) and point.mode == "lonlat"  # WGS84 whatever the flags
    csv.write_text("x,y\n1,two\n")
    with pytest.raises(InputError, match=r"p\.csv:2: 'two' is not a number"):
        read_points(csv)
    csv.write_text("a,b,c\n1,2,3\n")
    with pytest.raises(InputError, match="p.csv:1: no coordinate columns .*a header must name "
                                         "the columns x and y"):
        read_points(csv)
    assert xy(write_points(tmp_path / "p.shp", [(1, 2), (3, 4)])) == [(1, 2), (3, 4)]
    lonlat = write_points(tmp_path / "ll.geojson", [(9.0, 45.0)], crs="EPSG:4326")
    (x, y), = xy(lonlat, crs="EPSG:32632")
    from pyproj import Transformer  # an independent projection library as the oracle

    expected = Transformer.from_crs("EPSG:4326", "EPSG:32632", always_xy=True).transform(9, 45)
    np.testing.assert_allclose((x, y), expected, rtol=0, atol=1e-6)
    line = tmp_path / "line.geojson"
    line.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": {
            "type": "LineString", "coordinates": [[0, 0], [1, 1]]}}]}))
    with pytest.raises(InputError, match="feature 1 is a LineString; points are read from Point"):
        read_points(line)
    with pytest.raises(InputError, match="no such file"):
        read_points(tmp_path / "missing.csv")


def test_a_point_file_is_an_input_and_a_missing_one_is_named(tmp_path, terrain):
    raster, legend = terrain
    goals = tmp_path / "goals.csv"
    goals.write_text("%r,%r\n" % GOALS[0])
    done = run("plan", raster, "--legend", legend, "--start", xy(START), "--goal", goals,
               "-o", goals)
    assert done.returncode == 2
    assert f"-o {goals} is the same file as --goal {goals}" in done.stderr
    assert goals.read_text() == "%r,%r\n" % GOALS[0]
    done = run("plan", raster, "--legend", legend, "--start", xy(START), "--goal",
               tmp_path / "typo.csv")
    assert done.returncode == 2
    assert "--goal" in done.stderr and "typo.csv: no such file (a file of points)" in done.stderr
