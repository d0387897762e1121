"""Refined paths in the continuous domain (issue 10), against closed forms solved in the tests:
uniform maps (sqrt(dᵀAd)), refraction (Snell's law), a wall with a one-cell gap (the shortest
path round the gap's corners), switchbacks (a brute-force envelope), and random maps."""
from __future__ import annotations

from pathlib import Path

import affine
import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar
from test_envelope import brute_envelope

from anisonav.field import compile_field
from anisonav.io.raster import read_labels
from anisonav.model.envelope import leg_lengths
from anisonav.model.legend import load_legend, parse_legend
from anisonav.model.stencils import segment_cells, stencil
from anisonav.search.api import Planner


def refined(planner, start, goal):
    """(graph path, refined path) of one query."""
    graph = planner.plan(start, [goal], refine=False).paths[0]
    return graph, planner.plan(start, [goal]).paths[0]


def one_unit(text, shape=(120, 120), transform=None):
    legend = parse_legend("units: [{value: 1, name: u, " + text + "}]")
    return compile_field(np.ones(shape, int), legend, transform=transform)


def crossed_cells(pixels, samples=400):
    """Cells (row, col) holding interior points of a polyline in pixel coordinates (col, row),
    sampled densely, points within 1e-7 of a cell edge left out (touching is allowed)."""
    out = set()
    for (x0, y0), (x1, y1) in zip(pixels[:-1], pixels[1:]):
        t = (np.arange(samples) + 0.5) / samples
        x, y = x0 + t * (x1 - x0), y0 + t * (y1 - y0)
        away = (np.abs(x - np.round(x)) > 1e-7) & (np.abs(y - np.round(y)) > 1e-7)
        out |= set(zip(np.floor(y[away]).astype(int).tolist(),
                       np.floor(x[away]).astype(int).tolist()))
    return out


# -- uniform maps: the closed form ------------------------------------------------------------
UNITS = ["anisotropy: isotropic, eigenvalue: 4",
         "anisotropy: weak, eigenvalues: [1, 9], azimuth: 30",
         "anisotropy: weak, eigenvalues: [2, 16], azimuth: 100"]
TRANSFORMS = [None, affine.Affine(2.0, 0.0, 500.0, 0.0, -3.0, 900.0)]


@pytest.mark.parametrize("unit", UNITS)
@pytest.mark.parametrize("transform", TRANSFORMS)
@pytest.mark.parametrize("offset", [(91, 37), (-53, 101), (17, -110)])
def test_uniform_map_refines_to_the_straight_line(unit, transform, offset):
    field = one_unit(unit, transform=transform)
    start = (60 - offset[0] // 2, 60 - offset[1] // 2)
    goal = (start[0] + offset[0], start[1] + offset[1])
    graph, path = refined(Planner(field, 32, relax=False), start, goal)
    a = field.matrices[0]
    d = field.jacobians[0] @ np.array([offset[1], offset[0]], float)
    exact = float(np.sqrt(d @ a @ d))
    assert graph.cost > exact * (1 + 1e-5)  # the stencil's error is there to remove
    assert path.cost == pytest.approx(exact, rel=1e-6)
    assert len(path.xy) <= 3
    assert path.graph_cost == graph.cost
    assert path.length == pytest.approx(float(np.hypot(*d)), rel=1e-6)
    np.testing.assert_allclose(path.xy[[0, -1]], graph.xy[[0, -1]])


# -- refraction: Snell's law -------------------------------------------------------------------
TWO_REGIONS = """
units:
  - {value: 1, name: cheap, anisotropy: isotropic, eigenvalue: 1}
  - {value: 2, name: dear, anisotropy: isotropic, eigenvalue: 4}
"""


@pytest.mark.parametrize("start,goal", [((20, 5), (180, 190)), ((150, 30), (10, 160)),
                                        ((100, 10), (103, 190)), ((40, 60), (160, 120))])
@pytest.mark.parametrize("vertical", [True, False])
def test_refraction_obeys_snell(start, goal, vertical):
    labels = np.ones((200, 200), int)
    labels[:, 100:] = 2
    if not vertical:  # the same map turned: the boundary is a row edge
        labels, start, goal = labels.T.copy(), start[::-1], goal[::-1]
    field = compile_field(labels, parse_legend(TWO_REGIONS))
    graph, path = refined(Planner(field, 32, relax=False), start, goal)
    # in pixel coordinates along / across the boundary line at 99.5 (+0.5 for pixels)
    s = np.array([start[1], start[0]], float)
    g = np.array([goal[1], goal[0]], float)
    k = 0 if vertical else 1  # the coordinate across the boundary

    def through(t):
        b = np.empty(2)
        b[k], b[1 - k] = 99.5, t
        return float(np.hypot(*(b - s)) + 2.0 * np.hypot(*(g - b)))

    best = minimize_scalar(through, bounds=(-500, 700), method="bounded",
                           options={"xatol": 1e-12})
    assert graph.cost > best.fun * (1 + 1e-4)
    assert path.cost == pytest.approx(best.fun, rel=1e-6)
    assert len(path.xy) == 3
    b = path.pixels[1] - 0.5
    assert b[k] == pytest.approx(99.5, abs=1e-5)
    # Snell: n1·sin θ1 = n2·sin θ2, angles from the boundary's normal
    sin1 = abs(b[1 - k] - s[1 - k]) / np.hypot(*(b - s))
    sin2 = abs(g[1 - k] - b[1 - k]) / np.hypot(*(g - b))
    assert 1.0 * sin1 == pytest.approx(2.0 * sin2, abs=1e-5)


# -- a wall with a one-cell gap ----------------------------------------------------------------
WALL = """
units:
  - {value: 1, name: grass, anisotropy: isotropic, eigenvalue: 1}
  - {value: 2, name: wall, impassable: true}
"""


def test_wall_with_a_one_cell_gap():
    labels = np.ones((60, 60), int)
    labels[:, 30] = 2
    labels[45, 30] = 1
    field = compile_field(labels, parse_legend(WALL))
    start, goal = (10, 5), (12, 55)
    graph, path = refined(Planner(field, 32, relax=False), start, goal)
    crossed = crossed_cells(path.pixels)
    assert not any(labels[r, c] == 2 for r, c in crossed)
    # it passes the wall's column in the gap (along its upper edge, touching the corners)
    x0, x1 = path.pixels[:-1], path.pixels[1:]
    t = np.linspace(0, 1, 1001)[:, None, None]
    points = (x0 + t * (x1 - x0)).reshape(-1, 2)
    in_column = points[(points[:, 0] > 30) & (points[:, 0] < 31)]
    assert len(in_column) and np.all((in_column[:, 1] >= 45) & (in_column[:, 1] <= 46))
    # the shortest path round the gap's two upper corners, in pixel (col, row) coordinates
    s, g = np.array([5.5, 10.5]), np.array([55.5, 12.5])
    c1, c2 = np.array([30.0, 45.0]), np.array([31.0, 45.0])
    exact = np.hypot(*(c1 - s)) + 1.0 + np.hypot(*(g - c2))
    assert graph.cost > exact * (1 + 1e-4)
    assert path.cost == pytest.approx(exact, rel=1e-6)
    assert len(path.xy) <= 4


# -- switchbacks ---------------------------------------------------------------------------------
def test_switchback_on_a_non_convex_unit():
    """Eigenvalues (5, −1), uphill north: heading WSW lies in a gap of the envelope."""
    field = one_unit("anisotropy: strong, eigenvalues: [5, -1], azimuth: 0")
    start, goal = (30, 100), (70, 10)
    plain = Planner(field, 32, relax=False)
    planner = Planner(field, 32)
    graph, path = refined(planner, start, goal)
    _, unrelaxed = refined(plain, start, goal)
    d = np.array([goal[1] - start[1], start[0] - goal[0]], float)
    theta = float(np.arctan2(d[1], d[0]))
    c, r = 2.0, 3.0
    along = np.pi / 2

    def f(t):
        x = c + r * np.cos(t - along)
        return np.sign(x) * np.sqrt(np.abs(x))

    envelope = brute_envelope(f, [theta])[0]
    assert envelope < f(theta) - 0.1
    assert path.cost == pytest.approx(np.hypot(*d) * envelope, rel=1e-4)
    # without relaxation the refinement drives the zig-zag itself, vertex by vertex
    assert graph.cost < unrelaxed.graph_cost
    assert path.cost <= unrelaxed.cost * (1 + 1e-6)
    assert len(path.xy) < len(unrelaxed.xy)
    assert len(path.switchbacks) == 1
    sb = path.switchbacks[0]
    assert (sb.first_vertex, sb.last_vertex) == (0, len(path.xy) - 1)
    # legs: the legs the brute force finds, as azimuths clockwise from north
    legs = [np.radians(90.0 - a) for a in sb.azimuths]
    a, b = leg_lengths(legs[0], legs[1], theta)
    assert a * f(legs[0]) + b * f(legs[1]) == pytest.approx(envelope, rel=1e-4)
    assert sb.shares[0] == pytest.approx(a / (a + b), rel=1e-9)
    assert sb.saved == pytest.approx(np.hypot(*d) * f(theta) - path.cost, rel=1e-6)


# -- random maps -------------------------------------------------------------------------------
RANDOM = """
units:
  - {value: 1, name: grass, anisotropy: isotropic, eigenvalue: 4}
  - {value: 2, name: furrows, anisotropy: weak, eigenvalues: [4, 16], azimuth: 60}
  - {value: 3, name: slope, anisotropy: strong, eigenvalues: [9, -1], azimuth: 20}
  - {value: 4, name: rock, impassable: true}
"""


def graph_cost_by_hand(field, tables, cells):
    """Σ over the path's arcs of Σ fraction · |g|·F(unit), from segment_cells (the segment rule)."""
    index = {tuple(o): k for k, o in enumerate(stencil(32).tolist())}
    total = 0.0
    for (r0, c0), (r1, c1) in zip(cells[:-1], cells[1:]):
        k = index[(c1 - c0, r1 - r0)]
        for dc, dr, frac in segment_cells(c1 - c0, r1 - r0):
            total += frac * tables.cost[0, field.unit_index[r0 + dr, c0 + dc], k]
    return total


def csgraph_cost(field, tables, start, goal):
    """Least graph cost by scipy's Johnson on the stencil graph the test builds itself."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import johnson

    rows, cols = field.shape
    passable = field.passable[field.unit_index]
    r, c = np.mgrid[0:rows, 0:cols]
    tails, heads, weights = [], [], []
    for k, (dc, dr) in enumerate(stencil(32).tolist()):
        w = np.zeros((rows, cols))
        ok = (r + dr >= 0) & (r + dr < rows) & (c + dc >= 0) & (c + dc < cols)
        for pc, pr, frac in segment_cells(dc, dr):
            rr, cc = np.clip(r + pr, 0, rows - 1), np.clip(c + pc, 0, cols - 1)
            ok &= passable[rr, cc]
            w += frac * tables.cost[0, field.unit_index[rr, cc], k]
        tails.append((r * cols + c)[ok])
        heads.append(((r + dr) * cols + c + dc)[ok])
        weights.append(w[ok])
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(tails), np.concatenate(heads))),
                       shape=(rows * cols, rows * cols)).tocsr()
    dist = johnson(graph, indices=start[0] * cols + start[1])
    return float(dist[goal[0] * cols + goal[1]])


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2 ** 31), st.booleans(), st.sampled_from(["exact", "clamp"]))
def test_random_maps(seed, relax, gains):
    rng = np.random.default_rng(seed)
    n = 40
    coarse = rng.integers(1, 4, size=(8, 8))
    labels = np.kron(coarse, np.ones((5, 5), int))
    labels[rng.random((n, n)) < 0.08] = 4
    labels[0, 0] = labels[-1, -1] = 1
    field = compile_field(labels, parse_legend(RANDOM))
    planner = Planner(field, 32, gains=gains, relax=relax)
    legacy = Planner(field, 32, gains=gains, relax=False, refine=False)
    try:
        graph, path = refined(planner, (0, 0), (n - 1, n - 1))
    except Exception as exc:  # an unreachable corner: nothing to refine
        assert type(exc).__name__ == "UnreachableError"
        return
    assert path.cost <= graph.cost + 1e-12 * abs(graph.cost)
    assert path.graph_cost == graph.cost
    assert not any(labels[r, c] == 4 for r, c in crossed_cells(path.pixels))
    shares = sum(s.cost for s in path.per_unit.values())
    assert path.cost == pytest.approx(shares + path.clamped_gain, rel=1e-12, abs=1e-9)
    if gains == "exact":
        # the graph path as today: its cost by hand from the tables, under the segment rule
        by_hand = graph_cost_by_hand(field, planner.tables, graph.cells.tolist())
        assert graph.cost == pytest.approx(by_hand, rel=1e-12, abs=1e-9)
    if not relax:
        # refine=False and relax=False is today's planner: the same path, cells for vertices
        today = legacy.plan((0, 0), [(n - 1, n - 1)]).paths[0]
        np.testing.assert_array_equal(today.cells, graph.cells)
        np.testing.assert_array_equal(today.xy, field.cell_xy(graph.cells[:, 0], graph.cells[:, 1]))
        assert today.cost == graph.cost and today.graph_cost == graph.cost
        assert today.switchbacks == () and not today.refined
        if gains == "exact":
            assert today.cost == pytest.approx(
                csgraph_cost(field, legacy.tables, (0, 0), (n - 1, n - 1)), rel=1e-9, abs=1e-9)


def test_hillside_descent_switchbacks_down_the_road():
    """Sample hillside, descent (b), defaults: the road (eigenvalues 5, −3, uphill NE) is driven
    as a zig-zag symmetric about its downhill direction (SW, azimuth 225°), at the half-angle α
    minimising F(π − α)/cos α (the cost per metre of progress of a symmetric zig-zag)."""
    root = Path(__file__).parent.parent / "sample_maps" / "hillside"
    raster = read_labels(str(root / "hillside.tif"))
    field = compile_field(raster.labels, load_legend(str(root / "legend.yaml")),
                          transform=raster.transform, crs=raster.crs, nodata=raster.nodata)
    queries = {q["name"]: q for q in yaml.safe_load((root / "queries.yaml").read_text())["queries"]}
    (sc, sr), (gc, gr) = queries["b"]["start"], queries["b"]["goal"]
    graph, path = refined(Planner(field, 32), (sr, sc), (gr, gc))
    assert path.cost <= graph.cost
    road = max(path.switchbacks, key=lambda sb: sb.saved)

    def f(psi):  # the road in its own frame: s(1 + 4 cos ψ)
        x = 1.0 + 4.0 * np.cos(psi)
        return np.sign(x) * np.sqrt(abs(x))

    best = minimize_scalar(lambda a: f(np.pi - a) / np.cos(a), bounds=(0.01, 1.5),
                           method="bounded", options={"xatol": 1e-10})
    alpha = np.degrees(best.x)
    legs = sorted(((a - 225.0 + 180.0) % 360.0) - 180.0 for a in road.azimuths)
    assert legs == pytest.approx([-alpha, alpha], abs=0.01)
    assert road.saved > 0 and sum(road.shares) == pytest.approx(1.0)


@pytest.mark.parametrize("gains", ["exact", "clamp"])
def test_terrain_field_with_descent_gain(gains):
    """Per-cell coefficients (Tobler slopes, a mixed unit) and a descent gain k·Δh: the refined
    path keeps F there, is never costlier, and its elevation term telescopes (start and goal)."""
    from test_terrain import GAIN, gain_map, legend_of

    from anisonav.terrain import compile_terrain_field

    labels, dem = gain_map(31, shape=(30, 34))
    field = compile_terrain_field(labels, legend_of(GAIN), dem=dem,
                                  transform=affine.Affine(10, 0, 0, 0, -7, 0))
    planner = Planner(field, 32, gains=gains)
    assert planner.tables.unrelaxed == ("ploughed hillside",)  # mixed per-cell units keep F
    start, goal = (0, 0), (29, 33)
    assert labels[start] != 4 and labels[goal] != 4
    graph, path = refined(planner, start, goal)
    assert path.cost <= graph.cost + 1e-12 * abs(graph.cost)
    assert path.elevation_cost == graph.elevation_cost == pytest.approx(
        12.0 * (dem[goal] - dem[start]))
    shares = sum(s.cost for s in path.per_unit.values())
    assert path.cost == pytest.approx(shares + path.clamped_gain + path.elevation_cost, rel=1e-12)
    assert not any(labels[r, c] == 4 for r, c in crossed_cells(path.pixels))
    assert path.clamped_gain >= 0 and (gains == "clamp" or path.clamped_gain == 0)


# -- the compiled segment kernel ---------------------------------------------------------------
def test_segment_kernel_costs_as_the_rule_cell_by_cell():
    """The engine's segment kernel prices a run of cells of one unit once: the rule written out
    cell by cell gives the same costs, on random segments of a map with four units, an
    impassable wall and the raster's edge."""
    from anisonav.model.traversal import segment_pieces
    from anisonav.search.refine.segments import cell_cost, model_arrays, scratch_for, segment_cost

    legend = parse_legend("""\
units:
  - {value: 1, name: a, anisotropy: isotropic, eigenvalue: 1}
  - {value: 2, name: b, anisotropy: weak, eigenvalues: [1, 9], azimuth: 30}
  - {value: 3, name: c, anisotropy: strong, eigenvalues: [5, -1], azimuth: 60}
  - {value: 4, name: d, anisotropy: isotropic, eigenvalue: 4}
  - {value: 5, name: wall, impassable: true}
""")
    rng = np.random.default_rng(7)
    labels = rng.integers(1, 6, (40, 50))
    labels[labels == 5] = rng.integers(1, 5, (labels == 5).sum())  # few walls
    labels[10:30, 25] = 5
    field = compile_field(labels, legend)
    planner = Planner(field, 32)
    tables = planner.tables
    model = model_arrays(field, tables.relax, tables.clamp, tables.gap_ptr, tables.gaps)
    scratch = scratch_for(field.shape)
    cols, rows, fracs, edges = scratch

    def cell_by_cell(x0, y0, x1, y1):
        """The segment rule written out in Python, each piece priced by its own cell(s)."""
        g = field.jacobians[field.row_class[min(max(int(np.floor(y0 + 0.5)), 0),
                                                len(field.row_class) - 1)]] @ [x1 - x0, y1 - y0]
        length = np.sqrt(g[0] * g[0] + g[1] * g[1])
        if length == 0.0:
            return 0.0
        ux, uy = g[0] / length, g[1] / length
        w = 0.0
        for p in range(segment_pieces(x0, y0, x1, y1, cols, rows, fracs, edges)):
            f = cell_cost(model, rows[p], cols[p], ux, uy)[0]
            if edges[p]:
                beside = (rows[p], cols[p] - 1) if edges[p] == 1 else (rows[p] - 1, cols[p])
                f = min(f, cell_cost(model, *beside, ux, uy)[0])
            if f == np.inf:
                if fracs[p] * np.hypot(x1 - x0, y1 - y0) < 1e-9:
                    continue
                return np.inf
            w += fracs[p] * (length * f)
        return w
    # inside the raster's extent (the scratch buffers' size), edges and outside cells touched
    ends = np.column_stack([rng.uniform(-0.5, 49.5, 400), rng.uniform(-0.5, 39.5, 400),
                            rng.uniform(-0.5, 49.5, 400), rng.uniform(-0.5, 39.5, 400)])
    ends[::4, 2] = ends[::4, 0]                            # vertical segments
    ends[1::4, 3] = np.floor(ends[1::4, 1]) + 0.5          # along horizontal cell edges
    ends[1::4, 1] = ends[1::4, 3]
    for x0, y0, x1, y1 in ends:
        a = segment_cost(model, scratch, x0, y0, x1, y1)
        assert a == pytest.approx(cell_by_cell(x0, y0, x1, y1), rel=1e-12), (x0, y0, x1, y1)
