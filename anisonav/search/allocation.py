"""Allocation: which start of a multi-source search each cell is nearest (r.cost's ``nearest=``).

Every cell inherits the start of its parent in the search tree; a cell without a parent is a
start (its own) or unreached.  One compiled pass over the cells, each walked up to the first
cell whose start is known and the walk then filled in: O(cells) in all.
"""
from __future__ import annotations

import numpy as np

from .._jit import njit

#: Allocation of unreached cells.
UNREACHED = -1
_UNKNOWN = -2


@njit(cache=True, nogil=True)
def _allocate(parent, offsets, cols, start_nodes, out):
    n = parent.shape[0]
    out[:] = _UNKNOWN
    for i in range(start_nodes.shape[0]):
        s = start_nodes[i]
        if parent[s] < 0 and out[s] == _UNKNOWN:
            out[s] = i
    stack = np.empty(n, dtype=np.int64)
    for v in range(n):
        if out[v] != _UNKNOWN:
            continue
        top = 0
        x = np.int64(v)
        while out[x] == _UNKNOWN and parent[x] >= 0:
            stack[top] = x
            top += 1
            k = parent[x]
            x = x - offsets[k, 1] * cols - offsets[k, 0]
        if out[x] == _UNKNOWN:  # no parent and not a start: unreached
            out[x] = UNREACHED
        found = out[x]
        for j in range(top):
            out[stack[j]] = found
    return out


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
    _allocate(np.ascontiguousarray(direction, dtype=np.int8).reshape(-1),
              np.ascontiguousarray(offsets, dtype=np.int64), cols, nodes, out)
    return out.reshape(rows, cols)
