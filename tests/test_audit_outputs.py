"""Outputs that destroyed files (issue 25's audit): a shapefile's side files, a VRT's sources,
``compare --diff`` onto its own images, and batch outputs outside ``-o``.

Each is refused before any work with exit 2 and one line naming both paths; the inputs (and
any earlier output) are left byte for byte as they were.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil

import imageio.v3 as iio
import numpy as np
import pytest
from click.testing import CliRunner
from conftest import write_raster

from anisonav.cli.main import cli

LEGEND = """\
units:
  - {value: 1, name: open ground, anisotropy: isotropic, eigenvalue: 1}
  - {value: 2, name: scrub, anisotropy: isotropic, eigenvalue: 4}
"""


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def digests(folder):
    """{relative name: sha256} of every file below ``folder``."""
    out = {}
    for root, _, files in os.walk(folder):
        for name in files:
            path = os.path.join(root, name)
            with open(path, "rb") as fh:
                out[os.path.relpath(path, folder)] = hashlib.sha256(fh.read()).hexdigest()
    return out


def one_error_line(r):
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("Error: "), r.stderr
    return lines[0]


@pytest.fixture()
def world(tmp_path):
    labels = np.ones((20, 30), np.uint8)
    labels[5:15, 10:20] = 2
    raster = write_raster(tmp_path / "map.tif", labels)
    (tmp_path / "legend.yaml").write_text(LEGEND)
    return {"dir": tmp_path, "raster": raster, "legend": str(tmp_path / "legend.yaml")}


def plan(world, raster=None, *extra, legend=None):
    return run("plan", raster or world["raster"], "-l", legend or world["legend"], "--pixel",
               "--start", "1,1", "--goal", "28,18", *extra)


# -- a shapefile's side files are outputs ----------------------------------------------------------

def test_shapefile_side_file_that_is_the_raster_is_refused(world):
    d = world["dir"]
    shutil.copy(world["raster"], d / "p.dbf")
    before = digests(d)
    r = plan(world, d / "p.dbf", "-o", d / "p.shp")
    assert r.exit_code == 2, r.output
    line = one_error_line(r)
    assert str(d / "p.dbf") in line and str(d / "p.shp") in line and "RASTER" in line
    assert digests(d) == before  # the raster whole, no p.shp, no temporary file


def test_shapefile_side_file_that_is_the_legend_is_refused(world):
    d = world["dir"]
    shutil.copy(world["legend"], d / "q.cpg")
    before = digests(d)
    r = plan(world, None, "-o", d / "q.shp", legend=d / "q.cpg")
    assert r.exit_code == 2, r.output
    line = one_error_line(r)
    assert str(d / "q.cpg") in line and "--legend" in line
    assert digests(d) == before


def test_shapefile_side_file_that_is_another_output_is_refused(world):
    d = world["dir"]
    (d / "r.dbf").write_bytes(b"an earlier overlay")
    before = digests(d)
    r = plan(world, None, "-o", d / "r.shp", "--png", d / "r.dbf")
    assert r.exit_code == 2, r.output
    line = one_error_line(r)
    assert str(d / "r.dbf") in line and str(d / "r.shp") in line and "same file" in line
    assert digests(d) == before


def test_a_shapefile_still_writes_its_five_files(world):
    d = world["dir"]
    r = plan(world, None, "-o", d / "ok.shp")
    assert r.exit_code == 0, r.output
    assert sorted(p for p in os.listdir(d) if p.startswith("ok.")) == [
        "ok.cpg", "ok.dbf", "ok.prj", "ok.shp", "ok.shx"]


def test_batch_job_whose_shapefile_side_file_is_its_raster_is_refused(world):
    d = world["dir"]
    shutil.copy(world["raster"], d / "x.dbf")
    jobs = d / "jobs.csv"
    jobs.write_text('id,raster,start,goal,coords,geojson\nj,x.dbf,"1,1","28,18",pixel,x.shp\n')
    before = digests(d)
    r = run("batch", jobs, "-l", world["legend"], "-o", d)
    assert r.exit_code == 2, r.output
    assert f"{d}/x.dbf" in r.stderr and "x.shp" in r.stderr
    assert digests(d) == before


# -- a VRT's sources are inputs --------------------------------------------------------------------

VRT = """<VRTDataset rasterXSize="30" rasterYSize="20">
  <SRS>EPSG:32632</SRS>
  <GeoTransform>500000, 10, 0, 5000000, 0, -10</GeoTransform>
  <VRTRasterBand dataType="Byte" band="1">
    <SimpleSource>
      <SourceFilename relativeToVRT="{relative}">{source}</SourceFilename>
      <SourceBand>1</SourceBand>
    </SimpleSource>
  </VRTRasterBand>
</VRTDataset>
"""


@pytest.mark.parametrize("relative", [True, False])
def test_an_output_onto_a_vrt_source_is_refused(world, relative):
    d = world["dir"]
    os.rename(world["raster"], d / "src.tif")
    source = "src.tif" if relative else str(d / "src.tif")
    (d / "m.vrt").write_text(VRT.format(relative=int(relative), source=source))
    assert plan(world, d / "m.vrt", "-o", d / "first.geojson").exit_code == 0  # it reads
    before = digests(d)
    r = plan(world, d / "m.vrt", "--cost-raster", d / "src.tif", "-o", d / "p.geojson")
    assert r.exit_code == 2, r.output
    line = one_error_line(r)
    assert str(d / "src.tif") in line and str(d / "m.vrt") in line
    assert digests(d) == before


def test_a_vrt_of_a_vrt_protects_the_innermost_source(world):
    d = world["dir"]
    os.rename(world["raster"], d / "src.tif")
    (d / "inner.vrt").write_text(VRT.format(relative=1, source="src.tif"))
    (d / "outer.vrt").write_text(VRT.format(relative=1, source="inner.vrt"))
    before = digests(d)
    r = plan(world, d / "outer.vrt", "--png", d / "src.tif")
    assert r.exit_code == 2 and str(d / "src.tif") in one_error_line(r)
    assert digests(d) == before


# -- compare --diff onto its own images ------------------------------------------------------------

@pytest.fixture()
def images(tmp_path):
    a = np.zeros((8, 10, 3), np.uint8)
    b = a.copy()
    b[2, 3] = 255
    iio.imwrite(tmp_path / "a.png", a, extension=".png")
    iio.imwrite(tmp_path / "b.png", b, extension=".png")
    os.symlink(tmp_path / "a.png", tmp_path / "link.png")
    return tmp_path


@pytest.mark.parametrize("args", [("a.png", "b.png", "a.png"), ("a.png", "b.png", "b.png"),
                                  ("a.png", "b.png", "link.png"), ("a.png", "a.png", "a.png"),
                                  ("link.png", "b.png", "a.png")])
def test_compare_diff_onto_an_image_compared_is_refused(images, args):
    golden, new, diff = (images / name for name in args)
    before = digests(images)
    r = run("compare", golden, new, "--diff", diff)
    assert r.exit_code == 2, r.output
    line = one_error_line(r)
    assert f"--diff {diff}" in line and "refusing to overwrite an input" in line
    assert digests(images) == before and os.path.islink(images / "link.png")


def test_compare_diff_elsewhere_still_writes(images):
    r = run("compare", images / "a.png", images / "b.png", "--diff", images / "d.png")
    assert r.exit_code == 1 and (images / "d.png").is_file()


# -- batch outputs stay inside -o ------------------------------------------------------------------

@pytest.fixture()
def batch_world(world):
    d = world["dir"]
    (d / "precious.txt").write_text("keep me")
    (d / "deep" / "er").mkdir(parents=True)
    return world


@pytest.mark.parametrize("column, value", [
    ("geojson", "../../precious.txt"), ("geojson", "{d}/precious.txt"), ("png", "../x.png"),
    ("cost_raster", "sub/../../../precious.txt"), ("geojson", "{d}/deep/elsewhere.geojson"),
])
def test_batch_job_output_outside_the_output_folder_fails_that_job(batch_world, column, value):
    d = batch_world["dir"]
    value = value.format(d=d)
    jobs = d / "jobs.jsonl"
    rows = [{"id": "ok", "raster": "map.tif", "start": "1,1", "goal": "28,18", "coords": "pixel"},
            {"id": "bad", "raster": "map.tif", "start": "1,1", "goal": "28,18", "coords": "pixel",
             column: value}]
    jobs.write_text("".join(json.dumps(row) + "\n" for row in rows))
    out = d / "deep" / "er"
    before = digests(d)
    r = run("batch", jobs, "-l", batch_world["legend"], "-o", out)
    assert r.exit_code == 2, r.output
    assert "job bad failed (exit 2)" in r.stderr and f"{column} {value} is outside the output " \
        f"folder {out}" in r.stderr and "--allow-outside-outputs" in r.stderr, r.stderr
    assert (d / "precious.txt").read_text() == "keep me"
    now = digests(d)
    assert {k: v for k, v in now.items() if not k.startswith("deep")} == \
        {k: v for k, v in before.items() if not k.startswith("deep")}
    assert (out / "ok.geojson").is_file()  # the other job ran


def test_batch_outputs_outside_the_folder_when_the_user_allows_them(batch_world):
    d = batch_world["dir"]
    jobs = d / "jobs.csv"
    jobs.write_text('id,raster,start,goal,coords,geojson\nj,../map.tif,"1,1","28,18",pixel,'
                    '../j.geojson\n')
    (d / "out").mkdir()
    os.rename(jobs, d / "out" / "jobs.csv")
    r = run("batch", d / "out" / "jobs.csv", "-l", batch_world["legend"], "-o", d / "out",
            "--allow-outside-outputs")
    assert r.exit_code == 0, r.output
    assert (d / "j.geojson").is_file()


def test_batch_job_id_cannot_lead_its_default_output_out(batch_world):
    d = batch_world["dir"]
    jobs = d / "jobs.jsonl"
    jobs.write_text(json.dumps({"id": "../../precious", "raster": "map.tif", "start": "1,1",
                                "goal": "28,18", "coords": "pixel"}) + "\n")
    r = run("batch", jobs, "-l", batch_world["legend"], "-o", d / "deep" / "er")
    assert r.exit_code == 2 and "is outside the output folder" in r.stderr, r.output
    assert not (d / "precious.geojson").exists()
