"""A semi-Lagrangian eikonal solver: cost-to-go fields that converge to the continuum.

The graph's cost-to-go (:mod:`..exact.dijkstra`, :mod:`..exact.buckets`) only moves along the stencil's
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

from ... import _engine
from ...model.stencils import stencil
from ...model.tensors import ANISOTROPY_CODES, MIXED, STRONG
from ..costs.arcs import segment_table

#: Stencils the solver accepts (primitive offsets of radius 2 and 3) and its default.
EIKONAL_STENCILS = (16, 32)
DEFAULT_STENCIL = 16
#: Cells within this radius of the start take the exact straight-segment cost.
DEFAULT_SOURCE_RADIUS = 10.0

#: ``edge`` codes besides an edge index: no upwind point (the start, unreachable cells) and
#: "straight from the start" (the source patch).
NO_EDGE, FROM_START = -1, -2

#: Bit of the kernel's ``interior`` byte marking a cell of a per-cell field that takes the
#: 16-neighbour polygon inside the 32 one (:func:`half_polygon_cells`); bit 0 marks the clear
#: (or, per unit, interior) cells.  The 16 offsets are the 32 polygon's odd ones, so such a
#: cell's edges join offsets ``e`` and ``e + 2``; its edge code is ``e + K`` (``K`` = 32).
HALF = 2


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
        :mod:`..costs.arcs`).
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
        :func:`anisonav.search.costs.arcs.cell_cost_per_length`) and its convex envelope's gaps
        (:func:`unit_coefficients`); per-cell fields use their own six.
    relax_cells : bool
        Per-cell fields: whether some passable cell costs its convex envelope ``F**`` (a strong
        cell with a negative eigenvalue, :func:`~anisonav.model.envelope.relaxed_cells`);
        the kernels then test every cell for one, else they price ``F`` alone.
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
    relax_cells: bool = False


def polygon_offsets(size: int) -> np.ndarray:
    """The stencil's offsets sorted by angle (counter-clockwise in pixel space)."""
    offsets = stencil(size)
    order = sorted(range(len(offsets)), key=lambda k: atan2(offsets[k, 1], offsets[k, 0]))
    return offsets[order]


def triangle_cells(b, a, samples: int = 120):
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
#: ``[count, (u1x, u1y, u2x, u2y, gx, gy) × MAX_GAPS]`` (see :func:`unit_cost`).
MAX_GAPS = 4
UNIT_WIDTH = 7 + 6 * MAX_GAPS


def unit_coefficients(field) -> np.ndarray:
    """Cost coefficients of each unit of a per-unit field (zeros if impassable), ``(U, 31)``.

    Columns 0–5 are ``[w11, w12, w22, c, b1, b2]``; then the gaps of the unit's convex envelope
    ``F**`` (:func:`anisonav.model.envelope.gap_table`): in a gap's cone between the leg
    directions ``u1`` and ``u2``, ``F** `` is the linear ``⟨g, d⟩`` with ``⟨g, u_i⟩ = F(u_i)`` (the
    cost of a switchback between the legs), so strong units with a negative eigenvalue, and
    mixed units whose strong part has one, become convex.  Units that admit gaining loops on
    their own keep ``F`` (and stay non-convex).
    """
    from ...model.envelope import gap_table

    out = np.zeros((len(field.names), UNIT_WIDTH))
    out[:, :6] = field.unit_coefficients()
    if np.isin(field.anisotropy, (ANISOTROPY_CODES[STRONG], ANISOTROPY_CODES[MIXED])).any():
        ptr, gaps, _ = gap_table(field)
        for u in range(len(field.names)):
            rows = gaps[ptr[u]:ptr[u + 1]]
            if len(rows) > MAX_GAPS:
                continue  # not expected (a strong unit has at most 3, a mixed one 2); it keeps F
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
    ptr, dcol, drow, frac = segment_table(offsets)
    tptr, tdcol, tdrow = [0], [], []
    for e in range(len(offsets)):
        for cdc, cdr in triangle_cells(offsets[e], offsets[(e + 1) % len(offsets)]):
            tdcol.append(cdc)
            tdrow.append(cdr)
        tptr.append(len(tdcol))
    i64 = np.int64
    return EikonalTables(
        offsets=offsets, seg_ptr=ptr, seg_dcol=dcol, seg_drow=drow, seg_frac=frac,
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
# The march, its cost model (the per-metre cost ``F`` of a ground displacement, its convex
# envelope ``F**`` per unit) and the edge minimisation are compiled: ``engine/eikonal/``.


def unit_cost(unit_co, u, dx, dy):
    """``F**(d)`` of unit ``u`` (its row of :func:`unit_coefficients`) and its gradient:
    ``(f, fx, fy)`` (linear in a gap of the convex envelope, else ``F``)."""
    return _engine.eikonal_unit_cost(unit_co, int(u), float(dx), float(dy))


#: Samples per edge of the tabulated minimisers (:func:`edge_minimisers`).
GUESS_SAMPLES = 129
#: Largest table of minimisers built (entries; beyond it, the cubic's guess alone).
GUESS_BUDGET = 1 << 21
#: Relative tolerance on ``f'`` of a strong unit's edge minimum (values change by ~1e-11); the
#: compiled march's (``engine/eikonal/march.hpp``), like the next one (``moves.hpp``).
UNIFORM_RTOL = 1e-5
#: The same for moves that mix cells (on the terrain bench map the field rises by 1.5e-5 on
#: average against 1e-9, ~100 times below the scheme's own error, for a quarter fewer evaluations).
MIXED_RTOL = 1e-3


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
    out = np.zeros(vertex.shape + (int(samples),))
    _engine.eikonal_edge_minimisers(unit_co, jacs, np.asarray(ell, dtype=float),
                                    np.asarray(offsets).astype(np.int64), vertex, weak,
                                    np.asarray(units, dtype=bool), out)
    return out


def straight_cost(unit_index, passable, unit_co, cell_co, per_cell, jac, ell, r0, c0, r1, c1,
                  relax_cells=False):
    """Reduced cost of the straight segment between two cell centres (+inf through impassable).

    The exact line integral of the per-cell cost: the segment is cut where it crosses cell
    boundaries and each piece costs its cell's ``F`` (``relax_cells``: a strong cell's ``F**``)
    of the whole displacement times its share.
    """
    return _engine.eikonal_straight_cost(unit_index, passable, unit_co,
                                         cell_co if per_cell else None, jac,
                                         np.asarray(ell, dtype=float), int(r0), int(c0), int(r1),
                                         int(c1), bool(relax_cells))


def interior_cells(unit_index, passable, radius):
    """1 where every cell within ``radius`` (Chebyshev) has the cell's own passable unit.

    Such cells take the kernel's fast path: moves through any stencil triangle stay in one
    unit, so no passability or mixing check is needed and costs come from per-unit tables.
    """
    out = np.zeros(unit_index.shape, dtype=np.uint8)
    _engine.eikonal_interior_cells(unit_index, passable, int(radius), out)
    return out


def clear_cells(unit_index, passable, radius):
    """1 where no cell within ``radius`` (Chebyshev, inside the raster) is impassable.

    Per-cell fields' stand-in for :func:`interior_cells`: every move from such a cell through
    any stencil triangle stays on passable cells, so the kernel skips its passability checks
    (a quarter of the lookups of an update on terrain fields).
    """
    out = np.ones(unit_index.shape, dtype=np.uint8)
    _engine.eikonal_clear_cells(unit_index, passable, int(radius), out)
    return out


#: Chebyshev radius of the one-unit neighbourhood a per-cell field's cell needs to take the
#: 16-neighbour polygon (:func:`half_polygon_cells`): the 16 polygon's reach, so none of its
#: moves mixes units (with 3, the 32 one's reach, the bench's terrain map took 17 % longer for
#: a mean error 8 % lower).
HALF_RADIUS = 2


def half_polygon_cells(unit_index, passable, interior, radius):
    """Mark with :data:`HALF` (in place) the cells of ``interior`` whose every cell within
    ``radius`` (Chebyshev, inside the raster) has the cell's own passable unit; returns how many.

    Per-cell (terrain) fields: such cells take the 16-neighbour polygon, the others (next to a
    unit boundary, where the 16 polygon's error concentrates) the 32 one.  Such cells are clear
    (no impassable cell within the radius, which must be at least the 16 polygon's reach, 2):
    the kernel checks no passability for any cell whose byte is not 0 (its tables of cells to
    check are the 32 polygon's).
    """
    return _engine.eikonal_half_polygon_cells(unit_index, passable, interior, int(radius))


def _uniform_slope(unit_co, u, jac, ell, b, e, t):
    """``dC/dt`` of the reduced move cost inside one unit at ``t`` (``p = b + t·e``)."""
    p = b + t * e
    d, g = -(jac @ p), -(jac @ e)
    _, fx, fy = unit_cost(unit_co, u, float(d[0]), float(d[1]))
    return fx * g[0] + fy * g[1] - float(ell @ g)


def weak_tables(field, tables, potential):
    """Per (row class, unit, offset) the reduced vertex cost, and per edge the weak closed form.

    ``vertex[c, u, k]``: reduced cost of the whole move by offset k inside unit u;
    ``weak[c, u, e] = (A, B, C, ⟨ℓ̃, a − b⟩, ⟨ℓ̃, b⟩, s0, s1)`` of the weak closed form (the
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
                           np.asarray(potential, dtype=float), tables.offsets, vertex, weak,
                           units, samples)


def solve(field, tables: EikonalTables, start, *, potential=(0.0, 0.0), reopen=False,
          radius=DEFAULT_SOURCE_RADIUS, goals=(), interior=None, vertex=None, weak=None,
          guess=None, width=0.0, ring=0, order=1):
    """Run the kernel from ``start`` (row, col): ``(dist, edge, t, popped, reopened)``.

    ``order`` 2: the second-order update (``engine/eikonal/order2.hpp``), else the first-order
    one.

    ``dist`` is the cost-to-go reduced by ``potential`` (``D − ⟨ℓ, X − X_start⟩``), +inf where
    unreachable; ``edge`` and ``t`` give each cell's upwind point (see :data:`NO_EDGE`,
    :data:`FROM_START`).
    """
    rows, cols = field.shape
    dist = np.full(rows * cols, np.inf)
    edge = np.full(rows * cols, NO_EDGE, dtype=np.int8)
    tpar = np.zeros(rows * cols, dtype=np.float32)
    t = tables
    if interior is None:
        interior = fast_cells(field, t)
    if vertex is None:
        vertex, weak = weak_tables(field, t, potential)
    if guess is None:
        guess = minimiser_table(field, t, vertex, weak, potential)
    goal_nodes = np.array([r * cols + c for r, c in goals], dtype=np.int64)
    popped, reopened = _engine.eikonal_march(
        field, t, interior, vertex, weak, guess, np.asarray(potential, dtype=float),
        bool(reopen), float(width), int(ring), int(start[0]) * cols + int(start[1]),
        float(radius), goal_nodes, dist, edge, tpar, int(order))
    shape = (rows, cols)
    return dist.reshape(shape), edge.reshape(shape), tpar.reshape(shape), int(popped), int(reopened)
