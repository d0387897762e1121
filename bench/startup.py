#!/usr/bin/env python
"""Start-up of the command line, as whole processes, against ``python -c "import numpy, rasterio"``.

Each command runs ``--repeat`` times (default 7) after one warm-up run (the OS's file cache);
the table gives the median wall time and its ratio to the baseline measured in the same run, in
alternation with it, so that a busy machine slows both alike.  Targets: ``--help`` ≤ 1.2×,
``plan`` on the 120 × 120 hillside sample with GeoJSON only ≤ 1.8×, with ``--png`` ≤ 2.5×.
A fresh user's first plan (a new install, byte-compiled as pip does, an empty HOME and no
caches: ``XDG_CACHE_HOME``, ``MPLCONFIGDIR`` new) against the second, ≤ 1.25×: nothing is
compiled at run time.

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
TARGETS = {"help": 1.2, "plan": 1.8, "plan --png": 2.5}
FIRST_RUN_TARGET = 1.25


def commands(tmp: str) -> dict:
    plan = [str(BIN / "anisonav"), "plan", str(SAMPLE / "hillside.tif"), "--legend",
            str(SAMPLE / "legend.yaml"), "--pixel", "--start", "10,70", "--goal", "70,10",
            "-o", os.path.join(tmp, "p.geojson")]
    return {
        "baseline": [sys.executable, "-c", "import numpy, rasterio"],
        "engine floor": [sys.executable, "-c", "import numpy, rasterio, anisonav._engine"],
        "help": [str(BIN / "anisonav"), "--help"],
        "plan": plan,
        "plan --png": plan + ["--png", os.path.join(tmp, "p.png")],
    }


def timed(argv, env=None, cwd=None) -> tuple[float, float]:
    """Wall time and CPU time (user + system, the process and its threads) of one run."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                            cwd=cwd)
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


def first_and_second(repeat: int) -> tuple[float, float]:
    """Median wall times of a fresh user's first plan and of the plan run right after it.

    Each round installs the package afresh in a new folder (copied, then byte-compiled as pip
    does at install time) and runs with a new, empty HOME and caches."""
    import shutil

    import anisonav
    from anisonav import _engine

    package = Path(anisonav.__file__).resolve().parent
    # An editable install keeps the engine beside the sources' finder; the copy takes both.
    engine = Path(_engine.__file__).resolve()
    run = ("import sys; sys.meta_path[:] = [f for f in sys.meta_path "
           "if 'ScikitBuild' not in type(f).__name__]; from anisonav.cli.main import cli; cli()")
    firsts, seconds = [], []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            root = Path(tmp)
            shutil.copytree(package, root / "site" / "anisonav",
                            ignore=shutil.ignore_patterns("__pycache__"))
            shutil.copy2(engine, root / "site" / "anisonav" / engine.name)
            # as pip installs a package: its modules byte-compiled at install time
            subprocess.run([sys.executable, "-m", "compileall", "-q", str(root / "site")],
                           check=True)
            home = root / "home"
            home.mkdir()
            env = {"PATH": os.environ.get("PATH", ""), "HOME": str(home),
                   "XDG_CACHE_HOME": str(home / ".cache"), "PYTHONPATH": str(root / "site"),
                   "MPLCONFIGDIR": str(home / ".mpl")}
            plan = [sys.executable, "-c", run, "plan",
                    str(SAMPLE / "hillside.tif"), "--legend", str(SAMPLE / "legend.yaml"),
                    "--pixel", "--start", "10,70", "--goal", "70,10", "-o",
                    str(root / "p.geojson"), "--png", str(root / "p.png")]
            # run from the copy's folder: ``-c`` puts the working directory first on sys.path
            firsts.append(timed(plan, env, cwd=root)[0])
            seconds.append(timed(plan, env, cwd=root)[0])
    return statistics.median(firsts), statistics.median(seconds)


def environment() -> str:
    """Where it ran: the Python and the machine's load."""
    try:
        load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    except OSError:  # pragma: no cover - no load average on this system
        load = "unknown"
    return f"`{sys.executable}`; {os.cpu_count()} CPUs, load average {load}"


def report(medians: dict, repeat: int, first: tuple[float, float]) -> str:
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
    wall, cpu = medians["engine floor"]
    lines.append("| the baseline + `import anisonav._engine` (the compiled engine) | "
                 f"{wall:.3f} | {wall / base_wall:.2f} | {cpu:.3f} | {cpu / base_cpu:.2f} | "
                 "| | |")
    for name, target in TARGETS.items():
        wall, cpu = medians[name]
        ratio, cpu_ratio = wall / base_wall, cpu / base_cpu
        shown = "anisonav --help" if name == "help" else f"anisonav {name} (hillside 120 × 120)"
        lines.append(f"| `{shown}` | {wall:.3f} | {ratio:.2f} | {cpu:.3f} | {cpu_ratio:.2f} | "
                     f"≤ {target} | {'met' if ratio <= target else 'MISSED'} | "
                     f"{'met' if cpu_ratio <= target else 'MISSED'} |")
    first_wall, second_wall = first
    ratio = first_wall / second_wall
    lines += ["", "A fresh user's first `anisonav plan … --png` (a new install, an empty HOME "
              "and caches) against the second run, medians:", "",
              "| first (s) | second (s) | ratio | target | |", "|---|---|---|---|---|",
              f"| {first_wall:.3f} | {second_wall:.3f} | {ratio:.2f} | ≤ {FIRST_RUN_TARGET} | "
              f"{'met' if ratio <= FIRST_RUN_TARGET else 'MISSED'} |"]
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--out", default=str(ROOT / "bench" / "STARTUP.md"))
    args = parser.parse_args(argv)
    text = report(measure(args.repeat), args.repeat, first_and_second(args.repeat))
    print(text)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
