"""Benchmark (issue 29): `anisonav batch` on 100 small jobs (20 maps of 60 × 60 cells × 5
queries, ~0.1 s each), `-j 1` against `-j 2`, alternated, each run a fresh process.

Writes bench/BATCH_SMALL.md: the machine, its load average before and after, every run's wall
time, the medians.  Usage::

    python bench/batch_small_bench.py [--runs 3] [--out bench/BATCH_SMALL.md]
"""
from __future__ import annotations

import argparse
import csv
import datetime
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ANISONAV = str(Path(sys.executable).parent / "anisonav")
MAPS, QUERIES, SIZE = 20, 5, 60

LEGEND = """\
units:
  - {value: 1, name: meadow, anisotropy: strong, eigenvalues: [5, 1], azimuth: 30}
  - {value: 2, name: field, anisotropy: weak, eigenvalues: [2, 8], azimuth: 100}
  - {value: 3, name: pond, impassable: true}
"""


def make(folder: Path) -> Path:
    import rasterio
    from rasterio.transform import from_origin

    rng = np.random.default_rng(29)
    rows = []
    for m in range(MAPS):
        labels = np.ones((SIZE, SIZE), dtype=np.uint8)
        labels[:, SIZE // 2:] = 2
        for _ in range(3):
            r, c = rng.integers(5, SIZE - 10, size=2)
            labels[r:r + 4, c:c + 4] = 3
        path = folder / f"map{m:02d}.tif"
        with rasterio.open(path, "w", driver="GTiff", height=SIZE, width=SIZE, count=1,
                           dtype="uint8", crs="EPSG:32632",
                           transform=from_origin(500000, 5000000, 10, 10)) as dst:
            dst.write(labels, 1)
        for q in range(QUERIES):
            rows.append({"id": f"map{m:02d}-q{q}", "raster": path.name, "start": f"{q},{q}",
                         "goal": f"{SIZE - 1 - q},{SIZE - 2}", "coords": "pixel"})
    (folder / "legend.yaml").write_text(LEGEND)
    jobs = folder / "jobs.csv"
    with open(jobs, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return jobs


def run(jobs: Path, workers: int, out: Path) -> float:
    t0 = time.perf_counter()
    done = subprocess.run([ANISONAV, "-q", "batch", str(jobs), "-l", str(jobs.parent /
                          "legend.yaml"), "-o", str(out), "-j", str(workers)],
                          capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"batch -j {workers} failed: {done.stderr}")
    return seconds


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--out", default=str(HERE / "BATCH_SMALL.md"))
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        jobs = make(folder)
        run(jobs, 1, folder / "warm")  # numba's cache and the OS's file cache, once
        before = os.getloadavg()
        times = {1: [], 2: []}
        for i in range(args.runs):
            for workers in (1, 2):
                times[workers].append(run(jobs, workers, folder / f"o{workers}-{i}"))
        after = os.getloadavg()
        same = all((folder / "o1-0" / r).read_bytes() == (folder / "o2-0" / r).read_bytes()
                   for r in (p.name for p in (folder / "o1-0").glob("*.geojson")))
    median = {w: statistics.median(t) for w, t in times.items()}
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "# `anisonav batch`: 100 small jobs, `-j 1` against `-j 2`", "",
        f"Written by `bench/batch_small_bench.py` on {stamp}; {platform.processor() or 'CPU'}, "
        f"{os.cpu_count()} cores, Python {platform.python_version()}.", "",
        f"**Workload**: {MAPS} maps of {SIZE} × {SIZE} cells × {QUERIES} queries (one start "
        "each), default options, GeoJSON only; each run a fresh `anisonav -q batch` process "
        "(start-up included), `-j 1` and `-j 2` alternated.", "",
        f"Load average (1, 5, 15 min): {before[0]:.2f} {before[1]:.2f} {before[2]:.2f} before, "
        f"{after[0]:.2f} {after[1]:.2f} {after[2]:.2f} after.", "",
        "| run | wall times | median |", "|---|---|---:|",
        *(f"| `-j {w}` | {', '.join(f'{t:.2f} s' for t in times[w])} | {median[w]:.2f} s |"
          for w in (1, 2)), "",
        f"* `-j 2` / `-j 1`: {median[2] / median[1]:.2f} (below 1: faster). With `-j 2` the "
        "batch process runs units itself from the start and starts its worker only when the "
        "units left would take it more than 8 s (at a lower priority), so a short batch never "
        "waits for a worker's start-up (anisonav/batch/local.py). On a loaded machine the "
        "spread of the runs is larger than the difference; run it on a quiet one.",
        f"* Outputs of `-j 1` and `-j 2`: {'byte for byte the same' if same else 'DIFFERENT'}.",
        "",
    ]
    Path(args.out).write_text("\n".join(lines), encoding="utf-8")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
