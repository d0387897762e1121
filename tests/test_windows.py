"""Windowed reading and planning: the same results as reading the whole raster."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rasterio
from affine import Affine

from anisonav import Planner, compile_field, parse_legend
from anisonav.app.windowed import plan_on_windows
from anisonav.errors import MemoryLimitError
from anisonav.io.raster import read_labels
from anisonav.io.windows import WindowedRaster
from anisonav.search.astar.windowed import Window

LEGEND = """\
units:
  - {value: 1, name: road, anisotropy: isotropic, eigenvalue: 1}
  - {value: 2, name: field, anisotropy: weak, eigenvalues: [9, 4], azimuth: 30}
  - {value: 3, name: scrub, anisotropy: isotropic, eigenvalue: 6.25}
  - {value: 9, name: wall, impassable: true}
"""
TRANSFORM = Affine(5, 0, 600000, 0, -5, 5000000)


def road_map(shape, seed=7):
    rng = np.random.default_rng(seed)
    parcels = rng.choice([2, 3], size=(shape[0] // 16 + 1, shape[1] // 16 + 1))
    labels = np.kron(parcels, np.ones((16, 16), np.uint8))[: shape[0], : shape[1]].astype(np.uint8)
    labels[7::61, :] = 1
    labels[:, 11::53] = 1
    return labels


def write(path, labels, tiled=True):
    profile = dict(driver="GTiff", width=labels.shape[1], height=labels.shape[0], count=1,
                   dtype=labels.dtype, transform=TRANSFORM, crs="EPSG:32632", compress="deflate")
    if tiled:
        profile.update(tiled=True, blockxsize=64, blockysize=64)
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(labels[None])
    return path


@pytest.mark.parametrize("tiled", [True, False])
def test_windowed_reads_equal_in_memory_reads(tmp_path, tiled):
    labels = road_map((150, 170))
    path = write(tmp_path / "map.tif", labels, tiled)
    whole = read_labels(path)
    with WindowedRaster(path) as raster:
        assert raster.shape == whole.shape
        for w in (Window(0, 150, 0, 170), Window(13, 77, 40, 169), Window(149, 150, 0, 1)):
            assert np.array_equal(raster.read(w), whole.labels[w.row0:w.row1, w.col0:w.col1])
            t = raster.window_transform(w)
            assert t * (0, 0) == whole.transform * (w.col0, w.row0)


def test_windowed_reads_from_a_vrt(tmp_path):
    labels = road_map((90, 100))
    tif = write(tmp_path / "map.tif", labels)
    vrt = tmp_path / "map.vrt"
    subprocess.run([sys.executable, "-c", (
        "import rasterio; from rasterio.vrt import WarpedVRT; from rasterio.shutil import copy\n"
        f"src = rasterio.open({str(tif)!r})\n"
        f"copy(WarpedVRT(src), {str(vrt)!r}, driver='VRT')")], check=True)
    with WindowedRaster(vrt) as raster:
        assert np.array_equal(raster.read(Window(10, 60, 20, 90)), labels[10:60, 20:90])


def plan_both(path, labels, start, goals, **kwargs):
    legend = parse_legend(LEGEND)
    out = plan_on_windows(path, legend, start, goals, refine=False, **kwargs)
    field = compile_field(labels, legend, transform=TRANSFORM, crs=rasterio.crs.CRS.from_epsg(32632))
    full = Planner(field, 32, heuristic="margin", refine=False).plan(start, goals)
    return out, full


@pytest.mark.parametrize("ellipse", [True, False])
def test_windowed_plan_matches_the_whole_raster(tmp_path, ellipse):
    labels = road_map((300, 320))
    path = write(tmp_path / "map.tif", labels)
    start, goals = (140, 150), [(170, 190), (120, 175)]
    out, full = plan_both(path, labels, start, goals, margin=30, ellipse=ellipse)
    assert out.window.cells < labels.size  # a true window
    assert out.certified and out.certificate == ("ellipse" if ellipse else "band")
    for a, b in zip(out.result.paths, full.paths):
        assert a.cost == pytest.approx(b.cost, rel=1e-9)
        assert a.cells[0].tolist() == list(start) and a.cells[-1].tolist() == list(b.goal)
        np.testing.assert_allclose(a.xy, b.xy)  # map coordinates of the whole raster


@pytest.mark.parametrize("transform", [TRANSFORM, Affine(2, 0, 0, 0, -3, 0),
                                       Affine.rotation(25) * Affine.scale(4, -4)])
def test_no_path_within_its_bound_leaves_the_ellipse_window(transform):
    """The certificate itself: every cell on some path of reduced cost ≤ U (cost from the start
    plus cost to the goal ≤ U, whole-raster searches) lies in ``ellipse_window``'s box, for U
    the optimum and beyond; and without the wall the box is a true window."""
    from anisonav.search.astar.ellipse import ellipse_window, least_rate

    labels = road_map((160, 170), seed=3)
    labels[60:64, 20:150] = 9
    field = compile_field(labels, parse_legend(LEGEND), transform=transform)
    planner = Planner(field, 16, refine=False)
    assert not planner.potential.any()  # symmetric costs: the cost to the goal is a search from it
    rate = least_rate(field, planner.tables, planner.potential)
    assert 0 < rate <= planner.margin
    start, goal = (40, 45), (100, 120)
    from_start = planner.search([start], [])[0]
    to_goal = planner.search([goal], [])[0]
    best = from_start[goal]
    for factor in (1.0, 1.3, 2.0):
        upper = best * factor
        row0, row1, col0, col1 = ellipse_window(start, [goal], [upper], rate,
                                                field.jacobians[0], field.shape)
        rows, cols = np.nonzero(from_start + to_goal <= upper)
        assert rows.min() >= row0 and rows.max() < row1
        assert cols.min() >= col0 and cols.max() < col1
    # Without the wall the optimum hugs the straight line: a box well inside the raster.
    free = compile_field(road_map((160, 170), seed=3), parse_legend(LEGEND), transform=transform)
    best = Planner(free, 16, refine=False).plan(start, [goal]).paths[0].graph_cost
    row0, row1, col0, col1 = ellipse_window(start, [goal], [best], rate, free.jacobians[0],
                                            free.shape)
    assert (row1 - row0) * (col1 - col0) < 0.8 * labels.size  # 0.70 when written


def test_a_corridor_that_must_grow_around_a_long_wall(tmp_path):
    """The straight way is walled off: the first window holds no path (it doubles until one
    fits), then the ellipse of that path's cost holds the detour round the wall's end; growing
    windows get there by their certificate."""
    labels = road_map((260, 300))
    labels[130, :285] = 9  # a wall with a gap at its east end only
    path = write(tmp_path / "map.tif", labels)
    start, goal = (115, 60), (145, 70)
    for ellipse in (True, False):
        out, full = plan_both(path, labels, start, [goal], margin=10, ellipse=ellipse)
        assert out.windows > 1
        assert out.result.paths[0].cost == pytest.approx(full.paths[0].cost, rel=1e-9)
        assert out.result.paths[0].cells[:, 1].max() >= 285  # it went round the end of the wall


def test_a_window_beyond_the_memory_limit_is_refused(tmp_path):
    labels = road_map((200, 200))
    path = write(tmp_path / "map.tif", labels)
    with pytest.raises(MemoryLimitError, match="--max-memory"):
        plan_on_windows(path, parse_legend(LEGEND), (10, 10), [(190, 190)], max_memory=10_000)


def test_cli_plans_a_large_raster_on_a_window(tmp_path):
    """``--max-memory`` below the whole raster: the same GeoJSON cost as the whole-raster plan;
    too little for the window: a one-line error and exit 1."""
    labels = road_map((300, 320))
    path = write(tmp_path / "map.tif", labels)
    legend = tmp_path / "legend.yaml"
    legend.write_text(LEGEND)
    exe = str(Path(sys.executable).with_name("anisonav"))
    base = [exe, "plan", str(path), "--legend", str(legend), "--pixel", "--start", "150,140",
            "--goal", "190,170", "--no-refine"]
    whole = subprocess.run(base, capture_output=True, text=True, check=True)
    small = subprocess.run(base + ["--max-memory", "1.5M"], capture_output=True, text=True,
                           check=True)
    cost = [json.loads(p.stdout)["features"][0]["properties"]["cost"] for p in (whole, small)]
    assert cost[0] == pytest.approx(cost[1], rel=1e-9)
    tiny = subprocess.run(base + ["--max-memory", "20K"], capture_output=True, text=True)
    assert tiny.returncode == 1 and "--max-memory" in tiny.stderr
    assert "Traceback" not in tiny.stderr and len(tiny.stderr.strip().splitlines()) == 1
    png = subprocess.run(base + ["--max-memory", "1.5M", "--png", str(tmp_path / "o.png")],
                         capture_output=True, text=True)
    assert png.returncode == 2 and "--png" in png.stderr
    bad = subprocess.run(base + ["--max-memory", "lots"], capture_output=True, text=True)
    assert bad.returncode == 2 and "max_memory" in bad.stderr
