"""GRASS-compatible direction rasters (--direction-format grass): followed back by a walker
written here, and, where GRASS is installed, compared with r.cost and followed by r.path."""
from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rasterio
from conftest import ORIGIN, write_raster

CLI = [str(Path(sys.executable).with_name("anisonav"))]
GRASS = shutil.which("grass")
LEGEND = """
units:
  - {value: 1, name: meadow, anisotropy: isotropic, cost: 1}
  - {value: 2, name: bog, anisotropy: isotropic, cost: 4}
  - {value: 3, name: field, anisotropy: weak, costs: [1, 3], azimuth: 30}
  - {value: 4, name: lake, impassable: true}
"""


def run(*args):
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True)


def read(path):
    with rasterio.open(path) as src:
        return src.read(1)


def labels(seed, shape=(30, 36)):
    rng = np.random.default_rng(seed)
    out = rng.integers(1, 4, shape)
    out[rng.random(shape) < 0.08] = 4
    out[:3, :3] = 1
    out[-3:, -3:] = 1
    return out


def walk(directions, cell, limit=10_000):
    """Follow GRASS direction codes (degrees CCW from east, to the cell the path comes from) from
    ``cell`` (row, col) until a cell without direction: the cells visited."""
    steps = {}
    for dc, dr in [(1, 0), (1, -1), (0, -1), (-1, -1), (-1, 0), (-1, 1), (0, 1), (1, 1),
                   (2, -1), (1, -2), (-1, -2), (-2, -1), (-2, 1), (-1, 2), (1, 2), (2, 1)]:
        angle = math.degrees(math.atan2(-dr, dc)) % 360
        nominal = (round(angle / 22.5) * 22.5) % 360 or 360.0
        steps[nominal] = (dr, dc)
    cells = [cell]
    while len(cells) < limit:
        value = directions[cells[-1]]
        if not np.isfinite(value):
            return cells
        dr, dc = steps[float(value)]
        cells.append((cells[-1][0] + dr, cells[-1][1] + dc))
    raise AssertionError("the walk does not end")


def graph_cells(geojson_path, transform):
    """Cells of the vertices of an unrefined path (--no-refine --no-relax), start to goal."""
    coords = json.loads(Path(geojson_path).read_text())["features"][0]["geometry"]["coordinates"]
    out = []
    for x, y in coords:
        col, row = ~transform * (x, y)
        out.append((int(math.floor(row)), int(math.floor(col))))
    return out


def on_polyline(cells, vertices):
    """Whether every walked cell lies on the polyline through the vertex cells (in order)."""
    points = set()
    for (r0, c0), (r1, c1) in zip(vertices, vertices[1:]):
        n = max(abs(r1 - r0), abs(c1 - c0))
        for k in range(n + 1):
            points.add((r0 + (r1 - r0) * k / n, c0 + (c1 - c0) * k / n))
    return all(c in points for c in cells)


def arc_cost(friction, a, b):
    """The segment rule on a friction map (10 m cells), written out for 8 and 16 neighbours:
    the cells the segment a→b crosses, each with its share of the length."""
    (r0, c0), (r1, c1) = a, b
    dr, dc = r1 - r0, c1 - c0
    length = 10.0 * math.hypot(dr, dc)
    if max(abs(dr), abs(dc)) == 1:  # half in each end cell (a diagonal only touches corners)
        return length * (friction[a] + friction[b]) / 2
    # a knight's move: a quarter in each end cell and in the two cells it passes between
    if abs(dc) == 2:
        middle = [(r0, c0 + dc // 2), (r1, c0 + dc // 2)]
    else:
        middle = [(r0 + dr // 2, c0), (r0 + dr // 2, c1)]
    return length * (friction[a] + friction[b] + sum(friction[m] for m in middle)) / 4


@pytest.mark.parametrize("size", [8, 16])
def test_grass_directions_walk_back_to_the_start_along_the_planned_path(tmp_path, size):
    rng = np.random.default_rng(size)
    friction = rng.uniform(0.5, 5.0, (30, 36))
    friction[rng.random(friction.shape) < 0.08] = -1
    friction[:3, :3] = friction[-3:, -3:] = 1.0
    raster = write_raster(tmp_path / "map.tif", friction, nodata=-1.0, dtype="float64")
    dirs, path = tmp_path / "dir.tif", tmp_path / "path.geojson"
    done = run("plan", raster, "--cost-surface", "--pixel", "--start", "1,1", "--goal", "34,28",
               "-n", size, "--no-refine", "--no-relax", "--projected", "-o", path,
               "--direction-raster", dirs, "--direction-format", "grass", "--cost-raster",
               tmp_path / "cost.tif")
    assert done.returncode == 0, done.stderr
    band = read(dirs)
    with rasterio.open(dirs) as src:
        assert src.count == 1 and src.descriptions == ("direction",)
        transform = src.transform
    allowed = {45.0 * k for k in range(1, 9)} | ({22.5 + 45.0 * k for k in range(8)}
                                                   if size == 16 else set())
    assert set(np.unique(band[np.isfinite(band)])) <= allowed
    assert np.isnan(band[1, 1])  # the start: null, as r.cost writes it
    assert np.isnan(band[friction < 0]).all()
    cells = walk(band, (28, 34))
    assert cells[-1] == (1, 1)
    vertices = graph_cells(path, transform)
    assert vertices[0] == (1, 1) and vertices[-1] == (28, 34)
    assert on_polyline(cells[::-1], vertices)
    # every step back costs what the cost raster says: the walk is a least-cost path
    cost = read(tmp_path / "cost.tif")
    for here, back in zip(cells, cells[1:]):
        assert cost[here] == pytest.approx(cost[back] + arc_cost(friction, back, here),
                                           rel=1e-12)
    feature = json.loads(path.read_text())["features"][0]["properties"]
    assert feature["cost"] == pytest.approx(cost[28, 34], rel=1e-12)


def test_grass_format_needs_16_neighbours_at_most(tmp_path):
    raster = write_raster(tmp_path / "map.tif", labels(0), dtype="uint8")
    legend = tmp_path / "legend.yaml"
    legend.write_text(LEGEND)
    done = run("plan", raster, "--legend", legend, "--pixel", "--start", "1,1", "--goal", "34,28",
               "--direction-raster", tmp_path / "d.tif", "--direction-format", "grass")
    assert done.returncode == 2
    assert "GRASS direction codes cover 8 neighbours and 16 (r.cost -k), not 32" in done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["legend.yaml", "map.tif"]


def test_default_direction_format_is_unchanged(tmp_path):
    raster = write_raster(tmp_path / "map.tif", labels(1), dtype="uint8")
    legend = tmp_path / "legend.yaml"
    legend.write_text(LEGEND)
    done = run("plan", raster, "--legend", legend, "--pixel", "--start", "1,1",
               "--direction-raster", tmp_path / "d.tif")
    assert done.returncode == 0, done.stderr
    with rasterio.open(tmp_path / "d.tif") as src:
        assert src.descriptions == ("back_azimuth", "back_dcol", "back_drow")


# -- GRASS itself ---------------------------------------------------------------------------------

def grass(tmp_path, script: str):
    """Run a shell script of GRASS modules in a temporary location of the rasters' CRS."""
    path = tmp_path / "grass.sh"
    path.write_text("set -e\n" + script)
    done = subprocess.run([GRASS, "--tmp-location", "EPSG:32632", "--exec", "bash", str(path)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]


@pytest.mark.skipif(GRASS is None, reason="GRASS GIS (grass-core) is not installed")
@pytest.mark.parametrize("size, flag", [(8, ""), (16, "-k")])
def test_matches_grass_r_cost_and_r_path_follows_our_directions(tmp_path, size, flag):
    rng = np.random.default_rng(size)
    friction = rng.uniform(0.3, 6.0, (40, 50))
    friction[rng.random(friction.shape) < 0.05] = -1
    friction[:2, :2] = friction[-2:, -2:] = 1.0
    raster = write_raster(tmp_path / "friction.tif", friction, nodata=-1.0, dtype="float64")
    start = (ORIGIN[0] + 5, ORIGIN[1] - 5)
    goal = (ORIGIN[0] + 495, ORIGIN[1] - 395)
    done = run("plan", raster, "--cost-surface", "--start", "%r,%r" % start, "--goal",
               "%r,%r" % goal, "-n", size, "--no-refine", "--no-relax", "-o",
               tmp_path / "path.geojson", "--cost-raster", tmp_path / "cost.tif",
               "--direction-raster", tmp_path / "dir.tif", "--direction-format", "grass")
    assert done.returncode == 0, done.stderr
    grass(tmp_path, f"""
r.in.gdal -o input=friction.tif output=friction --quiet
g.region raster=friction
r.cost {flag} input=friction output=gcost outdir=gdir start_coordinates={start[0]},{start[1]} --quiet
r.out.gdal -c input=gcost output=gcost.tif format=GTiff type=Float64 --quiet
r.out.gdal -c input=gdir output=gdir.tif format=GTiff type=Float32 --quiet
r.in.gdal -o input=dir.tif output=ourdir --quiet
r.path input=ourdir format=degree raster_path=rpath start_coordinates={goal[0]},{goal[1]} --quiet
r.out.gdal -c input=rpath output=rpath.tif format=GTiff type=Int32 --quiet
""")
    ours, theirs = read(tmp_path / "cost.tif"), read(tmp_path / "gcost.tif")
    with rasterio.open(tmp_path / "gcost.tif") as src:
        theirs = np.where(src.read_masks(1) > 0, theirs, np.nan)
    # r.cost charges per cell width (10 m), anisonav per metre
    assert np.array_equal(np.isnan(ours), np.isnan(theirs))
    np.testing.assert_allclose(ours[np.isfinite(ours)] / 10.0, theirs[np.isfinite(theirs)],
                               rtol=1e-12)
    with rasterio.open(tmp_path / "gdir.tif") as src:
        grass_dir = np.where(src.read_masks(1) > 0, src.read(1), np.nan)
    np.testing.assert_array_equal(read(tmp_path / "dir.tif"), grass_dir)
    with rasterio.open(tmp_path / "rpath.tif") as src:
        on_path = src.read_masks(1) > 0
    cells = walk(read(tmp_path / "dir.tif"), (39, 49))
    assert cells[-1] == (0, 0)
    assert set(zip(*np.nonzero(on_path))) == set(cells)
