"""Eikonal solver benchmark (issue 15): accuracy against analytic optima and scikit-fmm, time
and memory against the graph's cost-to-go, side by side in the same run.

Usage::

    .venv/bin/python bench/eikonal_bench.py                  # full run, section of bench/RESULTS.md
    .venv/bin/python bench/eikonal_bench.py --quick          # small maps, prints only
    .venv/bin/python bench/eikonal_bench.py -o /tmp/eik.md   # the section alone, elsewhere
    .venv/bin/python bench/eikonal_bench.py --rows terrain   # time rows matching, prints only

Accuracy is measured on maps whose optimum is known in closed form: uniform units (the cost of
the displacement, ``F(X − X_start)``) and a two-region refraction map (Snell's law).  scikit-fmm
(``skfmm``, isotropic only) is run on the same isotropic maps with a circle of radius 1.5 cells
around the start as its zero level.  Times are the best of 3 after a warm-up (numba compilation
excluded); memory is the peak RSS increase of one call, each in a subprocess of its own.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
SECTION = "## Eikonal solver (issue 15)"

WEAK_1_9 = "anisotropy: weak, eigenvalues: [1, 9], azimuth: 60"   # along 30° from east
ISOTROPIC = "anisotropy: isotropic, eigenvalue: 1"
STRONG = "anisotropy: strong, eigenvalues: [4, 1], azimuth: 30"
TWO_SPEEDS = ("units: [{value: 1, name: slow, anisotropy: isotropic, cost: 1}, "
              "{value: 2, name: fast, anisotropy: isotropic, cost: 2}]")


def _skfmm():
    try:
        import skfmm
        return skfmm
    except ImportError:
        return None


# ----------------------------------------------------------------------------- maps
def uniform(spec, size):
    from anisonav import compile_field, parse_legend

    legend = parse_legend(f"units: [{{value: 1, name: ground, {spec}}}]")
    return compile_field(np.ones((size, size), np.uint8), legend)


#: The terrain row: the jacksboro sample's legend (Tobler strong open ground, mixed wooded
#: slopes with a weak part along the contours, a steep slope table, impassable above 30°) on the
#: smooth random DEM of ``_cases.dem_map`` scaled to a relief of this standard deviation (m),
#: 10 m cells: about 25 % open, 71 % wooded, 4 % steep, 0.06 % too steep, like the sample.
TERRAIN_RELIEF = 75.0
TERRAIN_LEGEND = os.path.join(ROOT, "sample_maps", "jacksboro", "legend.yaml")


def terrain(size):
    """A per-cell terrain field of ``size``² cells: slope classes of a DEM and the jacksboro legend."""
    from _cases import CELL_METRES, RELIEF_METRES, dem_map
    from affine import Affine

    from anisonav import parse_legend
    from anisonav.terrain import compile_terrain_field, slope_aspect

    dem = dem_map(size) * (TERRAIN_RELIEF / RELIEF_METRES)
    transform = Affine(CELL_METRES, 0, 0, 0, -CELL_METRES, 0)
    slope, uphill = slope_aspect(dem, transform, None)
    labels = np.full(dem.shape, 2, np.uint8)   # the sample's classes: < 6°, 6-20°, >= 20°
    labels[slope < 6.0] = 1
    labels[slope >= 20.0] = 3
    with open(TERRAIN_LEGEND) as fh:
        legend = parse_legend(fh.read())
    return compile_terrain_field(labels, legend, dem=dem, transform=transform,
                                 rasters={"contour": (uphill + 90.0) % 360.0})


def exact_uniform(field, start):
    from anisonav.model.tensors import displacement_cost

    kind = {0: "isotropic", 1: "weak", 2: "strong"}[int(field.anisotropy[0])]
    rows, cols = field.shape
    r, c = np.mgrid[0:rows, 0:cols]
    v = np.stack([c - start[1], -(r - start[0])], axis=-1).astype(float)
    return displacement_cost(kind, field.matrices[0], v), np.hypot(v[..., 0], v[..., 1])


def refraction(size, steep):
    from scipy.optimize import minimize_scalar

    from anisonav import compile_field, parse_legend

    labels = np.ones((size, size), np.uint8)
    labels[:, size // 2:] = 2
    if steep:
        start, goal = (size // 10, size // 3), (size - 1 - size // 10, size - 1 - size // 20)
    else:
        start, goal = (size // 10, size // 10), (size - 1 - size // 10,) * 2
    x = size / 2 - 0.5
    (rs, cs), (rg, cg) = start, goal
    best = minimize_scalar(lambda y: np.hypot(x - cs, y - rs) + 2 * np.hypot(cg - x, rg - y),
                           bounds=(min(rs, rg), max(rs, rg)), method="bounded",
                           options={"xatol": 1e-12})
    return compile_field(labels, parse_legend(TWO_SPEEDS)), labels, start, goal, float(best.fun)


# ----------------------------------------------------------------------------- solvers
def eikonal_field(field, start):
    from anisonav import Planner

    return Planner(field, solver="eikonal").cost_to_go(start).cost


def graph_field(field, start, size=32):
    from anisonav import Planner

    return Planner(field, neighbourhood=size).cost_to_go(start).cost


def fmm_field(cost_per_cell, start, order):
    skfmm = _skfmm()
    rows, cols = cost_per_cell.shape
    r, c = np.mgrid[0:rows, 0:cols]
    phi = np.hypot(r - start[0], c - start[1]) - 1.5
    return skfmm.travel_time(phi, 1.0 / cost_per_cell, dx=1.0, order=order) + 1.5 * cost_per_cell[start]


def solvers(isotropic_costs=None):
    """(name, function(field, start) → cost field) of every solver compared."""
    out = [("eikonal", eikonal_field),
           ("graph 32", lambda f, s: graph_field(f, s, 32)),
           ("graph 48", lambda f, s: graph_field(f, s, 48))]
    if isotropic_costs is not None and _skfmm() is not None:
        out += [(f"scikit-fmm order {o}", lambda f, s, o=o: fmm_field(isotropic_costs, s, o))
                for o in (1, 2)]
    return out


# ----------------------------------------------------------------------------- accuracy
def uniform_errors(spec, size):
    field = uniform(spec, size)
    start = (size // 2, size // 2)
    exact, distance = exact_uniform(field, start)
    costs = np.ones(field.shape) if "isotropic" in spec else None
    rows = []
    for name, solve in solvers(costs):
        err = (solve(field, start) - exact) / np.where(exact > 0, exact, 1.0)
        far, near = distance > 10, distance > 0
        rows.append((name, float(np.abs(err[far]).max()), float(np.sqrt(np.mean(err[far] ** 2))),
                     float(np.sqrt(np.mean(err[near] ** 2)))))
    return rows


def refraction_errors(sizes, steep):
    out = {}
    for size in sizes:
        field, labels, start, goal, exact = refraction(size, steep)
        costs = np.where(labels == 1, 1.0, 2.0)
        for name, solve in solvers(costs):
            out.setdefault(name, {})[size] = float((solve(field, start)[goal] - exact) / exact)
        from anisonav import Planner

        path = Planner(field, solver="eikonal").plan(start, [goal]).paths[0].cost
        out.setdefault("eikonal path (GeoJSON cost)", {})[size] = (path - exact) / exact
    return out


def order(errors, sizes):
    a, b = abs(errors[sizes[0]]), abs(errors[sizes[-1]])
    return float(np.log(a / b) / np.log(sizes[-1] / sizes[0])) if a > 0 and b > 0 else float("nan")


# ----------------------------------------------------------------------------- time, memory
def timing_maps(size):
    from _cases import LEGENDS, make_map

    from anisonav import compile_field, parse_legend

    weak = compile_field(make_map("weak", size), parse_legend(LEGENDS["weak"]))
    return {"isotropic uniform": uniform(ISOTROPIC, size),
            "weak (1, 9) uniform": uniform(WEAK_1_9, size),
            "strong (4, 1) uniform": uniform(STRONG, size),
            "weak/isotropic blobs (bench map (a))": weak,
            "terrain, per cell (jacksboro legend on a random DEM)": terrain(size)}


def paired(fns, repeats=3):
    """Best time of each function, run in turns (a shared machine's load hits all alike)."""
    for fn in fns:
        fn()
    best = [np.inf] * len(fns)
    for _ in range(repeats):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best


def polygon(solver):
    """The eikonal solver's polygon: its size, or the per-cell choice and its 16 share."""
    if solver.half_cells:
        share = solver.half_cells / solver.field.unit_index.size
        return f"16/32 per cell ({100 * share:.0f} % 16)"
    return str(solver.stencil_size)


def time_rows(size, only=None):
    from anisonav import Planner

    rows = []
    for name, field in timing_maps(size).items():
        if only and only not in name:
            continue
        start = (size // 2, size // 2)
        eik = Planner(field, solver="eikonal")
        graph = Planner(field, neighbourhood=32)
        fns = [lambda: eik.cost_to_go(start), lambda: graph.cost_to_go(start)]
        if name == "isotropic uniform" and _skfmm() is not None:
            fns.append(lambda: fmm_field(np.ones(field.shape), start, 1))
        times = paired(fns)
        te, tg = times[:2]
        tf = times[2] if len(times) > 2 else None
        rows.append((name, te, tg, tf, polygon(eik.eikonal), eik.eikonal.uses_buckets))
    return rows


def child_memory(which, size):
    """Peak RSS increase (bytes) of one cost-to-go call in this (child) process
    (:class:`_worker.Measure`: the peak is reset just before the call where Linux allows)."""
    from _worker import Measure

    from anisonav import Planner

    field = timing_maps(size)["weak/isotropic blobs (bench map (a))"]
    start = (size // 2, size // 2)
    make = (lambda f: Planner(f, solver="eikonal")) if which == "eikonal" else (
        lambda f: Planner(f, neighbourhood=32))
    make(timing_maps(64)["weak/isotropic blobs (bench map (a))"]).cost_to_go((5, 5))  # compile
    planner = make(field)
    with Measure() as m:
        planner.cost_to_go(start)
    return m.delta


def memory_rows(size):
    out = {}
    for which in ("eikonal", "graph"):
        done = subprocess.run([sys.executable, __file__, "--child-memory", which, "--size", str(size)],
                              capture_output=True, text=True, check=True)
        out[which] = json.loads(done.stdout.strip().splitlines()[-1])
    return out


# ----------------------------------------------------------------------------- report
def pct(x):
    return "—" if x is None or not np.isfinite(x) else f"{100 * x:+.4f} %"


def report(args) -> str:
    sizes = (100, 200, 400, 800) if not args.quick else (50, 100, 200)
    big = args.size
    lines = [SECTION, "",
             f"Generated by `bench/eikonal_bench.py` on {_dt.datetime.now(_dt.UTC):%Y-%m-%d %H:%M} UTC "
             f"(load average at start {os.getloadavg()[0]:.2f}); scikit-fmm "
             f"{'present' if _skfmm() else 'absent'}. The eikonal solver picks the 16-neighbour "
             "polygon where it is causal, else 32; on per-cell (terrain) fields it chooses per cell: "
             "16 where one unit holds every cell within 2 and it is causal, else 32.", ""]
    lines += ["### Accuracy against analytic optima", "",
              f"Uniform units, {big}² cells, start in the middle; relative error of the field.", "",
              "| case | solver | max, > 10 cells | RMS, > 10 cells | RMS, all cells |",
              "|---|---|---:|---:|---:|"]
    for case, spec in (("isotropic", ISOTROPIC), ("weak (1, 9) at 30°", WEAK_1_9),
                       ("strong (4, 1) at azimuth 30", STRONG)):
        for name, mx, rms, rms_all in uniform_errors(spec, big):
            lines.append(f"| {case} | {name} | {100 * mx:.3f} % | {100 * rms:.3f} % | "
                         f"{100 * rms_all:.3f} % |")
    targets = {}
    for steep in (False, True):
        title = "steep (start near the interface)" if steep else "diagonal"
        errors = refraction_errors(sizes, steep)
        lines += ["", f"Refraction 1 | 2, {title}: relative error of the cost at the goal "
                      "(Snell's law), and the observed order from the smallest to the largest N.",
                  "", "| solver | " + " | ".join(f"N = {n}" for n in sizes) + " | order |",
                  "|---|" + "---:|" * (len(sizes) + 1)]
        for name, errs in errors.items():
            lines.append(f"| {name} | " + " | ".join(pct(errs[n]) for n in sizes)
                         + f" | {order(errs, sizes):.2f} |")
        targets[title] = errors["eikonal"]
    lines += ["", "### Time and memory against the graph's cost-to-go", "",
              f"{big}² cells, whole field from the middle; best of 3 runs taken in turns (s). Graph: 32 neighbours, "
              "bucket queue. scikit-fmm: first order, isotropic only.", "",
              "| map | eikonal | graph 32 | ratio | scikit-fmm | eikonal stencil, queue |",
              "|---|---:|---:|---:|---:|---|"]
    for name, te, tg, tf, stencil_size, buckets in time_rows(big):
        lines.append(f"| {name} | {te:.3f} | {tg:.3f} | {te / tg:.2f} | "
                     f"{'—' if tf is None else f'{tf:.3f}'} | {stencil_size}, "
                     f"{'buckets' if buckets else 'heap'} |")
    mem = memory_rows(big)
    lines += ["", f"Peak RSS increase of one cost-to-go call on the blob map, {big}²: eikonal "
                  f"{mem['eikonal'] / 1e6:.0f} MB, graph {mem['graph'] / 1e6:.0f} MB "
                  f"(ratio {mem['eikonal'] / max(mem['graph'], 1):.2f}; target ≤ 2).", "",
              f"Load average at the end: {os.getloadavg()[0]:.2f} (2 cores).", ""]
    return "\n".join(lines) + "\n"


def write_section(path, text):
    old = open(path).read() if os.path.exists(path) else ""
    if SECTION in old:
        old = old[:old.index(SECTION)].rstrip() + "\n\n"
    with open(path, "w") as fh:
        fh.write(old + text)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--size", type=int, default=None)
    parser.add_argument("-o", "--output", default=os.path.join(HERE, "RESULTS.md"))
    parser.add_argument("--child-memory", choices=("eikonal", "graph"))
    parser.add_argument("--rows", metavar="TEXT",
                        help="only the time rows whose map name contains TEXT (printed, not written)")
    args = parser.parse_args()
    if args.size is None:
        args.size = 200 if args.quick else 1000
    if args.child_memory:
        print(json.dumps(child_memory(args.child_memory, args.size)))
        return
    if args.rows:
        print(f"load average {os.getloadavg()[0]:.2f}")
        for name, te, tg, _, poly, _ in time_rows(args.size, args.rows):
            print(f"{name}: eikonal {te:.3f} s, graph 32 {tg:.3f} s, ratio {te / tg:.2f} ({poly})")
        print(f"load average {os.getloadavg()[0]:.2f}")
        return
    text = report(args)
    print(text)
    if not args.quick:
        write_section(args.output, text)


if __name__ == "__main__":
    main()
