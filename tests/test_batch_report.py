"""The batch report for programs: one row per (job, goal), stable types, map/query/start/goal
columns, length and ground_length as named, deterministic failures kept by --resume
(issue 29, item 4)."""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import write_raster
from legends import GROUND_AND_LAKE

import anisonav
from anisonav.batch.report import FIELDS
from anisonav.cli.main import cli

# Isotropic ground at 2 per metre (eigenvalue 4) on 10 m UTM cells; a lake with a closed pocket.
#: UTM's scale factor on the central meridian: the ground is 1/0.9996 of the grid there.
K0 = 0.9996


@pytest.fixture()
def world(tmp_path):
    a = np.ones((20, 30), dtype=np.uint8)
    a[10:19, 18:29] = 3
    a[13:16, 21:25] = 1  # ground in the lake: unreachable
    (tmp_path / "legend.yaml").write_text(GROUND_AND_LAKE)
    # x from 499,900: the paths run along the central meridian (easting 500,000)
    from rasterio.transform import from_origin

    write_raster(tmp_path / "map-a.tif", a, transform=from_origin(499900, 5000000, 10, 10))
    return tmp_path


def jobs(world):
    raster = str(world / "map-a.tif")
    return [
        {"id": "two", "raster": raster, "start": "1,1", "goals": "11,1;1,8", "coords": "pixel"},
        {"id": "lake", "raster": raster, "start": "1,1", "goal": "22,14", "coords": "pixel"},
        {"id": "bad", "raster": raster, "start": "1,1", "goal": "1,1", "coords": "pixel",
         "neighbourhood": "7"},
    ]


def read_jsonl(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_one_row_per_goal_with_stable_types(world):
    out = world / "out"
    result = anisonav.batch(jobs(world), legend=str(world / "legend.yaml"), out_dir=out,
                            report=str(out / "r.jsonl"))
    assert result.exit_code == 2  # bad input wins over unreachable
    rows = read_jsonl(out / "r.jsonl")
    assert all(list(row) == list(FIELDS) for row in rows)
    assert [(r["job"], r["goal_index"], r["goal"]) for r in rows] == [
        ("two", 0, "11,1"), ("two", 1, "1,8"), ("lake", 0, "22,14"),
        ("bad", None, None)]  # a row that could not be read: no goals known
    two = rows[:2]
    # 100 m east and 70 m south at 2 per metre; the ground length is the geodesic one
    assert [r["cost"] for r in two] == pytest.approx([200.0, 140.0], rel=1e-12)
    assert [r["length"] for r in two] == pytest.approx([100.0, 70.0], rel=1e-12)
    assert [r["ground_length"] for r in two] == pytest.approx([100 / K0, 70 / K0], rel=2e-4)
    assert all(isinstance(r["cost"], float) and isinstance(r["ground_length"], float)
               for r in two)
    assert all(r["start"] == "1,1" and r["exit_code"] == 0 and r["status"] == "ok"
               for r in two)
    assert two[0]["geojson"].endswith("two.geojson") and two[0]["png"] is None
    assert two[0]["map"] == "map-a" and two[0]["query"] == "two"
    lake, bad = rows[2], rows[3]
    assert (lake["status"], lake["exit_code"], lake["cost"]) == ("failed", 3, None)
    assert (bad["exit_code"], bad["cost"]) == (2, None) and "neighbourhood" in bad["error"]
    assert not any(isinstance(v, list) for r in rows for v in r.values())

    # the CSV has the same rows, numbers in full precision, one per cell
    anisonav.batch(jobs(world)[:2], legend=str(world / "legend.yaml"), out_dir=world / "o2")
    with open(world / "o2" / "batch-report.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert [float(r["cost"]) for r in table[:2]] == [r["cost"] for r in two]
    assert [r["goal_index"] for r in table] == ["0", "1", "0"]
    assert table[2]["cost"] == "" and table[2]["exit_code"] == "3"


def test_map_and_query_columns_split_ids_with_dashes(world):
    queries = world / "queries.csv"
    queries.write_text('id,start,goal\ncentre-corner,"1,1","11,1"\n')
    out = world / "out"
    result = CliRunner().invoke(cli, ["batch", str(world / "map-a.tif"), "--queries",
                                      str(queries), "-l", str(world / "legend.yaml"),
                                      "--pixel", "-o", str(out), "--report",
                                      str(out / "r.jsonl")])
    assert result.exit_code == 0, result.stderr
    (row,) = read_jsonl(out / "r.jsonl")
    assert (row["job"], row["map"], row["query"]) == ("map-a-centre-corner", "map-a",
                                                      "centre-corner")
    # the one summary line
    assert result.stderr.splitlines() == [
        line for line in result.stderr.splitlines() if line.startswith("anisonav: 1 jobs: 1 ok")]


def test_resume_keeps_deterministic_failures_and_retry_failed_reruns_them(world):
    legend = str(world / "legend.yaml")
    out = world / "out"
    given = jobs(world)[:2]
    first = anisonav.batch(given, legend=legend, out_dir=out)
    assert first.exit_code == 3
    lake = first.records[1]
    again = anisonav.batch(given, legend=legend, out_dir=out, resume=True)
    assert [(r.status, r.resumed) for r in again.records] == [("skipped", True),
                                                               ("failed", True)]
    assert again.exit_code == 3  # the failure still counts
    assert again.records[1].time == lake.time  # the earlier run's record, not a new search
    assert "as in an earlier run" in again.summary()
    with open(out / "batch-report.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert [r["resumed"] for r in table] == ["true", "true", "true"]
    retried = anisonav.batch(given, legend=legend, out_dir=out, resume=True, retry_failed=True)
    assert [(r.status, r.resumed) for r in retried.records] == [("skipped", True),
                                                                 ("failed", False)]
    # the command line's flags
    with open(world / "jobs.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=["id", "raster", "start", "goal", "goals",
                                                "coords"])
        writer.writeheader()
        writer.writerows(given)
    r = CliRunner().invoke(cli, ["batch", str(world / "jobs.csv"), "-l", legend, "-o", str(out),
                                 "--resume"])
    assert r.exit_code == 3 and "Traceback" not in r.stderr
    assert "1 failed (exit 3: 1; 1 as in an earlier run, not run again)" in r.stderr
    r = CliRunner().invoke(cli, ["batch", str(world / "jobs.csv"), "-l", legend, "-o", str(out),
                                 "--resume", "--retry-failed"])
    assert r.exit_code == 3 and "as in an earlier run" not in r.stderr


def test_a_short_pool_batch_starts_no_worker(world, monkeypatch):
    """-j 2 on a few small jobs: the batch process runs them all itself (a worker would take
    longer to start than the whole batch), so -j 2 is not slower than -j 1."""
    from anisonav.batch import local

    spawned = []
    monkeypatch.setattr(local.WorkerPool, "spawn", lambda self: spawned.append(1))
    given = [dict(job, id=f"{job['id']}{k}") for k in range(3) for job in jobs(world)[:1]]
    given = [dict(g, start=f"{1 + k},1") for k, g in enumerate(given)]  # three units
    result = anisonav.batch(given, legend=str(world / "legend.yaml"), out_dir=world / "out",
                            workers=2)
    assert result.exit_code == 0 and len(result.ok) == 3
    assert spawned == []
    serial = anisonav.batch(given, legend=str(world / "legend.yaml"), out_dir=world / "o1")
    for record in result.records:
        path = world / "out" / f"{record.job}.geojson"
        assert path.read_bytes() == (world / "o1" / f"{record.job}.geojson").read_bytes()
    assert [r.cost for r in serial.records] == [r.cost for r in result.records]
