"""Allocation: which start of a multi-source search each cell is nearest (r.cost's ``nearest=``).

Every cell inherits the start of its parent in the search tree; a cell without a parent is a
start (its own) or unreached.  One compiled pass over the cells, each walked up to the first
cell whose start is known and the walk then filled in: O(cells) in all.
"""
from __future__ import annotations

import numpy as np

from ... import _engine

#: Allocation of unreached cells.
UNREACHED = -1


def allocate(direction, offsets, starts) -> np.ndarray:
    """The index (into ``starts``) of the start each cell's least-cost path comes from.

    Parameters
    ----------
    direction : (rows, cols) int8
        Arriving offset of each cell's search-tree arc (-1: a start or unreached).
    offsets : (K, 2) int64
        ``(dcol, drow)`` of the stencil.
    starts : sequence of (row, col)

    Returns
    -------
    (rows, cols) int32
        ``UNREACHED`` (-1) where no start reaches the cell.

    Examples
    --------
    >>> direction = np.array([[-1, 0, 0, -1]], dtype=np.int8)   # offset 0 steps east
    >>> allocate(direction, np.array([[1, 0]]), [(0, 0), (0, 3)]).tolist()
    [[0, 0, 0, 1]]
    """
    direction = np.asarray(direction)
    rows, cols = direction.shape
    nodes = np.array([r * cols + c for r, c in starts], dtype=np.int64)
    out = np.empty(rows * cols, dtype=np.int32)
    _engine.exact_allocate(np.ascontiguousarray(direction, dtype=np.int8).reshape(-1),
                           np.ascontiguousarray(offsets, dtype=np.int64), cols, nodes, out)
    return out.reshape(rows, cols)
