"""Arc-slope cost models (issue 14): r.walk, Tobler on arcs, ArcGIS's vertical-factor table.

Oracles written here from the models' definitions (GRASS's r.walk manual and source, Tobler
1993, ArcGIS's VfTable): an explicit graph of r.walk's 8 or 16 neighbours whose weights are
computed cell by cell in plain Python, searched by scipy.  The friction is averaged as r.walk
averages it: the two cells of an orthogonal or diagonal move, the four cells of a knight's move
(its two neighbours along the way).
"""
from __future__ import annotations

import json
import math
import shutil
import subprocess

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import NegativeCycleError, bellman_ford, dijkstra

from anisonav import NegativeLoopError, Planner, parse_legend
from anisonav.errors import LegendError
from anisonav.terrain.compile import compile_terrain_field

RES = 10.0
WALK = (0.72, 6.0, 1.9998, -1.9998)
ORTHO_DIAG = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]
KNIGHTS = [(2, 1), (2, -1), (-2, 1), (-2, -1), (1, 2), (1, -2), (-1, 2), (-1, -2)]


def friction_cells(dc, dr):
    """The cells (dcol, drow) r.walk averages the friction of, origin first."""
    if abs(dc) + abs(dr) <= 2 and max(abs(dc), abs(dr)) == 1:
        return [(0, 0), (dc, dr)]
    if abs(dc) == 2:
        return [(0, 0), (dc // 2, 0), (dc // 2, dr), (dc, dr)]
    return [(0, 0), (0, dr // 2), (dc, dr // 2), (dc, dr)]


def rwalk_time(dh, dist, a, b, c, d, slope_factor):
    if dh / dist >= 0:
        t = dh * b
    elif dh / dist < slope_factor:
        t = dh * d
    else:
        t = dh * c
    return t + a * dist


def tobler_time(dh, dist):
    speed_kmh = 6.0 * math.exp(-3.5 * abs(dh / dist + 0.05))
    return dist / (speed_kmh / 3.6)


def vf_factor(table, angle):
    angles = [a for a, _ in table]
    if not angles[0] <= angle <= angles[-1]:
        return math.inf
    for (a0, f0), (a1, f1) in zip(table, table[1:]):
        if a0 <= angle <= a1:
            return f0 + (f1 - f0) * (angle - a0) / (a1 - a0)
    raise AssertionError


def explicit_graph(friction, dem, size, arc_cost):
    """CSR graph of the 8/16 neighbours; ``arc_cost(dh, dist, mean_friction)`` or None."""
    rows, cols = dem.shape
    offsets = ORTHO_DIAG + (KNIGHTS if size == 16 else [])
    src, dst, wts = [], [], []
    for r in range(rows):
        for c in range(cols):
            for dc, dr in offsets:
                r2, c2 = r + dr, c + dc
                if not (0 <= r2 < rows and 0 <= c2 < cols):
                    continue
                cells = friction_cells(dc, dr)
                mean = sum(friction[r + y, c + x] for x, y in cells) / len(cells)
                w = arc_cost(float(dem[r2, c2] - dem[r, c]), RES * math.hypot(dc, dr), mean)
                if w is None:
                    continue
                src.append(r * cols + c)
                dst.append(r2 * cols + c2)
                wts.append(w if w != 0 else 1e-300)
    n = rows * cols
    return csr_matrix((wts, (src, dst)), shape=(n, n))


def terrain_map(seed, rows=9, cols=11, relief=4.0):
    rng = np.random.default_rng(seed)
    labels = rng.integers(1, 4, size=(rows, cols))
    dem = rng.normal(0.0, relief, size=(rows, cols)).cumsum(axis=1) + rng.normal(
        0.0, relief, size=(rows, 1))
    return labels, dem


UNIT_COSTS = {1: 0.5, 2: 1.25, 3: 3.0}  # friction: seconds per metre, per unit


def field_of(labels, dem, slope_model: str):
    units = "\n".join(f" - {{value: {v}, name: f{v}, anisotropy: isotropic, cost: {c}}}"
                      for v, c in UNIT_COSTS.items())
    legend = parse_legend(f"terrain: {{dem: dem.tif}}\nslope_model: {slope_model}\nunits:\n{units}")
    from affine import Affine

    return compile_terrain_field(labels, legend, dem=dem,
                                 transform=Affine(RES, 0, 0, 0, -RES, 0))


def friction_of(labels):
    return np.vectorize(UNIT_COSTS.get)(labels).astype(float)


def compare(planner, graph, start, cols, scale=1.0):
    expected = dijkstra(graph, indices=start[0] * cols + start[1])
    got = planner.cost_to_go(start).cost.reshape(-1)
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-10 * scale)
    return expected


@pytest.mark.parametrize("size", [8, 16])
@pytest.mark.parametrize("seed,coeff,slope_factor,lam", [
    (1, WALK, -0.2125, 1.0), (2, (1.0, 4.0, 0.5, -3.0), -0.1, 0.4), (3, WALK, -0.2125, 0.0)])
def test_rwalk_matches_its_formula_on_an_explicit_graph(size, seed, coeff, slope_factor, lam):
    labels, dem = terrain_map(seed)
    friction = friction_of(labels)
    model = (f"{{model: r.walk, walk_coeff: {list(coeff)}, slope_factor: {slope_factor}, "
             f"lambda: {lam}}}")
    planner = Planner(field_of(labels, dem, model), neighbourhood=size, refine=False)
    assert planner.method == "dijkstra"
    graph = explicit_graph(friction, dem, size, lambda dh, dist, f: rwalk_time(
        dh, dist, *coeff, slope_factor) + lam * f * dist)
    gradients = np.diff(dem, axis=1).ravel() / RES
    assert (gradients > 0).any() and (gradients < slope_factor).any() and (
        (gradients < 0) & (gradients >= slope_factor)).any()  # every regime of the formula
    expected = compare(planner, graph, (4, 5), labels.shape[1], scale=1e3)
    # Paths: cost = the units' shares (λ × friction) + the walking time (slope_cost).
    goals = [(0, 0), (8, 10), (0, 10)]
    for path in planner.plan((4, 5), goals).paths:
        assert path.cost == pytest.approx(expected[path.goal[0] * 11 + path.goal[1]], rel=1e-10)
        units = sum(s.cost for s in path.per_unit.values())
        assert units + path.slope_cost == pytest.approx(path.cost, rel=1e-12)


def test_rwalk_without_a_height_potential_runs_label_correcting():
    """Steep descents that gain more time than a climb costs (d > b): no potential α·h keeps
    every arc ≥ 0; the label-correcting search is exact (no loop on this gentle map)."""
    labels, _ = terrain_map(5)
    rng = np.random.default_rng(5)
    # A ramp of gradient 2 (and a little noise): α ≤ b + a/2 and α ≥ d − a/2 cannot both
    # hold, yet climbing H costs more than (d − b)·H comes back, so no loop gains.
    dem = 20.0 * np.arange(11)[None, :] + rng.uniform(0, 0.5, size=(9, 11))
    coeff = (0.72, 0.5, 0.3, 1.5)
    model = f"{{model: r.walk, walk_coeff: {list(coeff)}}}"
    planner = Planner(field_of(labels, dem, model), neighbourhood=8, refine=False)
    graph = explicit_graph(friction_of(labels), dem, 8, lambda dh, dist, f: rwalk_time(
        dh, dist, *coeff, -0.2125) + f * dist)
    assert (graph.data < 0).any()
    try:
        expected = bellman_ford(graph, indices=4 * 11 + 5)
    except NegativeCycleError:
        pytest.fail("the test map should hold no negative loop")
    assert planner.method == "label-correcting"
    np.testing.assert_allclose(planner.cost_to_go((4, 5)).cost.reshape(-1), expected,
                               rtol=1e-10, atol=1e-8)


def test_rwalk_negative_loop_is_reported():
    labels, dem = terrain_map(6)
    dem[:, 5:] += 300.0  # a cliff: down it with d > 0 gains more than the climb costs
    planner = Planner(field_of(labels, dem, "{model: r.walk, walk_coeff: [0.72, 1, 1, 5]}"),
                      neighbourhood=8, refine=False)
    graph = explicit_graph(friction_of(labels), dem, 8, lambda dh, dist, f: rwalk_time(
        dh, dist, 0.72, 1, 1, 5, -0.2125) + f * dist)
    with pytest.raises(NegativeCycleError):
        bellman_ford(graph, indices=0)
    with pytest.raises(NegativeLoopError) as info:
        planner.plan((0, 0), [(8, 10)])
    assert info.value.cost < 0


@pytest.mark.parametrize("lam", [0.0, 1.0])
def test_tobler_on_arcs_matches_its_formula(lam):
    labels, dem = terrain_map(11, relief=2.5)
    planner = Planner(field_of(labels, dem, f"{{model: tobler, lambda: {lam}}}"),
                      neighbourhood=16, refine=False)
    assert planner.method == "dijkstra"
    graph = explicit_graph(friction_of(labels), dem, 16,
                           lambda dh, dist, f: tobler_time(dh, dist) + lam * f * dist)
    compare(planner, graph, (2, 3), labels.shape[1], scale=1e3)


TABLE = [(-40.0, 3.0), (-10.0, 0.8), (0.0, 1.0), (20.0, 2.5), (35.0, 6.0)]


@pytest.mark.parametrize("surface", [False, True])
def test_vertical_factor_table_matches_its_definition(surface):
    labels, dem = terrain_map(21, relief=5.0)
    table = json.dumps([list(e) for e in TABLE])
    planner = Planner(field_of(labels, dem, f"{{model: vertical_factor, table: {table}, "
                                            f"surface_distance: {str(surface).lower()}}}"),
                      neighbourhood=8, refine=False)

    def cost(dh, dist, f):
        factor = vf_factor(TABLE, math.degrees(math.atan(dh / dist)))
        if factor == math.inf:
            return None  # outside the table: no move
        return factor * f * dist * (math.hypot(1.0, dh / dist) if surface else 1.0)

    graph = explicit_graph(friction_of(labels), dem, 8, cost)
    assert graph.nnz < 8 * labels.size - 2 * (labels.shape[0] + labels.shape[1]) * 3  # cut arcs
    compare(planner, graph, (4, 5), labels.shape[1], scale=1e3)


def test_single_start_plans_without_a_slope_model_are_unchanged():
    """A legend without slope_model takes the tables' kernels (variant without the model)."""
    labels, dem = terrain_map(1)
    units = "\n".join(f" - {{value: {v}, name: f{v}, anisotropy: isotropic, cost: {c}}}"
                      for v, c in UNIT_COSTS.items())
    plain = Planner(compile_terrain_field(labels, parse_legend(f"units:\n{units}"), dem=dem),
                    neighbourhood=8)
    assert plain.slope is None and plain.variant[2] == 0


@pytest.mark.parametrize("text,message", [
    ("slope_model: {model: r.wlak}", "did you mean 'r.walk'"),
    ("slope_model: {model: tobler, walk_coeff: [1, 2, 3, 4]}", "not a parameter of model tobler"),
    ("slope_model: {model: r.walk, walk_coeff: [1, 2, 3]}", "4 numbers"),
    ("slope_model: {model: r.walk, lambda: -1}", "must be ≥ 0"),
    ("slope_model: {model: vertical_factor}", "needs a 'table'"),
    ("slope_model: {model: vertical_factor, table: [[0, 1], [0, 2]]}", "increase strictly"),
    ("slope_model: {walk_coeff: [1, 2, 3, 4]}", "missing 'model'"),
    ("slope_model: r.walk", "must be a mapping"),
])
def test_bad_slope_models_are_refused_with_their_line(text, message):
    with pytest.raises(LegendError) as info:
        parse_legend("terrain: {dem: d.tif}\n" + text + "\nunits: [{value: 1, name: g, "
                     "anisotropy: isotropic, cost: 1}]")
    assert message in str(info.value) and "<string>:2:" in str(info.value)


def test_cli_slope_model_needs_a_dem_and_plans_with_one(tmp_path):
    from affine import Affine
    from conftest import write_raster

    labels, dem = terrain_map(3, rows=20, cols=25)
    write_raster(tmp_path / "map.tif", labels.astype(np.uint8),
                 transform=Affine(RES, 0, 500000, 0, -RES, 4000000))
    write_raster(tmp_path / "dem.tif", dem.astype(np.float32),
                 transform=Affine(RES, 0, 500000, 0, -RES, 4000000), dtype="float32")
    units = "".join(f" - {{value: {v}, name: f{v}, anisotropy: isotropic, cost: {c}}}\n"
                    for v, c in UNIT_COSTS.items())
    (tmp_path / "walk.yaml").write_text(f"slope_model: {{model: r.walk}}\nunits:\n{units}")
    exe = shutil.which("anisonav", path=str(__import__("pathlib").Path(
        __import__("sys").executable).parent))
    args = [exe, "plan", "map.tif", "--legend", "walk.yaml", "--pixel", "--start", "2,2",
            "--goal", "20,15", "-n", "16", "-o", "p.geojson"]
    run = subprocess.run(args, capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 2 and "needs a DEM" in run.stderr
    assert not (tmp_path / "p.geojson").exists()
    run = subprocess.run(args + ["--dem", "dem.tif"], capture_output=True, text=True,
                         cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    props = json.loads((tmp_path / "p.geojson").read_text())["features"][0]["properties"]
    assert props["slope_cost"] > 0 and props["refine"] is True
    assert props["cost"] <= props["graph_cost"] * (1 + 1e-12)
    assert props["cost"] == pytest.approx(props["slope_cost"] + sum(
        u["cost"] for u in props["units"].values()), rel=1e-12)


# -- GRASS r.walk run for real (skipped when GRASS is not installed) -----------------------------

def _grass():
    return shutil.which("grass")


@pytest.mark.skipif(_grass() is None, reason="GRASS GIS is not installed")
@pytest.mark.parametrize("knight", [False, True])
def test_rwalk_of_grass_cell_for_cell(tmp_path, knight):
    """r.walk's cumulative cost raster against anisonav's, on the same DEM and friction."""
    import rasterio
    from affine import Affine
    from conftest import write_raster

    labels, dem = terrain_map(31, rows=30, cols=40, relief=2.0)
    transform = Affine(RES, 0, 500000, 0, -RES, 4000000)
    friction = friction_of(labels)
    write_raster(tmp_path / "friction.tif", friction.astype(np.float64), transform=transform,
                 dtype="float64")
    write_raster(tmp_path / "dem.tif", dem.astype(np.float64), transform=transform,
                 dtype="float64")
    starts = [(12, 17), (25, 3), (2, 36)]  # row, col
    coordinates = ",".join("%r,%r" % (transform * (c + 0.5, r + 0.5)) for r, c in starts)
    flag = "-k" if knight else ""
    script = f"""set -e
r.in.gdal input={tmp_path}/dem.tif output=dem --quiet
r.in.gdal input={tmp_path}/friction.tif output=friction --quiet
g.region raster=dem
r.walk {flag} elevation=dem friction=friction output=walk nearest=near \
    start_coordinates={coordinates} --quiet
r.out.gdal input=walk output={tmp_path}/walk.tif type=Float64 --quiet
r.out.gdal input=near output={tmp_path}/near.tif type=Int32 --quiet
"""
    (tmp_path / "run.sh").write_text(script)
    location = tmp_path / "loc"
    run = subprocess.run([_grass(), "-c", str(tmp_path / "dem.tif"), str(location), "-e"],
                         capture_output=True, text=True)
    if run.returncode != 0:
        pytest.skip(f"GRASS cannot create a location: {run.stderr.strip()[:200]}")
    run = subprocess.run([_grass(), str(location / "PERMANENT"), "--exec", "bash",
                          str(tmp_path / "run.sh")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    with rasterio.open(tmp_path / "walk.tif") as src:
        theirs = src.read(1)
    with rasterio.open(tmp_path / "near.tif") as src:
        near = src.read(1)
    planner = Planner(field_of(labels, dem, "{model: r.walk}"), neighbourhood=16 if knight else 8,
                      refine=False)
    ctg = planner.cost_to_go(starts=starts)
    np.testing.assert_allclose(ctg.cost, theirs, rtol=1e-9, atol=1e-9)
    # r.walk's nearest= numbers start points from 1, in the order given.
    assert np.array_equal(ctg.allocation + 1, near)
