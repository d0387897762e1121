"""Refinement of graph paths into polylines of the continuous domain (any-angle paths).

The stencil graph's optimum carries the stencil's angular error and comes back as a staircase.
Refinement turns it into a polyline whose exact segment-rule cost (:mod:`.segments`) is never
higher, in two compiled steps:

1. **Shortcuts** (string pulling): from each kept vertex, the farthest later vertex (doubling,
   then bisecting) that a straight segment reaches at no more than the cost of the path between
   them, through no impassable cell.
2. **Relaxation**: every vertex in turn moves along the two cell-edge directions (x, then y) to
   the minimum of the cost of its two segments (a golden-section line search within a cell of
   where it is), the cells crossed re-derived at every trial; a vertex whose removal does not
   raise the cost goes.  Sweeps repeat over the vertices that or whose neighbours moved until a
   sweep lowers the cost by less than 1e-9 of it.  For convex unit costs and a fixed sequence of
   cells this is a convex problem, so it converges to the continuum optimum in the corridor the
   graph path found (refraction at unit boundaries obeys Snell's law; a path wraps around the
   corner of an impassable cell, never through it).

Memory is linear in the path (the vertices plus one segment's cells); time is linear in the
path's length times the (few) sweeps.
"""
from __future__ import annotations

import numpy as np

from .._jit import njit
from ..model.traversal import segment_pieces
from .segments import ground_vector, piece_cost, segment_cost

#: Relaxation stops when a sweep lowers the cost by less than this share of it.
RELATIVE_DECREASE = 1e-9
#: Half-width (pixels) of a vertex's first line search, its greatest and least (it follows the
#: vertex's last moves); the search's final bracket as a share of its half-width, and at least.
STEP, MAX_STEP, MIN_STEP, LINE_SHRINK, LINE_TOLERANCE = 1.0, 64.0, 1e-5, 1e-4, 1e-10
#: The search along a vertex's resulting move runs when both its components exceed this share
#: of the half-width (a real diagonal valley, not rounding).
DIAGONAL = 0.05
#: Coarser line searches (a bracket of this share of the half-width) until a sweep lowers the
#: cost by less than ``COARSE_UNTIL`` of it.
COARSE_SHRINK, COARSE_UNTIL = 1e-2, 1e-6
MAX_SWEEPS = 100
#: Relative rounding slack when a straight segment replaces vertices in a line (equal costs).
TIE = 1e-13
_GOLDEN = 0.6180339887498949


@njit(cache=True, nogil=True)
def _shortcut(model, scratch, px, py):
    """Indices of the vertices string pulling keeps (first and last always).

    From each kept vertex the reach doubles while the straight segment costs no more than the
    path it replaces (prefix sums of the path's segments), then a bisection finds the last such
    vertex: ``O(L log N)`` per kept vertex instead of ``O(L·N)``.
    """
    n = len(px)
    along = np.zeros(n)
    for j in range(1, n):
        along[j] = along[j - 1] + segment_cost(model, scratch, px[j - 1], py[j - 1], px[j], py[j])
    keep = np.zeros(n, dtype=np.bool_)
    keep[0] = True
    keep[n - 1] = True
    i = 0
    while i < n - 1:
        good, step = i + 1, 1
        bad = n
        while True:
            j = min(i + 2 * step, n - 1)
            if j <= good:
                break
            if _reaches(model, scratch, px, py, along, i, j):
                good, step = j, 2 * step
                if j == n - 1:
                    break
            else:
                bad = j
                break
        while bad - good > 1:
            mid = (good + bad) // 2
            if _reaches(model, scratch, px, py, along, i, mid):
                good = mid
            else:
                bad = mid
        keep[good] = True
        i = good
    return np.nonzero(keep)[0]


@njit(cache=True, nogil=True, refcounts=False)
def _reaches(model, scratch, px, py, along, i, j):
    """Whether a straight segment from vertex i to vertex j costs no more than the path."""
    direct = segment_cost(model, scratch, px[i], py[i], px[j], py[j])
    path = along[j] - along[i]
    return direct <= path + TIE * abs(path)


@njit(cache=True, nogil=True, refcounts=False)
def _pair_cost(model, scratch, ax, ay, x, y, bx, by):
    return (segment_cost(model, scratch, ax, ay, x, y)
            + segment_cost(model, scratch, x, y, bx, by))


@njit(cache=True, nogil=True, refcounts=False)
def _line_search(model, scratch, ax, ay, x, y, bx, by, ex, ey, current, step, shrink):
    """Best point ``(x, y) + s·(ex, ey)``, ``|s| ≤ step``, and its cost (the current one if none
    is cheaper).  Golden section down to a bracket of ``step·shrink``."""
    lo, hi = -step, step
    tolerance = max(step * shrink, LINE_TOLERANCE)
    s1 = hi - _GOLDEN * (hi - lo)
    s2 = lo + _GOLDEN * (hi - lo)
    f1 = _pair_cost(model, scratch, ax, ay, x + s1 * ex, y + s1 * ey, bx, by)
    f2 = _pair_cost(model, scratch, ax, ay, x + s2 * ex, y + s2 * ey, bx, by)
    best_s, best_f = 0.0, current
    while hi - lo > tolerance:
        if f1 < best_f:
            best_s, best_f = s1, f1
        if f2 < best_f:
            best_s, best_f = s2, f2
        if f1 <= f2:
            hi, s2, f2 = s2, s1, f1
            s1 = hi - _GOLDEN * (hi - lo)
            f1 = _pair_cost(model, scratch, ax, ay, x + s1 * ex, y + s1 * ey, bx, by)
        else:
            lo, s1, f1 = s1, s2, f2
            s2 = lo + _GOLDEN * (hi - lo)
            f2 = _pair_cost(model, scratch, ax, ay, x + s2 * ex, y + s2 * ey, bx, by)
    if f1 < best_f:
        best_s, best_f = s1, f1
    if f2 < best_f:
        best_s, best_f = s2, f2
    return x + best_s * ex, y + best_s * ey, best_f


@njit(cache=True, nogil=True, refcounts=False)
def _total(model, scratch, px, py, nxt):
    n = len(px)
    w, scale = 0.0, 0.0
    i = 0
    while i != n - 1:
        c = segment_cost(model, scratch, px[i], py[i], px[nxt[i]], py[nxt[i]])
        w += c
        scale += abs(c)
        i = nxt[i]
    return w, scale


@njit(cache=True, nogil=True, refcounts=False)
def _near_impassable(model, row, col):
    """Whether a cell or one of its eight neighbours is impassable (or outside the raster)."""
    unit_index, passable = model[0], model[1]
    rows, cols = unit_index.shape
    for r in range(row - 1, row + 2):
        for c in range(col - 1, col + 2):
            if r < 0 or r >= rows or c < 0 or c >= cols or not passable[unit_index[r, c]]:
                return True
    return False


@njit(cache=True, nogil=True, refcounts=False)
def _visit(model, scratch, px, py, a, i, b, step, shrink):
    """Move vertex i (neighbours a, b) to the least cost of its two segments; its decrease.

    Line searches along x (the horizontal cell edges), y (the vertical ones) and the resulting
    move; a vertex on an edge between two units stays on it while that is best (refraction).
    """
    current = _pair_cost(model, scratch, px[a], py[a], px[i], py[i], px[b], py[b])
    start = current
    x, y = px[i], py[i]
    # the corners of its cell first: a path wraps round the corner of an impassable cell, which
    # moves of one vertex at a time along x or y cannot reach when its neighbour is blocked too
    cx, cy = np.floor(x + 0.5), np.floor(y + 0.5)
    if _near_impassable(model, int(cy), int(cx)):
        for sx in (-0.5, 0.5):
            for sy in (-0.5, 0.5):
                w = _pair_cost(model, scratch, px[a], py[a], cx + sx, cy + sy, px[b], py[b])
                if w < current:
                    x, y, current = cx + sx, cy + sy, w
    x, y, current = _line_search(model, scratch, px[a], py[a], x, y, px[b], py[b],
                                 1.0, 0.0, current, step, shrink)
    x, y, current = _line_search(model, scratch, px[a], py[a], x, y, px[b], py[b],
                                 0.0, 1.0, current, step, shrink)
    # then along the resulting move: a valley not along the axes is followed too
    mx, my = x - px[i], y - py[i]
    norm = np.sqrt(mx * mx + my * my)
    if abs(mx) > DIAGONAL * step and abs(my) > DIAGONAL * step:
        x, y, current = _line_search(model, scratch, px[a], py[a], x, y, px[b], py[b],
                                     mx / norm, my / norm, current, step, shrink)
    px[i], py[i] = x, y
    return start - current, current


@njit(cache=True, nogil=True)
def _relax(model, scratch, px, py, sweeps):
    """Relax the vertices of a polyline in place; returns the indices of the vertices kept.

    Each vertex searches within its own ``step`` (one cell at first), which follows the size of
    its last moves (a vertex travelling far speeds up); a vertex is visited again only while it
    or a neighbour still gains.
    """
    n = len(px)
    nxt = np.arange(1, n + 1)
    prv = np.arange(-1, n - 1)
    active = np.ones(n, dtype=np.bool_)
    moved = np.zeros(n, dtype=np.bool_)
    step = np.full(n, STEP)
    sweep = 0
    # coarse line searches while sweeps still gain much, fine ones to converge
    shrink = COARSE_SHRINK
    after, after_scale = _total(model, scratch, px, py, nxt)
    for sweep in range(MAX_SWEEPS):
        # the polyline as the last sweep left it
        before, scale = after, after_scale
        # a vertex gaining less than this is settled
        settled = RELATIVE_DECREASE * max(scale, 1e-300) / n
        moved[:] = False
        i = nxt[0]
        while i != n - 1:
            a, b = prv[i], nxt[i]
            if active[i] or active[a] or active[b]:
                x, y = px[i], py[i]
                gain, current = _visit(model, scratch, px, py, a, i, b, step[i], shrink)
                move = max(abs(px[i] - x), abs(py[i] - y))
                step[i] = min(MAX_STEP, max(4.0 * move, step[i] * 0.5, MIN_STEP))
                if gain > settled:
                    moved[i] = True
                # a vertex that no longer pays for itself goes
                direct = segment_cost(model, scratch, px[a], py[a], px[b], py[b])
                if direct <= current + TIE * abs(current):
                    nxt[a], prv[b] = b, a
                    moved[a] = moved[b] = True
            i = nxt[i]
        after, after_scale = _total(model, scratch, px, py, nxt)
        active[:] = moved
        decrease = before - after
        if shrink == COARSE_SHRINK and decrease <= COARSE_UNTIL * max(scale, 1e-300):
            shrink = LINE_SHRINK
            active[:] = True
            continue
        if not moved.any() or decrease <= RELATIVE_DECREASE * max(scale, 1e-300):
            break
    sweeps[0] = sweep + 1
    out = [0]
    i = 0
    while i != n - 1:
        i = nxt[i]
        out.append(i)
    return np.array(out, dtype=np.int64)


@njit(cache=True, nogil=True)
def _with_crossings(model, scratch, px, py):
    """The polyline with a vertex added wherever a segment passes from one unit to another.

    Relaxation can then bend the path there (refraction); vertices that do not pay go again.
    """
    cols, rows, fracs, edges = scratch
    unit_index = model[0]
    ox, oy = [px[0]], [py[0]]
    for s in range(len(px) - 1):
        x0, y0, x1, y1 = px[s], py[s], px[s + 1], py[s + 1]
        n = segment_pieces(x0, y0, x1, y1, cols, rows, fracs, edges)
        t = 0.0
        for p in range(n - 1):
            t += fracs[p]
            inside = (0 <= rows[p] < unit_index.shape[0] and 0 <= cols[p] < unit_index.shape[1]
                      and 0 <= rows[p + 1] < unit_index.shape[0]
                      and 0 <= cols[p + 1] < unit_index.shape[1])
            near = min(t, 1.0 - t) * np.sqrt((x1 - x0) ** 2 + (y1 - y0) ** 2) < 1e-6
            if (inside and not near
                    and unit_index[rows[p], cols[p]] != unit_index[rows[p + 1], cols[p + 1]]):
                # exactly on the edge crossed, so that relaxation slides it along the edge
                x, y = x0 + t * (x1 - x0), y0 + t * (y1 - y0)
                if cols[p] != cols[p + 1]:
                    x = 0.5 * (cols[p] + cols[p + 1])
                if rows[p] != rows[p + 1]:
                    y = 0.5 * (rows[p] + rows[p + 1])
                ox.append(x)
                oy.append(y)
        ox.append(x1)
        oy.append(y1)
    return np.array(ox), np.array(oy)


@njit(cache=True, nogil=True, refcounts=False)
def polyline_cost(model, scratch, px, py):
    """Total cost of a polyline (segment by segment, as the refinement sees it)."""
    w = 0.0
    for s in range(len(px) - 1):
        w += segment_cost(model, scratch, px[s], py[s], px[s + 1], py[s + 1])
    return w


#: Rounds of adding boundary crossings and relaxing again.
ROUNDS = 3


def refine_polyline(model, scratch, px, py) -> tuple[np.ndarray, np.ndarray]:
    """Shortcut and relax a polyline (pixel coordinates, cell centres on integers).

    Parameters
    ----------
    model, scratch :
        As :func:`anisonav.search.segments.model_arrays` and
        :func:`anisonav.search.segments.scratch_for` return them.
    px, py : (N,) float64
        The graph path's vertices.

    Returns
    -------
    (M,) float64 arrays of the refined vertices, ``M ≤ N``; the first and last are unchanged.
    """
    px = np.ascontiguousarray(px, dtype=np.float64)
    py = np.ascontiguousarray(py, dtype=np.float64)
    if len(px) <= 2:
        return px.copy(), py.copy()
    kept = _shortcut(model, scratch, px, py)
    qx, qy = px[kept].copy(), py[kept].copy()
    cost = polyline_cost(model, scratch, qx, qy)
    for _ in range(ROUNDS):
        rx, ry = _with_crossings(model, scratch, qx, qy)
        if len(rx) <= 2:
            break
        kept = _relax(model, scratch, rx, ry, np.zeros(1, np.int64))
        rx, ry = rx[kept], ry[kept]
        new = polyline_cost(model, scratch, rx, ry)
        if not new < cost:
            break
        done = cost - new <= RELATIVE_DECREASE * abs(cost)
        qx, qy, cost = rx, ry, new
        if done:
            break
    return qx, qy


@njit(cache=True, nogil=True)
def account_polyline(model, scratch, px, py, n_units):
    """Exact accounting of a polyline, segment by segment.

    Returns
    -------
    lengths, costs : (U,) float64
        Ground metres and cost (``F**`` when relaxed, unclamped) spent in each unit.
    segment : (M − 1,) float64
        Each segment's cost (unclamped).
    saved : (M − 1,) float64
        What driving each segment straight would cost more (``Σ (F − F**)·length``).
    gap, leg1, leg2 : (M − 1,) int64, float64, float64
        The envelope gap saving most on each segment (−1: none) and the metres driven along its
        first and second leg there.
    """
    cols, rows, fracs, edges = scratch
    m = len(px) - 1
    n_gaps = len(model[6])
    lengths, costs = np.zeros(n_units), np.zeros(n_units)
    segment, saved = np.zeros(m), np.zeros(m)
    gap = np.full(m, -1, dtype=np.int64)
    leg1, leg2 = np.zeros(m), np.zeros(m)
    gap_saved = np.zeros(max(n_gaps, 1))
    gap_legs = np.zeros((max(n_gaps, 1), 2))
    unit_index = model[0]
    for s in range(m):
        gx, gy = ground_vector(model, px[s], py[s], px[s + 1], py[s + 1])
        length = np.sqrt(gx * gx + gy * gy)
        if length == 0.0:
            continue
        ux, uy = gx / length, gy / length
        n = segment_pieces(px[s], py[s], px[s + 1], py[s + 1], cols, rows, fracs, edges)
        gap_saved[:] = 0.0
        gap_legs[:] = 0.0
        for p in range(n):
            f, plain, g, a, b, row, col = piece_cost(model, rows[p], cols[p], edges[p], ux, uy)
            if f == np.inf:
                continue  # a corner touched (refined paths cross no impassable cell)
            unit = unit_index[row, col]
            piece = fracs[p] * length
            lengths[unit] += piece
            costs[unit] += fracs[p] * (length * f)
            segment[s] += fracs[p] * (length * f)
            if g >= 0:
                saved[s] += piece * (plain - f)
                gap_saved[g] += piece * (plain - f)
                gap_legs[g, 0] += piece * a
                gap_legs[g, 1] += piece * b
        if n_gaps and gap_saved.max() > 0.0:
            g = int(np.argmax(gap_saved))
            gap[s], leg1[s], leg2[s] = g, gap_legs[g, 0], gap_legs[g, 1]
    return lengths, costs, segment, saved, gap, leg1, leg2
