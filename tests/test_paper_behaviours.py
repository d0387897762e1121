"""The behaviours the paper reports in §4 (Figs. 2–6), checked on the bundled sample maps.

Everything goes through the Python API (``anisonav.Planner`` on the compiled sample rasters,
defaults: 32 neighbours, ``segment`` arc costs, exact gains), and the costs that matter are
recomputed here independently of the engine: the unit of each cell from the raster's label and
the legend, its matrix from ``anisonav.model.tensors.tensor``, the displacement cost from the
literal covering projection (``displacement_cost``), and the segment rule by clipping each arc
against every cell square (not the engine's tabulated fractions).

Where the model implies something other than what the paper describes, the test asserts what
the model implies and the map's README (``sample_maps/<map>/README.md``) says why.
"""
from __future__ import annotations

import functools
import heapq
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml

import anisonav
from anisonav.io.raster import read_labels
from anisonav.model.stencils import stencil
from anisonav.model.tensors import cost_per_length, displacement_cost, tensor

SAMPLES = Path(__file__).resolve().parents[1] / "sample_maps"
NORTH, SOUTH = (0, -1), (0, 1)  # (dcol, drow) pixel steps on these north-up maps

#: These tests check the stencil graph itself (anisonav 0.1's model): no convex relaxation,
#: no refinement (docs/continuum.md; tests/test_refine.py covers those).
GRAPH = dict(relax=False, refine=False)


# -- the sample maps ------------------------------------------------------------------------------

class Sample:
    """A sample map: raster, legend, compiled field, queries as (row, col) cells, a planner."""

    def __init__(self, name):
        self.name = name
        self.raster = read_labels(str(SAMPLES / name / f"{name}.tif"))
        self.legend = anisonav.load_legend(str(SAMPLES / name / "legend.yaml"))
        self.labels = self.raster.labels
        self.field = anisonav.compile_field(self.labels, self.legend,
                                            transform=self.raster.transform, crs=self.raster.crs,
                                            nodata=self.raster.nodata)
        doc = yaml.safe_load((SAMPLES / name / "queries.yaml").read_text(encoding="utf-8"))
        self.queries = {q["name"]: ((q["start"][1], q["start"][0]), (q["goal"][1], q["goal"][0]))
                        for q in doc["queries"]}
        self.by_value = {u.value: u for u in self.legend.units}

    @functools.cached_property
    def planner(self):
        return anisonav.Planner(self.field, **GRAPH)

    def plan(self, query, planner=None):
        start, goal = self.queries[query]
        return (planner or self.planner).plan(start, [goal]).paths[0]

    def unit(self, cell) -> str:
        return self.by_value[int(self.labels[cell[0], cell[1]])].name

    def value_of(self, name) -> int:
        return next(u.value for u in self.legend.units if u.name == name)


@functools.lru_cache(maxsize=None)
def sample(name) -> Sample:
    return Sample(name)


@functools.lru_cache(maxsize=None)
def path(name, query):
    return sample(name).plan(query)


def steps(p) -> list:
    """The (dcol, drow) pixel offset of every arc of a path."""
    return [tuple(int(v) for v in d[::-1]) for d in np.diff(p.cells, axis=0)]


def unit_runs(s: Sample, p) -> list:
    """The units of the path's vertices, consecutive repeats collapsed."""
    runs = []
    for cell in p.cells:
        name = s.unit(cell)
        if not runs or runs[-1] != name:
            runs.append(name)
    return runs


def share(p, unit) -> float:
    """Fraction of the path's ground length spent in ``unit``."""
    return p.per_unit[unit].length / p.length if unit in p.per_unit else 0.0


def azimuth(step) -> float:
    """Degrees clockwise from north of a (dcol, drow) step on a north-up raster."""
    dcol, drow = step
    return math.degrees(math.atan2(dcol, -drow)) % 360.0


def south_length(s: Sample, p, unit) -> float:
    """Ground length of the path's due-south arcs that leave a cell of ``unit``."""
    metres = float(np.hypot(*ground(s, *SOUTH)))
    return metres * sum(1 for a, c in zip(steps(p), p.cells) if a == SOUTH and s.unit(c) == unit)


def angle_between(a, b) -> float:
    d = abs(a - b) % 360.0
    return min(d, 360.0 - d)


# -- independent costs ----------------------------------------------------------------------------

def clipped_fractions(dcol, drow):
    """[(dcol, drow, fraction)] of the segment from cell (0, 0)'s centre to (dcol, drow)'s.

    Liang–Barsky clipping of the segment against each unit cell square of the bounding box:
    a cell only touched at a corner gets 0 and is left out.
    """
    out = []
    for j in range(min(0, drow), max(0, drow) + 1):
        for i in range(min(0, dcol), max(0, dcol) + 1):
            lo, hi = 0.0, 1.0
            for delta, centre in ((dcol, i), (drow, j)):
                if delta == 0:
                    if abs(centre) >= 0.5:
                        lo, hi = 1.0, 0.0
                else:
                    t0, t1 = sorted(((centre - 0.5) / delta, (centre + 0.5) / delta))
                    lo, hi = max(lo, t0), min(hi, t1)
            if hi - lo > 1e-15:
                out.append((i, j, hi - lo))
    assert math.isclose(sum(f for *_, f in out), 1.0, rel_tol=1e-12)
    return out


def ground(s: Sample, dcol, drow) -> np.ndarray:
    t = s.raster.transform
    return np.array([t.a * dcol + t.b * drow, t.d * dcol + t.e * drow])


def unit_cost(s: Sample, cell, g, unit=None) -> float:
    """Cost of ground displacement ``g`` inside the unit of ``cell`` (the paper's formulas)."""
    unit = unit or s.by_value[int(s.labels[cell[0], cell[1]])]
    assert not unit.impassable
    a = tensor(unit.anisotropy, unit.eigenvalues, unit.azimuth)
    return float(displacement_cost(unit.anisotropy, a, g))


def arc_cost(s: Sample, p, q, rule="segment") -> float:
    (r0, c0), (r1, c1) = p, q
    g = ground(s, c1 - c0, r1 - r0)
    if rule == "origin":
        return unit_cost(s, p, g)
    return sum(f * unit_cost(s, (r0 + j, c0 + i), g) for i, j, f in clipped_fractions(c1 - c0, r1 - r0))


def cells_cost(s: Sample, cells, rule="segment", closed=False) -> float:
    cells = [tuple(int(v) for v in c) for c in cells]
    if closed:
        cells = cells + cells[:1]
    return sum(arc_cost(s, a, b, rule) for a, b in zip(cells[:-1], cells[1:]))


def unit_lengths(s: Sample, cells) -> Counter:
    """Ground length per unit name along a path (segment rule)."""
    lengths = Counter()
    for (r0, c0), (r1, c1) in zip(cells[:-1], cells[1:]):
        length = float(np.hypot(*ground(s, c1 - c0, r1 - r0)))
        for i, j, f in clipped_fractions(c1 - c0, r1 - r0):
            lengths[s.unit((r0 + j, c0 + i))] += f * length
    return lengths


PLANNED = [(m, q) for m in ("countryside", "hillside", "hillside-gain", "zigzag-hairpins",
                            "zigzag-gain-hairpins") for q in sample(m).queries]


@pytest.mark.parametrize("name,query", PLANNED, ids=[f"{m}/{q}" for m, q in PLANNED])
def test_sample_path_costs_are_the_papers_formulas(name, query):
    """Cost and per-unit lengths of every planned sample path, recomputed independently."""
    s, p = sample(name), path(name, query)
    cells = [tuple(c) for c in p.cells.tolist()]
    assert cells[0] == s.queries[query][0] and cells[-1] == s.queries[query][1]
    offsets = {tuple(o) for o in stencil(32).tolist()}
    assert all(st in offsets for st in steps(p))
    assert cells_cost(s, cells) == pytest.approx(p.cost, rel=1e-9, abs=1e-9)
    lengths = unit_lengths(s, cells)
    assert set(lengths) == set(p.per_unit)
    for unit, got in p.per_unit.items():
        assert got.length == pytest.approx(lengths[unit], rel=1e-9)


# -- §4.1, Fig. 2: the countryside ------------------------------------------------------------------

def test_countryside_S1_G1_follows_the_furrows_then_the_track_along_the_orchard():
    s = sample("countryside")
    p = path("countryside", "S1-G1")
    # Furrows (18° from N–S), the track along the orchard's upper margin, the meadow, a furrow.
    assert unit_runs(s, p) == ["furrows-018", "track", "meadow", "furrows-135"]
    assert "orchard" not in p.per_unit
    arcs = steps(p)
    runs = [s.unit(c) for c in p.cells]
    # Along the furrows: every arc in the first field is (−1, 3), azimuth 198.4°, the stencil
    # direction nearest the furrows' 198° (18° from N–S).
    first = [a for a, u in zip(arcs, runs) if u == "furrows-018"]
    assert len(first) >= 5 and set(first) == {(-1, 3)}
    assert angle_between(azimuth((-1, 3)), 198.0) < 0.5
    # "turns eastwards ... goes along the track up to the corner": the track leg heads SE.
    track = [a for a, u, v in zip(arcs, runs, runs[1:]) if u == v == "track"]
    assert p.per_unit["track"].length > 300.0
    assert all(dcol > 0 and drow > 0 for dcol, drow in track)
    # "crosses the meadow diagonally, pointing not exactly towards the goal, but almost".
    i0 = runs.index("meadow")
    i1 = len(runs) - 1 - runs[::-1].index("meadow")
    on_meadow = np.array(p.cells[i1 + 1] - p.cells[i0 - 1], dtype=float)
    to_goal = np.array(p.cells[-1] - p.cells[i0 - 1], dtype=float)
    off = angle_between(azimuth(on_meadow[::-1]), azimuth(to_goal[::-1]))
    assert 0.5 < off < 10.0
    # "... to reach the endpoint of a furrow, along which it goes up to G1": diagonal (SE) steps.
    last = [a for a, u in zip(arcs[::-1], runs[::-1]) if u == "furrows-135"]
    assert len(last) >= 5 and set(last) == {(1, 1)}


def test_countryside_S2_G2_points_away_from_the_goal_to_the_track_road_and_bridge():
    s = sample("countryside")
    p = path("countryside", "S2-G2")
    start, goal = (np.array(c) for c in s.queries["S2-G2"])
    cells = p.cells
    # "The robot points away from the goal": the first arcs take it further from G2 (and north,
    # while G2 is south across the drain).
    distance = np.hypot(*(cells - goal).T)
    assert all(distance[i + 1] > distance[i] for i in range(4))
    assert all(drow < 0 for _, drow in steps(p)[:4]) and goal[0] > start[0]
    # "reach a track going along the furrows; then ... a road, goes right over the bridge, up to
    # the furrow which leads it to G2".
    assert unit_runs(s, p) == ["furrows-120", "track", "road", "furrows-135"]
    drain = s.labels == s.value_of("drain")
    drain_rows = np.nonzero(drain.sum(axis=1) > drain.shape[1] // 2)[0]  # the drain runs E–W
    bridge = [tuple(c) for c in cells if c[0] in drain_rows]
    assert bridge and all(s.unit(c) == "road" for c in bridge)
    assert "drain" not in p.per_unit
    assert p.per_unit["road"].length > 100.0 and p.per_unit["track"].length > 100.0
    # "the furrow starting at S2 is not followed exactly": azimuth 300 (WNW) is no stencil
    # direction, and the first field is crossed by a mix of offsets near it.
    arcs = steps(p)
    first = [a for a, c in zip(arcs, cells) if s.unit(c) == "furrows-120"]
    assert len(set(first)) >= 2
    assert all(angle_between(azimuth(a), 300.0) < 15.0 for a in first)


def test_countryside_without_the_bridge_the_path_wades_the_drain_at_a_higher_cost():
    s = sample("countryside")
    labels = s.labels.copy()
    drain = s.value_of("drain")
    rows = np.nonzero((labels == drain).sum(axis=1) > labels.shape[1] // 2)[0]
    labels[rows] = drain
    field = anisonav.compile_field(labels, s.legend, transform=s.raster.transform, crs=s.raster.crs)
    start, goal = s.queries["S2-G2"]
    wade = anisonav.Planner(field, **GRAPH).plan(start, [goal]).paths[0]
    assert "drain" in wade.per_unit
    assert wade.cost > 1.2 * path("countryside", "S2-G2").cost


# -- §4.2, Figs. 3–4: a road crossing a hillside -------------------------------------------------

@pytest.mark.parametrize("query", ["a", "b", "c", "d"])
def test_hillside_a_to_d_point_to_the_road_and_ride_it(query):
    s, p = sample("hillside"), path("hillside", query)
    assert unit_runs(s, p) == ["meadow", "road", "meadow"]
    assert share(p, "road") > 0.6


@pytest.mark.parametrize("query", ["a", "c", "d"])
def test_hillside_gain_a_c_d_still_ride_the_road(query):
    s, p = sample("hillside-gain"), path("hillside-gain", query)
    assert unit_runs(s, p) == ["meadow", "road", "meadow"]
    assert share(p, "road") > 0.6


def test_with_gains_the_descent_b_costs_less_uses_less_road_and_crosses_the_meadow_downhill():
    plain, gain = path("hillside", "b"), path("hillside-gain", "b")
    assert gain.cost < plain.cost - 500.0
    assert gain.per_unit["road"].length < 0.6 * plain.per_unit["road"].length
    # "it finds it convenient to cross the meadows downhill": its meadow legs run due south.
    assert south_length(sample("hillside-gain"), gain, "meadow") >= 0.95 * gain.per_unit["meadow"].length


def test_road_descent_weaves_because_the_road_skew_norm_is_not_convex():
    """Down the road the path alternates (1, 3) and (−3, −1), ±63.4° about SW, not SW itself.

    With eigenvalues 5 and −3 the road's cost per metre in a direction at α from downhill (SW) is
    s(1 − 4 cos α); per metre of progress down the road, −sqrt(4 cos α − 1)/cos α, least at
    α = 60° (−2) and −√3 at α = 0: a weave gains more than the straight line.
    """
    road = next(u for u in sample("hillside").legend.units if u.name == "road")
    a = tensor("strong", road.eigenvalues, road.azimuth)

    def per_progress(alpha_deg):
        u = np.radians(225.0 + alpha_deg)  # azimuth → (east, north) = (sin, cos)
        return float(cost_per_length("strong", a, [math.sin(u), math.cos(u)])) / math.cos(math.radians(alpha_deg))

    assert per_progress(0.0) == pytest.approx(-math.sqrt(3), rel=1e-12)
    assert per_progress(60.0) == pytest.approx(-2.0, rel=1e-12)
    assert per_progress(-60.0) == pytest.approx(-2.0, rel=1e-12)
    assert per_progress(63.43494882292201) < per_progress(0.0)
    s, p = sample("hillside"), path("hillside", "b")
    cells = p.cells
    on_road = [st for st, c0, c1 in zip(steps(p), cells, cells[1:])
               if s.unit(c0) == "road" and s.unit(c1) == "road"]
    weave = [st for st in on_road if 55.0 < angle_between(azimuth(st), 225.0) < 70.0]
    assert len(weave) >= 0.8 * len(on_road)
    assert (-1, 1) not in on_road


@pytest.mark.parametrize("name", ["hillside", "hillside-gain"])
@pytest.mark.parametrize("query", ["e", "f"])
def test_short_trips_e_f_do_not_use_the_road(name, query):
    s, p = sample(name), path(name, query)
    assert set(p.per_unit) == {"meadow"}
    assert all(s.unit(c) == "meadow" for c in p.cells)


def mirror(s: Sample, query, p):
    """The point reflection of a path through the midpoint of its start and goal."""
    start, goal = (np.array(c) for c in s.queries[query])
    return start + goal - p.cells


def test_hillside_f_is_the_mirror_image_of_e():
    """Fig. 3(f) is symmetrical to 3(e): the meadow [50, 3] has a convex skew-norm, so going down
    the same straight chord is optimal too; only the cost differs (descending is cheaper)."""
    s = sample("hillside")
    e, f = path("hillside", "e"), path("hillside", "f")
    assert s.queries["f"] == s.queries["e"][::-1]
    assert np.array_equal(f.cells, mirror(s, "e", e))
    assert Counter(steps(f)) == Counter((-a, -b) for a, b in steps(e))
    assert f.length == pytest.approx(e.length, rel=1e-12)
    assert f.cost < 0.5 * e.cost


def test_hillside_gain_f_is_not_the_mirror_of_e_it_takes_the_gain_straight_downhill():
    """Fig. 4(f) is not symmetrical to 4(e): "the robot tries to get as much as possible from the
    gain that comes from going straight downhill". The ascent (e) does not change."""
    s = sample("hillside-gain")
    e, f = path("hillside-gain", "e"), path("hillside-gain", "f")
    assert np.array_equal(e.cells, path("hillside", "e").cells)
    mirrored = mirror(s, "e", e)
    assert not np.array_equal(f.cells, mirrored)
    # The mirror of (e), the optimum of Fig. 3(f), is no longer optimal with the gain ...
    assert cells_cost(s, mirrored) > f.cost + 5.0
    # ... because straight-downhill steps gain −1 per metre: (f) makes a detour to take them.
    assert south_length(s, f, "meadow") >= 50.0
    assert f.length > e.length + 10.0


def _curvature(eigenvalues, theta):
    """r + r'' of the cost per length r(θ) of a strong meadow (uphill north), by finite differences.

    A positively homogeneous cost is convex (straight segments optimal) iff r + r'' ≥ 0.
    """
    a = tensor("strong", eigenvalues, 0.0)
    h = 1e-4

    def r(t):
        return float(cost_per_length("strong", a, [math.cos(t), math.sin(t)]))

    return r(theta) + (r(theta + h) - 2 * r(theta) + r(theta - h)) / (h * h)


def test_the_meadow_skew_norm_is_convex_without_gain_and_not_with_it():
    """What the model implies for (e)/(f).

    [50, 3]: r + r'' > 0 in every direction, the skew-norm is convex, so in a uniform meadow the
    straight chord is optimal both ways: 3(f) mirrors 3(e). [50, −1]: the cost per metre changes
    sign 16° from straight downhill (gain inside, cost outside) and is not convex between about
    16° and 37° from downhill; a staircase mixing straight-downhill steps with oblique ones then
    beats the straight chord of (f) (39.8° from downhill): 4(f) is no mirror of 4(e).
    """
    thetas = np.radians(np.arange(0.0, 360.0, 0.5))
    assert min(_curvature((50, 3), t) for t in thetas) > 0
    down = -math.pi / 2
    for off in (20, 30, 35):
        assert _curvature((50, -1), down + math.radians(off)) < 0
        assert _curvature((50, -1), down - math.radians(off)) < 0
    for off in (0, 10, 39, 60, 90, 180):
        assert _curvature((50, -1), down + math.radians(off)) > 0
    # The chord of (f), (−10, 12) px, against the staircase 5 × (−2, 1) + 7 × (0, 1) of 4(f).
    s = sample("hillside")
    chord, oblique, south = ground(s, -10, 12), ground(s, -2, 1), ground(s, *SOUTH)
    assert np.allclose(5 * oblique + 7 * south, chord)
    assert 90.0 - math.degrees(math.atan2(-chord[1], -chord[0])) == pytest.approx(39.8, abs=0.05)
    for eigenvalues, staircase_is_cheaper in (((50, 3), False), ((50, -1), True)):
        a = tensor("strong", eigenvalues, 0.0)
        straight = float(displacement_cost("strong", a, chord))
        staircase = float(5 * displacement_cost("strong", a, oblique) + 7 * displacement_cost("strong", a, south))
        assert (staircase < straight) == staircase_is_cheaper, eigenvalues


# -- the paper's Dijkstra -----------------------------------------------------------------------

def textbook_dijkstra(s: Sample, start, goal) -> float:
    """The paper's search: Dijkstra on the raw arc costs of the paper's ``origin`` rule (an arc
    costs the displacement in its first cell's unit), each cell settled once."""
    offsets = [tuple(o) for o in stencil(32).tolist()]
    per_value = {v: [unit_cost(s, None, ground(s, *o), unit=u) for o in offsets]
                 for v, u in s.by_value.items() if not u.impassable}
    rows, cols = s.labels.shape
    labels = s.labels.tolist()
    dist, done, heap = {start: 0.0}, set(), [(0.0, start)]
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        if u == goal:
            return d
        costs = per_value[labels[u[0]][u[1]]]
        for (dcol, drow), w in zip(offsets, costs):
            v = (u[0] + drow, u[1] + dcol)
            if 0 <= v[0] < rows and 0 <= v[1] < cols and v not in done \
                    and labels[v[0]][v[1]] in per_value and d + w < dist.get(v, math.inf):
                dist[v] = d + w
                heapq.heappush(heap, (d + w, v))
    return math.inf


def test_the_papers_dijkstra_is_wrong_with_negative_costs():
    """With the paper's origin rule, a textbook Dijkstra on the hillside descent (b) misses the
    optimum by far; on the zig-zag as built it returns a finite cost where none exists."""
    s = sample("hillside")
    start, goal = s.queries["b"]
    exact = s.plan("b", anisonav.Planner(s.field, edge_cost="origin", **GRAPH))
    assert exact.cost == pytest.approx(cells_cost(s, exact.cells.tolist(), rule="origin"), rel=1e-9)
    assert textbook_dijkstra(s, start, goal) > exact.cost + 100.0
    z = sample("zigzag")
    with pytest.raises(anisonav.NegativeLoopError):
        z.plan("a", anisonav.Planner(z.field, edge_cost="origin", **GRAPH))
    assert math.isfinite(textbook_dijkstra(z, *z.queries["a"]))


# -- §4.2, Figs. 5–6: the zig-zag road -----------------------------------------------------------

ZIGZAG = [(m, q) for m in ("zigzag", "zigzag-gain") for q in ("a", "b")]


def check_loop(s: Sample, cells, cost, rule="segment", neighbourhood=32):
    cells = [tuple(int(v) for v in c) for c in cells]
    assert len(cells) >= 2 and len(set(cells)) == len(cells)
    offsets = {tuple(o) for o in stencil(neighbourhood).tolist()}
    for (r0, c0), (r1, c1) in zip(cells, cells[1:] + cells[:1]):
        assert (c1 - c0, r1 - r0) in offsets
    recomputed = cells_cost(s, cells, rule=rule, closed=True)
    assert recomputed < 0
    assert recomputed == pytest.approx(cost, rel=1e-9)
    # The loop runs where the two road orientations touch (a turn of the zig-zag).
    assert {"road-ne", "road-nw"} <= {s.unit(c) for c in cells}


@pytest.mark.parametrize("name,query", ZIGZAG, ids=[f"{m}/{q}" for m, q in ZIGZAG])
def test_zigzag_as_built_holds_a_real_negative_loop(name, query):
    s = sample(name)
    with pytest.raises(anisonav.NegativeLoopError) as info:
        s.plan(query)
    err = info.value
    assert err.exit_code == 4 and err.cost < 0
    check_loop(s, err.cells, err.cost)
    assert set(err.units) == {s.unit(c) for c in err.cells}


@pytest.mark.parametrize("neighbourhood", [8, 16, 32, 48])
@pytest.mark.parametrize("rule", ["segment", "origin"])
def test_zigzag_loops_exist_with_every_neighbourhood_and_both_rules(neighbourhood, rule):
    s = sample("zigzag")
    loop = anisonav.find_negative_loop(s.field, neighbourhood=neighbourhood, edge_cost=rule, relax=False)
    assert loop is not None
    check_loop(s, loop.cells, loop.cost, rule=rule, neighbourhood=neighbourhood)


def test_zigzag_with_clamped_gains_plans():
    s = sample("zigzag")
    planner = anisonav.Planner(s.field, gains="clamp", **GRAPH)
    ascent, descent = s.plan("a", planner), s.plan("b", planner)
    assert ascent.cost > 0 and descent.cost >= 0
    assert descent.clamped_gain > 0


@pytest.mark.parametrize("name", ["zigzag-hairpins", "zigzag-gain-hairpins"])
def test_the_hairpin_variants_are_well_posed_and_plan(name):
    s = sample(name)
    assert anisonav.find_negative_loop(s.field, relax=False) is None
    assert s.planner.method == "label-correcting"  # no single linear potential fits both legs
    up = path(name, "a")
    assert {"road-ne", "road-nw", "hairpin"} <= set(up.per_unit)
    assert share(up, "meadow") < 0.15
    down = path(name, "b")
    assert down.cost < 0  # the legs pay back going down


def test_zigzag_ascent_is_the_same_with_and_without_gain_the_descents_differ():
    """Figs. 5–6: "the two different solutions in descent ..., while ascent is the same"."""
    assert np.array_equal(path("zigzag-hairpins", "a").cells, path("zigzag-gain-hairpins", "a").cells)
    plain, gain = path("zigzag-hairpins", "b"), path("zigzag-gain-hairpins", "b")
    assert not np.array_equal(plain.cells, gain.cells)
    assert gain.cost < plain.cost - 300.0
    # With the gain it skips the hairpins and drops straight down the meadow between legs.
    assert "hairpin" in plain.per_unit and "hairpin" not in gain.per_unit
    s = sample("zigzag-gain-hairpins")
    assert south_length(s, gain, "meadow") >= 0.9 * gain.per_unit["meadow"].length
