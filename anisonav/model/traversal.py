"""The one compiled walk of a straight segment through the cells of a raster.

Every use of the ``segment`` arc-cost rule goes through :func:`segment_pieces`: the stencil's
tabulated arcs (:func:`anisonav.model.stencils.segment_cells`) and the arbitrary segments of a
refined path (:mod:`anisonav.search.segments`, :mod:`anisonav.search.refine`).  It lives apart
from :mod:`~anisonav.model.stencils` so that reading the stencil sizes does not import numba.
"""
from __future__ import annotations

import numpy as np

from .._jit import njit

__all__ = ["segment_pieces"]


@njit(cache=True, nogil=True, inline="always")
def segment_pieces(x0, y0, x1, y1, cols, rows, fracs, edges):
    """Cells crossed by the segment (x0, y0) → (x1, y1), in order, with their length fractions.

    Fills ``cols``, ``rows``, ``fracs`` and ``edges`` (1: the piece runs along the vertical cell
    edge on the cell's west side, 2: along the horizontal edge on its north side, 0: inside)
    and returns how many pieces there are.  Consecutive pieces in one cell are merged.
    The buffers need ``|Δx| + |Δy| + 3`` entries.
    """
    dx, dy = x1 - x0, y1 - y0
    # next crossing of each family of lines, as the integer k of the line k + 1/2
    if dx > 0.0:
        kx, sx = np.floor(x0 - 0.5) + 1.0, 1.0
    elif dx < 0.0:
        kx, sx = np.ceil(x0 - 0.5) - 1.0, -1.0
    else:
        kx, sx = 0.0, 0.0
    if dy > 0.0:
        ky, sy = np.floor(y0 - 0.5) + 1.0, 1.0
    elif dy < 0.0:
        ky, sy = np.ceil(y0 - 0.5) - 1.0, -1.0
    else:
        ky, sy = 0.0, 0.0
    on_x = dx == 0.0 and (x0 + 0.5) == np.floor(x0 + 0.5)
    on_y = dy == 0.0 and (y0 + 0.5) == np.floor(y0 + 0.5)
    edge = 1 if on_x else (2 if on_y else 0)
    n = 0
    t0 = 0.0
    # each crossing's parameter is computed once, when its line becomes the next one
    tx = (kx + 0.5 - x0) / dx if sx != 0.0 else 2.0
    ty = (ky + 0.5 - y0) / dy if sy != 0.0 else 2.0
    while True:
        t1 = min(tx, ty, 1.0)
        if t1 > t0:
            mid = 0.5 * (t0 + t1)
            col = int(np.floor(x0 + mid * dx + 0.5))
            row = int(np.floor(y0 + mid * dy + 0.5))
            if n > 0 and cols[n - 1] == col and rows[n - 1] == row:
                fracs[n - 1] += t1 - t0
            else:
                cols[n], rows[n], fracs[n], edges[n] = col, row, t1 - t0, edge
                n += 1
            t0 = t1
        if t1 >= 1.0:
            return n
        if tx <= t1:
            kx += sx
            tx = (kx + 0.5 - x0) / dx
        if ty <= t1:
            ky += sy
            ty = (ky + 0.5 - y0) / dy
