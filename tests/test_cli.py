"""The command line: options, outputs, exit codes, bad inputs (CliRunner and real subprocesses)."""
from __future__ import annotations

import hashlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rasterio
from click.testing import CliRunner
from conftest import ORIGIN, UTM, write_raster  # noqa: F401 - shared helpers
from legends import EXAMPLE_LEGEND
from rasterio.transform import from_origin

from anisonav.cli.main import cli

BIN = Path(sys.executable).parent
ANISONAV = BIN / "anisonav"

LEGEND = EXAMPLE_LEGEND

# Two strong roads side by side: under the paper's origin rule a there-and-back move across
# their boundary gains (each side's "east"/"west" is downhill), a negative loop.
ZIGZAG = """\
units:
  - value: 1
    name: road-ne
    anisotropy: strong
    eigenvalues: [5, -3]
    azimuth: 45
  - value: 2
    name: road-nw
    anisotropy: strong
    eigenvalues: [5, -3]
    azimuth: 315
"""


def map_labels():
    """40 × 50 cells: road, an orchard block, a lake, a nodata corner, an enclosed pocket."""
    a = np.ones((40, 50), dtype=np.uint8)
    a[10:20, 10:30] = 2
    a[25:35, 30:45] = 3
    a[29:32, 36:39] = 1          # a road pocket inside the lake: unreachable
    a[0:3, 45:50] = 255
    return a


@pytest.fixture()
def files(tmp_path):
    legend = tmp_path / "legend.yaml"
    legend.write_text(LEGEND)
    raster = write_raster(tmp_path / "map.tif", map_labels(), nodata=255)
    return {"dir": tmp_path, "legend": str(legend), "raster": raster}


def run(*args, **kwargs):
    result = CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False, **kwargs)
    return result


def plan_args(files, *extra, start="2,2", goal=("48,38",)):
    args = ["plan", files["raster"], "--legend", files["legend"], "--pixel", "--start", start]
    for g in goal:
        args += ["--goal", g]
    return args + list(extra)


def assert_one_error_line(result, code, *fragments):
    assert result.exit_code == code, (result.exit_code, result.stdout, result.stderr)
    err = result.stderr.strip()
    assert "Traceback" not in result.stderr
    lines = [line for line in err.splitlines() if line.startswith("Error:")]
    assert len(lines) == 1, err
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def assert_summary_only(stderr, *fragments):
    """stderr holds the one summary line ``plan`` ends with, and nothing else."""
    lines = stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("anisonav: ") and " s): " in lines[0], stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


def assert_rfc7946(doc, geographic=True):
    """RFC 7946 for WGS84 output; projected output (outside RFC 7946) names its CRS as GDAL
    reads it, the 2008 spec's ``crs`` member, at the top level only."""
    assert doc["type"] == "FeatureCollection"
    if geographic:
        assert "crs" not in doc
    else:
        assert doc["crs"]["type"] == "name" and doc["crs"]["properties"]["name"]
    for f in doc["features"]:
        assert f["type"] == "Feature" and "crs" not in f and "crs" not in f["geometry"]
        assert f["geometry"]["type"] == "LineString"
        coords = f["geometry"]["coordinates"]
        assert len(coords) >= 2
        for lon, lat in coords:
            assert math.isfinite(lon) and math.isfinite(lat)
            if geographic:
                assert -180 <= lon <= 180 and -90 <= lat <= 90


def listing(d):
    return sorted(p.name for p in Path(d).iterdir())


# -- plan ---------------------------------------------------------------------------------------

def test_version_and_help():
    r = run("--version")
    assert r.exit_code == 0 and "anisonav" in r.stdout
    for cmd in ([], ["plan"], ["check"], ["compile"]):
        assert run(*cmd, "--help").exit_code == 0


def test_plan_geojson_on_stdout(files):
    r = run(*plan_args(files))
    assert r.exit_code == 0, r.stderr
    doc = json.loads(r.stdout)
    assert_rfc7946(doc)
    (f,) = doc["features"]
    p = f["properties"]
    assert p["cost"] > 0 and p["length"] >= math.hypot(460, 360) - 1e-6
    assert p["start"] == [2.0, 2.0] and p["start_mode"] == "pixel" and p["start_cell"] == [2, 2]
    assert p["goal_cell"] == [48, 38] and p["goal_xy"] == [500485.0, 4999615.0]
    assert p["neighbourhood"] == 32 and p["edge_cost"] == "segment" and p["gains"] == "exact"
    assert p["method"] in ("astar", "dijkstra", "label-correcting")
    assert set(p["units"]) <= {"road", "orchard"}
    assert math.isclose(sum(u["cost"] for u in p["units"].values()), p["cost"], rel_tol=1e-9)
    assert math.isclose(sum(u["length"] for u in p["units"].values()), p["length"], rel_tol=1e-9)
    assert "elapsed" not in p
    assert 8.9 < f["geometry"]["coordinates"][0][0] < 9.1  # WGS84 lon near UTM 32's meridian
    assert_summary_only(r.stderr, "1 path", "cost 2", "astar")  # no progress: not a terminal


def test_plan_output_file_projected_precision_indent(files):
    out = files["dir"] / "path.geojson"
    r = run(*plan_args(files, "-o", out, "--projected", "--precision", "1", "--indent", "2"))
    assert r.exit_code == 0 and r.stdout == ""
    text = out.read_text()
    assert text.endswith("\n") and "\n  " in text
    doc = json.loads(text)
    assert_rfc7946(doc, geographic=False)
    coords = doc["features"][0]["geometry"]["coordinates"]
    assert coords[0] == [500025.0, 4999975.0] and coords[-1] == [500485.0, 4999615.0]
    assert doc["features"][0]["properties"]["raster_crs"] == "EPSG:32632"


def test_precision_rounds_lonlat(files):
    doc = json.loads(run(*plan_args(files, "--precision", "4")).stdout)
    for lon, lat in doc["features"][0]["geometry"]["coordinates"]:
        assert round(lon, 4) == lon and round(lat, 4) == lat


def test_timings_opt_in(files):
    r = run(*plan_args(files, "--timings"))
    p = json.loads(r.stdout)["features"][0]["properties"]
    assert p["elapsed"] >= 0 and list(p)[-1] == "elapsed"
    assert "search" in r.stderr


def test_several_goals_one_feature_each(files):
    r = run(*plan_args(files, goal=("48,38", "5,30", "2,2")))
    feats = json.loads(r.stdout)["features"]
    assert [f["properties"]["goal_index"] for f in feats] == [0, 1, 2]
    assert [f["properties"]["goal_cell"] for f in feats] == [[48, 38], [5, 30], [2, 2]]
    same = feats[2]
    assert same["properties"]["cost"] == 0 and len(same["geometry"]["coordinates"]) == 2
    assert same["geometry"]["coordinates"][0] == same["geometry"]["coordinates"][1]


def test_map_pixel_lonlat_points_agree(files):
    by_pixel = json.loads(run(*plan_args(files)).stdout)["features"][0]
    base = ["plan", files["raster"], "--legend", files["legend"]]
    by_map = json.loads(run(*base, "--start", "500021,4999979", "--goal",
                            "500489.5,4999610.5").stdout)["features"][0]
    lon, lat = by_pixel["geometry"]["coordinates"][0]
    glon, glat = by_pixel["geometry"]["coordinates"][-1]
    by_lonlat = json.loads(run(*base, "--lonlat", "--start", f"{lon},{lat}", "--goal",
                               f"{glon},{glat}").stdout)["features"][0]
    for f in (by_map, by_lonlat):
        assert f["geometry"] == by_pixel["geometry"]
        assert f["properties"]["cost"] == by_pixel["properties"]["cost"]
        assert f["properties"]["start_cell"] == [2, 2]
    assert by_map["properties"]["start"] == [500021.0, 4999979.0]
    assert by_lonlat["properties"]["start_mode"] == "lonlat"


@pytest.mark.parametrize("n", ["4", "8", "16", "32", "48"])
def test_every_neighbourhood(files, n):
    r = run(*plan_args(files, "--neighbourhood", n))
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["features"][0]["properties"]["neighbourhood"] == int(n)


def test_edge_cost_and_gains_options(files):
    costs = {}
    for edge in ("segment", "origin"):
        for gains in ("exact", "clamp"):
            r = run(*plan_args(files, "--edge-cost", edge, "--gains", gains,
                               goal=("2,38",)))
            assert r.exit_code == 0, r.stderr
            p = json.loads(r.stdout)["features"][0]["properties"]
            assert p["edge_cost"] == edge and p["gains"] == gains
            costs[edge, gains] = p["cost"]
    # going down the road (SW) gains; clamping removes the gain
    assert costs["segment", "exact"] < 0 <= costs["segment", "clamp"]


def test_png_cost_direction_rasters_and_plot(files):
    d = files["dir"]
    r = run(*plan_args(files, "--png", d / "o.png", "--cost-raster", d / "c.tif",
                       "--direction-raster", d / "dir.tif", "--plot", d / "plot.png",
                       "--png-size", "400"))
    assert r.exit_code == 0, r.stderr
    import imageio.v3 as iio

    from anisonav.render.overlay import title_strip_height

    # the map, 400 × 320 pixels (50 × 40 cells of 8), under the title strip
    assert iio.imread(d / "o.png").shape[:2] == (title_strip_height() + 320, 400)
    assert iio.imread(d / "plot.png").ndim == 3
    path = json.loads(r.stdout)["features"][0]["properties"]
    with rasterio.open(d / "c.tif") as src:
        assert src.descriptions == ("cost",) and src.crs.to_epsg() == 32632
        assert src.transform == from_origin(*ORIGIN, 10, 10)
        cost = src.read(1)
    # the cost-to-go field is the graph's; the refined path is never costlier
    assert cost[2, 2] == 0 and math.isclose(cost[38, 48], path["graph_cost"], rel_tol=1e-9)
    assert path["cost"] <= path["graph_cost"] * (1 + 1e-12)
    assert np.isnan(cost[30, 37])     # the pocket inside the lake is unreachable
    assert np.isnan(cost[26, 31])     # lake
    with rasterio.open(d / "dir.tif") as src:
        assert src.descriptions == ("back_azimuth", "back_dcol", "back_drow")
        az, dc, dr = src.read()
    assert np.isnan(az[2, 2]) and np.isnan(dc[2, 2])
    # the back step is a (negated) stencil offset, its azimuth that of the ground vector
    from anisonav.model.stencils import stencil

    reached = ~np.isnan(dc)
    offsets = {tuple(o) for o in (-stencil(32)).tolist()}
    assert {(int(a), int(b)) for a, b in zip(dc[reached], dr[reached])} <= offsets
    expect = np.degrees(np.arctan2(dc * 10.0, -dr * 10.0)) % 360
    assert np.allclose(az[reached], expect[reached], atol=1e-4)
    assert not np.signbit(dc[reached][dc[reached] == 0]).any()
    # following back-directions from the goal leads to the start
    r_, c_ = 38, 48
    for _ in range(1000):
        if (r_, c_) == (2, 2):
            break
        r_, c_ = r_ + int(dr[r_, c_]), c_ + int(dc[r_, c_])
    assert (r_, c_) == (2, 2)
    assert listing(d) == ["c.tif", "dir.tif", "legend.yaml", "map.tif", "o.png", "plot.png"]


# -- exit codes and bad inputs ------------------------------------------------------------------

def test_point_outside_raster(files):
    r = run(*plan_args(files, goal=("50,0",)))
    assert_one_error_line(r, 2, "--goal 50,0", "outside the raster", "50 columns × 40 rows")
    r = run("plan", files["raster"], "--legend", files["legend"], "--start", "400000,4999990",
            "--goal", "500005,4999995")
    assert_one_error_line(r, 2, "--start 400000,4999990 (map)", "outside")


def test_point_in_impassable_and_nodata(files):
    r = run(*plan_args(files, goal=("31,26",)))
    assert_one_error_line(r, 2, "--goal 31,26", "impassable unit 'lake'")
    r = run(*plan_args(files, start="47,1"))
    assert_one_error_line(r, 2, "--start 47,1", "nodata")


def test_bad_point_syntax_and_usage(files):
    assert_one_error_line(run(*plan_args(files, start="2;2")), 2, "--start", "X,Y")
    r = run(*plan_args(files, "--lonlat"))
    assert_one_error_line(r, 2, "--pixel and --lonlat")
    assert_one_error_line(run(*plan_args(files, "-n", "7")), 2, "--neighbourhood")
    assert_one_error_line(run(*plan_args(files, "--edge-cost", "x")), 2, "--edge-cost")
    assert_one_error_line(run("plan", files["raster"], "--legend", files["legend"],
                              "--start", "1,1"), 2, "--goal")
    r = run(*plan_args(files, "-o", files["dir"] / "nope" / "x.geojson"))
    assert_one_error_line(r, 2, "does not exist")
    r = run(*plan_args(files, "-o", files["dir"] / "x.png", "--png", files["dir"] / "x.png"))
    assert_one_error_line(r, 2, "same file")


def test_lonlat_on_ungeoreferenced_png(tmp_path, files):
    import imageio.v3 as iio

    labels = map_labels()
    labels[labels == 255] = 1  # a PNG has no nodata
    iio.imwrite(tmp_path / "m.png", labels)
    args = ["plan", tmp_path / "m.png", "--legend", files["legend"]]
    r = run(*args, "--lonlat", "--start", "9,45", "--goal", "9,45")
    assert_one_error_line(r, 2, "has no CRS")
    # its own north-up unit-pixel frame: x = column, y = height − row
    r = run(*args, "--start", "2.5,37.5", "--goal", "48.5,1.5")
    assert r.exit_code == 0, r.stderr
    f = json.loads(r.stdout)["features"][0]
    assert f["properties"]["start_cell"] == [2, 2] and f["properties"]["goal_cell"] == [48, 38]
    assert f["geometry"]["coordinates"][0] == [2.5, 37.5]
    assert f["properties"]["raster_crs"] is None and f["properties"]["length_unit"] == "pixel"


def test_missing_files(files):
    r = run("plan", files["dir"] / "nope.tif", "--legend", files["legend"], "--pixel",
            "--start", "1,1", "--goal", "2,2")
    assert_one_error_line(r, 2, "nope.tif: no such file")
    r = run(*plan_args(files)[:3], "--legend", files["dir"] / "nope.yaml", "--pixel",
            "--start", "1,1", "--goal", "2,2")
    assert_one_error_line(r, 2, "nope.yaml")


def test_malformed_and_binary_legend(files):
    bad = files["dir"] / "bad.yaml"
    bad.write_text("units:\n  - value: 1\n    name: [oops\n")
    r = run("plan", files["raster"], "--legend", bad, "--pixel", "--start", "1,1", "--goal", "2,2")
    assert_one_error_line(r, 2, "bad.yaml:", "YAML")
    garbage = files["dir"] / "garbage.yaml"
    garbage.write_bytes(bytes(range(256)) * 4)
    r = run("plan", files["raster"], "--legend", garbage, "--pixel", "--start", "1,1",
            "--goal", "2,2")
    assert_one_error_line(r, 2, "garbage.yaml")


def test_legend_with_several_problems_lists_each(files):
    bad = files["dir"] / "bad.yaml"
    bad.write_text("units:\n  - value: 1\n    name: a\n    anisotropy: weak\n"
                   "    eigenvalues: [1, -1]\n    azimuth: 0\n    colr: red\n")
    r = run("plan", files["raster"], "--legend", bad, "--pixel", "--start", "1,1", "--goal", "2,2")
    assert r.exit_code == 2 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) >= 2 and all("bad.yaml:" in line for line in lines)


def test_binary_garbage_and_text_as_raster(files):
    garbage = files["dir"] / "garbage.tif"
    garbage.write_bytes(os.urandom(4096))
    for path in (garbage, files["legend"]):
        r = run("plan", path, "--legend", files["legend"], "--pixel", "--start", "1,1",
                "--goal", "2,2")
        assert_one_error_line(r, 2, f"{path}: not a raster")


def test_legend_missing_a_label_value(files):
    labels = map_labels()
    labels[5, 5] = 7
    raster = write_raster(files["dir"] / "seven.tif", labels, nodata=255)
    r = run("plan", raster, "--legend", files["legend"], "--pixel", "--start", "1,1",
            "--goal", "2,2")
    assert_one_error_line(r, 2, "7", "no unit")


def test_nodata_only_raster(files):
    raster = write_raster(files["dir"] / "empty.tif", np.full((5, 5), 255, np.uint8), nodata=255)
    r = run("plan", raster, "--legend", files["legend"], "--pixel", "--start", "1,1",
            "--goal", "2,2")
    assert_one_error_line(r, 2, "nodata")


def test_multiband_raster(files):
    path = files["dir"] / "rgb.tif"
    with rasterio.open(path, "w", driver="GTiff", width=4, height=4, count=3, dtype="uint8",
                       crs=UTM, transform=from_origin(*ORIGIN, 10, 10)) as dst:
        dst.write(np.ones((3, 4, 4), np.uint8))
    r = run("plan", path, "--legend", files["legend"], "--pixel", "--start", "1,1", "--goal", "2,2")
    assert_one_error_line(r, 2, "3 bands")


def test_unreachable_goal_exit_3_and_no_partial_output(files):
    out = files["dir"] / "path.geojson"
    out.write_text("previous")
    before = listing(files["dir"])
    r = run(*plan_args(files, "-o", out, "--png", files["dir"] / "o.png", goal=("37,30",)))
    assert_one_error_line(r, 3, "no path", "col 37, row 30")
    assert out.read_text() == "previous"
    assert listing(files["dir"]) == before


@pytest.fixture()
def zigzag(tmp_path):
    legend = tmp_path / "zigzag.yaml"
    legend.write_text(ZIGZAG)
    labels = np.full((30, 30), 2, np.uint8)
    labels[:, 15:] = 1
    return {"dir": tmp_path, "legend": str(legend),
            "raster": write_raster(tmp_path / "zigzag.tif", labels)}


@pytest.mark.slow
def test_negative_loop_exit_4(zigzag):
    out = zigzag["dir"] / "path.geojson"
    png = zigzag["dir"] / "loop.png"
    r = run(*plan_args(zigzag, "--edge-cost", "origin", "-o", out, "--png", png,
                       goal=("28,28",)))
    assert_one_error_line(r, 4, "negative cost", "road-ne", "road-nw", "COL,ROW",
                          "x=", "lon", "--gains clamp")
    assert not out.exists()
    assert png.exists()  # the overlay shows where the loop is
    # clamping the gains plans anyway
    r = run(*plan_args(zigzag, "--edge-cost", "origin", "--gains", "clamp", goal=("28,28",)))
    assert r.exit_code == 0
    assert json.loads(r.stdout)["features"][0]["properties"]["clamped_gain"] > 0
    # -v adds the loop as a GeoJSON Feature on stderr
    r = run("-v", *plan_args(zigzag, "--edge-cost", "origin", goal=("28,28",)))
    assert r.exit_code == 4
    feature = json.loads(next(l for l in r.stderr.splitlines() if l.startswith("{")))
    assert feature["properties"]["kind"] == "negative_loop"
    coords = feature["geometry"]["coordinates"]
    assert coords[0] == coords[-1]


def test_unexpected_error_exit_1(files, monkeypatch):
    from anisonav.search import api

    def boom(self, *a, **k):
        raise RuntimeError("kaboom")

    monkeypatch.setattr(api.Planner, "plan", boom)
    r = run(*plan_args(files))
    assert_one_error_line(r, 1, "unexpected RuntimeError: kaboom", "-v")
    r = run("-v", *plan_args(files))
    assert r.exit_code == 1 and "Traceback" in r.stderr and "kaboom" in r.stderr


def test_quiet_and_verbose(files):
    r = run("-q", *plan_args(files))
    assert r.exit_code == 0 and r.stderr == ""
    r = run("-v", *plan_args(files))
    assert r.exit_code == 0 and "method" in r.stderr and json.loads(r.stdout)


# -- geographic CRS -----------------------------------------------------------------------------

def test_geographic_costs_in_metres_match_projected(tmp_path):
    """The same terrain on an EPSG:4326 grid and on a UTM grid: costs agree within 1 %."""
    from rasterio.warp import transform as warp

    legend = tmp_path / "l.yaml"
    legend.write_text("units:\n  - value: 1\n    name: slope\n    anisotropy: strong\n"
                      "    eigenvalues: [9, 1]\n    azimuth: 30\n")
    n = 161
    dlat = 10.0 / 111132.0
    dlon = 10.0 / 78847.0          # ≈ 10 m at 45°N
    lon0, lat0 = 9.0 - n // 2 * dlon - dlon / 2, 45.0 + n // 2 * dlat + dlat / 2
    geo = write_raster(tmp_path / "geo.tif", np.ones((n, n), np.uint8), crs="EPSG:4326",
                       transform=from_origin(lon0, lat0, dlon, dlat))

    def centre(col, row):
        return lon0 + (col + 0.5) * dlon, lat0 - (row + 0.5) * dlat

    queries = [((80, 150), (80, 10)), ((10, 80), (150, 80)), ((20, 140), (140, 20)),
               ((150, 20), (30, 130))]
    # a UTM grid with the first start at a cell centre, covering the same ground
    sx, sy = warp("EPSG:4326", UTM, [centre(80, 80)[0]], [centre(80, 80)[1]])
    utm = write_raster(tmp_path / "utm.tif", np.ones((n + 20, n + 20), np.uint8),
                       transform=from_origin(sx[0] - 90.5 * 10, sy[0] + 90.5 * 10, 10, 10))
    for (c0, r0), (c1, r1) in queries:
        s, g = centre(c0, r0), centre(c1, r1)
        costs = []
        for raster in (geo, utm):
            r = run("plan", raster, "--legend", legend, "--lonlat", "--start", f"{s[0]!r},{s[1]!r}",
                    "--goal", f"{g[0]!r},{g[1]!r}")
            assert r.exit_code == 0, r.stderr
            costs.append(json.loads(r.stdout)["features"][0]["properties"]["cost"])
        # straight-line cost in the continuum: ~1 km paths, cost ≥ 1 per metre
        assert costs[0] > 1000
        assert abs(costs[0] - costs[1]) <= 0.01 * abs(costs[1]), ((c0, r0), (c1, r1), costs)


# -- check --------------------------------------------------------------------------------------

def test_check_legend_only(files):
    r = run("check", "--legend", files["legend"])
    assert r.exit_code == 0, r.stdout + r.stderr
    out = r.stdout
    assert "unit 'road'" in out and "A = [[3.82843, 2.82843], [2.82843, -1.82843]]" in out
    # strong road, eigenvalues (5, -3) towards NE: √5 up the road, −√3 down it, 1 across
    line = next(l for l in out.splitlines() if "cost per metre" in l)
    for frag in ("NE 2.23607", "SW -1.73205", "SE 1", "NW 1", "N 1.95664"):
        assert frag in line
    assert "lake" in out and "impassable" in out and out.count("verdict: ok") == 3


def test_check_raster_counts_and_points(files):
    r = run("check", files["raster"], "--legend", files["legend"], "--pixel",
            "--start", "2,2", "--goal", "48,38")
    assert r.exit_code == 0, r.stdout + r.stderr
    counts = dict(zip(*np.unique(map_labels(), return_counts=True)))
    assert f"value 1: {counts[1]} cells, 'road'" in r.stdout
    assert f"value 3: {counts[3]} cells, 'lake'" in r.stdout
    assert f"nodata (255): {counts[255]} cells" in r.stdout
    assert "--goal 48,38 (pixel COL,ROW): reachable" in r.stdout
    assert "negative loops" in r.stdout and r.stdout.rstrip().endswith("verdict: ok")


def test_check_reports_values_without_unit(files):
    labels = map_labels()
    labels[0, 0] = 7
    labels[0, 1] = 8
    raster = write_raster(files["dir"] / "x.tif", labels, nodata=255)
    r = run("check", raster, "--legend", files["legend"])
    assert r.exit_code == 2
    assert "value 7: 1 cells, NO UNIT" in r.stdout and "value 8: 1 cells, NO UNIT" in r.stdout
    assert_one_error_line(r, 2, "NO UNIT")


def test_check_bad_legend_and_points(files):
    bad = files["dir"] / "bad.yaml"
    bad.write_text("units:\n  - value: 1\n    name: a\n    anisotropy: strong\n"
                   "    eigenvalues: [1, -0.9]\n    azimuth: 0\n")
    r = run("check", "--legend", bad)
    assert r.exit_code == 2 and "rejected" in r.stdout and "negative cost" in r.stdout
    r = run("check", files["raster"], "--legend", files["legend"], "--pixel", "--start", "31,26")
    assert r.exit_code == 2 and "impassable unit 'lake'" in r.stdout
    r = run("check", files["raster"], "--legend", files["legend"], "--pixel", "--start", "2,2",
            "--goal", "37,30")
    assert r.exit_code == 3 and "no path" in r.stdout
    assert run("check", "--legend", files["legend"], "--start", "1,1").exit_code == 2


def test_check_finds_negative_loop(zigzag):
    r = run("check", zigzag["raster"], "--legend", zigzag["legend"], "--edge-cost", "origin")
    assert r.exit_code == 4
    assert "FOUND" in r.stdout and "--gains clamp" in r.stdout and "road-ne" in r.stdout
    r = run("check", zigzag["raster"], "--legend", zigzag["legend"], "--edge-cost", "origin",
            "--gains", "clamp")
    assert r.exit_code == 0


def test_check_nodata_only(files):
    raster = write_raster(files["dir"] / "empty.tif", np.full((5, 5), 255, np.uint8), nodata=255)
    r = run("check", raster, "--legend", files["legend"])
    assert r.exit_code == 2 and "nodata" in r.stdout


# -- compile ------------------------------------------------------------------------------------

def test_compile_bands(files):
    from anisonav.model.legend import parse_legend

    out = files["dir"] / "field.tif"
    r = run("compile", files["raster"], "--legend", files["legend"], "-o", out)
    assert r.exit_code == 0, r.stderr
    legend = parse_legend(LEGEND)
    with rasterio.open(out) as src:
        assert src.descriptions == ("g11", "g12", "g22", "anisotropy")
        assert src.crs.to_epsg() == 32632 and src.transform == from_origin(*ORIGIN, 10, 10)
        assert (src.height, src.width) == (40, 50)
        g11, g12, g22, code = src.read()
    road = legend.unit_named("road").matrix
    assert (g11[0, 0], g12[0, 0], g22[0, 0]) == (road[0, 0], road[0, 1], road[1, 1])
    assert (code[0, 0], code[15, 15], code[26, 31], code[1, 47]) == (2, 0, 255, 255)
    assert g11[15, 15] == 50 and g12[15, 15] == 0
    assert np.isnan(g11[26, 31]) and np.isnan(g22[1, 47])


def test_compile_requires_output_and_cleans_up(files, monkeypatch):
    assert run("compile", files["raster"], "--legend", files["legend"]).exit_code == 2
    from anisonav.field import Field

    before = listing(files["dir"])
    # bands of the wrong shape: the GeoTIFF writer refuses them half-way
    monkeypatch.setattr(Field, "tensor_bands",
                        lambda self: (["g11", "g12", "g22", "anisotropy"], [np.zeros((2, 2))] * 4))
    r = run("compile", files["raster"], "--legend", files["legend"], "-o",
            files["dir"] / "f.tif")
    assert r.exit_code == 1 and "Traceback" not in r.stderr
    assert listing(files["dir"]) == before


def test_compile_terrain_field_writes_weak_and_strong_parts(tmp_path):
    """A terrain legend (per-cell azimuths, mixed units) gives both parts per cell."""
    root = Path(__file__).resolve().parents[1] / "sample_maps" / "jacksboro"
    out = tmp_path / "field.tif"
    r = run("compile", root / "jacksboro.tif", "--legend", root / "legend.yaml", "-o", out)
    assert r.exit_code == 0, r.stderr
    with rasterio.open(out) as src:
        assert src.descriptions == ("g11", "g12", "g22", "s11", "s12", "s22", "anisotropy")
        g11, g12, g22, s11, s12, s22, code = src.read()
    mixed, strong = code == 3, code == 2
    assert mixed.any() and strong.any()
    assert np.isfinite(g11[mixed]).all() and np.isfinite(s11[mixed]).all()
    assert np.isnan(g11[strong]).all() and np.isfinite(s22[strong]).all()
    # the weak part of a mixed cell is positive definite: costs [0.3, 1.0] along the contour
    det = g11[mixed] * g22[mixed] - g12[mixed] ** 2
    assert (det > 0).all() and (g11[mixed] > 0).all()


@pytest.mark.parametrize("command", ["check", "compile"])
def test_check_and_compile_take_the_terrain_options(command, tmp_path):
    root = Path(__file__).resolve().parents[1] / "sample_maps" / "jacksboro"
    base = [command, root / "jacksboro.tif", "--legend", root / "legend.yaml"]
    out = ["-o", tmp_path / "f.tif"] if command == "compile" else []
    good = run(*base, *out, "--dem", root / "jacksboro-dem.tif",
               "--raster", f"contour={root / 'contour.tif'}")
    assert good.exit_code == 0, good.stderr
    # a DEM on another grid is refused, naming the file (and compile writes nothing)
    other = root.parent / "hillside" / "hillside.tif"
    out = ["-o", tmp_path / "g.tif"] if command == "compile" else []
    bad = run(*base, *out, "--dem", other)
    assert bad.exit_code == 2 and "hillside.tif" in bad.stderr and "same grid" in bad.stderr
    assert not (tmp_path / "g.tif").exists()


# -- real processes -----------------------------------------------------------------------------

def _script(*args, cwd):
    return subprocess.run([str(ANISONAV), *map(str, args)], cwd=cwd, capture_output=True,
                          text=False, timeout=600)


@pytest.mark.skipif(not ANISONAV.exists(), reason="the console script is not installed")
@pytest.mark.slow
def test_subprocess_outputs_byte_identical_over_two_runs(files):
    d = files["dir"]
    digests = []
    for i in range(2):
        r = _script(*plan_args(files, "-o", d / f"p{i}.geojson", "--png", d / f"o{i}.png",
                               goal=("48,38", "5,30")), cwd=d)
        assert r.returncode == 0, r.stderr
        assert r.stdout == b""
        assert_summary_only(r.stderr.decode(), "2 paths", "goal 0: cost", "goal 1: cost")
        digests.append(tuple(hashlib.sha256((d / f"{kind}{i}.{ext}").read_bytes()).hexdigest()
                             for kind, ext in (("p", "geojson"), ("o", "png"))))
    assert digests[0] == digests[1]


@pytest.mark.skipif(not ANISONAV.exists(), reason="the console script is not installed")
@pytest.mark.slow
def test_subprocess_exit_codes_and_stderr(files):
    d = files["dir"]
    cases = [
        (plan_args(files, goal=("31,26",)), 2),
        (plan_args(files, goal=("37,30",)), 3),
        (["plan", d / "nope.tif", "--legend", files["legend"], "--start", "1,1", "--goal", "1,1"], 2),
    ]
    for args, code in cases:
        r = _script(*args, cwd=d)
        assert r.returncode == code, (args, r.stderr)
        err = r.stderr.decode()
        assert err.startswith("Error: ") and err.count("\n") == 1 and "Traceback" not in err
        assert r.stdout == b""


@pytest.mark.skipif(not (BIN / "rio").exists(), reason="rasterio's rio is not installed")
@pytest.mark.slow
def test_rio_plugin(files):
    r = subprocess.run([str(BIN / "rio"), "anisonav", *plan_args(files, "--precision", "6")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert_rfc7946(json.loads(r.stdout))


def test_outputs_all_or_nothing(files, monkeypatch):
    """A failure while writing the third output leaves none of them (nor temporary files)."""
    import anisonav.cli.plan as mod

    real = mod.direction_bands

    def bad_bands(field, ctg):
        bands, names = real(field, ctg)
        return [b[:-1] for b in bands], names  # wrong shape: write_geotiff refuses it

    monkeypatch.setattr(mod, "direction_bands", bad_bands)
    d = files["dir"]
    before = listing(d)
    r = run(*plan_args(files, "-o", d / "p.geojson", "--cost-raster", d / "c.tif",
                       "--direction-raster", d / "dir.tif", "--png", d / "o.png"))
    assert_one_error_line(r, 1, "unexpected ValueError")
    assert listing(d) == before


def test_progress_only_on_a_terminal(files, monkeypatch):
    import anisonav.cli.options as options

    assert_summary_only(run(*plan_args(files)).stderr)
    monkeypatch.setattr(options, "_stderr_is_tty", lambda: True)
    r = run(*plan_args(files))
    assert r.exit_code == 0 and "anisonav: searching" in r.stderr
    assert run("-q", *plan_args(files)).stderr == ""


def test_the_plan_does_not_import_scipy_linalg_and_leaves_it_usable(tmp_path):
    """The plan runs without importing scipy.linalg (0.15 s of start-up where scipy is
    installed), and scipy.linalg still imports afterwards in the same process."""
    pytest.importorskip("scipy.linalg")
    hill = Path(__file__).resolve().parents[1] / "sample_maps" / "hillside"
    code = (
        "import sys\n"
        "from anisonav.cli.main import cli\n"
        f"args = ['plan', {str(hill / 'hillside.tif')!r}, '--legend', {str(hill / 'legend.yaml')!r},"
        f" '--pixel', '--start', '10,70', '--goal', '70,10', '-o', {str(tmp_path / 'p.geojson')!r}]\n"
        "cli.main(args, standalone_mode=False)\n"
        "print('scipy.linalg' in sys.modules)\n"
        "import scipy.linalg, numpy\n"
        "print(float(scipy.linalg.det(numpy.eye(2))))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "1.0"], out.stderr
