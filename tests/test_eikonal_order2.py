"""The eikonal solver's second-order update (the planner's default) against closed forms: uniform
units (the unit's norm of the displacement), Snell's law between two isotropic halves, and the
travel time of an isotropic speed growing linearly with height; the polygon the neighbourhood
chooses and what the GeoJSON says of it."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from affine import Affine
from click.testing import CliRunner
from conftest import write_raster
from test_eikonal import one_unit_field, refraction, relative_errors
from test_mixed_envelope import oracle_envelope

from anisonav import Planner, compile_field, parse_legend
from anisonav.cli.main import cli
from anisonav.search.eikonal.solver import EikonalSolver

# -- the options that reach it --------------------------------------------------------------------


def test_the_neighbourhood_chooses_the_polygon():
    """A weak unit causal for the 16 polygon: -n 16 takes it, -n 32 the 32 one (a different, more
    accurate field); PlanResult.neighbourhood says which; the first order is kept on request."""
    field = one_unit_field("anisotropy: weak, eigenvalues: [1, 9], azimuth: 30", 41)
    start, goal = (20, 20), (35, 3)
    fields, used = {}, {}
    for n in (16, 32):
        planner = Planner(field, neighbourhood=n, solver="eikonal", eikonal_order=1)
        assert planner.eikonal.stencil_size == n and planner.eikonal.order == 1
        result, ctg = planner.plan_and_cost_to_go(start, [goal])
        fields[n], used[n] = ctg.cost, result.neighbourhood
        assert result.paths[0].graph_cost is None  # no graph path was searched
    assert used == {16: 16, 32: 32}
    err = {n: far_errors(field, start, fields[n], "weak") for n in fields}
    assert err[32][0] < err[16][0] and err[32][1] < err[16][1]
    # none given: 16 where causal; a wider stencil (48) takes the 32 polygon
    assert Planner(field, solver="eikonal").eikonal.stencil_size == 16
    assert Planner(field, neighbourhood=48, solver="eikonal").eikonal.stencil_size == 32
    assert Planner(field, solver="eikonal").eikonal.order == 2


def test_a_bad_order_is_refused():
    from anisonav.errors import InputError

    field = one_unit_field("anisotropy: isotropic, eigenvalue: 1", 5)
    with pytest.raises(InputError, match="eikonal_order 3"):
        Planner(field, solver="eikonal", eikonal_order=3)


LEGEND = """\
units:
  - {value: 1, name: open ground, anisotropy: isotropic, eigenvalue: 1}
  - {value: 2, name: meadow, anisotropy: weak, eigenvalues: [1, 4], azimuth: 30}
"""


@pytest.mark.parametrize("n", ["16", "32"])
def test_geojson_says_the_polygon_used_and_no_graph_cost(tmp_path, n):
    labels = np.ones((20, 30), np.uint8)
    labels[5:15, 8:20] = 2
    raster = write_raster(tmp_path / "map.tif", labels)
    (tmp_path / "legend.yaml").write_text(LEGEND)
    out = tmp_path / "p.geojson"
    args = ["plan", raster, "-l", str(tmp_path / "legend.yaml"), "--pixel", "--start", "1,1",
            "--goal", "28,18", "--solver", "eikonal", "-n", n, "-o", str(out)]
    r = CliRunner().invoke(cli, args)
    assert r.exit_code == 0, r.output
    props = json.loads(out.read_text())["features"][0]["properties"]
    assert props["method"] == "eikonal" and props["neighbourhood"] == int(n)
    assert props["graph_cost"] is None
    # the first-order scheme is one option away, and gives another (dearer) field
    first = tmp_path / "p1.geojson"
    r = CliRunner().invoke(cli, args[:-1] + [str(first), "--eikonal-order", "1"])
    assert r.exit_code == 0, r.output
    assert json.loads(first.read_text())["features"][0]["properties"]["cost"] != props["cost"]


# -- uniform units: the norm of the displacement --------------------------------------------------

def far_errors(field, start, cost, kind, beyond=10):
    err, distance = relative_errors(field, start, cost, kind)
    far = distance > beyond
    return np.sqrt(np.mean(err[far] ** 2)), np.abs(err[far]).max()


def test_uniform_isotropic_is_the_euclidean_distance():
    """RMS ≤ 0.01 % (the target) with a wide margin, beside the first order's; and the max error
    at a fixed share of the map (a fourth of its width from the start) shrinks with the grid."""
    maxima = []
    for size in (61, 121, 241):
        field = one_unit_field("anisotropy: isotropic, eigenvalue: 4", size)
        start = (size // 2, size // 2)
        cost = Planner(field, solver="eikonal").cost_to_go(start).cost
        rms, peak = far_errors(field, start, cost, "isotropic")
        assert rms <= 1e-5 and peak <= 1e-4
        first = Planner(field, solver="eikonal", eikonal_order=1).cost_to_go(start).cost
        assert rms < 0.01 * far_errors(field, start, first, "isotropic")[0]
        maxima.append(far_errors(field, start, cost, "isotropic", beyond=size / 4)[1])
    assert maxima[0] > maxima[1] > maxima[2], maxima


@pytest.mark.parametrize("azimuth", [0, 30, 60, 100, 145])
def test_uniform_weak_unit_at_every_azimuth(azimuth):
    """The weak (1, 9) unit: RMS ≤ 0.02 % and far max ≤ 0.05 % (the targets), to spare."""
    field = one_unit_field(f"anisotropy: weak, eigenvalues: [1, 9], azimuth: {azimuth}", 121)
    start = (60, 60)
    cost = Planner(field, solver="eikonal").cost_to_go(start).cost
    rms, peak = far_errors(field, start, cost, "weak")
    assert rms <= 2e-5 and peak <= 5e-5, (rms, peak)


def test_uniform_strong_unit():
    field = one_unit_field("anisotropy: strong, eigenvalues: [4, 1], azimuth: 30", 121)
    start = (60, 60)
    rms, peak = far_errors(field, start, Planner(field, solver="eikonal").cost_to_go(start).cost,
                           "strong")
    assert rms <= 2e-5 and peak <= 5e-5, (rms, peak)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("eigenvalues, azimuth", [((50, -1), 200), ((9, -4), 120)])
def test_relaxed_strong_units_never_undercut_their_envelope(eigenvalues, azimuth, order):
    """A strong unit with a negative eigenvalue costs its convex envelope F** (the oracle: brute
    force over pairs of legs): the field is never below F**·|d| by more than 1e-8 (order 1,
    monotone: the oracle's own precision) or 2e-6 (order 2), and within 1 % (order 1) or 2e-5
    (order 2) RMS, all in shares of the dearest cost at that distance."""
    first, second = eigenvalues
    field = one_unit_field(f"anisotropy: strong, eigenvalues: [{first}, {second}], "
                           f"azimuth: {azimuth}", 121)
    start = (60, 60)
    cost = Planner(field, solver="eikonal", eikonal_order=order).cost_to_go(start).cost
    r, c = np.mgrid[0:121, 0:121]
    east, north = (c - start[1]).astype(float), -(r - start[0]).astype(float)
    distance = np.hypot(east, north)
    far = distance > 10
    unit = ((0.0, 0.0), 0.0, eigenvalues, azimuth)
    per_metre = oracle_envelope(unit, np.arctan2(north[far], east[far]))
    scale = distance[far] * np.abs(per_metre).max()
    err = (cost[far] - distance[far] * per_metre) / scale
    assert err.min() >= (-1e-8 if order == 1 else -2e-6), err.min()
    assert np.sqrt(np.mean(err ** 2)) <= (1e-2 if order == 1 else 2e-5), np.sqrt(np.mean(err ** 2))


# -- refraction: Snell's law ----------------------------------------------------------------------

@pytest.mark.parametrize("where", ["diagonal", "steep"])
def test_refraction_beats_the_first_order(where):
    """Cost 1 | 2 halves: the field at the goal within 0.01 % at N = 400 (the bench takes N = 800
    towards the 0.003 % target), at least twice closer than the first order; the back-tracked path
    agrees with the field and, a real path, never beats Snell's optimum."""
    errors = {}
    for size in (100, 400):
        if where == "diagonal":
            start, goal = (size // 10, size // 10), (size - 1 - size // 10,) * 2
        else:
            start, goal = (size // 10, size // 3), (size - 1 - size // 10, size - 1 - size // 20)
        field, exact = refraction(size, start, goal)
        result, ctg = Planner(field, solver="eikonal").plan_and_cost_to_go(start, [goal])
        errors[size] = abs(ctg.cost[goal] - exact) / exact
        path = result.paths[0].cost
        assert path == pytest.approx(ctg.cost[goal], rel=2e-3)
        assert path >= exact * (1 - 1e-12)
        first = EikonalSolver(field, eikonal_order=1).cost_to_go(start).cost[goal]
        assert errors[size] < abs(first - exact) / exact / 2
    assert errors[400] <= 1e-4 and errors[400] < errors[100] / 2.5, errors


def _ternary(f, lo, hi, steps=100):
    """The minimiser of a convex f on [lo, hi] (arrays: one search per entry)."""
    for _ in range(steps):
        m1, m2 = lo + (hi - lo) / 3, hi - (hi - lo) / 3
        left = f(m1) < f(m2)
        hi, lo = np.where(left, m2, hi), np.where(left, lo, m1)
    return 0.5 * (lo + hi)


def weak_pair_field(first, second, size):
    """Two weak units (eigenvalues and azimuth each) side by side, the interface on the cell
    boundary at column size/2."""
    (a1, b1, z1), (a2, b2, z2) = first, second
    legend = parse_legend(
        f"units: [{{value: 1, name: a, anisotropy: weak, eigenvalues: [{a1}, {b1}], azimuth: {z1}}},"
        f" {{value: 2, name: b, anisotropy: weak, eigenvalues: [{a2}, {b2}], azimuth: {z2}}}]")
    labels = np.ones((size, size), np.uint8)
    labels[:, size // 2:] = 2
    return compile_field(labels, legend)


def interface_field(field, start):
    """The least cost from ``start`` to every cell of a two-unit field split at column size/2:
    straight to the interface at ``y1`` in the start's unit, along it (in the unit cheaper
    along it) to ``y2``, straight on in the cell's own unit; or, on the start's side, the
    straight segment.  Convex in (y1, y2): the least over y2 is convex in y1, so nested ternary
    searches over the raster's side find it (a head wave is the path along the interface)."""
    size = field.shape[0]
    norms = [(lambda a: (lambda dx, dy: np.sqrt(a[0, 0] * dx * dx + 2 * a[0, 1] * dx * dy
                                                 + a[1, 1] * dy * dy)))(field.matrices[u])
             for u in (0, 1)]
    x = size / 2 - 0.5
    rs, cs = start
    r, c = (a.astype(float).ravel() for a in np.mgrid[0:size, 0:size])
    far_side = c > x
    along = min(norms[0](0.0, 1.0), norms[1](0.0, 1.0))

    def via(y1, y2):  # ground: east = columns, north = −rows (1 m cells)
        last = np.where(far_side, norms[1](c - x, y2 - r), norms[0](c - x, y2 - r))
        return norms[0](x - cs, rs - y1) + along * np.abs(y2 - y1) + last

    lo, hi = np.full(r.shape, -0.5), np.full(r.shape, size - 0.5)

    def least_over_y2(y1):
        return via(y1, _ternary(lambda y: via(y1, y), lo, hi, 45))

    best = least_over_y2(_ternary(least_over_y2, lo, hi, 45))
    direct = norms[0](c - cs, rs - r)
    return np.where(far_side, best, np.minimum(best, direct)).reshape(size, size)


def test_head_waves_are_not_undercut():
    """Cost 2 | 1 halves, start on the dear side: where the cheap side's head wave comes back
    across the interface the field is never below the least cost (an interpolation across a
    boundary into cheaper ground would undercut it) and within 0.4 % of it everywhere, the
    largest error halving with the cells."""
    worst = {}
    for size in (100, 200):
        start = (size // 10, size // 10)
        field = weak_pair_field((4, 4, 0), (1, 1, 0), size)  # isotropic costs 2 and 1
        cost = Planner(field, solver="eikonal").cost_to_go(start).cost[:, :size // 2]
        exact = interface_field(field, start)[:, :size // 2]
        r, c = np.mgrid[0:size, 0:size // 2]
        far = np.hypot(r - start[0], c - start[1]) > 10
        direct = 2.0 * np.hypot(r - start[0], c - start[1])
        assert (exact < direct - 1e-9)[far].mean() > 0.05  # the head wave reaches a share
        err = (cost - exact)[far] / exact[far]
        assert err.min() >= -1e-6, err.min()
        worst[size] = err.max()
    assert worst[100] <= 4e-3 and worst[200] <= 0.6 * worst[100], worst


UNDERCUT_HEAD_WAVE = pytest.mark.xfail(
    strict=True, reason="known shortfall (docs/eikonal.md): the head wave of (1, 9) at 30° coming "
                        "back into (1, 16) at 120° is undercut by up to 0.8 %")


@pytest.mark.parametrize("first, second", [
    ((1, 9, 0), (4, 4, 0)), ((4, 4, 0), (1, 9, 0)), ((2, 8, 60), (1, 1, 0)),
    ((1, 1, 0), (2, 8, 60)), pytest.param((1, 16, 120), (1, 9, 30), marks=UNDERCUT_HEAD_WAVE)])
def test_anisotropic_interfaces_converge(first, second):
    """Two weak units (or one isotropic) meeting along a line, the start on either's side: the
    field against the least cost over paths crossing the interface (:func:`interface_field`)
    is never below it by more than 10⁻³ of it, within 0.3 % RMS at 80² and twice as close at
    160²; and two separately compiled maps give the same bytes (moves that turn near the
    raster's edge read no cell beyond it)."""
    rms = {}
    for size in (80, 160):
        start = (size // 3, size // 5)
        field = weak_pair_field(first, second, size)
        cost = Planner(field, solver="eikonal").cost_to_go(start).cost
        exact = interface_field(field, start)
        r, c = np.mgrid[0:size, 0:size]
        far = np.hypot(r - start[0], c - start[1]) > 10
        err = (cost - exact)[far] / exact[far]
        assert err.min() >= -1e-3, err.min()
        rms[size] = np.sqrt(np.mean(err ** 2))
    assert rms[80] <= 3e-3 and rms[160] <= 0.6 * rms[80], rms
    again = Planner(weak_pair_field(first, second, 160), solver="eikonal").cost_to_go(start).cost
    np.testing.assert_array_equal(again, cost)


# -- a smooth field: speed growing linearly with height -------------------------------------------

def linear_speed_field(n, v0=1.0, k=1.5, length=1.0):
    """An n × n per-cell field over a square of side ``length`` whose isotropic speed at height
    y (the rows' centres, from row 0) is v0 + k·y, and the speed of each row."""
    h = length / n
    speed = v0 + k * (np.arange(n) + 0.5) * h
    legend = parse_legend("units: [{value: 1, name: ground, anisotropy: isotropic, cost: 1}]")
    one = compile_field(np.ones((n, n), np.uint8), legend, transform=Affine(h, 0, 0, 0, h, 0))
    co = np.zeros((n, n, 6))
    slowness2 = (1.0 / speed) ** 2
    co[..., 0] = slowness2[:, None]
    co[..., 2] = slowness2[:, None]
    return dataclasses.replace(one, coefficients=co), h, speed


def linear_speed_time(n, start, h, speed, k):
    """(1/k)·arccosh(1 + k²d²/(2 v1 v2)): the least travel time from ``start`` (rays are arcs)."""
    r, c = np.mgrid[0:n, 0:n]
    d = h * np.hypot(r - start[0], c - start[1])
    return np.arccosh(1.0 + k * k * d * d / (2.0 * speed[start[0]] * speed[r])) / k, d


def test_linear_speed_converges_at_second_order():
    """Beyond 0.3 of the side from the start: the RMS relative error falls by ≥ 2^1.8 per halving
    of the cells (the first order's by ≈ 2^0.6), the largest by ≥ 2^1.5."""
    k = 1.5
    rms, peak = [], []
    for n in (50, 100, 200):
        field, h, speed = linear_speed_field(n, k=k)
        start = (n // 5, n // 5)
        cost = Planner(field, solver="eikonal").cost_to_go(start).cost
        exact, d = linear_speed_time(n, start, h, speed, k)
        far = d > 0.3
        err = np.abs(cost[far] - exact[far]) / exact[far]
        rms.append(np.sqrt(np.mean(err ** 2)))
        peak.append(err.max())
    orders = np.log2(np.array(rms[:-1]) / np.array(rms[1:]))
    assert (orders >= 1.8).all(), (rms, orders)
    assert (np.log2(np.array(peak[:-1]) / np.array(peak[1:])) >= 1.5).all(), peak
