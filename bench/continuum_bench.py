"""The continuum where costs vary within a unit: what refinement costs and what it gains on
per-cell fields and under arc-slope models.

Usage::

    .venv/bin/python bench/continuum_bench.py                # 1000², writes bench/CONTINUUM.md
    .venv/bin/python bench/continuum_bench.py --size 500 --out ''   # smaller, printed only

Time (one process, ``ROUNDS`` rounds in turn, medians; the ratios pair each plan with the graph
plan run just before it): corner-to-corner plans on the 1000² map (a)'s labels given two ways
where the tables keep ``F`` — (c) the weak legend with per-cell coefficients (its eigenvalues
from rasters of the same values) and (d) isotropic frictions under ``slope_model: r.walk`` on
the bench DEM — and (e) a strong slope-table unit with gains on that DEM (its strong cells
relaxed to their own ``F**`` in the graph: the row where relaxation costs search time), each
as the graph plan (``refine=False``), the refined plan without relaxation
(``relax=False``: no zig-zags put in by the local model) and the default refined plan.  Targets:
the relaxed refined plan ≤ 1.5 × the unrelaxed one; refinement ≤ 1.15 × the graph plan.

Accuracy: the refined cost against closed forms — a field whose speed grows linearly with
height (``(1/k)·arccosh(1 + k²d²/(2 v1 v2))``) at 100² … 800² cells (second order: the error
falls ≥ 3× per halving), and a 25° plane descended along its fall line under r.walk's defaults
(``F**``: legs at the threshold grade) with 8, 16 and 32 neighbours.
"""
from __future__ import annotations

import argparse
import datetime
import math
import os
import statistics
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OUT = os.path.join(HERE, "CONTINUUM.md")
ROUNDS = 5
RELAXED_TARGET, REFINE_TARGET = 1.5, 1.15


def _fields(size):
    """``{name: field}`` of rows (c), (d) and (e)."""
    sys.path.insert(0, HERE)
    from _cases import (
        CELL_METRES,
        FRICTION_LEGEND,
        SLOPE_MODELS,
        STRONG_GAINS_LEGEND,
        dem_map,
        make_map,
    )
    from _worker import _per_cell_weak
    from affine import Affine

    from anisonav.model.legend import parse_legend
    from anisonav.terrain.compile import compile_terrain_field

    labels = make_map("weak", size)
    transform = Affine(CELL_METRES, 0, 0, 0, -CELL_METRES, 0)
    walk = parse_legend(f"slope_model: {SLOPE_MODELS['r.walk']}\n" + FRICTION_LEGEND)
    gains = parse_legend(STRONG_GAINS_LEGEND)
    return {"(c) per-cell weak": _per_cell_weak(labels)[1],
            "(d) r.walk": compile_terrain_field(labels, walk, dem=dem_map(size),
                                                transform=transform),
            "(e) per-cell strong with gains": compile_terrain_field(
                np.ones_like(labels), gains, dem=dem_map(size), transform=transform)}


def timings(size):
    from anisonav.search.api import Planner

    rows = {}
    for name, field in _fields(size).items():
        start, goal = (0, 0), (size - 1, size - 1)
        relaxed, unrelaxed = Planner(field, 32), Planner(field, 32, relax=False)
        calls = {"graph": lambda: relaxed.plan(start, [goal], refine=False),
                 "unrelaxed": lambda: unrelaxed.plan(start, [goal]),
                 "refined": lambda: relaxed.plan(start, [goal])}
        for call in calls.values():
            call()  # tables built, first-use costs paid
        times = {k: [] for k in calls}
        results = {}
        for _ in range(ROUNDS):
            for k, call in calls.items():
                t0 = time.perf_counter()
                results[k] = call().paths[0]
                times[k].append(time.perf_counter() - t0)
        ratio = [r / g for r, g in zip(times["refined"], times["graph"])]
        rows[name] = {
            "median": {k: statistics.median(v) for k, v in times.items()},
            "refine_share": statistics.median(ratio),
            "relaxed_share": statistics.median(
                r / u for r, u in zip(times["refined"], times["unrelaxed"])),
            "cost": {k: p.cost for k, p in results.items()},
            "graph_cost": results["graph"].cost,
            "vertices": {k: len(p.xy) for k, p in results.items()},
            "switchbacks": {k: len(p.switchbacks) for k, p in results.items()}}
    return rows


def linear_speed(sizes=(100, 200, 400, 800), k=1.5):
    """Relative errors of the refined and the graph path on the linear-speed field."""
    sys.path.insert(0, os.path.join(ROOT, "tests"))
    from test_eikonal_order2 import linear_speed_field, linear_speed_time

    from anisonav.search.api import Planner

    out = []
    for n in sizes:
        field, h, speed = linear_speed_field(n, k=k)
        start, goal = (n // 5, n // 5), (n - 1 - n // 10, n - 1 - n // 3)
        t0 = time.perf_counter()
        path = Planner(field).plan(start, [goal]).paths[0]
        seconds = time.perf_counter() - t0
        exact = float(linear_speed_time(n, start, h, speed, k)[0][goal])
        out.append({"n": n, "refined": (path.cost - exact) / exact,
                    "graph": (path.graph_cost - exact) / exact, "vertices": len(path.xy),
                    "seconds": seconds})
    return out


def rwalk_plane(n=41, res=10.0, degrees=25.0, friction=0.5):
    """The 25° plane's fall-line descent under r.walk's defaults against ``F**``."""
    from affine import Affine

    from anisonav import Planner, parse_legend
    from anisonav.terrain.compile import compile_terrain_field

    tilt = math.tan(math.radians(degrees))
    dem = tilt * res * np.arange(n, dtype=float)[:, None] * np.ones((1, n))
    legend = parse_legend("terrain: {dem: dem.tif}\nslope_model: {model: r.walk}\nunits:\n"
                          f" - {{value: 1, name: g, anisotropy: isotropic, cost: {friction}}}")
    field = compile_terrain_field(np.ones((n, n), int), legend, dem=dem,
                                  transform=Affine(res, 0, 0, 0, -res, 0))
    a, _, c, _ = 0.72, 6.0, 1.9998, -1.9998
    threshold = -0.2125
    # legs at the threshold grade: per metre of progress (F + a + c·s) / cos θ, G·cos θ = −s
    best = (friction + a + c * threshold) / (-threshold / tilt) * res * (n - 1)
    rows = []
    for k in (8, 16, 32):
        path = Planner(field, k).plan((n - 1, n // 2), [(0, n // 2)]).paths[0]
        rows.append({"neighbours": k, "refined": path.cost, "graph": path.graph_cost,
                     "envelope": best, "switchbacks": len(path.switchbacks),
                     "vertices": len(path.xy)})
    return rows


def _git(*args) -> str:
    return subprocess.run(["git", *args], capture_output=True, text=True, cwd=ROOT).stdout.strip()


def report(size, rows, linear, plane, load) -> str:
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "# The continuum where costs vary within a unit (issue 27)", "",
        f"{stamp}, {os.cpu_count()} cores, git {_git('rev-parse', '--short', 'HEAD')}; load "
        f"average (1, 5, 15 min) {' '.join(f'{v:.2f}' for v in load[0])} before, "
        f"{' '.join(f'{v:.2f}' for v in load[1])} after.  `python bench/continuum_bench.py` "
        "(part of `make bench`).", "",
        f"## Time: {size}² corner to corner, 32 neighbours, medians of {ROUNDS} rounds", "",
        "| map | graph plan (s) | refined, no relax (s) | refined (s) | refined ÷ no relax "
        f"(≤ {RELAXED_TARGET}) | refined ÷ graph (≤ {REFINE_TARGET}) | graph cost | refined "
        "cost, no relax / relaxed | vertices | switchbacks |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name, r in rows.items():
        m = r["median"]
        relaxed = "**met**" if r["relaxed_share"] <= RELAXED_TARGET else "**missed**"
        refine = "**met**" if r["refine_share"] <= REFINE_TARGET else "**missed**"
        lines.append(
            f"| {name} | {m['graph']:.3f} | {m['unrelaxed']:.3f} | {m['refined']:.3f} | "
            f"{r['relaxed_share']:.2f} {relaxed} | {r['refine_share']:.2f} {refine} | "
            f"{r['graph_cost']:.2f} | {r['cost']['unrelaxed']:.2f} / {r['cost']['refined']:.2f} "
            f"| {r['vertices']['refined']} | {r['switchbacks']['refined']} |")
    lines += ["", "## Accuracy: speed growing linearly with height (closed form)", "",
              "| cells | refined path, relative error | ratio to the previous | graph path | "
              "vertices | plan (s) |", "|---:|---:|---:|---:|---:|---:|"]
    previous = None
    for r in linear:
        ratio = f"{previous / r['refined']:.2f}" if previous else ""
        lines.append(f"| {r['n']}² | {r['refined']:.2e} | {ratio} | {r['graph']:.2e} | "
                     f"{r['vertices']} | {r['seconds']:.2f} |")
        previous = r["refined"]
    lines += ["", "## Accuracy: r.walk down the fall line of a 25° plane (F**: legs at the "
              "threshold grade)", "", "| neighbours | graph cost | refined cost | F** | "
              "refined ÷ F** − 1 | switchbacks | vertices |", "|---:|---:|---:|---:|---:|---:|---:|"]
    for r in plane:
        lines.append(f"| {r['neighbours']} | {r['graph']:.4f} | {r['refined']:.6f} | "
                     f"{r['envelope']:.6f} | {r['refined'] / r['envelope'] - 1:.1e} | "
                     f"{r['switchbacks']} | {r['vertices']} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=1000)
    ap.add_argument("--out", default=OUT, help="the Markdown report ('' : print only)")
    args = ap.parse_args(argv)
    load = [os.getloadavg()]
    rows = timings(args.size)
    linear, plane = linear_speed(), rwalk_plane()
    load.append(os.getloadavg())
    text = report(args.size, rows, linear, plane, load)
    print(text)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text)


if __name__ == "__main__":
    main()
