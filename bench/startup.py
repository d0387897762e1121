#!/usr/bin/env python
"""Start-up of the command line, as whole processes, against ``python -c "import numpy, rasterio"``.

Each command runs ``--repeat`` times (default 5) after one warm-up run (numba's cache, the OS's
file cache); the table gives the median wall time and its ratio to the baseline measured in the
same run, in alternation with it, so that a busy machine slows both alike.  Targets (issue 11):
``--help`` ≤ 1.3×, ``plan`` on the 120 × 120 hillside sample with GeoJSON only ≤ 3.2×, with
``--png`` ≤ 4.5×.

Usage::

    python bench/startup.py [--repeat N] [--out bench/STARTUP.md]
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
SAMPLE = ROOT / "sample_maps" / "hillside"
TARGETS = {"help": 1.3, "plan": 3.2, "plan --png": 4.5}


def commands(tmp: str) -> dict:
    plan = [str(BIN / "anisonav"), "plan", str(SAMPLE / "hillside.tif"), "--legend",
            str(SAMPLE / "legend.yaml"), "--pixel", "--start", "10,70", "--goal", "70,10",
            "-o", os.path.join(tmp, "p.geojson")]
    return {
        "baseline": [sys.executable, "-c", "import numpy, rasterio"],
        "help": [str(BIN / "anisonav"), "--help"],
        "plan": plan,
        "plan --png": plan + ["--png", os.path.join(tmp, "p.png")],
    }


def wall(argv) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def measure(repeat: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        cmds = commands(tmp)
        for argv in cmds.values():
            wall(argv)  # warm-up
        times = {name: [] for name in cmds}
        for _ in range(repeat):
            for name, argv in cmds.items():
                times[name].append(wall(argv))
    return {name: statistics.median(t) for name, t in times.items()}


def report(medians: dict, repeat: int) -> str:
    base = medians["baseline"]
    lines = ["# Start-up (`bench/startup.py`)", "",
             f"Medians of {repeat} whole-process runs, in seconds, and ratios to "
             "`python -c \"import numpy, rasterio\"` measured in the same run.", "",
             "| command | median (s) | ratio | target | |", "|---|---|---|---|---|",
             f"| `python -c \"import numpy, rasterio\"` | {base:.3f} | 1.00 | | |"]
    for name, target in TARGETS.items():
        ratio = medians[name] / base
        verdict = "met" if ratio <= target else "MISSED"
        shown = "anisonav --help" if name == "help" else f"anisonav {name} (hillside 120 × 120)"
        lines.append(f"| `{shown}` | {medians[name]:.3f} | {ratio:.2f} | ≤ {target} | {verdict} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--out", default=str(ROOT / "bench" / "STARTUP.md"))
    args = parser.parse_args(argv)
    text = report(measure(args.repeat), args.repeat)
    print(text)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
