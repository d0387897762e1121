"""Honest units and CRS in the GeoJSON (issue 12): ``length_unit``, the ``crs`` member of
non-WGS84 output (read back with GDAL's ``ogrinfo`` where installed), ``ground_length`` on the
ellipsoid, coarse ``--precision``, and ``--plot`` formats."""
from __future__ import annotations

import json
import math
import shutil
import subprocess
import warnings

import numpy as np
import pytest
import rasterio
from click.testing import CliRunner
from rasterio.transform import from_origin

from anisonav.cli.main import cli
from anisonav.errors import InputError
from anisonav.io.geodesic import WGS84_A, WGS84_F, geodesic_distance, line_length

LEGEND = """\
units:
  - value: 1
    name: open
    anisotropy: isotropic
    eigenvalue: 1
"""


def write_raster(path, crs="EPSG:32632", origin=(640000.0, 4930000.0), size=10.0, shape=(30, 40)):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        kwargs = dict(driver="GTiff", height=shape[0], width=shape[1], count=1, dtype="uint8",
                      transform=from_origin(*origin, size, size))
        if crs is not None:
            kwargs["crs"] = crs
        with rasterio.open(path, "w", **kwargs) as dst:
            dst.write(np.ones(shape, np.uint8), 1)
    return str(path)


@pytest.fixture()
def world(tmp_path):
    legend = tmp_path / "legend.yaml"
    legend.write_text(LEGEND)
    return {"dir": tmp_path, "legend": str(legend), "utm": write_raster(tmp_path / "utm.tif"),
            "nocrs": write_raster(tmp_path / "nocrs.tif", crs=None, origin=(1000.0, 2000.0))}


def plan(world, raster, *extra):
    r = CliRunner().invoke(cli, ["plan", raster, "-l", world["legend"], "--pixel", "--start",
                                 "1,1", "--goal", "38,28", *map(str, extra)],
                           catch_exceptions=False)
    return r


# -- the geodesic ---------------------------------------------------------------------------

def test_geodesic_analytic_cases():
    # Along the equator a geodesic is the equator itself: a·Δλ.
    assert geodesic_distance(10, 0, 12, 0) == pytest.approx(WGS84_A * math.radians(2), abs=1e-6)
    # A quarter meridian of WGS84 (the meridian arc from the equator to the pole), from the
    # series in the third flattening n (Helmert): a/(1+n)·(1 + n²/4 + n⁴/64)·π/2.
    n = WGS84_F / (2 - WGS84_F)
    quarter = WGS84_A / (1 + n) * (1 + n**2 / 4 + n**4 / 64) * math.pi / 2
    assert geodesic_distance(5, 0, 5, 90) == pytest.approx(quarter, abs=1e-3)
    assert float(geodesic_distance(3, 4, 3, 4)) == 0.0
    assert line_length([1, 1, 1], [0, 45, 90]) == pytest.approx(quarter, abs=1e-3)


def test_geodesic_against_karney_where_pyproj_is_installed():
    pyproj = pytest.importorskip("pyproj")
    rng = np.random.default_rng(12)
    lon1, lat1 = rng.uniform(-180, 180, 2000), rng.uniform(-85, 85, 2000)
    lon2 = lon1 + rng.normal(0, 0.02, 2000)
    lat2 = np.clip(lat1 + rng.normal(0, 0.02, 2000), -89.9, 89.9)
    _, _, karney = pyproj.Geod(ellps="WGS84").inv(lon1, lat1, lon2, lat2)
    assert np.abs(geodesic_distance(lon1, lat1, lon2, lat2) - karney).max() < 1e-5


# -- units, CRS, ground length ---------------------------------------------------------------

def test_wgs84_output_is_plain_rfc7946_with_a_ground_length(world):
    r = plan(world, world["utm"])
    doc = json.loads(r.stdout)
    assert list(doc) == ["type", "features"]  # no crs member
    props = doc["features"][0]["properties"]
    assert props["length_unit"] == "metre"
    # 140 km east of UTM 32's central meridian the grid scale is k ≈ 0.9996·(1 + x²/2R²):
    # ground metres are grid metres / k.
    x = 640000.0 + 200 - 500000.0
    k = 0.9996 * (1 + x**2 / (2 * 6381000.0**2))
    assert props["ground_length"] == pytest.approx(props["length"] / k, rel=2e-5)
    assert props["ground_length"] != pytest.approx(props["length"], rel=1e-4)


def test_projected_output_names_its_crs(world):
    doc = json.loads(plan(world, world["utm"], "--projected").stdout)
    assert doc["crs"] == {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32632"}}
    assert list(doc) == ["type", "crs", "features"]


def test_no_crs_output_names_map_units_and_a_local_crs(world):
    doc = json.loads(plan(world, world["nocrs"]).stdout)
    props = doc["features"][0]["properties"]
    assert props["length_unit"] == "map unit" and props["ground_length"] is None
    assert props["raster_crs"] is None
    assert doc["crs"]["properties"]["name"].startswith('LOCAL_CS["no CRS')
    assert doc["features"][0]["geometry"]["coordinates"][0] == [1015.0, 1985.0]


def test_ungeoreferenced_image_is_in_pixels(tmp_path, world):
    import imageio.v3 as iio

    iio.imwrite(tmp_path / "m.png", np.ones((30, 40), np.uint8))
    doc = json.loads(plan(world, str(tmp_path / "m.png")).stdout)
    assert doc["features"][0]["properties"]["length_unit"] == "pixel"
    assert "pixel" in doc["crs"]["properties"]["name"]


@pytest.mark.skipif(shutil.which("ogrinfo") is None, reason="GDAL's ogrinfo is not installed")
@pytest.mark.parametrize("case, expected", [
    ("utm", "WGS 84 / UTM zone 32N"), ("nocrs", "ENGCRS"), ("wgs84", 'GEOGCRS["WGS 84"')])
def test_gdal_reads_the_crs(world, case, expected):
    raster = world["nocrs"] if case == "nocrs" else world["utm"]
    extra = ["--projected"] if case == "utm" else []
    out = world["dir"] / f"{case}.geojson"
    assert plan(world, raster, "-o", out, *extra).exit_code == 0
    info = subprocess.run(["ogrinfo", "-so", "-al", str(out)], capture_output=True, text=True,
                          timeout=60)
    assert info.returncode == 0, info.stderr
    assert expected in info.stdout, info.stdout
    if case == "utm":
        assert 'GEOGCRS["WGS 84"' not in info.stdout.split("Layer SRS WKT:")[1].splitlines()[1]


# -- coarse precision ------------------------------------------------------------------------

def test_coarse_precision_keeps_distinct_vertices(world):
    full = json.loads(plan(world, world["utm"]).stdout)["features"][0]["geometry"]["coordinates"]
    r = plan(world, world["utm"], "--precision", "3")
    coords = json.loads(r.stdout)["features"][0]["geometry"]["coordinates"]
    assert all(a != b for a, b in zip(coords, coords[1:]))  # no repeated position
    assert coords[0] == [round(v, 3) for v in full[0]]
    assert coords[-1] == [round(v, 3) for v in full[-1]]


def test_precision_that_collapses_the_path_is_refused(world):
    r = plan(world, world["utm"], "--precision", "0")
    assert r.exit_code == 2
    assert r.stderr.startswith("Error: --precision 0 is too coarse: every position of the path "
                               "rounds to")
    import re

    needed = int(re.search(r"use --precision (\d+) or more", r.stderr).group(1))
    full = json.loads(plan(world, world["utm"]).stdout)["features"][0]["geometry"]["coordinates"]
    ends = lambda p: [[round(v, p) for v in full[i]] for i in (0, -1)]  # noqa: E731
    assert ends(needed)[0] != ends(needed)[1] and ends(needed - 1)[0] == ends(needed - 1)[1]
    assert plan(world, world["utm"], "--precision", needed).exit_code == 0


def test_positions_refusal_is_an_input_error():
    from types import SimpleNamespace

    from anisonav.io.geojson import positions

    raster = SimpleNamespace(crs=None, georeferenced=True)
    assert positions(raster, [[0.4, 0.4], [0.6, 0.4], [2.2, 0.4]], precision=0) == \
        [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]
    with pytest.raises(InputError, match="--precision 1 or more"):
        positions(raster, [[0.1, 0.1], [0.4, 0.1]], precision=0)
    # A start that is its goal stays one point (path_feature repeats it: two positions).
    assert positions(raster, [[0.1, 0.1], [0.1, 0.1]], precision=0) == [[0.0, 0.0]]


# -- --plot formats --------------------------------------------------------------------------

@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".pdf", b"%PDF-"),
                                           (".svg", b"<?xml"), (".PDF", b"%PDF-")])
def test_plot_writes_the_format_its_name_says(world, suffix, magic):
    out = world["dir"] / f"plot{suffix}"
    assert plan(world, world["utm"], "--plot", out, "-o", world["dir"] / "p.geojson").exit_code == 0
    first = out.read_bytes()
    assert first.startswith(magic)
    assert plan(world, world["utm"], "--plot", out, "-o", world["dir"] / "p.geojson").exit_code == 0
    assert out.read_bytes() == first  # no date, no software name


def test_plot_with_an_unknown_suffix_is_refused(world):
    out = world["dir"] / "plot.jpg"
    r = plan(world, world["utm"], "--plot", out)
    assert r.exit_code == 2 and "unknown figure format '.jpg'" in r.stderr
    assert not out.exists()
