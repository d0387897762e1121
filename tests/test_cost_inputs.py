"""Per-cell costs from rasters (--cost-surface, cost: {raster: NAME}), --max-cost and optional
goals, against scipy.sparse.csgraph on graphs these tests build themselves."""
from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rasterio
from conftest import ORIGIN, clip_fraction, write_raster
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from anisonav import InputError, Planner, parse_legend
from anisonav.model.tensors import six_coefficients
from anisonav.terrain import compile_terrain_field
from anisonav.terrain.surface import cost_surface_field

CLI = [str(Path(sys.executable).with_name("anisonav"))]
PIXEL = 10.0  # metres: conftest's rasters
GRAPH = dict(relax=False, refine=False)


# -- the oracle: an explicit graph of the stencil's arcs, built here -----------------------------

def offsets(size):
    radius = {8: 1, 16: 2}[size]
    return [(m, n) for m in range(-radius, radius + 1) for n in range(-radius, radius + 1)
            if (m, n) != (0, 0) and math.gcd(m, n) == 1]


def oracle_graph(per_metre, size):
    """CSR graph: arc P→Q costs Σ over the cells it crosses of (length inside) × the cell's cost
    per metre of direction ĝ, ``per_metre(row, col, g)`` (None: impassable)."""
    rows, cols = len(per_metre), len(per_metre[0])
    src, dst, wts = [], [], []
    for r in range(rows):
        for c in range(cols):
            for dc, dr in offsets(size):
                r2, c2 = r + dr, c + dc
                if not (0 <= r2 < rows and 0 <= c2 < cols):
                    continue
                g = np.array([dc * PIXEL, -dr * PIXEL])  # east, north
                length, w = float(np.hypot(*g)), 0.0
                for rr in range(min(r, r2), max(r, r2) + 1):
                    for cc in range(min(c, c2), max(c, c2) + 1):
                        frac = clip_fraction((c, r), (c2, r2), (cc, rr))
                        if frac == 0:
                            continue
                        cost = per_metre[rr][cc]
                        if cost is None:
                            w = None
                            break
                        w += float(frac) * length * cost(g / length)
                    if w is None:
                        break
                if w is not None:
                    src.append(r * cols + c)
                    dst.append(r2 * cols + c2)
                    wts.append(w)
    n = rows * cols
    return csr_matrix((wts, (src, dst)), shape=(n, n))


def isotropic(costs):
    """``per_metre`` of a friction array (NaN: impassable)."""
    return [[None if np.isnan(v) else (lambda u, v=float(v): v) for v in row] for row in costs]


def oracle_field(graph, shape, start):
    return dijkstra(graph, indices=start[0] * shape[1] + start[1]).reshape(shape)


def frictions(seed, shape=(14, 17), holes=12):
    rng = np.random.default_rng(seed)
    costs = rng.uniform(0.2, 5.0, shape)
    costs[rng.integers(0, shape[0], holes), rng.integers(0, shape[1], holes)] = np.nan
    costs[2, 3] = 1.0  # the start
    return costs


def run(*args, **kwargs):
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True,
                          **kwargs)


def read(path):
    with rasterio.open(path) as src:
        return src.read()


# -- cost surfaces -----------------------------------------------------------------------------

@pytest.mark.parametrize("size", [8, 16])
@pytest.mark.parametrize("seed", [0, 1])
def test_cost_surface_matches_scipy(tmp_path, seed, size):
    costs = frictions(seed)
    raster = write_raster(tmp_path / "friction.tif", np.where(np.isnan(costs), -1, costs),
                          nodata=-1.0, dtype="float64")
    out = tmp_path / "cost.tif"
    done = run("plan", raster, "--cost-surface", "--pixel", "--start", "3,2", "--cost-raster",
               out, "-n", size)
    assert done.returncode == 0, done.stderr
    assert done.stdout == ""  # no goal: no GeoJSON
    got = read(out)[0]
    expected = oracle_field(oracle_graph(isotropic(costs), size), costs.shape, (2, 3))
    assert np.array_equal(np.isfinite(got), np.isfinite(expected))
    finite = np.isfinite(expected)
    np.testing.assert_allclose(got[finite], expected[finite], rtol=1e-12)


@pytest.mark.parametrize("size", [8, 16])
def test_cost_surface_of_uniform_patches_matches_scipy(size):
    """Patches of one friction: cells whose stencil box holds one friction take the searches'
    fast path (priced from their own friction, the box unread).  The field, from a start and as
    A* to goals, equals the oracle's, and the same costs given as six coefficients (which take
    no fast path) give the same field to rounding."""
    from anisonav.search.astar.bounded import uniform_friction_cells

    rng = np.random.default_rng(11)
    costs = np.kron(rng.uniform(0.5, 4.0, (4, 5)), np.ones((8, 8)))  # 32 × 40, patches of 8
    costs[rng.integers(0, 32, 8), rng.integers(0, 40, 8)] = np.nan
    costs[2, 3] = costs[2, 2]
    field = cost_surface_field(costs, nodata=np.nan)
    planner = Planner(field, size, **GRAPH)
    radius = {8: 1, 16: 2}[size]
    bits = uniform_friction_cells(field.unit_index, field.passable, field.coefficients, radius)
    assert np.unpackbits(bits, bitorder="little").sum() > 200  # the fast path is taken
    got = planner.cost_to_go((2, 3)).cost
    expected = oracle_field(oracle_graph(isotropic(costs), size), costs.shape, (2, 3)) / PIXEL
    finite = np.isfinite(expected)
    assert np.array_equal(np.isfinite(got), finite)
    np.testing.assert_allclose(got[finite], expected[finite], rtol=1e-12)
    tensors = dataclasses.replace(field, coefficients=six_coefficients(field.coefficients))
    tensors.coefficients[..., 1] = 1e-300  # not isotropic as given: no friction, no fast path
    np.testing.assert_allclose(Planner(tensors, size, **GRAPH).cost_to_go((2, 3)).cost[finite],
                               got[finite], rtol=1e-12)
    goals = [(31, 39), (12, 17), (0, 39)]
    plan = planner.plan((2, 3), [g for g in goals if finite[g]])
    for path in plan.paths:
        assert path.cost == pytest.approx(expected[path.goal], rel=1e-12)


def test_cost_surface_field_is_a_legend_with_raster_costs():
    """`--cost-surface` and `cost: {raster: NAME}` are one path: the same field, the same costs."""
    costs = frictions(3)
    field = cost_surface_field(costs, nodata=np.nan)
    legend = parse_legend("rasters: {f: f.tif}\nunits: [{value: 1, name: f, anisotropy: "
                          "isotropic, cost: {raster: f}}]")
    labels = np.where(np.isnan(costs), 0, 1)
    other = compile_terrain_field(labels, legend, nodata=0, rasters={"f": costs})
    # the surface holds one value per cell, the cost; as six coefficients, the legend's
    assert field.coefficients.shape == costs.shape + (1,)
    np.testing.assert_array_equal(six_coefficients(field.coefficients), other.coefficients)
    a = Planner(field, 16, **GRAPH).cost_to_go((2, 3)).cost
    b = Planner(other, 16, **GRAPH).cost_to_go((2, 3)).cost
    np.testing.assert_array_equal(a, b)
    expected = oracle_field(oracle_graph(isotropic(costs), 16), costs.shape, (2, 3)) / PIXEL
    finite = np.isfinite(expected)
    np.testing.assert_allclose(a[finite], expected[finite], rtol=1e-12)  # unit pixels here


def test_legend_units_take_costs_and_eigenvalues_from_rasters(tmp_path):
    """An isotropic unit's cost and a weak unit's along-cost (its azimuth from a raster too)."""
    rng = np.random.default_rng(7)
    shape = (11, 13)
    labels = np.where(np.arange(shape[1])[None, :] < 6, 1, 2) * np.ones(shape, int)
    friction = rng.uniform(0.5, 4.0, shape)
    along = rng.uniform(1.0, 3.0, shape)
    azimuth = rng.uniform(0, 360, shape)
    legend = parse_legend("""
rasters: {friction: f.tif, along: a.tif, az: z.tif}
units:
  - {value: 1, name: meadow, anisotropy: isotropic, cost: {raster: friction}}
  - {value: 2, name: field, anisotropy: weak, costs: [{raster: along}, 2.5],
     azimuth: {raster: az}}
""")
    field = compile_terrain_field(labels, legend, transform=rasterio.transform.from_origin(
        *ORIGIN, PIXEL, PIXEL), rasters={"friction": friction, "along": along, "az": azimuth})

    def weak(r, c):
        phi = math.radians(90 - azimuth[r, c])
        rot = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
        a = rot @ np.diag([along[r, c] ** 2, 2.5 ** 2]) @ rot.T
        return lambda u: math.sqrt(u @ a @ u)

    per_metre = [[(lambda u, v=friction[r, c]: v) if labels[r, c] == 1 else weak(r, c)
                  for c in range(shape[1])] for r in range(shape[0])]
    got = Planner(field, 16, **GRAPH).cost_to_go((5, 6)).cost
    expected = oracle_field(oracle_graph(per_metre, 16), shape, (5, 6))
    np.testing.assert_allclose(got, expected, rtol=1e-12)


# -- max cost ---------------------------------------------------------------------------------

@pytest.mark.parametrize("size", [8, 16])
def test_max_cost_matches_scipy_within_and_is_nodata_beyond(tmp_path, size):
    costs = frictions(5, shape=(20, 24), holes=20)
    raster = write_raster(tmp_path / "friction.tif", np.where(np.isnan(costs), -1, costs),
                          nodata=-1.0, dtype="float64")
    expected = oracle_field(oracle_graph(isotropic(costs), size), costs.shape, (2, 3))
    limit = float(np.nanpercentile(expected[np.isfinite(expected)], 40)) + 0.123
    out, dirs = tmp_path / "cost.tif", tmp_path / "dir.tif"
    done = run("plan", raster, "--cost-surface", "--pixel", "--start", "3,2", "--cost-raster",
               out, "--direction-raster", dirs, "--max-cost", limit, "-n", size)
    assert done.returncode == 0, done.stderr
    got = read(out)[0]
    within = expected <= limit
    assert 0 < within.sum() < np.isfinite(expected).sum()
    np.testing.assert_allclose(got[within], expected[within], rtol=1e-12)
    assert np.isnan(got[~within]).all()
    back = read(dirs)
    assert np.isnan(back[:, ~within]).all()
    within[2, 3] = False  # the start has no back-direction
    assert np.isfinite(back[:, within]).all()


def test_max_cost_stops_the_search_early():
    costs = frictions(9, shape=(60, 60), holes=0)
    field = cost_surface_field(costs)
    start = (30, 30)
    full = Planner(field, 8, **GRAPH)
    capped = Planner(field, 8, max_cost=40.0, **GRAPH)
    cost = full.cost_to_go(start).cost
    settled_all = full.search([start], [])[3]
    settled = capped.search([start], [])[3]
    assert settled_all == costs.size
    # the capped search settles the cells within the cap and at most those of one more bucket
    width = capped.graph.rings[False][0] if capped.uses_buckets else 0.0
    assert (cost <= 40.0).sum() <= settled <= (cost <= 40.0 + width).sum() + 1
    assert settled < 0.6 * settled_all
    capped_cost = capped.cost_to_go(start).cost
    np.testing.assert_array_equal(capped_cost, np.where(cost <= 40.0, cost, np.inf))


def test_max_cost_with_a_potential_and_a_goal_beyond(tmp_path):
    """With a linear potential (gains) the cap is on the true cost, not the reduced one."""
    legend = parse_legend("units: [{value: 1, name: slope, anisotropy: strong, "
                          "eigenvalues: [4, -1], azimuth: 90}]")
    from anisonav import compile_field

    field = compile_field(np.ones((15, 15), int), legend)
    full = Planner(field, 16, **GRAPH)
    assert full.potential.any()
    cost = full.cost_to_go((7, 7)).cost
    capped = Planner(field, 16, max_cost=3.0, **GRAPH).cost_to_go((7, 7)).cost
    within = cost <= 3.0
    assert 0 < within.sum() < cost.size
    np.testing.assert_allclose(capped[within], cost[within], rtol=1e-12, atol=1e-12)
    assert np.isinf(capped[~within]).all()
    from anisonav import UnreachableError

    with pytest.raises(UnreachableError, match="within max_cost 3"):
        Planner(field, 16, max_cost=3.0, **GRAPH).plan((7, 7), [(7, 14)])


def test_goal_beyond_max_cost_exits_3_and_writes_nothing(tmp_path):
    costs = frictions(2)
    raster = write_raster(tmp_path / "f.tif", np.where(np.isnan(costs), -1, costs), nodata=-1.0,
                          dtype="float64")
    done = run("plan", raster, "--cost-surface", "--pixel", "--start", "3,2", "--goal", "15,12",
               "--max-cost", "1", "-o", tmp_path / "p.geojson", "--cost-raster",
               tmp_path / "c.tif")
    assert done.returncode == 3
    assert "max_cost 1" in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.tif"]


# -- bad input ----------------------------------------------------------------------------------

@pytest.mark.parametrize("bad, nodata, words", [
    # (0 is a free cell, as r.cost takes it: tests/test_friction_per_cell.py)
    (-0.5, -1.0, "cost -0.5 at cell (col 4, row 6), x=500045 y=4999935: costs per metre must "
                 "be ≥ 0"),
    (-2.5, -1.0, "cost -2.5 at cell (col 4, row 6)"),
    (np.nan, -1.0, "cost nan at cell (col 4, row 6)"),
    (np.inf, None, "cost inf at cell (col 4, row 6)"),
])
def test_bad_cost_surfaces_are_one_line_exit_2_no_output(tmp_path, bad, nodata, words):
    costs = np.ones((8, 9))
    costs[6, 4] = bad
    raster = write_raster(tmp_path / "f.tif", costs, nodata=nodata, dtype="float64")
    done = run("plan", raster, "--cost-surface", "--pixel", "--start", "1,1", "--goal", "7,7",
               "-o", tmp_path / "p.geojson")
    assert done.returncode == 2
    assert done.stderr.startswith(f"Error: {raster}: {words}")
    assert len(done.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.tif"]


def test_cost_surface_takes_no_legend_and_plan_needs_one_otherwise(tmp_path):
    raster = write_raster(tmp_path / "f.tif", np.ones((4, 4)), dtype="float64")
    legend = tmp_path / "l.yaml"
    legend.write_text("units: [{value: 1, name: a, anisotropy: isotropic, cost: 1}]\n")
    done = run("plan", raster, "--cost-surface", "--legend", legend, "--pixel", "--start", "0,0",
               "--goal", "3,3")
    assert done.returncode == 2 and "give no --legend" in done.stderr
    done = run("plan", raster, "--pixel", "--start", "0,0", "--goal", "3,3")
    assert done.returncode == 2 and "--cost-surface" in done.stderr


def test_goal_is_needed_unless_a_field_is_written(tmp_path):
    raster = write_raster(tmp_path / "f.tif", np.ones((4, 4)), dtype="float64")
    done = run("plan", raster, "--cost-surface", "--pixel", "--start", "0,0")
    assert done.returncode == 2 and "Missing option '--goal'" in done.stderr


def test_raster_costs_are_checked_per_cell():
    legend = parse_legend("rasters: {f: f.tif}\nunits: [{value: 1, name: field, anisotropy: "
                          "weak, costs: [{raster: f}, 2], azimuth: 0}]")
    values = np.ones((3, 4))
    values[1, 2] = -1.0
    with pytest.raises(InputError, match=r"unit 'field' at cell \(col 2, row 1\): costs \(-1, 2\) "
                                         r"from raster\(s\) 'f' are not both > 0"):
        compile_terrain_field(np.ones((3, 4), int), legend, rasters={"f": values})
    values[1, 2] = np.nan
    with pytest.raises(InputError, match=r"raster 'f' has no value at cell \(col 2, row 1\) of "
                                         "unit 'field', which takes its costs from it"):
        compile_terrain_field(np.ones((3, 4), int), legend, rasters={"f": values})
    with pytest.raises(InputError, match="takes its costs from raster 'f', which was not given"):
        compile_terrain_field(np.ones((3, 4), int), legend)


@pytest.mark.parametrize("unit, words", [
    ("{anisotropy: weak, costs: {raster: f}, azimuth: 0}", "must be two values for a weak or "
     "strong unit"),
    ("{anisotropy: isotropic, cost: {raster: g}}", "names raster 'g', which 'rasters:' does not "
     "declare"),
    ("{anisotropy: strong, eigenvalues: [{raster: f}, {rester: f}], azimuth: 0}",
     "item 2 must be {raster: NAME}"),
])
def test_raster_values_in_legends_are_validated(unit, words):
    from anisonav import LegendError

    text = f"rasters: {{f: f.tif}}\nunits: [{{value: 1, name: u, {unit[1:]}]"
    with pytest.raises(LegendError, match=words.replace("(", r"\(").replace("{", r"\{")):
        parse_legend(text)


# -- batch ------------------------------------------------------------------------------------

def test_batch_writes_cost_and_direction_rasters_per_job(tmp_path):
    from anisonav import batch

    legend = tmp_path / "l.yaml"
    legend.write_text("units: [{value: 1, name: a, anisotropy: isotropic, cost: 1}]\n")
    flat = write_raster(tmp_path / "flat.tif", np.ones((6, 7), np.uint8))
    rows = [
        {"id": "field", "raster": str(flat), "legend": str(legend), "start": "0,0",
         "coords": "pixel", "cost_raster": "field-cost.tif",
         "direction_raster": "field-dir.tif", "direction_format": "grass", "neighbourhood": 8},
        {"id": "both", "raster": str(flat), "legend": str(legend), "start": "0,0",
         "goal": "3,2", "coords": "pixel", "cost_raster": "both-cost.tif", "max_cost": 45},
    ]
    result = batch(rows, out_dir=tmp_path / "out", report=False)
    assert result.exit_code == 0, [r.error for r in result.records]
    out = tmp_path / "out"
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "both-cost.tif", "both.geojson", "field-cost.tif", "field-dir.tif"]
    done = run("plan", flat, "--legend", legend, "--pixel", "--start", "0,0", "-n", 8,
               "--cost-raster", tmp_path / "plan-cost.tif", "--direction-raster",
               tmp_path / "plan-dir.tif", "--direction-format", "grass")
    assert done.returncode == 0, done.stderr
    np.testing.assert_array_equal(read(out / "field-cost.tif"), read(tmp_path / "plan-cost.tif"))
    np.testing.assert_array_equal(read(out / "field-dir.tif"), read(tmp_path / "plan-dir.tif"))
    capped = read(out / "both-cost.tif")[0]
    assert np.nanmax(capped) <= 45 and np.isnan(capped).any()
    # resume: the completed jobs' outputs (GeoTIFFs included) are recognised
    again = batch(rows, out_dir=out, report=False, resume=True)
    assert [r.status for r in again.records] == ["skipped", "skipped"]
