"""One way of saying each thing: the version, goal numbers, titles, output names against their
formats, ``check``'s numbers, the cost plot's labels (issue 29, item 5)."""
from __future__ import annotations

import json
import re
import sys

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import ROOT, write_raster
from legends import GROUND_AND_LAKE

from anisonav.cli.main import cli

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    tomllib = None

# Isotropic ground at 2 per metre (eigenvalue 4), a lake wall with a closed pocket of ground.


def labels():
    a = np.ones((20, 30), dtype=np.uint8)
    a[10:19, 18:29] = 3
    a[13:16, 21:25] = 1  # ground inside the lake: unreachable
    return a


@pytest.fixture()
def files(tmp_path):
    legend = tmp_path / "legend.yaml"
    legend.write_text(GROUND_AND_LAKE)
    raster = write_raster(tmp_path / "map.tif", labels())
    return {"dir": tmp_path, "legend": str(legend), "raster": raster}


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def one_error(result, code, *fragments):
    assert result.exit_code == code, (result.exit_code, result.stdout, result.stderr)
    assert "Traceback" not in result.stderr
    lines = [line for line in result.stderr.splitlines() if line.startswith("Error:")]
    assert len(lines) == 1, result.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


# -- one version ----------------------------------------------------------------------------

@pytest.mark.skipif(tomllib is None, reason="tomllib is Python ≥ 3.11")
def test_one_version_source():
    import anisonav

    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert declared == "0.2.0"
    assert anisonav.__version__ == declared
    assert run("--version").stdout.strip().endswith(declared)
    # the CI recipe's pin matches it
    assert f'anisonav=={declared.rsplit(".", 1)[0]}.*' in (ROOT / "docs/overlays.md").read_text()


# -- output names against their formats -----------------------------------------------------

@pytest.mark.parametrize("option, name, says", [
    ("--png", "routes.jpg", "the overlay is a PNG image: name it *.png"),
    ("--cost-raster", "cost.png", "the cost raster is a GeoTIFF: name it *.tif or *.tiff"),
    ("--direction-raster", "dir.jpeg", "the direction raster is a GeoTIFF"),
    ("--overlay-tif", "o.png", "the overlay GeoTIFF is a GeoTIFF"),
    ("-o", "paths.tif", "the paths are GeoJSON or a vector file"),
    ("--plot", "plot.jpg", "unknown figure format '.jpg'"),
])
def test_output_named_for_another_format_is_refused(files, option, name, says):
    out = files["dir"] / name
    before = sorted(p.name for p in files["dir"].iterdir())
    result = run("plan", files["raster"], "--legend", files["legend"], "--pixel",
                 "--start", "1,1", "--goal", "11,1", option, out)
    one_error(result, 2, option, says)
    assert option == "--plot" or f"{option} {out}" in result.stderr
    assert sorted(p.name for p in files["dir"].iterdir()) == before  # nothing written
    assert result.stdout == ""


def test_compile_output_must_be_a_geotiff(files):
    out = files["dir"] / "field.png"
    one_error(run("compile", files["raster"], "--legend", files["legend"], "-o", out), 2,
              "the tensor field is a GeoTIFF")
    assert not out.exists()


def test_names_that_match_or_have_no_suffix_are_written(files):
    d = files["dir"]
    result = run("plan", files["raster"], "--legend", files["legend"], "--pixel",
                 "--start", "1,1", "--goal", "11,1", "--png", d / "a.PNG",
                 "--cost-raster", d / "cost.tiff", "-o", d / "paths.json")
    assert result.exit_code == 0, result.stderr
    assert (d / "a.PNG").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (d / "cost.tiff").read_bytes()[:2] in (b"II", b"MM")
    assert json.loads((d / "paths.json").read_text())["type"] == "FeatureCollection"


# -- goals numbered from 0 everywhere; titles in the user's coordinates -----------------------

def capture(monkeypatch, module, name):
    """Record what ``module.name`` returns, call by call."""
    seen = []
    original = getattr(module, name)

    def spy(*args, **kwargs):
        value = original(*args, **kwargs)
        seen.append(value)
        return value

    monkeypatch.setattr(module, name, spy)
    return seen


def test_goals_numbered_alike_in_png_summary_and_geojson(files, monkeypatch):
    from anisonav.render import overlay

    entries = capture(monkeypatch, overlay, "legend_entries")
    out = files["dir"] / "p.geojson"
    result = run("plan", files["raster"], "--legend", files["legend"], "--pixel",
                 "--start", "1,1", "--goal", "11,1", "--goal", "1,8", "-o", out,
                 "--png", files["dir"] / "p.png")
    assert result.exit_code == 0, result.stderr
    indices = [f["properties"]["goal_index"] for f in json.loads(out.read_text())["features"]]
    assert indices == [0, 1]
    assert re.findall(r"goal (\d+):", result.stderr) == ["0", "1"]
    labels = [text for _, _, text in entries[-1] if text.startswith("path to goal")]
    assert [re.match(r"path to goal (\d+)", t).group(1) for t in labels] == ["0", "1"]
    # the legend's costs are the GeoJSON's (100 m east and 70 m south at 2 per metre)
    assert [float(t.split("cost ")[1]) for t in labels] == pytest.approx([200, 140], rel=1e-9)


def test_title_says_the_coordinates_the_user_gave(files, monkeypatch):
    from anisonav.io.coords import map_to_lonlat
    from anisonav.render import overlay

    titles = capture(monkeypatch, overlay, "title_text")
    # cell centres of COL,ROW 1,1 and 11,1 (10 m cells from 500000, 5000000)
    lon, lat = map_to_lonlat("EPSG:32632", [500015.0, 500115.0], [4999985.0, 4999985.0])
    start, goal = f"{lon[0]:.7f},{lat[0]:.7f}", f"{lon[1]:.7f},{lat[1]:.7f}"
    result = run("plan", files["raster"], "--legend", files["legend"], "--lonlat",
                 "--start", start, "--goal", goal, "--png", files["dir"] / "p.png")
    assert result.exit_code == 0, result.stderr
    assert f"start {start} → goal {goal} (lon,lat)" in titles[-1]
    result = run("plan", files["raster"], "--legend", files["legend"],
                 "--start", "500015,4999985", "--goal", "500115,4999985",
                 "--png", files["dir"] / "q.png")
    assert result.exit_code == 0, result.stderr
    assert "start 500015,4999985 → goal 500115,4999985 (map x,y)" in titles[-1]
    result = run("plan", files["raster"], "--legend", files["legend"], "--pixel",
                 "--start", "1,1", "--goal", "11,1", "--png", files["dir"] / "r.png")
    assert result.exit_code == 0, result.stderr
    assert "start 1,1 → goal 11,1" in titles[-1] and "(" not in titles[-1].split("·")[1]


# -- check: no -0, and the costs it has ---------------------------------------------------------

def test_check_prints_zero_and_the_reachable_goals_costs(files):
    result = run("check", files["raster"], "--legend", files["legend"], "--pixel",
                 "--start", "1,1", "--goal", "11,1", "--goal", "22,14", "--goal", "1,8")
    assert result.exit_code == 3, (result.stdout, result.stderr)
    text = result.stdout + result.stderr
    assert not re.search(r"(?<![\w.])-0(?![\w.])", text), text
    assert "Traceback" not in text
    goals = [line for line in text.splitlines() if re.search(r"--goal \S+ \(pixel", line)]
    # 100 m east, 70 m south at 2 per metre; the pocket in the lake unreachable
    assert any("11,1" in g and "reachable" in g and "cost 200," in g for g in goals), goals
    assert any("1,8" in g and "cost 140," in g for g in goals), goals
    assert any("22,14" in g and "unreachable" in g for g in goals), goals


# -- the cost plot: CRS axes, plain contour numbers -----------------------------------------------

def test_cost_plot_labels(monkeypatch):
    from rasterio.crs import CRS
    from rasterio.transform import from_origin

    from anisonav.render import costplot

    figures = capture(monkeypatch, costplot, "_figure")
    cost = np.add.outer(np.arange(40.0), np.arange(50.0)) * 4000.0  # up to 352,000
    costplot.render_cost_plot(cost, transform=from_origin(500000, 5000000, 10, 10),
                              crs=CRS.from_epsg(32632))
    ax = figures[-1].axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("easting (metre)", "northing (metre)")
    labels = [t.get_text() for t in ax.texts]
    assert labels and all(re.fullmatch(r"\d+", t) for t in labels), labels
    assert not any("e+" in t for t in labels)
    costplot.render_cost_plot(cost, transform=from_origin(10, 45, 0.01, 0.01),
                              crs=CRS.from_epsg(4326))
    ax = figures[-1].axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("longitude (degrees)", "latitude (degrees)")
