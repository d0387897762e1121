"""The convex envelope F** of mixed units (a weak norm plus a strong skew part, fixed parts).

Oracles built here: the unit's cost per metre from its two parts' closed forms
(``F(u) = sqrt(uᵀWu) + s(c + ⟨b, u⟩)``, ``W = R(φw) diag(λ_along, λ_across) R(φw)ᵀ``,
``c = (λ1 + λ2)/2``, ``b = (λ1 − λ2)/2·(cos φs, sin φs)``), and its envelope by brute force over
pairs of directions, ``F**(u) = min a·F(u1) + b·F(u2)`` with ``a·u1 + b·u2 = u``, on grids
refined twice round the best pair; the graph oracle is scipy's shortest paths on a graph built
here with ``F**``-priced arcs; the loop oracle a linear programme over sampled directions.
"""
from __future__ import annotations

import json
import math
from functools import lru_cache

import affine
import numpy as np
import pytest
from click.testing import CliRunner
from conftest import write_raster
from scipy.optimize import linprog
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from anisonav import Planner, parse_legend
from anisonav.cli.main import cli
from anisonav.model.envelope import coefficient_gaps, envelope_cost, unit_gaps
from anisonav.search.eikonal.march import MAX_GAPS
from anisonav.terrain import compile_terrain_field

CELL = 10.0
TRANSFORM = affine.Affine(CELL, 0, 0, 0, -CELL, 0)

#: (weak eigenvalues, weak azimuth, strong eigenvalues, strong azimuth): random-looking weak
#: ellipses and strong parts with a negative eigenvalue, each part at its own azimuth.
UNITS = [
    ((1.0, 1.0), 0.0, (5.0, -3.0), 0.0),
    ((1.5, 6.0), 20.0, (9.0, -3.0), 130.0),
    ((0.5, 2.0), 75.0, (4.0, -2.0), 250.0),
    ((3.0, 0.4), 160.0, (16.0, -1.0), 300.0),
    ((1.0, 2.0), 45.0, (2.0, -0.8), 45.0),
]


def _random_units(seed, count):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        weak = tuple(float(v) for v in rng.uniform(0.2, 4.0, 2))
        along = float(rng.uniform(1.0, 20.0))
        strong = (along, -float(rng.uniform(0.05, 0.6)) * along)  # no gaining loop alone
        out.append((weak, float(rng.uniform(0, 360)), strong, float(rng.uniform(0, 360))))
    return out


RANDOM_UNITS = _random_units(11, 3)


def six(unit) -> np.ndarray:
    """``[w11, w12, w22, c, b1, b2]`` of a unit from its parts, by the formulas above."""
    (l1, l2), weak_az, (s1, s2), strong_az = unit
    phi = math.radians(90.0 - weak_az)
    rot = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    w = rot @ np.diag([l1, l2]) @ rot.T
    psi = math.radians(90.0 - strong_az)
    r = 0.5 * (s1 - s2)
    return np.array([w[0, 0], w[0, 1], w[1, 1], 0.5 * (s1 + s2), r * math.cos(psi),
                     r * math.sin(psi)])


def cost(co, theta):
    """F along ground angles ``theta`` (radians counter-clockwise from east)."""
    w11, w12, w22, c, b1, b2 = co
    x, y = np.cos(theta), np.sin(theta)
    f = c + b1 * x + b2 * y
    return np.sqrt(w11 * x * x + 2 * w12 * x * y + w22 * y * y) + np.sign(f) * np.sqrt(np.abs(f))


def _best_pair(co, theta, alpha, beta):
    """The least ``a·F(θ − α) + b·F(θ + β)`` over the grid ``alpha × beta`` (``α + β < π``)."""
    alpha, beta = np.clip(alpha, 1e-12, np.pi), np.clip(beta, 1e-12, np.pi)
    f1, f2 = cost(co, theta - alpha)[:, None], cost(co, theta + beta)[None, :]
    a_, b_ = alpha[:, None], beta[None, :]
    s = np.sin(a_ + b_)
    with np.errstate(divide="ignore", invalid="ignore"):
        value = np.where((a_ + b_ < np.pi) & (s > 0), (np.sin(b_) * f1 + np.sin(a_) * f2) / s,
                         np.inf)
    i, j = np.unravel_index(np.argmin(value), value.shape)
    return float(value[i, j]), float(alpha[i]), float(beta[j])


def brute_envelope(co, theta):
    """``(F**(θ), first leg, second leg)`` by brute force (legs None where ``F** = F``)."""
    plain = float(cost(co, np.array([theta]))[0])
    step = np.pi / 1200
    grid = (np.arange(1200) + 0.5) * step
    best, alpha, beta = _best_pair(co, theta, grid, grid)
    for _ in range(2):  # refine round the best pair: ±2 steps in 200
        fine = np.linspace(-2 * step, 2 * step, 201)
        best, alpha, beta = _best_pair(co, theta, alpha + fine, beta + fine)
        step = 4 * step / 200
    if best >= plain - 1e-12 * max(1.0, abs(plain)):  # no pair cheaper beyond rounding
        return plain, None, None
    return best, theta - alpha, theta + beta


def brute_gaps(unit) -> tuple:
    """The envelope's gaps ``(first, second, F(first), F(second))`` of a unit (or of six
    coefficients), their legs by brute force at targets every 4°, pairs of legs found more than
    once kept once."""
    return _brute_gaps(tuple(float(x) for x in (six(unit) if len(unit) == 4 else unit)))


@lru_cache(maxsize=None)
def _brute_gaps(co) -> tuple:
    scale = float(np.abs(cost(co, np.linspace(0, 2 * np.pi, 3600))).max())
    gaps = []
    for theta in np.radians(np.arange(0.0, 360.0, 4.0) + 0.37):
        value, first, second = brute_envelope(co, theta)
        if first is None or value > float(cost(co, np.array([theta]))[0]) - 1e-6 * scale:
            continue
        first, second = first % (2 * np.pi), first % (2 * np.pi) + (second - first)
        if not any(abs((first - g[0] + np.pi) % (2 * np.pi) - np.pi) < 1e-3 for g in gaps):
            gaps.append((first, second))
    return tuple((a, b, float(cost(co, np.array([a]))[0]), float(cost(co, np.array([b]))[0]))
                 for a, b in gaps)


def oracle_envelope(unit, theta):
    """F** at angles ``theta`` from the brute-force gaps: the chord between a gap's legs inside
    it, F elsewhere."""
    co = six(unit) if len(unit) == 4 else unit
    theta = np.asarray(theta, dtype=float)
    out = cost(co, theta)
    for first, second, f1, f2 in brute_gaps(unit):
        rel = (theta - first) % (2 * np.pi)
        width = second - first
        inside = (rel > 0) & (rel < width)
        chord = (np.sin(width - rel) * f1 + np.sin(rel) * f2) / np.sin(width)
        out = np.where(inside, np.minimum(out, chord), out)
    return out


def legend_text(unit, around: str = "") -> str:
    (l1, l2), weak_az, (s1, s2), strong_az = unit
    return f"""
units:
  - value: 1
    name: ploughed slope
    anisotropy: mixed
    weak: {{eigenvalues: [{l1!r}, {l2!r}], azimuth: {weak_az!r}}}
    strong: {{eigenvalues: [{s1!r}, {s2!r}], azimuth: {strong_az!r}}}
  - {{value: 2, name: grass, anisotropy: isotropic, cost: 2.5}}
  - {{value: 3, name: rock, impassable: true}}
{around}"""


def mixed_field(unit, labels):
    return compile_terrain_field(labels, parse_legend(legend_text(unit)), transform=TRANSFORM)


def unit_vectors(theta):
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


# -- the envelope itself ---------------------------------------------------------------------------

@pytest.mark.parametrize("unit", UNITS + RANDOM_UNITS)
def test_mixed_envelope_matches_brute_force(unit):
    co = six(unit)
    targets = np.linspace(0, 2 * np.pi, 25)[:-1] + 0.0123
    ours = envelope_cost("mixed", co, unit_vectors(targets))
    brute = np.array([brute_envelope(co, t)[0] for t in targets])
    plain = cost(co, targets)
    scale = float(np.abs(plain).max())
    assert np.all(ours <= plain + 1e-12 * scale)
    np.testing.assert_allclose(ours, brute, rtol=0, atol=1e-7 * scale)
    assert np.any(brute < plain - 1e-3 * scale)  # the unit is not convex: some direction zig-zags
    assert 1 <= len(unit_gaps("mixed", co)) <= MAX_GAPS  # the eikonal unit rows hold them all


@pytest.mark.parametrize("unit", UNITS[:3])
def test_mixed_envelope_legs_are_the_brute_force_contacts(unit):
    ours = sorted(((g.first % (2 * np.pi), g.second % (2 * np.pi)) for g in unit_gaps(
        "mixed", six(unit))))
    brute = sorted((a % (2 * np.pi), b % (2 * np.pi)) for a, b, _, _ in brute_gaps(unit))
    assert len(ours) == len(brute) >= 1
    np.testing.assert_allclose(ours, brute, atol=1e-4)


def test_the_field_holds_the_units_six_coefficients():
    field = mixed_field(UNITS[1], np.ones((4, 5), int))
    assert field.coefficients is None and int(field.anisotropy[0]) == 3
    np.testing.assert_allclose(field.unit_coefficients()[0], six(UNITS[1]), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("strong", [(4.0, 1.0), (9.0, 0.0), (2.0, 2.0)])
def test_convex_mixed_units_have_no_gap(strong):
    """A strong part without a negative eigenvalue: the sum of two convex parts is convex."""
    unit = ((1.5, 6.0), 20.0, strong, 130.0)
    co = six(unit)
    assert coefficient_gaps(co) == ()
    theta = np.linspace(0, 2 * np.pi, 73)
    np.testing.assert_array_equal(envelope_cost("mixed", co, unit_vectors(theta)),
                                  cost(co, theta))
    assert all(brute_envelope(co, t)[1] is None for t in theta[::6])
    field = mixed_field(unit, np.ones((12, 12), int))
    planner = Planner(field, solver="eikonal")
    assert planner.method == "eikonal" and planner.eikonal.relaxed == []


def test_a_unit_with_gaining_loops_has_no_envelope():
    """A faint weak part beside a strong one whose eigenvalue ratio is −0.9 (the strong part alone
    gains round loops below −0.657): no linear potential bounds F (the LP below), so no F**."""
    co = np.array([1e-4, 0.0, 1e-4, 0.05, 0.95, 0.0])  # eigenvalues 1 and −0.9 along east
    theta = np.linspace(0, 2 * np.pi, 3600, endpoint=False)
    # maximise t subject to F(u_k) − ⟨ℓ, u_k⟩ ≥ t: variables (ℓx, ℓy, t)
    lp = linprog([0, 0, -1], A_ub=np.column_stack([np.cos(theta), np.sin(theta), np.ones_like(theta)]),
                 b_ub=cost(co, theta), bounds=[(-10, 10), (-10, 10), (None, None)])
    assert lp.status == 0 and -lp.fun < 0
    assert coefficient_gaps(co) is None
    u = unit_vectors(theta[:10])
    np.testing.assert_array_equal(envelope_cost("mixed", co, u), cost(co, theta[:10]))


# -- through the searches --------------------------------------------------------------------------

def oracle_costs(unit, shape, size, start):
    """scipy's shortest paths from ``start`` on the uniform unit's stencil graph, every arc
    ``|g|·F**(ĝ)`` by the brute force (Johnson's algorithm: arcs may gain)."""
    from anisonav.model.stencils import stencil

    rows, cols = shape
    offsets = stencil(size)
    ground = np.column_stack([offsets[:, 0] * CELL, -offsets[:, 1] * CELL]).astype(float)
    weight = np.hypot(ground[:, 0], ground[:, 1]) * oracle_envelope(
        unit, np.arctan2(ground[:, 1], ground[:, 0]))
    r, c = np.mgrid[0:rows, 0:cols]
    tails, heads, weights = [], [], []
    for (dc, dr), w in zip(offsets, weight):
        r2, c2 = r + dr, c + dc
        ok = (r2 >= 0) & (r2 < rows) & (c2 >= 0) & (c2 < cols)
        tails.append((r * cols + c)[ok])
        heads.append((r2 * cols + c2)[ok])
        weights.append(np.full(int(ok.sum()), w))
    graph = csr_matrix((np.concatenate(weights), (np.concatenate(tails), np.concatenate(heads))),
                       shape=(rows * cols, rows * cols))
    dist = shortest_path(graph, method="J", indices=[start[0] * cols + start[1]])
    return dist[0].reshape(shape), float(weight.min())


@pytest.mark.parametrize("unit, size", [(UNITS[0], 16), (UNITS[1], 32), (RANDOM_UNITS[0], 16)])
def test_relaxed_graph_matches_scipy_on_envelope_priced_arcs(unit, size):
    shape, start = (13, 15), (6, 7)
    expected, least = oracle_costs(unit, shape, size, start)
    field = mixed_field(unit, np.ones(shape, int))
    got = Planner(field, size).cost_to_go(start).cost
    scale = np.maximum(np.abs(expected), 1.0)
    np.testing.assert_allclose(got / scale, expected / scale, rtol=0, atol=1e-7)
    unrelaxed = Planner(field, size, relax=False).cost_to_go(start).cost
    assert np.all(got <= unrelaxed + 1e-9 * scale) and np.any(got < unrelaxed - 1e-3 * scale)


@pytest.mark.parametrize("unit", [UNITS[0], UNITS[2]])
def test_eikonal_solver_runs_on_a_mixed_unit_and_meets_its_envelope(unit):
    field = mixed_field(unit, np.ones((81, 81), int))
    start = (40, 40)
    planner = Planner(field, solver="eikonal")
    assert planner.method == "eikonal" and planner.eikonal.relaxed == ["ploughed slope"]
    ctg = planner.cost_to_go(start)
    assert ctg.method == "eikonal"
    r, c = np.mgrid[0:81, 0:81]
    east, north = (c - start[1]) * CELL, -(r - start[0]) * CELL
    distance = np.hypot(east, north)
    far = distance > 10 * CELL
    exact = distance[far] * oracle_envelope(unit, np.arctan2(north[far], east[far]))
    scale = np.abs(exact).max()
    err = (ctg.cost[far] - exact) / np.maximum(np.abs(exact), 1e-3 * scale)
    assert np.abs(err).max() <= 1e-3
    assert np.all(ctg.cost[far] >= exact - 1e-5 * scale)


# -- switchbacks -----------------------------------------------------------------------------------

def _legs_match(azimuths, unit, atol_rad=1e-3):
    """Whether a switchback's two azimuths are the two legs of one brute-force gap."""
    legs = sorted(math.radians(90.0 - a) % (2 * np.pi) for a in azimuths)
    for first, second, _, _ in brute_gaps(unit):
        pair = sorted((first % (2 * np.pi), second % (2 * np.pi)))
        if all(abs((x - y + np.pi) % (2 * np.pi) - np.pi) <= atol_rad for x, y in zip(legs, pair)):
            return True
    return False


def test_a_plan_across_a_uniform_mixed_unit_is_one_relaxed_switchback():
    unit = UNITS[1]
    field = mixed_field(unit, np.ones((40, 60), int))
    first, second, _, _ = brute_gaps(unit)[0]
    middle = 0.5 * (first + second)  # a direction in the middle of a gap
    start = (35, 25)
    goal = (start[0] - round(30 * math.sin(middle)), start[1] + round(30 * math.cos(middle)))
    path = Planner(field, 32).plan(start, [goal]).paths[0]
    east, north = (goal[1] - start[1]) * CELL, -(goal[0] - start[0]) * CELL
    theta = math.atan2(north, east)
    envelope = float(oracle_envelope(unit, np.array([theta]))[0])
    assert envelope < float(cost(six(unit), np.array([theta]))[0]) - 0.05  # the zig-zag pays
    assert len(path.xy) == 2
    assert path.cost == pytest.approx(envelope * math.hypot(east, north), rel=1e-7)
    [switchback] = path.switchbacks
    assert _legs_match(switchback.azimuths, unit)
    assert sum(switchback.shares) == pytest.approx(1.0)


def test_a_plan_across_a_mixed_band_reports_its_legs(tmp_path):
    """Grass, a band of the mixed unit, grass: the path bends at the band's edges and zig-zags
    across it, on its envelope's legs (the API's switchbacks and the GeoJSON's)."""
    unit = UNITS[1]
    labels = np.full((40, 60), 2, np.uint8)
    labels[:, 20:40] = 1
    field = mixed_field(unit, labels)
    start, goal = (36, 3), (3, 56)
    path = Planner(field, 32).plan(start, [goal]).paths[0]
    assert path.switchbacks and all(_legs_match(s.azimuths, unit) for s in path.switchbacks)
    assert path.cost < Planner(field, 32, relax=False, refine=False).plan(
        start, [goal]).paths[0].cost
    raster = write_raster(tmp_path / "band.tif", labels)
    (tmp_path / "legend.yaml").write_text(legend_text(unit))
    out = tmp_path / "p.geojson"
    result = CliRunner().invoke(cli, ["plan", str(raster), "-l", str(tmp_path / "legend.yaml"),
                                       "--pixel", "--start", "3,36", "--goal", "56,3",
                                       "-o", str(out)])
    assert result.exit_code == 0, result.output
    [feature] = json.loads(out.read_text())["features"]
    switchbacks = feature["properties"]["switchbacks"]
    assert switchbacks and all(_legs_match(s["azimuths"], unit) for s in switchbacks)


def test_unrelaxed_mixed_unit_drives_the_same_switchback():
    """``relax=False`` keeps F in the tables: the refinement drives the zig-zag with explicit
    vertices, on the same legs, for the same saving, as the one relaxed segment."""
    unit = UNITS[1]
    field = mixed_field(unit, np.ones((40, 60), int))
    first, second, _, _ = brute_gaps(unit)[0]
    middle = 0.5 * (first + second)
    start = (35, 25)
    goal = (start[0] - round(30 * math.sin(middle)), start[1] + round(30 * math.cos(middle)))
    driven = Planner(field, 32, relax=False).plan(start, [goal]).paths[0]
    relaxed = Planner(field, 32).plan(start, [goal]).paths[0]
    [explicit], [envelope] = driven.switchbacks, relaxed.switchbacks
    assert len(driven.xy) >= 3 and len(relaxed.xy) == 2
    assert _legs_match(explicit.azimuths, unit) and _legs_match(envelope.azimuths, unit)
    assert explicit.saved == pytest.approx(envelope.saved, rel=1e-6)
    assert driven.cost == pytest.approx(relaxed.cost, rel=1e-7)
