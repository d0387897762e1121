"""One reader of point files (anisonav/io/points.py) for --start FILE, --goal FILE, --starts FILE
and the batch ``starts`` column: the same points written in every format read back alike (pyproj
as the independent oracle of reprojections), and malformed files refused in one line naming the
option, the file and the line or feature (exit 2, nothing written)."""
from __future__ import annotations

import json
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyogrio
import pytest
from conftest import ORIGIN, write_raster
from pyproj import Transformer
from rasterio.crs import CRS

from anisonav import InputError
from anisonav.io.points import read_points

CLI = [str(Path(sys.executable).with_name("anisonav"))]
UTM = "EPSG:32632"
#: Map coordinates of three cell centres of conftest's 10 m UTM raster.
XY = [(ORIGIN[0] + 15.0, ORIGIN[1] - 25.0), (ORIGIN[0] + 255.0, ORIGIN[1] - 175.0),
      (ORIGIN[0] + 105.0, ORIGIN[1] - 225.0)]
LEGEND = "units: [{value: 1, name: meadow, anisotropy: isotropic, cost: 1}]\n"


def run(*args, cwd=None):
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True, cwd=cwd)


def lonlat(points):
    to = Transformer.from_crs(UTM, "EPSG:4326", always_xy=True)
    return [to.transform(x, y) for x, y in points]


def write_vector(path, points, crs, driver):
    wkb = np.array([struct.pack("<BIdd", 1, 1, x, y) for x, y in points], dtype=object)
    # FlatGeobuf's spatial index would store the features in another order than written
    options = {"layer_options": {"SPATIAL_INDEX": "NO"}} if driver == "FlatGeobuf" else {}
    pyogrio.raw.write(str(path), wkb, [np.arange(len(points))], ["id"], geometry_type="Point",
                      crs=CRS.from_user_input(crs).to_wkt() if crs else None, driver=driver,
                      **options)
    return path


def geojson(path, points, crs_name=None, multi=False):
    geometries = ([{"type": "MultiPoint", "coordinates": [list(p) for p in points]}] if multi
                  else [{"type": "Point", "coordinates": list(p)} for p in points])
    data = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {}, "geometry": g} for g in geometries]}
    if crs_name is not None:
        data["crs"] = {"type": "name", "properties": {"name": crs_name}}
    path.write_text(json.dumps(data))
    return path


def every_format(tmp_path):
    """``{name: (path, crs_wanted)}``: XY in each format the reader takes."""
    ll = lonlat(XY)
    files = {
        "csv x,y": tmp_path / "a.csv", "csv no header": tmp_path / "b.txt",
        "csv ; easting": tmp_path / "c.csv", "csv lon,lat": tmp_path / "d.csv",
    }
    files["csv x,y"].write_text("# starts\nname,x,y\n" + "".join(
        f"p{i},{x!r},{y!r}\n" for i, (x, y) in enumerate(XY)))
    files["csv no header"].write_text("".join(f"{x!r},{y!r}\n" for x, y in XY))
    files["csv ; easting"].write_text("Easting;Northing\n" + "".join(
        f"{x!r};{y!r}\n" for x, y in XY))
    files["csv lon,lat"].write_text("lat,lon\n" + "".join(f"{b!r},{a!r}\n" for a, b in ll))
    files["geojson wgs84"] = geojson(tmp_path / "e.geojson", ll)
    files["geojson multipoint"] = geojson(tmp_path / "f.json", ll, multi=True)
    files["geojson crs member"] = geojson(tmp_path / "g.geojson", XY, "EPSG:32632")
    files["geojson raster crs"] = geojson(tmp_path / "h.geojson", XY, "raster")
    files["gpkg"] = write_vector(tmp_path / "i.gpkg", XY, UTM, "GPKG")
    files["shp wgs84"] = write_vector(tmp_path / "j.shp", ll, "EPSG:4326", "ESRI Shapefile")
    files["fgb"] = write_vector(tmp_path / "k.fgb", XY, UTM, "FlatGeobuf")
    return files


def test_every_format_reads_the_same_points(tmp_path):
    to_utm = Transformer.from_crs("EPSG:4326", UTM, always_xy=True)
    for name, path in every_format(tmp_path).items():
        points = read_points(path, crs=UTM)
        assert len(points) == 3, name
        for point, (x, y) in zip(points, XY):
            if point.mode == "lonlat":  # CSV lon/lat columns: the command line projects them
                got = to_utm.transform(point.x, point.y)
            else:
                assert point.mode in (None, "map"), name
                got = point.xy
            np.testing.assert_allclose(got, (x, y), rtol=0, atol=1e-6, err_msg=name)
        if "csv" in name:
            assert points[0].where.startswith(f"{path}:"), name
        else:
            assert points[0].where == f"{path}: feature 1", name


def test_every_format_plans_alike_from_the_command_line(tmp_path):
    raster = write_raster(tmp_path / "map.tif", np.ones((30, 40), np.uint8))
    legend = tmp_path / "legend.yaml"
    legend.write_text(LEGEND)
    goal = "%r,%r" % (ORIGIN[0] + 355.0, ORIGIN[1] - 15.0)
    reference = run("plan", raster, "-l", legend, "-n", "8", *sum(
        (["--start", "%r,%r" % p] for p in XY), []), "--goal", goal, "-o", tmp_path / "ref.json")
    assert reference.returncode == 0, reference.stderr
    expected = json.loads((tmp_path / "ref.json").read_text())["features"]
    for option in ("--start", "--starts"):
        for name, path in every_format(tmp_path).items():
            out = tmp_path / "out.json"
            done = run("plan", raster, "-l", legend, "-n", "8", option, path, "--goal", goal,
                       "-o", out)
            assert done.returncode == 0, (option, name, done.stderr)
            got = json.loads(out.read_text())["features"]
            assert [f["geometry"] for f in got] == [f["geometry"] for f in expected], name
            assert got[0]["properties"]["start_index"] == expected[0]["properties"][
                "start_index"], name


@pytest.mark.parametrize("name, content, message", [
    ("s.csv", "x,y\n1,2\n3,seventy\n", "--starts s.csv:3: 'seventy' is not a number"),
    ("s.csv", "name,a,b\nx,1,2\n", "--starts s.csv:1: no coordinate columns in the header "
                                   "(name, a, b)"),
    ("s.csv", "x,y\n", "--starts s.csv: no points in the file"),
    ("s.csv", "x,y,z\n1\n", "--starts s.csv:2: expected 2 columns or more, got 1"),
    ("s.geojson", '{"type": "FeatureCollection", "features": [\n', "--starts s.geojson:2: not "
                                                                    "valid JSON"),
    ("s.geojson", json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [1, 2]}},
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": []}}]}),
     "--starts s.geojson: feature 2 is a Polygon; points are read from Point or MultiPoint"),
    ("s.geojson", json.dumps({"type": "Feature", "geometry": None}),
     "--starts s.geojson: feature 1 has no geometry"),
])
def test_bad_point_files_one_line_exit_2_no_output(tmp_path, name, content, message):
    raster = write_raster(tmp_path / "map.tif", np.ones((30, 40), np.uint8))
    legend = tmp_path / "legend.yaml"
    legend.write_text(LEGEND)
    (tmp_path / name).write_text(content)
    for option in ("--starts", "--start"):
        done = run("plan", raster, "-l", legend, "--pixel", option, name, "--goal", "3,3", "-o",
                   "out.geojson", cwd=tmp_path)
        assert done.returncode == 2, done.stderr
        assert message.replace("--starts", option) in done.stderr
        assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr
        assert not (tmp_path / "out.geojson").exists()


def test_a_goal_file_point_outside_the_raster_names_the_line(tmp_path):
    raster = write_raster(tmp_path / "map.tif", np.ones((30, 40), np.uint8))
    legend = tmp_path / "legend.yaml"
    legend.write_text(LEGEND)
    (tmp_path / "g.csv").write_text("col,row\n3,3\n99,3\n")
    done = run("plan", raster, "-l", legend, "--pixel", "--start", "1,1", "--goal", "g.csv",
               cwd=tmp_path)
    assert done.returncode == 2
    assert "--goal g.csv:3 99,3 (pixel COL,ROW)" in done.stderr
    assert "outside the raster" in done.stderr


def test_reader_api_errors(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_points(tmp_path / "missing.gpkg")
    bad = tmp_path / "x.gpkg"
    bad.write_text("not a geopackage")
    with pytest.raises(InputError, match=r"x\.gpkg: cannot read the points"):
        read_points(bad)
    binary = tmp_path / "b.csv"
    binary.write_bytes(b"\xff\xfe\x00bad")
    with pytest.raises(InputError, match="cannot read the points"):
        read_points(binary)
