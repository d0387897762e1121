"""Batch jobs with the GIS inputs of issue 14: the ``cost_surface`` column (a friction map, no
legend), several starts in one job (``start`` "X,Y;X,Y" or a list, a ``starts`` file, a
``start_raster``) and the ``allocation_raster`` column.  Each job's outputs are the bytes
``anisonav plan`` writes for the same query; the cost and allocation rasters match scipy's
Dijkstra from every start on the explicit graph (tests/test_cost_inputs.py's oracle)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rasterio
from conftest import write_raster
from scipy.sparse.csgraph import dijkstra
from test_cost_inputs import frictions, isotropic, oracle_graph

import anisonav

CLI = [str(Path(sys.executable).with_name("anisonav"))]
STARTS = [(2, 3), (10, 10), (5, 14)]  # (row, col)


def run(*args, cwd=None):
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True, cwd=cwd)


def read(path):
    with rasterio.open(path) as src:
        return src.read(1)


@pytest.fixture
def friction(tmp_path):
    costs = frictions(4)
    for r, c in STARTS:
        costs[r, c] = 1.0
    raster = write_raster(tmp_path / "friction.tif", np.where(np.isnan(costs), -1, costs),
                          nodata=-1.0, dtype="float64")
    return costs, raster


def pixel_text(cells):
    return ";".join(f"{c},{r}" for r, c in cells)


def test_cost_surface_several_starts_and_allocation_match_scipy_and_plan(tmp_path, friction):
    costs, raster = friction
    rows = [{"id": "many", "raster": raster, "cost_surface": "true", "start": pixel_text(STARTS),
             "goals": "15,12;1,12", "coords": "pixel", "neighbourhood": 8,
             "cost_raster": "many-cost.tif", "allocation_raster": "many-nearest.tif",
             "direction_raster": "many-dir.tif", "direction_format": "grass"},
            {"id": "list", "raster": raster, "cost_surface": True,
             "start": [[c, r] for r, c in STARTS], "goal": [15, 12], "coords": "pixel",
             "neighbourhood": 8}]
    out = tmp_path / "out"
    result = anisonav.batch(rows, out_dir=out, report=False)
    assert result.exit_code == 0, [r.error for r in result.records]
    # the oracle: scipy from every start, the least and its argmin
    graph = oracle_graph(isotropic(costs), 8)
    cols = costs.shape[1]
    each = np.vstack([dijkstra(graph, indices=r * cols + c) for r, c in STARTS])
    best = each.min(axis=0).reshape(costs.shape)
    got = read(out / "many-cost.tif")
    assert np.array_equal(np.isnan(got), ~np.isfinite(best))
    np.testing.assert_allclose(got[np.isfinite(best)], best[np.isfinite(best)], rtol=1e-12)
    nearest = read(out / "many-nearest.tif")
    with np.errstate(invalid="ignore"):  # inf − inf where no start reaches a cell
        gap = np.sort(each, axis=0)[1] - each.min(axis=0)
    clear = np.isfinite(best).reshape(-1) & (gap > 1e-9 * np.abs(each.min(axis=0)) + 1e-12)
    assert np.array_equal(nearest.reshape(-1)[clear], each.argmin(axis=0)[clear])
    assert (nearest[~np.isfinite(best)] == -1).all()
    # the bytes of `anisonav plan` for the same query
    args = ["plan", raster, "--cost-surface", "--pixel", "-n", "8"]
    for r, c in STARTS:
        args += ["--start", f"{c},{r}"]
    done = run(*args, "--goal", "15,12", "--goal", "1,12", "-o", tmp_path / "p.geojson",
               "--cost-raster", tmp_path / "p-cost.tif", "--allocation-raster",
               tmp_path / "p-nearest.tif", "--direction-raster", tmp_path / "p-dir.tif",
               "--direction-format", "grass")
    assert done.returncode == 0, done.stderr
    for mine, theirs in (("many.geojson", "p.geojson"), ("many-cost.tif", "p-cost.tif"),
                         ("many-nearest.tif", "p-nearest.tif"), ("many-dir.tif", "p-dir.tif")):
        assert (out / mine).read_bytes() == (tmp_path / theirs).read_bytes(), mine
    assert b'"start_index"' in (out / "list.geojson").read_bytes()


def test_starts_file_and_start_raster_columns_from_a_job_file(tmp_path, friction):
    costs, raster = friction
    (tmp_path / "huts.csv").write_text("col,row\n" + "".join(f"{c},{r}\n" for r, c in STARTS))
    marks = np.full(costs.shape, 255, np.uint8)
    for i, (r, c) in enumerate(sorted(STARTS)):
        marks[r, c] = i
    write_raster(tmp_path / "starts.tif", marks, nodata=255)
    (tmp_path / "jobs.yaml").write_text(
        "jobs:\n"
        "  - {id: file, raster: friction.tif, cost_surface: yes, starts: huts.csv, coords: pixel,"
        "     goal: '15,12', neighbourhood: 16, allocation_raster: file-nearest.tif}\n"
        "  - {id: grid, raster: friction.tif, cost_surface: yes, start_raster: starts.tif,"
        "     coords: pixel, goal: '15,12', neighbourhood: 16, cost_raster: grid-cost.tif,"
        "     allocation_raster: grid-nearest.tif, allocation_values: start-raster}\n")
    done = run("batch", "jobs.yaml", "-o", "out", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    out = tmp_path / "out"
    for name, extra in (("file", ["--starts", "huts.csv", "--allocation-raster", "pf.tif"]),
                        ("grid", ["--start-raster", "starts.tif", "--cost-raster", "pg.tif",
                                  "--allocation-raster", "pa.tif", "--allocation-values",
                                  "start-raster"])):
        plan = run("plan", raster, "--cost-surface", "--pixel", "-n", "16", "--goal", "15,12",
                   "-o", f"p{name}.geojson", *extra, cwd=tmp_path)
        assert plan.returncode == 0, plan.stderr
        assert (out / f"{name}.geojson").read_bytes() == (tmp_path / f"p{name}.geojson"
                                                          ).read_bytes()
    assert (out / "file-nearest.tif").read_bytes() == (tmp_path / "pf.tif").read_bytes()
    assert (out / "grid-cost.tif").read_bytes() == (tmp_path / "pg.tif").read_bytes()
    assert (out / "grid-nearest.tif").read_bytes() == (tmp_path / "pa.tif").read_bytes()


def test_start_defaults_serve_the_jobs_without_a_start(tmp_path, friction):
    """``batch --start-raster`` / ``--starts`` are the starts of the jobs that give none; a job
    with a start of its own keeps it alone.  Bytes against ``plan`` with the same starts."""
    costs, raster = friction
    marks = np.full(costs.shape, 255, np.uint8)
    for i, (r, c) in enumerate(STARTS[:2]):
        marks[r, c] = 7 * i + 3
    write_raster(tmp_path / "starts.tif", marks, nodata=255)
    (tmp_path / "huts.csv").write_text(f"col,row\n{STARTS[2][1]},{STARTS[2][0]}\n")
    (tmp_path / "q.csv").write_text(
        "id,goal,start,allocation_raster,allocation_values\n"
        "none,\"15,12\",,none-nearest.tif,index\n"
        "own,\"15,12\",\"3,2\",,\n")
    done = run("batch", "friction.tif", "-Q", "q.csv", "--cost-surface", "--pixel", "-n", "16",
               "--start-raster", "starts.tif", "--starts", "huts.csv", "-o", "out",
               cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    for name, extra in (("none", ["--starts", "huts.csv", "--start-raster", "starts.tif",
                                  "--allocation-raster", "pn.tif"]),
                        ("own", ["--start", "3,2"])):
        plan = run("plan", raster, "--cost-surface", "--pixel", "-n", "16", "--goal", "15,12",
                   "-o", f"p{name}.geojson", *extra, cwd=tmp_path)
        assert plan.returncode == 0, plan.stderr
        assert (tmp_path / "out" / f"friction-{name}.geojson").read_bytes() == (
            tmp_path / f"p{name}.geojson").read_bytes(), name
    nearest = read(tmp_path / "out" / "none-nearest.tif")
    assert sorted(np.unique(nearest[nearest >= 0])) == [0, 1, 2]  # all three starts served
    assert (tmp_path / "out" / "none-nearest.tif").read_bytes() == (
        tmp_path / "pn.tif").read_bytes()


def test_cost_surface_rows_that_fail_alone(tmp_path, friction):
    costs, raster = friction
    legend = tmp_path / "l.yaml"
    legend.write_text("units: [{value: 1, name: a, anisotropy: isotropic, cost: 1}]\n")
    rows = [{"id": "ok", "raster": raster, "cost_surface": "1", "start": "3,2", "goal": "15,12",
             "coords": "pixel"},
            {"id": "legend", "raster": raster, "cost_surface": "true", "legend": str(legend),
             "start": "3,2", "goal": "15,12", "coords": "pixel"},
            {"id": "maybe", "raster": raster, "cost_surface": "maybe", "start": "3,2",
             "goal": "15,12", "coords": "pixel"},
            {"id": "dem", "raster": raster, "cost_surface": "true", "dem": raster,
             "start": "3,2", "goal": "15,12", "coords": "pixel"},
            {"id": "nostart", "raster": raster, "cost_surface": "true", "goal": "15,12"},
            {"id": "noout", "raster": raster, "cost_surface": "true", "start": "3,2",
             "coords": "pixel"},
            {"id": "values", "raster": raster, "cost_surface": "true", "start": "3,2",
             "goal": "15,12", "coords": "pixel", "allocation_raster": "n.tif",
             "allocation_values": "start-raster"}]
    result = anisonav.batch(rows, legend=legend, out_dir=tmp_path / "out", report=False)
    errors = {r.job: (r.exit_code, r.error) for r in result.records}
    assert errors["ok"] == (0, "")
    assert errors["legend"][0] == 2 and "give no legend" in errors["legend"][1]
    assert "cost_surface 'maybe': expected true or false" in errors["maybe"][1]
    assert "takes no --dem or --raster" in errors["dem"][1]
    assert "no start (a start column" in errors["nostart"][1]
    assert "allocation_raster" in errors["noout"][1]
    assert errors["values"][0] == 2 and "--start-raster only" in errors["values"][1]
    assert result.exit_code == 2


def test_batch_cost_surface_default_and_its_conflict_with_legend(tmp_path, friction):
    costs, raster = friction
    (tmp_path / "q.csv").write_text('id,start,goal\na,"3,2","15,12"\n')
    done = run("batch", raster, "-Q", "q.csv", "--cost-surface", "--pixel", "-o", "out",
               cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "out" / "friction-a.geojson").exists()
    (tmp_path / "l.yaml").write_text("units: [{value: 1, name: a, anisotropy: isotropic, "
                                     "cost: 1}]\n")
    done = run("batch", raster, "-Q", "q.csv", "--cost-surface", "--legend", "l.yaml",
               "--pixel", "-o", "out2", cwd=tmp_path)
    assert done.returncode == 2 and "--cost-surface" in done.stderr and "--legend" in done.stderr
    assert not (tmp_path / "out2").exists()
