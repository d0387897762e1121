"""The ellipse certificate: a window no path costing at most ``U`` can leave.

Every reduced arc cost ``w − ⟨ℓ, g⟩`` is at least ``m · |g|``, ``m`` the least reduced cost per
metre over the stencil directions and *every* passable unit of the legend (present in a window
or not; :func:`least_rate`).  A path from ``s`` to ``g`` through a cell ``x`` is at least as
long as the broken line ``s → x → g``, so its reduced cost is at least

    m · (|X_x − X_s| + |X_g − X_x|).

If a path of reduced cost ``U`` is known (any feasible path: an upper bound of the optimum),
an optimal path visits only cells with ``|X_x − X_s| + |X_g − X_x| ≤ U / m``: an ellipse with
foci ``s`` and ``g``.  A window holding the ellipse of every goal therefore holds an optimal
path to each goal, and the optimum within the window is the optimum within the whole raster —
whatever lies outside it.  Arcs between two cells of a (convex) window cross only cells of
the window, so the window's graph has every arc such a path uses.

:func:`ellipse_window` gives the bounding box of those ellipses (in cells, grown by one against
rounding); it needs no labels at all, only ``m``, the raster's ground metric and ``U``.
"""
from __future__ import annotations

import numpy as np

#: Rates are shrunk by this factor so that rounding never makes the ellipse too small.
SAFETY = 1.0 - 1e-9


def least_rate(field, tables, potential) -> float:
    """Least reduced cost per metre ``m`` of the field's units (all of them, present or not).

    0 when some passable unit costs nothing (no ellipse then); per-cell coefficient fields
    (terrain) are not handled (returns 0).
    """
    from .coarse import cell_rates

    rates = cell_rates(field, tables, potential)
    if rates is None or not np.isfinite(rates).any():
        return 0.0
    return max(float(rates[np.isfinite(rates)].min()) * SAFETY, 0.0)


def ellipse_window(start, goals, uppers, rate, metric, shape):
    """Rows ``row0:row1`` and columns ``col0:col1`` holding the ellipse of every goal.

    Parameters
    ----------
    start : (row, col)
    goals : list of (row, col)
    uppers : list of float
        An upper bound of the reduced cost from the start to each goal (+inf: none known).
    rate : float
        :func:`least_rate` (> 0).
    metric : (2, 2) float64
        Pixel (col, row) → ground metres (the raster's Jacobian; one for the whole raster).
    shape : (rows, cols)
        The raster's, to clip to.

    Returns
    -------
    (row0, row1, col0, col1) or None
        None when a bound is infinite or the rate is not positive.

    Examples
    --------
    A unit rate on 1 m pixels, foci 6 cells apart and a path of cost 10: a = 5, b = 4.

    >>> ellipse_window((10, 10), [(10, 16)], [10.0], 1.0, np.eye(2), (100, 100))
    (5, 16, 7, 20)
    """
    if not rate > 0.0:
        return None
    metric = np.asarray(metric, dtype=float)
    inverse = np.linalg.inv(metric)
    s = np.array([start[1], start[0]], dtype=float)  # pixel (col, row)
    lo = np.array([np.inf, np.inf])
    hi = -lo
    for goal, upper in zip(goals, uppers):
        if not np.isfinite(upper):
            return None
        g = np.array([goal[1], goal[0]], dtype=float)
        S, G = metric @ s, metric @ g
        focal = float(np.linalg.norm(G - S))
        a = max(float(upper) / rate, focal) / 2.0  # semi-major axis, metres
        b = np.sqrt(max(a * a - focal * focal / 4.0, 0.0))
        u = (G - S) / focal if focal > 0.0 else np.array([1.0, 0.0])
        v = np.array([-u[1], u[0]])
        centre = (s + g) / 2.0
        # Pixel image of the ellipse: centre + M⁻¹(a cos t · u + b sin t · v).
        half = np.hypot(a * (inverse @ u), b * (inverse @ v))
        lo = np.minimum(lo, centre - half)
        hi = np.maximum(hi, centre + half)
    col0, row0 = (int(x) for x in np.floor(lo) - 1)
    col1, row1 = (int(x) for x in np.ceil(hi) + 2)  # exclusive, one cell of slack
    rows, cols = shape
    return max(row0, 0), min(row1, rows), max(col0, 0), min(col1, cols)
