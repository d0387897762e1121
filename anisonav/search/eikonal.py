"""A semi-Lagrangian eikonal solver: cost-to-go fields that converge to the continuum.

The graph's cost-to-go (:mod:`.dijkstra`, :mod:`.buckets`) only moves along the stencil's
offsets, so its error is the stencil's angular error and does not shrink with the cell size.
This solver lets a path leave a cell towards *any* point of the stencil polygon (the polygon
through the offsets sorted by angle): the value at a cell ``y`` is

    u(y) = min over edges (b, a), t ∈ [0, 1] of  (1 − t)·u(y + b) + t·u(y + a) + C(y + p_t → y),
    p_t = b + t·(a − b),

the linearly interpolated value at the edge point plus the cost of the straight move from it
(Tsitsiklis 1995; Falcone & Ferretti 2013).  ``C`` is the cost per metre ``F`` of the cells the
move crosses, weighted like the graph's ``segment`` rule (the fractions of the edge's two
offsets' segments, interpolated in ``t``), so interfaces sit on cell boundaries as in the graph.
Costs are reduced by the same linear potential ``ℓ`` as the graph's Dijkstra
(``C − ⟨ℓ, d⟩ ≥ 0``), which keeps gains (negative costs) in a monotone scheme.

The fixed point is found in Dijkstra order on a binary heap.  A cell is final when popped if
the stencil is *causal* for the metric: for every edge and every direction ``p`` in its cone,
``⟨∇C(p), a⟩ ≥ 0`` and ``⟨∇C(p), b⟩ ≥ 0`` (for a Riemannian ``F = |·|_M``: ``aᵀMb ≥ 0``; the
16-neighbour polygon is causal up to eigenvalue ratio 17.9, the 32-neighbour one up to 38).
Where it is not, popped cells are reopened when a later update lowers them (a label-correcting
pass, Bornemann & Rasch 2006), which reaches the same fixed point.

Per-cell (terrain) fields choose the polygon per cell: the 16-neighbour one where one unit
holds every cell within its reach (2) and it is causal for the cell's metric, else the 32 one
(next to unit boundaries, where the 16 polygon's error concentrates).  Each cell's update reads
only its own polygon's values, so the scheme stays monotone and consistent, and causality (and
the bucket width) is checked cell by cell for the cell's own polygon.

Around the start, cells within ``source_radius`` cells get the exact cost of the straight
segment (its line integral over the cells crossed): the scheme's largest errors are at the point
source's singularity (Zhao 2005; Fomel, Luo & Zhao 2009 factor it out for the same reason).

Search state per cell: ``dist`` 8 bytes, heap position 4, the upwind edge 1 and its parameter
``t`` 4 (float32) — 17 bytes, against 13 (heap) and 18 (bucket queue) for the graph.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import atan2

import numpy as np

from .._jit import njit
from ..model.stencils import segment_cells, stencil
from ..model.tensors import strong_coefficients
from .dijkstra import _sift_down, _sift_up

#: Stencils the solver accepts (primitive offsets of radius 2 and 3) and its default.
EIKONAL_STENCILS = (16, 32)
DEFAULT_STENCIL = 16
#: Cells within this radius of the start take the exact straight-segment cost.
DEFAULT_SOURCE_RADIUS = 10.0

#: ``edge`` codes besides an edge index: no upwind point (the start, unreachable cells) and
#: "straight from the start" (the source patch).
NO_EDGE, FROM_START = -1, -2

_UNSEEN, _CLOSED = -1, -2

#: Bit of the kernel's ``interior`` byte marking a cell of a per-cell field that takes the
#: 16-neighbour polygon inside the 32 one (:func:`half_polygon_cells`); bit 0 marks the clear
#: (or, per unit, interior) cells.  The 16 offsets are the 32 polygon's odd ones, so such a
#: cell's edges join offsets ``e`` and ``e + 2``; its edge code is ``e + K`` (``K`` = 32).
HALF = 2


@njit(cache=True, nogil=True, inline="always")
def edge_ends(e, k_out):
    """The offsets ``(b, a)`` (t = 0, 1) of edge code ``e ≥ 0``: ``(e, e + 1)``, or
    ``(e − K, e − K + 2)`` for an edge of the 16-neighbour polygon inside the 32 one."""
    if e >= k_out:
        return e - k_out, (e - k_out + 2) % k_out
    return e, (e + 1) % k_out


@dataclass(frozen=True, eq=False)
class EikonalTables:
    """The stencil polygon and cost coefficients the kernel needs.

    Attributes
    ----------
    offsets : (K, 2) int64
        ``(dcol, drow)`` sorted by angle; edge ``e`` joins ``offsets[e]`` (t = 0) and
        ``offsets[(e + 1) % K]`` (t = 1).
    seg_ptr, seg_dcol, seg_drow, seg_frac :
        Cells crossed by each offset's segment and their length fractions (CSR, as in
        :mod:`.arcs`).
    seg_link : (4, S) int64
        For each entry ``s`` of offset ``j``'s segment, the position in the segment of offset
        ``j − 1`` (row 0), ``j + 1`` (row 1), ``j − 2`` (row 2) and ``j + 2`` (row 3) of the
        same cell, or −1: an edge's two offsets' segments share about two thirds of their cells
        (32 neighbours), and priced at the same displacement a shared cell costs the same, so
        the kernel prices it once.  Rows 2 and 3 serve the edges of the 16-neighbour polygon
        inside the 32 one (:data:`HALF`).
    tri_ptr, tri_dcol, tri_drow :
        Cells whose interior meets each edge's triangle ``(0, b, a)``: all must be passable
        for a move through the triangle (no corner cutting).
    unit_coefficients : (U, UNIT_WIDTH) float64
        ``[w11, w12, w22, c, b1, b2]`` of each unit (see
        :func:`anisonav.search.arcs.cell_cost_per_length`) and its convex envelope's gaps
        (:func:`unit_coefficients`); per-cell fields use their own six.
    """

    offsets: np.ndarray
    seg_ptr: np.ndarray
    seg_dcol: np.ndarray
    seg_drow: np.ndarray
    seg_frac: np.ndarray
    seg_link: np.ndarray
    tri_ptr: np.ndarray
    tri_dcol: np.ndarray
    tri_drow: np.ndarray
    unit_coefficients: np.ndarray


def polygon_offsets(size: int) -> np.ndarray:
    """The stencil's offsets sorted by angle (counter-clockwise in pixel space)."""
    offsets = stencil(size)
    order = sorted(range(len(offsets)), key=lambda k: atan2(offsets[k, 1], offsets[k, 0]))
    return offsets[order]


def _triangle_cells(b, a, samples: int = 120):
    """Cells whose open square meets the open triangle (0, b, a), by dense interior sampling."""
    s = (np.arange(samples) + 0.5) / samples
    u, v = np.meshgrid(s, s)
    inside = u + v < 1.0
    u, v = u[inside], v[inside]
    x = u * b[0] + v * a[0]
    y = u * b[1] + v * a[1]
    cells = set(zip(np.floor(x + 0.5).astype(int).tolist(), np.floor(y + 0.5).astype(int).tolist()))
    return sorted(cells)


#: Per-unit coefficient rows: the six of the cost, then the convex envelope's gaps
#: ``[count, (u1x, u1y, u2x, u2y, gx, gy) × MAX_GAPS]`` (see :func:`_unit_cost`).
MAX_GAPS = 4
UNIT_WIDTH = 7 + 6 * MAX_GAPS


def unit_coefficients(field) -> np.ndarray:
    """Cost coefficients of each unit of a per-unit field (zeros if impassable), ``(U, 31)``.

    Columns 0–5 are ``[w11, w12, w22, c, b1, b2]``; then the gaps of the unit's convex envelope
    ``F**`` (:func:`anisonav.model.envelope.gap_table`): in a gap's cone between the leg
    directions ``u1`` and ``u2``, ``F** `` is the linear ``⟨g, d⟩`` with ``⟨g, u_i⟩ = F(u_i)`` (the
    cost of a switchback between the legs), so strong units with a negative eigenvalue become
    convex.  Units that admit gaining loops on their own keep ``F`` (and stay non-convex).
    """
    from ..model.envelope import gap_table

    out = np.zeros((len(field.names), UNIT_WIDTH))
    for u, code in enumerate(field.anisotropy):
        a = field.matrices[u]
        if code == 2:
            out[u, 3:6] = strong_coefficients(a)
        elif code != 255:
            out[u, :3] = a[0, 0], a[0, 1], a[1, 1]
    if (field.anisotropy == 2).any():
        ptr, gaps, _ = gap_table(field)
        for u in range(len(field.names)):
            rows = gaps[ptr[u]:ptr[u + 1]]
            if len(rows) > MAX_GAPS:
                continue  # not expected (a strong unit has at most 3); it keeps F
            out[u, 6] = len(rows)
            for i, (u1x, u1y, u2x, u2y, f1, f2) in enumerate(rows):
                g = np.linalg.solve(np.array([[u1x, u1y], [u2x, u2y]]), np.array([f1, f2]))
                out[u, 7 + 6 * i:13 + 6 * i] = u1x, u1y, u2x, u2y, g[0], g[1]
    return out


def build_eikonal_tables(field, size: int = DEFAULT_STENCIL) -> EikonalTables:
    """Tabulate the stencil polygon of ``size`` neighbours and the field's unit coefficients."""
    if size not in EIKONAL_STENCILS:
        raise ValueError(f"the eikonal solver's stencil must be one of {EIKONAL_STENCILS}, not {size}")
    offsets = polygon_offsets(size)
    ptr, dcol, drow, frac = [0], [], [], []
    for dc, dr in offsets:
        for cdc, cdr, f in segment_cells(int(dc), int(dr)):
            dcol.append(cdc)
            drow.append(cdr)
            frac.append(f)
        ptr.append(len(frac))
    tptr, tdcol, tdrow = [0], [], []
    for e in range(len(offsets)):
        for cdc, cdr in _triangle_cells(offsets[e], offsets[(e + 1) % len(offsets)]):
            tdcol.append(cdc)
            tdrow.append(cdr)
        tptr.append(len(tdcol))
    i64 = np.int64
    return EikonalTables(
        offsets=offsets, seg_ptr=np.array(ptr, i64), seg_dcol=np.array(dcol, i64),
        seg_drow=np.array(drow, i64), seg_frac=np.array(frac, float),
        seg_link=_segment_links(ptr, dcol, drow),
        tri_ptr=np.array(tptr, i64), tri_dcol=np.array(tdcol, i64), tri_drow=np.array(tdrow, i64),
        unit_coefficients=unit_coefficients(field),
    )


def _segment_links(ptr, dcol, drow) -> np.ndarray:
    """``seg_link`` of :class:`EikonalTables` from the segments' CSR lists."""
    k_out = len(ptr) - 1
    out = np.full((4, ptr[-1]), -1, dtype=np.int64)
    for j in range(k_out):
        for row, step in ((0, -1), (1, 1), (2, -2), (3, 2)):
            other = (j + step) % k_out
            where = {(dcol[i], drow[i]): i - ptr[other] for i in range(ptr[other], ptr[other + 1])}
            for i in range(ptr[j], ptr[j + 1]):
                out[row, i] = where.get((dcol[i], drow[i]), -1)
    return out


# ----------------------------------------------------------------------------- cost model
@njit(cache=True, nogil=True, inline="always")
def cost_and_gradient(w11, w12, w22, c, b1, b2, dx, dy):
    """Cost ``F(d)`` of the ground displacement ``d`` and its gradient, for coefficients
    ``[w11, w12, w22, c, b1, b2]``.

    ``F(d) = sqrt(dᵀWd) + s(c|d|² + |d|⟨b, d⟩)`` (1-homogeneous; the per-metre form of
    :func:`anisonav.search.arcs.cell_cost_per_length` times the length).  Scalars only: array
    views in the innermost loop cost numba reference-count updates.
    """
    f = 0.0
    gx = 0.0
    gy = 0.0
    wx = w11 * dx + w12 * dy
    wy = w12 * dx + w22 * dy
    q = dx * wx + dy * wy
    if q > 0.0:
        r = np.sqrt(q)
        f += r
        gx += wx / r
        gy += wy / r
    if c != 0.0 or b1 != 0.0 or b2 != 0.0:
        n = np.sqrt(dx * dx + dy * dy)
        bd = b1 * dx + b2 * dy
        s = c * n * n + n * bd
        if s != 0.0:
            r = np.sqrt(abs(s))
            f += r if s > 0.0 else -r
            gx += (2.0 * c * dx + bd * dx / n + n * b1) / (2.0 * r)
            gy += (2.0 * c * dy + bd * dy / n + n * b2) / (2.0 * r)
    return f, gx, gy


@njit(cache=True, nogil=True, inline="always")
def cost_only(w11, w12, w22, c, b1, b2, dx, dy):
    """``F(d)`` of :func:`cost_and_gradient` without the gradient (the same arithmetic)."""
    f = 0.0
    q = dx * (w11 * dx + w12 * dy) + dy * (w12 * dx + w22 * dy)
    if q > 0.0:
        f += np.sqrt(q)
    if c != 0.0 or b1 != 0.0 or b2 != 0.0:
        n = np.sqrt(dx * dx + dy * dy)
        s = c * n * n + n * (b1 * dx + b2 * dy)
        if s != 0.0:
            r = np.sqrt(abs(s))
            f += r if s > 0.0 else -r
    return f


@njit(cache=True, nogil=True, inline="always")
def cost_and_gradient_n(w11, w12, w22, c, b1, b2, dx, dy, n, inv_n):
    """:func:`cost_and_gradient` given ``n = |d|`` and ``1/n``: every cell a move crosses is
    priced at the same ``d``, so the norm is taken once per move, not once per cell (and one
    division per root instead of two)."""
    f = 0.0
    gx = 0.0
    gy = 0.0
    wx = w11 * dx + w12 * dy
    wy = w12 * dx + w22 * dy
    q = dx * wx + dy * wy
    if q > 0.0:
        r = np.sqrt(q)
        f += r
        ir = 1.0 / r
        gx += wx * ir
        gy += wy * ir
    if c != 0.0 or b1 != 0.0 or b2 != 0.0:
        bd = b1 * dx + b2 * dy
        s = n * (c * n + bd)
        if s != 0.0:
            r = np.sqrt(abs(s))
            f += r if s > 0.0 else -r
            h = 0.5 / r
            a = (2.0 * c + bd * inv_n) * h  # ∇s = (2c + ⟨b,d⟩/n)·d + n·b, over 2r
            gx += a * dx + n * b1 * h
            gy += a * dy + n * b2 * h
    return f, gx, gy


@njit(cache=True, nogil=True, inline="always")
def cost_only_n(w11, w12, w22, c, b1, b2, dx, dy, n):
    """:func:`cost_only` given ``n = |d|``."""
    f = 0.0
    q = dx * (w11 * dx + w12 * dy) + dy * (w12 * dx + w22 * dy)
    if q > 0.0:
        f += np.sqrt(q)
    if c != 0.0 or b1 != 0.0 or b2 != 0.0:
        s = n * (c * n + (b1 * dx + b2 * dy))
        if s != 0.0:
            r = np.sqrt(abs(s))
            f += r if s > 0.0 else -r
    return f


@njit(cache=True, nogil=True, inline="always")
def _cell_cost_only(unit_index, unit_co, cell_co, per_cell, r, c, dx, dy):
    """``F**`` (per unit) or ``F`` (per cell) of cell (r, c), without the gradient."""
    if per_cell:
        return cost_only(cell_co[r, c, 0], cell_co[r, c, 1], cell_co[r, c, 2],
                         cell_co[r, c, 3], cell_co[r, c, 4], cell_co[r, c, 5], dx, dy)
    u = unit_index[r, c]
    for i in range(int(unit_co[u, 6])):
        o = 7 + 6 * i
        if (unit_co[u, o] * dy - unit_co[u, o + 1] * dx > 0.0
                and dx * unit_co[u, o + 3] - dy * unit_co[u, o + 2] > 0.0):
            return unit_co[u, o + 4] * dx + unit_co[u, o + 5] * dy
    return cost_only(unit_co[u, 0], unit_co[u, 1], unit_co[u, 2], unit_co[u, 3],
                     unit_co[u, 4], unit_co[u, 5], dx, dy)


@njit(cache=True, nogil=True, inline="always")
def _unit_cost(unit_co, u, dx, dy):
    """``F**(d)`` of unit u and its gradient: linear in a gap of the envelope, else ``F``."""
    for i in range(int(unit_co[u, 6])):
        o = 7 + 6 * i
        if (unit_co[u, o] * dy - unit_co[u, o + 1] * dx > 0.0
                and dx * unit_co[u, o + 3] - dy * unit_co[u, o + 2] > 0.0):
            gx, gy = unit_co[u, o + 4], unit_co[u, o + 5]
            return gx * dx + gy * dy, gx, gy
    return cost_and_gradient(unit_co[u, 0], unit_co[u, 1], unit_co[u, 2], unit_co[u, 3],
                             unit_co[u, 4], unit_co[u, 5], dx, dy)


@njit(cache=True, nogil=True)
def unit_cost(unit_co, u, dx, dy):
    """:func:`_unit_cost`, callable from Python (tables, checks)."""
    return _unit_cost(unit_co, u, dx, dy)


@njit(cache=True, nogil=True, inline="always")
def _cell_cost(unit_index, unit_co, cell_co, per_cell, r, c, dx, dy):
    """``cost_and_gradient`` with the coefficients of cell (r, c) (per unit: ``F**``)."""
    if per_cell:
        return cost_and_gradient(cell_co[r, c, 0], cell_co[r, c, 1], cell_co[r, c, 2],
                                 cell_co[r, c, 3], cell_co[r, c, 4], cell_co[r, c, 5], dx, dy)
    return _unit_cost(unit_co, unit_index[r, c], dx, dy)


@njit(cache=True, nogil=True, inline="always")
def _cell_cost_at(unit_index, unit_co, cell_co, per_cell, n, inv_n, r, c, dx, dy):
    """:func:`_cell_cost` given ``n = |d|`` and ``1/n`` (per-cell fields use them)."""
    if per_cell:
        return cost_and_gradient_n(cell_co[r, c, 0], cell_co[r, c, 1], cell_co[r, c, 2],
                                   cell_co[r, c, 3], cell_co[r, c, 4], cell_co[r, c, 5], dx, dy,
                                   n, inv_n)
    return _unit_cost(unit_co, unit_index[r, c], dx, dy)


@njit(cache=True, nogil=True, inline="always")
def _cell_cost_only_at(unit_index, unit_co, cell_co, per_cell, n, r, c, dx, dy):
    """:func:`_cell_cost_only` given ``n = |d|``."""
    if per_cell:
        return cost_only_n(cell_co[r, c, 0], cell_co[r, c, 1], cell_co[r, c, 2],
                           cell_co[r, c, 3], cell_co[r, c, 4], cell_co[r, c, 5], dx, dy, n)
    return _cell_cost_only(unit_index, unit_co, cell_co, per_cell, r, c, dx, dy)


@njit(cache=True, nogil=True, inline="always")
def _uniform_unit(unit_index, per_cell, seg_ptr, seg_dcol, seg_drow, ka, kb, row, col):
    """The unit of every cell the segments of offsets ka and kb cross, or −1 if they differ."""
    if per_cell:
        return -1
    first = unit_index[row, col]
    for s in range(seg_ptr[ka], seg_ptr[ka + 1]):
        if unit_index[row + seg_drow[s], col + seg_dcol[s]] != first:
            return -1
    for s in range(seg_ptr[kb], seg_ptr[kb + 1]):
        if unit_index[row + seg_drow[s], col + seg_dcol[s]] != first:
            return -1
    return first


@njit(cache=True, nogil=True, inline="always")
def move_cost(unit_index, unit_co, cell_co, per_cell, offsets, seg_ptr, seg_dcol, seg_drow,
              seg_frac, seg_link, cache, j00, j01, j10, j11, lx, ly, row, col, e, ea, unit, t,
              lk=0):
    """Reduced cost of the move from ``y + p_t`` to ``y = (row, col)`` and its ``t``-derivative.

    ``p_t = b + t(a − b)`` for ``b = offsets[e]``, ``a = offsets[ea]``.  The cost per metre is
    the fraction-weighted mix of the cells the two offsets' segments cross (weights
    interpolated in ``t``), or ``unit``'s when all those cells are of that unit (≥ 0); the
    reduction is ``−⟨ℓ, d⟩`` (ground potential ``(lx, ly)``).  Cells the two segments share
    are priced once (``seg_link`` rows ``lk`` and ``lk + 1``: 0 for an edge of adjacent
    offsets, 2 for the 16-neighbour polygon's; rows 3–5 of ``cache`` hold ``a``'s cells' costs).
    """
    bx, by = offsets[e, 0], offsets[e, 1]
    ex, ey = offsets[ea, 0] - bx, offsets[ea, 1] - by
    px, py = bx + t * ex, by + t * ey
    # travel vector d = −J p and its derivative g = −J e
    dx = -(j00 * px + j01 * py)
    dy = -(j10 * px + j11 * py)
    n = np.sqrt(dx * dx + dy * dy)
    inv_n = 1.0 / n if n > 0.0 else 0.0
    gx = -(j00 * ex + j01 * ey)
    gy = -(j10 * ex + j11 * ey)
    if unit >= 0:
        total, fx, fy = _unit_cost(unit_co, unit, dx, dy)
        slope = fx * gx + fy * gy
    else:
        total = 0.0
        slope = 0.0
        base = seg_ptr[ea]
        for s in range(seg_ptr[ea], seg_ptr[ea + 1]):
            f, fx, fy = _cell_cost_at(unit_index, unit_co, cell_co, per_cell, n, inv_n,
                                   row + seg_drow[s], col + seg_dcol[s], dx, dy)
            cache[3, s - base] = f
            cache[4, s - base] = fx
            cache[5, s - base] = fy
            total += t * seg_frac[s] * f
            slope += seg_frac[s] * (f + t * (fx * gx + fy * gy))
        for s in range(seg_ptr[e], seg_ptr[e + 1]):
            i = seg_link[lk + 1, s]
            if i >= 0:
                f, fx, fy = cache[3, i], cache[4, i], cache[5, i]
            else:
                f, fx, fy = _cell_cost_at(unit_index, unit_co, cell_co, per_cell, n, inv_n,
                                       row + seg_drow[s], col + seg_dcol[s], dx, dy)
            total += (1.0 - t) * seg_frac[s] * f
            slope += seg_frac[s] * (-f + (1.0 - t) * (fx * gx + fy * gy))
    return total - (lx * dx + ly * dy), slope - (lx * gx + ly * gy)


@njit(cache=True, nogil=True, inline="always")
def vertex_cost(unit_index, unit_co, cell_co, per_cell, offsets, seg_ptr, seg_dcol, seg_drow,
                seg_frac, j00, j01, j10, j11, lx, ly, row, col, k):
    """Reduced cost of the whole move by offset ``k`` to (row, col): ``move_cost`` at a vertex."""
    dx = -(j00 * offsets[k, 0] + j01 * offsets[k, 1])
    dy = -(j10 * offsets[k, 0] + j11 * offsets[k, 1])
    n = np.sqrt(dx * dx + dy * dy)
    total = 0.0
    for s in range(seg_ptr[k], seg_ptr[k + 1]):
        total += seg_frac[s] * _cell_cost_only_at(unit_index, unit_co, cell_co, per_cell, n,
                                               row + seg_drow[s], col + seg_dcol[s], dx, dy)
    return total - (lx * dx + ly * dy)


@njit(cache=True, nogil=True, inline="always")
def vertex_gradient(unit_index, unit_co, cell_co, per_cell, offsets, seg_ptr, seg_dcol,
                    seg_drow, seg_frac, cache, j00, j01, j10, j11, row, col, k):
    """``(C, ∇C)`` of the move by offset ``k`` to (row, col), unreduced: what both edges at the
    vertex ``k`` need of its own segment (computed once for the two).  Each cell's cost is
    kept in ``cache[0, i]`` (``i`` its position in the segment) for the other segments of the
    two edges, priced at the same displacement."""
    dx = -(j00 * offsets[k, 0] + j01 * offsets[k, 1])
    dy = -(j10 * offsets[k, 0] + j11 * offsets[k, 1])
    n = np.sqrt(dx * dx + dy * dy)
    inv_n = 1.0 / n if n > 0.0 else 0.0
    total = 0.0
    gx = 0.0
    gy = 0.0
    for s in range(seg_ptr[k], seg_ptr[k + 1]):
        f, fx, fy = _cell_cost_at(unit_index, unit_co, cell_co, per_cell, n, inv_n,
                               row + seg_drow[s], col + seg_dcol[s], dx, dy)
        cache[0, s - seg_ptr[k]] = f
        total += seg_frac[s] * f
        gx += seg_frac[s] * fx
        gy += seg_frac[s] * fy
    return total, gx, gy


@njit(cache=True, nogil=True, inline="always")
def _far_segment_sum(acc, sign, unit_index, unit_co, cell_co, per_cell, seg_ptr, seg_dcol,
                     seg_drow, seg_frac, seg_link, link, cache, cached, far, n, row, col, dx, dy):
    """``acc`` plus ``sign`` × the fraction-weighted costs (at displacement ``(dx, dy)``,
    ``n = |d|``) of offset ``far``'s segment cells, added one by one: a cell the near segment
    shares (row ``link`` of ``seg_link``) takes its cost from row ``cached`` of ``cache``."""
    for s in range(seg_ptr[far], seg_ptr[far + 1]):
        i = seg_link[link, s]
        if i >= 0:
            f = cache[cached, i]
        else:
            f = _cell_cost_only_at(unit_index, unit_co, cell_co, per_cell, n,
                                   row + seg_drow[s], col + seg_dcol[s], dx, dy)
        acc += sign * seg_frac[s] * f
    return acc


@njit(cache=True, nogil=True, inline="always")
def move_end(unit_index, unit_co, cell_co, per_cell, offsets, seg_ptr, seg_dcol, seg_drow,
             seg_frac, seg_link, cache, j00, j01, j10, j11, lx, ly, row, col, e, ea, at_a, lk=0):
    """``move_cost`` of cells that differ at an end of the edge (t = 1 if ``at_a``, else 0).

    There the other end's segment has weight 0: it enters the slope by its costs alone, so
    its gradients are not computed (the same sums as ``move_cost``, less work), and the cells
    it shares with the near segment are priced once (``cache[3]``).
    """
    bx, by = offsets[e, 0], offsets[e, 1]
    ex, ey = offsets[ea, 0] - bx, offsets[ea, 1] - by
    px, py = (bx + ex, by + ey) if at_a else (bx, by)
    dx = -(j00 * px + j01 * py)
    dy = -(j10 * px + j11 * py)
    n = np.sqrt(dx * dx + dy * dy)
    inv_n = 1.0 / n if n > 0.0 else 0.0
    gx = -(j00 * ex + j01 * ey)
    gy = -(j10 * ex + j11 * ey)
    near, far = (ea, e) if at_a else (e, ea)
    total = 0.0
    slope = 0.0
    for s in range(seg_ptr[near], seg_ptr[near + 1]):
        f, fx, fy = _cell_cost_at(unit_index, unit_co, cell_co, per_cell, n, inv_n,
                               row + seg_drow[s], col + seg_dcol[s], dx, dy)
        cache[3, s - seg_ptr[near]] = f
        total += seg_frac[s] * f
        slope += seg_frac[s] * ((fx * gx + fy * gy) - f if not at_a else f + (fx * gx + fy * gy))
    link = lk + (1 if at_a else 0)  # far is near's previous offset (at_a) or its next
    slope = _far_segment_sum(slope, -1.0 if at_a else 1.0, unit_index, unit_co, cell_co,
                             per_cell, seg_ptr, seg_dcol, seg_drow, seg_frac, seg_link, link,
                             cache, 3, far, n, row, col, dx, dy)
    return total - (lx * dx + ly * dy), slope - (lx * gx + ly * gy)


@njit(cache=True, nogil=True, inline="always")
def _weak_uniform(unit_co, unit, j00, j01, j10, j11, lx, ly, offsets, e, ea, ub, ua):
    """Closed-form minimum over t of a triangle inside one weak unit: (value, t) or (inf, −1).

    ``f(t) = u_b + tδ + sqrt(At² + 2Bt + C) − ⟨ℓ, d_t⟩`` is convex; its stationary point
    solves a quadratic.  Endpoint minima are the vertex updates, handled elsewhere.
    """
    w11, w12, w22 = unit_co[unit, 0], unit_co[unit, 1], unit_co[unit, 2]
    # M = Jᵀ W J in pixel space
    m00 = j00 * (w11 * j00 + w12 * j10) + j10 * (w12 * j00 + w22 * j10)
    m01 = j00 * (w11 * j01 + w12 * j11) + j10 * (w12 * j01 + w22 * j11)
    m11 = j01 * (w11 * j01 + w12 * j11) + j11 * (w12 * j01 + w22 * j11)
    bx, by = float(offsets[e, 0]), float(offsets[e, 1])
    ex, ey = offsets[ea, 0] - bx, offsets[ea, 1] - by
    a2 = ex * (m00 * ex + m01 * ey) + ey * (m01 * ex + m11 * ey)
    b1 = bx * (m00 * ex + m01 * ey) + by * (m01 * ex + m11 * ey)
    c0 = bx * (m00 * bx + m01 * by) + by * (m01 * bx + m11 * by)
    # −⟨ℓ, d⟩ = ⟨Jᵀℓ, p⟩: ℓ in pixel space
    qx = lx * j00 + ly * j10
    qy = lx * j01 + ly * j11
    s = -(ua - ub + qx * ex + qy * ey)
    if a2 <= 0.0 or s * s >= a2:
        return np.inf, -1.0
    disc = a2 * c0 - b1 * b1
    if disc < 0.0:
        disc = 0.0
    t = (-b1 + s * np.sqrt(disc / (a2 - s * s))) / a2
    if not (0.0 < t < 1.0):
        return np.inf, -1.0
    q = a2 * t * t + 2.0 * b1 * t + c0
    value = (ub + t * (ua - ub) + np.sqrt(q if q > 0.0 else 0.0)
             + qx * (bx + t * ex) + qy * (by + t * ey))
    return value, t


@njit(cache=True, nogil=True, inline="always")
def _tangent_bound(f0, s0, f1, s1):
    """A lower bound of a convex ``f`` on [0, 1] from its end values and slopes ``s0 < 0 < s1``.

    ``f`` lies above both end tangents, so above their crossing; an edge whose bound is not
    below the best update so far needs no minimisation (about half of them on a strong unit).
    (Moves that mix cells have weights linear in ``t`` times convex costs: not convex, no bound.)
    """
    t = (f1 - s1 - f0) / (s0 - s1)
    t = min(max(t, 0.0), 1.0)
    return f0 + s0 * t


@njit(cache=True, nogil=True, inline="always")
def _hermite_min(f0, s0, f1, s1):
    """The minimiser in (0, 1) of the cubic with values ``f0, f1`` and slopes ``s0 < 0 < s1`` at
    0 and 1, and that cubic's second derivative there: ``(t, curvature)``.

    The first guess of an edge's minimisation: the end values and slopes are known before any
    evaluation inside the edge, and the cubic through them is close to the move cost (smooth
    along an edge), so one or two corrections reach the tolerance.
    """
    d = f1 - f0
    a = 3.0 * (s0 + s1) - 6.0 * d   # h'(t) = a t² + b t + s0
    b = 6.0 * d - 4.0 * s0 - 2.0 * s1
    t = s0 / (s0 - s1)              # the secant of the slopes (the quadratic model's)
    if a != 0.0:
        disc = b * b - 4.0 * a * s0
        if disc >= 0.0:
            q = -0.5 * (b + (np.sqrt(disc) if b >= 0.0 else -np.sqrt(disc)))
            # the root where h' rises through zero (h' < 0 at 0, > 0 at 1: exactly one in (0, 1))
            r1 = q / a
            r2 = s0 / q if q != 0.0 else -1.0
            if 0.0 < r1 < 1.0 and 2.0 * a * r1 + b > 0.0:
                t = r1
            elif 0.0 < r2 < 1.0:
                t = r2
    elif b != 0.0:
        t = min(max(-s0 / b, 0.0), 1.0)
    if not (0.0 < t < 1.0):
        t = 0.5
    return t, 2.0 * a * t + b


@njit(cache=True, nogil=True, inline="always")
def _next_t(t, fp, t_prev, fp_prev, curvature, lo, hi):
    """A safeguarded step towards ``f' = 0``: secant on the last two iterates (Newton with the
    cubic's curvature after the first), bisection where it leaves the bracket ``(lo, hi)``."""
    if t_prev >= 0.0 and fp != fp_prev:
        step = fp * (t - t_prev) / (fp - fp_prev)
    elif curvature > 0.0:
        step = fp / curvature
    else:
        step = 2.0 * (hi - lo)  # no model: bisect
    nt = t - step
    if not (lo < nt < hi):
        nt = 0.5 * (lo + hi)
    return nt


@njit(cache=True, nogil=True, inline="always")
def _uniform_solve(unit_co, u, j00, j01, j10, j11, lx, ly, offsets, e, ea, ub, ua, flo, fhi, t,
                   curvature, rtol):
    """Least ``f(t)`` over an edge inside one unit given the end slopes ``flo < 0 < fhi`` of
    ``f``, from the first guess ``t`` (and ``f''`` there, ``curvature``, 0 if unknown):
    ``(value, t)``.

    ``f`` is convex; safeguarded secant steps on ``f'`` (the bracket shrinks with every
    evaluation) until ``|f'| ≤ rtol·(|flo| + |fhi|)``.  The value returned is ``f`` evaluated
    at the ``t`` returned: an error in ``t`` only raises it, by about ``f''·δt²/2``.
    """
    bx, by = offsets[e, 0], offsets[e, 1]
    ex, ey = offsets[ea, 0] - bx, offsets[ea, 1] - by
    gx = -(j00 * ex + j01 * ey)
    gy = -(j10 * ex + j11 * ey)
    lin = lx * gx + ly * gy
    du = ua - ub
    lo, hi = 0.0, 1.0
    t_prev = fp_prev = -1.0
    f = 0.0
    scale = rtol * (abs(flo) + abs(fhi))
    for _ in range(40):
        px, py = bx + t * ex, by + t * ey
        dx = -(j00 * px + j01 * py)
        dy = -(j10 * px + j11 * py)
        f, fx, fy = _unit_cost(unit_co, u, dx, dy)
        fp = du + fx * gx + fy * gy - lin
        if fp < 0.0:
            lo = t
        else:
            hi = t
        if abs(fp) <= scale or hi - lo < 1e-12:
            break
        nt = _next_t(t, fp, t_prev, fp_prev, curvature, lo, hi)
        t_prev, fp_prev, t = t, fp, nt
    px, py = bx + t * ex, by + t * ey
    dx = -(j00 * px + j01 * py)
    dy = -(j10 * px + j11 * py)
    return ub + t * du + f - (lx * dx + ly * dy), t


#: Samples per edge of the tabulated minimisers (:func:`edge_minimisers`).
GUESS_SAMPLES = 129
#: Largest table of minimisers built (entries; beyond it, the cubic's guess alone).
GUESS_BUDGET = 1 << 21
#: Relative tolerance on ``f'`` of a strong unit's edge minimum (values change by ~1e-11).
UNIFORM_RTOL = 1e-5
#: The same for moves that mix cells (on the terrain bench map the field rises by 1.5e-5 on
#: average against 1e-9, ~100 times below the scheme's own error, for a quarter fewer evaluations).
MIXED_RTOL = 1e-3


@njit(cache=True, nogil=True)
def edge_minimisers(unit_co, jacs, ell, offsets, vertex, weak, units, samples):
    """Per (row class, unit, edge), the minimiser ``t*`` of a move inside one unit as a function
    of the difference ``δ = u_a − u_b`` of the edge's end values, at ``samples`` equidistant
    ``δ`` from ``−s1`` (``t* = 1``) to ``−s0`` (``t* = 0``) (``s0, s1`` the move cost's end
    slopes, ``weak[..., 5:7]``).

    ``f(t) = u_b + tδ + C(t)`` depends on the end values only through ``δ``, so the minimiser
    of every update of an edge inside one unit is a function of one variable: interpolated
    from this table, it starts the kernel's minimisation next to the answer (one evaluation
    mostly suffices).  Only ``units`` (those without the weak closed form) are filled.
    """
    n_class, n_units, k_out = vertex.shape
    out = np.zeros((n_class, n_units, k_out, samples))
    for klass in range(n_class):
        j00, j01 = jacs[klass, 0, 0], jacs[klass, 0, 1]
        j10, j11 = jacs[klass, 1, 0], jacs[klass, 1, 1]
        for u in range(n_units):
            if not units[u]:
                continue
            for e in range(k_out):
                ea = (e + 1) % k_out
                s0, s1 = weak[klass, u, e, 5], weak[klass, u, e, 6]
                out[klass, u, e, 0] = 1.0
                if not s0 < s1:
                    continue
                for j in range(1, samples - 1):
                    du = -s1 + (s1 - s0) * j / (samples - 1)
                    flo, fhi = du + s0, du + s1
                    t, curvature = _hermite_min(vertex[klass, u, e], flo,
                                                du + vertex[klass, u, ea], fhi)
                    _, t = _uniform_solve(unit_co, u, j00, j01, j10, j11, ell[0], ell[1], offsets,
                                          e, ea, 0.0, du, flo, fhi, t, curvature, 1e-13)
                    out[klass, u, e, j] = t
    return out


@njit(cache=True, nogil=True, inline="always")
def _guess(table, weak, klass, u, e, du):
    """``t*`` and ``f''`` there, interpolated from :func:`edge_minimisers`; ``du`` must be
    inside ``(−s1, −s0)``."""
    samples = table.shape[3]
    s0, s1 = weak[klass, u, e, 5], weak[klass, u, e, 6]
    x = (du + s1) / (s1 - s0) * (samples - 1)
    i = min(max(int(x), 0), samples - 2)
    w = x - i
    ti, tj = table[klass, u, e, i], table[klass, u, e, i + 1]
    drop = ti - tj  # t* falls as δ rises: dt*/dδ = −1/f''(t*)
    return (1.0 - w) * ti + w * tj, ((s1 - s0) / (samples - 1) / drop if drop > 0.0 else 0.0)


@njit(cache=True, nogil=True, inline="always")
def _triangle(unit_index, unit_co, cell_co, per_cell, offsets, seg_ptr, seg_dcol, seg_drow,
              seg_frac, seg_link, cache, j00, j01, j10, j11, lx, ly, row, col, e, ea, ub, ua,
              side, vk, gkx, gky, lk):
    """Least ``f(t) = u_b + t(u_a − u_b) + C(t)`` over the open edge: ``(value, t)``.

    The popped cell is the edge's ``t = 0`` end (``side`` 0) or ``t = 1`` end (1); ``vk`` and
    ``(gkx, gky)`` are its own segment's cost and gradient (:func:`vertex_gradient`, whose
    cells' costs are in ``cache[0]``), so only the other segment's costs are needed at that
    end (of its cells not shared with the popped cell's segment), which is tested first.

    ``(inf, −1)`` when the minimum is at an end (a vertex update).  For moves that cross cells
    of more than one unit, or per-cell fields (the kernel solves moves inside one unit itself):
    the stationary point is found from the cubic through the end data (:func:`_hermite_min`)
    by safeguarded secant steps on ``f'`` (:func:`_next_t`), bracketed by the end slopes, to
    :data:`MIXED_RTOL` of them.
    """
    unit = -1
    du = ua - ub
    # the popped cell's end: its vertex k, the other segment's costs there
    k, far = (e, ea) if side == 0 else (ea, e)
    dx = -(j00 * offsets[k, 0] + j01 * offsets[k, 1])
    dy = -(j10 * offsets[k, 0] + j11 * offsets[k, 1])
    n = np.sqrt(dx * dx + dy * dy)
    ex, ey = offsets[ea, 0] - offsets[e, 0], offsets[ea, 1] - offsets[e, 1]
    gx = -(j00 * ex + j01 * ey)
    gy = -(j10 * ex + j11 * ey)
    other = 0.0
    link = lk + (0 if side == 0 else 1)  # far is k's next offset (side 0) or its previous
    other = _far_segment_sum(other, 1.0, unit_index, unit_co, cell_co, per_cell, seg_ptr,
                             seg_dcol, seg_drow, seg_frac, seg_link, link, cache, 0, far, n,
                             row, col, dx, dy)
    ck = vk - (lx * dx + ly * dy)
    along = gkx * gx + gky * gy - (lx * gx + ly * gy)
    if side == 0:
        c0, s0 = ck, other - vk + along
        flo = du + s0
        if flo >= 0.0:
            return np.inf, -1.0
        c1, s1 = move_end(unit_index, unit_co, cell_co, per_cell, offsets, seg_ptr, seg_dcol,
                          seg_drow, seg_frac, seg_link, cache, j00, j01, j10, j11, lx, ly, row,
                          col, e, ea, True, lk)
        fhi = du + s1
        if fhi <= 0.0:
            return np.inf, -1.0
    else:
        c1, s1 = ck, vk - other + along
        fhi = du + s1
        if fhi <= 0.0:
            return np.inf, -1.0
        c0, s0 = move_end(unit_index, unit_co, cell_co, per_cell, offsets, seg_ptr, seg_dcol,
                          seg_drow, seg_frac, seg_link, cache, j00, j01, j10, j11, lx, ly, row,
                          col, e, ea, False, lk)
        flo = du + s0
        if flo >= 0.0:
            return np.inf, -1.0
    # from the cubic through the end data, safeguarded secant steps on f' (the bracket
    # shrinks with every evaluation; f need not be convex here)
    t, curvature = _hermite_min(ub + c0, flo, ua + c1, fhi)
    lo, hi = 0.0, 1.0
    t_prev = fp_prev = -1.0
    c = c0
    scale = MIXED_RTOL * (abs(s0) + abs(s1) + abs(du))
    for _ in range(60):
        c, s = move_cost(unit_index, unit_co, cell_co, per_cell, offsets, seg_ptr, seg_dcol,
                         seg_drow, seg_frac, seg_link, cache, j00, j01, j10, j11, lx, ly, row,
                         col, e, ea, unit, t, lk)
        fp = du + s
        if fp < 0.0:
            lo = t
        else:
            hi = t
        if hi - lo < 1e-9 or abs(fp) <= scale:
            break
        nt = _next_t(t, fp, t_prev, fp_prev, curvature, lo, hi)
        t_prev, fp_prev, t = t, fp, nt
    return ub + t * du + c, t


@njit(cache=True, nogil=True, inline="always")
def _closed_at(state, rows, cols, row, col, offsets, k):
    """Whether the cell at offset k from (row, col) is inside and final."""
    r = row + offsets[k, 1]
    c = col + offsets[k, 0]
    return 0 <= r < rows and 0 <= c < cols and state[r * cols + c] == 2


@njit(cache=True, nogil=True, inline="always")
def _cells_passable(unit_index, passable, ptr, dcol, drow, k, row, col):
    for s in range(ptr[k], ptr[k + 1]):
        if not passable[unit_index[row + drow[s], col + dcol[s]]]:
            return False
    return True


@njit(cache=True, nogil=True)
def straight_cost(unit_index, passable, unit_co, cell_co, per_cell, jac, ell, r0, c0, r1, c1):
    """Reduced cost of the straight segment between two cell centres (+inf through impassable).

    The exact line integral of the per-cell cost: the segment is cut where it crosses cell
    boundaries and each piece costs its cell's ``F`` of the whole displacement times its share.
    """
    pc, pr = float(c1 - c0), float(r1 - r0)
    dx = jac[0, 0] * pc + jac[0, 1] * pr
    dy = jac[1, 0] * pc + jac[1, 1] * pr
    cuts = np.empty(2 * (abs(c1 - c0) + abs(r1 - r0)) + 4)
    n = 0
    cuts[n] = 0.0
    n += 1
    cuts[n] = 1.0
    n += 1
    for delta in (c1 - c0, r1 - r0):
        if delta != 0:
            for m in range(-abs(delta), abs(delta) + 1):
                tc = (m + 0.5) / delta
                if 0.0 < tc < 1.0:
                    cuts[n] = tc
                    n += 1
    cuts = np.sort(cuts[:n])
    total = 0.0
    for i in range(n - 1):
        share = cuts[i + 1] - cuts[i]
        if share <= 0.0:
            continue
        mid = 0.5 * (cuts[i] + cuts[i + 1])
        r = int(np.floor(r0 + mid * pr + 0.5))
        c = int(np.floor(c0 + mid * pc + 0.5))
        if not passable[unit_index[r, c]]:
            return np.inf
        f, _, _ = _cell_cost(unit_index, unit_co, cell_co, per_cell, r, c, dx, dy)
        total += share * f
    return total - (ell[0] * dx + ell[1] * dy)


@njit(cache=True, nogil=True)
def _grow(key, node, size):
    """The heap's arrays with twice the room (called only when full)."""
    key2 = np.empty(2 * size, dtype=np.float64)
    node2 = np.empty(2 * size, dtype=np.int32)
    key2[:size] = key[:size]
    node2[:size] = node[:size]
    return key2, node2


@njit(cache=True, nogil=True, inline="always")
def _push(key, node, pos, size, v, f):
    """Insert v (unseen or reopened) or decrease its key (room assured); returns the size."""
    if pos[v] >= 0:
        _sift_up(key, node, pos, pos[v], f, v)
        return size
    _sift_up(key, node, pos, size, f, v)
    return size + 1


@njit(cache=True, nogil=True)
def interior_cells(unit_index, passable, radius):
    """1 where every cell within ``radius`` (Chebyshev) has the cell's own passable unit.

    Such cells take the kernel's fast path: moves through any stencil triangle stay in one
    unit, so no passability or mixing check is needed and costs come from per-unit tables.
    """
    rows, cols = unit_index.shape
    out = np.zeros((rows, cols), dtype=np.uint8)
    for r in range(radius, rows - radius):
        for c in range(radius, cols - radius):
            u = unit_index[r, c]
            if not passable[u]:
                continue
            ok = True
            for dr in range(-radius, radius + 1):
                for dc in range(-radius, radius + 1):
                    if unit_index[r + dr, c + dc] != u:
                        ok = False
                        break
                if not ok:
                    break
            if ok:
                out[r, c] = 1
    return out


@njit(cache=True, nogil=True)
def clear_cells(unit_index, passable, radius):
    """1 where no cell within ``radius`` (Chebyshev, inside the raster) is impassable.

    Per-cell fields' stand-in for :func:`interior_cells`: every move from such a cell through
    any stencil triangle stays on passable cells, so the kernel skips its passability checks
    (a quarter of the lookups of an update on terrain fields).
    """
    rows, cols = unit_index.shape
    out = np.ones((rows, cols), dtype=np.uint8)
    for r in range(rows):
        for c in range(cols):
            if not passable[unit_index[r, c]]:
                out[max(0, r - radius):r + radius + 1, max(0, c - radius):c + radius + 1] = 0
    return out


#: Chebyshev radius of the one-unit neighbourhood a per-cell field's cell needs to take the
#: 16-neighbour polygon (:func:`half_polygon_cells`): the 16 polygon's reach, so none of its
#: moves mixes units (with 3, the 32 one's reach, the bench's terrain map took 17 % longer for
#: a mean error 8 % lower).
HALF_RADIUS = 2


@njit(cache=True, nogil=True)
def half_polygon_cells(unit_index, passable, interior, radius):
    """Mark with :data:`HALF` (in place) the cells of ``interior`` whose every cell within
    ``radius`` (Chebyshev, inside the raster) has the cell's own passable unit; returns how many.

    Per-cell (terrain) fields: such cells take the 16-neighbour polygon, the others (next to a
    unit boundary, where the 16 polygon's error concentrates) the 32 one.  Such cells are clear
    (no impassable cell within the radius, which must be at least the 16 polygon's reach, 2):
    the kernel checks no passability for any cell whose byte is not 0 (its tables of cells to
    check are the 32 polygon's).
    """
    rows, cols = unit_index.shape
    count = 0
    for r in range(rows):
        for c in range(cols):
            u = unit_index[r, c]
            if not passable[u]:
                continue
            ok = True
            for rr in range(max(0, r - radius), min(rows, r + radius + 1)):
                for cc in range(max(0, c - radius), min(cols, c + radius + 1)):
                    if unit_index[rr, cc] != u:
                        ok = False
                        break
                if not ok:
                    break
            if ok:
                interior[r, c] |= HALF
                count += 1
    return count


@njit(cache=True, nogil=True, inline="always")
def _weak_table(wt, klass, u, e, ub, ua):
    """The closed form of :func:`_weak_uniform` from tabulated ``(A, B, C, ⟨ℓ̃, e⟩, ⟨ℓ̃, b⟩)``."""
    du = ua - ub
    # the end slopes f'(0) = du + s0, f'(1) = du + s1 decide first (no root to take)
    if du + wt[klass, u, e, 5] >= 0.0 or du + wt[klass, u, e, 6] <= 0.0:
        return np.inf, -1.0
    a2, b1, c0, lin_e, lin_b = wt[klass, u, e, 0], wt[klass, u, e, 1], wt[klass, u, e, 2], \
        wt[klass, u, e, 3], wt[klass, u, e, 4]
    s = -(du + lin_e)
    if s * s >= a2:
        return np.inf, -1.0
    disc = a2 * c0 - b1 * b1
    if disc < 0.0:
        disc = 0.0
    t = (-b1 + s * np.sqrt(disc / (a2 - s * s))) / a2
    if not (0.0 < t < 1.0):
        return np.inf, -1.0
    q = a2 * t * t + 2.0 * b1 * t + c0
    return ub + t * (ua - ub) + np.sqrt(q if q > 0.0 else 0.0) + lin_b + t * lin_e, t


def _uniform_slope(unit_co, u, jac, ell, b, e, t):
    """``dC/dt`` of the reduced move cost inside one unit at ``t`` (``p = b + t·e``)."""
    p = b + t * e
    d, g = -(jac @ p), -(jac @ e)
    _, fx, fy = unit_cost(unit_co, u, float(d[0]), float(d[1]))
    return fx * g[0] + fy * g[1] - float(ell @ g)


def weak_tables(field, tables, potential):
    """Per (row class, unit, offset) the reduced vertex cost, and per edge the weak closed form.

    ``vertex[c, u, k]``: reduced cost of the whole move by offset k inside unit u;
    ``weak[c, u, e] = (A, B, C, ⟨ℓ̃, a − b⟩, ⟨ℓ̃, b⟩, s0, s1)`` of :func:`_weak_uniform` (the
    first five NaN for units with a strong part, which use the iterative solve), ``s0`` and
    ``s1`` the slopes of the move cost at t = 0 and 1, for every unit.
    """
    offsets = tables.offsets.astype(float)
    co = tables.unit_coefficients
    n_class, n_units, k_out = len(field.jacobians), len(field.names), len(offsets)
    vertex = np.zeros((n_class, n_units, k_out))
    weak = np.full((n_class, n_units, k_out, 7), np.nan)
    ell = np.asarray(potential, float)
    nxt = (np.arange(k_out) + 1) % k_out
    for klass, jac in enumerate(field.jacobians):
        ground = offsets @ jac.T                       # J p, (K, 2)
        lin = ground @ ell                             # ⟨ℓ, J p⟩ = −⟨ℓ, d⟩
        for u in range(n_units):
            w11, w12, w22, c, b1, b2 = co[u, :6]
            d = -ground
            f = np.array([unit_cost(co, u, float(x), float(y))[0] for x, y in d])
            vertex[klass, u] = f + lin
            evec = offsets[nxt] - offsets
            for e in range(k_out):  # end slopes of the move cost, for every unit
                for col, t in ((5, 0.0), (6, 1.0)):
                    weak[klass, u, e, col] = _uniform_slope(co, u, jac, ell, offsets[e], evec[e], t)
            if c == 0 and b1 == 0 and b2 == 0 and co[u, 6] == 0:
                m = jac.T @ np.array([[w11, w12], [w12, w22]]) @ jac
                bvec = offsets
                weak[klass, u, :, 0] = np.einsum("ki,ij,kj->k", evec, m, evec)
                weak[klass, u, :, 1] = np.einsum("ki,ij,kj->k", bvec, m, evec)
                weak[klass, u, :, 2] = np.einsum("ki,ij,kj->k", bvec, m, bvec)
                weak[klass, u, :, 3] = lin[nxt] - lin
                weak[klass, u, :, 4] = lin
    return vertex, weak


@njit(cache=True, nogil=True, inline="always")
def _bucket_unlink(head, tail, nxt, prv, slot, v):
    s = slot[v]
    if prv[v] >= 0:
        nxt[prv[v]] = nxt[v]
    else:
        head[s] = nxt[v]
    if nxt[v] >= 0:
        prv[nxt[v]] = prv[v]
    else:
        tail[s] = prv[v]


@njit(cache=True, nogil=True, inline="always")
def _bucket_append(head, tail, nxt, prv, slot, v, s):
    slot[v] = s
    nxt[v] = -1
    prv[v] = tail[s]
    if tail[s] >= 0:
        nxt[tail[s]] = v
    else:
        head[s] = v
    tail[s] = v


@njit(cache=True, nogil=True)
def eikonal_kernel(unit_index, passable, unit_co, cell_co, per_cell, row_class, jacs, ell,
                   offsets, seg_ptr, seg_dcol, seg_drow, seg_frac, seg_link, tri_ptr, tri_dcol,
                   tri_drow, interior, vertex, weak, guess, reopen, width, ring, start, radius, goals,
                   dist, edge, tpar):
    """Fill ``dist`` (reduced cost-to-go), ``edge`` and ``tpar`` (upwind point) from ``start``.

    The queue is Dinitz's bucket queue of ``ring`` buckets of ``width`` when ``width > 0``
    (every update then raises a value by at least ``width``: the causality margin), else a
    binary heap.  With ``reopen`` (the stencil is not causal for some unit) closed cells are
    re-examined and reopened when an update lowers them.  (Moves that mix units, at interfaces,
    may be slightly non-causal too; re-examining them there changed no measured result in the
    refraction benchmark and cost 60 % more time on maps of many units, so they are not.)
    Returns ``(popped, reopened)``.  With ``goals`` (and not ``reopen``) it stops once every goal is
    popped.  The marching itself is :func:`_march`, compiled without reference counting.
    """
    rows, cols = unit_index.shape
    n = rows * cols
    all_passable = True  # then no move needs a passability check
    for u in range(unit_index.shape[0]):
        for v in range(unit_index.shape[1]):
            if not passable[unit_index[u, v]]:
                all_passable = False
                break
        if not all_passable:
            break
    buckets = width > 0.0
    state = np.zeros(n, dtype=np.uint8)  # 0 unseen, 1 queued, 2 closed
    if buckets:
        nxt = np.empty(n, dtype=np.int32)
        prv = np.empty(n, dtype=np.int32)
        slot = np.empty(n, dtype=np.int32)
        head = np.full(ring, -1, dtype=np.int32)
        tail = np.full(ring, -1, dtype=np.int32)
        pos = np.empty(1, dtype=np.int32)
    else:
        nxt = prv = slot = head = tail = np.empty(1, dtype=np.int32)
        pos = np.full(n, _UNSEEN, dtype=np.int32)
    key = np.empty(1 if buckets else 1024, dtype=np.float64)
    node = np.empty(1 if buckets else 1024, dtype=np.int32)
    size = 0
    longest = 0
    for k in range(offsets.shape[0]):
        longest = max(longest, seg_ptr[k + 1] - seg_ptr[k])
    cache = np.empty((6, longest), dtype=np.float64)  # shared cells' costs (see move_cost)
    r0, c0 = start // cols, start % cols
    jac0 = jacs[row_class[r0]]
    rad = int(np.floor(radius))
    for r in range(max(0, r0 - rad), min(rows, r0 + rad + 1)):
        for c in range(max(0, c0 - rad), min(cols, c0 + rad + 1)):
            if (r - r0) ** 2 + (c - c0) ** 2 > radius * radius or not passable[unit_index[r, c]]:
                continue
            v = r * cols + c
            value = 0.0 if v == start else straight_cost(
                unit_index, passable, unit_co, cell_co, per_cell, jac0, ell, r0, c0, r, c)
            if value < np.inf:
                dist[v] = value
                edge[v] = NO_EDGE if v == start else FROM_START
                state[v] = 1
                if buckets:
                    _bucket_append(head, tail, nxt, prv, slot, v, np.int64(value / width) % ring)
                    size += 1
                else:
                    if size == key.shape[0]:
                        key, node = _grow(key, node, size)
                    size = _push(key, node, pos, size, v, value)
    # [size, current bucket, popped, reopened, goals remaining]
    counters = np.array([size, 0, 0, 0, goals.shape[0] if not reopen else 0], dtype=np.int64)
    while _march(unit_index, passable, unit_co, cell_co, per_cell, row_class, jacs, ell, offsets,
                 seg_ptr, seg_dcol, seg_drow, seg_frac, seg_link, cache, tri_ptr, tri_dcol,
                 tri_drow, interior, vertex, weak, guess, reopen, width, ring, goals,
                 all_passable, dist, edge, tpar, state, nxt, prv, slot, head, tail, pos, key,
                 node, counters):
        key, node = _grow(key, node, int(counters[0]))  # the heap is full: room, and go on
    return counters[2], counters[3]


@njit(cache=True, nogil=True, _nrt=False)
def _march(unit_index, passable, unit_co, cell_co, per_cell, row_class, jacs, ell, offsets,
           seg_ptr, seg_dcol, seg_drow, seg_frac, seg_link, cache, tri_ptr, tri_dcol, tri_drow,
           interior, vertex, weak, guess, reopen, width, ring, goals, all_passable, dist, edge,
           tpar, state, nxt, prv, slot, head, tail, pos, key, node, counters):
    """The marching loop of :func:`eikonal_kernel`: pop, update the neighbours, until done.

    Compiled without numba's reference counting (``_nrt=False``): every array is allocated by
    the caller, and the atomic reference-count updates that array arguments of the inlined
    helpers otherwise cost in the innermost loops took half the time on maps of many units.
    Returns True when the heap has no room for another pop's updates (the caller grows it and
    calls again: the state between pops is all in the arrays and ``counters``), else False.
    """
    rows, cols = unit_index.shape
    k_out = offsets.shape[0]
    lx, ly = ell[0], ell[1]
    buckets = width > 0.0
    tabulated = guess.shape[3] > 1  # else the (one-sample) stand-in: no table
    mapped = interior.shape[0] == rows and interior.shape[1] == cols  # else a 1×1 stand-in
    size = counters[0]
    current = counters[1]  # absolute index of the lowest bucket that may be non-empty
    popped = counters[2]
    reopened = counters[3]
    remaining = counters[4]
    grow = False
    while size > 0:
        if not buckets and size + k_out > key.shape[0]:
            grow = True
            break
        if buckets:
            sl = current % ring
            while head[sl] < 0:
                current += 1
                sl = current % ring
            x = np.int64(head[sl])
            _bucket_unlink(head, tail, nxt, prv, slot, x)
            size -= 1
        else:
            x = np.int64(node[0])
            size -= 1
            if size > 0:
                _sift_down(key, node, pos, 0, size, key[size], node[size])
            pos[x] = _CLOSED
        state[x] = 2
        popped += 1
        if remaining > 0:
            for g in range(goals.shape[0]):
                if goals[g] == x:
                    remaining -= 1
            if remaining == 0:
                break
        ux = dist[x]
        rx, cx = x // cols, x % cols
        for k in range(k_out):
            ry = rx - offsets[k, 1]
            cy = cx - offsets[k, 0]
            if ry < 0 or ry >= rows or cy < 0 or cy >= cols:
                continue
            y = ry * cols + cy
            # y's polygon: the 16-neighbour one (its offsets are the odd ones) or the 32 one
            half = per_cell and mapped and (interior[ry, cy] & HALF) != 0
            if half and k % 2 == 0:
                continue
            step = 2 if half else 1
            inner = mapped and interior[ry, cy] != 0  # half cells are clear, too
            fast = inner and not per_cell
            clear = all_passable or inner  # no move from y can meet an impassable cell
            if state[y] == 2 and not reopen:
                continue
            uy = unit_index[ry, cy]
            if not passable[uy]:
                continue
            klass = row_class[ry]
            best = dist[y]
            best_e = -1
            best_t = 0.0
            have_vk = False  # the cost and gradient of y's move by offset k, once computed
            vk = gkx = gky = 0.0
            if fast:
                w = ux + vertex[klass, uy, k]
                if w < best:
                    best, best_e, best_t = w, k, 0.0
            elif clear or _cells_passable(unit_index, passable, seg_ptr, seg_dcol, seg_drow, k,
                                          ry, cy):
                unit = _uniform_unit(unit_index, per_cell, seg_ptr, seg_dcol, seg_drow, k, k,
                                     ry, cy)
                if unit >= 0:
                    c = vertex[klass, unit, k]
                elif per_cell and (_closed_at(state, rows, cols, ry, cy, offsets,
                                              (k + step) % k_out)
                                   or _closed_at(state, rows, cols, ry, cy, offsets,
                                                 (k - step) % k_out)):
                    # an edge at k will want this move's cost and gradient: one pricing for both
                    vk, gkx, gky = vertex_gradient(
                        unit_index, unit_co, cell_co, per_cell, offsets, seg_ptr, seg_dcol,
                        seg_drow, seg_frac, cache, jacs[klass, 0, 0], jacs[klass, 0, 1],
                        jacs[klass, 1, 0], jacs[klass, 1, 1], ry, cy, k)
                    have_vk = True
                    c = vk + lx * (jacs[klass, 0, 0] * offsets[k, 0] + jacs[klass, 0, 1] * offsets[k, 1]) \
                        + ly * (jacs[klass, 1, 0] * offsets[k, 0] + jacs[klass, 1, 1] * offsets[k, 1])
                else:
                    c = vertex_cost(unit_index, unit_co, cell_co, per_cell, offsets, seg_ptr,
                                    seg_dcol, seg_drow, seg_frac, jacs[klass, 0, 0],
                                    jacs[klass, 0, 1], jacs[klass, 1, 0], jacs[klass, 1, 1], lx,
                                    ly, ry, cy, k)
                if ux + c < best:
                    best, best_e, best_t = ux + c, k, 0.0
            for side in range(2):
                # side 0: x is the edge's t = 0 end (edge k); side 1: its t = 1 end (edge k − step)
                # (wrapped by hand: integer divisions were a measurable share of the cheap
                # table updates of per-unit fields)
                if side == 0:
                    e = k
                    ea = k + step
                    if ea >= k_out:
                        ea -= k_out
                    other = ea
                else:
                    ea = k
                    e = k - step
                    if e < 0:
                        e += k_out
                    other = e
                rz = ry + offsets[other, 1]
                cz = cy + offsets[other, 0]
                if rz < 0 or rz >= rows or cz < 0 or cz >= cols:
                    continue
                z = rz * cols + cz
                if state[z] != 2 or min(ux, dist[z]) >= best:
                    continue
                ub, ua = (ux, dist[z]) if side == 0 else (dist[z], ux)
                unit = uy
                if not fast:
                    if not clear and not (
                            _cells_passable(unit_index, passable, tri_ptr, tri_dcol, tri_drow, e,
                                            ry, cy)
                            and _cells_passable(unit_index, passable, seg_ptr, seg_dcol,
                                                seg_drow, other, ry, cy)):
                        continue
                    unit = _uniform_unit(unit_index, per_cell, seg_ptr, seg_dcol, seg_drow, e,
                                         ea, ry, cy)
                if unit >= 0 and not np.isnan(weak[klass, unit, e, 0]):
                    value, t = _weak_table(weak, klass, unit, e, ub, ua)
                elif unit >= 0:
                    flo = ua - ub + weak[klass, unit, e, 5]
                    fhi = ua - ub + weak[klass, unit, e, 6]
                    if flo >= 0.0 or fhi <= 0.0:
                        continue
                    if _tangent_bound(ub + vertex[klass, unit, e], flo,
                                      ua + vertex[klass, unit, ea], fhi) >= best:
                        continue  # no point of the edge can beat the best update so far
                    if tabulated:
                        t, curvature = _guess(guess, weak, klass, unit, e, ua - ub)
                    else:
                        t, curvature = _hermite_min(ub + vertex[klass, unit, e], flo,
                                                    ua + vertex[klass, unit, ea], fhi)
                    value, t = _uniform_solve(unit_co, unit, jacs[klass, 0, 0], jacs[klass, 0, 1],
                                              jacs[klass, 1, 0], jacs[klass, 1, 1], lx, ly,
                                              offsets, e, ea, ub, ua, flo, fhi, t,
                                              curvature, UNIFORM_RTOL)
                else:
                    if not have_vk:
                        vk, gkx, gky = vertex_gradient(
                            unit_index, unit_co, cell_co, per_cell, offsets, seg_ptr, seg_dcol,
                            seg_drow, seg_frac, cache, jacs[klass, 0, 0], jacs[klass, 0, 1],
                            jacs[klass, 1, 0], jacs[klass, 1, 1], ry, cy, k)
                        have_vk = True
                    value, t = _triangle(unit_index, unit_co, cell_co, per_cell, offsets,
                                         seg_ptr, seg_dcol, seg_drow, seg_frac, seg_link, cache,
                                         jacs[klass, 0, 0], jacs[klass, 0, 1], jacs[klass, 1, 0],
                                         jacs[klass, 1, 1], lx, ly, ry, cy, e, ea,
                                         ub, ua, side, vk, gkx, gky, 2 if half else 0)
                if value < best:
                    best, best_e, best_t = value, (e + k_out if half else e), t
            if best_e < 0:
                continue
            if state[y] != 0 and not best < dist[y] - 1e-12 * (abs(dist[y]) + 1.0):
                continue  # no real improvement: rounding must not reopen cells forever
            dist[y] = best
            edge[y] = best_e
            tpar[y] = best_t
            if buckets:
                b = max(np.int64(best / width), current) % ring
                if state[y] == 1:
                    if slot[y] != b:  # in the same bucket it may stay where it is
                        _bucket_unlink(head, tail, nxt, prv, slot, y)
                        _bucket_append(head, tail, nxt, prv, slot, y, b)
                else:
                    size += 1
                    _bucket_append(head, tail, nxt, prv, slot, y, b)
            else:
                if state[y] == 2:
                    pos[y] = _UNSEEN
                size = _push(key, node, pos, size, y, best)
            if state[y] == 2:
                reopened += 1
            state[y] = 1
    counters[0] = size
    counters[1] = current
    counters[2] = popped
    counters[3] = reopened
    counters[4] = remaining
    return grow


def fast_cells(field, tables: EikonalTables) -> np.ndarray:
    """The kernel's ``interior`` array: :func:`interior_cells` for per-unit fields,
    :func:`clear_cells` for per-cell fields with impassable cells, else a 1×1 stand-in (the
    kernel then checks nothing: every cell is passable)."""
    radius = int(np.abs(tables.offsets).max())
    if field.coefficients is None:
        return interior_cells(field.unit_index, field.passable, radius)
    if field.passable[field.present].all():
        return np.zeros((1, 1), np.uint8)
    return clear_cells(field.unit_index, field.passable, radius)


#: Stand-in for "no per-cell coefficients".
_NO_CELLS = np.zeros((1, 1, 6))
#: Stand-in for "no table of minimisers".
NO_GUESS = np.zeros((1, 1, 1, 1))


def minimiser_table(field, tables, vertex, weak, potential, samples=GUESS_SAMPLES):
    """:func:`edge_minimisers` for the units present without the weak closed form (strong and
    mixed), or :data:`NO_GUESS` when there are none, for per-cell fields, or beyond
    :data:`GUESS_BUDGET` entries (geographic rasters of many row classes)."""
    units = field.present & field.passable & np.isnan(weak[0, :, 0, 0])
    size = vertex.size * samples
    if field.coefficients is not None or not units.any() or size > GUESS_BUDGET:
        return NO_GUESS
    return edge_minimisers(tables.unit_coefficients, field.jacobians,
                           np.asarray(potential, dtype=float), tables.offsets.astype(float),
                           vertex, weak, units, samples)


def solve(field, tables: EikonalTables, start, *, potential=(0.0, 0.0), reopen=False,
          radius=DEFAULT_SOURCE_RADIUS, goals=(), interior=None, vertex=None, weak=None,
          guess=None, width=0.0, ring=0):
    """Run the kernel from ``start`` (row, col): ``(dist, edge, t, popped, reopened)``.

    ``dist`` is the cost-to-go reduced by ``potential`` (``D − ⟨ℓ, X − X_start⟩``), +inf where
    unreachable; ``edge`` and ``t`` give each cell's upwind point (see :data:`NO_EDGE`,
    :data:`FROM_START`).
    """
    rows, cols = field.shape
    dist = np.full(rows * cols, np.inf)
    edge = np.full(rows * cols, NO_EDGE, dtype=np.int8)
    tpar = np.zeros(rows * cols, dtype=np.float32)
    per_cell = field.coefficients is not None
    cell_co = field.coefficients if per_cell else _NO_CELLS
    t = tables
    if interior is None:
        interior = fast_cells(field, t)
    if vertex is None:
        vertex, weak = weak_tables(field, t, potential)
    if guess is None:
        guess = minimiser_table(field, t, vertex, weak, potential)
    goal_nodes = np.array([r * cols + c for r, c in goals], dtype=np.int64)
    popped, reopened = eikonal_kernel(
        field.unit_index, field.passable, t.unit_coefficients, cell_co, per_cell,
        field.row_class, field.jacobians, np.asarray(potential, dtype=float), t.offsets,
        t.seg_ptr, t.seg_dcol, t.seg_drow, t.seg_frac, t.seg_link, t.tri_ptr, t.tri_dcol,
        t.tri_drow,
        interior, vertex, weak, guess, bool(reopen), float(width), int(ring),
        int(start[0]) * cols + int(start[1]), float(radius), goal_nodes, dist, edge, tpar)
    shape = (rows, cols)
    return dist.reshape(shape), edge.reshape(shape), tpar.reshape(shape), int(popped), int(reopened)
