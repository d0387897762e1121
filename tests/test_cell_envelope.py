"""The convex envelope F** of strong cells with per-cell coefficients (terrain legends): one table
over t = c/|b| in the engine, checked against the sampled hull of a fixed unit
(:mod:`anisonav.model.envelope`, an independent algorithm) and a brute force over pairs of legs,
and the relaxed per-cell graph against scipy on a graph built here from those envelopes."""
from __future__ import annotations

import math

import numpy as np
import pytest
from affine import Affine
from test_envelope import brute_envelope
from test_terrain import gains_maps, legend_of, match_or_loop, oracle_graph

from anisonav import Planner, _engine
from anisonav.field import compile_field
from anisonav.model.envelope import envelope_cost, strong_cost, strong_gaps
from anisonav.model.legend import parse_legend
from anisonav.model.loops import STRONG_RATIO_LIMIT
from anisonav.model.tensors import cost_per_length, tensor
from anisonav.terrain import compile_terrain_field

LOOP_T = (math.sqrt(2.0) - 1.0) / 2.0  # t = c/r where λ_min/λ_max = −(4√2 − 5)


def cell_envelope(coefficients, angles):
    """The engine's rows [F**, kind, a, b, u1x, u1y, u2x, u2y] along ground angles."""
    out = np.zeros((len(angles), 8))
    _engine.model_cell_envelope(list(map(float, coefficients)), np.cos(angles), np.sin(angles),
                                out)
    return out


def strong_coefficients(lam, azimuth):
    """``[0, 0, 0, c, b1, b2]`` of a strong tensor (the terrain compiler's closed form)."""
    a = tensor("strong", lam, azimuth)
    return [0.0, 0.0, 0.0, 0.5 * (a[0, 0] + a[1, 1]), 0.5 * (a[0, 0] - a[1, 1]), a[0, 1]]


def test_the_loop_threshold_is_the_strong_ratio_limit():
    q = STRONG_RATIO_LIMIT
    assert (1 + q) / (1 - q) == pytest.approx(LOOP_T, rel=1e-14)


@pytest.mark.parametrize("t", [LOOP_T + 1e-6, 0.25, 0.4, 0.49, 0.5, 0.51, 0.75, 0.97, 0.9999])
def test_contacts_solve_the_hull_s(t):
    """Newton's contacts agree with the sampled hull's to its resolution (2π / 2^18)."""
    alpha1, alpha2, middle = _engine.model_strong_contacts(t)
    gaps = strong_gaps(t, 1.0)
    assert alpha1 == pytest.approx(gaps[0].first, abs=5e-5)
    assert alpha2 == pytest.approx(gaps[0].second, abs=5e-5)
    if len(gaps) == 3:
        assert middle == pytest.approx(gaps[1].first, abs=5e-5)
    else:
        assert t >= 0.5 and math.isnan(middle)


@pytest.mark.parametrize("seed", range(4))
def test_cell_envelope_equals_the_fixed_unit_s(seed):
    """Random strong cells (every t with a negative eigenvalue, one just off the loop limit, any
    azimuth and scale): the table's F** equals the fixed unit's envelope to 1e-9 of the cost's
    scale, never above it, and never above a brute force over pairs of legs; each leg pair is a
    zig-zag of the net direction at its cost."""
    rng = np.random.default_rng(seed)
    for t in [LOOP_T + 1e-6 * (seed + 1), *rng.uniform(LOOP_T, 0.999, 5)]:
        big = rng.uniform(0.5, 60.0)
        lam = (big, big * (t - 1) / (t + 1))  # c/r = t
        azimuth = rng.uniform(0, 360)
        w = strong_coefficients(lam, azimuth)
        angles = rng.uniform(0, 2 * np.pi, 64)
        ours = cell_envelope(w, angles)
        u = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
        hull = envelope_cost("strong", tensor("strong", lam, azimuth), u)
        scale = math.sqrt(big)
        np.testing.assert_allclose(ours[:, 0], hull, atol=1e-9 * scale, rtol=0)
        assert np.all(ours[:, 0] <= hull + 1e-12 * scale)  # the hull's legs are one sample off
        plain = cost_per_length("strong", tensor("strong", lam, azimuth), u)
        brute = brute_envelope(lambda th: cost_per_length(
            "strong", tensor("strong", lam, azimuth), np.stack([np.cos(th), np.sin(th)], -1)),
            angles[:8])
        assert np.all(ours[:8, 0] <= brute + 1e-12 * scale)
        inside = ours[:, 1] >= 0
        assert np.all(ours[inside, 0] < plain[inside])
        assert np.array_equal(ours[~inside, 0], plain[~inside])
        # each leg pair is a real zig-zag of the net direction, at its cost
        a, b = ours[inside, 2], ours[inside, 3]
        legs1, legs2 = ours[inside, 4:6], ours[inside, 6:8]
        np.testing.assert_allclose(a[:, None] * legs1 + b[:, None] * legs2, u[inside],
                                   atol=1e-12)
        chord = (a * cost_per_length("strong", tensor("strong", lam, azimuth), legs1)
                 + b * cost_per_length("strong", tensor("strong", lam, azimuth), legs2))
        np.testing.assert_allclose(chord, ours[inside, 0], rtol=1e-12, atol=1e-12 * scale)


def test_convex_and_mixed_cells_keep_f():
    angles = np.linspace(0, 2 * np.pi, 90)
    u = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    for lam in [(5.0, 1.0), (5.0, 0.0), (1.0, 1.0)]:  # no negative eigenvalue: convex
        w = strong_coefficients(lam, 30.0)
        rows = cell_envelope(w, angles)
        assert np.all(rows[:, 1] == -1)
        np.testing.assert_array_equal(
            rows[:, 0], cost_per_length("strong", tensor("strong", lam, 30.0), u))
    mixed = [1.0, 0.0, 1.0] + strong_coefficients((5.0, -3.0), 0.0)[3:]
    assert np.all(cell_envelope(mixed, angles)[:, 1] == -1)


def test_near_t_one_the_envelope_closes_with_the_gap():
    """A barely negative eigenvalue (t → 1): the gaps close into the direction opposite b, the
    saving with them; the table is never above the hull's envelope by more than 3e-7 of the
    cost's scale (both are leg pairs, neither below F**; as the gap shrinks towards the hull's
    sample spacing, the table is the closer).  Below the table (1 − t² < 2^-40) a cell keeps F,
    whose saving is then below 3e-6 of the cost's scale."""
    for q in [-1e-3, -1e-6, -1e-8, -1e-10, -1e-13]:
        lam = (4.0, 4.0 * q)
        c, r = 0.5 * (lam[0] + lam[1]), 0.5 * (lam[0] - lam[1])
        angles = np.pi + np.linspace(-0.6, 0.6, 401) + 1e-4
        ours = cell_envelope(strong_coefficients(lam, 90.0), angles)[:, 0]  # b due east
        hull = envelope_cost("strong", tensor("strong", lam, 90.0),
                             np.stack([np.cos(angles), np.sin(angles)], -1))
        plain = strong_cost(c, r, angles)
        scale = math.sqrt(c + r)
        if 1 - (c / r) ** 2 < 2.0 ** -40:
            np.testing.assert_array_equal(ours, plain)
            assert (plain - hull).max() <= 3e-6 * scale
            continue
        assert np.all(ours <= plain)
        assert (ours - hull).max() <= 3e-7 * scale
        assert (plain - ours).max() > 0.5 * (plain - hull).max()  # the gap is kept


GAINS = """
units:
  - {value: 1, name: meadow, anisotropy: strong, eigenvalues: [50, -1], azimuth: 200}
"""


def test_uniform_per_cell_field_plans_as_the_fixed_relaxed_unit():
    """The same strong unit given per cell (an azimuth raster of one value) and fixed: relaxed
    graphs of equal costs, the per-cell one by the table, the fixed one by the hull."""
    shape = (30, 34)
    labels = np.ones(shape, int)
    transform = Affine(10, 0, 0, 0, -10, 0)
    fixed = compile_field(labels, parse_legend(GAINS), transform=transform)
    per_cell = compile_terrain_field(
        labels, legend_of(GAINS.replace("azimuth: 200", "azimuth: {raster: az}")
                          .replace("units:", "rasters: {az: az.tif}\nunits:")),
        transform=transform, rasters={"az": np.full(shape, 200.0)})
    assert per_cell.coefficients is not None
    costs = []
    for field in (fixed, per_cell):
        planner = Planner(field, neighbourhood=16, refine=False)
        assert planner.tables.relax or planner.tables.relax_cells
        costs.append(planner.cost_to_go((15, 17)).cost)
    scale = float(np.abs(costs[0]).max())
    np.testing.assert_allclose(costs[1], costs[0], rtol=0, atol=1e-9 * scale)
    plain = Planner(per_cell, neighbourhood=16, refine=False, relax=False).cost_to_go((15, 17))
    assert np.all(costs[1] <= plain.cost + 1e-9 * scale)
    assert np.any(costs[1] < plain.cost - 1.0)  # the envelope pays somewhere


def test_relaxed_per_cell_graph_against_scipy():
    """Strong cells with gains on random azimuths beside weak ones: the relaxed graph's costs
    equal scipy's on the graph built here, each arc costed by the fixed units' envelopes (the
    sampled hull) cell by cell."""
    found = set()
    lam = (5.0, -0.8)
    for labels, az, field in gains_maps(300, lam):
        kinds = {1: ("strong", lam), 2: ("weak", (4, 9.5))}
        shape = labels.shape

        def cost(r, c, u):
            kind, pair = kinds[labels[r, c]]
            return float(envelope_cost(kind, tensor(kind, pair, az[r, c]), u))

        graph = oracle_graph(cost, labels != 4, np.array([[1.0, 0], [0, -1.0]]), 16, "segment")
        found.add(match_or_loop(Planner(field, neighbourhood=16, refine=False), graph, shape,
                                rtol=1e-8))
    assert found == {"loop", "optimum"}  # both cases were exercised


MIXED_PER_CELL = """
rasters: {az: az.tif}
units:
  - value: 1
    name: ploughed slope
    anisotropy: mixed
    weak: {eigenvalues: [1, 1], azimuth: 0}
    strong: {eigenvalues: [5, -3], azimuth: {raster: az}}
  - {value: 2, name: meadow, anisotropy: strong, eigenvalues: [50, -1], azimuth: {raster: az}}
"""


def test_mixed_per_cell_units_are_named_as_keeping_f():
    shape = (12, 12)
    labels = np.ones(shape, int)
    labels[:, 6:] = 2
    field = compile_terrain_field(labels, legend_of(MIXED_PER_CELL),
                                  rasters={"az": np.full(shape, 10.0)})
    planner = Planner(field, neighbourhood=16)
    assert planner.tables.relax_cells
    assert planner.tables.unrelaxed == ("ploughed slope",)
    assert Planner(field, neighbourhood=16, relax=False).tables.relax_cells is False


WEAK_PER_CELL = """
rasters: {az: az.tif}
units:
  - {value: 1, name: ploughed, anisotropy: weak, eigenvalues: [1, 9], azimuth: {raster: az}}
  - {value: 2, name: meadow, anisotropy: strong, eigenvalues: [50, -1], azimuth: {raster: az}}
"""


def test_the_relaxed_policy_only_where_a_passable_cell_has_an_envelope():
    """Per-cell fields whose passable cells are all convex price ``F`` alone (no test of every
    cell for an envelope); one strong cell with a negative eigenvalue turns the policy on."""
    shape = (12, 14)
    rasters = {"az": np.random.default_rng(5).uniform(0, 360, shape)}
    labels = np.ones(shape, int)
    weak = compile_terrain_field(labels, legend_of(WEAK_PER_CELL), rasters=rasters)
    assert weak.coefficients is not None
    assert Planner(weak, neighbourhood=16).tables.relax_cells is False
    labels[7, 9] = 2
    one = compile_terrain_field(labels, legend_of(WEAK_PER_CELL), rasters=rasters)
    assert Planner(one, neighbourhood=16).tables.relax_cells
    walled = compile_terrain_field(
        labels, legend_of(WEAK_PER_CELL.replace("anisotropy: strong, eigenvalues: [50, -1], "
                                                "azimuth: {raster: az}", "impassable: true")),
        rasters=rasters)
    assert Planner(walled, neighbourhood=16).tables.relax_cells is False


def test_what_a_thread_keeps_changes_no_result():
    """Each thread keeps the cells it prepared lately: the same field's costs, computed again
    after another field filled those slots and on a thread of its own, are the same bytes."""
    import threading

    rng = np.random.default_rng(41)
    shape = (40, 44)
    az = rng.uniform(0, 360, shape)
    legend = legend_of(GAINS.replace("azimuth: 200", "azimuth: {raster: az}")
                       .replace("units:", "rasters: {az: az.tif}\nunits:"))
    field = compile_terrain_field(np.ones(shape, int), legend, rasters={"az": az})
    other = compile_terrain_field(np.ones(shape, int), legend, rasters={"az": az[::-1]})
    first = Planner(field, neighbourhood=16, refine=False).cost_to_go((3, 5)).cost
    Planner(other, neighbourhood=16, refine=False).cost_to_go((3, 5))
    again = Planner(field, neighbourhood=16, refine=False).cost_to_go((3, 5)).cost
    threaded = {}
    worker = threading.Thread(target=lambda: threaded.setdefault(
        "cost", Planner(field, neighbourhood=16, refine=False).cost_to_go((3, 5)).cost))
    worker.start()
    worker.join()
    assert first.tobytes() == again.tobytes() == threaded["cost"].tobytes()
    assert np.isfinite(first).all()
