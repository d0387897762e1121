"""``--start-raster`` (GRASS ``r.cost start_raster=``), and ``check`` / ``compile`` with
``--cost-surface`` and several starts.  Oracles: scipy's Dijkstra from every start on the
explicit graph of tests/test_cost_inputs.py, and the squared friction itself for ``compile``."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rasterio
from conftest import write_raster
from rasterio.transform import from_origin
from scipy.sparse.csgraph import dijkstra
from test_cost_inputs import frictions, isotropic, oracle_graph
from test_directions import GRASS, grass

CLI = [str(Path(sys.executable).with_name("anisonav"))]


def run(*args, cwd=None):
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True, cwd=cwd)


def read(path):
    with rasterio.open(path) as src:
        return src.read()


@pytest.fixture
def friction(tmp_path):
    costs = frictions(8)
    raster = write_raster(tmp_path / "friction.tif", np.where(np.isnan(costs), -1, costs),
                          nodata=-1.0, dtype="float64")
    return costs, raster


def start_cells(costs, count=4, seed=1):
    rng = np.random.default_rng(seed)
    passable = np.argwhere(np.isfinite(costs))
    return sorted(map(tuple, passable[rng.choice(len(passable), count, replace=False)].tolist()))


def test_start_raster_is_its_cells_as_starts(tmp_path, friction):
    costs, raster = friction
    cells = start_cells(costs)
    marks = np.full(costs.shape, -9999.0, np.float32)
    for i, (r, c) in enumerate(cells):
        marks[r, c] = 0.0 if i == 0 else 100 + i  # 0 is a value, as in r.cost
    write_raster(tmp_path / "starts.tif", marks, nodata=-9999.0)
    done = run("plan", raster, "--cost-surface", "-n", "16", "--start-raster", "starts.tif",
               "--cost-raster", "c.tif", "--allocation-raster", "a.tif", "--pixel", "--goal",
               "16,13", "-o", "r.geojson", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    graph = oracle_graph(isotropic(costs), 16)
    cols = costs.shape[1]
    each = np.vstack([dijkstra(graph, indices=r * cols + c) for r, c in cells])
    best = each.min(axis=0).reshape(costs.shape)
    got = read(tmp_path / "c.tif")[0]
    finite = np.isfinite(best)
    assert np.array_equal(np.isnan(got), ~finite)
    np.testing.assert_allclose(got[finite], best[finite], rtol=1e-12)
    # the same as the cells given as --start in row-major order: the same bytes
    given = sum((["--start", f"{c},{r}"] for r, c in cells), [])
    same = run("plan", raster, "--cost-surface", "-n", "16", *given, "--cost-raster", "c2.tif",
               "--allocation-raster", "a2.tif", "--pixel", "--goal", "16,13", "-o",
               "s.geojson", cwd=tmp_path)
    assert same.returncode == 0, same.stderr
    for a, b in (("c.tif", "c2.tif"), ("a.tif", "a2.tif"), ("r.geojson", "s.geojson")):
        assert (tmp_path / a).read_bytes() == (tmp_path / b).read_bytes(), a


def nearest_values(costs, cells, values, size):
    """The value of each cell's nearest start by scipy's Dijkstra from every start, and where
    two starts tie (which either search may pick)."""
    graph = oracle_graph(isotropic(costs), size)
    cols = costs.shape[1]
    each = np.vstack([dijkstra(graph, indices=r * cols + c) for r, c in cells])
    best = each.min(axis=0)
    ties = (np.isclose(each, best, rtol=1e-12, atol=0) & np.isfinite(best)).sum(axis=0) > 1
    nearest = np.asarray(values)[each.argmin(axis=0)]
    return nearest.reshape(costs.shape), ~np.isfinite(best).reshape(costs.shape), \
        ties.reshape(costs.shape)


@pytest.mark.parametrize("dtype, nodata, values", [
    ("uint16", 65535, [0, 7, 300, 12]), ("int32", -1, [-5, 0, 70000, 3]),
    ("float32", -9999.0, [0.5, -2.25, 10.0, 3.75])])
def test_allocation_values_are_the_start_rasters_own(tmp_path, friction, dtype, nodata, values):
    costs, raster = friction
    cells = start_cells(costs)
    marks = np.full(costs.shape, nodata, dtype)
    for (r, c), value in zip(cells, values):
        marks[r, c] = value
    write_raster(tmp_path / "starts.tif", marks, nodata=nodata, dtype=dtype)
    done = run("plan", raster, "--cost-surface", "-n", "16", "--start-raster", "starts.tif",
               "--allocation-raster", "a.tif", "--allocation-values", "start-raster",
               cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    with rasterio.open(tmp_path / "a.tif") as src:
        assert (src.dtypes[0], src.nodata) == (dtype, nodata)
        got = src.read(1)
    expected, unreached, ties = nearest_values(costs, cells, values, 16)
    assert np.array_equal(got == nodata, unreached)
    assert not ties[~unreached].all()  # the check below compares cells
    np.testing.assert_array_equal(got[~unreached & ~ties], expected[~unreached & ~ties])


@pytest.mark.parametrize("extra", [["--start", "3,2"], ["--starts", "s.csv"]])
def test_allocation_values_of_a_start_raster_need_only_its_starts(tmp_path, friction, extra):
    costs, raster = friction
    marks = np.full(costs.shape, 255, np.uint8)
    marks[2, 3] = 4
    write_raster(tmp_path / "starts.tif", marks, nodata=255)
    (tmp_path / "s.csv").write_text("x,y\n500035,4999975\n")
    done = run("plan", raster, "--cost-surface", "--start-raster", "starts.tif", *extra,
               "--allocation-raster", "a.tif", "--allocation-values", "start-raster",
               cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert "--allocation-values start-raster" in done.stderr and "--start-raster only" \
        in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr
    assert not (tmp_path / "a.tif").exists()


@pytest.mark.skipif(GRASS is None, reason="GRASS GIS (grass-core) is not installed")
@pytest.mark.parametrize("size, flag", [(8, ""), (16, "-k")])
def test_allocation_matches_grass_r_cost_nearest(tmp_path, friction, size, flag):
    costs, raster = friction
    cells = start_cells(costs, 5, seed=size)
    marks = np.full(costs.shape, 0, np.int32)
    for i, (r, c) in enumerate(cells):
        marks[r, c] = 10 * (i + 1)
    write_raster(tmp_path / "starts.tif", marks, nodata=0, dtype="int32")
    done = run("plan", raster, "--cost-surface", "-n", size, "--start-raster", "starts.tif",
               "--allocation-raster", "a.tif", "--allocation-values", "start-raster",
               cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    grass(tmp_path, f"""
r.in.gdal -o input={raster} output=friction --quiet
r.in.gdal -o input=starts.tif output=starts --quiet
g.region raster=friction
r.cost {flag} input=friction output=gcost nearest=gnear start_raster=starts --quiet
r.out.gdal -c input=gnear output=gnear.tif format=GTiff type=Int32 nodata=0 --quiet
""")
    with rasterio.open(tmp_path / "gnear.tif") as src:
        theirs = np.where(src.read_masks(1) > 0, src.read(1), 0)
    ours = read(tmp_path / "a.tif")[0]
    _, unreached, ties = nearest_values(costs, cells, [10 * (i + 1) for i in range(5)], size)
    assert np.array_equal(ours == 0, unreached)
    compared = ~unreached & ~ties & np.isfinite(costs)  # r.cost leaves nodata cells null
    assert compared.sum() > 150
    np.testing.assert_array_equal(ours[compared], theirs[compared])


@pytest.mark.parametrize("make, words", [
    (lambda shape: (np.ones(shape, np.uint8), {}), "every cell holds a value"),
    (lambda shape: (np.full(shape, 255, np.uint8), {"nodata": 255}), "no cell holds a value"),
    (lambda shape: (np.zeros((shape[0] - 1, shape[1]), np.uint8), {"nodata": 255}),
     "must be on the same grid"),
    (lambda shape: (np.zeros(shape, np.uint8), {"nodata": 255,
                                               "transform": from_origin(500005, 5e6, 10, 10)}),
     "transform"),
])
def test_bad_start_rasters_one_line_exit_2_nothing_written(tmp_path, friction, make, words):
    costs, raster = friction
    values, kwargs = make(costs.shape)
    write_raster(tmp_path / "s.tif", values, **kwargs)
    done = run("plan", raster, "--cost-surface", "--start-raster", "s.tif", "--pixel", "--goal",
               "16,13", "-o", "p.geojson", cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert words in done.stderr and "s.tif" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr
    assert not (tmp_path / "p.geojson").exists()


def test_a_start_raster_cell_that_is_impassable_is_named(tmp_path, friction):
    costs, raster = friction
    hole = tuple(np.argwhere(np.isnan(costs))[0].tolist())
    marks = np.full(costs.shape, 255, np.uint8)
    marks[hole] = 1
    marks[2, 3] = 1
    write_raster(tmp_path / "s.tif", marks, nodata=255)
    done = run("plan", raster, "--cost-surface", "--start-raster", "s.tif", "--pixel", "--goal",
               "16,13", cwd=tmp_path)
    assert done.returncode == 2
    assert f"--start-raster s.tif {hole[1]},{hole[0]} (pixel COL,ROW) is in a nodata cell" \
        in done.stderr


# -- check and compile with --cost-surface ------------------------------------------------------

def test_check_a_cost_surface_with_several_starts(tmp_path, friction):
    costs, raster = friction
    cells = start_cells(costs, 2)
    given = sum((["--start", f"{c},{r}"] for r, c in cells), [])
    done = run("check", raster, "--cost-surface", "--pixel", *given, "--goal", "16,13", "-n",
               "8", "--no-refine")  # the graph's cost, as the oracle's
    assert done.returncode == 0, done.stdout + done.stderr
    finite = costs[np.isfinite(costs)]
    assert f"{finite.size} cells with a cost per metre: min {finite.min():.6g}" in done.stdout
    assert f"nodata: {int(np.isnan(costs).sum())} cells → impassable" in done.stdout
    graph = oracle_graph(isotropic(costs), 8)
    cols = costs.shape[1]
    each = [dijkstra(graph, indices=r * cols + c)[13 * cols + 16] for r, c in cells]
    line = next(t for t in done.stdout.splitlines() if t.startswith("--goal 16,13")
                and "reachable" in t)
    assert f"reachable from start {int(np.argmin(each))}, cost {min(each):.6g}" in line
    assert done.stdout.strip().endswith("verdict: ok")
    # a goal beyond max_cost: exit 3; a bad cost: exit 2, the cell named
    beyond = run("check", raster, "--cost-surface", "--pixel", *given, "--goal", "16,13",
                 "--max-cost", "1")
    assert beyond.returncode == 3 and "within max_cost 1" in beyond.stdout


def test_check_and_compile_refuse_a_legend_with_a_cost_surface(tmp_path, friction):
    costs, raster = friction
    legend = tmp_path / "l.yaml"
    legend.write_text("units: [{value: 1, name: a, anisotropy: isotropic, cost: 1}]\n")
    for command in (["check", raster], ["compile", raster, "-o", tmp_path / "f.tif"]):
        done = run(*command, "--cost-surface", "--legend", legend)
        assert done.returncode == 2 and "give no --legend" in done.stderr
        done = run(*command)
        assert done.returncode == 2 and "--cost-surface" in done.stderr
    assert not (tmp_path / "f.tif").exists()
    done = run("check", "--cost-surface")
    assert done.returncode == 2 and "needs a RASTER" in done.stderr
    bad = costs.copy()
    bad[4, 6] = -0.5  # (0 is a free cell, as r.cost takes it)
    write_raster(tmp_path / "bad.tif", np.where(np.isnan(bad), -1, bad), nodata=-1.0,
                 dtype="float64")
    done = run("check", tmp_path / "bad.tif", "--cost-surface")
    assert done.returncode == 2
    assert "cost -0.5 at cell (col 6, row 4)" in done.stdout and "Error:" in done.stderr


def test_compile_a_cost_surface_is_the_squared_friction(tmp_path, friction):
    costs, raster = friction
    out = tmp_path / "field.tif"
    done = run("compile", raster, "--cost-surface", "-o", out)
    assert done.returncode == 0, done.stderr
    with rasterio.open(out) as src:
        bands = dict(zip(src.descriptions, src.read()))
    data = np.isfinite(costs)
    np.testing.assert_allclose(bands["g11"][data], costs[data] ** 2, rtol=1e-15)
    np.testing.assert_array_equal(bands["g22"], bands["g11"])
    assert (bands["g12"][data] == 0).all()
    assert np.isnan(bands["g11"][~data]).all()
    for name in ("s11", "s12", "s22"):
        assert np.isnan(bands[name]).all()
    assert (bands["anisotropy"][data] == 0).all() and (bands["anisotropy"][~data] == 255).all()


@pytest.mark.parametrize("wall, code", [(True, 0), (False, 4)])
def test_check_looks_for_loops_from_every_start(tmp_path, wall, code):
    from test_engine_oracles import legend_yaml, two_slope_map

    specs, labels = two_slope_map(wall=wall)
    raster = write_raster(tmp_path / "slopes.tif", labels)
    (tmp_path / "l.yaml").write_text(legend_yaml(specs))
    done = run("check", raster, "-l", tmp_path / "l.yaml", "--pixel", "-n", "8", "--start", "0,0",
               "--start", "9,7", "--goal", "1,7")
    assert done.returncode == code, done.stdout + done.stderr
    if code:
        assert "FOUND reachable from any of the 2 starts" in done.stdout
    else:
        assert "none reachable from any of the 2 starts" in done.stdout
        assert "reachable from start 0" in done.stdout


def test_windowed_plans_refuse_several_starts_never_use_the_first(tmp_path, samples):
    """A raster planned on a window (--max-memory) takes one start: a start file or a start
    raster holding several is refused with the reason, exit 2, nothing written."""
    raster = samples / "hillside" / "hillside.tif"
    legend = samples / "hillside" / "legend.yaml"
    with rasterio.open(raster) as src:
        marks = np.zeros(src.shape, np.uint8)
        grid = dict(crs=src.crs, transform=src.transform)
    marks[70, 10] = marks[70, 70] = 1
    write_raster(tmp_path / "two.tif", marks, nodata=0, **grid)
    (tmp_path / "two.csv").write_text("col,row\n10,70\n70,70\n")
    for given in (["--start", "two.csv"], ["--start-raster", "two.tif"]):
        done = run("plan", raster, "-l", legend, "--pixel", *given, "--goal", "40,10",
                   "--max-memory", "1K", "-o", "w.geojson", cwd=tmp_path)
        assert done.returncode == 2, done.stderr
        assert "2 starts; a search here (a raster planned on a window, --max-memory) takes " \
               "one start" in done.stderr
        assert not (tmp_path / "w.geojson").exists()
