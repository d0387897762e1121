"""``--snap DISTANCE``: points on impassable or nodata cells moved to the nearest passable cell
(issue 29, item 2).  The expected cells come from a brute-force scan of the whole grid."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import write_raster
from legends import GROUND_AND_LAKE

import anisonav
from anisonav.cli.main import cli
from anisonav.io.snap import snap_cell

CELL = 10.0  # metres (conftest's UTM rasters)


def labels():
    a = np.ones((20, 30), dtype=np.uint8)
    a[5:15, 10:22] = 3    # a lake, rows 5-14, cols 10-21
    a[0:3, 25:30] = 255   # a nodata corner
    return a


@pytest.fixture()
def files(tmp_path):
    (tmp_path / "legend.yaml").write_text(GROUND_AND_LAKE)
    raster = write_raster(tmp_path / "map.tif", labels(), nodata=255)
    return tmp_path, raster, str(tmp_path / "legend.yaml")


def brute_force(passable, cell, limit):
    """The passable cell nearest ``cell`` (row-major among equals) within ``limit`` cells."""
    best = None
    for r in range(passable.shape[0]):
        for c in range(passable.shape[1]):
            d = math.hypot(r - cell[0], c - cell[1])
            if passable[r, c] and d <= limit and (best is None or d < best[1]):
                best = ((r, c), d)
    return best


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def plan(files, goal, *extra):
    d, raster, legend = files
    out = d / "p.geojson"
    if out.exists():
        out.unlink()
    result = run("plan", raster, "--legend", legend, "--pixel", "--start", "2,2",
                 "--goal", goal, "-o", out, *extra)
    return result, (json.loads(out.read_text())["features"][0]["properties"]
                    if out.exists() else None)


@pytest.mark.parametrize("cell, limit", [((9, 13), 4), ((6, 15), 2.5), ((1, 27), 3),
                                         ((14, 21), 1)])
def test_snap_cell_is_the_nearest_passable_cell(cell, limit):
    passable = labels() == 1
    found = snap_cell(passable, cell, limit, "cells")
    expected = brute_force(passable, cell, limit)
    assert found == (expected[0], pytest.approx(expected[1])) if expected else found is None
    # metres through the 10 m transform: the same cells
    from rasterio.transform import from_origin

    metres = snap_cell(passable, cell, limit * CELL, "m", from_origin(0, 0, CELL, CELL), None)
    assert (metres is None) == (expected is None)
    if expected:
        assert metres[0] == expected[0] and metres[1] == pytest.approx(expected[1] * CELL)


def test_goal_in_the_lake_moves_to_the_shore(files):
    given = (9, 12)  # (row, col): three cells from the lake's west shore (col 9)
    result, props = plan(files, f"{given[1]},{given[0]}", "--snap", "30")
    assert result.exit_code == 0, result.stderr
    (row, col), far = brute_force(labels() == 1, given, 3)
    assert (row, col) == (9, 9)
    assert props["goal_cell"] == [col, row] and props["goal_given_cell"] == [12, 9]
    assert props["goal_snap_distance"] == pytest.approx(far * CELL)
    assert props["start_snap_distance"] == 0 and props["start_given_cell"] == [2, 2]
    # the path is the one to the shore cell itself
    direct, reference = plan(files, f"{col},{row}")
    assert direct.exit_code == 0
    assert props["cost"] == reference["cost"] and "goal_snap_distance" not in reference


def test_start_in_nodata_and_cells_unit(files):
    d, raster, legend = files
    out = d / "n.geojson"
    result = run("plan", raster, "--legend", legend, "--pixel", "--start", "27,1",
                 "--goal", "2,18", "--snap", "3cells", "-o", out)
    assert result.exit_code == 0, result.stderr
    props = json.loads(out.read_text())["features"][0]["properties"]
    (row, col), far = brute_force(labels() == 1, (1, 27), 3)
    assert props["start_cell"] == [col, row] and props["start_given_cell"] == [27, 1]
    assert props["start_snap_distance"] == pytest.approx(far * CELL)


@pytest.mark.parametrize("snap", ["5", "0", "1cells"])
def test_too_far_keeps_the_error(files, snap):
    d = files[0]
    result, props = plan(files, "13,9", "--snap", snap)
    assert result.exit_code == 2 and props is None
    assert "Traceback" not in result.stderr
    (line,) = [x for x in result.stderr.splitlines() if x.startswith("Error:")]
    assert "impassable unit 'lake'" in line and "no passable cell within --snap" in line
    assert not list(d.glob("p.geojson*"))  # no partial output


@pytest.mark.parametrize("snap", ["abc", "-3", "3 km", "nan"])
def test_bad_snap_value_is_exit_2(files, snap):
    result, _ = plan(files, "13,9", "--snap", snap)
    assert result.exit_code == 2 and "Traceback" not in result.stderr
    assert "--snap" in result.stderr and "expected a distance" in result.stderr


def test_without_snap_the_error_stays(files):
    result, _ = plan(files, "13,9")
    assert result.exit_code == 2 and "impassable unit 'lake'" in result.stderr
    assert "--snap" not in result.stderr


def test_batch_snap_column(files):
    d, raster, legend = files
    out = d / "out"
    result = anisonav.batch([{"id": "s", "raster": raster, "start": "2,2", "goal": "12,9",
                              "coords": "pixel", "snap": "30"},
                             {"id": "n", "raster": raster, "start": "2,2", "goal": "12,9",
                              "coords": "pixel"}], legend=legend, out_dir=out)
    assert [r.exit_code for r in result.records] == [0, 2]
    props = json.loads((out / "s.geojson").read_text())["features"][0]["properties"]
    assert props["goal_cell"] == [9, 9] and props["goal_given_cell"] == [12, 9]
