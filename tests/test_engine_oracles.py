"""The planning engine against independent oracles (issue 3).

The oracle graphs are built here from the *definitions* of the two arc-cost rules, with code of
their own: ground vectors from the affine part, tensors from the paper's construction, the
strong cost by the literal covering projection, and the segment rule by clipping the segment to
every cell (Liang–Barsky), never through the engine's tables.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from affine import Affine
from conftest import offset_cells
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import NegativeCycleError, bellman_ford

from anisonav import NegativeLoopError, Planner, compile_field, parse_legend

# -- oracle geometry and costs ---------------------------------------------------------------

#: These tests check the stencil graph itself (anisonav 0.1's model): no convex relaxation,
#: no refinement (docs/continuum.md; tests/test_refine.py covers those).
GRAPH = dict(relax=False, refine=False)


def oracle_offsets(size):
    if size == 4:
        return [(1, 0), (0, -1), (-1, 0), (0, 1)]
    radius = {8: 1, 16: 2, 32: 3, 48: 4}[size]
    return [(m, n) for m in range(-radius, radius + 1) for n in range(-radius, radius + 1)
            if (m, n) != (0, 0) and math.gcd(m, n) == 1]


def oracle_matrix(kind, lam, azimuth):
    phi = math.radians(90 - azimuth)
    if kind == "isotropic":
        return lam[0] * np.eye(2)
    angle = phi if kind == "weak" else phi / 2
    r = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    return r @ np.diag(lam) @ r.T


def oracle_cost(kind, a, g):
    """Cost of ground displacement g in a uniform unit: norm, or the skew-norm by halving θ."""
    if kind == "strong":
        rho = math.hypot(*g)
        theta = math.atan2(g[1], g[0]) % (2 * math.pi)
        h = np.array([rho * math.cos(theta / 2), rho * math.sin(theta / 2)])
        f = h @ a @ h
        return math.copysign(math.sqrt(abs(f)), f)
    return math.sqrt(np.asarray(g) @ a @ np.asarray(g))


def oracle_graph(units, labels, jac, size, rule):
    """Explicit CSR graph of the stencil arcs, weights by the rule's definition."""
    rows, cols = labels.shape
    n = rows * cols
    src, dst, wts = [], [], []
    costs = {}

    def unit_cost(label, dc, dr, g):  # a unit's cost of an offset, computed once
        if (label, dc, dr) not in costs:
            kind, a = units[label]
            costs[label, dc, dr] = oracle_cost(kind, a, g)
        return costs[label, dc, dr]

    for r in range(rows):
        for c in range(cols):
            if units[labels[r, c]] is None:
                continue
            for dc, dr in oracle_offsets(size):
                r2, c2 = r + dr, c + dc
                if not (0 <= r2 < rows and 0 <= c2 < cols) or units[labels[r2, c2]] is None:
                    continue
                g = jac @ np.array([dc, dr], float)
                if rule == "origin":
                    kind, a = units[labels[r, c]]
                    w = oracle_cost(kind, a, g)
                else:
                    w, blocked = 0.0, False
                    for drr, dcc, frac in offset_cells(dc, dr):
                        label = labels[r + drr, c + dcc]
                        if units[label] is None:
                            blocked = True
                        else:
                            w += frac * unit_cost(label, dc, dr, g)
                    if blocked:
                        continue
                src.append(r * cols + c)
                dst.append(r2 * cols + c2)
                wts.append(w)
    # scipy drops explicit zeros from sparse graphs: nudge them to a tiny positive weight.
    wts = [w if w != 0 else 1e-300 for w in wts]
    return csr_matrix((wts, (src, dst)), shape=(n, n))


# -- random maps -----------------------------------------------------------------------------

KINDS = ("isotropic", "weak", "strong")


def random_legend(rng, flavour):
    specs = []
    for value in range(1, 5):
        if value == 4:
            specs.append((value, None))
            continue
        if flavour == "positive":
            kind = KINDS[rng.integers(0, 3)]
            lam = sorted(rng.uniform(0.5, 30, 2), reverse=True)
        elif flavour == "one-gain":
            kind = "strong" if value == 1 else KINDS[rng.integers(0, 2)]
            big = rng.uniform(5, 40)
            lam = [big, -rng.uniform(0.0, 0.6) * big] if value == 1 else list(rng.uniform(1, 30, 2))
        else:  # "gains": several strong units with gains, often forming negative loops together
            kind = "strong"
            big = rng.uniform(5, 40)
            lam = [big, -rng.uniform(0.1, 0.65) * big]
        az = float(rng.uniform(0, 360))
        specs.append((value, (kind, [float(x) for x in lam], az)))
    return specs


def legend_yaml(specs):
    lines = ["units:"]
    for value, spec in specs:
        if spec is None:
            lines.append(f"  - {{value: {value}, name: rock{value}, impassable: true}}")
            continue
        kind, lam, az = spec
        if kind == "isotropic":
            lines.append(f"  - {{value: {value}, name: u{value}, anisotropy: isotropic, eigenvalue: {lam[0]!r}}}")
        else:
            lines.append(f"  - {{value: {value}, name: u{value}, anisotropy: {kind}, "
                         f"eigenvalues: [{lam[0]!r}, {lam[1]!r}], azimuth: {az!r}}}")
    return "\n".join(lines)


def oracle_units(specs):
    table = {}
    for value, spec in specs:
        if spec is None:
            table[value] = None
        else:
            kind, lam, az = spec
            table[value] = (kind, oracle_matrix(kind, lam if kind != "isotropic" else [lam[0]] * 2, az))
    return table


TRANSFORMS = {
    "square": Affine(10, 0, 500000, 0, -10, 4000000),
    "non-square": Affine(2, 0, 0, 0, -3, 0),
    "rotated": Affine(2 * math.cos(0.3), -2 * math.sin(0.3), 0, -2 * math.sin(0.3), -2 * math.cos(0.3), 0),
}

CASES = [
    (seed, flavour, size, rule, tname)
    for seed, (flavour, size, rule, tname) in enumerate(
        [(f, s, r, t) for f in ("positive", "one-gain", "gains")
         for s, r, t in ((8, "segment", "square"), (16, "origin", "non-square"),
                         (32, "segment", "rotated"), (4, "origin", "square"),
                         (48, "segment", "non-square"), (32, "origin", "square"))]
    )
]
OUTCOMES = []


def random_case(rng, flavour, size, rule, tname):
    """A random 7 × 9 map of a flavour's legend, its start (3, 4), its explicit oracle graph
    (scipy CSR) and a planner of the same options: ``(labels, start, graph, planner)``."""
    specs = random_legend(rng, flavour)
    labels = rng.choice([1, 2, 3, 4], size=(7, 9), p=[0.35, 0.3, 0.25, 0.1]).astype(np.uint8)
    start = (3, 4)
    labels[start] = 1
    transform = TRANSFORMS[tname]
    field = compile_field(labels, parse_legend(legend_yaml(specs)), transform=transform)
    jac = np.array([[transform.a, transform.b], [transform.d, transform.e]])
    graph = oracle_graph(oracle_units(specs), labels, jac, size, rule)
    return labels, start, graph, Planner(field, neighbourhood=size, edge_cost=rule, **GRAPH)


@pytest.mark.parametrize("seed,flavour,size,rule,tname", CASES)
def test_cost_to_go_matches_scipy(seed, flavour, size, rule, tname):
    labels, start, graph, planner = random_case(np.random.default_rng(1000 + seed), flavour,
                                                size, rule, tname)
    rows, cols = labels.shape
    try:
        expected = bellman_ford(graph, indices=start[0] * cols + start[1])
    except NegativeCycleError:
        with pytest.raises(NegativeLoopError) as info:
            planner.cost_to_go(start)
        loop = info.value
        assert loop.cost < 0
        cycle = [r * cols + c for r, c in loop.cells] + [loop.cells[0][0] * cols + loop.cells[0][1]]
        dense = graph.toarray()
        weights = [dense[a, b] for a, b in zip(cycle[:-1], cycle[1:])]
        assert all(w != 0 for w in weights), "the reported loop uses arcs that do not exist"
        assert sum(weights) == pytest.approx(loop.cost, rel=1e-9, abs=1e-9)
        assert sum(weights) < 0
        OUTCOMES.append("loop")
        return
    result = planner.cost_to_go(start)
    OUTCOMES.append("buckets" if planner.uses_buckets else result.method)
    got = result.cost.reshape(-1)
    expected = np.where(np.isinf(expected), np.inf, expected)
    assert np.array_equal(np.isinf(got), np.isinf(expected))
    finite = np.isfinite(expected)
    scale = np.abs(expected[finite]).max() + 1e-12
    np.testing.assert_allclose(got[finite], expected[finite], rtol=1e-9, atol=1e-9 * scale)
    OUTCOMES.append(result.method)
    # Point-to-point plans (A* / early exit / label-correcting) agree with the oracle too.
    goals = [(r, c) for r, c in [(0, 0), (6, 8), (0, 8), (6, 0)] if np.isfinite(expected[r * cols + c])
             and planner.field.passable[planner.field.unit_index[r, c]]]
    if goals:
        plan = planner.plan(start, goals)
        for path in plan.paths:
            want = expected[path.goal[0] * cols + path.goal[1]]
            assert path.cost == pytest.approx(want, rel=1e-9, abs=1e-9 * scale)
            shares = path.per_unit.values()
            assert sum(s.cost for s in shares) + path.clamped_gain == pytest.approx(path.cost, rel=1e-12, abs=1e-12)
            assert sum(s.length for s in shares) == pytest.approx(path.length, rel=1e-12)


def two_slope_map(wall: bool):
    """Two hill sides whose gains point opposite ways (north on the left, south on the right).

    No linear potential serves both, so the engine must use label-correcting; with an
    impassable wall between them no loop can mix the two and the optimum exists; without the
    wall, climbing one and descending the other forms loops of negative cost.
    """
    specs = [(1, ("strong", [10.0, -6.0], 0.0)), (2, ("strong", [10.0, -6.0], 180.0)), (3, None)]
    labels = np.ones((8, 10), np.uint8)
    labels[:, 5:] = 2
    if wall:
        labels[:, 3:6] = 3  # three cells: even the origin rule's longest arcs cannot jump it
    return specs, labels


@pytest.mark.parametrize("size,rule", [(8, "segment"), (16, "origin"), (32, "segment")])
def test_label_correcting_without_loop_matches_scipy(size, rule):
    specs, labels = two_slope_map(wall=True)
    field = compile_field(labels, parse_legend(legend_yaml(specs)))
    graph = oracle_graph(oracle_units(specs), labels, np.array([[1.0, 0], [0, -1.0]]), size, rule)
    planner = Planner(field, neighbourhood=size, edge_cost=rule, **GRAPH)
    assert planner.method == "label-correcting"
    for start in [(0, 1), (7, 8)]:
        expected = bellman_ford(graph, indices=start[0] * 10 + start[1])
        got = planner.cost_to_go(start).cost.reshape(-1)
        assert np.array_equal(np.isinf(got), np.isinf(expected))
        finite = np.isfinite(expected)
        np.testing.assert_allclose(got[finite], expected[finite], rtol=1e-9, atol=1e-9)
        OUTCOMES.append("label-correcting")


def test_side_by_side_opposite_gains_form_a_loop():
    specs, labels = two_slope_map(wall=False)
    field = compile_field(labels, parse_legend(legend_yaml(specs)))
    graph = oracle_graph(oracle_units(specs), labels, np.array([[1.0, 0], [0, -1.0]]), 8, "segment")
    with pytest.raises(NegativeCycleError):
        bellman_ford(graph, indices=0)
    with pytest.raises(NegativeLoopError) as info:
        Planner(field, neighbourhood=8, **GRAPH).plan((0, 0), [(7, 9)])
    assert info.value.cost < 0
    assert set(info.value.units) == {"u1", "u2"}
    loop = Planner(field, neighbourhood=8, **GRAPH).find_negative_loop()
    assert loop is not None and loop.cost < 0


def test_oracle_cases_cover_every_method():
    """The random cases above exercise Dijkstra, label-correcting and loop reports."""
    assert {"dijkstra", "buckets", "label-correcting", "loop"} <= set(OUTCOMES), OUTCOMES


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.slow
def test_clamped_gains_match_scipy_dijkstra_on_clamped_weights(seed):
    from scipy.sparse.csgraph import dijkstra as scipy_dijkstra

    rng = np.random.default_rng(50 + seed)
    specs = random_legend(rng, "gains")
    labels = rng.choice([1, 2, 3, 4], size=(7, 9), p=[0.35, 0.3, 0.25, 0.1]).astype(np.uint8)
    labels[3, 4] = 1
    field = compile_field(labels, parse_legend(legend_yaml(specs)))
    graph = oracle_graph(oracle_units(specs), labels, np.array([[1.0, 0], [0, -1.0]]), 16, "segment")
    negative = graph.data < 0
    graph.data = np.where(negative, 1e-300, graph.data)  # clamped to zero (scipy drops explicit zeros)
    expected = scipy_dijkstra(graph, indices=3 * 9 + 4)
    planner = Planner(field, neighbourhood=16, gains="clamp", **GRAPH)
    assert planner.method == "dijkstra"
    OUTCOMES.append("buckets" if planner.uses_buckets else "dijkstra")
    np.testing.assert_allclose(planner.cost_to_go((3, 4)).cost.reshape(-1), expected, rtol=1e-9, atol=1e-9)
    goals = [(r, c) for r, c in [(0, 0), (6, 8), (0, 8)] if np.isfinite(expected[r * 9 + c])
             and field.passable[field.unit_index[r, c]]]
    for path in planner.plan((3, 4), goals).paths:
        shares = sum(s.cost for s in path.per_unit.values())
        assert path.clamped_gain >= 0
        assert shares + path.clamped_gain == pytest.approx(path.cost, abs=1e-9)
        assert path.cost == pytest.approx(expected[path.goal[0] * 9 + path.goal[1]], rel=1e-9, abs=1e-9)
    assert negative.any()


def test_same_input_same_path_and_ties_go_to_the_lower_cell_index():
    """On a uniform 4-neighbour map every monotone staircase ties; the choice is fixed."""
    legend = parse_legend("units: [{value: 1, name: g, anisotropy: isotropic, eigenvalue: 1}]")
    field = compile_field(np.ones((12, 12), np.uint8), legend)
    first = Planner(field, neighbourhood=4, **GRAPH).plan((0, 0), [(11, 11)]).paths[0].cells
    for _ in range(3):
        again = Planner(field, neighbourhood=4, **GRAPH).plan((0, 0), [(11, 11)]).paths[0].cells
        assert np.array_equal(first, again)
    # Dijkstra settles equal keys by cell index (row-major), and a cell keeps the first parent
    # that reached it at its final cost: from (0, 0) the path first runs along row 0.
    assert first[1].tolist() == [0, 1]
