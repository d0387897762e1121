"""Plans with a finite battery (docs/battery.md) against an independent oracle.

The oracle is value iteration of ``b(v) = max_u min(b(u) − c(uv), B)`` (an arc allowed only
where ``b(u) − c(uv) ≥ R``) on the explicit stencil graph that tests/test_engine_oracles.py
builds from the definitions of the arc-cost rules, never through the engine's tables.  It runs
to its fixed point, which exists because charges never exceed ``B``: a loop that gains only
fills the battery.
"""
from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import SAMPLES
from test_engine_oracles import (
    GRAPH,
    oracle_graph,
    oracle_units,
    random_case,
)

from anisonav import Planner
from anisonav.search.exact.battery import Battery
from anisonav.search.exact.battery_plan import charge_search, least_initial_charge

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


def charges_match_the_oracle(planner, battery, start, name):
    """Every cell's charge from ``start`` on sample ``name`` against value iteration on its
    explicit graph (16 neighbours): ``(expected, the search)``."""
    field, cols = planner.field, planner.field.shape[1]
    expected = value_iteration(sample_oracle(field, name, 16), start[0] * cols + start[1],
                               battery.capacity, battery.charge, battery.reserve)
    found = charge_search(planner, battery, start)
    finite = np.isfinite(expected)
    assert np.array_equal(np.isfinite(found.charge.reshape(-1)), finite)
    np.testing.assert_allclose(found.charge.reshape(-1)[finite], expected[finite], rtol=0,
                               atol=1e-9 * battery.capacity)
    return expected, found


@pytest.mark.parametrize("seed,flavour,size,rule,tname", CASES)
def test_charge_matches_value_iteration(seed, flavour, size, rule, tname):
    rng = np.random.default_rng(2600 + seed)
    labels, start, graph, planner = random_case(rng, flavour, size, rule, tname)
    rows, cols = labels.shape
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



def test_a_cost_surface_battery_matches_value_iteration():
    """Per-cell frictions (a cost surface): the battery's search on the same explicit graph
    test_cost_inputs.py builds for frictions, a reserve and a battery that leaves cells
    unreachable."""
    from test_cost_inputs import PIXEL, frictions, isotropic
    from test_cost_inputs import oracle_graph as friction_graph

    from anisonav.terrain.surface import cost_surface_field

    costs = frictions(4)
    field = cost_surface_field(costs, nodata=np.nan)
    planner = Planner(field, 16, **GRAPH)
    battery = Battery(60.0, "50%", 2.0)
    start = (2, 3)
    graph = friction_graph(isotropic(costs), 16) / PIXEL  # the surface's cells are unit pixels
    expected = value_iteration(graph, start[0] * costs.shape[1] + start[1], battery.capacity,
                               battery.charge, battery.reserve)
    found = charge_search(planner, battery, start).charge.reshape(-1)
    finite = np.isfinite(expected)
    assert np.array_equal(np.isfinite(found), finite)
    assert 0 < finite.sum() < np.isfinite(costs).sum()  # the battery leaves cells out of reach
    np.testing.assert_allclose(found[finite], expected[finite], rtol=0,
                               atol=1e-9 * battery.capacity)


def test_paths_through_nested_loops_arrive_with_the_oracles_charge():
    """A random map whose loops nest three deep (a lap of one passes the anchor of another,
    whose lap passes a third's): the path to every cell arrives with value iteration's charge.
    The lap that pays there gains 0.017 a lap once the loop it passes is at its top, and is
    driven the ~1000 laps that takes."""
    rng = np.random.default_rng(9064)
    labels, start, graph, planner = random_case(rng, "gains", 16, "segment", "square")
    scale = float(np.abs(graph.data).max())
    for _ in range(2):  # the second battery drawn is the one whose loops nest
        capacity = float(rng.uniform(1.0, 6.0) * scale)
        battery = Battery(capacity, float(rng.uniform(0.3, 1.0) * capacity),
                          float(rng.uniform(0.0, 0.2) * capacity))
    rows, cols = labels.shape
    expected = value_iteration(graph, start[0] * cols + start[1], battery.capacity,
                               battery.charge, battery.reserve)
    goals = [(r, c) for r in range(rows) for c in range(cols)
             if np.isfinite(expected[r * cols + c]) and (r, c) != start]
    plan = planner.plan(start, goals, battery=battery)
    assert not any("was not driven in full" in n for n in plan.notes), plan.notes
    nested = 0
    for path in plan.paths:
        use = path.battery
        want = expected[path.goal[0] * cols + path.goal[1]]
        assert use.charge_end == pytest.approx(want, rel=0, abs=1e-9 * capacity), path.goal
        assert use.min_charge >= battery.reserve - 1e-9 * capacity
        nested += any(loop.laps > 100 for loop in use.charging_loops)
    assert nested


# -- the samples -------------------------------------------------------------------------------


def sample_oracle(field, name, size):
    """The oracle graph of a sample map, from its legend's units as the paper defines them."""
    import yaml
    from rasterio import open as open_raster

    folder = SAMPLES / name
    units = yaml.safe_load((folder / "legend.yaml").read_text())["units"]
    specs = [(u["value"], None if u.get("impassable") else (
        u["anisotropy"], [float(x) for x in u.get("eigenvalues", [u.get("eigenvalue")])],
        float(u.get("azimuth", 0)))) for u in units]
    with open_raster(folder / f"{name}.tif") as src:
        labels, t = src.read(1), src.transform
    jac = np.array([[t.a, t.b], [t.d, t.e]])
    return oracle_graph(oracle_units(specs), labels, jac, size, "segment")


def queries(name):
    import yaml

    rows = yaml.safe_load((SAMPLES / name / "queries.yaml").read_text())["queries"]
    return [((q["start"][1], q["start"][0]), (q["goal"][1], q["goal"][0])) for q in rows]


def test_a_battery_too_large_to_matter_gives_the_plain_plan():
    """hillside-gain: half of a huge battery is never full nor flat: the paths cost what the
    plain plans cost (the same paths but among ties of equal cost), and their charge falls by
    exactly that."""
    planner = Planner(sample("hillside-gain"), refine=False)
    assert planner.method == "dijkstra"
    battery = Battery(1e6, "50%")
    same = 0
    for start, goal in queries("hillside-gain"):
        plain = planner.plan(start, [goal]).paths[0]
        path = planner.plan(start, [goal], battery=battery).paths[0]
        assert path.cost == pytest.approx(plain.cost, rel=1e-12, abs=1e-9)
        use = path.battery
        assert use.wasted_gain == 0 and not use.charging_loops
        assert use.charge_end == pytest.approx(5e5 - plain.cost, rel=1e-12)
        same += np.array_equal(path.cells, plain.cells)
    assert same >= 5  # ties go the other way only where the plain plan ran on the bucket ring


def test_a_small_battery_changes_the_path_and_matches_the_oracle():
    """hillside-gain's descent regenerates 1342 more than it spends: a battery of 300 at
    half charge is full long before the bottom, so the plan is no longer the least-cost path,
    and every cell's charge is the oracle's."""
    field = sample("hillside-gain")
    planner = Planner(field, neighbourhood=16, **GRAPH)
    start, goal = (4, 62), (96, 40)
    battery = Battery(300, "50%")
    cols = field.shape[1]
    expected, found = charges_match_the_oracle(planner, battery, start, "hillside-gain")
    plain = planner.plan(start, [goal]).paths[0]
    path = planner.plan(start, [goal], battery=battery).paths[0]
    assert path.battery.charge_end == pytest.approx(expected[goal[0] * cols + goal[1]], abs=1e-7)
    assert path.battery.wasted_gain > 0
    assert not np.array_equal(path.cells, plain.cells)
    # The plain path driven with this battery arrives with no more charge.
    from anisonav.search.exact.battery_drive import drive

    _, use = drive(planner, battery, plain.cells, found)
    assert use.charge_end <= path.battery.charge_end + 1e-9


def test_a_battery_too_small_for_the_climb_detours_to_regenerate():
    """battery-detour: the least-cost path climbs over the spur first and regenerates after;
    driven from 900 it runs flat on the climb.  The battery's plan goes down the meadow first,
    regenerating, and round the spur by the road: dearer, but it arrives, with the oracle's
    charge (every cell's charge is the oracle's)."""
    from anisonav.search.exact.battery_drive import drive

    field = sample("battery-detour")
    planner = Planner(field, neighbourhood=16, **GRAPH)
    start, goal = queries("battery-detour")[0]
    battery = Battery(1600, 900)
    expected, found = charges_match_the_oracle(planner, battery, start, "battery-detour")
    cols = field.shape[1]
    plain = planner.plan(start, [goal]).paths[0]
    _, flat = drive(planner, battery, plain.cells, found)
    assert flat.min_charge < 0  # the least-cost path would run the battery flat
    path = planner.plan(start, [goal], battery=battery).paths[0]
    assert path.battery.charge_end == pytest.approx(expected[goal[0] * cols + goal[1]], abs=1e-7)
    assert path.cost > plain.cost and path.battery.min_charge >= 0
    units = {field.names[u] for u in field.unit_index[path.cells[:, 0], path.cells[:, 1]]}
    assert {"meadow", "road"} <= units and "west face" not in units
    profile = path.battery.charge_profile
    assert profile.max() > battery.charge + 300  # it regenerated first


def test_the_zigzag_sample_reaches_its_goal_with_a_battery():
    """zigzag-gain: its loops gain without bound (exit 4 without a battery); with one, a loop
    only fills it, and every cell's charge is the oracle's."""
    from anisonav.errors import NegativeLoopError

    field = sample("zigzag-gain")
    planner = Planner(field, neighbourhood=16, **GRAPH)
    assert planner.method == "label-correcting"
    start, goal = queries("zigzag-gain")[1]
    with pytest.raises(NegativeLoopError):
        planner.plan(start, [goal])
    battery = Battery(500, "50%")
    cols = field.shape[1]
    expected, found = charges_match_the_oracle(planner, battery, start, "zigzag-gain")
    path = planner.plan(start, [goal], battery=battery).paths[0]
    assert path.battery.charge_end == pytest.approx(expected[goal[0] * cols + goal[1]], abs=1e-7)


# -- the command line --------------------------------------------------------------------------


def run(*args):
    from click.testing import CliRunner

    from anisonav.cli.main import cli

    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def hillside_args(*extra, start="40,96", goal="62,4"):
    folder = SAMPLES / "hillside-gain"
    return ["plan", folder / "hillside-gain.tif", "--legend", folder / "legend.yaml", "--pixel",
            "--start", start, "--goal", goal, *extra]


def test_unreachable_with_this_battery_says_the_least_initial_charge():
    result = run(*hillside_args("--battery", 6000, "--charge", "10%"))
    assert result.exit_code == 3
    message = result.output.strip().splitlines()[-1]
    assert "goal cell (col 62, row 4) with this battery (capacity 6000, initial charge 600" in message
    least = float(message.rsplit(" ", 1)[1])
    # Computed: from that charge the goal is reached, from a little less it is not.
    planner = Planner(sample("hillside-gain"))
    battery = Battery(6000, 600)
    assert least == pytest.approx(least_initial_charge(planner, battery, (96, 40), (4, 62)))
    found = charge_search(planner, battery, (96, 40), [(4, 62)], initial=least)
    assert np.isfinite(found.charge[4, 62])
    below = charge_search(planner, battery, (96, 40), [(4, 62)], initial=least - 0.01)
    assert not np.isfinite(below.charge[4, 62])
    assert run(*hillside_args("--battery", 800)).exit_code == 3
    assert "no initial charge would, not even a full battery of 800" in \
        run(*hillside_args("--battery", 800)).output


@pytest.mark.parametrize("extra,fragment", [
    (("--battery", -5), "--battery -5.0: expected a capacity > 0"),
    (("--battery", 50, "--charge", 60), "--charge 60: above the battery's capacity 50"),
    (("--battery", 50, "--charge", "120%"), "--charge 120%: expected a percentage in 0..100"),
    (("--battery", 50, "--charge", 20, "--reserve", 20),
     "--reserve 20: expected a reserve below the initial charge 20"),
    (("--charge", 20), "give --battery CAPACITY too"),
    (("--battery", 50, "--cost-raster", "cost.tif"), "--cost-raster is not written with --battery"),
])
def test_bad_battery_options_are_one_line_errors(extra, fragment, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = run(*hillside_args(*extra))
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert fragment in lines[-1] and "Traceback" not in result.output
    assert not list(tmp_path.iterdir())


def test_charge_raster_and_geojson(tmp_path):
    import rasterio

    out, raster = tmp_path / "path.geojson", tmp_path / "charge.tif"
    result = run(*hillside_args("--battery", 6000, "--charge", "90%", "-o", out,
                                "--charge-raster", raster, "--no-refine"))
    assert result.exit_code == 0, result.output
    props = json.loads(out.read_text())["features"][0]["properties"]
    planner = Planner(sample("hillside-gain"), refine=False)
    battery = Battery(6000, "90%")
    found = charge_search(planner, battery, (96, 40))
    with rasterio.open(raster) as src:
        written = src.read(1)
    np.testing.assert_array_equal(np.isnan(written), ~np.isfinite(found.charge))
    np.testing.assert_allclose(written[~np.isnan(written)], found.charge[np.isfinite(found.charge)],
                               rtol=1e-12)
    assert props["charge_start"] == 5400
    assert props["charge_end"] == pytest.approx(found.charge[4, 62], rel=1e-12)
    assert props["energy_used"] == pytest.approx(props["cost"] + props["wasted_gain"], rel=1e-12)
    assert len(props["charge_profile"]) == len(json.loads(out.read_text())["features"][0]
                                               ["geometry"]["coordinates"])
    assert props["min_charge"] == min(props["charge_profile"])
    assert props["charging_loops"] == [] and props["refine"] is False


def test_the_zigzag_sample_plans_from_the_command_line(tmp_path):
    folder = SAMPLES / "zigzag-gain"
    args = ["plan", folder / "zigzag-gain.tif", "--legend", folder / "legend.yaml", "--pixel",
            "--start", "50,4", "--goal", "50,95", "-o", tmp_path / "z.geojson"]
    assert run(*args).exit_code == 4
    result = run(*args, "--battery", 500)
    assert result.exit_code == 0, result.output
    props = json.loads((tmp_path / "z.geojson").read_text())["features"][0]["properties"]
    assert props["method"] == "label-correcting" and props["charge_end"] <= 500


# -- batch jobs ---------------------------------------------------------------------------------


def test_batch_rows_each_with_its_own_battery(tmp_path):
    """`battery`, `charge` and `reserve` columns: each row plans with its own battery (or none),
    and writes the bytes `anisonav plan` writes with the same options; a row whose battery
    cannot reach its goal fails with exit 3 and the least charge, a battery with a cost raster
    or a reserve without a battery with exit 2, and the other rows run."""
    import csv

    folder = SAMPLES / "hillside-gain"
    raster, legend = folder / "hillside-gain.tif", folder / "legend.yaml"
    rows = [  # id, start, goal, battery, charge, reserve, cost_raster
        ("big", "62,4", "40,96", "3000", "50%", "", ""),
        ("small", "62,4", "40,96", "300", "50%", "20", ""),
        ("plain", "62,4", "40,96", "", "", "", ""),
        ("flat", "40,96", "62,4", "6000", "10%", "", ""),
        ("field", "40,96", "62,4", "6000", "", "", "cost.tif"),
        ("orphan", "62,4", "40,96", "", "", "5", ""),
    ]
    jobs = tmp_path / "jobs.csv"
    with open(jobs, "w", newline="") as fh:
        out = csv.writer(fh)
        out.writerow(["id", "raster", "legend", "start", "goal", "coords", "battery", "charge",
                      "reserve", "cost_raster"])
        for job_id, start, goal, *rest in rows:
            out.writerow([job_id, raster, legend, start, goal, "pixel", *rest])
    result = run("batch", jobs, "-o", tmp_path / "out", "--report", tmp_path / "report.csv")
    assert result.exit_code == 2, result.output
    report = {r["job"]: r for r in csv.DictReader(open(tmp_path / "report.csv"))}
    assert [report[r[0]]["exit_code"] for r in rows] == ["0", "0", "0", "3", "2", "2"]
    assert "the least initial charge that would is 4729.31" in report["flat"]["error"]
    assert "--cost-raster is not written with --battery" in report["field"]["error"]
    assert "give --battery CAPACITY too" in report["orphan"]["error"]
    for job_id, start, goal, battery, charge, reserve, _ in rows[:3]:
        extra = [("--battery", battery), ("--charge", charge), ("--reserve", reserve)]
        given = [v for flag, value in extra if value for v in (flag, value)]
        alone = tmp_path / f"{job_id}.geojson"
        planned = run(*hillside_args(*given, "-o", alone, start=start, goal=goal))
        assert planned.exit_code == 0, planned.output
        batched = (tmp_path / "out" / f"{job_id}.geojson").read_bytes()
        assert batched == alone.read_bytes(), job_id
        props = json.loads(batched)["features"][0]["properties"]
        assert ("charge_end" in props) == bool(battery)
    small = json.loads((tmp_path / "small.geojson").read_text())["features"][0]["properties"]
    assert small["charge_start"] == 150 and small["min_charge"] >= 20


# -- refined paths -------------------------------------------------------------------------------


def drive_polyline(planner, path, battery):
    """The oracle's drive of a refined polyline: each segment's cost priced alone by the segment
    rule (``segments.segment_cost``), then the battery's rules segment by segment, in order.
    ``(charges at the vertices, the first segment that would go below the reserve or None)``."""
    from anisonav.search.refine.segments import segment_cost

    refiner = planner.polyline_refiner()
    x, y = path.pixels[:, 0] - 0.5, path.pixels[:, 1] - 0.5
    charges, below = [battery.charge], None
    for i in range(len(x) - 1):
        left = charges[-1] - segment_cost(refiner.model, refiner.scratch, x[i], y[i], x[i + 1],
                                          y[i + 1])
        if below is None and left < battery.reserve:
            below = i
        charges.append(min(left, battery.capacity))
    return np.array(charges), below


def test_a_battery_too_large_to_matter_gives_the_plain_refined_plan():
    """Refined, a battery never full nor flat changes nothing: where the graph paths are the
    same cells, the refined polylines and costs are the plain plan's, and the charge at every
    vertex is the start's less the segments' costs priced one by one."""
    planner = Planner(sample("hillside-gain"))
    battery = Battery(1e6, "50%")
    same = 0
    for start, goal in queries("hillside-gain"):
        plain = planner.plan(start, [goal]).paths[0]
        path = planner.plan(start, [goal], battery=battery).paths[0]
        assert path.refined and path.cost <= path.graph_cost + 1e-9
        charges, below = drive_polyline(planner, path, battery)
        assert below is None
        np.testing.assert_allclose(path.battery.charge_profile, charges, rtol=0, atol=1e-9)
        assert len(path.battery.charge_profile) == len(path.xy)
        assert path.battery.charge_end == pytest.approx(5e5 - path.cost, abs=1e-9)
        if np.array_equal(path.cells, plain.cells):  # the same graph path (ties aside)
            same += 1
            np.testing.assert_array_equal(path.xy, plain.xy)
            assert path.cost == plain.cost
    assert same >= 5


def refined_case(capacity, reserve=0.0):
    planner = Planner(sample("hillside-gain"))
    start, goal = (25, 69), (40, 91)
    return planner, start, goal, planner.plan(start, [goal], battery=Battery(capacity,
                                                                              reserve=reserve))


def test_a_refined_path_that_would_cross_the_reserve_falls_back_to_the_graph_path():
    """A full battery of 400 whose graph path comes down to 10.7 on its way: refining that path
    shortcuts through a climb its polyline would drive from below the reserve (priced by the
    oracle, segment by segment), so the graph path is returned with a note; the same with a
    reserve the graph path just meets."""
    from anisonav.search.refine.polyline import refine_path

    planner, start, goal, result = refined_case(400.0)
    path = result.paths[0]
    low = path.battery.min_charge
    assert not path.refined and 0 < low < 20
    assert len(path.battery.charge_profile) == len(path.cells)
    polyline = refine_path(planner.polyline_refiner(), replace_battery(path))
    assert polyline.refined
    _, below = drive_polyline(planner, polyline, Battery(400.0))
    assert below is not None
    assert any(f"the refined path would go below the reserve 0 on its segment {below}" in n
               for n in result.notes)
    # A reserve the graph path just meets: the same graph path, the same fallback.
    reserve = low - 1e-6 * 400
    _, _, _, tight = refined_case(400.0, reserve)
    kept = tight.paths[0]
    np.testing.assert_array_equal(kept.cells, path.cells)
    assert not kept.refined and kept.battery.min_charge >= reserve
    assert any("the refined path would go below the reserve" in n for n in tight.notes)


def replace_battery(path):
    from dataclasses import replace

    return replace(path, battery=None)


def test_a_refined_path_that_would_arrive_with_less_charge_falls_back():
    """From a full battery of 100, (col 45, row 42) to (col 34, row 62) arrives full along the
    graph path; the refined polyline gains more in total, but where the battery is full, and
    arrives with less (the oracle's drive): the graph path is kept with a note."""
    from anisonav.search.refine.polyline import refine_path

    planner = Planner(sample("hillside-gain"))
    start, goal = (42, 45), (62, 34)
    battery = Battery(100.0)
    result = planner.plan(start, [goal], battery=battery)
    path = result.paths[0]
    assert not path.refined and path.battery.charge_end == pytest.approx(100.0)
    polyline = refine_path(planner.polyline_refiner(), replace_battery(path))
    charges, below = drive_polyline(planner, polyline, battery)
    assert below is None and charges[-1] < 100.0 - 1e-6
    assert polyline.cost < path.cost  # cheaper, yet less charge on arrival
    assert any(f"the refined path would arrive with {charges[-1]:.6g}" in n for n in result.notes)


# -- the overlay ---------------------------------------------------------------------------------


def test_the_overlay_colours_a_battery_path_by_its_charge():
    """Painted alone (no legend box), each segment's midpoint pixel is a ramp colour between
    those of the charges at its ends (or a blend of two where pieces meet), so where the charge rises along the path the colours
    climb the ramp (its blue channel rises from empty to full); the plain path keeps its one
    colour."""
    from anisonav.render.charge import LEVELS, charge_colour
    from anisonav.render.overlay import build_scene, map_geometry
    from anisonav.render.scene import PATH_COLOURS, paint

    ramp = [charge_colour(level / (LEVELS - 1)) for level in range(LEVELS)]
    assert all(a[2] < b[2] for a, b in zip(ramp, ramp[1:]))
    field = sample("hillside-gain")
    planner = Planner(field, refine=False)
    start, goal = (4, 62), (96, 40)
    path = planner.plan(start, [goal], battery=Battery(1000, "10%")).paths[0]
    profile = path.battery.charge_profile / 1000
    from rasterio import open as open_raster

    from anisonav.model.legend import load_legend

    with open_raster(SAMPLES / "hillside-gain" / "hillside-gain.tif") as src:
        labels, transform = src.read(1), src.transform
    legend = load_legend(SAMPLES / "hillside-gain" / "legend.yaml")
    geo = map_geometry(labels.shape, transform, 800)
    canvas, _ = paint(build_scene(labels, legend, [path], transform=transform), geo)
    x, y = geo.to_pixels(path.pixels)
    blues, checked = [], 0
    for i in range(len(x) - 1):
        mx, my = (x[i] + x[i + 1]) / 2, (y[i] + y[i + 1]) / 2
        rgb = tuple(int(v) for v in canvas[int(my), int(mx)])
        low, high = sorted((profile[i], profile[i + 1]))
        first = int(np.floor(low * (LEVELS - 1) + 0.5))
        last = int(np.floor(high * (LEVELS - 1) + 0.5))
        # a ramp colour of that stretch, or where two pieces meet a blend of two of them
        assert ramp[first][2] - 1 <= rgb[2] <= ramp[last][2] + 1, (i, rgb, low, high)
        assert min(abs(np.subtract(rgb, c)).max() for c in ramp[first:last + 2]) <= 16, rgb
        blues.append(rgb[2])
        checked += 1
    rising = np.diff(profile) >= 0
    for i in range(len(blues) - 1):
        if rising[i] and rising[i + 1]:
            assert blues[i + 1] >= blues[i], i
    assert checked > 50 and blues[-1] > blues[0] + 100
    plain = planner.plan(start, [goal]).paths[0]
    canvas, _ = paint(build_scene(labels, legend, [plain], transform=transform), geo)
    x, y = geo.to_pixels(plain.pixels)
    from anisonav.render.draw import hex_rgb

    assert tuple(canvas[int((y[3] + y[4]) / 2), int((x[3] + x[4]) / 2)]) == hex_rgb(PATH_COLOURS[0])


def test_a_battery_overlay_is_the_same_bytes_every_time(tmp_path):
    args = hillside_args("--battery", 300, "--charge", "10%", start="62,4", goal="40,96")
    pictures = []
    for name in ("a.png", "b.png"):
        result = run(*args, "--png", tmp_path / name, "--png-size", 400, "-o", tmp_path / "p.json")
        assert result.exit_code == 0, result.output
        pictures.append((tmp_path / name).read_bytes())
    assert pictures[0] == pictures[1]
    plain = run(*hillside_args("--png", tmp_path / "c.png", "--png-size", 400, "-o",
                               tmp_path / "q.json", start="62,4", goal="40,96"))
    assert plain.exit_code == 0 and (tmp_path / "c.png").read_bytes() != pictures[0]


def test_the_pictures_of_the_docs_are_current():
    """docs/battery/*.png are what docs/battery/pictures.py draws now (`make battery-pictures`)."""
    import importlib.util

    import imageio.v3 as iio
    from conftest import ROOT

    spec = importlib.util.spec_from_file_location("pictures", ROOT / "docs/battery/pictures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    drawn = module.pictures()
    assert sorted(drawn) == sorted(p.name for p in (ROOT / "docs/battery").glob("*.png"))
    for name, rgb in drawn.items():
        committed = np.asarray(iio.imread(ROOT / "docs/battery" / name))[..., :3]
        assert np.array_equal(committed, rgb), f"docs/battery/{name}: run make battery-pictures"
