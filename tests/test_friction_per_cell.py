"""``--cost-surface --friction-per-cell``: GRASS r.cost's friction (cost per cell crossed) as
it is, zero-friction cells, nodata messages (issue 29, item 6).

The oracle is r.cost's own rule, computed here with a plain Dijkstra: a move between
neighbours costs ``(f1 + f2) / 2`` times 1 (a side) or √2 (a diagonal), whatever the cell size.
"""
from __future__ import annotations

import heapq
import json
import math

import numpy as np
import pytest
import rasterio
from click.testing import CliRunner
from conftest import write_raster
from rasterio.transform import from_origin

from anisonav.cli.main import cli

NODATA = -9999.0


def friction():
    rng = np.random.default_rng(29)
    f = rng.integers(1, 6, size=(12, 15)).astype(float)
    f[6, 2:13] = 0.0          # a free road, as r.cost takes zero friction
    f[2:5, 9] = NODATA        # a wall of nodata
    return f


def r_cost(f, start):
    """r.cost's accumulated cost (8 neighbours, no knight's moves) from ``start`` (row, col)."""
    rows, cols = f.shape
    best = np.full(f.shape, np.inf)
    best[start] = 0.0
    heap = [(0.0, start)]
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if d > best[r, c]:
            continue
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                rr, cc = r + dr, c + dc
                if (dr, dc) == (0, 0) or not (0 <= rr < rows and 0 <= cc < cols):
                    continue
                if f[rr, cc] == NODATA:
                    continue
                w = (f[r, c] + f[rr, cc]) / 2 * (math.sqrt(2) if dr and dc else 1.0)
                if d + w < best[rr, cc]:
                    best[rr, cc] = d + w
                    heapq.heappush(heap, (d + w, (rr, cc)))
    return best


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


@pytest.mark.parametrize("cell", [10.0, 2.5])
def test_cost_raster_equals_r_cost_whatever_the_cell_size(tmp_path, cell):
    f = friction()
    raster = write_raster(tmp_path / "f.tif", f, transform=from_origin(500000, 5000000, cell,
                                                                        cell), nodata=NODATA)
    out = tmp_path / "cost.tif"
    r = run("plan", raster, "--cost-surface", "--friction-per-cell", "--pixel",
            "--start", "1,10", "--goal", "13,1", "-n", "8", "--no-refine", "--no-relax",
            "--cost-raster", out, "-o", tmp_path / "p.geojson")
    assert r.exit_code == 0, r.stderr
    with rasterio.open(out) as src:
        ours = src.read(1)
    expected = r_cost(f, (10, 1))
    reached = np.isfinite(expected) & (f != NODATA)
    np.testing.assert_allclose(ours[reached], expected[reached], rtol=1e-12, atol=1e-12)
    assert np.isnan(ours[f == NODATA]).all()
    cost = json.loads((tmp_path / "p.geojson").read_text())["features"][0]["properties"]["cost"]
    assert cost == pytest.approx(expected[1, 13], rel=1e-12)


def test_per_metre_reading_is_the_cell_size_times_dearer(tmp_path):
    """Without --friction-per-cell the same values are costs per metre: 10 × on 10 m cells."""
    f = np.full((5, 8), 3.0)
    raster = write_raster(tmp_path / "f.tif", f)
    costs = []
    for extra in ([], ["--friction-per-cell"]):
        r = run("plan", raster, "--cost-surface", *extra, "--pixel", "--start", "0,2",
                "--goal", "7,2")
        assert r.exit_code == 0, r.stderr
        costs.append(json.loads(r.stdout)["features"][0]["properties"]["cost"])
    assert costs == pytest.approx([3.0 * 70, 3.0 * 7], rel=1e-12)  # 70 m, 7 cells


def test_zero_friction_is_free(tmp_path):
    f = np.full((5, 8), 4.0)
    f[2, :] = 0.0
    raster = write_raster(tmp_path / "f.tif", f)
    r = run("plan", raster, "--cost-surface", "--pixel", "--start", "0,2", "--goal", "7,2")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["features"][0]["properties"]["cost"] == 0.0


def test_nodata_start_says_nodata(tmp_path):
    raster = write_raster(tmp_path / "f.tif", friction(), nodata=NODATA)
    r = run("plan", raster, "--cost-surface", "--friction-per-cell", "--pixel",
            "--start", "9,3", "--goal", "1,1", "-o", tmp_path / "p.geojson")
    assert r.exit_code == 2 and "Traceback" not in r.stderr
    (line,) = [x for x in r.stderr.splitlines() if x.startswith("Error:")]
    assert "nodata cell (col 9, row 3) of the cost surface" in line
    assert "legend" not in line
    assert not (tmp_path / "p.geojson").exists()


def test_negative_friction_and_flag_without_cost_surface(tmp_path):
    f = friction()
    f[0, 0] = -1.0
    raster = write_raster(tmp_path / "f.tif", f, nodata=NODATA)
    r = run("plan", raster, "--cost-surface", "--friction-per-cell", "--pixel",
            "--start", "1,10", "--goal", "13,1")
    assert r.exit_code == 2 and "costs per cell crossed must be ≥ 0" in r.stderr
    legend = tmp_path / "l.yaml"
    legend.write_text("units:\n  - {value: 1, name: a, anisotropy: isotropic, eigenvalue: 1}\n")
    r = run("plan", raster, "-l", legend, "--friction-per-cell", "--pixel", "--start", "1,10",
            "--goal", "13,1")
    assert r.exit_code == 2 and "give --cost-surface too" in r.stderr
    assert "Traceback" not in r.stderr
