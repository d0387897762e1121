#!/usr/bin/env python
"""Whole commands against GRASS GIS on the same friction map: ``r.cost`` against ``anisonav plan
--cost-surface --friction-per-cell --cost-raster``, and the same map given as labels + legend.

For each size (default 500², 1000², 2000², 4000²), a smooth friction map of five values (the
weak bench map's labels priced by ``_cases.PERCELL_COSTS``, 10 m cells, UTM) is written as a
GeoTIFF, with its labels and a legend of the same costs beside it.  Each command is one whole
process from GeoTIFF in to cost GeoTIFF out, 8 neighbours, run ``--repeat`` times in alternation
(best wall time, so the first run's byte-compiling and file caching do not count; peak RSS from
``/usr/bin/time``):

* **GRASS**: ``grass --tmp-location EPSG:32632 --exec`` running ``r.in.gdal``, ``g.region``,
  ``r.cost`` from the start, ``r.out.gdal`` (the module's own time is reported beside it);
* **cost surface**: ``anisonav plan friction.tif --cost-surface --friction-per-cell -n 8
  --no-refine --no-relax --cost-raster cost.tif`` (the goal the far corner: the whole field is
  searched for the raster), whose raster is r.cost's (checked: largest relative difference);
* **labels + legend**: ``anisonav plan labels.tif -l legend.yaml`` with the same options and
  costs per metre (the legend's units are the five frictions ÷ 10 m).

Targets: anisonav's cost-surface command ≤ 1.0× GRASS's at every size; the cost surface as fast
as labels + legend (≤ 1.0×) and at most 4 bytes per cell more memory.  Skipped cleanly where
``grass`` is not installed (the anisonav rows still run).

Usage::

    python bench/grass_bench.py [--sizes 500 1000 2000 4000] [--repeat 3] [--out bench/GRASS.md]
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _cases import PERCELL_COSTS, weak_map  # noqa: E402
from _peers import write_r_cost_script  # noqa: E402

BIN = Path(sys.executable).parent
CELL = 10.0
ORIGIN = (500000.0, 5000000.0)
EPSG = "EPSG:32632"
# Commands run as a user's do: byte-compiled modules cached (the first of the runs writes them).
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def write_inputs(size: int, tmp: str) -> dict:
    import rasterio
    from rasterio.transform import from_origin

    labels = weak_map(size)
    friction = np.asarray(PERCELL_COSTS, dtype=np.float32)[labels]  # cost of crossing a cell
    transform = from_origin(*ORIGIN, CELL, CELL)
    profile = dict(driver="GTiff", width=size, height=size, count=1, crs=EPSG,
                   transform=transform, tiled=True, blockxsize=256, blockysize=256)
    paths = {"friction": os.path.join(tmp, "friction.tif"), "labels": os.path.join(tmp, "labels.tif"),
             "legend": os.path.join(tmp, "legend.yaml")}
    with rasterio.open(paths["friction"], "w", dtype="float32", **profile) as dst:
        dst.write(friction, 1)
    with rasterio.open(paths["labels"], "w", dtype="uint8", **profile) as dst:
        dst.write(labels.astype(np.uint8), 1)
    with open(paths["legend"], "w") as fh:
        fh.write("units:\n" + "".join(
            f"  - {{value: {v}, name: u{v}, anisotropy: isotropic, cost: {c / CELL!r}}}\n"
            for v, c in enumerate(PERCELL_COSTS) if v))
    start, goal = (size // 3, size // 4), (size - 1, size - 1)   # (col, row) pixels
    paths["start"], paths["goal"] = start, goal
    paths["start_xy"] = transform * (start[0] + 0.5, start[1] + 0.5)
    return paths


def timed(argv, cwd) -> tuple[float, float]:
    """Wall seconds and peak RSS (MB) of one whole process."""
    report = os.path.join(cwd, "time.txt")
    t0 = time.perf_counter()
    done = subprocess.run(["/usr/bin/time", "-o", report, "-f", "%M", *argv], cwd=cwd,
                          capture_output=True, text=True, env=ENV)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"{argv[0]}: {(done.stderr or done.stdout).strip()[-400:]}")
    with open(report) as fh:
        return wall, int(fh.read().split()[-1]) / 1024.0


def grass_command(paths, tmp) -> list:
    script = os.path.join(tmp, "grass.sh")
    write_r_cost_script(script, *paths["start_xy"])
    return [shutil.which("grass"), "--tmp-location", EPSG, "--exec", "bash", script]


def anisonav_command(paths, surface: bool) -> list:
    common = ["--pixel", "--start", "%d,%d" % paths["start"], "--goal", "%d,%d" % paths["goal"],
              "-n", "8", "--no-refine", "--no-relax"]
    if surface:
        return [str(BIN / "anisonav"), "-q", "plan", "friction.tif", "--cost-surface",
                "--friction-per-cell", *common, "--cost-raster", "surface-cost.tif",
                "-o", "surface.geojson"]
    return [str(BIN / "anisonav"), "-q", "plan", "labels.tif", "-l", "legend.yaml", *common,
            "--cost-raster", "labels-cost.tif", "-o", "labels.geojson"]


def largest_difference(tmp) -> float:
    import rasterio

    with rasterio.open(os.path.join(tmp, "cost.tif")) as a, \
            rasterio.open(os.path.join(tmp, "surface-cost.tif")) as b:
        theirs, ours = a.read(1), b.read(1).astype(np.float64)
    return float(np.max(np.abs(ours - theirs) / np.maximum(np.abs(theirs), 1e-300)))


def measure(size: int, repeat: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="anisonav-grass-bench-") as tmp:
        paths = write_inputs(size, tmp)
        commands = {"surface": anisonav_command(paths, True),
                    "labels": anisonav_command(paths, False)}
        if shutil.which("grass"):
            commands["grass"] = grass_command(paths, tmp)
        best = {name: (float("inf"), 0.0) for name in commands}
        module = float("inf")
        for _ in range(repeat):
            for name, argv in commands.items():
                wall, rss = timed(argv, tmp)
                if wall < best[name][0]:
                    best[name] = (wall, rss)
                if name == "grass":
                    with open(os.path.join(tmp, "times.txt")) as fh:
                        a, b = (float(v) for v in fh.read().split())
                    module = min(module, b - a)
        out = {"size": size, **{name: best[name] for name in best}}
        if "grass" in commands:
            out["module"] = module
            out["max_rel"] = largest_difference(tmp)
        return out


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def table(rows, start_load, end_load) -> str:
    lines = ["# Whole commands against GRASS `r.cost`", "",
             f"`python bench/grass_bench.py`, {time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores; "
             f"load average (1, 5, 15 min) at start {start_load}, at the end {end_load}. Best of "
             "the runs, wall seconds of the whole process; peak RSS in MB. 8 neighbours, "
             "friction per cell (r.cost's), 10 m cells.", "",
             "| size | GRASS whole (r.cost alone) | anisonav `--cost-surface` | ÷ GRASS | labels + "
             "legend | surface ÷ labels | RSS GRASS / surface / labels (MB) | surface − labels, "
             "bytes per cell | largest relative difference to r.cost |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        n = r["size"] ** 2
        surface, labels = r["surface"], r["labels"]
        extra = (surface[1] - labels[1]) * 1024 * 1024 / n
        if "grass" in r:
            grass = f"{r['grass'][0]:.2f} ({r['module']:.2f})"
            ratio = f"{surface[0] / r['grass'][0]:.2f}"
            rss = f"{r['grass'][1]:.0f} / {surface[1]:.0f} / {labels[1]:.0f}"
            diff = f"{r['max_rel']:.1e}"
        else:
            grass, ratio, diff = "not installed", "", ""
            rss = f"– / {surface[1]:.0f} / {labels[1]:.0f}"
        lines.append(f"| {r['size']}² | {grass} | {surface[0]:.2f} | {ratio} | {labels[0]:.2f} | "
                     f"{surface[0] / labels[0]:.2f} | {rss} | {extra:.1f} | {diff} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[500, 1000, 2000, 4000])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default=str(HERE / "GRASS.md"))
    args = ap.parse_args(argv)
    start_load = load()
    rows = [measure(size, args.repeat) for size in args.sizes]
    text = table(rows, start_load, load())
    print(text)
    Path(args.out).write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
