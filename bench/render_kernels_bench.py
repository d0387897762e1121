"""The rasteriser's kernels: the C++ engine against the numba kernels it replaced.

Usage::

    .venv/bin/python bench/render_kernels_bench.py [--repeat 5]

The numba kernels are read from the git history (commit ``NUMBA_RENDER``, the last one with
them) and compiled here; each kernel is timed warm, in CPU time, as the median (and the best)
of ``--repeat`` calls on the same 1600-pixel inputs as the C++ one, the two called in turn in
one process. Needs git and numba.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import types

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: The last commit with the numba rasteriser (anisonav/render/{draw,scene,terrain}.py).
NUMBA_RENDER = "9735bea"


def numba_module(path):
    """The module at ``path`` as of ``NUMBA_RENDER``, its relative imports made absolute."""
    source = subprocess.run(["git", "-C", ROOT, "show", f"{NUMBA_RENDER}:{path}"],
                            capture_output=True, check=True, text=True).stdout
    source = source.replace("from .._jit import", "from anisonav._jit import").replace(
        "from .draw import", "from anisonav.render.draw import")
    name = "numba_" + os.path.basename(path)[:-3]
    # numba caches compiled kernels beside their source file: a file of its own, out of the tree
    filename = os.path.join(tempfile.mkdtemp(prefix="anisonav-numba-render-"), f"{name}.py")
    with open(filename, "w", encoding="utf-8") as f:
        f.write(source)
    module = types.ModuleType(name)
    module.__file__ = filename
    sys.modules[name] = module
    exec(compile(source, filename, "exec"), module.__dict__)
    return module


def side_by_side(first, second, repeat):
    """Median and best CPU seconds of each, the two called in turn (the same load for both).

    CPU time rather than wall time: on a shared machine the wall clock mostly measures the
    other processes."""
    first(), second()  # warm-up: numba compiles here
    times = ([], [])
    for _ in range(repeat):
        for fn, out in zip((first, second), times):
            t0 = time.process_time()
            fn()
            out.append(time.process_time() - t0)
    return [(statistics.median(t), min(t)) for t in times]


def inputs(size=1600):
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 1.0, 5000)
    xs = np.round((size - 1) * t * 256.0) / 256.0
    ys = np.round((size - 1) * (0.5 + 0.4 * np.sin(6 * t) * t) * 256.0) / 256.0
    ring = np.linspace(0.0, 2.0 * np.pi, 40)[:-1]
    px = np.round((size / 2 + size * 0.3 * np.cos(ring)) * 256.0) / 256.0
    py = np.round((size / 2 + size * 0.3 * np.sin(3 * ring)) * 256.0) / 256.0
    rows = cols = 400  # a 400² raster drawn on 1600² pixels, with hillshade
    index = rng.integers(0, 4, (rows, cols)).astype(np.uint8)
    cell = (np.arange(size) * rows) // size
    return dict(xs=xs, ys=ys, px=px, py=py, index=index, size=size,
                ri=np.broadcast_to(cell[:, None], (size, size)),
                ci=np.broadcast_to(cell[None, :], (size, size)),
                inside=np.broadcast_to(np.True_, (size, size)),
                lut=rng.integers(0, 256, (4, 3)).astype(np.int64),
                hatched=np.array([False, True, False, False]),
                nodata=np.array([False, False, True, False]),
                factor=rng.integers(300, 1500, (rows, cols)).astype(np.int64),
                outside=np.array([255, 255, 255], dtype=np.int64),
                coverage=rng.uniform(-0.2, 1.2, (size, size)))


def cases(c):
    """``{kernel: (numba call, C++ call)}`` on the same inputs."""
    from anisonav import _engine

    draw = numba_module("anisonav/render/draw.py")
    scene = numba_module("anisonav/render/scene.py")
    terrain = numba_module("anisonav/render/terrain.py")
    n = c["size"]
    cov = np.zeros((n, n))
    canvas = np.full((n, n, 3), 128, dtype=np.uint8)
    out, mask = np.empty((n, n, 3), np.uint8), np.empty((n, n), np.bool_)
    cells = (c["index"], c["ri"], c["ci"], c["inside"], c["lut"], c["hatched"], c["nodata"])
    colour = np.array([214, 39, 40], dtype=np.int64)
    return {
        "stroke (5000 points, 6 px)": (
            lambda: draw._stroke(cov, c["xs"], c["ys"], 3.0),
            lambda: _engine.render_stroke(cov, c["xs"], c["ys"], 3.0)),
        "polygon (39 vertices, 4² samples)": (
            lambda: draw._polygon(cov, c["px"], c["py"], 4),
            lambda: _engine.render_polygon(cov, c["px"], c["py"], 4)),
        "blend (1600²)": (
            lambda: draw._blend(canvas, c["coverage"], colour, 255.0 * 0.75),
            lambda: _engine.render_blend(canvas, c["coverage"], colour, 255.0 * 0.75)),
        "cells (1600², hillshade)": (
            lambda: scene._paint_cells(out, mask, *cells, c["factor"], True, 1, c["outside"],
                                       False),
            lambda: _engine.render_paint_cells(out, mask, *cells, c["outside"], False,
                                               c["factor"], 1)),
        "cells (1600², flat)": (
            lambda: scene._paint_cells(out, mask, *cells, c["factor"], False, 1, c["outside"],
                                       False),
            lambda: _engine.render_paint_cells(out, mask, *cells, c["outside"], False, None, 1)),
        "presence (400²)": (
            lambda: terrain._present(c["index"], 4),
            lambda: _engine.render_present(c["index"], np.zeros(4, np.bool_))),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.2f} (1 min), {os.cpu_count()} cores")
    for name, (numba_call, cpp_call) in cases(inputs()).items():
        (a, best_a), (b, best_b) = side_by_side(numba_call, cpp_call, args.repeat)
        print(f"{name:34s} numba {a * 1e3:8.2f} ms (best {best_a * 1e3:8.2f})   C++ "
              f"{b * 1e3:8.2f} ms (best {best_b * 1e3:8.2f})   C++/numba {b / a:5.2f} "
              f"(best {best_b / best_a:5.2f})", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
