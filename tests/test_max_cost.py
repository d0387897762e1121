"""``max_cost`` in the searches that are not Dijkstra's: the label-correcting search stops at
the cap plus the largest gain of a simple path (anisonav/search/exact/bellman.py), the eikonal solver
and the coarse heuristic's A* mask their outputs.  Oracles: scipy's Bellman–Ford on the explicit
stencil graph built in tests/test_engine_oracles.py, and the planners' own uncapped fields."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse.csgraph import bellman_ford
from test_engine_oracles import GRAPH, legend_yaml, oracle_graph, oracle_units, two_slope_map

from anisonav import NegativeLoopError, Planner, UnreachableError, compile_field, parse_legend

NORTH_UP = np.array([[1.0, 0.0], [0.0, -1.0]])  # compile_field's unit pixels

#: Two small hill-side patches whose gains point opposite ways (no linear potential serves
#: both: the label-correcting search), far apart on flat ground (no loop can gain).
SPECS = [(1, ("strong", [10.0, -6.0], 0.0)), (2, ("strong", [10.0, -6.0], 180.0)), (3, None),
         (5, ("isotropic", [10.0, 10.0], 0.0))]


def local_gains(shape=(40, 120)):
    labels = np.full(shape, 5, np.uint8)
    labels[10:12, 10:12] = 1
    labels[30:32, 100:102] = 2
    labels[20:25, 60] = 3
    return labels


@pytest.fixture(scope="module")
def world():
    labels = local_gains()
    field = compile_field(labels, parse_legend(legend_yaml(SPECS)))
    graph = oracle_graph(oracle_units(SPECS), labels, NORTH_UP, 8, "segment")
    return labels, field, graph


def expected(graph, starts, cols):
    return np.vstack([bellman_ford(graph, indices=r * cols + c) for r, c in starts]).min(axis=0)


@pytest.mark.parametrize("starts", [[(20, 20)], [(20, 20), (5, 110)], [(11, 11), (30, 100)]])
@pytest.mark.parametrize("cap", [0.0, 30.0, 60.0, 1e9])
def test_label_correcting_cap_matches_scipy_and_stops_early(world, starts, cap):
    labels, field, graph = world
    cols = labels.shape[1]
    best = expected(graph, starts, cols)
    full = Planner(field, neighbourhood=8, **GRAPH)
    capped = Planner(field, neighbourhood=8, max_cost=cap, **GRAPH)
    assert capped.method == "label-correcting"
    where = dict(starts=starts) if len(starts) > 1 else dict(start=starts[0])
    ctg = capped.cost_to_go(**where)
    got = ctg.cost.reshape(-1)
    scale = np.abs(best[np.isfinite(best)]).max()
    within = best <= cap - 1e-9 * scale
    beyond = ~(best <= cap + 1e-9 * scale)
    np.testing.assert_allclose(got[within], best[within], rtol=1e-10, atol=1e-10 * scale)
    assert np.isinf(got[beyond]).all()
    assert (ctg.direction.reshape(-1)[beyond] == -1).all()
    # every cell within the cap leads back to a start along cells of the search tree
    assert (ctg.direction.reshape(-1)[within & ~np.isin(
        np.arange(best.size), [r * cols + c for r, c in starts])] >= 0).all()
    # No label above the bound (the cap less the least reduced cost of a simple path), so
    # small caps leave most of the map unlabelled.
    cells = [tuple(s) for s in starts]
    dist, _, _, labelled, _, shift = capped.search(cells, [])
    everything = full.search(cells, [])[3]
    assert capped._slack < 0
    assert dist[np.isfinite(dist)].max() <= capped._label_bound(cells, shift)
    # the pass over the cells near gaining units gives the slack of the pass over every cell
    from anisonav.search.exact.bellman import simple_path_slack

    everywhere = simple_path_slack(capped.arrays, capped.variant, capped.graph.reduction,
                                   np.ones(labels.shape, dtype=bool))
    assert capped._slack == pytest.approx(everywhere, rel=1e-12, abs=1e-12)
    if cap <= 30.0 and len(starts) == 1:
        assert labelled < 0.5 * everything
    if cap == 1e9:
        assert labelled == everything


def test_label_correcting_cap_goals_within_and_beyond(world):
    labels, field, graph = world
    cols = labels.shape[1]
    start = (20, 20)
    best = bellman_ford(graph, indices=start[0] * cols + start[1])
    cap = 40.0
    inside = [divmod(int(i), cols) for i in np.flatnonzero((best < cap - 1) & (best > cap - 10))]
    outside = [divmod(int(i), cols) for i in np.flatnonzero(best > cap + 1)]
    planner = Planner(field, neighbourhood=8, max_cost=cap, **GRAPH)
    result = planner.plan(start, inside[:3])
    assert result.method == "label-correcting"
    for goal, path in zip(inside[:3], result.paths):
        assert path.cost == pytest.approx(best[goal[0] * cols + goal[1]], rel=1e-10)
    with pytest.raises(UnreachableError, match="within max_cost 40"):
        planner.plan(start, outside[:1])


def test_a_negative_loop_within_the_cap_is_still_found():
    """Two hill sides with opposite gains side by side: loops gain; a cap that lets the search
    reach them still reports the loop (bellman.py: going round stays under the bound)."""
    specs, labels = two_slope_map(wall=False)
    field = compile_field(labels, parse_legend(legend_yaml(specs)))
    for cap in (0.0, 5.0, 1e6):
        with pytest.raises(NegativeLoopError):
            Planner(field, neighbourhood=8, max_cost=cap, **GRAPH).cost_to_go((0, 0))


def test_gains_everywhere_the_search_runs_whole_and_is_masked():
    """Where most cells may gain, the bound would be loose: no pruning (no pass over the arcs),
    and the field is masked at the cap, exact within it."""
    specs, labels = two_slope_map(wall=True)
    field = compile_field(labels, parse_legend(legend_yaml(specs)))
    graph = oracle_graph(oracle_units(specs), labels, NORTH_UP, 8, "segment")
    start = (0, 1)
    best = bellman_ford(graph, indices=start[0] * labels.shape[1] + start[1])
    cap = max(float(np.median(best[np.isfinite(best)])), 0.0)  # costs may be negative here
    planner = Planner(field, neighbourhood=8, max_cost=cap, **GRAPH)
    assert planner.method == "label-correcting"
    assert planner._label_bound([start]) == np.inf
    got = planner.cost_to_go(start).cost.reshape(-1)
    within, beyond = best <= cap - 1e-9, ~(best <= cap + 1e-9)
    np.testing.assert_allclose(got[within], best[within], rtol=1e-10, atol=1e-10)
    assert within.any() and np.isinf(got[beyond]).all()


# -- the searches that mask: eikonal solver, coarse heuristic ------------------------------------

def friction_field(seed=3, shape=(30, 36)):
    rng = np.random.default_rng(seed)
    labels = rng.choice([1, 2], size=shape, p=[0.7, 0.3]).astype(np.uint8)
    legend = parse_legend("units:\n  - {value: 1, name: a, anisotropy: isotropic, cost: 1}\n"
                          "  - {value: 2, name: b, anisotropy: weak, costs: [1, 4], azimuth: 30}")
    return compile_field(labels, legend)


@pytest.mark.parametrize("options", [dict(solver="eikonal"), dict(heuristic="coarse"),
                                     dict(heuristic="coarse", corridor=True)])
def test_masking_searches_keep_the_field_within_and_refuse_goals_beyond(options):
    field = friction_field()
    start = (15, 18)
    full = Planner(field, neighbourhood=16, **options)
    cost = full.cost_to_go(start).cost
    cap = float(np.percentile(cost[np.isfinite(cost)], 35))
    capped = Planner(field, neighbourhood=16, max_cost=cap, **options)
    ctg = capped.cost_to_go(start)
    within = cost <= cap
    np.testing.assert_array_equal(ctg.cost, np.where(within, cost, np.inf))
    assert (ctg.direction[~within] == -1).all()
    rows, cols = np.nonzero(cost > cap * 1.2)
    far = (int(rows[0]), int(cols[0]))
    rows, cols = np.nonzero((cost < cap * 0.8) & (cost > cap * 0.5))
    near = (int(rows[0]), int(cols[0]))
    path = capped.plan(start, [near]).paths[0]
    assert path.cost == pytest.approx(full.plan(start, [near]).paths[0].cost, rel=1e-12)
    with pytest.raises(UnreachableError, match="max_cost"):
        capped.plan(start, [far])
