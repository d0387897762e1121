"""Neighbourhood stencils: the pixel offsets a vehicle may move by in one arc (paper §3, Fig. 1).

The paper's 32 neighbours are the primitive integer vectors ``(m, n)`` with
``max(|m|, |n|) <= 3``; radius 1, 2, 3 and 4 give 8, 16, 32 and 48 offsets, and 4 is the
von Neumann neighbourhood.  :func:`~anisonav.model.traversal.segment_pieces` walks the cells any straight segment
crosses; the stencil's arcs and refined paths are costed by it alike.
"""
from __future__ import annotations

from functools import lru_cache
from math import atan2, gcd, pi

import numpy as np

NEIGHBOURHOODS = (4, 8, 16, 32, 48)
_RADIUS = {8: 1, 16: 2, 32: 3, 48: 4}


@lru_cache(maxsize=None)
def _offsets(size: int) -> tuple[tuple[int, int], ...]:
    if size == 4:
        cells = [(1, 0), (0, -1), (-1, 0), (0, 1)]
    elif size in _RADIUS:
        r = _RADIUS[size]
        cells = [
            (dc, dr)
            for dr in range(-r, r + 1)
            for dc in range(-r, r + 1)
            if (dc, dr) != (0, 0) and gcd(abs(dc), abs(dr)) == 1
        ]
    else:
        raise ValueError(f"neighbourhood must be one of {NEIGHBOURHOODS}, not {size}")

    def key(offset):
        dc, dr = offset
        # Counter-clockwise from east as seen on a north-up map (row index grows southwards),
        # nearer rings first: a fixed order, hence fixed tie-breaking in the search.
        angle = atan2(-dr, dc) % (2 * pi)
        return (max(abs(dc), abs(dr)), angle)

    return tuple(sorted(cells, key=key))


def stencil(size: int = 32) -> np.ndarray:
    """Pixel offsets of a neighbourhood.

    Parameters
    ----------
    size : int
        Number of neighbours: 4, 8, 16, 32 (the paper's) or 48.

    Returns
    -------
    offsets : (size, 2) ndarray of int64
        ``(dcol, drow)`` per arc; ``drow > 0`` is southwards on a north-up raster.

    Examples
    --------
    >>> stencil(8)[:3].tolist()
    [[1, 0], [1, -1], [0, -1]]
    >>> len(stencil(32))
    32
    """
    return np.array(_offsets(int(size)), dtype=np.int64)


def segment_cells(dcol: int, drow: int) -> list[tuple[int, int, float]]:
    """Cells crossed by the straight segment between two cell centres, with the fraction of length.

    Cells are unit squares centred on integer coordinates; the segment runs from the centre of
    cell ``(0, 0)`` to the centre of cell ``(dcol, drow)``.  A cell the segment only touches at a
    corner has zero length inside it and is not listed.  The same compiled traversal
    (:func:`~anisonav.model.traversal.segment_pieces`) costs any segment of a refined path.

    Returns
    -------
    list of (dcol, drow, fraction)
        In order along the segment; fractions sum to 1.

    Examples
    --------
    >>> segment_cells(1, 1)
    [(0, 0, 0.5), (1, 1, 0.5)]
    >>> [round(f, 4) for *_, f in segment_cells(2, 1)]
    [0.25, 0.25, 0.25, 0.25]
    """
    size = abs(dcol) + abs(drow) + 3
    cols, rows = np.empty(size, np.int64), np.empty(size, np.int64)
    fracs, edges = np.empty(size), np.empty(size, np.int64)
    from .traversal import segment_pieces  # the engine only when a table is built

    n = segment_pieces(0.0, 0.0, float(dcol), float(drow), cols, rows, fracs, edges)
    return [(int(cols[i]), int(rows[i]), float(fracs[i])) for i in range(n)]
