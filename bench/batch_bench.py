"""Benchmark of `anisonav batch` (issue 6): 100 queries over 10 maps of 500 × 500 cells.

* the loop: the same queries as separate `anisonav plan` processes, one after the other (all 100,
  unless they exceed --loop-budget seconds: then the calls made, taken across all maps, are
  extrapolated to 100, and the report says so);
* `anisonav batch jobs.csv -j 1` and `-j 2` (and `--scheduler local -j 2` when Dask is installed);
* a check that every batch output is byte for byte the loop's.

Writes bench/BATCH.md (machine, date, numbers).  Usage::

    python bench/batch_bench.py [--loop-budget 300] [--keep DIR] [--out bench/BATCH.md]
"""
from __future__ import annotations

import argparse
import csv
import datetime
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
ANISONAV = str(Path(sys.executable).parent / "anisonav")
MAPS, QUERIES_PER_MAP, SIZE = 10, 10, 500
TARGET = 5.0

LEGEND = """\
# Benchmark terrain: a hillside meadow (strong), roads climbing it NE (strong, gaining downhill),
# ploughed fields (weak), orchards (isotropic) and ponds (impassable).
units:
  - value: 1
    name: meadow
    colour: "#8fbf5a"
    anisotropy: strong
    eigenvalues: [50, 3]
    azimuth: 0
  - value: 2
    name: road
    colour: "#6e6e6e"
    anisotropy: strong
    eigenvalues: [5, -3]
    azimuth: 45
  - value: 3
    name: field
    colour: "#c8a064"
    anisotropy: weak
    eigenvalues: [9, 25]
    azimuth: 30
  - value: 4
    name: orchard
    colour: "#3c7a3c"
    anisotropy: isotropic
    eigenvalue: 20
  - value: 5
    name: pond
    colour: "#4a7fc1"
    impassable: true
nodata: impassable
"""


def make_map(seed: int) -> np.ndarray:
    """A 500 × 500 label raster: meadow, a few NE roads, fields, orchards, ponds."""
    rng = np.random.default_rng(seed)
    a = np.ones((SIZE, SIZE), dtype=np.uint8)
    rows, cols = np.mgrid[0:SIZE, 0:SIZE]
    for _ in range(rng.integers(4, 8)):  # fields and orchards: rectangles
        r, c = rng.integers(0, SIZE - 60, 2)
        h, w = rng.integers(30, 120, 2)
        a[r:r + h, c:c + w] = rng.choice([3, 4])
    for _ in range(rng.integers(2, 5)):  # roads: 3 cells wide, running SW → NE
        offset = rng.integers(-SIZE // 2, SIZE // 2)
        a[np.abs((SIZE - 1 - rows) - cols - offset) <= 2] = 2
    for _ in range(rng.integers(3, 7)):  # ponds: discs
        r, c = rng.integers(40, SIZE - 40, 2)
        radius = rng.integers(8, 30)
        a[(rows - r) ** 2 + (cols - c) ** 2 <= radius ** 2] = 5
    return a


def write_map(path: Path, labels: np.ndarray) -> None:
    import rasterio
    from rasterio.transform import from_origin

    with rasterio.open(path, "w", driver="GTiff", height=SIZE, width=SIZE, count=1,
                       dtype="uint8", crs="EPSG:32632", nodata=255,
                       transform=from_origin(640000.0, 4935000.0, 10.0, 10.0)) as dst:
        dst.write(labels, 1)


def queries(labels: np.ndarray, seed: int) -> list:
    """5 starts × 2 goals, random passable cells (pixel COL,ROW)."""
    rng = np.random.default_rng(1000 + seed)
    free = np.argwhere(labels != 5)

    def cell():
        r, c = free[rng.integers(len(free))]
        return f"{c},{r}"

    out = []
    for _ in range(QUERIES_PER_MAP // 2):
        start = cell()
        out += [(start, cell()), (start, cell())]
    return out


def machine() -> dict:
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()

    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, text=True,
                                capture_output=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               text=True, capture_output=True).stdout.strip()
        commit += " (with uncommitted changes)" if dirty else ""
    except OSError:
        commit = "unknown"
    return {"cpu": cpu, "cores": os.cpu_count(), "usable": usable,
            "python": platform.python_version(), "numpy": np.__version__,
            "os": f"{platform.system()} {platform.release()}",
            "commit": commit,
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}


def timed(args, **kwargs) -> float:
    t0 = time.perf_counter()
    result = subprocess.run(args, capture_output=True, text=True, **kwargs)
    elapsed = time.perf_counter() - t0
    if result.returncode not in (0,):
        raise SystemExit(f"{' '.join(map(str, args))} failed ({result.returncode}):\n"
                         f"{result.stderr}")
    return elapsed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--loop-budget", type=float, default=300.0,
                        help="seconds the loop of `anisonav plan` calls may take before the rest "
                             "is extrapolated (at least 20 calls are made)")
    parser.add_argument("--keep", metavar="DIR", help="work in DIR and keep it")
    parser.add_argument("--out", default=str(HERE / "BATCH.md"))
    args = parser.parse_args(argv)

    if args.keep:
        work = Path(args.keep)
        if work.exists() and any(work.iterdir()):
            raise SystemExit(f"{work}: not empty")
    else:
        work = Path(tempfile.mkdtemp(prefix="anisonav-batch-bench-"))
    (work / "maps").mkdir(parents=True)
    (work / "legend.yaml").write_text(LEGEND)
    jobs = []
    for m in range(MAPS):
        labels = make_map(m)
        write_map(work / "maps" / f"map{m}.tif", labels)
        for q, (start, goal) in enumerate(queries(labels, m)):
            jobs.append({"id": f"m{m}-q{q}", "raster": f"maps/map{m}.tif", "start": start,
                         "goal": goal, "coords": "pixel"})
    with open(work / "jobs.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(jobs[0]))
        writer.writeheader()
        writer.writerows(jobs)
    legend = str(work / "legend.yaml")
    print(f"work directory {work}: {MAPS} maps of {SIZE}×{SIZE}, {len(jobs)} queries", flush=True)

    # Warm the OS's file cache (not timed), then the cost of one trivial `anisonav plan` call.
    first = jobs[0]
    plan = [ANISONAV, "plan", str(work / first["raster"]), "--legend", legend, "--pixel"]
    warm = timed(plan + ["--start", first["start"], "--goal", first["goal"], "-o",
                         str(work / "warm.geojson")])
    trivial = min(timed(plan + ["--start", first["start"], "--goal", first["start"], "-o",
                                str(work / "trivial.geojson")]) for _ in range(3))
    print(f"warm-up call {warm:.2f} s; a trivial plan call (start = goal) {trivial:.2f} s",
          flush=True)

    # The loop: interleaved across maps, so that a partial loop is representative.
    order = [jobs[m * QUERIES_PER_MAP + q] for q in range(QUERIES_PER_MAP) for m in range(MAPS)]
    (work / "loop").mkdir()
    loop_times = []
    t_loop = time.perf_counter()
    for job in order:
        loop_times.append(timed([ANISONAV, "plan", str(work / job["raster"]), "--legend", legend,
                                 "--pixel", "--start", job["start"], "--goal", job["goal"],
                                 "-o", str(work / "loop" / f"{job['id']}.geojson")]))
        if len(loop_times) >= 20 and time.perf_counter() - t_loop > args.loop_budget:
            break
    done = len(loop_times)
    loop_total = sum(loop_times) * len(jobs) / done
    print(f"loop: {done} calls in {sum(loop_times):.1f} s"
          + (f", extrapolated to {len(jobs)}: {loop_total:.1f} s" if done < len(jobs) else ""),
          flush=True)

    runs = {}
    for label, extra in (("-j 1", ["-j", "1"]), ("-j 2", ["-j", "2"])):
        out = work / f"batch{extra[-1]}"
        runs[label] = timed([ANISONAV, "batch", str(work / "jobs.csv"), "--legend", legend,
                             "-o", str(out)] + extra)
        print(f"batch {label}: {runs[label]:.1f} s", flush=True)
    try:
        import distributed  # noqa: F401

        runs["--scheduler local -j 2"] = timed(
            [ANISONAV, "batch", str(work / "jobs.csv"), "--legend", legend, "-o",
             str(work / "dask"), "--scheduler", "local", "-j", "2"])
        print(f"batch --scheduler local -j 2: {runs['--scheduler local -j 2']:.1f} s", flush=True)
    except ImportError:
        pass

    # Same bytes as the loop, whatever the execution.
    mismatches = 0
    for job in order[:done]:
        ref = (work / "loop" / f"{job['id']}.geojson").read_bytes()
        for out in ("batch1", "batch2") + (("dask",) if "--scheduler local -j 2" in runs else ()):
            mismatches += (work / out / f"{job['id']}.geojson").read_bytes() != ref
    with open(work / "batch1" / "batch-report.csv", newline="") as fh:
        report = list(csv.DictReader(fh))
    methods = sorted({r["method"] for r in report})
    failed = [r for r in report if r["status"] != "ok"]
    search = sum(float(r["time"]) for r in report)

    mach = machine()
    speed1 = loop_total / runs["-j 1"]
    speed2 = loop_total / runs["-j 2"]
    lines = [
        "# `anisonav batch` benchmark",
        "",
        f"Written by `bench/batch_bench.py` on {mach['date']} (commit {mach['commit']}).",
        "",
        "| machine | |",
        "|---|---|",
        f"| CPU | {mach['cpu']} |",
        f"| cores | {mach['cores']} ({mach['usable']} usable) |",
        f"| OS | {mach['os']} |",
        f"| Python, numpy | {mach['python']}, {mach['numpy']} |",
        "",
        f"**Workload**: {len(jobs)} queries over {MAPS} maps of {SIZE} × {SIZE} cells (EPSG:32632,"
        " 10 m; meadow, NE roads with gains, weak fields, orchards, ponds), 5 starts × 2 goals per"
        " map at random passable cells, default options (32 neighbours, `segment`, `exact`), "
        f"GeoJSON only. Search method: {', '.join(methods)}.",
        "",
        "| run | wall time | per query | vs the loop |",
        "|---|---:|---:|---:|",
        f"| {len(jobs)} × `anisonav plan` (separate processes, one after the other) | "
        f"{loop_total:.1f} s{'*' if done < len(jobs) else ''} | {loop_total / len(jobs):.3f} s | 1× |",
    ]
    for label, seconds in runs.items():
        lines.append(f"| `anisonav batch jobs.csv {label}` | {seconds:.1f} s | "
                     f"{seconds / len(jobs):.3f} s | **{loop_total / seconds:.1f}×** |")
    lines += [""]
    if done < len(jobs):
        lines += [f"\\* {done} of the {len(jobs)} `plan` calls were run (taken across all the maps)"
                  f" in {sum(loop_times):.1f} s and extrapolated to {len(jobs)}.", ""]
    lines += [
        f"* Target: batch ≥ {TARGET:g}× faster than the loop: **{'met' if speed1 >= TARGET else 'NOT met'}**"
        f" with `-j 1` ({speed1:.1f}×), {'met' if speed2 >= TARGET else 'not met'} with `-j 2`"
        f" ({speed2:.1f}×).",
        f"* `-j 2` vs `-j 1`: {runs['-j 1'] / runs['-j 2']:.2f}× on {mach['usable']} usable cores"
        " (worker start-up included).",
        f"* One `anisonav plan` call costs {trivial:.2f} s before any search (start = goal: "
        "interpreter, imports, raster, legend, graph); the batch pays"
        f" this once. Its jobs' own time (points, search, outputs) sums to {search:.1f} s.",
        f"* Outputs: {'every' if not mismatches else 'NOT every'} batch GeoJSON is byte for byte"
        f" the loop's ({done} queries × {len(runs)} runs compared, {mismatches} differ);"
        f" {len(failed)} job(s) failed.",
        "* Queries from one start share a search only when the paths cannot change (`auto`)"
        + (": with A* on these maps, each query has its own search." if methods == ["astar"]
           else "."),
        "",
    ]
    Path(args.out).write_text("\n".join(lines))
    print(f"wrote {args.out}")
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)
    return 0 if not mismatches and not failed else 1


if __name__ == "__main__":
    raise SystemExit(main())
