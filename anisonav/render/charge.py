"""A battery path coloured by its charge: a fixed colour ramp from empty to full, along the path.

A path planned with a battery (``path.battery``, :class:`~anisonav.search.exact.battery.BatteryUse`)
is drawn in the colour of its charge instead of one colour: :data:`CHARGE_RAMP` from an empty
battery (0) to a full one (the capacity), the charge interpolated linearly along each segment
between the charges at its vertices and quantised to :data:`LEVELS` colours, so that the picture
is the same on every platform.  The ramp's blue channel rises from empty to full (a test reads
it back).
"""
from __future__ import annotations

import numpy as np

from .draw import hex_rgb, stroke

__all__ = ["CHARGE_RAMP", "LEVELS", "charge_colour", "charge_fractions", "stroke_by_charge"]

#: From empty to full: dark red, purple, blue (clear of the terrain's greens and browns, the
#: switchbacks' yellow glow and the white halo).
CHARGE_RAMP = ("#a50026", "#7b3294", "#1a5fd6")
#: Colours of the ramp drawn.
LEVELS = 64
#: The path is cut into pieces at most this many canvas pixels long, each in one colour.
PIECE_PX = 4.0


def charge_colour(fraction: float) -> tuple[int, int, int]:
    """The ramp's colour of a charge ``fraction`` of the capacity (clipped to 0..1), quantised."""
    level = int(np.floor(min(max(float(fraction), 0.0), 1.0) * (LEVELS - 1) + 0.5))
    t = level / (LEVELS - 1) * (len(CHARGE_RAMP) - 1)
    i = min(int(t), len(CHARGE_RAMP) - 2)
    a, b = np.array(hex_rgb(CHARGE_RAMP[i])), np.array(hex_rgb(CHARGE_RAMP[i + 1]))
    return tuple(int(v) for v in np.floor(a + (b - a) * (t - i) + 0.5))


def charge_fractions(path) -> np.ndarray | None:
    """The charge at each vertex of a battery path as a share of the capacity (None: no
    battery, or a profile that does not match the vertices drawn)."""
    use = getattr(path, "battery", None)
    if use is None or not getattr(use, "capacity", 0):
        return None
    return np.asarray(use.charge_profile, dtype=float) / float(use.capacity)


def stroke_by_charge(canvas, x, y, fractions, width: float) -> None:
    """Stroke the polyline ``(x, y)`` (canvas pixels) in the ramp's colours of ``fractions``
    (one per vertex): pieces of at most :data:`PIECE_PX`, drawn in path order."""
    x, y, f = (np.asarray(v, dtype=float) for v in (x, y, fractions))
    if len(x) < 2:
        return
    lengths = np.hypot(np.diff(x), np.diff(y))
    pieces = np.maximum(np.ceil(lengths / PIECE_PX).astype(np.int64), 1)
    seg = np.repeat(np.arange(len(lengths)), pieces)
    first = np.concatenate([[0], np.cumsum(pieces)[:-1]])
    t0 = (np.arange(len(seg)) - first[seg]) / pieces[seg]
    t1 = t0 + 1.0 / pieces[seg]
    xs0, ys0 = x[seg] + (x[seg + 1] - x[seg]) * t0, y[seg] + (y[seg + 1] - y[seg]) * t0
    xs1, ys1 = x[seg] + (x[seg + 1] - x[seg]) * t1, y[seg] + (y[seg + 1] - y[seg]) * t1
    middle = f[seg] + (f[seg + 1] - f[seg]) * (t0 + t1) / 2.0
    for k in range(len(seg)):  # pieces, not cells: a few hundred on a long path
        stroke(canvas, [([xs0[k], xs1[k]], [ys0[k], ys1[k]])], width, charge_colour(middle[k]))
