"""Label-correcting search for arcs of any sign, with negative-loop detection.

Bellman–Ford–Moore with a FIFO queue and Tarjan's subtree disassembly (Cherkassky & Goldberg,
*Negative-cycle detection algorithms*, 1996: "BFCT").  The shortest-path tree is kept as a
threaded preorder list (a cell follows its parent, so a subtree is the run of cells after its
root whose parents lie in it: no depths needed).  When a cell ``v`` improves, its subtree is cut
out of the tree (its labels are stale; its cells are dropped from the queue) and if the scanning
cell ``u`` lies in that subtree, the tree path ``v → … → u`` plus the arc ``u → v`` is a loop of
negative cost: reported at once, in ``O(n)`` per disassembly amortised.

Search state per cell: ``dist`` 8 bytes, ``parent`` 1, the thread (next, prev) 8, the FIFO 4
and two flags: 23 bytes.

**A cost cap** (``max_cost``: ``limit``, a bound on reduced labels beyond which no cell is
within the cap).  Arcs may be negative here, so a label above ``limit`` can still lead to a cell
below it; but a least-cost path is simple, and a simple path leaves each cell at most once, so
its reduced cost is at least ``slack``, the sum over the cells of their cheapest outgoing arc's
reduced cost where that is negative.  A relaxation to a label above ``limit − slack`` can thus
lead to no cell within the cap, and is not made: the search stops at the cap plus the largest
gain any simple path can make.  A pass over the arcs of the cells that may have a negative one
computes ``slack``, once per prepared graph (:data:`SLACK`; the planner passes the cells near
units with a negative reduced arc, and prunes nothing where those are many: the bound would
be loose, and the pass as dear as a search).  The bound is tight only where gaining cells are
few (its size grows with their number): there most of the map beyond the cap is never
labelled.  Cells within the
cap keep their exact labels: every label on their least-cost path is at most
``limit − slack``.  A negative loop with a cell the search reaches within the cap is still
reported (going round it from there keeps labels below ``limit − slack``, since each part of
it is a simple path); one reachable only beyond the cap is not looked for.
"""
from __future__ import annotations

import numpy as np

from .._jit import njit
from .arcs import (
    ORIGIN,
    SEGMENT,
    arc_head,
    origin_cell_cost,
    origin_cell_rwalk_cost,
    origin_cell_tobler_cost,
    origin_cell_vf_cost,
    origin_table_cost,
    origin_table_rwalk_cost,
    origin_table_tobler_cost,
    origin_table_vf_cost,
    segment_cell_cost,
    segment_cell_rwalk_cost,
    segment_cell_tobler_cost,
    segment_cell_vf_cost,
    segment_table_cost,
    segment_table_rwalk_cost,
    segment_table_tobler_cost,
    segment_table_vf_cost,
)
from .slopes import RWALK, TOBLER, VERTICAL_FACTOR

NO_LOOP = -1


@njit(cache=True, nogil=True, inline="always")
def _tree_parent(x, parent, offsets, cols, root):
    """The tree parent of cell x: where its arriving arc starts, or the root for a top cell."""
    k = parent[x]
    if k < 0:
        return root
    return x - offsets[k, 1] * cols - offsets[k, 0]


@njit(nogil=True, inline="always")
def _slack(inside_cost, arrays, potential, candidates):
    """The least reduced cost a simple path can have (≤ 0): the sum over the passable cells of
    their cheapest outgoing arc's reduced cost, where negative (module docstring); only the
    ``candidates`` cells (a boolean mask) can have a negative arc."""
    unit_index, passable, row_class, offsets = arrays.unit_index, arrays.passable, arrays.row_class, arrays.offsets
    rows, cols = unit_index.shape
    total = 0.0
    for row in range(rows):
        klass = row_class[row]
        for col in range(cols):
            if not candidates[row, col] or not passable[unit_index[row, col]]:
                continue
            least = 0.0
            for k in range(offsets.shape[0]):
                if arc_head(offsets, rows, cols, row, col, k) < 0:
                    continue
                w = inside_cost(arrays, row, col, k)
                if w != np.inf and w - potential[klass, k] < least:
                    least = w - potential[klass, k]
            total += least
    return total


@njit(nogil=True, inline="always")
def _label_correcting(inside_cost, arrays, potential, starts, seeds, tolerance, dist, parent,
                      bound):
    """Shortest (reduced) distances from the ``starts`` (distinct cells, start ``i`` seeded with
    ``seeds[i]``), or from every cell at once (each at 0) if ``starts`` is empty; no label
    above ``bound`` is made (``inf``: no cap; with a cap, ``limit − slack``: module docstring).

    Returns ``(u, k)``: ``u == NO_LOOP`` when distances are final; otherwise the arc from cell
    ``u`` by offset ``k`` closes a negative loop whose other cells are ``u``'s tree ancestors up
    to the arc's head (follow ``parent``).
    """
    unit_index, passable, row_class, offsets = arrays.unit_index, arrays.passable, arrays.row_class, arrays.offsets
    rows, cols = unit_index.shape
    n = rows * cols
    root = n  # a virtual root: the start's parent, or the zero-cost source of every cell
    nxt = np.empty(n + 1, dtype=np.int32)
    prv = np.empty(n + 1, dtype=np.int32)
    in_tree = np.zeros(n + 1, dtype=np.bool_)
    queued = np.zeros(n, dtype=np.bool_)
    queue = np.empty(n, dtype=np.int32)
    head = 0
    count = 0
    in_tree[root] = True
    # Thread the initial children of the root: the starts in their order, or every cell.
    last = root
    every = starts.shape[0] == 0
    for i in range(n if every else starts.shape[0]):
        v = i if every else np.int64(starts[i])
        if not passable[unit_index[v // cols, v % cols]]:
            continue
        dist[v] = 0.0 if every else seeds[i]
        in_tree[v] = True
        nxt[last] = v
        prv[v] = last
        last = v
        queue[(head + count) % n] = v
        queued[v] = True
        count += 1
    nxt[last] = root
    prv[root] = last
    n_offsets = offsets.shape[0]
    while count > 0:
        u = queue[head]
        head = (head + 1) % n
        count -= 1
        queued[u] = False
        if not in_tree[u]:
            continue  # cut out with a stale label; it comes back when it improves
        row = u // cols
        col = u % cols
        du = dist[u]
        klass = row_class[row]
        for k in range(n_offsets):
            v = arc_head(offsets, rows, cols, row, col, k)
            if v < 0:
                continue
            w = inside_cost(arrays, row, col, k)
            if w == np.inf:
                continue
            nd = du + w - potential[klass, k]
            if not nd < dist[v] - tolerance or nd > bound:
                continue
            dist[v] = nd
            if in_tree[v]:
                # Disassemble v's subtree (the run after v of cells whose parent is cut); finding
                # u inside means u -> v closes a negative loop.
                in_tree[v] = False
                x = nxt[v]
                while x != root and not in_tree[_tree_parent(x, parent, offsets, cols, root)]:
                    if x == u:
                        return u, k
                    in_tree[x] = False
                    x = nxt[x]
                nxt[prv[v]] = x
                prv[x] = prv[v]
            parent[v] = k
            in_tree[v] = True
            after = nxt[u]
            nxt[v] = after
            prv[after] = v
            nxt[u] = v
            prv[v] = u
            if not queued[v]:
                queue[(head + count) % n] = v
                queued[v] = True
                count += 1
    return NO_LOOP, 0


# One cached kernel per arc-cost variant, as for Dijkstra.

@njit(cache=True, nogil=True)
def _lc_segment_table(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(segment_table_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_origin_table(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(origin_table_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_segment_cell(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(segment_cell_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_origin_cell(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(origin_cell_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_segment_table_rwalk(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(segment_table_rwalk_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_segment_table_tobler(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(segment_table_tobler_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_segment_table_vf(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(segment_table_vf_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_origin_table_rwalk(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(origin_table_rwalk_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_origin_table_tobler(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(origin_table_tobler_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_origin_table_vf(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(origin_table_vf_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_segment_cell_rwalk(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(segment_cell_rwalk_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_segment_cell_tobler(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(segment_cell_tobler_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_segment_cell_vf(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(segment_cell_vf_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_origin_cell_rwalk(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(origin_cell_rwalk_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_origin_cell_tobler(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(origin_cell_tobler_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


@njit(cache=True, nogil=True)
def _lc_origin_cell_vf(arrays, potential, starts, seeds, tolerance, dist, parent, bound):
    return _label_correcting(origin_cell_vf_cost, arrays, potential, starts, seeds, tolerance, dist,
                             parent, bound)


# The slack of each variant (computed once per prepared graph with a cost cap).

@njit(cache=True, nogil=True)
def _slack_segment_table(arrays, potential, candidates):
    return _slack(segment_table_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_origin_table(arrays, potential, candidates):
    return _slack(origin_table_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_segment_cell(arrays, potential, candidates):
    return _slack(segment_cell_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_origin_cell(arrays, potential, candidates):
    return _slack(origin_cell_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_segment_table_rwalk(arrays, potential, candidates):
    return _slack(segment_table_rwalk_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_segment_table_tobler(arrays, potential, candidates):
    return _slack(segment_table_tobler_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_segment_table_vf(arrays, potential, candidates):
    return _slack(segment_table_vf_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_origin_table_rwalk(arrays, potential, candidates):
    return _slack(origin_table_rwalk_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_origin_table_tobler(arrays, potential, candidates):
    return _slack(origin_table_tobler_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_origin_table_vf(arrays, potential, candidates):
    return _slack(origin_table_vf_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_segment_cell_rwalk(arrays, potential, candidates):
    return _slack(segment_cell_rwalk_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_segment_cell_tobler(arrays, potential, candidates):
    return _slack(segment_cell_tobler_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_segment_cell_vf(arrays, potential, candidates):
    return _slack(segment_cell_vf_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_origin_cell_rwalk(arrays, potential, candidates):
    return _slack(origin_cell_rwalk_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_origin_cell_tobler(arrays, potential, candidates):
    return _slack(origin_cell_tobler_cost, arrays, potential, candidates)

@njit(cache=True, nogil=True)
def _slack_origin_cell_vf(arrays, potential, candidates):
    return _slack(origin_cell_vf_cost, arrays, potential, candidates)


#: The label-correcting kernel of each variant, keyed like :func:`anisonav.search.arcs.variant`.
LABEL_CORRECTING = {
    (SEGMENT, False, 0): _lc_segment_table,
    (ORIGIN, False, 0): _lc_origin_table,
    (SEGMENT, True, 0): _lc_segment_cell,
    (ORIGIN, True, 0): _lc_origin_cell,
    (SEGMENT, False, RWALK): _lc_segment_table_rwalk,
    (SEGMENT, False, TOBLER): _lc_segment_table_tobler,
    (SEGMENT, False, VERTICAL_FACTOR): _lc_segment_table_vf,
    (ORIGIN, False, RWALK): _lc_origin_table_rwalk,
    (ORIGIN, False, TOBLER): _lc_origin_table_tobler,
    (ORIGIN, False, VERTICAL_FACTOR): _lc_origin_table_vf,
    (SEGMENT, True, RWALK): _lc_segment_cell_rwalk,
    (SEGMENT, True, TOBLER): _lc_segment_cell_tobler,
    (SEGMENT, True, VERTICAL_FACTOR): _lc_segment_cell_vf,
    (ORIGIN, True, RWALK): _lc_origin_cell_rwalk,
    (ORIGIN, True, TOBLER): _lc_origin_cell_tobler,
    (ORIGIN, True, VERTICAL_FACTOR): _lc_origin_cell_vf,
}

#: The slack kernel of each variant, keyed as :data:`LABEL_CORRECTING`.
SLACK = {
    (SEGMENT, False, 0): _slack_segment_table,
    (ORIGIN, False, 0): _slack_origin_table,
    (SEGMENT, True, 0): _slack_segment_cell,
    (ORIGIN, True, 0): _slack_origin_cell,
    (SEGMENT, False, RWALK): _slack_segment_table_rwalk,
    (SEGMENT, False, TOBLER): _slack_segment_table_tobler,
    (SEGMENT, False, VERTICAL_FACTOR): _slack_segment_table_vf,
    (ORIGIN, False, RWALK): _slack_origin_table_rwalk,
    (ORIGIN, False, TOBLER): _slack_origin_table_tobler,
    (ORIGIN, False, VERTICAL_FACTOR): _slack_origin_table_vf,
    (SEGMENT, True, RWALK): _slack_segment_cell_rwalk,
    (SEGMENT, True, TOBLER): _slack_segment_cell_tobler,
    (SEGMENT, True, VERTICAL_FACTOR): _slack_segment_cell_vf,
    (ORIGIN, True, RWALK): _slack_origin_cell_rwalk,
    (ORIGIN, True, TOBLER): _slack_origin_cell_tobler,
    (ORIGIN, True, VERTICAL_FACTOR): _slack_origin_cell_vf,
}


def label_correcting(arrays, variant, potential, starts, seeds, tolerance, dist, parent,
                     bound=np.inf):
    """The label-correcting search of a variant: ``(u, k)``, ``u == NO_LOOP`` when the
    distances in ``dist`` are final, else the arc closing a negative loop."""
    u, k = LABEL_CORRECTING[variant](arrays, potential, starts, seeds, tolerance, dist, parent,
                                     bound)
    return int(u), int(k)


def simple_path_slack(arrays, variant, potential, candidates) -> float:
    """The least reduced cost a simple path can have (module docstring), over the cells of the
    boolean mask ``candidates``."""
    return float(SLACK[variant](arrays, potential, candidates))
