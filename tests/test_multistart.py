"""Several starts (issue 14): one multi-source search, allocation, each goal from its nearest start.

The oracle: the explicit stencil graph built in tests/test_engine_oracles.py from the rules'
definitions, searched by scipy from every start (Bellman–Ford where arcs may be negative);
the least over the starts is the expected cost, the argmin the expected allocation.
"""
from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.sparse.csgraph import NegativeCycleError, bellman_ford
from test_engine_oracles import (
    GRAPH,
    TRANSFORMS,
    legend_yaml,
    oracle_graph,
    oracle_units,
    random_legend,
)

from anisonav import NegativeLoopError, Planner, compile_field, parse_legend
from anisonav.search.exact.allocation import allocate

METHODS = []


def expected_from(graph, starts, cols):
    """``(cost, allocation)`` per node: the least over the starts, and which start (-1: none)."""
    per_start = np.vstack([bellman_ford(graph, indices=r * cols + c) for r, c in starts])
    best = per_start.min(axis=0)
    nearest = np.where(np.isfinite(best), per_start.argmin(axis=0), -1)
    ties = (np.isclose(per_start, best, rtol=1e-9, atol=1e-9).sum(axis=0) > 1) & np.isfinite(best)
    return best, nearest, ties


CASES = [(seed, flavour, size, rule, tname)
         for seed, (flavour, size, rule, tname) in enumerate(
             [(f, s, r, t) for f in ("positive", "one-gain", "gains")
              for s, r, t in ((8, "segment", "square"), (16, "origin", "non-square"),
                              (32, "segment", "rotated"), (4, "origin", "square"))])]


def random_world(rng, flavour, size, rule, tname):
    """A random 8 × 10 map with three starts on passable cells: labels, starts, field and the
    oracle's explicit graph."""
    specs = random_legend(rng, flavour)
    labels = rng.choice([1, 2, 3, 4], size=(8, 10), p=[0.35, 0.3, 0.25, 0.1]).astype(np.uint8)
    starts = [(1, 1), (6, 8), (4, 2)]
    for s in starts:
        labels[s] = 1
    transform = TRANSFORMS[tname]
    field = compile_field(labels, parse_legend(legend_yaml(specs)), transform=transform)
    jac = np.array([[transform.a, transform.b], [transform.d, transform.e]])
    return labels, starts, field, oracle_graph(oracle_units(specs), labels, jac, size, rule)


@pytest.mark.parametrize("seed,flavour,size,rule,tname", CASES)
def test_several_starts_match_scipy(seed, flavour, size, rule, tname):
    rng = np.random.default_rng(7000 + seed)
    labels, starts, field, graph = random_world(rng, flavour, size, rule, tname)
    rows, cols = labels.shape
    planner = Planner(field, neighbourhood=size, edge_cost=rule, **GRAPH)
    try:
        best, nearest, ties = expected_from(graph, starts, cols)
    except NegativeCycleError:
        with pytest.raises(NegativeLoopError):
            planner.cost_to_go(starts=starts)
        METHODS.append("loop")
        return
    ctg = planner.cost_to_go(starts=starts)
    METHODS.append("buckets" if planner.uses_buckets else ctg.method)
    got = ctg.cost.reshape(-1)
    assert np.array_equal(np.isinf(got), np.isinf(best))
    finite = np.isfinite(best)
    scale = np.abs(best[finite]).max() + 1e-12
    np.testing.assert_allclose(got[finite], best[finite], rtol=1e-9, atol=1e-9 * scale)
    allocation = ctg.allocation.reshape(-1)
    assert np.array_equal(allocation[~ties], nearest[~ties])
    # Each goal's path: from its nearest start, at the least cost; A* (aimed at the goals) too.
    goals = [(r, c) for r, c in [(0, 9), (7, 0), (3, 5), (0, 0)]
             if np.isfinite(best[r * cols + c]) and field.passable[field.unit_index[r, c]]]
    if not goals:
        return
    result = planner.plan(goals=goals, starts=starts)
    for path in result.paths:
        node = path.goal[0] * cols + path.goal[1]
        assert path.cost == pytest.approx(best[node], rel=1e-9, abs=1e-9 * scale)
        assert path.start in starts
        if not ties[node]:
            assert starts.index(path.start) == nearest[node]
        assert tuple(path.cells[0]) == path.start and tuple(path.cells[-1]) == path.goal


@pytest.mark.parametrize("seed", range(3))
def test_several_starts_on_clamped_gains_heap_dijkstra(seed):
    """Clamped gains make arcs of cost 0: no bucket width, the binary heap serves."""
    rng = np.random.default_rng(80 + seed)
    specs = random_legend(rng, "gains")
    labels = rng.choice([1, 2, 3, 4], size=(7, 9), p=[0.35, 0.3, 0.25, 0.1]).astype(np.uint8)
    starts = [(3, 4), (0, 8), (6, 0)]
    for s in starts:
        labels[s] = 1
    field = compile_field(labels, parse_legend(legend_yaml(specs)))
    graph = oracle_graph(oracle_units(specs), labels, np.array([[1.0, 0], [0, -1.0]]), 16,
                         "segment")
    graph.data = np.where(graph.data < 0, 1e-300, graph.data)
    best, nearest, ties = expected_from(graph, starts, 9)
    planner = Planner(field, neighbourhood=16, gains="clamp", **GRAPH)
    assert planner.method == "dijkstra" and not planner.uses_buckets
    METHODS.append("dijkstra")
    ctg = planner.cost_to_go(starts=starts)
    np.testing.assert_allclose(ctg.cost.reshape(-1), best, rtol=1e-9, atol=1e-9)
    assert np.array_equal(ctg.allocation.reshape(-1)[~ties], nearest[~ties])


def test_the_cases_cover_every_search_method():
    assert {"buckets", "dijkstra", "label-correcting", "loop"} <= set(METHODS), METHODS


def test_starts_far_apart_on_the_potential_reach_past_the_bucket_ring():
    """A strong unit's linear potential makes the two starts' seeds differ by far more than the
    bucket ring spans (one arc's cost): they are queued as the search reaches them."""
    specs = [(1, ("strong", [10.0, -3.0], 90.0))]
    labels = np.ones((3, 120), np.uint8)
    field = compile_field(labels, parse_legend(legend_yaml(specs)))
    planner = Planner(field, neighbourhood=8, **GRAPH)
    assert planner.uses_buckets and np.abs(planner.potential).max() > 0
    starts = [(1, 0), (1, 119)]
    seeds, _ = planner.start_seeds(starts)
    assert np.ptp(seeds) > 10 * planner.graph.rings[False][0] * planner.graph.rings[False][1]
    graph = oracle_graph(oracle_units(specs), labels, np.array([[1.0, 0], [0, -1.0]]), 8,
                         "segment")
    best, nearest, ties = expected_from(graph, starts, 120)
    ctg = planner.cost_to_go(starts=starts)
    np.testing.assert_allclose(ctg.cost.reshape(-1), best, rtol=1e-9, atol=1e-9)
    assert np.array_equal(ctg.allocation.reshape(-1)[~ties], nearest[~ties])
    result = planner.plan(goals=[(0, 60), (2, 100)], starts=starts)  # A* on the buckets
    for path in result.paths:
        assert path.cost == pytest.approx(best[path.goal[0] * 120 + path.goal[1]], rel=1e-9)


def test_one_start_in_a_list_is_the_single_start_search():
    rng = np.random.default_rng(3)
    specs = random_legend(rng, "one-gain")
    labels = rng.choice([1, 2, 3], size=(9, 9)).astype(np.uint8)
    labels[4, 4] = 1
    planner = Planner(compile_field(labels, parse_legend(legend_yaml(specs))), neighbourhood=16)
    one = planner.plan((4, 4), [(0, 0), (8, 8)])
    listed = planner.plan(goals=[(0, 0), (8, 8)], starts=[(4, 4), (4, 4)])  # duplicates dropped
    for a, b in zip(one.paths, listed.paths):
        assert a.cost == b.cost and np.array_equal(a.xy, b.xy)
    assert np.array_equal(planner.cost_to_go((4, 4)).cost,
                          planner.cost_to_go(starts=[(4, 4)]).cost)


def test_start_and_starts_together_or_neither_are_refused():
    from anisonav import InputError

    field = compile_field(np.ones((4, 4), int), parse_legend(
        "units: [{value: 1, name: g, anisotropy: isotropic, eigenvalue: 1}]"))
    planner = Planner(field, neighbourhood=8)
    with pytest.raises(InputError, match="not both"):
        planner.plan((0, 0), [(3, 3)], starts=[(1, 1)])
    with pytest.raises(InputError, match="no start"):
        planner.plan(goals=[(3, 3)])
    with pytest.raises(InputError, match="start 2"):
        planner.plan(goals=[(3, 3)], starts=[(0, 0), (9, 9)])


def test_allocation_follows_the_search_tree():
    # offsets 0: east, 1: west; cells 1 and 2 reached from the left start, 3 from the right.
    offsets = np.array([[1, 0], [-1, 0]])
    direction = np.array([[-1, 0, 0, 1, -1, -1]], dtype=np.int8)
    assert allocate(direction, offsets, [(0, 0), (0, 4)]).tolist() == [[0, 0, 0, 1, 1, -1]]


# -- the command line ---------------------------------------------------------------------------

def _cli(args, tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    exe = Path(sys.executable).with_name("anisonav")
    return subprocess.run([str(exe), *args], capture_output=True, text=True, cwd=tmp_path)


def test_cli_several_starts_allocation_and_files(tmp_path, samples):
    import rasterio

    raster = str(samples / "hillside" / "hillside.tif")
    legend = str(samples / "hillside" / "legend.yaml")
    base = [raster, "--legend", legend, "--pixel", "-n", "8", "--goal", "70,10", "--goal",
            "12,12"]
    run = _cli(["plan", *base, "--start", "10,70", "--start", "70,70", "-o", "a.geojson",
                "--allocation-raster", "alloc.tif", "--cost-raster", "cost.tif"], tmp_path)
    assert run.returncode == 0, run.stderr
    features = json.loads((tmp_path / "a.geojson").read_text())["features"]
    with rasterio.open(tmp_path / "alloc.tif") as src:
        allocation = src.read(1)
        assert src.dtypes[0] == "int32" and src.nodata == -1
    with rasterio.open(tmp_path / "cost.tif") as src:
        cost = src.read(1)
    singles = []
    for s in ("10,70", "70,70"):
        one = _cli(["plan", *base, "--start", s, "-o", f"{s}.geojson", "--cost-raster",
                    f"{s}.tif"], tmp_path)
        assert one.returncode == 0, one.stderr
        with rasterio.open(tmp_path / f"{s}.tif") as src:
            singles.append(src.read(1))
        props = [f["properties"] for f in json.loads((tmp_path / f"{s}.geojson").read_text())[
            "features"]]
        assert all("start_index" not in p for p in props)  # one start: 0.1's properties
    least = np.fmin(singles[0], singles[1])
    np.testing.assert_allclose(cost, least, rtol=1e-12, equal_nan=True)
    clear = np.abs(singles[0] - singles[1]) > 1e-6 * np.abs(least)
    assert np.array_equal(allocation[clear], np.argmin(np.stack(singles), axis=0)[clear])
    for f in features:
        p = f["properties"]
        col, row = p["goal_cell"]
        assert p["start"] == [[10.0, 70.0], [70.0, 70.0]][p["start_index"]]
        assert p["graph_cost"] == pytest.approx(least[row, col], rel=1e-9)  # cost: refined
    # The same starts from a CSV file and from a GeoJSON file (map coordinates, 'crs' member).
    (tmp_path / "s.csv").write_text("# starts\nname;X;Y\nhut;10;70\nfarm;70;70\n")
    by_csv = _cli(["plan", *base, "--starts", "s.csv", "-o", "c.geojson"], tmp_path)
    assert by_csv.returncode == 0, by_csv.stderr
    assert json.loads((tmp_path / "c.geojson").read_text())["features"] == features
    with rasterio.open(raster) as src:
        xy = [tuple(float(v) for v in src.xy(70, 10)), tuple(float(v) for v in src.xy(70, 70))]
    collection = {"type": "FeatureCollection", "crs": {"type": "name", "properties": {
        "name": "raster"}}, "features": [{"type": "Feature", "properties": {}, "geometry": {
            "type": "MultiPoint", "coordinates": [list(p) for p in xy]}}]}
    (tmp_path / "s.geojson").write_text(json.dumps(collection))
    by_json = _cli(["plan", raster, "--legend", legend, "-n", "8", "--starts", "s.geojson",
                    "--goal", "%r,%r" % xy[0], "-o", "j.geojson"], tmp_path)
    assert by_json.returncode == 0, by_json.stderr
    got = json.loads((tmp_path / "j.geojson").read_text())["features"][0]["properties"]
    assert got["start_index"] == 0 and got["cost"] == 0


@pytest.mark.parametrize("content,message", [
    ("name,a,b\nx,1,2\n", "no coordinate columns"),
    ("x,y\n10,seventy\n", "s.csv:2: 'seventy' is not a number"),
    ("x,y\n", "no points"),
    ('{"type": "Feature", "geometry": {"type": "LineString", "coordinates": []}}',
     "s.geojson: feature 1 is a LineString; points are read from Point or MultiPoint"),
])
def test_cli_bad_starts_file_one_line_exit_2_no_output(tmp_path, samples, content, message):
    name = "s.geojson" if content.startswith("{") else "s.csv"
    (tmp_path / name).write_text(content)
    run = _cli(["plan", str(samples / "hillside" / "hillside.tif"), "--legend",
                str(samples / "hillside" / "legend.yaml"), "--pixel", "--starts", name,
                "--goal", "70,10", "-o", "out.geojson"], tmp_path)
    assert run.returncode == 2
    assert message in run.stderr and len(run.stderr.strip().splitlines()) == 1
    assert "Traceback" not in run.stderr
    assert not (tmp_path / "out.geojson").exists()


def test_cli_allocation_numbers_starts_as_given_duplicates_included(tmp_path, samples):
    import rasterio

    run = _cli(["plan", str(samples / "hillside" / "hillside.tif"), "--legend",
                str(samples / "hillside" / "legend.yaml"), "--pixel", "-n", "8",
                "--start", "10,70", "--start", "70,70", "--start", "10,70", "--start", "40,10",
                "--goal", "40,12", "--allocation-raster", "a.tif", "-o", "p.geojson"], tmp_path)
    assert run.returncode == 0, run.stderr
    with rasterio.open(tmp_path / "a.tif") as src:
        allocation = src.read(1)
    assert set(np.unique(allocation)) == {0, 1, 3}  # the repeated start keeps its first index
    assert allocation[70, 10] == 0 and allocation[70, 70] == 1 and allocation[10, 40] == 3
    props = json.loads((tmp_path / "p.geojson").read_text())["features"][0]["properties"]
    assert props["start_index"] == 3


@pytest.mark.parametrize("seed,flavour,size,rule,tname", CASES[::3])
def test_several_starts_with_max_cost_match_scipy(seed, flavour, size, rule, tname):
    """``max_cost`` (a search stopped at a bound on reduced keys) with several starts (seeded at
    their potentials, shifted): the cells within the cap keep scipy's least cost over the
    starts, the others are unreached; a goal beyond it is unreachable."""
    from anisonav import UnreachableError

    rng = np.random.default_rng(7100 + seed)
    labels, starts, field, graph = random_world(rng, flavour, size, rule, tname)
    rows, cols = labels.shape
    try:
        best, _, _ = expected_from(graph, starts, cols)
    except NegativeCycleError:
        return
    finite = best[np.isfinite(best)]
    cap = max(float(np.median(finite)), 0.0)  # max_cost ≥ 0; costs may be negative (gains)
    planner = Planner(field, neighbourhood=size, edge_cost=rule, max_cost=cap, **GRAPH)
    got = planner.cost_to_go(starts=starts).cost.reshape(-1)
    scale = np.abs(finite).max() + 1e-12
    within = best <= cap - 1e-9 * scale
    beyond = ~(best <= cap + 1e-9 * scale)
    np.testing.assert_allclose(got[within], best[within], rtol=1e-9, atol=1e-9 * scale)
    assert np.isinf(got[beyond]).all()
    far = [divmod(int(i), cols) for i in np.flatnonzero(beyond & np.isfinite(best))]
    far = [g for g in far if field.passable[field.unit_index[g]]]
    if far:
        with pytest.raises(UnreachableError, match="within max_cost"):
            planner.plan(goals=far[:1], starts=starts)
