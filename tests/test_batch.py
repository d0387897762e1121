"""`anisonav batch` and `anisonav.batch()`: job files (CSV, JSON Lines, YAML), the glob form,
byte-identical outputs to `anisonav plan`, failures of single jobs, the process pool, Dask,
resume, interrupts and killed workers, the report and the progress bar."""
from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import rasterio
from click.testing import CliRunner
from conftest import default_signals
from conftest import write_raster as shared_write_raster
from legends import EXAMPLE_LEGEND
from rasterio.transform import from_origin

import anisonav
from anisonav.batch import runner
from anisonav.batch.jobs import COLUMNS, load_jobs
from anisonav.batch.report import FIELDS, JobRecord, batch_exit_code
from anisonav.cli.main import cli
from anisonav.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "sample_maps"
ANISONAV = Path(sys.executable).parent / "anisonav"

LEGEND = EXAMPLE_LEGEND


def write_raster(path, labels, nodata=255):
    """A uint8 label raster on 10 m UTM pixels (the shared helper with this file's nodata)."""
    return shared_write_raster(path, np.asarray(labels, dtype=np.uint8), nodata=nodata)


def labels(seed=0):
    """40 × 50 cells: road, an orchard block, a lake with an unreachable road pocket."""
    a = np.ones((40, 50), dtype=np.uint8)
    a[10:20, 10 + seed:30 + seed] = 2
    a[25:35, 30:45] = 3
    a[29:32, 36:39] = 1  # inside the lake: unreachable
    a[0:3, 45:50] = 255
    return a


@pytest.fixture()
def world(tmp_path):
    (tmp_path / "maps").mkdir()
    legend = tmp_path / "legend.yaml"
    legend.write_text(LEGEND)
    a = write_raster(tmp_path / "maps" / "a.tif", labels(0))
    b = write_raster(tmp_path / "maps" / "b.tif", labels(5))
    return {"dir": tmp_path, "legend": str(legend), "a": a, "b": b}


def run(*args, **kwargs):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False, **kwargs)


def plan_outputs(tmp_path, raster, legend, start, goals, *options, png=False):
    """The bytes `anisonav plan` writes for one query."""
    out = tmp_path / f"ref-{len(list(tmp_path.glob('ref-*')))}.geojson"
    args = ["plan", raster, "--legend", legend, "--start", start]
    for goal in goals:
        args += ["--goal", goal]
    args += list(options) + ["-o", out]
    if png:
        args += ["--png", out.with_suffix(".png")]
    result = run(*args)
    assert result.exit_code == 0, result.stderr
    return out.read_bytes(), (out.with_suffix(".png").read_bytes() if png else None)


def write_csv(path, rows, columns=None):
    columns = columns or list(dict.fromkeys(k for row in rows for k in row))
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow(row)
    return str(path)


def report_rows(path):
    """``{job: its first row}`` of a CSV report (rows are per goal; :func:`goal_rows`)."""
    out = {}
    for row in goal_rows(path):
        out.setdefault(row["job"], row)
    return out


def goal_rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def lonlat(x, y):
    from anisonav.io.coords import map_to_lonlat

    lon, lat = map_to_lonlat("EPSG:32632", [x], [y])
    return f"{lon[0]:.7f},{lat[0]:.7f}"


def good_rows(world):
    """Five queries over two maps: pixel, map and lon/lat points, several goals, options."""
    return [
        {"id": "p1", "raster": "maps/a.tif", "start": "2,2", "goal": "48,38", "coords": "pixel",
         "png": "p1.png"},
        {"id": "p2", "raster": "maps/a.tif", "start": "2,2", "goals": "40,5;5,37",
         "coords": "pixel", "neighbourhood": "16", "precision": "3"},
        {"id": "m1", "raster": "maps/b.tif", "start": "500025,4999975", "goal": "500475,4999615",
         "edge_cost": "origin", "projected": "true"},
        {"id": "l1", "raster": "maps/b.tif", "start": lonlat(500025, 4999975),
         "goal": lonlat(500255, 4999905),
         "coords": "lonlat", "gains": "clamp", "indent": "2"},
        {"id": "p3", "raster": "maps/b.tif", "start": "2,2", "goal": "20,20", "coords": "pixel",
         "geojson": "sub/dir/p3.json"},
    ]


def reference(world, row):
    """`anisonav plan`'s GeoJSON (and PNG) for a row of good_rows."""
    options = {"pixel": ["--pixel"], "lonlat": ["--lonlat"]}.get(row.get("coords"), [])
    for key, flag in (("neighbourhood", "--neighbourhood"), ("edge_cost", "--edge-cost"),
                      ("gains", "--gains"), ("precision", "--precision"), ("indent", "--indent")):
        if key in row:
            options += [flag, row[key]]
    if row.get("projected") == "true":
        options.append("--projected")
    goals = row["goals"].split(";") if "goals" in row else [row["goal"]]
    return plan_outputs(world["dir"], str(world["dir"] / row["raster"]), world["legend"],
                        row["start"], goals, *options, png="png" in row)


def assert_same_as_plan(world, rows, out):
    for row in rows:
        geojson, png = reference(world, row)
        name = row.get("geojson", f"{row['id']}.geojson")
        assert (out / name).read_bytes() == geojson, row["id"]
        if png is not None:
            assert (out / row["png"]).read_bytes() == png, row["id"]


# -- job files and byte-identical outputs -------------------------------------------------------

@pytest.mark.slow
def test_csv_job_file_gives_plans_bytes(world):
    rows = good_rows(world)
    jobs = write_csv(world["dir"] / "jobs.csv", rows)
    out = world["dir"] / "out"
    r = run("batch", jobs, "--legend", world["legend"], "-o", out)
    assert r.exit_code == 0, r.stderr
    # not a terminal: no progress, no chatter, only the one summary line
    assert r.stderr.startswith(f"anisonav: {len(rows)} jobs: {len(rows)} ok")
    assert len(r.stderr.splitlines()) == 1
    assert_same_as_plan(world, rows, out)
    report = report_rows(out / "batch-report.csv")
    assert list(report) == [row["id"] for row in rows]  # job order
    every = goal_rows(out / "batch-report.csv")
    for row in rows:
        rec = report[row["id"]]
        assert rec["status"] == "ok" and rec["exit_code"] == "0" and rec["error"] == ""
        doc = json.loads((out / row.get("geojson", f"{row['id']}.geojson")).read_text())
        mine = [x for x in every if x["job"] == row["id"]]  # one row per goal, in goal order
        assert [int(x["goal_index"]) for x in mine] == list(range(len(doc["features"])))
        assert [float(x["cost"]) for x in mine] == [f["properties"]["cost"]
                                                   for f in doc["features"]]
        assert [float(x["length"]) for x in mine] == [f["properties"]["length"]
                                                     for f in doc["features"]]
        assert [float(x["ground_length"]) for x in mine] == [
            f["properties"]["ground_length"] for f in doc["features"]]
        assert rec["method"] in ("astar", "dijkstra", "label-correcting")
        assert float(rec["time"]) >= 0
    with open(out / "batch-report.csv", newline="") as fh:
        assert next(csv.reader(fh)) == list(FIELDS)


def test_jsonl_and_yaml_job_files(world):
    d = world["dir"]
    lines = [
        {"id": "j1", "raster": "maps/a.tif", "start": [2, 2], "goal": [48, 38],
         "coords": "pixel", "png": "j1.png"},
        {"id": "j2", "raster": "maps/a.tif", "start": "2,2", "goals": [[40, 5], "5,37"],
         "coords": "pixel", "neighbourhood": 16, "precision": 3},
        {"id": "j3", "raster": "maps/b.tif", "start_x": 500025, "start_y": 4999975,
         "goal_x": 500475.0, "goal_y": 4999615, "edge_cost": "origin", "projected": True},
    ]
    (d / "jobs.jsonl").write_text("# a comment\n" + "\n".join(json.dumps(x) for x in lines)
                                  + "\n\n")
    result = anisonav.batch(str(d / "jobs.jsonl"), legend=world["legend"], out_dir=d / "out")
    assert result.exit_code == 0, [r.error for r in result.failed]
    as_rows = [
        {"id": "j1", "raster": "maps/a.tif", "start": "2,2", "goal": "48,38", "coords": "pixel",
         "png": "j1.png"},
        {"id": "j2", "raster": "maps/a.tif", "start": "2,2", "goals": "40,5;5,37",
         "coords": "pixel", "neighbourhood": "16", "precision": "3"},
        {"id": "j3", "raster": "maps/b.tif", "start": "500025,4999975",
         "goal": "500475.0,4999615", "edge_cost": "origin", "projected": "true"},
    ]
    assert_same_as_plan(world, as_rows, d / "out")

    import yaml

    (d / "jobs.yaml").write_text(yaml.safe_dump({"jobs": lines}))
    result = anisonav.batch(str(d / "jobs.yaml"), legend=world["legend"], out_dir=d / "out2")
    assert result.exit_code == 0
    for name in ("j1.geojson", "j1.png", "j2.geojson", "j3.geojson"):
        assert (d / "out2" / name).read_bytes() == (d / "out" / name).read_bytes()


def test_glob_of_rasters_with_a_shared_query_file(world):
    d = world["dir"]
    queries = write_csv(d / "queries.csv", [
        {"id": "north", "start": "2,2", "goal": "48,5"},
        {"start": "2,38", "goal": "20,20"},  # no id: its number
    ])
    out = d / "out"
    r = run("batch", d / "maps" / "*.tif", "--queries", queries, "--legend", world["legend"],
            "--pixel", "-o", out, "--report", out / "report.jsonl")
    assert r.exit_code == 0, r.stderr
    lines = [json.loads(x) for x in (out / "report.jsonl").read_text().splitlines()]
    assert [x["job"] for x in lines] == ["a-north", "a-2", "b-north", "b-2"]
    assert all(x["status"] == "ok" and isinstance(x["cost"], float) for x in lines)
    assert set(lines[0]) == set(FIELDS)
    # map and query columns: the parts of the id, whatever characters the query id holds
    assert [(x["map"], x["query"]) for x in lines] == [("a", "north"), ("a", "2"),
                                                       ("b", "north"), ("b", "2")]
    for raster in ("a", "b"):
        for qid, (start, goal) in (("north", ("2,2", "48,5")), ("2", ("2,38", "20,20"))):
            geojson, _ = plan_outputs(d, world[raster], world["legend"], start, [goal],
                                      "--pixel")
            assert (out / f"{raster}-{qid}.geojson").read_bytes() == geojson

    # The sample maps' own queries.yaml (pixel [col, row] lists, names, notes) works as it is.
    hill = SAMPLES / "hillside"
    r = run("batch", hill / "hillside.tif", "-Q", hill / "queries.yaml", "-l",
            hill / "legend.yaml", "--pixel", "-o", d / "hill")
    assert r.exit_code == 0, r.stderr
    assert (d / "hill" / "hillside-demo.geojson").exists()

    r = run("batch", d / "nothing" / "*.tif", "--queries", queries, "-l", world["legend"])
    assert r.exit_code == 2 and "no raster matches" in r.stderr


def test_rows_as_dicts_and_a_callable_package(world, monkeypatch):
    monkeypatch.chdir(world["dir"])
    result = anisonav.batch([{"raster": "maps/a.tif", "legend": "legend.yaml", "start": "2,2",
                              "goal": "10,10", "coords": "pixel"}], out_dir="o")
    assert result.exit_code == 0 and result.ok[0].job == "a-1"
    assert (world["dir"] / "o" / "a-1.geojson").exists()
    assert anisonav.batch is sys.modules["anisonav.batch"] and callable(anisonav.batch)
    assert "batch" in anisonav.__all__


# -- one bad job fails alone ----------------------------------------------------------------

@pytest.mark.slow
def test_failing_jobs_among_good_ones(world):
    d = world["dir"]
    (d / "broken.tif").write_text("not a raster")
    (d / "bad.yaml").write_text("units:\n  - value: 1\n    name: x\n    anisotropy: weak\n"
                                "    eigenvalues: [1, -1]\n    azimuth: 0\n")
    rows = good_rows(world)[:2] + [
        {"id": "no-file", "raster": "maps/missing.tif", "start": "2,2", "goal": "9,9",
         "coords": "pixel"},
        {"id": "broken", "raster": "broken.tif", "start": "2,2", "goal": "9,9",
         "coords": "pixel"},
        {"id": "bad-legend", "raster": "maps/a.tif", "legend": "bad.yaml", "start": "2,2",
         "goal": "9,9", "coords": "pixel"},
        {"id": "outside", "raster": "maps/a.tif", "start": "2,2", "goal": "99,9",
         "coords": "pixel"},
        {"id": "in-lake", "raster": "maps/a.tif", "start": "2,2", "goal": "32,27",
         "coords": "pixel"},
        {"id": "unreachable", "raster": "maps/a.tif", "start": "2,2", "goal": "37,30",
         "coords": "pixel"},
        {"id": "loop", "raster": str(SAMPLES / "zigzag" / "zigzag.tif"),
         "legend": str(SAMPLES / "zigzag" / "legend.yaml"), "start": "10,90", "goal": "90,10",
         "coords": "pixel", "png": "loop.png"},
        {"id": "bad-option", "raster": "maps/a.tif", "start": "2,2", "goal": "9,9",
         "coords": "pixel", "neighbourhood": "33"},
    ]
    jobs = write_csv(d / "jobs.csv", rows)
    out = d / "out"
    r = run("batch", jobs, "-l", world["legend"], "-o", out)
    assert r.exit_code == 2, r.stderr  # bad input outranks 4 and 3
    assert "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith("Error: 8 of 10 jobs failed")
    report = report_rows(out / "batch-report.csv")
    expected = {"p1": 0, "p2": 0, "no-file": 2, "broken": 2, "bad-legend": 2, "outside": 2,
                "in-lake": 2, "unreachable": 3, "loop": 4, "bad-option": 2}
    assert {k: int(v["exit_code"]) for k, v in report.items()} == expected
    assert report["no-file"]["error"].endswith("missing.tif: no such file")
    assert "not a raster" in report["broken"]["error"]
    assert "bad.yaml:" in report["bad-legend"]["error"] and "\n" not in report["bad-legend"]["error"]
    assert "outside the raster" in report["outside"]["error"]
    assert "impassable unit 'lake'" in report["in-lake"]["error"]
    assert "no path" in report["unreachable"]["error"]
    assert "negative cost" in report["loop"]["error"] and "--gains clamp" in report["loop"]["error"]
    assert "neighbourhood '33'" in report["bad-option"]["error"]
    for job, row in report.items():
        assert row["status"] == ("ok" if expected[job] == 0 else "failed")
        assert (out / f"{job}.geojson").exists() == (expected[job] == 0)
        assert f"job {job} failed (exit {expected[job]})" in r.stderr or expected[job] == 0
    assert (out / "loop.png").exists()  # as `anisonav plan --png`: the overlay shows the loop
    assert_same_as_plan(world, rows[:2], out)
    assert not [p for p in out.rglob("*") if ".tmp" in p.name]

    # Without bad input, the most important remaining code: 4 over 3, and 3 alone.
    jobs = write_csv(d / "jobs2.csv", [rows[0], rows[7], rows[8]])
    assert run("batch", jobs, "-l", world["legend"], "-o", d / "o2").exit_code == 4
    jobs = write_csv(d / "jobs3.csv", [rows[0], rows[7]])
    assert run("batch", jobs, "-l", world["legend"], "-o", d / "o3").exit_code == 3


def test_exit_code_priority():
    def rec(code):
        return JobRecord(job=str(code), status="ok" if code == 0 else "failed", exit_code=code)

    assert batch_exit_code([rec(0), rec(0)]) == 0
    assert batch_exit_code([rec(1), rec(3), rec(4), rec(0)]) == 4
    assert batch_exit_code([rec(1), rec(3), rec(2)]) == 2
    assert batch_exit_code([rec(1), rec(3)]) == 3
    assert batch_exit_code([rec(1), rec(0)]) == 1


def test_problems_with_the_batch_itself_stop_it_before_any_work(world):
    d = world["dir"]
    bad_column = d / "typo.csv"
    bad_column.write_text("raster,start,goal,neighborhod\nmaps/a.tif,\"1,1\",\"2,2\",8\n")
    r = run("batch", bad_column, "-l", world["legend"], "-o", d / "out")
    assert r.exit_code == 2 and "unknown column(s) 'neighborhod'" in r.stderr
    assert not (d / "out").exists()
    dup = write_csv(d / "dup.csv", [{"id": "x", "raster": "maps/a.tif", "start": "1,1",
                                     "goal": "2,2"}] * 2)
    r = run("batch", dup, "-l", world["legend"], "-o", d / "out")
    assert r.exit_code == 2 and "unique" in r.stderr
    same_out = write_csv(d / "same.csv", [
        {"id": "x", "raster": "maps/a.tif", "start": "1,1", "goal": "2,2", "geojson": "o.json"},
        {"id": "y", "raster": "maps/a.tif", "start": "1,1", "goal": "3,3", "geojson": "o.json"}])
    r = run("batch", same_out, "-l", world["legend"], "-o", d / "out")
    assert r.exit_code == 2 and "job 'y' geojson" in r.stderr and "job 'x' geojson" in r.stderr
    assert "are the same file" in r.stderr
    r = run("batch", d / "none.csv", "-o", d / "out")
    assert r.exit_code == 2 and "cannot read the job file" in r.stderr
    r = run("batch", dup, "--scheduler", "local", "--jobs", "-1")
    assert r.exit_code == 2
    assert set(COLUMNS) >= {"raster", "legend", "start", "goal", "goals", "coords",
                            "neighbourhood", "edge_cost", "gains", "geojson", "png", "id"}


def test_rows_with_problems_fail_alone(world):
    d = world["dir"]
    (d / "jobs.jsonl").write_text(
        '{"id": "ok", "raster": "maps/a.tif", "start": "2,2", "goal": "9,9", "coords": "pixel"}\n'
        '{"id": "nostart", "raster": "maps/a.tif", "goal": "9,9"}\n'
        '{this is not json}\n'
        '{"id": "typo", "raster": "maps/a.tif", "start": "2,2", "goal": "9,9", "gain": "x"}\n'
        '{"id": "nogoal", "raster": "maps/a.tif", "start": "2,2", "coords": "pixel"}\n'
        '{"id": "mode", "raster": "maps/a.tif", "start": "2,2", "goal": "9,9", "coords": "px"}\n')
    result = anisonav.batch(str(d / "jobs.jsonl"), legend=world["legend"], out_dir=d / "out")
    codes = {r.job: (r.exit_code, r.error) for r in result.records}
    assert codes["ok"][0] == 0
    assert codes["nostart"] == (2, f"{d / 'jobs.jsonl'}:2: no start (a start column, "
                                   "start_x/start_y, a starts file or a start_raster, "
                                   "or --starts / --start-raster)")
    assert codes["job-3"][0] == 2 and "not a JSON object" in codes["job-3"][1]
    assert "unknown key(s) 'gain'" in codes["typo"][1]
    assert "no goal" in codes["nogoal"][1] and "coords 'px'" in codes["mode"][1]
    assert result.exit_code == 2


# -- sharing: a field per raster, a search per start -----------------------------------------

def count_calls(monkeypatch):
    from anisonav.search import api

    calls = {"plan": [], "build": 0}
    plan, init = api.Planner.plan, api.Planner.__init__

    def counting_plan(self, start, goals):
        calls["plan"].append((start, list(goals)))
        return plan(self, start, goals)

    def counting_init(self, *a, **k):
        calls["build"] += 1
        init(self, *a, **k)

    monkeypatch.setattr(api.Planner, "plan", counting_plan)
    monkeypatch.setattr(api.Planner, "__init__", counting_init)
    return calls


def test_one_planner_per_group_and_shared_searches(world, monkeypatch, tmp_path):
    hair = SAMPLES / "zigzag-hairpins"
    # zigzag-hairpins needs the label-correcting search, which covers the whole map whatever
    # the goals: jobs from one start share one search, with plan's bytes for each.
    rows = [{"id": f"h{i}", "raster": str(hair / "zigzag-hairpins.tif"),
             "legend": str(hair / "legend.yaml"), "start": "10,90", "goal": g, "coords": "pixel"}
            for i, g in enumerate(["90,10", "50,50", "10,10", "90,90"])]
    jobs = write_csv(tmp_path / "jobs.csv", rows)
    calls = count_calls(monkeypatch)
    result = anisonav.batch(jobs, out_dir=tmp_path / "out")
    assert result.exit_code == 0 and calls["build"] == 1
    assert len(calls["plan"]) == 1 and len(calls["plan"][0][1]) == 4
    assert all(r.method == "label-correcting" for r in result.records)
    monkeypatch.undo()
    for row in rows:
        geojson, _ = plan_outputs(tmp_path, row["raster"], row["legend"], row["start"],
                                  [row["goal"]], "--pixel")
        assert (tmp_path / "out" / f"{row['id']}.geojson").read_bytes() == geojson

    # On an A* map ('auto'), only jobs with the same goals share a search (A*'s heuristic aims
    # at the goals: other goals could break ties differently); 'always' merges them all.
    rows = [{"id": f"a{i}", "raster": "maps/a.tif", "start": "2,2", "goal": g,
             "coords": "pixel", **extra}
            for i, (g, extra) in enumerate([("48,38", {}), ("40,5", {}),
                                            ("48,38", {"projected": "true"}),
                                            ("48,38", {"neighbourhood": "8"})])]
    rows.append({"id": "other-map", "raster": "maps/b.tif", "start": "2,2", "goal": "9,9",
                 "coords": "pixel"})
    jobs = write_csv(world["dir"] / "jobs.csv", rows)
    calls = count_calls(monkeypatch)
    result = anisonav.batch(jobs, legend=world["legend"], out_dir=world["dir"] / "o1")
    assert result.exit_code == 0
    assert calls["build"] == 3  # (a, 32), (a, 8), (b, 32)
    searches = [goals for _, goals in calls["plan"] if goals != [(2, 2)]]  # not the probes
    assert sorted(len(g) for g in searches) == [1, 1, 1, 1]  # a0+a2 share one
    assert result.records[0].method == "astar"
    calls["plan"].clear()
    anisonav.batch(jobs, legend=world["legend"], out_dir=world["dir"] / "o2", share="always")
    assert sorted(len(g) for _, g in calls["plan"]) == [1, 1, 2]
    calls["plan"].clear()
    anisonav.batch(jobs, legend=world["legend"], out_dir=world["dir"] / "o3", share="never")
    assert len(calls["plan"]) == 5
    monkeypatch.undo()
    for out in ("o1", "o3"):
        for row in rows[:2]:
            geojson, _ = plan_outputs(world["dir"], world["a"], world["legend"], "2,2",
                                      [row["goal"]], "--pixel")
            assert (world["dir"] / out / f"{row['id']}.geojson").read_bytes() == geojson


def test_dijkstra_without_heuristic_shares_searches(world, monkeypatch):
    # A geographic raster has no single ground metric, hence no margin heuristic: without the
    # coarse bounds (heuristic 'margin') Dijkstra settles cells in an order the goals do not
    # change, so one search serves several jobs' goals.
    d = world["dir"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with rasterio.open(d / "geo.tif", "w", driver="GTiff", height=40, width=50, count=1,
                           dtype="uint8", crs="EPSG:4326", nodata=255,
                           transform=from_origin(9.0, 45.0, 1e-4, 1e-4)) as dst:
            dst.write(labels(0), 1)
    legend = d / "positive.yaml"  # no gains: Dijkstra, not the label-correcting search
    legend.write_text(LEGEND.replace("[5, -3]", "[5, 1]"))
    rows = [{"id": f"g{i}", "raster": "geo.tif", "start": "2,2", "goal": g, "coords": "pixel"}
            for i, g in enumerate(["48,38", "40,5", "5,37", "20,20"])]
    jobs = write_csv(d / "geo.csv", rows)
    calls = count_calls(monkeypatch)
    result = anisonav.batch(jobs, legend=str(legend), out_dir=d / "out", heuristic="margin")
    assert result.exit_code == 0 and {r.method for r in result.records} == {"dijkstra"}
    searches = [goals for _, goals in calls["plan"] if goals != [(2, 2)]]
    assert [len(g) for g in searches] == [4]
    monkeypatch.undo()
    for row in rows:
        geojson, _ = plan_outputs(d, str(d / "geo.tif"), str(legend), "2,2", [row["goal"]],
                                  "--pixel", "--heuristic", "margin")
        assert (d / "out" / f"{row['id']}.geojson").read_bytes() == geojson


# -- processes and Dask ------------------------------------------------------------------------

def many_rows(n=12):
    goals = ["48,38", "40,5", "5,37", "20,20", "30,2", "10,30"]
    return [{"id": f"q{i:02d}", "raster": f"maps/{'ab'[i % 2]}.tif", "start": "2,2",
             "goal": goals[i % len(goals)], "coords": "pixel", "png": f"q{i:02d}.png" if i < 2 else ""}
            for i in range(n)]


def serial_reference(world, jobs):
    out = world["dir"] / "serial"
    if not out.exists():
        assert anisonav.batch(jobs, legend=world["legend"], out_dir=out).exit_code == 0
    return out


def assert_same_dirs(a, b, names):
    for name in names:
        assert (Path(a) / name).read_bytes() == (Path(b) / name).read_bytes(), name


def output_names(rows):
    return [f"{r['id']}.geojson" for r in rows] + [r["png"] for r in rows if r.get("png")]


@pytest.mark.slow
def test_process_pool(world):
    rows = many_rows()
    jobs = write_csv(world["dir"] / "jobs.csv", rows)
    ref = serial_reference(world, jobs)
    out = world["dir"] / "pool"
    r = run("batch", jobs, "-l", world["legend"], "-o", out, "-j", "2")
    assert r.exit_code == 0, r.stderr
    assert_same_dirs(ref, out, output_names(rows))
    report = report_rows(out / "batch-report.csv")
    assert list(report) == [row["id"] for row in rows] and all(
        v["status"] == "ok" for v in report.values())


def test_workers_prepare_each_group_once(world):
    # The pool sends a worker more units of the group it prepared before any other group.
    groups = runner._units([runner.Job(id=f"{g}{i}", raster=g, legend="l", start=str(i))
                            for g in "ab" for i in range(3)])
    queue = runner._UnitQueue(groups)
    first = queue.next_for(None)
    second = queue.next_for(None)  # another worker: the group nobody works on
    assert first.key[0] == "a" and second.key[0] == "b"
    assert queue.next_for(first.key).key[0] == "a" and queue.next_for(second.key).key[0] == "b"


@pytest.mark.slow
def test_dask_threaded_local_cluster(world):
    distributed = pytest.importorskip("distributed")
    rows = many_rows()
    jobs = write_csv(world["dir"] / "jobs.csv", rows)
    ref = serial_reference(world, jobs)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            result = anisonav.batch(jobs, legend=world["legend"], out_dir=world["dir"] / "dask",
                                    scheduler=client)
    assert result.exit_code == 0, [r.error for r in result.failed]
    assert_same_dirs(ref, world["dir"] / "dask", output_names(rows))


@pytest.mark.slow
def test_dask_scheduler_local(world):
    pytest.importorskip("distributed")
    rows = many_rows(6) + [{"id": "bad", "raster": "maps/none.tif", "start": "2,2",
                            "goal": "9,9", "coords": "pixel"}]
    jobs = write_csv(world["dir"] / "jobs.csv", rows)
    out = world["dir"] / "dask"
    r = run("batch", jobs, "-l", world["legend"], "-o", out, "--scheduler", "local", "-j", "1")
    assert r.exit_code == 2, r.stderr
    report = report_rows(out / "batch-report.csv")
    assert [v["status"] for v in report.values()] == ["ok"] * 6 + ["failed"]
    ref = world["dir"] / "ref"
    assert anisonav.batch(jobs, legend=world["legend"], out_dir=ref).exit_code == 2
    assert_same_dirs(ref, out, output_names(rows[:6]))


# -- resume, interrupts, killed workers -------------------------------------------------------

@pytest.mark.slow
def test_resume_skips_complete_jobs_only(world):
    rows = many_rows(6) + [{"id": "bad", "raster": "maps/a.tif", "start": "2,2",
                            "goal": "37,30", "coords": "pixel"}]
    jobs = write_csv(world["dir"] / "jobs.csv", rows)
    out = world["dir"] / "out"
    first = anisonav.batch(jobs, legend=world["legend"], out_dir=out)
    assert first.exit_code == 3
    stamps = {p.name: p.stat().st_mtime_ns for p in out.glob("q*")}

    again = anisonav.batch(jobs, legend=world["legend"], out_dir=out, resume=True)
    assert [r.status for r in again.records] == ["skipped"] * 6 + ["failed"]
    assert again.exit_code == 3
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("q*")} == stamps
    assert [r.cost for r in again.records[:6]] == [r.cost for r in first.records[:6]]
    report = report_rows(out / "batch-report.csv")
    assert [v["status"] for v in report.values()] == ["skipped"] * 6 + ["failed"]

    # An incomplete (or altered) output, or a job whose options changed, is done again.
    (out / "q03.geojson").write_text('{"type": "FeatureCollection", "feat')
    (out / "q01.png").write_bytes(b"")
    rows[4]["neighbourhood"] = "8"
    jobs = write_csv(world["dir"] / "jobs.csv", rows)
    again = anisonav.batch(jobs, legend=world["legend"], out_dir=out, resume=True)
    status = {r.job: r.status for r in again.records}
    assert status == {"q00": "skipped", "q01": "ok", "q02": "skipped", "q03": "ok",
                      "q04": "ok", "q05": "skipped", "bad": "failed"}
    json.loads((out / "q03.geojson").read_text())
    assert (out / "q01.png").stat().st_size > 0
    # A changed raster is done again too.
    time.sleep(0.01)
    write_raster(world["b"], labels(6))
    again = anisonav.batch(jobs, legend=world["legend"], out_dir=out, resume=True)
    status = {r.job: r.status for r in again.records}
    assert [status[f"q{i:02d}"] for i in range(6)] == ["skipped", "ok"] * 3


def test_interrupt_keeps_finished_jobs(world):
    rows = many_rows(8)
    jobs = write_csv(world["dir"] / "jobs.csv", rows)
    out = world["dir"] / "out"
    seen = []

    def stop_after_three(record):
        seen.append(record.job)
        if len(seen) == 3:
            raise KeyboardInterrupt

    with pytest.raises(anisonav.batch.BatchInterrupted) as info:
        anisonav.batch(jobs, legend=world["legend"], out_dir=out, on_record=stop_after_three)
    done = info.value.result
    assert done.interrupted and [r.job for r in done.records] == sorted(seen)
    assert list(report_rows(out / "batch-report.csv")) == sorted(seen)  # in job order
    assert not [p for p in out.iterdir() if ".tmp" in p.name]
    again = anisonav.batch(jobs, legend=world["legend"], out_dir=out, resume=True)
    assert {r.job for r in again.records if r.status == "skipped"} == set(seen)
    assert sum(r.status == "ok" for r in again.records) == 5


def slow_world(world, n):
    """n jobs of a few tenths of a second each (a 400 × 400 map, 48 neighbours)."""
    big = np.kron(labels(0), np.ones((10, 10), dtype=np.uint8))[:400, :400]
    raster = write_raster(world["dir"] / "maps" / "big.tif", big)
    goals = [f"{390 - (i % 7) * 5},{5 + (i // 7) * 5}" for i in range(n)]
    rows = [{"id": f"s{i:02d}", "raster": raster, "start": f"{2 + i % 3},395", "goal": g,
             "coords": "pixel", "neighbourhood": "48"} for i, g in enumerate(goals)]
    return write_csv(world["dir"] / "slow.csv", rows), rows


def wait_for_lines(path, n, proc, timeout=120):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and len(path.read_text().splitlines()) > n:  # header + n jobs
            return
        if proc.poll() is not None:
            pytest.fail(f"the batch ended early: {proc.communicate()}")
        time.sleep(0.05)
    pytest.fail("no progress")


@pytest.mark.parametrize("sig, workers, group", [
    (signal.SIGINT, "1", False),   # in this process
    (signal.SIGTERM, "2", False),  # `kill PID`: the workers finish their search
    (signal.SIGINT, "2", True),    # Ctrl-C in a terminal: the whole process group gets it
])
@pytest.mark.slow
def test_signal_loses_no_finished_result(world, sig, workers, group):
    jobs, rows = slow_world(world, 30)
    out = world["dir"] / "out"
    proc = subprocess.Popen(default_signals([ANISONAV, "batch", jobs, "-l", world["legend"], "-o",
                                             str(out), "-j", workers]),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True,
                            env=dict(os.environ, ANISONAV_BATCH_SPAWN_AFTER="0"))
    report = out / "batch-report.csv"
    try:
        wait_for_lines(report, 3, proc)
        if group:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:  # a failure leaves no batch (nor its workers) running
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 128 + sig, err
    assert "interrupted" in err and "--resume" in err and "Traceback" not in err
    done = report_rows(report)
    assert 3 <= len(done) < len(rows)
    for job, row in done.items():
        assert row["status"] == "ok"
        json.loads((out / f"{job}.geojson").read_text())  # complete
    assert not [p for p in out.iterdir() if ".tmp" in p.name]
    again = anisonav.batch(jobs, legend=world["legend"], out_dir=out, resume=True)
    assert again.exit_code == 0
    assert sum(r.status == "skipped" for r in again.records) >= len(done)


@pytest.mark.slow
def test_killed_worker_costs_nothing_finished(world):
    psutil = pytest.importorskip("psutil")
    jobs, rows = slow_world(world, 30)
    out = world["dir"] / "out"
    proc = subprocess.Popen([str(ANISONAV), "batch", jobs, "-l", world["legend"], "-o", str(out),
                             "-j", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, ANISONAV_BATCH_SPAWN_AFTER="0"))  # a worker now
    report = out / "batch-report.csv"
    wait_for_lines(report, 2, proc)
    finished = set(report_rows(report))
    written = {job: (out / f"{job}.geojson").stat().st_mtime_ns for job in finished}
    workers = [c for c in psutil.Process(proc.pid).children()
               if "spawn_main" in " ".join(c.cmdline())]
    assert workers
    os.kill(workers[0].pid, signal.SIGKILL)
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == 0, err  # the jobs it had are tried again in a new worker
    report = report_rows(report)
    assert list(report) == [row["id"] for row in rows]
    assert all(v["status"] == "ok" for v in report.values())
    # the jobs finished before the kill are not run again: their outputs are the first ones
    assert {job: (out / f"{job}.geojson").stat().st_mtime_ns for job in finished} == written


# -- progress ----------------------------------------------------------------------------------

def test_progress_bar_only_on_a_terminal(world, monkeypatch):
    from anisonav.cli import options

    jobs = write_csv(world["dir"] / "jobs.csv", good_rows(world)[:2])
    r = run("batch", jobs, "-l", world["legend"], "-o", world["dir"] / "o1")
    assert r.exit_code == 0 and len(r.stderr.splitlines()) == 1  # the summary line
    monkeypatch.setattr(options, "_stderr_is_tty", lambda: True)
    r = run("batch", jobs, "-l", world["legend"], "-o", world["dir"] / "o2")
    assert r.exit_code == 0 and "2/2 jobs" in r.stderr and r.stdout == ""
    r = run("-q", "batch", jobs, "-l", world["legend"], "-o", world["dir"] / "o3")
    assert r.exit_code == 0 and r.stderr == ""  # -q: not even the summary line


def test_report_to_stdout_and_load_jobs(world):
    rows = good_rows(world)[:2]
    jobs = write_csv(world["dir"] / "jobs.csv", rows)
    r = run("batch", jobs, "-l", world["legend"], "-o", world["dir"] / "o", "--report", "-",
            "--report-format", "jsonl")
    assert r.exit_code == 0
    lines = [json.loads(x) for x in r.stdout.splitlines()]
    # one line per goal (p2 has two), each cost one number
    assert sorted((x["job"], x["goal_index"]) for x in lines) == [("p1", 0), ("p2", 0),
                                                                  ("p2", 1)]
    assert all(isinstance(x["cost"], float) for x in lines)
    loaded = load_jobs(jobs)
    assert [j.id for j in loaded] == ["p1", "p2"] and loaded[0].error is not None  # no legend
    with pytest.raises(InputError):
        anisonav.batch(jobs, legend=world["legend"], share="sometimes")


@pytest.mark.slow
def test_dem_and_rasters_columns_give_the_bytes_of_plan_with_dem_and_raster(tmp_path):
    """A terrain legend's DEM and auxiliary rasters from job columns, as plan --dem/--raster."""
    root = SAMPLES / "jacksboro"
    dem, contour = root / "jacksboro-dem.tif", root / "contour.tif"
    jobs = tmp_path / "jobs.jsonl"
    jobs.write_text(json.dumps({
        "id": "j", "raster": str(root / "jacksboro.tif"), "legend": str(root / "legend.yaml"),
        "coords": "pixel", "start": "150,20", "goal": "290,330", "dem": str(dem),
        "rasters": {"contour": str(contour)}}) + "\n", encoding="utf-8")
    result = anisonav.batch(jobs, out_dir=tmp_path / "out")
    assert result.exit_code == 0, [r.error for r in result.records]
    single = CliRunner().invoke(cli, [
        "plan", str(root / "jacksboro.tif"), "--legend", str(root / "legend.yaml"), "--pixel",
        "--start", "150,20", "--goal", "290,330", "--dem", str(dem),
        "--raster", f"contour={contour}", "-o", str(tmp_path / "single.geojson")])
    assert single.exit_code == 0, single.output
    assert (tmp_path / "out" / "j.geojson").read_bytes() == (tmp_path / "single.geojson").read_bytes()
    # a DEM on another grid fails that job alone, with exit code 2
    bad = tmp_path / "bad.csv"
    bad.write_text("id,raster,legend,coords,start,goal,dem\n"
                   f"b,{root / 'jacksboro.tif'},{root / 'legend.yaml'},pixel,\"150,20\","
                   f"\"290,330\",{SAMPLES / 'hillside' / 'hillside.tif'}\n", encoding="utf-8")
    failed = anisonav.batch(bad, out_dir=tmp_path / "out2")
    assert failed.exit_code == 2 and "same grid" in failed.records[0].error
