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
    # numba as the command loads it: without its BLAS probe (anisonav/_startup.py)
    floor = ("import numpy, rasterio; import anisonav._startup as s; s.COMMAND_LINE = True; "
             "from anisonav.search.arcs import cell_cost_per_length; "
             "cell_cost_per_length(numpy.zeros((1, 1, 6)), 0, 0, 1.0, 0.0)")
    return {
        "baseline": [sys.executable, "-c", "import numpy, rasterio"],
        "numba floor": [sys.executable, "-c", floor],
        "help": [str(BIN / "anisonav"), "--help"],
        "plan": plan,
        "plan --png": plan + ["--png", os.path.join(tmp, "p.png")],
    }


def timed(argv) -> tuple[float, float]:
    """Wall time and CPU time (user + system, the process and its threads) of one run."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"{' '.join(argv)} failed")
    return wall, usage.ru_utime + usage.ru_stime


def measure(repeat: int) -> dict:
    """``{name: (median wall, median CPU)}``."""
    with tempfile.TemporaryDirectory() as tmp:
        cmds = commands(tmp)
        for argv in cmds.values():
            timed(argv)  # warm-up
        times = {name: [] for name in cmds}
        for _ in range(repeat):
            for name, argv in cmds.items():
                times[name].append(timed(argv))
    return {name: tuple(statistics.median(v) for v in zip(*t)) for name, t in times.items()}


def environment() -> str:
    """Where it ran: the Python, whether scipy is installed (numba then imports scipy.linalg
    on its first cached kernel), and the machine's load."""
    import importlib.util

    scipy = "with scipy" if importlib.util.find_spec("scipy") else "without scipy"
    try:
        load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    except OSError:  # pragma: no cover - no load average on this system
        load = "unknown"
    return f"`{sys.executable}` ({scipy}); {os.cpu_count()} CPUs, load average {load}"


def report(medians: dict, repeat: int) -> str:
    base_wall, base_cpu = medians["baseline"]
    lines = ["# Start-up (`bench/startup.py`)", "",
             f"Medians of {repeat} whole-process runs, in seconds, and ratios to "
             "`python -c \"import numpy, rasterio\"` measured in the same run; "
             f"{environment()}.  The targets are on wall time; CPU time (user + system) is "
             "shown too, as a busy machine stretches the compute-bound runs' wall time more "
             "than the baseline's.", "",
             "| command | wall (s) | ratio | CPU (s) | CPU ratio | target | wall | CPU |",
             "|---|---|---|---|---|---|---|---|",
             f"| `python -c \"import numpy, rasterio\"` | {base_wall:.3f} | 1.00 | "
             f"{base_cpu:.3f} | 1.00 | | | |"]
    wall, cpu = medians["numba floor"]
    lines.append(f"| numba's floor: the baseline + `import numba` (as the command loads it) + "
                 "one cached kernel call | "
                 f"{wall:.3f} | {wall / base_wall:.2f} | {cpu:.3f} | {cpu / base_cpu:.2f} | "
                 "| | |")
    for name, target in TARGETS.items():
        wall, cpu = medians[name]
        ratio, cpu_ratio = wall / base_wall, cpu / base_cpu
        shown = "anisonav --help" if name == "help" else f"anisonav {name} (hillside 120 × 120)"
        lines.append(f"| `{shown}` | {wall:.3f} | {ratio:.2f} | {cpu:.3f} | {cpu_ratio:.2f} | "
                     f"≤ {target} | {'met' if ratio <= target else 'MISSED'} | "
                     f"{'met' if cpu_ratio <= target else 'MISSED'} |")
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
