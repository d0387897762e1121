"""Coarse lower bounds and bounded A* (issue 16) against independent oracles.

The oracle graphs are the explicit CSR graphs of ``test_engine_oracles`` (arc costs from the
definitions, built by the tests) and of ``test_terrain`` (per-cell costs); scipy's
``dijkstra``/``bellman_ford`` solve them.
"""
from __future__ import annotations

import numpy as np
import pytest
from affine import Affine
from scipy.sparse.csgraph import bellman_ford, dijkstra
from test_engine_oracles import TRANSFORMS, legend_yaml, oracle_graph, oracle_units
from test_terrain import MIXED, blocky_labels, legend_of, smooth_dem, tobler_tensor
from test_terrain import oracle_graph as terrain_graph

from anisonav import Planner, compile_field, parse_legend
from anisonav.model.tensors import cost_per_length, tensor
from anisonav.search.astar.coarse import build_grid, coarse_bound
from anisonav.search.astar.corridor import bounded_search
from anisonav.search.costs.arcs import variant
from anisonav.terrain import compile_terrain_field


def road_map(rng, shape, spacing, rock=0.04):
    """Labels 1 (a cheap road grid), 2 and 3 (dear parcels), 4 (rock)."""
    labels = rng.choice([2, 3], size=shape).astype(np.uint8)
    blocks = rng.choice([2, 3], size=(shape[0] // 5 + 1, shape[1] // 5 + 1))
    labels[:] = np.kron(blocks, np.ones((5, 5), np.uint8))[: shape[0], : shape[1]]
    off_r, off_c = rng.integers(0, spacing, 2)
    labels[off_r::spacing, :] = 1
    labels[:, off_c::spacing] = 1
    labels[(rng.random(shape) < rock) & (labels != 1)] = 4
    return labels


def road_specs(rng, gain=False):
    road = ("strong", [2.0, -0.5], float(rng.uniform(0, 360))) if gain else ("isotropic", [1.0], 0.0)
    return [(1, road),
            (2, ("weak", sorted(rng.uniform(4, 25, 2).tolist(), reverse=True),
                 float(rng.uniform(0, 360)))),
            (3, ("isotropic", [float(rng.uniform(6, 20))], 0.0)),
            (4, None)]


def free_cells(labels, rng, n):
    rows, cols = np.nonzero(labels != 4)
    pick = rng.choice(len(rows), n, replace=False)
    return [(int(rows[i]), int(cols[i])) for i in pick]


def road_case(seed, shape, size, rule, tname, gain):
    """A random road map's field, a start, three goals and scipy's distances from the start
    (Bellman-Ford with gains) on an oracle graph built here."""
    rng = np.random.default_rng(seed)
    labels = road_map(rng, shape, spacing=int(rng.integers(6, 11)))
    specs = road_specs(rng, gain)
    transform = TRANSFORMS[tname]
    field = compile_field(labels, parse_legend(legend_yaml(specs)), transform=transform)
    jac = np.array([[transform.a, transform.b], [transform.d, transform.e]])
    graph = oracle_graph(oracle_units(specs), labels, jac, size, rule)
    start, *goals = free_cells(labels, rng, 4)
    solve = bellman_ford if gain else dijkstra
    return field, start, goals, solve(graph, indices=start[0] * shape[1] + start[1])


CASES = [(seed, size, rule, tname, gain)
         for seed, (size, rule, tname, gain) in enumerate([
             (8, "segment", "square", False), (16, "origin", "non-square", False),
             (32, "segment", "rotated", False), (32, "segment", "square", True),
             (48, "segment", "non-square", False), (16, "segment", "square", True),
             (32, "origin", "square", True), (4, "origin", "rotated", False)])]


@pytest.mark.parametrize("seed,size,rule,tname,gain", CASES)
def test_bounded_plans_match_scipy(seed, size, rule, tname, gain):
    """Random road maps: the coarse-bounded A* (with and without corridor) finds scipy's optimum."""
    shape = (26, 31)
    field, start, goals, expected = road_case(1600 + seed, shape, size, rule, tname, gain)
    for corridor in (False, True):
        planner = Planner(field, neighbourhood=size, edge_cost=rule, corridor=corridor,
                          heuristic="coarse", relax=False, refine=False)  # the oracle's graph: F itself
        assert planner.exact_dijkstra
        reachable = [g for g in goals if np.isfinite(expected[g[0] * shape[1] + g[1]])]
        result = planner.plan(start, reachable)
        assert result.method == "astar" and result.stats is not None
        assert result.stats.block <= 16  # several blocks even on this small map
        assert result.stats.queue == "buckets"
        for goal, path in zip(reachable, result.paths):
            assert path.cost == pytest.approx(expected[goal[0] * shape[1] + goal[1]], rel=1e-9,
                                              abs=1e-9)
        # The binary heap with the whole bound (the fallback when buckets would not fit) agrees.
        dist, _, stats = bounded_search(
            field, planner.tables, planner.arrays, planner.potential, planner.graph.reduction,
            planner.graph.lower, variant(field, planner.tables), start, reachable, corridor=corridor)
        assert stats.queue == "heap"
        on_bucket = planner.search([start], reachable)[0]
        for goal in reachable:
            assert dist[goal] == pytest.approx(on_bucket[goal], rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("seed,size,rule,tname,gain", CASES[:6])
def test_coarse_bound_is_a_consistent_lower_bound(seed, size, rule, tname, gain):
    """Cell by cell: h ≤ the reduced cost-to-go (scipy on the reversed oracle graph), and
    h(u) ≤ w_reduced(u, v) + h(v) on every arc of the oracle graph."""
    rng = np.random.default_rng(1700 + seed)
    shape = (23, 29)
    labels = road_map(rng, shape, spacing=7)
    specs = road_specs(rng, gain)
    transform = TRANSFORMS[tname]
    field = compile_field(labels, parse_legend(legend_yaml(specs)), transform=transform)
    jac = np.array([[transform.a, transform.b], [transform.d, transform.e]])
    graph = oracle_graph(oracle_units(specs), labels, jac, size, rule)
    goals = free_cells(labels, rng, 2)
    planner = Planner(field, neighbourhood=size, edge_cost=rule, relax=False, refine=False)
    ell = planner.potential
    rows, cols = np.mgrid[0:shape[0], 0:shape[1]]
    xy = np.stack([cols.ravel(), rows.ravel()], -1) @ jac.T  # ground positions
    solve = bellman_ford if gain else dijkstra
    to_goal = np.min([solve(graph.T.tocsr(), indices=g[0] * shape[1] + g[1]) for g in goals],
                     axis=0)
    for k in (4, 8, 16):
        if k <= np.abs(planner.tables.offsets).max():
            continue
        grid = build_grid(field, planner.tables, ell, k=k, p=max(k // 4, 1))
        h = coarse_bound(grid, goals).field().ravel()
        # Reduced cost-to-go to the nearest goal: D(v → g) − ⟨ℓ, X_g − X_v⟩, least over goals.
        reduced = np.min([solve(graph.T.tocsr(), indices=g[0] * shape[1] + g[1])
                          - (xy[g[0] * shape[1] + g[1]] - xy) @ ell for g in goals], axis=0)
        finite = np.isfinite(to_goal)
        scale = max(1.0, float(np.abs(reduced[finite]).max()))
        assert np.all(h[finite] <= reduced[finite] + 1e-9 * scale)
        if not gain:  # a bound with some bite (with gains the road's reduced rate is small)
            assert h[finite].mean() > 0.3 * reduced[finite].mean()
        coo = graph.tocoo()
        w_red = coo.data - np.einsum("ij,j->i", xy[coo.col] - xy[coo.row], ell)
        ok = np.isfinite(h[coo.row]) & np.isfinite(h[coo.col])
        assert np.all(h[coo.row][ok] <= w_red[ok] + h[coo.col][ok] + 1e-9 * scale)


def test_bounded_plans_on_terrain_fields_match_scipy():
    """Per-cell coefficients (a DEM, mixed weak + strong units, Tobler): the same optimum."""
    rng = np.random.default_rng(16)
    shape = (24, 27)
    dem = smooth_dem(rng, shape)
    labels = blocky_labels(rng, shape, block=3, values=(1, 2), rock=0.05)
    labels[labels == 4] = 3
    transform = Affine(6, 0, 0, 0, -9, 0)
    jac = np.array([[6.0, 0.0], [0.0, -9.0]])
    legend = MIXED.replace("[9, -3]", "[9, 2]")  # no gain: a potential exists
    field = compile_terrain_field(labels, legend_of(legend), transform=transform, dem=dem)
    from anisonav.terrain.dem import slope_aspect

    slope, uphill = slope_aspect(dem, transform)
    weak = tensor("weak", (1.5, 6), 20)

    def cost(r, c, u):
        if labels[r, c] == 1:
            return float(cost_per_length("weak", weak, u)
                         + cost_per_length("strong", tensor("strong", (9, 2), uphill[r, c]), u))
        return float(cost_per_length("strong", tobler_tensor(slope[r, c], uphill[r, c]), u))

    graph = terrain_graph(cost, labels != 3, jac, 16, "segment")
    start, *goals = free_cells(np.where(labels == 3, 4, labels), rng, 3)
    planner = Planner(field, neighbourhood=16, heuristic="coarse", relax=False, refine=False)
    assert planner.exact_dijkstra
    expected = bellman_ford(graph, indices=start[0] * shape[1] + start[1])
    result = planner.plan(start, goals)
    assert result.stats is not None
    for goal, path in zip(goals, result.paths):
        assert path.cost == pytest.approx(expected[goal[0] * shape[1] + goal[1]], rel=1e-9)


def test_coarse_and_margin_heuristics_agree_and_coarse_settles_less():
    """A road grid, corner to corner: the same optimal cost, far fewer cells closed."""
    rng = np.random.default_rng(3)
    shape = (240, 250)
    labels = np.full(shape, 2, np.uint8)
    labels[5::80, :] = 1
    labels[:, 7::80] = 1
    specs = [(1, ("isotropic", [1.0], 0.0)), (2, ("weak", [16.0, 9.0], 30.0)),
             (3, ("isotropic", [9.0], 0.0)), (4, None)]
    labels[(rng.random(shape) < 0.02) & (labels != 1)] = 4
    field = compile_field(labels, parse_legend(legend_yaml(specs)))
    start, goal = (5, 7), (165, 247)
    coarse = Planner(field, 32, heuristic="coarse", refine=False).plan(start, [goal])
    margin = Planner(field, 32, heuristic="margin", refine=False).plan(start, [goal])
    assert coarse.paths[0].cost == pytest.approx(margin.paths[0].cost, rel=1e-9)
    assert coarse.settled < 0.8 * margin.settled  # 0.68 when written: block rates blur the roads
    assert 0 < coarse.stats.share < 0.5 and coarse.stats.share == coarse.settled / field.unit_index.size


def test_auto_heuristic_takes_the_coarse_bounds_on_large_maps(monkeypatch):
    """'auto' (the default) is the margin below AUTO_COARSE_CELLS cells and the coarse bounds
    from there on, which run where they gain (a road along the top, the goal far below it:
    the coarse bound at the start is twice the margin's): the same optimal cost as scipy's
    Dijkstra on the explicit graph."""
    from anisonav.search import choices

    labels = np.full((60, 70), 2, np.uint8)
    labels[3:5, :] = 1
    specs = [(1, ("isotropic", [1.0], 0.0)), (2, ("weak", [16.0, 9.0], 30.0))]
    transform = TRANSFORMS["square"]
    field = compile_field(labels, parse_legend(legend_yaml(specs)), transform=transform)
    start, goal = (2, 3), (57, 66)
    assert Planner(field, 16).heuristic == "margin"
    monkeypatch.setattr(choices, "AUTO_COARSE_CELLS", labels.size)
    planner = Planner(field, 16, refine=False)
    assert planner.heuristic == "coarse"
    result = planner.plan(start, [goal])
    assert result.stats is not None and result.stats.block > 0  # the coarse stage ran
    jac = np.array([[transform.a, transform.b], [transform.d, transform.e]])
    graph = oracle_graph(oracle_units(specs), labels, jac, 16, "segment")
    expected = dijkstra(graph, indices=start[0] * 70 + start[1])
    assert result.paths[0].cost == pytest.approx(expected[goal[0] * 70 + goal[1]], rel=1e-9)
    assert Planner(field, 16, heuristic="margin").heuristic == "margin"


def test_auto_heuristic_keeps_the_margin_where_the_coarse_bound_gains_little(monkeypatch):
    """On a map without cheap corridors the coarse bound at the start is hardly above the
    margin's (less than COARSE_GAIN times): 'auto' then runs the margin A* (no coarse
    statistics), with scipy's optimal cost; asked for explicitly, the coarse search still runs."""
    from anisonav.search import choices
    from anisonav.search.astar.coarse import build_grid, coarse_bound

    labels = np.full((60, 70), 2, np.uint8)
    labels[20:40, 30:50] = 1  # a blob, not a corridor
    specs = [(1, ("isotropic", [2.5], 0.0)), (2, ("weak", [16.0, 9.0], 30.0))]
    transform = TRANSFORMS["square"]
    field = compile_field(labels, parse_legend(legend_yaml(specs)), transform=transform)
    start, goal = (2, 3), (57, 66)
    monkeypatch.setattr(choices, "AUTO_COARSE_CELLS", labels.size)
    planner = Planner(field, 16, refine=False)
    assert planner.heuristic == "coarse"
    grid = build_grid(field, planner.tables, planner.potential)
    jac = np.array([[transform.a, transform.b], [transform.d, transform.e]])
    by_margin = planner.graph.hscale * np.hypot(*(jac @ [goal[1] - start[1], goal[0] - start[0]]))
    assert coarse_bound(grid, [goal]).at(*start) < choices.COARSE_GAIN * by_margin
    result = planner.plan(start, [goal])
    assert result.stats is None and result.method == "astar"
    graph = oracle_graph(oracle_units(specs), labels, jac, 16, "segment")
    expected = dijkstra(graph, indices=start[0] * 70 + start[1])[goal[0] * 70 + goal[1]]
    assert result.paths[0].cost == pytest.approx(expected, rel=1e-9)
    forced = Planner(field, 16, refine=False, heuristic="coarse").plan(start, [goal])
    assert forced.stats is not None
    assert forced.paths[0].cost == pytest.approx(expected, rel=1e-9)


def test_heuristic_must_be_known():
    field = compile_field(np.ones((4, 4), int), parse_legend(
        "units: [{value: 1, name: g, anisotropy: isotropic, eigenvalue: 1}]"))
    from anisonav import InputError

    with pytest.raises(InputError, match="heuristic"):
        Planner(field, 8, heuristic="best")


def _boundary_samples(grid, bound, bi, bj, steps=6):
    """Points of block (bi, bj)'s boundary (ground metres) and ``φ`` there: the portals' ``Φ``
    interpolated linearly along each side, as the bound defines it."""
    from anisonav.search.astar.coarse import block_portals

    slots = grid.slots
    ids = np.empty(4 * (slots + 1), dtype=np.int64)
    block_portals(bi, bj, grid.shape[0], grid.shape[1], grid.k, grid.along, ids)
    points, values = [], []
    for side in range(4):
        for t in range(slots):
            a, b = ids[4 * t + side], ids[4 * t + 4 + side]
            if a < 0 or b < 0:
                continue
            for w in np.linspace(0.0, 1.0, steps):
                points.append((1 - w) * grid.points[a] + w * grid.points[b])
                values.append((1 - w) * bound.phi[a] + w * bound.phi[b])
    return np.array(points), np.array(values)


@pytest.mark.parametrize("metric", ["square", "non-square", "rotated", "sheared"])
def test_boundary_values_are_lipschitz_on_every_block(metric):
    """The property the bound rests on (module docstring): ``φ`` is ``ρ_B``-Lipschitz on the
    boundary of every block, checked on points along every side, for sources anywhere (the
    corner rule and the separating-direction rule for the arcs between sides)."""
    from affine import Affine as A

    transforms = dict(TRANSFORMS, sheared=A(3, 1.2, 0, 0.4, -2, 0))
    rng = np.random.default_rng(5)
    labels = road_map(rng, (70, 90), spacing=9)
    specs = road_specs(rng)
    field = compile_field(labels, parse_legend(legend_yaml(specs)), transform=transforms[metric])
    planner = Planner(field, 16, relax=False, refine=False)
    grid = build_grid(field, planner.tables, planner.potential, k=16, p=4)
    for goals in ([(3, 4)], [(40, 50), (69, 2)], [(16, 32)]):  # the last on a block corner
        bound = coarse_bound(grid, goals)
        for bi in range(grid.blocks[0]):
            for bj in range(grid.blocks[1]):
                rate = grid.rho[bi, bj]
                if not np.isfinite(rate):
                    continue
                xy, phi = _boundary_samples(grid, bound, bi, bj)
                ok = np.isfinite(phi)
                xy, phi = xy[ok], phi[ok]
                gap = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
                rise = phi[None, :] - phi[:, None]
                assert np.all(rise <= rate * gap + 1e-9 * (1 + np.abs(phi).max()))


def test_coarse_bound_is_tight_along_block_lines():
    """On a uniform field the bound along a straight line on a block boundary loses only what
    the goal's own block gives away (one portal spacing), not 2p/k per block as intervals
    meeting at corners did."""
    legend = parse_legend("units: [{value: 1, name: g, anisotropy: isotropic, eigenvalue: 1}]")
    field = compile_field(np.ones((192, 768), int), legend)
    planner = Planner(field, 32, refine=False)
    grid = build_grid(field, planner.tables, planner.potential, k=64, p=4)
    for row in (31, 64):
        bound = coarse_bound(grid, [(row, 0)])
        for col in (256, 512, 700):
            exact = float(col)  # straight along the row at cost 1 per pixel
            assert exact - 4.5 <= bound.at(row, col) <= exact


@pytest.mark.parametrize("radius", [1, 2, 3])
def test_uniform_cells_match_a_box_test_cell_by_cell(radius):
    """The fast path's cells: those whose (2r + 1)² box lies in the raster and holds only their
    own, passable unit — against a direct test of every box."""
    from anisonav.search.astar.bounded import uniform_cells

    rng = np.random.default_rng(40 + radius)
    labels = np.kron(rng.integers(0, 3, (9, 11)), np.ones((5, 4), int))[:41, :43]
    labels[rng.random(labels.shape) < 0.01] = 1  # specks break boxes
    labels = labels.astype(np.uint8)
    passable = np.array([True, True, False])
    bits = uniform_cells(labels, passable, radius)  # one bit per cell
    assert bits.shape == ((labels.size + 7) // 8,)
    got = np.unpackbits(bits, bitorder="little")[:labels.size].reshape(labels.shape)
    want = np.zeros_like(got)
    rows, cols = labels.shape
    for r in range(radius, rows - radius):
        for c in range(radius, cols - radius):
            box = labels[r - radius:r + radius + 1, c - radius:c + radius + 1]
            want[r, c] = passable[labels[r, c]] and np.all(box == labels[r, c])
    assert 0 < want.sum() < want.size
    assert np.array_equal(got, want)


@pytest.mark.parametrize("seed,size,rule,tname,gain", CASES)
def test_fast_arcs_give_the_rules_own_bits(seed, size, rule, tname, gain):
    """Arcs out of uniform cells priced from the unit table: the same distances and parents,
    bit for bit, as pricing every arc by its rule (both queues, clamped gains too)."""
    from anisonav.search.astar.bounded import bucket_queue, fast_arcs, run_bounded

    rng = np.random.default_rng(1800 + seed)
    labels = road_map(rng, (40, 47), spacing=int(rng.integers(9, 14)))
    labels = np.kron(labels[::10, ::10], np.ones((10, 10), np.uint8))[:40, :47]  # wide parcels
    field = compile_field(labels, parse_legend(legend_yaml(road_specs(rng, gain))),
                          transform=TRANSFORMS[tname])
    gains = "clamp" if gain and seed % 2 else "exact"
    planner = Planner(field, neighbourhood=size, edge_cost=rule, gains=gains, relax=False,
                      refine=False)
    start, goal = free_cells(labels, rng, 2)
    grid = build_grid(field, planner.tables, planner.potential, k=8 if size <= 16 else 16)
    back = coarse_bound(grid, [goal])
    fast = fast_arcs(field, planner.tables, planner.arrays, planner.graph.reduction)
    share = np.unpackbits(fast[0], bitorder="little")[:field.unit_index.size].mean()
    assert 0 < share < 1
    cols = field.shape[1]
    args = (variant(field, planner.tables), planner.arrays, planner.graph.reduction, planner.graph.lower,
            start[0] * cols + start[1], np.array([goal[0] * cols + goal[1]]), back,
            np.isfinite(grid.rho))
    queue = bucket_queue(planner.graph.lower, planner.graph.greatest_arc)
    for q in (None, queue):
        d0, p0, s0 = run_bounded(*args, queue=q)
        d1, p1, s1 = run_bounded(*args, queue=q, fast=fast)
        assert np.array_equal(d0, d1) and np.array_equal(p0, p1) and s0 == s1


@pytest.mark.parametrize("seed,size,rule,tname,gain", CASES[:4])
def test_coarse_stage_on_two_threads_gives_the_serial_bits(monkeypatch, seed, size, rule, tname,
                                                            gain):
    """Large maps build the fast-path mask on a second thread while the coarse search runs
    (``SPLIT_CELLS``): forced on this small map, the search state is bit for bit the serial
    one's, and its parents scipy's optimum."""
    from anisonav.search.astar import corridor as corridor_module
    from anisonav.search.exact.accounting import path_of

    shape = (26, 31)
    field, start, goals, expected = road_case(2100 + seed, shape, size, rule, tname, gain)
    planner = Planner(field, neighbourhood=size, edge_cost=rule, relax=False, refine=False)
    reachable = [g for g in goals if np.isfinite(expected[g[0] * shape[1] + g[1]])]
    args = (field, planner.tables, planner.arrays, planner.potential, planner.graph.reduction,
            planner.graph.lower, variant(field, planner.tables), start, reachable)
    runs = []
    for split in (10 ** 12, 0):  # serial, then threaded
        monkeypatch.setattr(corridor_module, "SPLIT_CELLS", split)
        runs.append(bounded_search(*args, greatest=planner.graph.greatest_arc))
    (d0, p0, s0), (d1, p1, s1) = runs
    assert np.array_equal(d0, d1) and np.array_equal(p0, p1) and s0.settled == s1.settled
    for goal in reachable:  # the parents trace scipy's optimum (dist: reduced distances)
        path = path_of(planner, start, goal, p1)
        assert path.cost == pytest.approx(expected[goal[0] * shape[1] + goal[1]], rel=1e-9,
                                          abs=1e-9)


@pytest.mark.parametrize("rows,cols,k,p", [(40, 47, 8, 2), (64, 64, 16, 2), (33, 70, 16, 1),
                                           (100, 37, 32, 2), (50, 50, 16, 3), (17, 90, 8, 1),
                                           (5, 5, 4, 1)])
def test_portal_entries_are_the_entries_a_scan_of_the_block_finds(rows, cols, k, p):
    """The coarse search finds a portal's entries on each of its blocks from the numbering
    (``portal_entries``): the very entries whose id is that portal, for every portal in use,
    on full and partial blocks, at corners and along the raster's edges."""
    from anisonav.search.astar.coarse import (
        counts,
        portal_blocks,
        portal_entries,
        portal_positions,
        portal_table,
    )

    along = portal_positions(k, p)
    nbr, nbc, ny, nx, n_vertical = counts(rows, cols, k, along)
    ids = portal_table(nbr, nbc, rows, cols, k, along)
    checked = 0
    for q in range(n_vertical + max(nbr - 1, 0) * (nx + 1)):
        bi0, bi1, bj0, bj1 = portal_blocks(q, rows, cols, k, along)
        blocks = [(bi, bj) for bi in range(bi0, bi1 + 1) for bj in range(bj0, bj1 + 1)]
        scans = [sorted(np.flatnonzero(ids[bi, bj] == q).tolist()) for bi, bj in blocks]
        if not any(scans):
            continue  # an id left unused (a corner numbered on its vertical line)
        for (bi, bj), scan in zip(blocks, scans):
            direct = portal_entries(q, bi, bj, rows, cols, k, along)
            assert scan == sorted(e for e in direct if e >= 0), (q, bi, bj)
            checked += 1
    assert checked > 0


@pytest.mark.parametrize("seed,size,rule,tname,gain", CASES)
def test_portal_graph_on_buckets_gives_the_heaps_distances(seed, size, rule, tname, gain):
    """Dinitz's buckets and the binary heap give the portal graph's Dijkstra the same ``Φ``, bit
    for bit, with several sources, partial blocks, skewed metrics and rates down to 0 (gains;
    the heap serves there), on block sizes and spacings that clip portals together."""
    from anisonav.search.astar.coarse import arc_length_tables, portal_distances, portal_ring

    rng = np.random.default_rng(2500 + seed)
    shape = (int(rng.integers(30, 60)), int(rng.integers(30, 60)))
    labels = road_map(rng, shape, spacing=int(rng.integers(6, 11)))
    field = compile_field(labels, parse_legend(legend_yaml(road_specs(rng, gain))),
                          transform=TRANSFORMS[tname])
    start, *goals = free_cells(labels, rng, 4)
    planner = Planner(field, neighbourhood=size, edge_cost=rule, relax=False, refine=False)
    used = 0
    for k, p in ((8, 2), (8, 3), (16, 2), (12, 5)):
        grid = build_grid(field, planner.tables, planner.potential, k=k, p=p)
        lengths = arc_length_tables(*field.shape, k, grid.along, grid.metric)
        used += portal_ring(grid.rho, lengths, k, grid.metric)[1] > 0
        for sources in ([start], goals):
            src = np.array(sources, dtype=np.int64)
            args = (grid.rho, grid.points, grid.metric, grid.delta, k, grid.along, *field.shape,
                    src[:, 0].copy(), src[:, 1].copy())
            buckets, heap = portal_distances(*args), portal_distances(*args, False)
            assert np.array_equal(buckets, heap)
            assert np.isfinite(heap).sum() > 0
    assert used > 0 or gain


def test_a_corridor_keeps_the_search_out_of_its_blocks_even_inside_one_unit():
    """Arcs out of cells whose stencil box holds one unit skip the corridor test unless the
    corridor leaves out a passable block: where it does, no cell of a left-out block is
    reached, though every arc around it is priced from the unit table."""
    from anisonav.search.astar.bounded import bucket_queue, fast_arcs, run_bounded

    legend = parse_legend("units: [{value: 1, name: g, anisotropy: isotropic, eigenvalue: 4}]")
    field = compile_field(np.ones((64, 64), np.uint8), legend)
    planner = Planner(field, neighbourhood=32, relax=False, refine=False)
    grid = build_grid(field, planner.tables, planner.potential, k=16)
    start, goal = (8, 8), (56, 56)
    back = coarse_bound(grid, [goal])
    fast = fast_arcs(field, planner.tables, planner.arrays, planner.graph.reduction)
    args = (variant(field, planner.tables), planner.arrays, planner.graph.reduction, planner.graph.lower,
            start[0] * 64 + start[1], np.array([goal[0] * 64 + goal[1]]), back)
    allowed = np.isfinite(grid.rho)
    allowed[1:3, 1:3] = False  # the middle of the straight line
    for queue in (None, bucket_queue(planner.graph.lower, planner.graph.greatest_arc)):
        open_dist = run_bounded(*args, np.isfinite(grid.rho), queue=queue, fast=fast)[0]
        dist = run_bounded(*args, allowed, queue=queue, fast=fast)[0].reshape(64, 64)
        assert open_dist.reshape(64, 64)[16:48, 16:48].any()  # the open search goes through
        assert not dist[16:48, 16:48].any()  # the cut one never enters
        assert open_dist[goal[0] * 64 + goal[1]] < dist[goal] < np.inf


@pytest.mark.parametrize("clamp", [False, True])
def test_friction_rates_and_ranges_are_the_least_over_every_direction(clamp):
    """A friction (one cost per metre per cell) takes a shortcut through the per-cell rates and
    the cost ranges: the same bits as the brute force over every direction and row class."""
    from anisonav import _engine
    from anisonav.model.stencils import stencil

    rng = np.random.default_rng(5)
    rows, cols = 23, 31
    friction = rng.uniform(-0.5, 9.0, (rows, cols, 1))  # negative ones: gains, clamped or not
    unit_index = (rng.random((rows, cols)) < 0.1).astype(np.uint8)  # unit 1 impassable
    passable = np.array([True, False])
    offsets = np.asarray(stencil(16), dtype=float)
    ground = np.stack([offsets * [10.0, -10.0], offsets * [7.5, -10.0]])  # two row classes
    row_class = (np.arange(rows) % 2).astype(np.int32)
    potential = np.array([0.031, -0.017])
    rates = np.empty((rows, cols))
    _engine.astar_coefficient_rates(unit_index, passable, friction, ground, potential, clamp,
                                    rates)
    length = np.sqrt(ground[..., 0] * ground[..., 0] + ground[..., 1] * ground[..., 1])
    along = (potential[0] * ground[..., 0] + potential[1] * ground[..., 1]) / length
    f = np.maximum(friction, 0.0) if clamp else friction
    brute = (f[..., None] - along[None, None]).min(axis=(2, 3))
    np.testing.assert_array_equal(rates, np.where(unit_index == 0, brute, np.inf))
    least, greatest = np.full(ground.shape[:2], np.inf), np.full(ground.shape[:2], -np.inf)
    _engine.costs_cell_cost_range(unit_index, passable, row_class, friction, ground, least,
                                  greatest)
    for klass in (0, 1):
        values = friction[row_class == klass][unit_index[row_class == klass] == 0]
        assert (least[klass] == values.min()).all() and (greatest[klass] == values.max()).all()


def road_grid(shape, spacing, width, offset):
    """Labels: 1 on roads ``width`` cells wide every ``spacing`` cells across and down (the
    first at ``offset``), 2 between them."""
    labels = np.full(shape, 2, np.uint8)
    rows, cols = np.arange(shape[0]), np.arange(shape[1])
    labels[(rows - offset) % spacing < width, :] = 1
    labels[:, (cols - offset) % spacing < width] = 1
    return labels


ROAD_GRIDS = [  # spacing, width, offset, neighbourhood, the field between the roads
    (9, 2, 4, 16, ("isotropic", [9.0], 0.0)),
    (13, 3, 5, 32, ("weak", [16.0, 9.0], 120.0)),
    (21, 4, 10, 32, ("isotropic", [9.0], 0.0)),
    (30, 2, 3, 8, ("weak", [16.0, 9.0], 30.0)),
    (17, 1, 8, 32, ("weak", [25.0, 4.0], 75.0)),
]


@pytest.mark.parametrize("spacing,width,offset,size,between", ROAD_GRIDS)
def test_coarse_bound_on_road_grids_of_several_spacings(spacing, width, offset, size, between):
    """Road grids whose spacing and width are not the blocks': cell by cell the bound is at most
    scipy's cost-to-go on the explicit graph and consistent on its every arc, for blocks of
    several sizes and portal spacings; the coarse-bounded plans (with and without corridor)
    corner to corner and to an inner cell cost scipy's optimum."""
    shape = (61, 74)
    labels = road_grid(shape, spacing, width, offset)
    specs = [(1, ("isotropic", [1.0], 0.0)), (2, between)]
    transform = TRANSFORMS["square"]
    field = compile_field(labels, parse_legend(legend_yaml(specs)), transform=transform)
    jac = np.array([[transform.a, transform.b], [transform.d, transform.e]])
    graph = oracle_graph(oracle_units(specs), labels, jac, size, "segment")
    start, goals = (1, 2), [(shape[0] - 2, shape[1] - 1), (33, 40)]
    planner = Planner(field, neighbourhood=size, relax=False, refine=False, heuristic="coarse")
    radius = int(np.abs(planner.tables.offsets).max())
    back = graph.T.tocsr()
    for goal in goals:
        to_goal = dijkstra(back, indices=goal[0] * shape[1] + goal[1])
        scale = float(to_goal.max())
        for k, p in ((8, 1), (8, 2), (16, 2), (16, 4), (32, 2)):
            if k <= radius:
                continue
            grid = build_grid(field, planner.tables, planner.potential, k=k, p=p)
            h = coarse_bound(grid, [goal]).field().ravel()
            assert np.all(h <= to_goal + 1e-9 * scale), (k, p)
            assert h.mean() > 0.3 * to_goal.mean()  # a bound with some bite
            coo = graph.tocoo()
            assert np.all(h[coo.row] <= coo.data + h[coo.col] + 1e-9 * scale), (k, p)
    expected = dijkstra(graph, indices=start[0] * shape[1] + start[1])
    for corridor in (False, True):
        planner = Planner(field, neighbourhood=size, relax=False, refine=False,
                          heuristic="coarse", corridor=corridor)
        result = planner.plan(start, goals)
        assert result.stats is not None
        for goal, path in zip(goals, result.paths):
            assert path.cost == pytest.approx(expected[goal[0] * shape[1] + goal[1]],
                                              rel=1e-9)


@pytest.mark.parametrize("rule,size,tname", [("segment", 32, "square"), ("origin", 16, "non-square"),
                                             ("segment", 8, "rotated")])
def test_blocks_of_one_weak_unit_measure_lengths_in_its_ellipse(rule, size, tname):
    """A weak unit with rocks and one road: blocks of the unit alone get its plane (class > 0),
    and the bound stays below scipy's cost-to-go and consistent on every arc, while on average
    it rises above the bound measured in the ground's plane; plans cost scipy's optimum."""
    from dataclasses import replace

    from anisonav.search.astar.coarse import block_rates

    rng = np.random.default_rng(24)
    shape = (52, 61)
    labels = np.full(shape, 2, np.uint8)
    labels[rng.random(shape) < 0.03] = 3
    labels[30:32, :] = 1
    specs = [(1, ("isotropic", [1.0], 0.0)), (2, ("weak", [25.0, 4.0], 60.0)), (3, None)]
    transform = TRANSFORMS[tname]
    field = compile_field(labels, parse_legend(legend_yaml(specs)), transform=transform)
    jac = np.array([[transform.a, transform.b], [transform.d, transform.e]])
    graph = oracle_graph(oracle_units(specs), labels, jac, size, rule)
    planner = Planner(field, neighbourhood=size, edge_cost=rule, relax=False, refine=False,
                      heuristic="coarse")
    goal = (3, 4)
    to_goal = dijkstra(graph.T.tocsr(), indices=goal[0] * shape[1] + goal[1])
    finite = np.isfinite(to_goal)
    scale = float(to_goal[finite].max())
    coo = graph.tocoo()
    for k, p in ((8, 1), (16, 2)):
        grid = build_grid(field, planner.tables, planner.potential, k=k, p=p)
        assert grid.block_class.size and (grid.block_class > 0).any()
        ground = replace(grid, block_class=np.zeros((0, 0), np.int32), transforms=np.eye(2)[None],
                         rho=block_rates(field, planner.tables, planner.potential, k))
        h = coarse_bound(grid, [goal]).field().ravel()
        h_ground = coarse_bound(ground, [goal]).field().ravel()
        assert np.all(h[finite] <= to_goal[finite] + 1e-9 * scale), (k, p)
        ok = np.isfinite(h[coo.row]) & np.isfinite(h[coo.col])
        assert np.all(h[coo.row][ok] <= coo.data[ok] + h[coo.col][ok] + 1e-9 * scale), (k, p)
        assert h[finite].mean() > 1.05 * h_ground[finite].mean()
    start = (50, 58)
    expected = dijkstra(graph, indices=start[0] * shape[1] + start[1])
    result = planner.plan(start, [goal])
    assert result.paths[0].cost == pytest.approx(expected[goal[0] * shape[1] + goal[1]], rel=1e-9)
