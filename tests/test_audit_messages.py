"""Exit codes and messages the audit of issue 25 found wrong: each command of the issue, run as a
user runs it (click's CliRunner, or a real process where stdout, signals or devices matter).
"""
from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import rasterio
from click.testing import CliRunner
from rasterio.transform import from_origin

from anisonav.cli.main import cli

ANISONAV = Path(sys.executable).parent / "anisonav"

LEGEND = """\
units:
  - {value: 1, name: open ground, anisotropy: isotropic, eigenvalue: 1}
  - {value: 2, name: scrub, anisotropy: isotropic, eigenvalue: 2}
"""


def run(*args, **kwargs):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False, **kwargs)


def one_error_line(text):
    lines = text.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: "), text
    return lines[0]


def write_tif(path, labels, crs="EPSG:32632", transform=None, **extra):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with rasterio.open(path, "w", driver="GTiff", width=labels.shape[1],
                           height=labels.shape[0], count=1, dtype=labels.dtype, crs=crs,
                           transform=transform or from_origin(500000, 5000000, 10, 10),
                           **extra) as dst:
            dst.write(labels, 1)
    return str(path)


@pytest.fixture()
def legend(tmp_path):
    path = tmp_path / "legend.yaml"
    path.write_text(LEGEND)
    return str(path)


# -- damaged rasters read by windows -----------------------------------------------------------

def test_truncated_tiled_geotiff_read_by_windows_is_exit_2(tmp_path, legend):
    labels = (np.arange(1024 * 1024).reshape(1024, 1024) % 2 + 1).astype(np.uint8)
    whole = write_tif(tmp_path / "big.tif", labels, tiled=True, blockxsize=256, blockysize=256)
    data = Path(whole).read_bytes()
    (tmp_path / "trunc.tif").write_bytes(data[:len(data) * 6 // 10])
    args = ["plan", tmp_path / "trunc.tif", "-l", legend, "--pixel", "--start", "10,900",
            "--goal", "100,1000", "-o", tmp_path / "p.geojson"]
    r = run(*args)  # the whole raster: exit 2, damaged
    assert r.exit_code == 2 and "damaged or truncated" in r.stderr, r.stderr
    r = run(*args, "--max-memory", "10M")  # by windows: the same
    assert r.exit_code == 2, r.stderr
    line = one_error_line(r.stderr)
    assert "trunc.tif: damaged or truncated" in line and "unexpected" not in line
    assert not (tmp_path / "p.geojson").exists()


def hand_made_tiff(path, size=200000, tile=256):
    """A TIFF whose header says ``size``² cells and whose tiles all point past its end."""
    n = ((size + tile - 1) // tile) ** 2
    entries = [(256, 4, 1, size), (257, 4, 1, size), (258, 3, 1, 8), (259, 3, 1, 1),
               (262, 3, 1, 1), (322, 3, 1, tile), (323, 3, 1, tile)]
    offsets = 8 + 2 + 12 * (len(entries) + 2) + 4
    entries += [(324, 4, n, offsets), (325, 4, n, offsets + 4 * n)]
    with open(path, "wb") as f:
        f.write(b"II*\x00" + struct.pack("<I", 8) + struct.pack("<H", len(entries)))
        for tag, kind, count, value in entries:
            f.write(struct.pack("<HHIHH", tag, kind, count, value, 0) if kind == 3
                    else struct.pack("<HHII", tag, kind, count, value))
        f.write(struct.pack("<I", 0))
        f.write(np.full(n, 10**9, "<u4").tobytes() + np.full(n, tile * tile, "<u4").tobytes())
    return str(path)


def test_tiff_with_a_huge_header_and_no_cells_is_exit_2_one_line(tmp_path, legend):
    huge = hand_made_tiff(tmp_path / "huge.tif")
    done = subprocess.run([ANISONAV, "plan", huge, "-l", legend, "--pixel", "--start", "1,1",
                           "--goal", "100,100", "-o", tmp_path / "h.geojson"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 2, done.stderr
    line = one_error_line(done.stderr)  # no raw GDAL line, no warning
    assert "huge.tif: damaged or truncated" in line


def test_quiet_plan_of_an_ungeoreferenced_png_prints_nothing(tmp_path, legend):
    import imageio.v3 as iio

    iio.imwrite(tmp_path / "labels.png", (np.arange(400).reshape(20, 20) % 2 + 1)
                .astype(np.uint8), extension=".png")
    done = subprocess.run([ANISONAV, "-q", "plan", tmp_path / "labels.png", "-l", legend,
                           "--pixel", "--start", "1,1", "--goal", "18,18", "-o",
                           tmp_path / "p.geojson"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""  # no NotGeoreferencedWarning from the size probe
    assert json.loads((tmp_path / "p.geojson").read_text())["features"]


# -- a full disk, a full device, a closed pipe ---------------------------------------------------

@pytest.fixture()
def world(tmp_path, legend):
    labels = np.ones((60, 60), np.uint8)
    labels[20:40, 10:50] = 2
    return {"dir": tmp_path, "raster": write_tif(tmp_path / "map.tif", labels), "legend": legend}


def plan_args(world, *extra):
    return ["plan", world["raster"], "-l", world["legend"], "--pixel", "--start", "1,1",
            "--goal", "58,58", *map(str, extra)]


@pytest.fixture()
def full_disk(tmp_path):
    """A directory on a file system with no space left (a tiny tmpfs, filled): root only."""
    mount = tmp_path / "full"
    mount.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs",
                                            str(mount)], capture_output=True).returncode != 0:
        pytest.skip("cannot mount a small tmpfs here (needs root)")
    try:
        fd = os.open(mount / "filler", os.O_WRONLY | os.O_CREAT)
        try:
            while os.write(fd, b"\0" * 4096) > 0:
                pass
        except OSError:
            pass
        finally:
            os.close(fd)
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], check=False)


def cli_process(args, **kwargs):
    return subprocess.run([ANISONAV, *map(str, args)], capture_output=True, text=True,
                          timeout=300, **kwargs)


@pytest.mark.parametrize("option, name", [("--cost-raster", "c.tif"), ("-o", "x.gpkg"),
                                          ("-o", "x.shp")])
def test_a_full_file_system_is_exit_1_with_one_line(world, full_disk, option, name):
    target = full_disk / name
    done = cli_process(plan_args(world, option, target))
    assert done.returncode == 1, done.stderr
    line = one_error_line(done.stderr)  # no _tiffWriteProc line, no "unexpected"
    assert line.startswith(f"Error: cannot write {target}: No space left on device"), line
    assert sorted(os.listdir(full_disk)) == ["filler"]  # no temporary file left


def test_geojson_to_a_full_device_on_stdout_is_exit_1_with_one_line(world):
    with open("/dev/full", "w") as full:
        done = subprocess.run([ANISONAV, *plan_args(world)], stdout=full, stderr=subprocess.PIPE,
                              text=True, timeout=300)
    assert done.returncode == 1, done.stderr
    line = one_error_line(done.stderr)
    assert line.startswith("Error: cannot write standard output: No space left on device")


def test_a_closed_stdout_pipe_is_not_success(world):
    goals = world["dir"] / "g200.csv"
    rng = np.random.default_rng(1)
    goals.write_text("x,y\n" + "".join(f"{c},{r}\n" for c, r in rng.integers(0, 60, (200, 2))))
    proc = subprocess.Popen([ANISONAV, "-q", *plan_args(world)[:-2], "--goal", goals,
                             "--indent", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    head = proc.stdout.read(10)
    proc.stdout.close()  # `| head -c 10`
    err = proc.stderr.read()
    assert proc.wait(timeout=300) == 1, err
    assert head == b'{\n  "type"'
    assert b"Traceback" not in err and b"Exception ignored" not in err


def test_a_failed_stream_says_which_outputs_were_written(world):
    keep = world["dir"] / "keep.geojson"
    keep.write_text("old")
    r = run(*plan_args(world, "-o", keep, "--png", "/dev/full"))
    assert r.exit_code == 1
    line = one_error_line(r.stderr)
    assert line.startswith("Error: cannot write /dev/full: No space left on device"), line
    assert f"written before it: {keep}" in line and "left as they were" not in line
    assert json.loads(keep.read_text())["type"] == "FeatureCollection"


# -- legends that are not legend files ------------------------------------------------------------

def test_check_of_an_endless_legend_stops_at_a_size_limit():
    done = subprocess.run([ANISONAV, "check", "-l", "/dev/zero"], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2, done.stderr
    assert one_error_line(done.stderr) == ("Error: /dev/zero: not a legend: more than 16 MB (a "
                                           "legend is a small YAML text file)")


def test_sigterm_ends_a_check_that_waits_for_its_legend(tmp_path):
    import signal
    import threading
    import time

    fifo = tmp_path / "legend.fifo"
    os.mkfifo(fifo)
    proc = subprocess.Popen([ANISONAV, "check", "-l", fifo], stderr=subprocess.PIPE, text=True)
    stop = threading.Event()

    def trickle():  # a writer that never ends: a block of spaces now and then
        with open(fifo, "wb") as fh:
            while not stop.is_set():
                try:
                    fh.write(b" " * 65536)
                    fh.flush()
                except OSError:
                    return
                time.sleep(0.05)

    writer = threading.Thread(target=trickle, daemon=True)
    writer.start()
    time.sleep(4)
    proc.send_signal(signal.SIGTERM)
    try:
        assert proc.wait(timeout=30) == 143
    finally:
        stop.set()
        proc.kill()
    assert proc.stderr.read().strip().splitlines()[-1] == "anisonav: interrupted (SIGTERM)"


@pytest.mark.parametrize("text, line", [
    ("units:\n  - " + "[" * 20000 + "]" * 20000 + "\n", 2),
    ("units:\n  - value: 1\n    name: a\n    x: " + "{a: " * 20000 + "1" + "}" * 20000 + "\n", 4),
    ("units:\n" + "".join("  " * (i + 1) + "-\n" for i in range(3000)), None),
])
def test_a_legend_nested_20000_deep_is_a_legend_error(world, tmp_path, text, line):
    deep = tmp_path / "deep.yaml"
    deep.write_text(text)
    r = run("plan", world["raster"], "-l", deep, "--pixel", "--start", "1,1", "--goal", "3,3")
    assert r.exit_code == 2, r.stderr
    message = one_error_line(r.stderr)
    assert message.startswith(f"Error: {deep}:{line if line else ''}") and "nested" in message
    assert "RecursionError" not in message


@pytest.mark.parametrize("size", ["inf", "1e400", "-inf", "nan", "infG"])
def test_max_memory_infinite_is_bad_input(world, size):
    r = run(*plan_args(world, "--max-memory", size))
    assert r.exit_code == 2, r.stderr
    assert "expected a size" in one_error_line(r.stderr)


def test_a_geographic_raster_beyond_the_pole_is_bad_input(tmp_path, legend):
    raster = write_tif(tmp_path / "geo.tif", np.ones((40, 40), np.uint8), crs="EPSG:4326",
                       transform=from_origin(-10, 95, 0.5, 0.5))
    args = ["plan", raster, "-l", legend, "--pixel", "--start", "1,1", "--goal", "30,30",
            "-o", tmp_path / "p.geojson"]
    for extra in ([], ["--max-memory", "10K"]):  # read whole, and by windows
        r = run(*args, *extra)
        assert r.exit_code == 2, r.stderr
        line = one_error_line(r.stderr)
        assert "latitude 95°" in line and "beyond ±90°" in line and "geo.tif" in line
    assert not (tmp_path / "p.geojson").exists()
    inside = write_tif(tmp_path / "ok.tif", np.ones((40, 40), np.uint8), crs="EPSG:4326",
                       transform=from_origin(-10, 90, 0.5, 0.5))
    assert run("plan", inside, "-l", legend, "--pixel", "--start", "1,1", "--goal", "30,30",
               "-o", tmp_path / "p.geojson").exit_code == 0


def test_points_in_a_crs_proj_does_not_know_is_one_line_naming_it(world, tmp_path):
    points = tmp_path / "pts.geojson"
    points.write_text(json.dumps({
        "type": "FeatureCollection", "crs": {"type": "name", "properties": {"name": "EPSG:99999"}},
        "features": [{"type": "Feature", "properties": {},
                      "geometry": {"type": "Point", "coordinates": [500100, 4999900]}}]}))
    done = cli_process(["plan", world["raster"], "-l", world["legend"], "--start",
                        "500015,4999985", "--goal", points, "-o", tmp_path / "p.geojson"])
    assert done.returncode == 2, done.stderr
    line = one_error_line(done.stderr)  # no raw "ERROR 1: PROJ" line
    assert str(points) in line and "EPSG:99999" in line and "--lonlat" not in line


def test_max_memory_is_not_ignored_with_a_cost_surface(tmp_path):
    costs = write_tif(tmp_path / "fric.tif", np.ones((300, 300), np.float32))
    args = ["plan", costs, "--cost-surface", "--pixel", "--start", "1,1", "--goal", "200,200",
            "-o", tmp_path / "p.geojson"]
    r = run(*args, "--max-memory", "1M")
    assert r.exit_code == 1, r.stderr
    line = one_error_line(r.stderr)
    assert "fric.tif" in line and "--max-memory" in line and "cost surface" in line
    assert not (tmp_path / "p.geojson").exists()
    assert run(*args, "--max-memory", "100M").exit_code == 0


def test_resume_removes_what_a_killed_batch_left(world):
    d = world["dir"]
    jobs = d / "jobs.csv"
    jobs.write_text('id,raster,start,goal,coords,cost_raster\nj,map.tif,"1,1","58,58",pixel,'
                    "j.cost.tif\n")
    out = d / "out"
    out.mkdir()
    # what `kill -9` during the write leaves: the temporaries of the outputs and the marker
    leftovers = [".j.cost.tif.k3j4h5g2.tmp.tif", ".j.cost.tif.k3j4h5g2.tmp.tif.aux.xml",
                 ".j.geojson.a_b1c2d3.tmp.geojson",
                 "..j.geojson.anisonav-batch.json.zz99yy88.tmp.json"]
    others = ["keep.tmp.tif", ".j.cost.tif.notmine", ".other.cost.tif.k3j4h5g2.tmp.tif"]
    for name in leftovers + others:
        (out / name).write_bytes(b"x")
    r = run("batch", jobs, "-l", world["legend"], "-o", out, "--resume")
    assert r.exit_code == 0, r.stderr
    names = set(os.listdir(out))
    assert not names & set(leftovers), names
    assert set(others) <= names
    assert {"j.cost.tif", "j.geojson", "batch-report.csv"} <= names


def test_a_usage_error_is_one_error_line():
    for args, what in ((["plan", "--bogus"], "No such option '--bogus'"),
                       (["--bogus"], "No such option '--bogus'"),
                       (["plan", "map.tif"], "Missing option '--legend'"),
                       (["nope"], "No such command 'nope'"),
                       (["plan", "m.tif", "-l", "l.yaml", "-n", "7"], "'7' is not one of")):
        done = cli_process(args)
        assert done.returncode == 2, done.stderr
        line = one_error_line(done.stderr)
        assert what in line and "--help'" in line, line


# -- small things ------------------------------------------------------------------------------

@pytest.mark.parametrize("text, needs", [
    ("rasters: {slow: slow.tif}\nunits:\n"
     "  - {value: 1, name: a, anisotropy: isotropic, cost: {raster: slow}}\n", "'slow'"),
    ("terrain: {dem: dem.tif}\nunits:\n"
     "  - {value: 1, name: a, anisotropy: strong, eigenvalues: [4, 1], azimuth: uphill}\n",
     "a DEM"),
])
def test_compile_field_refuses_a_legend_it_cannot_compile(text, needs):
    from anisonav import InputError, compile_field, parse_legend

    legend = parse_legend(text)
    with pytest.raises(InputError) as info:
        compile_field(np.ones((5, 5), int), legend)  # was: costs taken as 1, a plan of 4.0
    message = str(info.value)
    assert needs in message and "compile_terrain_field" in message
