"""Outputs that never destroy anything, on the command line (issue 12): the same file as an
input or another output refused before any work, devices and FIFOs written through, ``-``,
signals (real processes), unwritable folders (as an unprivileged user), a read-only install,
full disks, and the small ones."""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import rasterio
from click.testing import CliRunner
from conftest import as_nobody, default_signals
from rasterio.transform import from_origin

from anisonav.cli.main import cli

BIN = Path(sys.executable).parent
ANISONAV = BIN / "anisonav"
REPO = Path(__file__).resolve().parent.parent

LEGEND = """\
terrain:
  dem: dem.tif
units:
  - value: 1
    name: road
    anisotropy: strong
    eigenvalues: [5, -3]
    azimuth: 45
  - value: 2
    name: orchard
    anisotropy: isotropic
    eigenvalue: 50
"""


def write_raster(path, values, dtype="uint8"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with rasterio.open(path, "w", driver="GTiff", height=values.shape[0],
                           width=values.shape[1], count=1, dtype=dtype, crs="EPSG:32632",
                           transform=from_origin(500000, 5000000, 10, 10)) as dst:
            dst.write(values.astype(dtype), 1)
    return str(path)


@pytest.fixture()
def world(tmp_path):
    labels = np.ones((30, 40), np.uint8)
    labels[10:20, 10:20] = 2
    raster = write_raster(tmp_path / "map.tif", labels)
    write_raster(tmp_path / "dem.tif", np.zeros((30, 40)), "float32")  # declared, unused
    legend = tmp_path / "legend.yaml"
    legend.write_text(LEGEND.replace("terrain:\n  dem: dem.tif\n", ""))
    terrain_legend = tmp_path / "terrain.yaml"
    terrain_legend.write_text(LEGEND)
    return {"dir": tmp_path, "raster": raster, "legend": str(legend),
            "terrain": str(terrain_legend), "dem": str(tmp_path / "dem.tif")}


def run(*args, **kwargs):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False, **kwargs)


def plan_args(world, *extra, legend=None):
    return ["plan", world["raster"], "-l", legend or world["legend"], "--pixel", "--start",
            "1,1", "--goal", "38,28", *map(str, extra)]


def digest_all(folder):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(Path(folder).iterdir()) if p.is_file()}


# -- the same file, refused before any work ------------------------------------------------------

@pytest.mark.parametrize("option, target, names", [
    ("-o", "raster", "RASTER"),
    ("--png", "legend", "--legend"),
    ("--cost-raster", "raster", "RASTER"),
    ("--direction-raster", "legend", "--legend"),
    ("--plot", "raster", "RASTER"),
])
def test_plan_output_that_is_an_input_is_refused(world, option, target, names):
    path = world[target]
    if option == "--plot":
        link = world["dir"] / "plot.png"
        link.symlink_to(path)  # the same file under another name
        path = str(link)
    before = digest_all(world["dir"])
    r = run(*plan_args(world, option, path))
    assert r.exit_code == 2, r.output
    line = r.stderr.strip()
    assert line.startswith(f"Error: {option} {path} is the same file as {names} "), line
    assert line.endswith("refusing to overwrite an input") and "\n" not in line
    assert digest_all(world["dir"]) == before


def test_dem_and_auxiliary_rasters_are_inputs_too(world):
    before = digest_all(world["dir"])
    r = run(*plan_args(world, "--png", world["dem"]), "--dem", world["dem"])
    assert r.exit_code == 2 and f"--png {world['dem']} is the same file as --dem " in r.stderr
    # The DEM the legend declares (not given as an option) is found too.
    r = run(*plan_args(world, "-o", world["dir"] / "." / "dem.tif", legend=world["terrain"]))
    assert r.exit_code == 2 and "is the same file as the DEM of" in r.stderr, r.stderr
    assert digest_all(world["dir"]) == before


def test_two_outputs_that_are_one_file_are_refused(world):
    d = world["dir"]
    (d / "sub").mkdir()
    r = run(*plan_args(world, "--png", d / "o.png", "--plot", d / "sub" / ".." / "o.png"))
    assert r.exit_code == 2
    assert f"--plot {d}/sub/../o.png and --png {d}/o.png are the same file" in r.stderr
    assert not (d / "o.png").exists()


def test_compile_output_that_is_the_raster_is_refused(world):
    before = digest_all(world["dir"])
    r = run("compile", world["raster"], "-l", world["legend"], "-o", world["raster"])
    assert r.exit_code == 2 and "-o " in r.stderr and "is the same file as RASTER" in r.stderr
    assert digest_all(world["dir"]) == before


def test_batch_checks_every_job_and_the_report(world):
    d = world["dir"]
    jobs = d / "jobs.csv"
    jobs.write_text("id,raster,start,goal,coords,geojson\n"
                    'a,map.tif,"1,1","38,28",pixel,a.geojson\n'
                    'b,map.tif,"1,1","30,20",pixel,legend.yaml\n')
    before = digest_all(d)
    r = run("batch", jobs, "-l", world["legend"], "-o", d)
    assert r.exit_code == 2
    assert f"job 'b' geojson {d}/legend.yaml is the same file as job 'a' legend" in r.stderr
    jobs.write_text("id,raster,start,goal,coords\n" 'a,map.tif,"1,1","38,28",pixel\n')
    before = digest_all(d)
    r = run("batch", jobs, "-l", world["legend"], "-o", d / "out", "--report", jobs)
    assert r.exit_code == 2
    assert f"--report {jobs} is the same file as the job file {jobs}" in r.stderr
    assert digest_all(d) == before and not (d / "out").exists()


# -- devices, FIFOs, symlinks and '-' ------------------------------------------------------------

def mknod_char(path, major, minor):
    try:
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(major, minor))
    except OSError as err:
        pytest.skip(f"cannot create a device node here: {err}")
    return path


def test_a_null_device_discards_and_stays_a_device(world):
    null = mknod_char(world["dir"] / "null", 1, 3)
    r = run(*plan_args(world, "-o", null, "--png", null))
    assert r.exit_code == 0, r.output
    assert stat.S_ISCHR(os.stat(null).st_mode)
    assert not [p for p in os.listdir(world["dir"]) if p.startswith(".")]


def test_a_full_device_is_exit_1_with_one_line_and_earlier_outputs_whole(world):
    full = mknod_char(world["dir"] / "full", 1, 7)
    kept = world["dir"] / "kept.geojson"
    r = run(*plan_args(world, "-o", kept, "--png", full))
    assert r.exit_code == 1
    assert r.stderr.strip().splitlines()[-1].startswith(
        f"Error: cannot write {full}: No space left on device")
    assert json.loads(kept.read_text())["type"] == "FeatureCollection"  # whole
    assert stat.S_ISCHR(os.stat(full).st_mode)


def test_a_fifo_is_written_through(world):
    import threading

    fifo = world["dir"] / "pipe.geojson"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    r = run(*plan_args(world, "-o", fifo))
    reader.join(30)
    assert r.exit_code == 0 and json.loads(got[0])["type"] == "FeatureCollection"
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_a_symlink_stays_and_its_target_gets_the_geojson(world):
    target = world["dir"] / "real.geojson"
    target.write_text("old")
    link = world["dir"] / "link.geojson"
    link.symlink_to(target)
    assert run(*plan_args(world, "-o", link)).exit_code == 0
    assert link.is_symlink() and json.loads(target.read_text())["type"] == "FeatureCollection"


def test_dash_is_stdout_where_an_output_can_stream_and_refused_elsewhere(world):
    r = run(*plan_args(world, "-o", "-"))
    assert r.exit_code == 0 and json.loads(r.stdout)["type"] == "FeatureCollection"
    for option in ("--png", "--plot", "--cost-raster", "--direction-raster"):
        r = run(*plan_args(world, option, "-"))
        assert r.exit_code == 2 and "standard output" in r.stderr, (option, r.stderr)
    assert not (Path.cwd() / "-").exists()


def test_compile_to_stdout_writes_a_geotiff_and_no_file_named_dash(world, monkeypatch):
    monkeypatch.chdir(world["dir"])
    r = CliRunner().invoke(cli, ["compile", world["raster"], "-l", world["legend"], "-o", "-"],
                           catch_exceptions=False)
    assert r.exit_code == 0
    out = world["dir"] / "field.tif"
    out.write_bytes(r.stdout_bytes)
    with rasterio.open(out) as src:
        assert src.count == 4 and src.descriptions[0] == "g11"
    assert not (world["dir"] / "-").exists()


# -- real processes: signals ---------------------------------------------------------------------

@pytest.fixture
def spawn():
    """Start ``anisonav`` with its own TMPDIR; whatever still runs at the end is killed, so a
    failing test leaves no process blocked on its FIFO."""
    procs = []

    def start(args, cwd, env_tmp):
        env = {**os.environ, "TMPDIR": str(env_tmp)}
        procs.append(subprocess.Popen(default_signals([ANISONAV, *map(str, args)]), cwd=cwd,
                                      env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE))
        return procs[-1]

    yield start
    for proc in procs:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def _wait_for(predicate, seconds=120):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return False


@pytest.mark.slow
@pytest.mark.skipif(not ANISONAV.exists(), reason="the console script is not installed")
@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129),
                                          (signal.SIGINT, 130)])
def test_signal_while_writing_leaves_no_temporary_file(world, tmp_path_factory, spawn, signum,
                                                       code):
    """plan blocked writing its overlay into a FIFO nobody reads: the overlay's bytes wait in a
    temporary file; the signal removes it and exits 128 + signal."""
    tmp = tmp_path_factory.mktemp("tmpdir")
    d = world["dir"]
    fifo = d / "overlay.png"
    os.mkfifo(fifo)
    proc = spawn(plan_args(world, "--png", fifo, "-o", d / "p.geojson"), d, tmp)
    assert _wait_for(lambda: any(n.startswith(".anisonav-stream.") for n in os.listdir(tmp)))
    time.sleep(0.3)  # into the open() of the FIFO (a signal earlier is handled the same way)
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    name = signal.Signals(signum).name
    assert err.decode().strip().splitlines()[-1] == f"anisonav: interrupted ({name})"
    assert b"Aborted" not in err and b"Traceback" not in err
    assert os.listdir(tmp) == []
    assert sorted(p for p in os.listdir(d) if p.startswith(".")) == []


@pytest.mark.slow
@pytest.mark.skipif(not ANISONAV.exists(), reason="the console script is not installed")
@pytest.mark.parametrize("command", ["check", "compile"])
def test_signals_in_check_and_compile(world, tmp_path_factory, spawn, command):
    """check reading a legend from a FIFO that stays silent; compile blocked writing into one."""
    tmp = tmp_path_factory.mktemp("tmpdir")
    d = world["dir"]
    fifo = d / "fifo"
    os.mkfifo(fifo)
    if command == "check":
        proc = spawn(["check", "-l", fifo], d, tmp)
        fd = os.open(fifo, os.O_WRONLY)  # the reader is in: it now waits for bytes
        ready = True
    else:
        proc = spawn(["compile", world["raster"], "-l", world["legend"], "-o", fifo], d, tmp)
        ready = _wait_for(lambda: any(n.startswith(".anisonav-stream.") for n in os.listdir(tmp)))
        fd = None
    assert ready
    time.sleep(0.3)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    if fd is not None:
        os.close(fd)
    assert proc.returncode == 143, err
    assert err.decode().strip().splitlines()[-1] == "anisonav: interrupted (SIGTERM)"
    assert os.listdir(tmp) == [] and not [p for p in os.listdir(d) if p.startswith(".")]


# -- an unprivileged user: unwritable folders ----------------------------------------------------

@pytest.fixture()
def open_world(world):
    """``world`` in a folder the unprivileged user can read (pytest's are 0700)."""
    folder = Path(tempfile.mkdtemp(prefix="anisonav-test-"))
    os.chmod(folder, 0o755)
    for name in ("map.tif", "legend.yaml"):
        shutil.copy(world["dir"] / name, folder / name)
        os.chmod(folder / name, 0o644)
    locked = folder / "locked"
    locked.mkdir()
    os.chmod(locked, 0o555)
    yield {**world, "dir": folder, "raster": str(folder / "map.tif"),
           "legend": str(folder / "legend.yaml"), "locked": locked}
    shutil.rmtree(folder, ignore_errors=True)


def _cli(args):
    """The command in this (child) process; its exit code, stderr and how many searches ran."""
    import anisonav.search.api as api

    searched = []
    real = api.Planner.plan
    api.Planner.plan = lambda *a, **k: searched.append(1) or real(*a, **k)
    try:
        r = CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)
    finally:
        api.Planner.plan = real
    return json.dumps([r.exit_code, r.stderr, len(searched)])


def test_unwritable_output_folder_is_exit_2_before_the_search(open_world, tmp_path):
    # The same commands once as root first in the child (a fresh interpreter, never a fork of
    # this process, which has used GDAL), so that it finds every module already imported once
    # it runs as nobody (who cannot read root's Python installation).
    warmup = [[plan_args(open_world, "-o", tmp_path / "p.geojson")],
              [["compile", open_world["raster"], "-l", open_world["legend"], "-o",
                tmp_path / "c.tif"]]]
    out = open_world["locked"] / "p.geojson"
    reply = as_nobody(_cli, plan_args(open_world, "-o", out), warmup=warmup)
    code, err, searches = json.loads(reply)
    assert code == 2, err
    assert err.strip() == (f"Error: -o {out}: no permission to create files in "
                           f"{open_world['locked']}")
    assert searches == 0
    fine = open_world["dir"] / "fine"
    fine.mkdir()
    os.chmod(fine, 0o777)
    code, err, searches = json.loads(as_nobody(_cli, plan_args(open_world, "-o",
                                                                  fine / "p.geojson"),
                                               warmup=warmup))
    assert code == 0 and searches == 1, err  # the same child can search where it may write
    code, err, _ = json.loads(as_nobody(_cli, ["compile", open_world["raster"], "-l",
                                                open_world["legend"], "-o", out], warmup=warmup))
    assert code == 2 and "no permission to create files in" in err


# -- a read-only install ------------------------------------------------------------------------

@pytest.fixture()
def readonly_package(tmp_path):
    """A copy of the package where nothing can be written: a read-only tmpfs as root, read-only
    permissions otherwise; skipped where neither is possible."""
    mount = tmp_path / "ro"
    mount.mkdir()
    mounted = False
    if os.geteuid() == 0:
        if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64m", "tmpfs", str(mount)],
                          capture_output=True).returncode != 0:
            pytest.skip("cannot mount a tmpfs here")
        mounted = True
    shutil.copytree(REPO / "anisonav", mount / "anisonav",
                    ignore=shutil.ignore_patterns("__pycache__"))
    # the compiled engine lives where the build installed it (an editable install keeps it in
    # site-packages): the copy needs it too
    import anisonav._engine

    shutil.copy2(anisonav._engine.__file__, mount / "anisonav")
    (mount / "home").mkdir()
    if mounted:
        subprocess.run(["mount", "-o", "remount,ro", str(mount)], check=True)
    else:
        for root, dirs, files in os.walk(mount):
            for name in dirs:
                os.chmod(os.path.join(root, name), 0o555)
        os.chmod(mount, 0o555)
    yield mount
    if mounted:
        subprocess.run(["umount", str(mount)], check=False)
    else:
        for root, dirs, _ in os.walk(mount):
            os.chmod(root, 0o755)


@pytest.mark.slow
def test_a_read_only_install_plans_and_writes_nothing_there(world, readonly_package):
    """A system-wide install (nothing writable beside the package, a read-only home) plans as
    any other: the engine is compiled ahead of time, so nothing is compiled or cached."""
    import sysconfig

    # -S: no site (the editable install's finder would import the working tree), the copy first.
    path = os.pathsep.join([str(readonly_package), sysconfig.get_paths()["purelib"],
                            sysconfig.get_paths()["platlib"]])
    env = {**os.environ, "PYTHONPATH": path, "HOME": str(readonly_package / "home"),
           "XDG_CACHE_HOME": str(readonly_package / "home" / ".cache"),
           "MPLCONFIGDIR": str(world["dir"])}
    code = ("import sys, anisonav.cli.main as m; assert m.__file__.startswith(sys.argv[1]); "
            "import anisonav._engine as e; assert e.__file__.startswith(sys.argv[1]); "
            "sys.argv = ['anisonav'] + sys.argv[2:]; m.cli()")
    args = [str(readonly_package), *plan_args(world, "-o", world["dir"] / "p.geojson")]
    for flags in ([], ["-v"]):
        run = [sys.executable, "-S", "-c", code, args[0], *flags, *args[1:]]
        done = subprocess.run(run, env=env, capture_output=True, cwd=world["dir"], text=True,
                              timeout=600)
        assert done.returncode == 0, done.stderr
        assert "cannot" not in done.stderr and "note:" not in done.stderr, done.stderr
        if not flags:
            assert done.stderr.count("\n") == 1  # the summary line alone
    assert json.loads((world["dir"] / "p.geojson").read_text())["features"]


# -- the small ones ------------------------------------------------------------------------------

def test_repeated_start_plans_and_checks_from_several(world):
    """``plan`` and ``check`` take several starts (issue 14: one multi-source search, never
    the last one silently); ``check`` checks each and reaches each goal from its nearest."""
    r = run("plan", world["raster"], "-l", world["legend"], "--pixel", "--start", "1,1",
            "--start", "2,2", "--goal", "38,28")
    assert r.exit_code == 0, r.stderr
    assert '"start_index"' in r.stdout and "from start" in r.stderr
    r = run("check", world["raster"], "-l", world["legend"], "--pixel", "-s", "1,1", "-s", "2,2",
            "-g", "38,28")
    assert r.exit_code == 0, r.stdout + r.stderr
    assert "--start 1,1 (pixel COL,ROW): ok" in r.stdout
    assert "--start 2,2 (pixel COL,ROW): ok" in r.stdout
    assert "--goal 38,28 (pixel COL,ROW): reachable from start 1" in r.stdout


def test_lonlat_and_pixel_looking_numbers_get_a_hint(world):
    from anisonav.io.coords import map_to_lonlat

    lon, lat = map_to_lonlat("EPSG:32632", [500105.0], [4999895.0])
    r = run("plan", world["raster"], "-l", world["legend"], "--start", f"{lon[0]},{lat[0]}",
            "--goal", "38,28")
    assert r.exit_code == 2
    assert "as longitude, latitude it lies inside the raster: add --lonlat" in r.stderr
    r = run("plan", world["raster"], "-l", world["legend"], "--start", "500105,4999895",
            "--goal", "38,28")
    assert r.exit_code == 2 and "--goal 38,28 (map)" in r.stderr
    assert "as COL,ROW it is a cell of the raster: add --pixel" in r.stderr


def test_summary_line_and_one_method_name(world):
    r = run("-v", *plan_args(world))
    doc = json.loads(r.stdout)
    method = doc["features"][0]["properties"]["method"]
    named = {word.strip("():,") for line in r.stderr.splitlines()
             for word in line.split() if word.strip("():,") in
             ("astar", "dijkstra", "label-correcting")}
    assert named == {method}, r.stderr
    last = r.stderr.strip().splitlines()[-1]
    cost = doc["features"][0]["properties"]["cost"]
    assert last.startswith(f"anisonav: 1 path ({method}, ") and f"cost {cost:.6g}," in last
    assert run("-q", *plan_args(world)).stderr == ""


def test_costs_that_cancel_are_reported_as_zero():
    from types import SimpleNamespace as NS

    from anisonav.io.geojson import net_cost

    shares = {"road": NS(cost=1234.5), "meadow": NS(cost=-1234.5)}
    noisy = NS(cost=-1.592e-12, per_unit=shares, clamped_gain=0.0, elevation_cost=0.0)
    assert net_cost(noisy) == 0.0
    real = NS(cost=1e-3, per_unit=shares, clamped_gain=0.0, elevation_cost=0.0)
    assert net_cost(real) == 1e-3


def test_batch_job_writing_to_a_device_leaves_it_a_device_and_no_marker(world):
    d = world["dir"]
    null = mknod_char(d / "null", 1, 3)
    jobs = d / "jobs.csv"
    jobs.write_text("id,raster,start,goal,coords,geojson\n"
                    f'a,map.tif,"1,1","38,28",pixel,{null}\n')
    r = run("batch", jobs, "-l", world["legend"], "-o", d / "out")
    assert r.exit_code == 2 and "is outside the output folder" in r.stderr  # issue 25
    r = run("batch", jobs, "-l", world["legend"], "-o", d / "out", "--allow-outside-outputs")
    assert r.exit_code == 0, r.stderr
    assert stat.S_ISCHR(os.stat(null).st_mode)
    assert not [p for p in os.listdir(d) if p.startswith(".")]  # no marker beside the device
