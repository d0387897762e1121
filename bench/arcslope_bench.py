"""Arc-slope models against today's fixed-unit search (issue 14), at 8, 16 and 32 neighbours.

One process per neighbourhood (``bench/_worker.py arcslope``) computes, in turn for several
rounds, the cost-to-go over map (a)'s labels as isotropic frictions (``_cases.FRICTION_LEGEND``,
10 m cells) without a slope model and with each ``slope_model:`` of ``_cases.SLOPE_MODELS``
(r.walk, Tobler, a vertical factor table) on the smooth random DEM of ``_cases.dem_map``, and
from ten starts at once; each keeps its best time, so the ratios hold under load.  Target:
every model within 1.5x of the fixed-unit search.

Writes bench/ARCSLOPE.md.  Usage::

    .venv/bin/python bench/arcslope_bench.py [--size 1000] [--rounds 5] [--out bench/ARCSLOPE.md]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _cases import make_map  # noqa: E402
from run import fs, load_average, machine, ok, run_job, verdict, versions  # noqa: E402

NEIGHBOURHOODS = (8, 16, 32)
MODELS = ("r.walk", "tobler", "vertical_factor")
TARGET = 1.5

#: The same rows measured just before the arc-cost functions stopped paying numba's reference
#: counting on every arc (commit 11ec0f7; same machine, same script's job, 3 rounds, load
#: 3.2-3.8): seconds of the fixed-unit, r.walk, Tobler and vertical-factor cost-to-go.
BEFORE = {8: (0.481, 0.641, 0.608, 1.170), 16: (1.564, 2.854, 2.442, 3.480),
          32: (2.630, 5.278, 4.056, 5.435)}


def section(records) -> list[str]:
    """The markdown table of the arc-slope rows, one block of rows per neighbourhood."""
    out = ["| neighbours | search | method | seconds | / fixed units | target |",
           "|---:|---|---|---:|---:|---|"]
    for nb in NEIGHBOURHOODS:
        rec = records.get(nb)
        if not ok(rec):
            out.append(f"| {nb} | — | failed: {(rec or {}).get('error', 'skipped')} | | | |")
            continue
        best = rec["best"]
        for name in ("fixed",) + MODELS + ("fixed_10_starts", "r.walk_10_starts"):
            base = "r.walk" if name == "r.walk_10_starts" else "fixed"
            ratio = best[name] / best[base]
            target = f"≤ {TARGET} " + verdict(ratio, TARGET, less_equal=True) if name in MODELS else ""
            against = "" if name == "fixed" else f"{ratio:.2f}" + (
                " (vs r.walk, 1 start)" if base == "r.walk" else "")
            method = rec["methods"].get(name.split("_10")[0], "")
            label = name.replace("_10_starts", ", 10 starts")
            out.append(f"| {nb} | {label} | {method} | {fs(best[name])} | {against} | {target} |")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--out", default=str(HERE / "ARCSLOPE.md"))
    args = ap.parse_args(argv)
    mach = machine()
    load_before = load_average()
    with tempfile.TemporaryDirectory(prefix="anisonav-arcslope-") as tmp:
        path = os.path.join(tmp, f"weak-{args.size}.npy")
        np.save(path, make_map("weak", args.size))
        records = {nb: run_job("arcslope", {"map": path, "neighbourhood": nb,
                                            "rounds": args.rounds},
                               f"arc-slope models vs fixed units, {nb} neighbours")
                   for nb in NEIGHBOURHOODS}
    lines = [
        "# Arc-slope models against the fixed-unit search (issue 14)",
        "",
        f"{mach['date']}, {mach['cpu']}, {mach['cores']} cores, {mach['os']}; anisonav "
        f"{versions()['anisonav']}; load average (1, 5, 15 min) "
        f"{load_before} before, {load_average()} after.  `python bench/arcslope_bench.py` (part of "
        "`make bench`).",
        "",
        f"Cost-to-go over the whole {args.size}² map (a)'s labels as isotropic frictions, 10 m "
        "cells, from the NW corner: the fixed-unit search against the same legend with a "
        "`slope_model:` (the DEM: smooth random relief, `bench/_cases.py`), and from ten starts "
        f"at once.  One process per neighbourhood runs them in turn, {args.rounds} rounds, best "
        "time of each (ratios robust to load).",
        "",
    ] + section(records) + [
        "",
        "Before the arc costs stopped paying numba's reference counting on every arc (commit "
        "11ec0f7, same machine, 3 rounds, load 3.2–3.8), in seconds, fixed / r.walk / Tobler / "
        "vertical factor: " + "; ".join(
            f"{nb} neighbours {' / '.join(f'{t:.2f}' for t in times)}"
            for nb, times in BEFORE.items()) + ".",
        ""]
    text = "\n".join(lines)
    Path(args.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
