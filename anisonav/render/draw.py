"""Anti-aliased drawing on an 8-bit RGB canvas: strokes, discs, filled polygons, compositing.

Every shape is first turned into a coverage mask (0..1 per pixel, computed with ``+ − × ÷`` and
``sqrt`` only, which IEEE 754 rounds exactly on every platform), quantised to 8 bits, then
blended into the canvas in integer arithmetic. Vertex coordinates are snapped to 1/256 pixel
before that, so that last-bit differences of upstream floating point (a transform, a libm
``sin``) cannot move a pixel. The pixel loops are the compiled engine's (``render_*``).

Coordinates are canvas pixels: ``x`` to the right, ``y`` down, pixel ``(i, j)`` covering
``[j, j+1) × [i, i+1)``, its centre at ``(j + 0.5, i + 0.5)``.
"""
from __future__ import annotations

import numpy as np

from .. import _engine

__all__ = ["snap", "add_stroke", "add_polygon", "stroke_coverage", "polygon_coverage", "blend",
           "hex_rgb", "dashes", "stroke", "fill"]

#: Vertices are snapped to this fraction of a pixel.
SNAP = 256.0


def hex_rgb(colour: str) -> tuple[int, int, int]:
    """``'#rrggbb'`` (or ``'#rgb'``) as three ints.

    Examples
    --------
    >>> hex_rgb("#d62728"), hex_rgb("#fff")
    ((214, 39, 40), (255, 255, 255))
    """
    h = colour.lstrip("#")
    if len(h) == 3:
        h = "".join(ch * 2 for ch in h)
    return tuple(int(h[i:i + 2], 16) for i in (0, 2, 4))


def snap(values) -> np.ndarray:
    """Coordinates rounded to 1/256 pixel (float64)."""
    return np.round(np.asarray(values, dtype=np.float64) * SNAP) / SNAP


def add_stroke(cov: np.ndarray, xs, ys, width: float) -> np.ndarray:
    """Max-combine into ``cov`` a polyline (a single point: a disc) ``width`` pixels wide."""
    xs, ys = snap(xs), snap(ys)
    if len(xs):
        _engine.render_stroke(cov, xs, ys, float(width) / 2.0)
    return cov


def add_polygon(cov: np.ndarray, xs, ys, samples: int = 4) -> np.ndarray:
    """Add into ``cov`` a filled polygon (vertices in order, not repeated); clip before use."""
    xs, ys = snap(xs), snap(ys)
    if len(xs) >= 3:
        _engine.render_polygon(cov, xs, ys, int(samples))
    return cov


def stroke_coverage(shape, xs, ys, width: float) -> np.ndarray:
    """Coverage ``(h, w)`` of a polyline (or a single point: a disc) of ``width`` pixels."""
    return add_stroke(np.zeros(shape, dtype=np.float64), xs, ys, width)


def polygon_coverage(shape, xs, ys, samples: int = 4) -> np.ndarray:
    """Coverage ``(h, w)`` of a filled polygon (vertices in order, not repeated)."""
    return np.minimum(add_polygon(np.zeros(shape, dtype=np.float64), xs, ys, samples), 1.0)


def blend(canvas: np.ndarray, coverage: np.ndarray, colour, opacity: float = 1.0) -> None:
    """Paint ``colour`` over ``canvas`` (uint8, (h, w, 3)) in place, weighted by ``coverage``.

    The weight is quantised to ``a`` in 0..255 and each channel becomes
    ``(old·(255 − a) + new·a + 127) // 255``: integers only, the same everywhere.
    """
    _engine.render_blend(canvas, np.asarray(coverage, dtype=np.float64),
                         np.asarray(colour, dtype=np.int64), 255.0 * float(opacity))


def _window(shape, xs, ys, reach):
    """``(i0, i1, j0, j1)``: the canvas rows and columns within ``reach`` of the points."""
    h, w = shape
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    i0 = max(0, int(np.floor(ys.min() - reach)))
    j0 = max(0, int(np.floor(xs.min() - reach)))
    i1 = min(h, int(np.floor(ys.max() + reach)) + 1)
    j1 = min(w, int(np.floor(xs.max() + reach)) + 1)
    return i0, max(i0, i1), j0, max(j0, j1)


def stroke(canvas, pieces, width: float, colour, opacity: float = 1.0) -> None:
    """Paint polylines ``[(xs, ys), ...]`` (one coverage: overlaps do not darken), ``width`` px."""
    pieces = [(np.asarray(x, float), np.asarray(y, float)) for x, y in pieces if len(x)]
    if not pieces:
        return
    i0, i1, j0, j1 = _window(canvas.shape[:2], np.concatenate([x for x, _ in pieces]),
                             np.concatenate([y for _, y in pieces]), width / 2 + 2)
    cov = np.zeros((i1 - i0, j1 - j0))
    for x, y in pieces:
        add_stroke(cov, x - j0, y - i0, width)
    blend(canvas[i0:i1, j0:j1], cov, colour, opacity)


def fill(canvas, polygons, colour, opacity: float = 1.0, extra=None) -> None:
    """Paint filled polygons ``[(xs, ys), ...]`` (and strokes ``extra`` = ``[(xs, ys, width)]``)."""
    extra = extra or []
    xs = np.concatenate([np.asarray(x, float) for x, _ in polygons] + [np.asarray(x, float) for x, _, _ in extra])
    ys = np.concatenate([np.asarray(y, float) for _, y in polygons] + [np.asarray(y, float) for _, y, _ in extra])
    if not len(xs):
        return
    i0, i1, j0, j1 = _window(canvas.shape[:2], xs, ys, 3)
    cov = np.zeros((i1 - i0, j1 - j0))
    for x, y in polygons:
        add_polygon(cov, np.asarray(x, float) - j0, np.asarray(y, float) - i0)
    cov = np.minimum(cov, 1.0)
    for x, y, width in extra:
        add_stroke(cov, np.asarray(x, float) - j0, np.asarray(y, float) - i0, width)
    blend(canvas[i0:i1, j0:j1], cov, colour, opacity)


def dashes(xs, ys, on: float, off: float) -> list:
    """The "on" pieces of a dashed polyline, as ``[(xs, ys), ...]`` (pixel lengths)."""
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    pieces, period = [], on + off
    seg = np.hypot(np.diff(xs), np.diff(ys))
    start = np.concatenate([[0.0], np.cumsum(seg)])
    total = start[-1]
    s = 0.0
    while s < total:
        e = min(s + on, total)
        ts = [s] + [t for t in start[1:-1] if s < t < e] + [e]
        px = np.interp(ts, start, xs)
        py = np.interp(ts, start, ys)
        pieces.append((px, py))
        s += period
    return pieces
