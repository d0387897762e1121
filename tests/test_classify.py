"""Legends that classify (issue 29, item 1): the units of each cell derived from the DEM
(elevation, slope, aspect) and from declared rasters (codes, ranges), checked on analytic DEMs
whose slopes are known in closed form."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import rasterio
from click.testing import CliRunner
from conftest import ORIGIN, write_raster

from anisonav.cli.main import cli

CELL = 10.0
ROWS, COLS = 16, 36
STEEP = 40.0  # degrees

LEGEND = """\
classify:
  input: dem
  rules:
    - {unit: water, elevation: {max: 0}}
    - {unit: cliff, slope: {min: 30}}
    - {unit: west face, slope: {min: 3, max: 30}, aspect: {min: 225, max: 315}}
  default: flat
units:
  - {value: 1, name: flat, anisotropy: isotropic, eigenvalue: 1}
  - {value: 2, name: west face, anisotropy: isotropic, eigenvalue: 4}
  - {value: 3, name: cliff, anisotropy: isotropic, eigenvalue: 100}
  - {value: 4, name: water, impassable: true}
nodata: impassable
"""


def dem():
    """Columns 0-9 a lake at −5 m; 10-19 a plane rising east at 10 % (5.71°, facing west);
    20-35 a plane rising east at 40°.  Heights at cell centres."""
    x = (np.arange(COLS) + 0.5) * CELL
    z = np.where(np.arange(COLS) < 10, -5.0, 0.1 * (x - 10 * CELL))
    top = 0.1 * (20 * CELL - 10 * CELL)
    z = np.where(np.arange(COLS) >= 20, top + math.tan(math.radians(STEEP)) * (x - 20 * CELL), z)
    return np.tile(z, (ROWS, 1))


def expected():
    """The units of the columns away from the kinks (Horn's stencil mixes the cells beside
    them), from the closed-form slopes: 5.71° and 40°."""
    cols = np.arange(COLS)
    out = np.zeros(COLS, dtype=int)
    out[cols < 10] = 4                           # elevation −5 ≤ 0: water
    out[(cols >= 11) & (cols <= 18)] = 2         # 5.71°, downhill west (aspect 270)
    out[cols >= 21] = 3                          # 40° ≥ 30: cliff
    return out


@pytest.fixture()
def files(tmp_path):
    path = write_raster(tmp_path / "dem.tif", dem(), dtype="float64", nodata=-9999.0)
    (tmp_path / "legend.yaml").write_text(LEGEND)
    return tmp_path, path


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def test_compile_writes_the_derived_labels(files):
    d, dem_path = files
    r = run("compile", dem_path, "-l", d / "legend.yaml", "-o", d / "field.tif",
            "--labels", d / "labels.tif")
    assert r.exit_code == 0, r.stderr
    with rasterio.open(d / "labels.tif") as src:
        labels = src.read(1)
        assert src.dtypes[0] == "uint16" and src.nodata == 65535
        assert src.crs.to_epsg() == 32632 and src.transform.c == ORIGIN[0]
    want = expected()
    checked = want > 0
    for row in range(1, ROWS - 1):
        np.testing.assert_array_equal(labels[row, checked], want[checked])
    assert (d / "field.tif").exists()


def test_plan_on_the_dem_itself(files):
    d, dem_path = files
    out = d / "p.geojson"
    # from the west face up onto the cliff: both ends classified, the lake impassable
    r = run("plan", dem_path, "-l", d / "legend.yaml", "--pixel", "--start", "12,8",
            "--goal", "25,8", "-o", out)
    assert r.exit_code == 0, r.stderr
    props = json.loads(out.read_text())["features"][0]["properties"]
    assert set(props["units"]) <= {"west face", "cliff", "flat"}
    # the DEM is known: elevation along the path (it climbs the planes' heights)
    assert props["climb"] > 0 and props["max_grade"] > 80  # tan 40° = 83.9 %
    r = run("plan", dem_path, "-l", d / "legend.yaml", "--pixel", "--start", "12,8",
            "--goal", "3,8", "-o", d / "q.geojson")
    assert r.exit_code == 2 and "impassable unit 'water'" in r.stderr
    assert not (d / "q.geojson").exists()
    r = run("plan", dem_path, "-l", d / "legend.yaml", "--pixel", "--start", "12,8",
            "--goal", "8,8", "--snap", "3cells", "-o", d / "s.geojson")
    assert r.exit_code == 0, r.stderr


def test_land_cover_codes_and_ranges(tmp_path):
    cover = np.full((10, 12), 21, dtype=np.int16)
    cover[:, 6:] = 41
    cover[0:2, :] = 11
    cover[5, 3] = -1  # nodata
    raster = write_raster(tmp_path / "cover.tif", cover, nodata=-1)
    (tmp_path / "legend.yaml").write_text("""\
rasters:
  cover: cover.tif
classify:
  input: cover
  rules:
    - {unit: water, raster: cover, codes: [11, 12]}
    - {unit: forest, raster: cover, range: {min: 40, max: 43}}
  default: field
units:
  - {value: 1, name: field, anisotropy: isotropic, eigenvalue: 1}
  - {value: 5, name: forest, anisotropy: isotropic, eigenvalue: 9}
  - {value: 7, name: water, impassable: true}
""")
    r = run("compile", raster, "-l", tmp_path / "legend.yaml", "-o", tmp_path / "f.tif",
            "--labels", tmp_path / "l.tif")
    assert r.exit_code == 0, r.stderr
    with rasterio.open(tmp_path / "l.tif") as src:
        labels = src.read(1)
    want = np.where(cover == 11, 7, np.where((cover >= 40) & (cover <= 43), 5, 1))
    want[5, 3] = 65535
    np.testing.assert_array_equal(labels, want)
    # forest costs 3 per metre, the field 1: along row 7 from col 0 to col 5 (field) = 50 m
    r = run("plan", raster, "-l", tmp_path / "legend.yaml", "--pixel", "--start", "0,7",
            "--goal", "5,7")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["features"][0]["properties"]["cost"] == pytest.approx(50.0)


@pytest.mark.parametrize("change, words", [
    ("{unit: watr, elevation: {max: 0}}", "unit 'watr' is not a unit of the legend"),
    ("{unit: water, slope: {min: 95}}", "slope min must be a number in [0, 90]"),
    ("{unit: water, slop: {min: 5}}", "unknown key 'slop' (did you mean 'slope'?)"),
    ("{unit: water, raster: cover, codes: [1]}", "raster 'cover' is not declared"),
])
def test_bad_rules_name_the_line(files, change, words):
    d, dem_path = files
    text = LEGEND.replace("{unit: water, elevation: {max: 0}}", change)
    (d / "bad.yaml").write_text(text)
    r = run("plan", dem_path, "-l", d / "bad.yaml", "--pixel", "--start", "12,8",
            "--goal", "25,8")
    assert r.exit_code == 2 and "Traceback" not in r.stderr
    assert "bad.yaml:4: classify: " in r.stderr and words in r.stderr  # the rule's line


def test_a_dem_without_classify_says_how(files):
    d, dem_path = files
    (d / "plain.yaml").write_text("units:\n  - {value: 1, name: a, anisotropy: isotropic, "
                                  "eigenvalue: 1}\n")
    r = run("plan", dem_path, "-l", d / "plain.yaml", "--pixel", "--start", "12,8",
            "--goal", "25,8")
    assert r.exit_code == 2 and "labels must be whole numbers" in r.stderr
    assert "classify:" in r.stderr


def test_the_dem_only_sample_plans_on_land(tmp_path):
    """sample_maps/salish: matplotlib's topobathy DEM alone, classified by its legend."""
    from conftest import SAMPLES

    dem_path = SAMPLES / "salish" / "salish-dem.tif"
    legend = SAMPLES / "salish" / "legend.yaml"
    out = tmp_path / "p.geojson"
    r = run("plan", dem_path, "-l", legend, "--lonlat", "--start", "-123.37,48.43",
            "--goal", "-125.0,49.68", "--snap", "5000", "--projected", "-o", out)
    assert r.exit_code == 0, r.stderr
    feature = json.loads(out.read_text())["features"][0]
    props = feature["properties"]
    assert "sea" not in props["units"] and props["start_snap_distance"] > 0
    with rasterio.open(dem_path) as src:  # the snapped start is a land cell (above 0 m)
        col, row = props["start_cell"]
        assert src.read(1)[row, col] > 0
        col, row = props["start_given_cell"]
        assert src.read(1)[row, col] <= 0  # given in the sea (at this resolution)
    assert props["units"]["lowland"]["length"] > 0
    r = run("plan", dem_path, "-l", legend, "--lonlat", "--start", "-123.37,48.43",
            "--goal", "-125.0,49.68")
    assert r.exit_code == 2 and "impassable unit 'sea'" in r.stderr
