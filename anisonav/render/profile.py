"""The elevation profile (``plan --profile``): the height along each path, and the cost
accumulated from the start, against the distance driven.

Drawn by anisonav's own renderer (:mod:`.draw`, :mod:`.text`, :mod:`.png`), as the overlays
are: the same inputs give the same pixels whatever the versions of matplotlib, Pillow or
FreeType.  Two panels share the distance axis (metres on the ground): above, the height
(metres, interpolated bilinearly from the DEM, :mod:`anisonav.terrain.profile`); below, the
cost from the start (the cost field at each sample).  Axes carry round ticks (1, 2 or 5 times a
power of ten) labelled in plain numbers; several paths are drawn in the overlay's path colours
and named ``path to goal 0``, ``1``, … as the overlay's legend and the GeoJSON's ``goal_index``
name them.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["render_profile", "nice_ticks"]

WIDTH, HEIGHT = 900, 560
_LEFT, _RIGHT, _TOP, _GAP, _BOTTOM = 86, 24, 44, 44, 58
_AXIS = (60, 60, 60)
_GRID = (225, 225, 225)


def nice_ticks(low: float, high: float, count: int = 6) -> list:
    """Round tick values covering ``[low, high]``: multiples of 1, 2 or 5 × 10^k.

    >>> nice_ticks(0, 1149.75)
    [0.0, 200.0, 400.0, 600.0, 800.0, 1000.0, 1200.0]
    >>> nice_ticks(412.5, 418.0)
    [412.0, 413.0, 414.0, 415.0, 416.0, 417.0, 418.0]
    """
    if not (math.isfinite(low) and math.isfinite(high)):
        return [0.0, 1.0]
    if high <= low:
        low, high = low - 1.0, high + 1.0
    raw = (high - low) / max(1, count)
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 5, 10) if m * power >= raw)
    first = math.floor(low / step + 1e-9) * step
    ticks = []
    value = first
    while value <= high + step * (1 - 1e-9):
        ticks.append(round(value, 12) + 0.0)
        if value >= high - step * 1e-9:
            break
        value += step
    return ticks


def _tick_text(value: float) -> str:
    """A tick's label: whole numbers without decimals (``5,000``), others as people read them."""
    from .numbers import format_number

    if float(value).is_integer():
        return format_number(value).split(".")[0]
    return format_number(value)


def _panel(canvas, box, series, ticks_x, label_y, font, colours):
    """One panel: frame, grid, ticks, lines; ``series`` [(x, y)], ``box`` (x0, y0, x1, y1)."""
    from .draw import stroke

    x0, y0, x1, y1 = box
    ys = np.concatenate([y[np.isfinite(y)] for _, y in series] or [np.zeros(1)])
    ticks_y = nice_ticks(float(ys.min()) if ys.size else 0.0,
                         float(ys.max()) if ys.size else 1.0, 4)
    lo_x, hi_x = ticks_x[0], ticks_x[-1]
    lo_y, hi_y = ticks_y[0], ticks_y[-1]

    def px(v):
        return x0 + (np.asarray(v, float) - lo_x) / (hi_x - lo_x) * (x1 - x0)

    def py(v):
        return y1 - (np.asarray(v, float) - lo_y) / (hi_y - lo_y) * (y1 - y0)

    for t in ticks_y:
        y = float(py(t))
        stroke(canvas, [([x0, x1], [y, y])], 1.0, _GRID)
        text = _tick_text(t)
        font.draw(canvas, int(x0 - 8 - font.width(text)), int(round(y + font.ascent / 2 - 1)),
                  text, _AXIS)
    for t in ticks_x:
        x = float(px(t))
        stroke(canvas, [([x, x], [y0, y1])], 1.0, _GRID)
    for (x, y), colour in zip(series, colours):
        ok = np.isfinite(y)
        if ok.sum() >= 1:
            stroke(canvas, [(px(x[ok]), py(y[ok]))], 2.0, colour)
    stroke(canvas, [([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0])], 1.0, _AXIS)
    font.draw(canvas, int(x0), int(y0 - 8), label_y, _AXIS)
    return px


def render_profile(profiles, title: str | None = None, distance_unit: str = "m") -> bytes:
    """The profile PNG.

    Parameters
    ----------
    profiles : list of (distance, height, cost) arrays
        Per path: the samples' ground distance from the start, height and accumulated cost.
    title : str, optional
        The first line (e.g. the raster's name and the route).
    distance_unit : str
        The distance's unit (``m``; ``cells`` for an ungeoreferenced raster).
    """
    from .draw import hex_rgb
    from .png import encode_png
    from .scene import PATH_COLOURS
    from .text import BOLD, font

    regular, bold = font(), font(BOLD)
    canvas = np.full((HEIGHT, WIDTH, 3), 255, dtype=np.uint8)
    colours = [hex_rgb(PATH_COLOURS[i % len(PATH_COLOURS)]) for i in range(len(profiles))]
    far = max([float(np.nanmax(d)) for d, _, _ in profiles if len(d)] or [1.0])
    ticks_x = nice_ticks(0.0, far if far > 0 else 1.0, 8)
    panel = (HEIGHT - _TOP - _GAP - _BOTTOM) // 2
    x0, x1 = _LEFT, WIDTH - _RIGHT
    top = (x0, _TOP + 10, x1, _TOP + 10 + panel)
    bottom = (x0, _TOP + 10 + panel + _GAP, x1, _TOP + 10 + 2 * panel + _GAP)
    _panel(canvas, top, [(d, h) for d, h, _ in profiles], ticks_x, "elevation (m)", regular,
           colours)
    px = _panel(canvas, bottom, [(d, c) for d, _, c in profiles], ticks_x,
                "cost from the start", regular, colours)
    base = bottom[3] + 4 + regular.ascent
    for t in ticks_x:
        text = _tick_text(t)
        regular.draw(canvas, int(round(float(px(t)) - regular.width(text) / 2)), base, text,
                     _AXIS)
    label = f"distance ({distance_unit})"
    regular.draw(canvas, (x0 + x1 - regular.width(label)) // 2, base + regular.line_height + 4,
                 label, _AXIS)
    bold.draw(canvas, x0, 8 + bold.ascent, title or "elevation profile", (20, 20, 20))
    if len(profiles) > 1:  # the legend: one colour per goal, numbered from 0
        x = x1
        for i in reversed(range(len(profiles))):
            text = f"path to goal {i}"
            x -= regular.width(text) + 30
            canvas[_TOP - 2:_TOP + 1, x:x + 20] = colours[i]
            regular.draw(canvas, x + 24, _TOP + 4, text, _AXIS)
    return encode_png(canvas)
