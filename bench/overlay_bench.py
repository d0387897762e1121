"""Overlay rendering time: anisonav's own renderer against the matplotlib one it replaced.

Usage::

    .venv/bin/python bench/overlay_bench.py            # prints a table, writes bench/OVERLAY.md
    .venv/bin/python bench/overlay_bench.py --repeat 3 -o /tmp/overlay.md

Both renderers draw the same overlays, side by side in the same process, each timed as the
median of ``--repeat`` calls after one warm-up call (matplotlib's font
cache stay out of the timings). The matplotlib renderer is anisonav 0.1's
``anisonav/render.py``, read from the git history (commit ``OLD_RENDERER``): nothing of it is
kept in the package. The cases are 1600-pixel overlays (the default ``--png-size``): a sample
map enlarged, the real-terrain sample with its hillshade, and a 4000² map shrunk.
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DEFAULT_OUTPUT = os.path.join(HERE, "OVERLAY.md")
#: The last commit with the matplotlib overlay renderer (anisonav/render.py).
OLD_RENDERER = "708724b"


def old_renderer():
    """anisonav 0.1's matplotlib renderer as a module, from git; None without git."""
    try:
        source = subprocess.run(["git", "-C", ROOT, "show", f"{OLD_RENDERER}:anisonav/render.py"],
                                capture_output=True, check=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    path = os.path.join(tempfile.mkdtemp(prefix="anisonav-old-render-"), "render.py")
    with open(path, "w", encoding="utf-8") as f:
        f.write(source.replace("from .io.atomic", "from anisonav.io.atomic")
                .replace("from .io.coords", "from anisonav.io.coords"))
    spec = importlib.util.spec_from_file_location("anisonav_old_render", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def sample_case(name, start, goal):
    import anisonav
    from anisonav.io.raster import read_labels
    from anisonav.terrain.load import field_of_raster

    raster = read_labels(os.path.join(ROOT, "sample_maps", name, f"{name}.tif"))
    legend = anisonav.load_legend(os.path.join(ROOT, "sample_maps", name, "legend.yaml"))
    field = field_of_raster(raster, legend)
    s, g = (start[1], start[0]), (goal[1], goal[0])
    result = anisonav.Planner(field).plan(s, [g])
    return dict(labels=raster.labels, legend=legend, paths=result.paths, starts=[s], goals=[g],
                nodata=raster.nodata, new=dict(transform=raster.transform, crs=raster.crs,
                                               field=field, name=f"{name}.tif"))


def big_case(n=4000):
    from anisonav.model.legend import parse_legend

    legend = parse_legend("units:\n"
                          "  - {value: 1, name: meadow, anisotropy: isotropic, eigenvalue: 1}\n"
                          "  - {value: 2, name: road, anisotropy: strong, eigenvalues: [5, -3], azimuth: 45}\n"
                          "  - {value: 3, name: lake, impassable: true}\n")
    labels = np.ones((n, n), dtype=np.uint8)
    yy, xx = np.ogrid[:n, :n]
    labels[np.abs(xx - yy) < n // 80] = 2
    labels[(xx - n * 0.7) ** 2 + (yy - n * 0.3) ** 2 < (n * 0.12) ** 2] = 3
    t = np.linspace(0, 1, 5000)
    path = np.stack([(n - 1) * t, (n - 1) * (0.5 + 0.4 * np.sin(6 * t) * t)], 1).clip(0, n - 1)
    return dict(labels=labels, legend=legend, paths=[path.astype(int)], starts=[tuple(path[0].astype(int))],
                goals=[tuple(path[-1].astype(int))], nodata=None, new={})


def timed(fn, repeat):
    """``(median seconds, "W×H")`` of ``fn()``, which returns PNG bytes."""
    data = fn()  # warm-up: compilation, caches
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    return statistics.median(times), f"{width}×{height}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("-o", "--output", default=DEFAULT_OUTPUT)
    args = parser.parse_args(argv)
    from anisonav.render import render_overlay

    old = old_renderer()
    cases = [("hillside (100², enlarged ×16)", sample_case("hillside", (62, 4), (40, 96))),
             ("jacksboro (420×360, hillshade)", sample_case("jacksboro", (60, 120), (360, 250))),
             ("synthetic 4000² (shrunk)", big_case())]
    rows = []
    for name, c in cases:
        common = (c["labels"], c["legend"], c["paths"], c["starts"], c["goals"])
        new = timed(lambda: render_overlay(*common, nodata=c["nodata"], max_size=1600, **c["new"]),
                    args.repeat)
        was = timed(lambda: old.render_overlay(*common, nodata=c["nodata"], max_size=1600),
                    args.repeat) if old else (float("nan"), "-")
        rows.append((name, *new, *was))
        print(f"{name:34s} anisonav {new[0]:7.3f} s ({new[1]})   matplotlib (0.1) {was[0]:7.3f} s "
              f"({was[1]})   ratio {new[0] / was[0]:5.2f}", flush=True)
    import matplotlib

    lines = ["# Overlay rendering: anisonav's renderer vs the matplotlib one (0.1)", "",
             f"`bench/overlay_bench.py`, median of {args.repeat} calls after a warm-up, both in "
             f"one process; numpy {np.__version__}, matplotlib "
             f"{matplotlib.__version__}, Python {sys.version.split()[0]}. The new overlays also "
             "draw a title, a scale bar and a north arrow (and the hillshade on jacksboro).", "",
             "The matplotlib renderer enlarged small rasters to 800 pixels at most; anisonav "
             "enlarges them to `--png-size` (1600), so on the first two rows it draws up to 4× "
             "as many pixels; the third row is the same 1600² picture size for both.", "",
             "| 1600-pixel overlay | anisonav | size | matplotlib (0.1) | size | ratio |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {n} | {a:.3f} s | {sa} | {b:.3f} s | {sb} | {a / b:.2f} |"
              for n, a, sa, b, sb in rows]
    with open(args.output, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
