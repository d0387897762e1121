"""Elevation along paths (issue 29, item 3): climb, descent and max_grade in the GeoJSON,
``--z`` heights, ``--profile``; checked on an analytic DEM (a plane, where bilinear
interpolation is exact, so the expected numbers are computed by hand)."""
from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import ORIGIN, write_raster

from anisonav.cli.main import cli

GRADE = 0.1  # the plane rises 0.1 m per metre eastwards: a 10 % grade
BASE = 250.0

LEGEND = """\
terrain:
  dem: dem.tif
units:
  - value: 1
    name: ground
    anisotropy: isotropic
    eigenvalue: 4
    max_slope: 80
nodata: impassable
"""
PLAIN = """\
units:
  - value: 1
    name: ground
    anisotropy: isotropic
    eigenvalue: 4
"""


def height(x):
    return BASE + GRADE * (np.asarray(x, float) - ORIGIN[0])


@pytest.fixture()
def files(tmp_path):
    rows, cols = 20, 30
    xs = ORIGIN[0] + (np.arange(cols) + 0.5) * 10.0  # cell centres, 10 m cells
    write_raster(tmp_path / "dem.tif", np.tile(height(xs), (rows, 1)), dtype="float64")
    raster = write_raster(tmp_path / "map.tif", np.ones((rows, cols), dtype=np.uint8))
    (tmp_path / "legend.yaml").write_text(LEGEND)
    (tmp_path / "plain.yaml").write_text(PLAIN)
    return tmp_path, raster


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def test_climb_descent_grade_and_z_on_a_plane(files):
    d, raster = files
    out = d / "p.geojson"
    # east 100 m (climbing 10 m), then a second goal back west of the start (descending 10 m)
    r = run("plan", raster, "-l", d / "legend.yaml", "--pixel", "--start", "12,5",
            "--goal", "22,5", "--goal", "2,5", "--z", "--projected", "-o", out)
    assert r.exit_code == 0, r.stderr
    east, west = (f["properties"] for f in json.loads(out.read_text())["features"])
    assert east["climb"] == pytest.approx(10.0, rel=1e-9)
    assert east["descent"] == pytest.approx(0.0, abs=1e-9)
    assert east["max_grade"] == pytest.approx(10.0, rel=1e-9)
    assert west["descent"] == pytest.approx(10.0, rel=1e-9)
    assert west["climb"] == pytest.approx(0.0, abs=1e-9)
    for feature in json.loads(out.read_text())["features"]:
        coords = np.array(feature["geometry"]["coordinates"])
        assert coords.shape[1] == 3
        np.testing.assert_allclose(coords[:, 2], height(coords[:, 0]), rtol=0, atol=1e-9)


def test_north_along_the_contour_is_flat(files):
    d, raster = files
    r = run("plan", raster, "-l", d / "legend.yaml", "--pixel", "--start", "12,2",
            "--goal", "12,17")
    assert r.exit_code == 0, r.stderr
    props = json.loads(r.stdout)["features"][0]["properties"]
    assert props["climb"] == pytest.approx(0, abs=1e-9)
    assert props["descent"] == pytest.approx(0, abs=1e-9)
    assert props["max_grade"] == pytest.approx(0, abs=1e-9)
    # without --z the positions are 2-D
    assert len(json.loads(r.stdout)["features"][0]["geometry"]["coordinates"][0]) == 2


def test_no_dem_no_elevation_properties(files):
    d, raster = files
    r = run("plan", raster, "-l", d / "plain.yaml", "--pixel", "--start", "12,5",
            "--goal", "22,5")
    assert r.exit_code == 0
    assert "climb" not in json.loads(r.stdout)["features"][0]["properties"]


@pytest.mark.parametrize("flag", [["--z"], ["--profile", "prof.png"]])
def test_z_or_profile_without_a_dem_is_bad_input(files, flag):
    d, raster = files
    flag = [str(d / f) if f.endswith(".png") else f for f in flag]
    out = d / "p.geojson"
    r = run("plan", raster, "-l", d / "plain.yaml", "--pixel", "--start", "12,5",
            "--goal", "22,5", "-o", out, "--png", d / "o.png", *flag)
    assert r.exit_code == 2 and "Traceback" not in r.stderr
    assert "needs a DEM" in r.stderr
    assert not out.exists() and not (d / "o.png").exists() and not (d / "prof.png").exists()


def test_profile_png(files, monkeypatch):
    import importlib

    outputs = importlib.import_module("anisonav.app.outputs")  # (app.outputs is a function)
    d, raster = files
    samples = []
    original = outputs.profile_samples

    def spy(outcome):
        samples.append(original(outcome))
        return samples[-1]

    monkeypatch.setattr(outputs, "profile_samples", spy)
    args = ["plan", raster, "-l", d / "legend.yaml", "--pixel", "--start", "12,5",
            "--goal", "22,5", "-o", d / "p.geojson"]
    r = run(*args, "--profile", d / "a.png")
    assert r.exit_code == 0, r.stderr
    ((distance, h, cost),) = samples[-1]
    # 100 m east: heights from the start's to 10 m higher, the cost 2 per metre
    assert distance[0] == 0 and distance[-1] == pytest.approx(100.0, rel=1e-12)
    np.testing.assert_allclose(h, height(ORIGIN[0] + 125.0 + distance), atol=1e-9)
    assert cost[0] == 0 and cost[-1] == pytest.approx(200.0, rel=1e-9)
    assert np.all(np.diff(cost) >= 0)
    first = (d / "a.png").read_bytes()
    assert first[:8] == b"\x89PNG\r\n\x1a\n"
    r = run(*args[:-2], "-o", d / "q.geojson", "--profile", d / "b.png")
    assert r.exit_code == 0 and (d / "b.png").read_bytes() == first  # the same bytes
    r = run(*args[:-2], "-o", d / "r.geojson", "--profile", d / "c.jpg")
    assert r.exit_code == 2 and "the elevation profile is a PNG image" in r.stderr
