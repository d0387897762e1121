"""Arc-slope models refined in the continuum: switchbacks where the model is not convex.

Oracles written here from the models' formulas (r.walk, Tobler, a vertical-factor table): on a
uniformly inclined plane the model's cost per horizontal metre along a direction depends only on
the direction's grade ``s = G·cos θ`` (``θ`` from the fall line), and the least cost of a trip is
the lower convex envelope ``F**`` of that function times the distance, found by brute force over
pairs of leg directions (``a·u1 + b·u2`` the trip's direction).  Each segment's cost is also
recomputed here from its definition (parts no longer than the stencil's longest arc, heights
interpolated bilinearly between cell centres).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from affine import Affine
from scipy.sparse.csgraph import dijkstra
from test_arc_slopes import WALK, explicit_graph, rwalk_time

from anisonav import Planner, parse_legend
from anisonav.model.traversal import segment_pieces
from anisonav.terrain.compile import compile_terrain_field

RES = 10.0
N = 41
TILT = math.tan(math.radians(25.0))
FRICTION = 0.5  # the unit's cost per metre (r.walk's friction, λ = 1)
SLOPE_FACTOR = -0.2125
# steep descents dear, moderate ones cheap: a zig-zag at −15° beats the fall line of −25°
STEEP_TABLE = [[-90, 20], [-15, 1.2], [-10, 1], [0, 1], [10, 1.5], [90, 9]]


def plane_field(model: str, labels=None, dem=None, ground=""):
    """A plane rising 25° towards the south (growing rows), RES-metre cells (or ``dem``);
    ``ground``: more keys of the passable unit."""
    labels = np.ones((N, N), int) if labels is None else labels
    if dem is None:
        dem = TILT * RES * np.arange(N, dtype=float)[:, None] * np.ones((1, N))
    legend = parse_legend(
        f"terrain: {{dem: dem.tif}}\nslope_model: {model}\nunits:\n"
        f" - {{value: 1, name: ground, anisotropy: isotropic, cost: {FRICTION}{ground}}}\n"
        " - {value: 2, name: rock, impassable: true}")
    return compile_terrain_field(labels, legend, dem=dem, transform=Affine(RES, 0, 0, 0, -RES, 0))


def rwalk_per_metre(s):
    a, b, c, d = WALK
    rate = np.where(s >= 0, b, np.where(s < SLOPE_FACTOR, d, c))
    return FRICTION + a + rate * s


def tobler_per_metre(s):
    return FRICTION + 0.6 * np.exp(3.5 * np.abs(s + 0.05))


def table_per_metre(s):
    angles, factors = np.array(STEEP_TABLE, dtype=float).T
    return FRICTION * np.interp(np.degrees(np.arctan(s)), angles, factors)


def envelope(per_metre, sign, thresholds=()):
    """``F**`` per metre of progress along the fall line (``sign`` −1: down, +1: up) of a cost
    per horizontal metre of grade ``s``, and the grade of its legs; ``thresholds``: grades where
    the cost jumps, whose directions are tried exactly."""
    exact = [math.acos(t / (sign * TILT)) for t in thresholds if abs(t) < TILT]
    fine = np.sort(np.concatenate([np.radians(np.arange(0.01, 90.0, 0.01)), exact]))
    coarse = np.sort(np.concatenate([np.radians(np.arange(0.04, 90.0, 0.04)), exact]))

    def leg_costs(theta):
        grade = sign * TILT * np.cos(theta)
        for t in thresholds:
            grade[np.abs(grade - t) < 1e-12] = t
        return grade, per_metre(grade)

    grade, cost = leg_costs(fine)
    # legs at +θ1 and −θ2 from the fall line: a·u1 + b·u2 = the fall line's unit vector
    t1, t2 = fine[:, None], coarse[None, :]
    a = np.sin(t2) / np.sin(t1 + t2)
    b = np.sin(t1) / np.sin(t1 + t2)
    value = a * cost[:, None] + b * leg_costs(coarse)[1][None, :]
    i, j = np.unravel_index(np.argmin(value), value.shape)
    straight = float(per_metre(np.array([sign * TILT]))[0])
    return min(float(value[i, j]), straight), float(grade[i])


def heights_along(x, y):
    """The plane's heights at pixel coordinates (bilinear interpolation is exact on a plane)."""
    return TILT * RES * np.asarray(y, dtype=float)


def grades(path):
    x, y = path.pixels[:, 0] - 0.5, path.pixels[:, 1] - 0.5
    run = RES * np.hypot(np.diff(x), np.diff(y))
    return np.diff(heights_along(x, y)) / run, run


DOWN = ((N - 1, N // 2), (0, N // 2))
UP = ((0, N // 2), (N - 1, N // 2))


@pytest.mark.parametrize("neighbourhood", [8, 16, 32])
def test_rwalk_descent_of_a_steep_plane_switchbacks_at_the_threshold_grade(neighbourhood):
    """With 8 neighbours no arc descends at a moderate grade: the graph goes straight down the
    fall line, and the refinement puts the zig-zag the local model calls for in its place."""
    field = plane_field("{model: r.walk}")
    path = Planner(field, neighbourhood=neighbourhood).plan(*DOWN[:1], [DOWN[1]]).paths[0]
    best, leg_grade = envelope(rwalk_per_metre, -1, thresholds=(SLOPE_FACTOR,))
    distance = RES * (N - 1)
    assert leg_grade == SLOPE_FACTOR
    assert path.cost == pytest.approx(best * distance, rel=1e-6)
    assert path.cost < 0.9 * float(rwalk_per_metre(np.array([-TILT]))[0]) * distance
    g, run = grades(path)
    np.testing.assert_allclose(g, SLOPE_FACTOR, atol=1e-6)  # every leg at the threshold
    assert len(path.switchbacks) >= 1
    stretch = path.switchbacks[0]
    assert sum(stretch.shares) == pytest.approx(1.0) and stretch.saved > 0
    assert path.cost <= path.graph_cost
    # the graph's cost is r.walk's own graph's, searched by scipy (16 neighbours: r.walk -k)
    if neighbourhood == 16:
        a, b, c, d = WALK
        graph = explicit_graph(
            np.full((N, N), FRICTION), field.heights, 16,
            lambda dh, dist, mean: rwalk_time(dh, dist, a, b, c, d, SLOPE_FACTOR) + mean * dist)
        start, goal = DOWN
        expected = dijkstra(graph, indices=start[0] * N + start[1])[goal[0] * N + goal[1]]
        assert path.graph_cost == pytest.approx(expected, rel=1e-12)


def test_tobler_climb_of_a_steep_plane_takes_the_best_angle():
    path = Planner(plane_field("{model: tobler}")).plan(UP[0], [UP[1]]).paths[0]
    best, _ = envelope(tobler_per_metre, +1)
    assert path.cost == pytest.approx(best * RES * (N - 1), rel=1e-6)
    assert path.switchbacks and path.cost < path.graph_cost


def test_vertical_factor_table_zigzags_down_where_steep_descents_are_dear():
    model = f"{{model: vertical_factor, table: {STEEP_TABLE}}}"
    path = Planner(plane_field(model)).plan(DOWN[0], [DOWN[1]]).paths[0]
    kink = math.tan(math.radians(-15.0))
    best, leg_grade = envelope(table_per_metre, -1, thresholds=(kink,))
    assert leg_grade == pytest.approx(kink)
    assert path.cost == pytest.approx(best * RES * (N - 1), rel=1e-6)
    assert path.switchbacks and path.slope_cost == 0.0


def test_a_gentle_plane_is_crossed_straight():
    """Below the threshold grade the fall line is the optimum: one segment, no switchback."""
    field = plane_field("{model: r.walk}")
    path = Planner(field).plan((N - 1, 0), [(N - 1, N - 1)]).paths[0]  # along the contour
    assert len(path.xy) == 2 and not path.switchbacks
    assert path.cost == pytest.approx((FRICTION + WALK[0]) * RES * (N - 1), rel=1e-12)


def test_graph_arcs_cost_what_the_graph_charges():
    """Between cell centres a segment is the stencil's arc: the unrefined polyline's cost is the
    graph path's, on a rough DEM where every arc's grade differs."""
    rng = np.random.default_rng(4)
    dem = rng.normal(0.0, 6.0, size=(N, N)).cumsum(axis=0)
    field = plane_field("{model: r.walk}", dem=dem)
    planner = Planner(field, neighbourhood=32, refine=False)
    path = planner.plan((3, 2), [(N - 4, N - 3)]).paths[0]
    refiner = planner.polyline_refiner()
    from anisonav.search.refine.any_angle import polyline_cost

    cells = path.cells.astype(float)
    got = polyline_cost(refiner.model, refiner.scratch, cells[:, 1], cells[:, 0])
    assert got == pytest.approx(path.cost, rel=1e-12)


def _bilinear(dem, x, y):
    """Bilinear heights at pixel coordinates (centres on integers), the border patches extended."""
    rows, cols = dem.shape
    c0 = np.clip(np.floor(x).astype(int), 0, cols - 2)
    r0 = np.clip(np.floor(y).astype(int), 0, rows - 2)
    tx, ty = x - c0, y - r0
    top = (1 - tx) * dem[r0, c0] + tx * dem[r0, c0 + 1]
    bottom = (1 - tx) * dem[r0 + 1, c0] + tx * dem[r0 + 1, c0 + 1]
    return (1 - ty) * top + ty * bottom


def _segment_rwalk(dem, x0, y0, x1, y1, longest):
    """r.walk's cost of a segment over one unit by its definition: equal parts no longer than
    the stencil's longest arc, each ``λ·F·L + a·L + rate·Δh``."""
    a, b, c, d = WALK
    parts = max(1, math.ceil(math.hypot(x1 - x0, y1 - y0) / longest * (1 - 1e-12)))
    share = np.arange(parts + 1) / parts
    x, y = x0 + share * (x1 - x0), y0 + share * (y1 - y0)
    h = _bilinear(dem, x, y)
    run = RES * np.hypot(np.diff(x), np.diff(y))
    return float(np.sum(run * FRICTION + np.array(
        [rwalk_time(dh, L, a, b, c, d, SLOPE_FACTOR) for dh, L in zip(np.diff(h), run)])))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_refined_paths_on_smooth_dems_are_cheaper_and_costed_by_the_definition(seed):
    """Random smooth relief, scattered rock, and cells steeper than 18° impassable (the
    pseudo-unit "too steep"): never crossed, whatever the refinement does."""
    rng = np.random.default_rng(seed)
    labels = np.ones((N, N), int)
    labels[rng.random((N, N)) < 0.08] = 2  # scattered rock
    labels[0, 0] = labels[-1, -1] = 1
    ys, xs = np.mgrid[0:N, 0:N] / N
    dem = 40.0 * (np.sin(3 * xs + seed) * np.cos(2 * ys) + ys * 2)
    field = plane_field("{model: r.walk}", labels, dem, ground=", max_slope: 18")
    blocked = ~field.passable[field.unit_index]
    assert blocked.sum() > (labels == 2).sum() + 20  # some cells are too steep
    open_cells = np.argwhere(~blocked)
    start, goal = tuple(open_cells[0]), tuple(open_cells[-1])
    path = Planner(field).plan(start, [goal]).paths[0]
    assert path.refined and path.cost <= path.graph_cost * (1 + 1e-12)
    x, y = path.pixels[:, 0] - 0.5, path.pixels[:, 1] - 0.5
    longest = math.sqrt(13.0)  # the 32-neighbour stencil's (3, 2)
    by_definition = sum(_segment_rwalk(dem, x[i], y[i], x[i + 1], y[i + 1], longest)
                        for i in range(len(x) - 1))
    assert path.cost == pytest.approx(by_definition, rel=1e-9)
    # no piece of positive length inside a blocked cell
    size = 2 * N + 8
    cols, rows = np.empty(size, np.int64), np.empty(size, np.int64)
    fracs, edges = np.empty(size), np.empty(size, np.int64)
    for i in range(len(x) - 1):
        n = segment_pieces(x[i], y[i], x[i + 1], y[i + 1], cols, rows, fracs, edges)
        length = math.hypot(x[i + 1] - x[i], y[i + 1] - y[i])
        for p in range(n):
            if blocked[rows[p], cols[p]] and edges[p] == 0:
                assert fracs[p] * length < 1e-9, (i, rows[p], cols[p])


def test_battery_plans_are_refined_under_an_arc_slope_model():
    """The refined path is driven as the battery sees it: what it arrives with is the charge
    less the refined cost (no gain on this descent: r.walk's times are all positive)."""
    from anisonav.search.exact.battery import Battery

    planner = Planner(plane_field("{model: r.walk}"))
    path = planner.plan(DOWN[0], [DOWN[1]],
                        battery=Battery(capacity=2000.0, charge=1500.0, reserve=0.0)).paths[0]
    plain = planner.plan(DOWN[0], [DOWN[1]]).paths[0]
    assert path.refined and path.cost == pytest.approx(plain.cost, rel=1e-12)
    assert path.battery.charge_end == pytest.approx(1500.0 - path.cost, rel=1e-12)
    assert path.switchbacks
