"""The coarse bound on road grids of several spacings: cells closed and time against
the whole field's.

Usage::

    .venv/bin/python bench/roads_bench.py                 # 4000², writes bench/ROADS.md
    .venv/bin/python bench/roads_bench.py --size 2000 --out ''   # a smaller run, printed only

The map: 4-cell roads (isotropic, 1 per metre) every ``spacing`` cells across and down, the
first ``spacing / 2`` from the edge; between them one field, isotropic (3 per metre) or weakly
anisotropic (eigenvalues [16, 9] at azimuth 120: 3–4 per metre).  32 neighbours, ``segment``,
unit pixels, a plan from the NW corner to the SE corner.

Each row is one subprocess, run one after the other: the coarse-bounded A* plan
(``heuristic='coarse'``, no refinement) and then, in the same process, the whole cost-to-go
field from the same start (Dijkstra over every cell: what a plan without goal direction costs,
"the field's time"), twice in alternation, the best time of each.  A warm-up plan on a small
map first.  Reported: the share of cells the
plan closed, both times, their ratio, the coarse stage's share, the coarse bound at the start
against the exact cost (its tightness), and the plan's graph cost against the field's cost at
the goal (exactness).  Targets: ≤ 30 % of the cells closed and ≤ 0.35 × the field's time.

A last row is the control: isotropic, roads 16 cells wide every 256 cells, on the lines of the
blocks of 16 cells the coarse grid takes at this size, which block rates do not blur; the gap
to the 4-cell roads of nearly the same spacing (250) is what the blur costs.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import subprocess
import time

import numpy as np
from _jobs import run_job

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OUT = os.path.join(HERE, "ROADS.md")

ROAD = "  - {value: 1, name: road, anisotropy: isotropic, eigenvalue: 1}\n"
FIELDS = {
    "isotropic": "  - {value: 2, name: meadow, anisotropy: isotropic, eigenvalue: 9}\n",
    "weak": "  - {value: 2, name: vines, anisotropy: weak, eigenvalues: [16, 9], azimuth: 120}\n",
}
SPACINGS = (100, 250, 500, 1000)
ROAD_WIDTH = 4
#: The control: roads as wide as the blocks (16 cells on these maps) and on their lines, which
#: block rates do not blur; the gap to the 4-cell roads of the same spacing is the blur's.
CONTROL = {"spacing": 256, "field": "isotropic", "width": 16, "offset": 128}
CLOSED_TARGET, TIME_TARGET = 0.30, 0.35
RUNS = 2


def legend_text(kind: str) -> str:
    return "units:\n" + ROAD + FIELDS[kind]


def labels(n: int, spacing: int, width: int = ROAD_WIDTH, offset: int | None = None) -> np.ndarray:
    """Roads (1) ``width`` cells wide every ``spacing`` cells across and down, the first at
    ``offset`` (default ``spacing // 2``), the field (2) between them."""
    out = np.full((n, n), 2, dtype=np.uint8)
    first = spacing // 2 if offset is None else offset
    road = (np.arange(n) - first) % spacing < width
    out[road, :] = 1
    out[:, road] = 1
    return out


def job(params: dict) -> dict:
    """One row: the coarse plan, then the whole field, in this process."""
    from anisonav import Planner, compile_field, parse_legend
    from anisonav.search.astar.coarse import build_grid, coarse_bound

    n, spacing, kind = params["size"], params["spacing"], params["field"]
    legend = parse_legend(legend_text(kind))
    width, offset = params.get("width", ROAD_WIDTH), params.get("offset")
    warm = compile_field(labels(300, spacing, width, offset), legend)
    Planner(warm, 32, heuristic="coarse", refine=False).plan((2, 2), [(297, 297)])
    field = compile_field(labels(n, spacing, width, offset), legend)
    start, goal = (2, 2), (n - 3, n - 3)
    planner = Planner(field, 32, heuristic="coarse", refine=False)
    whole = Planner(field, 32, heuristic="margin", refine=False)
    load = os.getloadavg()[0]
    seconds = cpu = field_seconds = np.inf
    for _ in range(RUNS):  # in alternation, so that a change of load hits both alike
        t0 = time.perf_counter()
        cpu0 = time.process_time()
        result = planner.plan(start, [goal])
        seconds = min(seconds, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - cpu0)
        t0 = time.perf_counter()
        ctg = whole.cost_to_go(start)
        field_seconds = min(field_seconds, time.perf_counter() - t0)
    stats = result.stats
    exact = float(ctg.cost[goal])
    grid = build_grid(field, planner.tables, planner.potential)
    bound = coarse_bound(grid, [goal]).at(*start)
    return {"seconds": seconds, "cpu": cpu, "field_seconds": field_seconds,
            "settled": result.settled, "cells": n * n, "block": stats.block,
            "coarse": stats.elapsed["coarse"], "search": stats.elapsed["search"],
            "graph_cost": result.paths[0].graph_cost, "exact": exact,
            "bound": bound + float(planner.potential @ _ground_shift(field, start, goal)),
            "load": load}


def _ground_shift(field, start, goal) -> np.ndarray:
    """Ground displacement from start to goal (the potential's share of a reduced cost)."""
    jac = np.asarray(field.jacobians[0], dtype=float)
    return jac @ np.array([goal[1] - start[1], goal[0] - start[0]], dtype=float)


def run(params: dict) -> dict:
    return run_job(__file__, [json.dumps(params)], str(params))


def uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "load average: " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def report(n: int, rows: list, before: str, after: str, when: str) -> str:
    lines = [f"# The coarse bound on road grids (`bench/roads_bench.py`, {when})", "",
             f"{n:,}² cells, 4-cell roads (1 per metre) every *spacing* cells, between them an "
             "isotropic field (3 per metre) or a weak one ([16, 9] at azimuth 120: 3–4 per "
             "metre); 32 neighbours, `segment`, corner to corner.  Each row is one subprocess: "
             "the coarse-bounded A* plan (`heuristic='coarse'`, no refinement), then the whole "
             "cost-to-go field from the same start (Dijkstra over every cell: *the field's "
             f"time*), {RUNS} times in alternation, the best time of each, after a warm-up; "
             "the machine has 2 cores shared with other sessions, so the ratio (both measured "
             "in one process) is what counts.", "",
             f"`uptime` at the start: `{before}`  ", f"`uptime` at the end: `{after}`", "",
             "| spacing | field | k | cells closed | plan (s) | CPU (s) | coarse stage (s) | "
             "field (s) | plan / field | bound / exact at the start | graph cost vs field |",
             "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for p, rec in rows:
        name = p["field"]
        if "width" in p:
            lines_of = " on the block lines" if rec.get("block") == p["width"] else ""
            name += f", control: {p['width']}-cell roads{lines_of}"
        if "error" in rec:
            lines.append(f"| {p['spacing']} | {name} | failed: {rec['error']} "
                         "| | | | | | | | |")
            continue
        share = rec["settled"] / rec["cells"]
        ratio = rec["seconds"] / rec["field_seconds"]
        ok_share = "" if share <= CLOSED_TARGET else " ✗"
        ok_ratio = "" if ratio <= TIME_TARGET else " ✗"
        diff = abs(rec["graph_cost"] - rec["exact"]) / max(abs(rec["exact"]), 1e-300)
        lines.append(
            f"| {p['spacing']} | {name} | {rec['block']} | {share:.1%}{ok_share} | "
            f"{rec['seconds']:.2f} | {rec['cpu']:.2f} | {rec['coarse']:.2f} | "
            f"{rec['field_seconds']:.2f} | {ratio:.2f}{ok_ratio} | "
            f"{rec['bound'] / rec['exact']:.4f} | {diff:.1e} |")
    lines += ["", f"Targets: ≤ {CLOSED_TARGET:.0%} of the cells closed and ≤ {TIME_TARGET}× the "
              "field's time (✗: missed); the graph cost must match the field's to 1e-9.", ""]
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--job", default=None)
    ap.add_argument("--size", type=int, default=4000)
    ap.add_argument("--spacings", default=",".join(map(str, SPACINGS)))
    ap.add_argument("--fields", default=",".join(FIELDS))
    ap.add_argument("--no-control", dest="control", action="store_false",
                    help="Skip the control row (roads as wide as the blocks, on their lines).")
    ap.add_argument("--out", default=OUT, help="Where to write the table ('': print only).")
    args = ap.parse_args(argv)
    if args.job:
        print(json.dumps(job(json.loads(args.job))))
        return
    before = uptime()
    rows = []
    for spacing in (int(s) for s in args.spacings.split(",")):
        for kind in args.fields.split(","):
            params = {"size": args.size, "spacing": spacing, "field": kind}
            rows.append((params, run(params)))
    if args.control:
        params = dict(CONTROL, size=args.size)
        rows.append((params, run(params)))
    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    text = report(args.size, rows, before, uptime(), when)
    print(text)
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text)


if __name__ == "__main__":
    main()
