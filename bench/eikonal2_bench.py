"""The eikonal solver's orders side by side: accuracy on maps with closed-form optima against
scikit-fmm (when importable), and time against the graph's cost-to-go, in bench/EIKONAL2.md.

Usage::

    .venv/bin/python bench/eikonal2_bench.py            # full run, writes bench/EIKONAL2.md
    .venv/bin/python bench/eikonal2_bench.py --quick    # small maps, prints only

Each scheme is ``--eikonal-order 1`` or ``2`` with the polygon ``-n 16`` (16 wherever causal)
or ``-n 32``.  Cases: a uniform isotropic and a uniform weak (1, 9) unit (the unit's norm of the
displacement), refraction between costs 1 and 2 both ways (Snell's law), and an isotropic speed
growing linearly with height, ``v = v0 + k·y`` (travel time ``(1/k)·arccosh(1 + k²d²/(2 v1 v2))``).
scikit-fmm runs the isotropic maps with a circle of radius 1.5 cells around the start as its
zero level (as bench/eikonal_bench.py).  Mirebeau's HFM runs every accuracy case where it is
built (``bench/_hfm.py``: ``ANISONAV_HFM_BIN`` and ``agd``), skipped otherwise.  Times are the best of 3 runs taken in turns after a
warm-up, with ``uptime`` before and after: the machine is shared.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(ROOT, "tests"))

import _hfm  # noqa: E402
from eikonal_bench import (  # noqa: E402
    ISOTROPIC,
    STRONG,
    _skfmm,
    exact_uniform,
    fmm_field,
    paired,
    terrain,
    uniform,
)

OUTPUT = os.path.join(HERE, "EIKONAL2.md")
SCHEMES = ((1, 16), (1, 32), (2, 16), (2, 32))
WEAK_30 = "anisotropy: weak, eigenvalues: [1, 9], azimuth: 30"


def scheme_name(order, n):
    return f"order {order}, -n {n}"


def eikonal(field, order, n):
    from anisonav import Planner

    return Planner(field, neighbourhood=n, solver="eikonal", eikonal_order=order)


def uptime():
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def pct(x, signed=False):
    if x is None or not np.isfinite(x):
        return "—"
    return f"{100 * x:+.4f} %" if signed else f"{100 * x:.4f} %"


# ----------------------------------------------------------------------------- accuracy
def uniform_rows(spec, size):
    field = uniform(spec, size)
    start = (size // 2, size // 2)
    exact, distance = exact_uniform(field, start)
    far = distance > 10
    quarter = distance > size / 4

    def errors(cost):
        err = np.abs(cost - exact) / np.where(exact > 0, exact, 1.0)
        return (np.sqrt(np.mean(err[far] ** 2)), err[far].max(), err[quarter].max())

    rows = [(scheme_name(o, n), *errors(eikonal(field, o, n).cost_to_go(start).cost))
            for o, n in SCHEMES]
    if "isotropic" in spec and _skfmm() is not None:
        ones = np.ones(field.shape)
        rows += [(f"scikit-fmm order {o}", *errors(fmm_field(ones, start, o))) for o in (1, 2)]
    if _hfm.available():
        for setting in _hfm.SETTINGS:
            values = (_hfm.isotropic(np.ones(field.shape), start, setting) if "isotropic" in spec
                      else _hfm.riemann(field.matrices[0], field.shape, start, setting))
            rows.append((setting, *errors(values)))
    return rows


def refraction(size, costs):
    """Two halves of costs ``costs`` (start's side first), the diagonal start and goal, and
    the least cost by Snell's law."""
    from scipy.optimize import minimize_scalar

    from anisonav import compile_field, parse_legend

    c1, c2 = costs
    legend = parse_legend(f"units: [{{value: 1, name: a, anisotropy: isotropic, cost: {c1}}}, "
                          f"{{value: 2, name: b, anisotropy: isotropic, cost: {c2}}}]")
    labels = np.ones((size, size), np.uint8)
    labels[:, size // 2:] = 2
    start, goal = (size // 10, size // 10), (size - 1 - size // 10,) * 2
    x = size / 2 - 0.5
    (rs, cs), (rg, cg) = start, goal
    best = minimize_scalar(lambda y: c1 * np.hypot(x - cs, y - rs) + c2 * np.hypot(cg - x, rg - y),
                           bounds=(rs, rg), method="bounded", options={"xatol": 1e-12})
    return compile_field(labels, legend), np.where(labels == 1, c1, c2).astype(float), start, \
        goal, float(best.fun)


def refraction_rows(sizes, costs):
    out = {}
    for size in sizes:
        field, per_cell, start, goal, exact = refraction(size, costs)
        for o, n in SCHEMES:
            cost = eikonal(field, o, n).cost_to_go(start).cost[goal]
            out.setdefault(scheme_name(o, n), {})[size] = (cost - exact) / exact
        if _skfmm() is not None:
            for o in (1, 2):
                cost = fmm_field(per_cell, start, o)[goal]
                out.setdefault(f"scikit-fmm order {o}", {})[size] = (cost - exact) / exact
        if _hfm.available():
            for setting in _hfm.SETTINGS:
                cost = _hfm.isotropic(per_cell, start, setting)[goal]
                out.setdefault(setting, {})[size] = (cost - exact) / exact
    return out


def observed(errors, sizes):
    a, b = abs(errors[sizes[0]]), abs(errors[sizes[-1]])
    return float(np.log(a / b) / np.log(sizes[-1] / sizes[0])) if a > 0 and b > 0 else np.nan


def linear_rows(sizes, k=1.5):
    from test_eikonal_order2 import linear_speed_field, linear_speed_time

    out = {}
    for size in sizes:
        field, h, speed = linear_speed_field(size, k=k)
        start = (size // 5, size // 5)
        exact, d = linear_speed_time(size, start, h, speed, k)
        far = d > 0.3
        fields = {scheme_name(o, n): eikonal(field, o, n).cost_to_go(start).cost
                  for o, n in SCHEMES}
        if _hfm.available():  # unit cells there: times scale with the cell size h
            slowness = np.repeat((1.0 / speed)[:, None], size, axis=1)
            fields.update({setting: h * _hfm.isotropic(slowness, start, setting)
                           for setting in _hfm.SETTINGS})
        for name, cost in fields.items():
            err = np.abs(cost[far] - exact[far]) / exact[far]
            out.setdefault(name, {})[size] = (np.sqrt(np.mean(err ** 2)), err.max())
    return out


# ----------------------------------------------------------------------------- time
def time_rows(size):
    from _cases import LEGENDS, make_map

    from anisonav import Planner, compile_field, parse_legend

    maps = {"isotropic uniform": uniform(ISOTROPIC, size),
            "weak (1, 9) uniform": uniform(WEAK_30, size),
            "strong (4, 1) uniform": uniform(STRONG, size),
            "weak/isotropic blobs (bench map (a))":
                compile_field(make_map("weak", size), parse_legend(LEGENDS["weak"])),
            "terrain, per cell (jacksboro legend)": terrain(size)}
    rows = []
    for name, field in maps.items():
        start = (size // 2, size // 2)
        graph = Planner(field, neighbourhood=32)
        solvers = [eikonal(field, o, n) for o, n in SCHEMES]
        fns = [lambda: graph.cost_to_go(start)] + [lambda s=s: s.cost_to_go(start) for s in solvers]
        times = paired(fns)
        rows.append((name, times[0], times[1:]))
    return rows


# ----------------------------------------------------------------------------- report
def report(quick):
    big = 199 if quick else 999
    sizes = (100, 200) if quick else (100, 200, 400, 800)
    smooth = (50, 100) if quick else (50, 100, 200, 400)
    lines = ["# The eikonal solver's second order", "",
             f"Generated by `bench/eikonal2_bench.py` on {_dt.datetime.now(_dt.UTC):%Y-%m-%d %H:%M} "
             f"UTC; scikit-fmm {'present' if _skfmm() else 'absent'}; HFM "
             f"{'present' if _hfm.available() else 'absent (bench/_hfm.py says how to build it)'}"
             ".", "",
             f"`uptime` at the start: `{uptime()}`", "",
             "## Uniform units", "",
             f"{big}² cells, start in the middle; relative error of the field beyond 10 cells "
             "(RMS, max) and beyond a fourth of the width (max).", "",
             "| case | scheme | RMS | max | max beyond width/4 |", "|---|---|---:|---:|---:|"]
    for case, spec in (("isotropic", ISOTROPIC), ("weak (1, 9), azimuth 30", WEAK_30)):
        for name, rms, mx, mq in uniform_rows(spec, big):
            lines.append(f"| {case} | {name} | {pct(rms)} | {pct(mx)} | {pct(mq)} |")
    for costs in ((1, 2), (2, 1)):
        errors = refraction_rows(sizes, costs)
        lines += ["", f"## Refraction {costs[0]} | {costs[1]}", "",
                  "Start in the cost-{} half, goal diagonally across in the other; relative error "
                  "of the field at the goal (Snell's law) and the observed order from the "
                  "smallest N to the largest.".format(costs[0]), "",
                  "| scheme | " + " | ".join(f"N = {n}" for n in sizes) + " | order |",
                  "|---|" + "---:|" * (len(sizes) + 1)]
        for name, errs in errors.items():
            lines.append(f"| {name} | " + " | ".join(pct(errs[n], True) for n in sizes)
                         + f" | {observed(errs, sizes):.2f} |")
    errors = linear_rows(smooth)
    lines += ["", "## Speed growing linearly with height", "",
              "Per-cell isotropic speed `v = 1 + 1.5·y` over the unit square, start at a fifth of "
              "each side; relative error beyond 0.3 from the start, RMS / max, and the observed "
              "orders between successive grids.", "",
              "| scheme | " + " | ".join(f"N = {n}" for n in smooth) + " | orders (RMS) | "
              "orders (max) |", "|---|" + "---:|" * len(smooth) + "---|---|"]
    for name, errs in errors.items():
        rms = [errs[n][0] for n in smooth]
        mx = [errs[n][1] for n in smooth]
        o_rms = ", ".join(f"{np.log2(a / b):.2f}" for a, b in zip(rms, rms[1:]))
        o_mx = ", ".join(f"{np.log2(a / b):.2f}" for a, b in zip(mx, mx[1:]))
        lines.append(f"| {name} | " + " | ".join(f"{100 * a:.5f} % / {100 * b:.5f} %"
                                                  for a, b in zip(rms, mx))
                     + f" | {o_rms} | {o_mx} |")
    size = 200 if quick else 1000
    lines += ["", "## Time against the graph's cost-to-go", "",
              f"{size}² cells, whole field from the middle; best of 3 runs taken in turns (s); the "
              "ratio to the graph (32 neighbours, bucket queue) in brackets.", "",
              "| map | graph 32 | " + " | ".join(scheme_name(o, n) for o, n in SCHEMES) + " |",
              "|---|---:|" + "---:|" * len(SCHEMES)]
    for name, tg, times in time_rows(size):
        lines.append(f"| {name} | {tg:.3f} | "
                     + " | ".join(f"{t:.3f} ({t / tg:.1f}×)" for t in times) + " |")
    lines += ["", f"`uptime` at the end: `{uptime()}`, {os.cpu_count()} cores.  The ratios depend "
                  "on the load: the graph's search, bound by memory, slows more than the eikonal "
                  "updates, bound by arithmetic, when other processes share the machine (at a "
                  "load of 2 the ratios were 0.6–0.9 of these); single runs vary by ±20 %.", ""]
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("-o", "--output", default=OUTPUT)
    args = parser.parse_args()
    text = report(args.quick)
    print(text)
    if not args.quick:
        with open(args.output, "w") as fh:
            fh.write(text)


if __name__ == "__main__":
    main()
