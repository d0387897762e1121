"""Point-to-point search at scale (issue 16): coarse bounds vs the margin heuristic.

Usage::

    .venv/bin/python bench/scale_bench.py              # both rows, rewrites the section of RESULTS.md
    .venv/bin/python bench/scale_bench.py --size 4000 --big 20000 --no-write   # a smaller run

Rows:

* **(S1)** a 10,000² road-grid map in memory, corner to corner: today's A* (heuristic
  ``margin``) and the coarse-bounded A* (``coarse``; also with the blocks of 32 cells it had
  on every map before, ``--no-large-blocks`` skips that row), each in a subprocess of its own
  (time, peak RSS, share of cells closed), same optimal cost required.
* **(S2)** a 50,000² tiled, deflate-compressed GeoTIFF written here window by window, two
  points 2,000 cells apart: :func:`anisonav.app.windowed.plan_on_windows` (time, peak RSS, cells
  read and closed).  Today's search would read the whole raster (2.5·10⁹ cells, 13 bytes each in
  the search alone): it does not fit; it is run instead on the final window with the margin
  heuristic, to check the cost.

The map: parcels of 200 × 200 cells of three dear units (a meadow, weak vines, a forest), small
lakes (impassable), and 4-cell roads every 1,000 cells (cost 1 per metre against 3–4).
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import time

import numpy as np
from _jobs import run_job

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
RESULTS = os.path.join(HERE, "RESULTS.md")
BEGIN, END = "<!-- scale:begin -->", "<!-- scale:end -->"

LEGEND = """\
units:
  - {value: 1, name: road, anisotropy: isotropic, eigenvalue: 1}
  - {value: 2, name: meadow, anisotropy: isotropic, eigenvalue: 9}
  - {value: 3, name: vines, anisotropy: weak, eigenvalues: [16, 9], azimuth: 120}
  - {value: 4, name: forest, anisotropy: isotropic, eigenvalue: 16}
  - {value: 5, name: lake, impassable: true}
"""
PARCEL, ROAD_EVERY, ROAD_WIDTH, ROAD_OFFSET = 200, 1000, 4, 500


def labels(row0, row1, col0, col1):
    """The map's labels on rows row0:row1, columns col0:col1 (any window: no global array)."""
    rows = np.arange(row0, row1)
    cols = np.arange(col0, col1)
    pr, pc = rows // PARCEL, cols // PARCEL
    ur, ir = np.unique(pr, return_inverse=True)
    uc, ic = np.unique(pc, return_inverse=True)
    hp = ((ur[:, None] * 7919 + uc[None, :] * 104729 + 12345) % 1009).astype(np.uint16)
    h = hp[ir][:, ic]  # per parcel, expanded: 2 bytes a cell
    out = (2 + h % 3).astype(np.uint8)
    inner_r = np.abs(rows % PARCEL - PARCEL / 2) < PARCEL / 2 - 40
    inner_c = np.abs(cols % PARCEL - PARCEL / 2) < PARCEL / 2 - 40
    lake = (h % 23 == 0) & inner_r[:, None] & inner_c[None, :]
    out[lake] = 5
    road_r = (rows - ROAD_OFFSET) % ROAD_EVERY < ROAD_WIDTH
    road_c = (cols - ROAD_OFFSET) % ROAD_EVERY < ROAD_WIDTH
    out[road_r, :] = 1
    out[:, road_c] = 1
    return out


def peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# ----------------------------------------------------------------------------- jobs
def job_memory(params):
    """S1: plan corner to corner on the in-memory map with one heuristic."""
    from anisonav import Planner, compile_field, parse_legend

    n = params["size"]
    if params.get("large_blocks"):  # k = 32 on every map (the block size before 3,000 cells)
        from anisonav.search.astar import coarse

        coarse.LONG_SIDE = 1 << 62
    if params.get("no_helper"):  # one core: the coarse bounds priced by the search itself
        from anisonav.search.astar import corridor

        corridor.helper_cores = lambda: False
    legend = parse_legend(LEGEND)
    t0 = time.perf_counter()
    field = compile_field(labels(0, n, 0, n), legend)
    made = time.perf_counter() - t0
    start, goal = (2, 2), (n - 3, n - 3)
    warm = compile_field(labels(0, 300, 0, 300), legend)
    plan = _plan
    warm_planner = Planner(warm, 32, heuristic=params["heuristic"])
    plan(warm_planner, (2, 2), (297, 297))  # warm the caches and the imports
    planner = Planner(field, 32, heuristic=params["heuristic"])
    before = peak_mb()
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    cpu0 = time.process_time()
    result = plan(planner, start, goal)
    seconds = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    stats = result.stats
    return {"seconds": seconds, "cpu": cpu, "cost": result.paths[0].cost,
            "graph_cost": result.paths[0].graph_cost, "settled": result.settled,
            "cells": n * n, "peak_mb": peak_mb(), "before_mb": before, "field_seconds": made,
            "load": load, "stages": stats.elapsed if stats else None,
            "block": stats.block if stats else None,
            "priced_ahead": stats.priced_ahead if stats else 0}


def _plan(planner, start, goal):
    return planner.plan(start, [goal])


def write_tiff(path, n, tile=512, strip=1024):
    import rasterio
    from affine import Affine

    profile = dict(driver="GTiff", width=n, height=n, count=1, dtype="uint8", tiled=True,
                   blockxsize=tile, blockysize=tile, compress="deflate", crs="EPSG:32632",
                   transform=Affine(10, 0, 400000, 0, -10, 5200000), BIGTIFF="YES")
    from rasterio.windows import Window

    with rasterio.open(path, "w", **profile) as dst:
        for r0 in range(0, n, strip):
            r1 = min(r0 + strip, n)
            dst.write(labels(r0, r1, 0, n)[None], window=Window(0, r0, n, r1 - r0))


def warm_windowed(legend, tmp):
    """Compile (or load) every kernel a windowed plan runs, outside the timing: a small plan."""
    from anisonav.app.windowed import plan_on_windows

    path = os.path.join(tmp, "warm.tif")
    write_tiff(path, 1200, tile=256, strip=1200)
    for ellipse in (True, False):
        plan_on_windows(path, legend, (450, 450), [(800, 780)], ellipse=ellipse)


def job_windowed(params):
    """S2: a windowed plan on the big GeoTIFF (``ellipse`` False: growing windows, as before)."""
    import tempfile

    from anisonav import Planner, parse_legend
    from anisonav.app.windowed import plan_on_windows
    from anisonav.field import compile_field
    from anisonav.io.windows import WindowedRaster

    legend = parse_legend(LEGEND)
    start, goal = tuple(params["start"]), tuple(params["goal"])
    with tempfile.TemporaryDirectory(prefix="anisonav-warm-") as tmp:
        warm_windowed(legend, tmp)
    before = peak_mb()
    t0 = time.perf_counter()
    cpu0 = time.process_time()
    out = plan_on_windows(params["path"], legend, start, [goal], max_memory=int(1.5e9),
                        ellipse=params.get("ellipse", True))
    seconds = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    peak = peak_mb()
    w = out.window
    rec = {"seconds": seconds, "cpu": cpu, "cost": out.result.paths[0].cost,
           "graph_cost": out.result.paths[0].graph_cost, "peak_mb": peak,
           "before_mb": before, "settled": out.result.settled, "window": list(w.shape),
           "windows": out.windows, "cells_read": out.cells_read, "certified": out.certified,
           "certificate": out.certificate, "elapsed": out.elapsed,
           "corridor": out.result.stats.corridor if out.result.stats else None}
    if params.get("check", True):
        with WindowedRaster(params["path"]) as raster:
            field = compile_field(raster.read(w), legend, transform=raster.window_transform(w),
                                  crs=raster.crs)
        margin = Planner(field, 32, heuristic="margin").plan(
            (start[0] - w.row0, start[1] - w.col0), [(goal[0] - w.row0, goal[1] - w.col0)])
        rec.update(margin_cost=margin.paths[0].graph_cost, margin_settled=margin.settled,
                   margin_seconds=margin.elapsed)
    return rec


JOBS = {"memory": job_memory, "windowed": job_windowed}


def run(job, params):
    return run_job(__file__, [job, json.dumps(params)], f"{job} {params}")


def rel(a, b):
    return abs(a - b) / max(abs(a), abs(b), 1e-300)


def report(n, big, s_margin, s_coarse, s_win, s_grow, load, when, tiff, s_large=None,
           s_alone=None):
    lines = [BEGIN, "", f"## Point-to-point at scale (issue 16; `bench/scale_bench.py`, {when})",
             "",
             "Road-grid map (parcels of 200² cells of a meadow (3 per metre), weak vines "
             "[16, 9] (3–4) and a forest (4), lakes, 4-cell roads (1) every 1,000 cells), "
             "32 neighbours, `segment`. "
             f"Load average (1, 5, 15 min) at start / end: {load[0]} / {load[1]} on 2 cores, "
             "shared with other sessions: wall times are inflated accordingly (the CPU "
             "seconds of the process say how much of it was this run's), ratios within "
             "the run are what counts. Costs are the refined paths' (which may differ by 1e-5 "
             "where several graph paths tie, as they do on a road grid); exactness is checked "
             "on the graph costs. Each row is one subprocess (kernels compiled or loaded "
             "from numba's cache before the timing); peak RSS of the whole process.", "",
             "| row | query | search | seconds | CPU seconds | peak RSS | cells closed | cost |",
             "|---|---|---|---:|---:|---:|---:|---:|"]

    def row(tag, query, name, rec, cells):
        if "error" in rec:
            lines.append(f"| {tag} | {query} | {name} | failed: {rec['error']} | | | | |")
            return
        lines.append(f"| {tag} | {query} | {name} | {rec['seconds']:.2f} | {rec['cpu']:.2f} | "
                     f"{rec['peak_mb'] / 1e3:.2f} GB | {rec['settled'] / cells:.1%} | "
                     f"{rec['cost']:.6f} |")

    def win_row(tag, query, name, rec):
        if "error" in rec:
            lines.append(f"| {tag} | {query} | {name} | failed: {rec['error']} | | | | |")
            return
        wr, wc = rec["window"]
        lines.append(
            f"| {tag} | {query} | {name} | {rec['seconds']:.2f} | {rec['cpu']:.2f} | "
            f"{rec['peak_mb'] / 1e3:.2f} GB"
            f" | {rec['settled'] / (wr * wc):.1%} of the {wc:,} × {wr:,} window "
            f"({rec['settled'] / big ** 2:.4%} of the raster) | {rec['cost']:.6f} |")

    q1 = f"{n:,}², corner to corner"
    row("(S1)", q1, "today (the issue's baseline): A*, margin heuristic (bucket queue); the default on maps under 2,000,000 cells", s_margin, n * n)
    row("(S1)", q1, "A*, coarse bounds (k = "
        f"{s_coarse.get('block', '?')}, bucket queue)", s_coarse, n * n)
    if s_alone is not None:
        row("(S1)", q1, "the same without the second thread (the search prices every bound "
            "itself, as on one core)", s_alone, n * n)
    if s_large is not None:
        row("(S1)", q1, "A*, coarse bounds, blocks of 32 on every map (k = "
            f"{s_large.get('block', '?')}, as before)", s_large, n * n)
    q2 = f"{big:,}² tiled GeoTIFF ({tiff}), 2 points 2,000 cells apart"
    win_row("(S2)", q2, "windowed: first window's upper bound, then the ellipse window", s_win)
    win_row("(S2)", "the same", "windowed: growing windows (band certificate), as before",
            s_grow)
    lines.append(f"| (S2) | the same | today: whole raster read, A* margin | does not fit: "
                 f"{big ** 2 * 14 / 1e9:.0f} GB for field + search | | | | |")
    lines += ["", "| check | value | target | |", "|---|---:|---:|---|"]
    if "error" not in s_coarse and "error" not in s_margin:
        lines.append(f"| (S1) coarse / today, time | {s_coarse['seconds'] / s_margin['seconds']:.2f}"
                     " | < 1 | " + ("**met**" if s_coarse['seconds'] < s_margin['seconds']
                                     else "not met") + " |")
        lines.append(f"| (S1) coarse / today, CPU time | {s_coarse['cpu'] / s_margin['cpu']:.2f}"
                     " | | |")
        lines.append(f"| (S1) coarse, time | {s_coarse['seconds']:.1f} s (CPU "
                     f"{s_coarse['cpu']:.1f} s) | ≤ 15 s | "
                     f"{'**met**' if s_coarse['seconds'] <= 15 else 'not met'} |")
        share = s_coarse['settled'] / n ** 2
        lines.append(f"| (S1) coarse, cells closed | {share:.1%} | ≤ 30 % | "
                     f"{'**met**' if share <= 0.3 else 'not met'} |")
        d = rel(s_coarse['graph_cost'], s_margin['graph_cost'])
        lines.append(f"| (S1) graph cost, relative difference to today's | {d:.1e} | ≤ 1e-9 | "
                     f"{'**met**' if d <= 1e-9 else 'not met'} |")
        if s_coarse.get("stages"):
            st = s_coarse["stages"]
            lines.append(f"| (S1) coarse stages: coarse bounds / fine search (wall) | "
                         f"{st['coarse']:.2f} s / {st['search']:.2f} s | | |")
            lines.append(f"| (S1) fine search, wall time per closed cell, coarse / today | "
                         f"{st['search'] / s_coarse['settled'] * 1e9:.0f} ns"
                         f" / {s_margin['seconds'] / s_margin['settled'] * 1e9:.0f} ns | | |")
            lines.append(f"| (S1) coarse bounds priced by the second thread | "
                         f"{s_coarse.get('priced_ahead', 0) / 1e6:.1f} M cells "
                         f"({s_coarse.get('priced_ahead', 0) / s_coarse['settled']:.1f} × the "
                         "cells closed) | | its CPU time is in the row's CPU seconds |")
        if s_alone is not None and "error" not in s_alone:
            lines.append(f"| (S1) coarse, with / without the second thread, time | "
                         f"{s_coarse['seconds'] / s_alone['seconds']:.2f} | | without: "
                         f"{s_alone['seconds']:.1f} s, fine search "
                         f"{s_alone['stages']['search']:.2f} s, peak RSS "
                         f"{s_alone['peak_mb'] / 1e3:.2f} GB |")
        if s_large is not None and "error" not in s_large:
            d = rel(s_large['graph_cost'], s_margin['graph_cost'])
            lines.append(f"| (S1) coarse, k = {s_coarse.get('block')} / k = "
                         f"{s_large.get('block')}, time | {s_coarse['seconds'] / s_large['seconds']:.2f}"
                         f" (cells closed {s_coarse['settled'] / s_large['settled']:.2f}) | | "
                         f"k = {s_large.get('block')}: {s_large['seconds']:.1f} s, graph cost "
                         f"{d:.1e} from today's |")
            if s_large.get("stages"):
                st = s_large["stages"]
                lines.append(f"| (S1) k = {s_large.get('block')} stages: coarse bounds / fine "
                             f"search (wall) | {st['coarse']:.2f} s / {st['search']:.2f} s | | |")
        lines.append(f"| (S1) field compilation, 10,000² labels (not timed in the rows) | "
                     f"{s_coarse['field_seconds']:.1f} s | | |")
    if "error" not in s_win:
        lines.append(f"| (S2) windowed, time | {s_win['seconds']:.2f} s | ≤ 5 s | "
                     f"{'**met**' if s_win['seconds'] <= 5 else 'not met'} |")
        lines.append(f"| (S2) windowed, peak RSS | {s_win['peak_mb'] / 1e3:.2f} GB | ≤ 1.5 GB | "
                     f"{'**met**' if s_win['peak_mb'] <= 1500 else 'not met'} |")
        d = rel(s_win['graph_cost'], s_win['margin_cost'])
        lines.append(f"| (S2) graph cost vs today's search on the final window | {d:.1e} | ≤ 1e-9 | "
                     f"{'**met**' if d <= 1e-9 else 'not met'} |")
        if "error" not in s_grow:
            d = rel(s_win['graph_cost'], s_grow['graph_cost'])
            lines.append(f"| (S2) graph cost, ellipse vs growing windows | {d:.1e} | ≤ 1e-9 | "
                         f"{'**met**' if d <= 1e-9 else 'not met'} |")
            lines.append(f"| (S2) time, ellipse / growing windows | "
                         f"{s_win['seconds'] / s_grow['seconds']:.2f} | | |")
        el = s_win["elapsed"]
        lines.append(f"| (S2) stages: read + compile / upper bound / exact search | "
                     f"{el['read']:.2f} s / {el['upper']:.2f} s / {el['search']:.2f} s | | |")
        lines.append(f"| (S2) windows read / label cells read | {s_win['windows']} / "
                     f"{s_win['cells_read']:,} | | certificate: {s_win['certificate']} |")
        if "error" not in s_grow:
            lines.append(f"| (S2) growing windows: windows / label cells read | "
                         f"{s_grow['windows']} / {s_grow['cells_read']:,} | | certificate: "
                         f"{s_grow['certificate']} |")
    lines += ["", END]
    return "\n".join(lines)


def write_section(text, path=RESULTS):
    old = open(path).read() if os.path.exists(path) else ""
    if BEGIN in old and END in old:
        new = old[:old.index(BEGIN)] + text + old[old.index(END) + len(END):]
    else:
        new = old.rstrip("\n") + "\n\n" + text + "\n"
    with open(path, "w") as fh:
        fh.write(new)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--job", nargs=2, metavar=("NAME", "PARAMS"))
    ap.add_argument("--size", type=int, default=10000)
    ap.add_argument("--big", type=int, default=50000)
    ap.add_argument("--tiff", default=None, help="Where to write the big GeoTIFF (default: "
                    "a temporary directory; it is removed afterwards).  An existing file is "
                    "reused (writing 50,000² takes minutes), and kept.")
    ap.add_argument("--no-write", action="store_true", help="Print, do not update RESULTS.md.")
    ap.add_argument("--no-windowed", action="store_true", help="Only the S1 rows (no RESULTS.md).")
    ap.add_argument("--no-large-blocks", action="store_true",
                    help="Skip the row of the coarse bounds with blocks of 32 cells.")
    args = ap.parse_args(argv)
    if args.job:
        print(json.dumps(JOBS[args.job[0]](json.loads(args.job[1]))))
        return
    import datetime
    import tempfile

    load0 = " ".join(f"{x:.2f}" for x in os.getloadavg())
    s_coarse = run("memory", {"size": args.size, "heuristic": "coarse"})
    s_alone = run("memory", {"size": args.size, "heuristic": "coarse", "no_helper": True})
    s_large = None if args.no_large_blocks else run(
        "memory", {"size": args.size, "heuristic": "coarse", "large_blocks": True})
    s_margin = run("memory", {"size": args.size, "heuristic": "margin"})
    if args.no_windowed:
        print(json.dumps({"margin": s_margin, "coarse": s_coarse, "alone": s_alone,
                          "large": s_large}, indent=1))
        return
    tmp = tempfile.mkdtemp(prefix="anisonav-scale-")
    path = args.tiff or os.path.join(tmp, "big.tif")
    t0 = time.perf_counter()
    if not os.path.exists(path):
        write_tiff(path, args.big)
    made = time.perf_counter() - t0
    size = os.path.getsize(path)
    c = args.big // 2
    points = {"path": path, "start": [c - 700, c - 700], "goal": [c + 714, c + 714]}
    s_win = run("windowed", points)
    s_grow = run("windowed", dict(points, ellipse=False, check=False))
    if not args.tiff:
        os.remove(path)
    os.rmdir(tmp)
    load1 = " ".join(f"{x:.2f}" for x in os.getloadavg())
    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    tiff = f"{size / 1e6:.0f} MB, tiles 512², deflate" + (
        f", written by windows in {made:.0f} s" if made > 1 else "")
    text = report(args.size, args.big, s_margin, s_coarse, s_win, s_grow, (load0, load1),
                  when, tiff, s_large, s_alone)
    print(text)
    if not args.no_write:
        write_section(text)


if __name__ == "__main__":
    main()
