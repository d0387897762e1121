"""The engine against scikit-image, analytic results and the paper's behaviours (issue 3)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import Bounds, LinearConstraint, milp
from skimage.graph import MCP_Geometric

from anisonav import Planner, compile_field, parse_legend
from anisonav.model.stencils import stencil

#: These tests check the stencil graph itself (anisonav 0.1's model): no convex relaxation,
#: no refinement (docs/continuum.md; tests/test_refine.py covers those).
GRAPH = dict(relax=False, refine=False)


def isotropic_legend(costs):
    units = ", ".join(f"{{value: {v}, name: u{v}, anisotropy: isotropic, cost: {c!r}}}"
                      for v, c in costs.items())
    return parse_legend(f"units: [{units}]")


def test_isotropic_8_neighbours_segment_rule_equals_mcp_geometric():
    rng = np.random.default_rng(7)
    costs = {v: float(c) for v, c in zip(range(1, 6), rng.uniform(0.5, 9.0, 5))}
    labels = rng.integers(1, 6, size=(40, 55)).astype(np.uint8)
    per_cell = np.vectorize(costs.get)(labels).astype(float)
    start = (17, 23)
    mcp = MCP_Geometric(per_cell, fully_connected=True)
    expected, _ = mcp.find_costs([start])
    field = compile_field(labels, isotropic_legend(costs))
    got = Planner(field, neighbourhood=8, edge_cost="segment", **GRAPH).cost_to_go(start).cost
    np.testing.assert_allclose(got, expected, rtol=1e-9)


def uniform_field(spec, size=41):
    legend = parse_legend(f"units: [{{value: 1, name: ground, {spec}}}]")
    return compile_field(np.ones((size, size), np.uint8), legend)


def cheapest_combination(offsets, weights, delta):
    """min Σ n_k w_k over non-negative integers with Σ n_k d_k = delta (a tiny integer program)."""
    a = np.array(offsets, float).T
    res = milp(c=weights, constraints=LinearConstraint(a, delta, delta),
               integrality=np.ones(len(weights)), bounds=Bounds(0, np.inf))
    assert res.success
    return res.fun


@pytest.mark.parametrize("spec", [
    "anisotropy: weak, eigenvalues: [2.0, 9.0], azimuth: 30",
    "anisotropy: strong, eigenvalues: [5.0, -3.0], azimuth: 45",
    "anisotropy: strong, eigenvalues: [50.0, 3.0], azimuth: 200",
    "anisotropy: isotropic, eigenvalue: 4.0",
])
@pytest.mark.parametrize("size", [8, 16, 32])
def test_uniform_map_cost_is_the_cheapest_stencil_combination(spec, size):
    field = uniform_field(spec)
    planner = Planner(field, neighbourhood=size, **GRAPH)
    offsets = planner.tables.offsets
    weights = planner.tables.cost[0, 0]
    start = (20, 20)
    goals = [(12, 27), (26, 13), (20, 29), (15, 20), (27, 24)]
    result = planner.plan(start, goals)
    for goal, path in zip(goals, result.paths):
        delta = (goal[1] - start[1], goal[0] - start[0])
        assert path.cost == pytest.approx(cheapest_combination(offsets, weights, delta), rel=1e-9, abs=1e-9)


def test_weights_used_by_the_integer_program_are_the_tensor_costs():
    """Guard the previous test's premise: the table entry of an offset is |g|·F(ĝ) of the unit."""
    field = uniform_field("anisotropy: strong, eigenvalues: [5.0, -3.0], azimuth: 45")
    planner = Planner(field, neighbourhood=8, **GRAPH)
    k = [tuple(o) for o in planner.tables.offsets.tolist()].index((1, -1))  # north-east: uphill
    assert planner.tables.cost[0, 0, k] == pytest.approx(math.sqrt(2) * math.sqrt(5), rel=1e-12)


def stencil_angular_error(size):
    """Worst relative excess of the stencil's cost over the Euclidean one: 1/cos(gap/2) − 1."""
    angles = np.sort(np.arctan2(-stencil(size)[:, 1], stencil(size)[:, 0]) % (2 * np.pi))
    gaps = np.diff(np.concatenate([angles, angles[:1] + 2 * np.pi]))
    return 1.0 / math.cos(gaps.max() / 2) - 1.0


def test_stencil_angular_error_of_32_neighbours_is_1_3_percent():
    assert stencil_angular_error(32) == pytest.approx(1 / math.cos(math.atan(1 / 3) / 2) - 1)
    assert 0.0130 < stencil_angular_error(32) < 0.0131  # 1.31 %
    assert stencil_angular_error(8) == pytest.approx(1 / math.cos(math.pi / 8) - 1)


def test_uniform_isotropic_32_is_within_the_angular_error_of_euclidean():
    field = uniform_field("anisotropy: isotropic, cost: 3.0", size=81)
    ctg = Planner(field, neighbourhood=32, **GRAPH).cost_to_go((40, 40))
    rows, cols = np.mgrid[0:81, 0:81]
    euclid = 3.0 * np.hypot(rows - 40, cols - 40)
    ratio = ctg.cost[euclid > 0] / euclid[euclid > 0]
    assert ratio.min() >= 1 - 1e-12
    assert ratio.max() <= 1 + stencil_angular_error(32) + 1e-12
    assert ratio.max() > 1 + 0.9 * stencil_angular_error(32)  # the bound is attained, not loose


# -- the paper's behaviours on a Figs. 3–4 hill side -----------------------------------------

def hillside(meadow):
    legend = parse_legend(f"""
units:
  - {{value: 1, name: meadow, anisotropy: strong, eigenvalues: {meadow}, azimuth: 0}}
  - {{value: 2, name: road, anisotropy: strong, eigenvalues: [5, -3], azimuth: 45}}
""")
    size = 80
    rows, cols = np.mgrid[0:size, 0:size]
    labels = np.where(np.abs((size - 1 - rows) - cols) <= 1, 2, 1).astype(np.uint8)
    return compile_field(labels, legend, transform=None)


def road_share(path):
    return path.per_unit.get("road").length / path.length if "road" in path.per_unit else 0.0


def test_ascent_rides_the_road():
    field = hillside("[50, 3]")
    result = Planner(field, **GRAPH).plan((72, 4), [(4, 72)])
    assert result.method in ("astar", "dijkstra")
    assert road_share(result.paths[0]) > 0.9


def test_with_meadow_gains_descent_costs_less_and_uses_less_road():
    start, goal = (5, 40), (75, 40)  # straight down-slope, the road crossing between them
    without = Planner(hillside("[50, 3]"), **GRAPH).plan(start, [goal]).paths[0]
    planner = Planner(hillside("[50, -1]"), **GRAPH)
    assert planner.potential is not None and planner.margin >= 0  # Fig. 4 admits a potential
    with_gain = planner.plan(start, [goal]).paths[0]
    assert with_gain.cost < without.cost
    assert with_gain.per_unit["road"].length < without.per_unit["road"].length
