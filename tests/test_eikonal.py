"""The eikonal solver (issue 15) against analytic optima, Snell's law, scikit-fmm and the graph."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from anisonav import NegativeLoopError, Planner, compile_field, parse_legend
from anisonav.model.tensors import displacement_cost
from anisonav.search.eikonal.solver import EikonalSolver

ROOT = Path(__file__).resolve().parent.parent
CLI = str(Path(sys.executable).with_name("anisonav"))


def one_unit_field(spec, size):
    legend = parse_legend(f"units: [{{value: 1, name: ground, {spec}}}]")
    return compile_field(np.ones((size, size), np.uint8), legend)


def relative_errors(field, start, cost, spec_kind):
    """Relative error of ``cost`` against the uniform unit's exact ``F(X − X_start)``."""
    rows, cols = field.shape
    r, c = np.mgrid[0:rows, 0:cols]
    v = np.stack([c - start[1], -(r - start[0])], axis=-1).astype(float)  # east, north
    exact = displacement_cost(spec_kind, field.matrices[0], v)
    distance = np.hypot(v[..., 0], v[..., 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        err = (cost - exact) / exact
    return err, distance


UNIFORM = [
    ("isotropic", "anisotropy: isotropic, eigenvalue: 4"),
    ("weak", "anisotropy: weak, eigenvalues: [1, 9], azimuth: 60"),   # 30° from east
    ("weak", "anisotropy: weak, eigenvalues: [1, 9], azimuth: 30"),
    ("strong", "anisotropy: strong, eigenvalues: [4, 1], azimuth: 30"),
    ("strong", "anisotropy: strong, eigenvalues: [50, 3], azimuth: 200"),
]


@pytest.mark.parametrize("kind, spec", UNIFORM)
def test_uniform_fields_match_the_continuum_norm(kind, spec):
    """Beyond 10 cells: max error ≤ 1 %, RMS ≤ 0.3 % (isotropic RMS over every cell ≤ 0.5 %)."""
    field = one_unit_field(spec, 141)
    start = (70, 70)
    ctg = Planner(field, solver="eikonal").cost_to_go(start)
    assert ctg.method == "eikonal"
    err, distance = relative_errors(field, start, ctg.cost, kind)
    far = distance > 10
    assert np.abs(err[far]).max() <= 0.01
    assert np.sqrt(np.mean(err[far] ** 2)) <= 0.003
    if kind == "isotropic":
        assert np.sqrt(np.mean(err[distance > 0] ** 2)) <= 0.005
    graph = Planner(field, neighbourhood=32).cost_to_go(start).cost
    graph_err, _ = relative_errors(field, start, graph, kind)
    # the continuum solver beats the 32-neighbour graph's angular error on anisotropic units
    if kind != "isotropic":
        assert np.abs(err[far]).max() < np.abs(graph_err[far]).max()


def test_a_stencil_that_is_not_causal_is_widened_then_reopened():
    """Eigenvalue ratio 25 > 17.9: the 16-neighbour polygon is not causal, the 32 one is; ratio
    100 > 38: neither, and cells are reopened; the fixed point is less accurate (the linear
    interpolation along an edge errs more across a strongly stretched metric) but still beats the
    graph."""
    wide = EikonalSolver(one_unit_field("anisotropy: weak, eigenvalues: [1, 25], azimuth: 10", 9))
    assert wide.stencil_size == 32 and not wide.reopen
    field = one_unit_field("anisotropy: weak, eigenvalues: [1, 100], azimuth: 10", 101)
    solver = EikonalSolver(field)
    assert solver.stencil_size == 32 and solver.reopen and not solver.uses_buckets
    start = (50, 50)
    err, distance = relative_errors(field, start, solver.cost_to_go(start).cost, "weak")
    graph_err, _ = relative_errors(field, start, Planner(field).cost_to_go(start).cost, "weak")
    far = distance > 10
    rms = [np.sqrt(np.mean(e[far] ** 2)) for e in (err, graph_err)]
    assert rms[0] <= 0.02 and rms[0] < rms[1]


# -- refraction: Snell's law --------------------------------------------------------------------

TWO_SPEEDS = ("units: [{value: 1, name: slow, anisotropy: isotropic, cost: 1}, "
              "{value: 2, name: fast, anisotropy: isotropic, cost: 2}, "
              "{value: 3, name: wall, impassable: true}]")


def refraction(size, start, goal):
    """Field of two halves (cost 1 | 2, the interface on the cell boundary at col size/2) and the
    least cost from start to goal by Snell's law."""
    labels = np.ones((size, size), np.uint8)
    labels[:, size // 2:] = 2
    x = size / 2 - 0.5
    (rs, cs), (rg, cg) = start, goal

    def cost(y):
        return np.hypot(x - cs, y - rs) + 2.0 * np.hypot(cg - x, rg - y)

    best = minimize_scalar(cost, bounds=(min(rs, rg), max(rs, rg)), method="bounded",
                           options={"xatol": 1e-12})
    return compile_field(labels, parse_legend(TWO_SPEEDS)), float(best.fun)


@pytest.mark.parametrize("where", ["diagonal", "steep"])
def test_refraction_converges_at_first_order(where):
    errors = {}
    for size in (100, 200, 400, 800):
        if where == "diagonal":
            start, goal = (size // 10, size // 10), (size - 1 - size // 10,) * 2
        else:
            start, goal = (size // 10, size // 3), (size - 1 - size // 10, size - 1 - size // 20)
        field, exact = refraction(size, start, goal)
        planner = Planner(field, solver="eikonal")
        result, ctg = planner.plan_and_cost_to_go(start, [goal])
        errors[size] = abs(ctg.cost[goal] - exact) / exact
        # the path follows the characteristic: its exact cost agrees with the field, and (a real
        # path) it cannot beat Snell's optimum
        path = result.paths[0].cost
        assert path == pytest.approx(ctg.cost[goal], rel=2e-3)
        assert path >= exact * (1 - 1e-12)
        graph = Planner(field, neighbourhood=32).plan(start, [goal], refine=False).paths[0].cost
        assert path <= graph
    assert errors[800] <= 1e-3
    order = np.log2(errors[100] / errors[800]) / 3
    assert order >= 0.8, errors


@pytest.mark.parametrize("size", [100, 200])
def test_paths_round_a_wall_stay_passable_and_match_the_field(size):
    labels = np.ones((size, size), np.uint8)
    labels[:, size // 2:] = 2
    labels[3 * size // 10:7 * size // 10, 4 * size // 10:9 * size // 20] = 3
    field = compile_field(labels, parse_legend(TWO_SPEEDS))
    start, goal = (size // 10, size // 10), (size - 1 - size // 10,) * 2
    planner = Planner(field, solver="eikonal")
    result, ctg = planner.plan_and_cost_to_go(start, [goal])
    path = result.paths[0]
    assert path.cost == pytest.approx(ctg.cost[goal], rel=0.01)
    # a fine independent sampling of the polyline finds no impassable cell
    p = path.points
    t = np.linspace(0.0, 1.0, 200)[:, None]
    samples = (p[:-1, None, :] * (1 - t) + p[1:, None, :] * t).reshape(-1, 2)
    cells = np.floor(samples + 0.5).astype(int)
    assert (labels[cells[:, 0], cells[:, 1]] != 3).all()
    assert np.array_equal(p[0], start) and np.array_equal(p[-1], goal)
    # the graph's path is a real path too: the solver's is not dearer beyond its accuracy
    graph = Planner(field, neighbourhood=32).plan(start, [goal], refine=False).paths[0]
    assert path.cost <= graph.cost * (1 + 0.01)


# -- scikit-fmm as an oracle ----------------------------------------------------------------------

def test_smooth_isotropic_costs_agree_with_scikit_fmm():
    """A smoothly varying cost, quantised into 64 isotropic units (small jumps, so where either
    scheme puts an interface between cells hardly matters), against scikit-fmm's second order."""
    skfmm = pytest.importorskip("skfmm")
    size = 200
    r, c = np.mgrid[0:size, 0:size]
    smooth = 1.0 + 0.6 * np.sin(r / 23.0) * np.cos(c / 31.0) + 0.3 * np.sin((r + c) / 17.0)
    levels = np.linspace(smooth.min(), smooth.max(), 64)
    labels = np.abs(smooth[..., None] - levels).argmin(axis=-1).astype(np.uint8) + 1
    units = ", ".join(f"{{value: {v + 1}, name: u{v}, anisotropy: isotropic, cost: {c!r}}}"
                      for v, c in enumerate(levels.tolist()))
    field = compile_field(labels, parse_legend(f"units: [{units}]"))
    start = (100, 100)
    ours = Planner(field, solver="eikonal").cost_to_go(start).cost
    cost = levels[labels - 1]
    phi = np.hypot(r - start[0], c - start[1]) - 1.5
    fmm = skfmm.travel_time(phi, 1.0 / cost, dx=1.0, order=2) + 1.5 * cost[start]
    diff = (ours - fmm) / fmm
    assert np.sqrt(np.mean(diff[phi > 10] ** 2)) <= 0.005
    # near the source scikit-fmm's crude start (a circle of radius 1.5) dominates
    assert np.abs(diff[phi > 25]).max() <= 0.01


def test_uniform_isotropic_error_is_below_scikit_fmm_first_order():
    skfmm = pytest.importorskip("skfmm")
    size = 201
    field = one_unit_field("anisotropy: isotropic, eigenvalue: 1", size)
    start = (100, 100)
    ours = Planner(field, solver="eikonal").cost_to_go(start).cost
    r, c = np.mgrid[0:size, 0:size]
    exact = np.hypot(r - start[0], c - start[1])
    phi = exact - 1.5
    fmm = skfmm.distance(phi, dx=1.0, order=1) + 1.5
    far = exact > 10
    rms = [np.sqrt(np.mean(((a[far] - exact[far]) / exact[far]) ** 2)) for a in (ours, fmm)]
    assert rms[0] < rms[1]


# -- gains, fallbacks, the command line ---------------------------------------------------------

HILL = """
terrain: {dem: dem.tif, gain_per_metre_of_descent: 12}
units:
  - {value: 1, name: hill, anisotropy: strong, eigenvalues: {function: tobler}, azimuth: uphill}
  - {value: 2, name: grass, anisotropy: isotropic, cost: 1.3}
"""


def test_descent_gain_on_a_hill_side_against_the_graph():
    from anisonav.terrain import compile_terrain_field

    size = 60
    r, c = np.mgrid[0:size, 0:size].astype(float)
    dem = 0.15 * r + 0.002 * (c - 30) ** 2          # a valley side: metres, 1 m cells
    labels = np.where((c > 20) & (c < 27), 2, 1).astype(np.uint8)
    field = compile_terrain_field(labels, parse_legend(HILL.lstrip()), dem=dem)
    start = (5, 40)
    eik = Planner(field, solver="eikonal")
    assert eik.method == "eikonal"
    ours = eik.cost_to_go(start).cost
    graph = Planner(field, neighbourhood=48).cost_to_go(start).cost
    elevation = 12.0 * (dem - dem[start])
    assert (graph < 0).any()                                    # gains indeed
    # without the telescoped elevation term both solve the same positive problem
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = (ours - elevation - (graph - elevation)) / (graph - elevation)
    mask = np.isfinite(rel) & (np.hypot(r - start[0], c - start[1]) > 10)
    assert np.abs(rel[mask]).max() <= 0.02
    # the continuum is cheaper than the graph, whose moves are restricted to 48 directions
    assert np.median(rel[mask]) < 0


def test_per_cell_gains_without_a_potential_fall_back_to_the_graph_with_a_note():
    """Per-cell (terrain) fields' strong cells cost their convex envelope (test_eikonal_cells_
    relaxed.py), but a strong road with a negative eigenvalue beside Tobler's hill leaves no
    linear potential that makes every reduced cost non-negative: the graph decides, and the
    note says why."""
    from anisonav.terrain import compile_terrain_field

    legend = parse_legend(
        "terrain: {dem: dem.tif}\n"
        "units:\n"
        "  - {value: 1, name: hill, anisotropy: strong, eigenvalues: {function: tobler}, "
        "azimuth: uphill}\n"
        "  - {value: 2, name: road, anisotropy: strong, eigenvalues: [5, -3], azimuth: 45}\n")
    labels = np.ones((20, 20), np.uint8)
    labels[:, 8:11] = 2
    dem = 0.1 * np.mgrid[0:20, 0:20][0].astype(float)
    field = compile_terrain_field(labels, legend, dem=dem)
    assert field.coefficients is not None
    planner = Planner(field, solver="eikonal")
    assert planner.eikonal is None and planner.method in ("dijkstra", "label-correcting")
    assert "eikonal solver not used" in planner.solver_note
    assert "no linear potential" in planner.solver_note
    assert planner.method == Planner(field).method


def test_gains_clamp_with_negative_costs_falls_back_to_the_graph():
    legend = parse_legend("units: [{value: 1, name: road, anisotropy: strong, "
                          "eigenvalues: [5, -3], azimuth: 45}]")
    field = compile_field(np.ones((20, 20), np.uint8), legend)
    planner = Planner(field, gains="clamp", solver="eikonal")
    assert planner.eikonal is None
    result = planner.plan((10, 10), [(2, 3)])
    assert any("clamp" in n for n in result.notes)
    assert result.paths[0].cost == Planner(field, gains="clamp").plan((10, 10), [(2, 3)]).paths[0].cost


def test_loops_are_still_found_by_the_graph():
    """Two hill sides gaining opposite ways, side by side: loops of negative cost."""
    legend = parse_legend("units: [{value: 1, name: a, anisotropy: strong, eigenvalues: [10, -6], "
                          "azimuth: 0}, {value: 2, name: b, anisotropy: strong, "
                          "eigenvalues: [10, -6], azimuth: 180}]")
    labels = np.ones((8, 10), np.uint8)
    labels[:, 5:] = 2
    planner = Planner(compile_field(labels, legend), neighbourhood=8, solver="eikonal")
    assert planner.eikonal is None and planner.method == "label-correcting"
    with pytest.raises(NegativeLoopError):
        planner.plan((0, 0), [(7, 9)])


def test_cli_solver_eikonal_raster_and_geojson_agree(tmp_path):
    import rasterio

    out, raster = tmp_path / "p.geojson", tmp_path / "cost.tif"
    sample = ROOT / "sample_maps" / "countryside"
    cmd = [CLI, "plan", str(sample / "countryside.tif"), "--legend", str(sample / "legend.yaml"),
           "--pixel", "--start", "30,2", "--goal", "72,66", "--solver", "eikonal",
           "-o", str(out), "--cost-raster", str(raster)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    props = json.loads(out.read_text())["features"][0]["properties"]
    assert props["method"] == "eikonal"
    with rasterio.open(raster) as src:
        at_goal = float(src.read(1)[66, 72])
    assert props["cost"] == pytest.approx(at_goal, rel=0.005)
    graph = subprocess.run(cmd[:-6] + ["--no-refine", "-o", str(tmp_path / "g.geojson")],
                           capture_output=True, text=True)
    assert graph.returncode == 0
    graph_cost = json.loads((tmp_path / "g.geojson").read_text())["features"][0]["properties"]
    assert props["cost"] < graph_cost["cost"]          # cheaper than the stencil graph's path
    again = subprocess.run(cmd, capture_output=True, text=True)
    assert again.returncode == 0 and json.loads(out.read_text())["features"][0]["properties"] == props


def test_strong_units_with_gains_use_their_convex_envelope():
    """The hill side (strong units with negative eigenvalues): F** makes them convex; the field is
    below the unrelaxed graph's (whose zig-zags use stencil moves) and agrees with the relaxed
    graph's; the path is a real path costed with F**, within 1 % of the reduced cost of the
    field."""
    import anisonav
    from anisonav.io.raster import read_labels

    sample = ROOT / "sample_maps" / "hillside"
    raster = read_labels(str(sample / "hillside.tif"))
    field = compile_field(raster.labels, anisonav.load_legend(str(sample / "legend.yaml")),
                          transform=raster.transform, crs=raster.crs, nodata=raster.nodata)
    planner = Planner(field, solver="eikonal")
    assert planner.method == "eikonal" and planner.eikonal.relaxed == ["road"]
    for start, goal in (((10, 70), (70, 10)), ((70, 10), (10, 70))):
        result, ctg = planner.plan_and_cost_to_go(start, [goal])
        graph = Planner(field).plan_and_cost_to_go(start, [goal], refine=False)
        reduced = planner.eikonal.solve(start)[0][goal]  # the field before the potential
        # the graph relaxed to F** too (its switchbacks are exact): the same to the accuracy
        assert ctg.cost[goal] <= graph[1].cost[goal] + 2e-3 * abs(reduced)
        unrelaxed = Planner(field, relax=False).cost_to_go(start).cost[goal]
        assert ctg.cost[goal] < unrelaxed
        assert any("F**" in n for n in result.notes)
        assert abs(result.paths[0].cost - ctg.cost[goal]) <= 0.01 * abs(reduced)
        assert result.paths[0].cost <= graph[0].paths[0].cost + 1e-6 * abs(reduced)


def test_geographic_terrain_sample_with_the_eikonal_solver(tmp_path):
    """jacksboro: a geographic raster (a Jacobian per row), per-cell terrain costs, impassable
    steep cells and a descent gain; the field is below the 32-neighbour graph's at the goal and
    the path stays on passable cells."""
    import anisonav
    from anisonav.terrain import load_terrain_field

    sample = ROOT / "sample_maps" / "jacksboro"
    field = load_terrain_field(str(sample / "jacksboro.tif"),
                               anisonav.load_legend(str(sample / "legend.yaml")))
    assert not field.uniform and field.coefficients is not None
    planner = Planner(field, solver="eikonal")
    assert planner.method == "eikonal" and planner.eikonal.stencil_size == 32
    start, goal = (120, 60), (250, 360)
    result, ctg = planner.plan_and_cost_to_go(start, [goal])
    graph = Planner(field).plan(start, [goal], refine=False).paths[0]
    assert ctg.cost[goal] < graph.cost
    path = result.paths[0]
    assert path.cost <= graph.cost + 1e-5 * abs(graph.cost)  # (the graph path costed alike)
    cells = np.floor(np.asarray(path.points if path.points is not None else path.cells,
                                float) + 0.5).astype(int)
    assert field.passable[field.unit_index[cells[:, 0], cells[:, 1]]].all()
