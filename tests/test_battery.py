"""Plans with a finite battery (docs/battery.md) against an independent oracle.

The oracle is value iteration of ``b(v) = max_u min(b(u) − c(uv), B)`` (an arc allowed only
where ``b(u) − c(uv) ≥ R``) on the explicit stencil graph that tests/test_engine_oracles.py
builds from the definitions of the arc-cost rules, never through the engine's tables.  It runs
to its fixed point, which exists because charges never exceed ``B``: a loop that gains only
fills the battery.
"""
from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES
from test_engine_oracles import (
    GRAPH,
    TRANSFORMS,
    legend_yaml,
    oracle_graph,
    oracle_units,
    random_legend,
)

from anisonav import Planner, compile_field, parse_legend
from anisonav.search.battery import Battery
from anisonav.search.battery_plan import charge_search

# -- the oracle -------------------------------------------------------------------------------


def value_iteration(graph, start, capacity, initial, reserve, sweeps=200_000):
    """The most charge at every node (``-inf``: unreachable), by Bellman's value iteration."""
    arcs = graph.tocoo()
    src, dst, cost = arcs.row, arcs.col, arcs.data
    charge = np.full(graph.shape[0], -np.inf)
    charge[start] = initial
    for _ in range(sweeps):
        left = charge[src] - cost
        allowed = left >= reserve
        arrive = np.full(graph.shape[0], -np.inf)
        np.maximum.at(arrive, dst[allowed], np.minimum(left[allowed], capacity))
        new = np.maximum(charge, arrive)
        if np.array_equal(new, charge):
            return charge
        charge = new
    raise AssertionError("value iteration did not reach its fixed point")


def sample(name):
    from anisonav.app.inputs import compile_raster, load_inputs
    from anisonav.query import TerrainInputs

    folder = SAMPLES / name
    legend, raster = load_inputs(str(folder / f"{name}.tif"), str(folder / "legend.yaml"))
    return compile_raster(raster, legend, TerrainInputs())


# -- random maps with gains, against the oracle -----------------------------------------------

CASES = [(seed, flavour, size, rule, tname)
         for seed, (flavour, size, rule, tname) in enumerate(
             [(f, s, r, t) for f in ("positive", "one-gain", "gains")
              for s, r, t in ((8, "segment", "square"), (16, "origin", "non-square"),
                              (32, "segment", "rotated"), (8, "origin", "square"))])]


@pytest.mark.parametrize("seed,flavour,size,rule,tname", CASES)
def test_charge_matches_value_iteration(seed, flavour, size, rule, tname):
    rng = np.random.default_rng(2600 + seed)
    specs = random_legend(rng, flavour)
    rows, cols = 7, 9
    labels = rng.choice([1, 2, 3, 4], size=(rows, cols), p=[0.35, 0.3, 0.25, 0.1]).astype(np.uint8)
    start = (3, 4)
    labels[start] = 1
    transform = TRANSFORMS[tname]
    field = compile_field(labels, parse_legend(legend_yaml(specs)), transform=transform)
    jac = np.array([[transform.a, transform.b], [transform.d, transform.e]])
    graph = oracle_graph(oracle_units(specs), labels, jac, size, rule)
    planner = Planner(field, neighbourhood=size, edge_cost=rule, **GRAPH)
    scale = float(np.abs(graph.data).max())
    for trial in range(3):
        capacity = float(rng.uniform(1.0, 6.0) * scale)
        battery = Battery(capacity, float(rng.uniform(0.3, 1.0) * capacity),
                          float(rng.uniform(0.0, 0.2) * capacity))
        expected = value_iteration(graph, start[0] * cols + start[1], battery.capacity,
                                   battery.charge, battery.reserve)
        found = charge_search(planner, battery, start)
        got = found.charge.reshape(-1)
        assert np.array_equal(np.isfinite(got), np.isfinite(expected)), (trial, battery)
        finite = np.isfinite(expected)
        np.testing.assert_allclose(got[finite], expected[finite], rtol=0, atol=1e-9 * capacity)
        # The raster holds the same charges; paths arrive with them, never below the reserve.
        raster = found.charge_raster
        assert np.array_equal(np.isnan(raster), ~np.isfinite(found.charge))
        goals = [(r, c) for r in range(rows) for c in range(cols)
                 if finite[r * cols + c] and (r, c) != start][:: 5]
        if not goals:
            continue
        plan = planner.plan(start, goals, battery=battery)
        for path in plan.paths:
            use = path.battery
            want = expected[path.goal[0] * cols + path.goal[1]]
            assert use.charge_end == pytest.approx(want, rel=0, abs=1e-9 * capacity)
            assert use.min_charge >= battery.reserve - 1e-9 * capacity
            assert use.charge_profile.max() <= battery.capacity
            assert len(use.charge_profile) == len(path.cells)
            # charge_end = charge_start − cost − wasted_gain, whatever the loops driven.
            assert use.energy_used == pytest.approx(path.cost + use.wasted_gain,
                                                    rel=1e-9, abs=1e-9 * capacity)

