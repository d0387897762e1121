"""Coarse lower bounds: a consistent A* heuristic from a search on blocks of k × k cells.

Rates
-----
Every reduced arc cost ``w − ⟨ℓ, g⟩`` is at least ``|g| · r`` for ``r`` the least *reduced cost
per metre* ``F(u) − ⟨ℓ, u⟩`` over the stencil directions ``u`` of the cells the arc is costed
by.  Under the ``segment`` rule an arc's cost is the sum of its pieces in the cells it crosses,
so the piece inside a block ``B`` costs at least ``ρ_B × its length``, ``ρ_B`` the least rate of
the block's passable cells.  Under the ``origin`` rule, and with clamped gains (where the sum is
clipped at zero), an arc is costed as a whole: ``ρ_B`` is then taken over the block grown by the
stencil radius + 1, which holds every cell that costs an arc passing through ``B``.

The bound
---------
*Portals* are points on the lines between blocks, every ``p`` cells (block corners included);
``s`` is the ground length of ``p`` cells.  Values ``Φ`` on the portals, linearly interpolated
along the lines between them, give a function ``φ`` on every block boundary, extended into each
block ``B`` by

    h(v) = min( min_goal∈B ρ_B · |X_v − X_g|,  min_{y ∈ ∂B} φ(y) + ρ_B · |X_v − y| ).

``h`` is ``ρ_B``-Lipschitz inside every block; if moreover ``φ`` is ``ρ_B``-Lipschitz on ``∂B``
(and ``φ(y) ≤ ρ_B·|y − X_g|`` for goals in ``B``), then ``h = φ`` on block boundaries, ``h`` is
continuous, and along any fine arc ``h(u) − h(v)`` is at most the sum of ``ρ_B ×`` the arc's
length in each block it crosses, i.e. at most the arc's reduced cost: ``h`` is a *consistent*
A* heuristic with ``h(goal) = 0``, hence a lower bound of the cost-to-go, and A* with it closes
each cell once and is exact.  ``h(v) = +inf`` proves no goal can be reached from ``v``.

``Φ`` is a shortest distance (Dijkstra from the goals) in the portal graph whose arcs make it
so.  Between portals of one block: ``ρ_B · |P − Q|`` on the same side (linear interpolation
along one line keeps the slopes).  On different sides, for ``y`` on a segment ``[P, P']``
between neighbouring portals and ``y'`` on ``[Q, Q']``, ``φ(y') − φ(y)`` is a mix (weights
``a_i b_j``, summing to one) of the four differences ``Φ(Q_j) − Φ(P_i)``, each at most ``ρ_B``
times its arc length.  For any unit vector ``n``, ``|y' − y| ≥ n·(y' − y)``, and ``n·(y' − y)``
is the same mix of the four ``n·(Q_j − P_i)``: arc lengths ``≤ n·(Q_j − P_i)`` make
``φ(y') − φ(y) ≤ ρ_B |y − y'|`` on the pair of segments.  ``n`` is taken from the segments'
nearest points to each other (so every ``n·(Q_j − P_i)`` is at least their distance), and the
arc between ``P`` and ``Q`` is ``ρ_B`` times the least such value over the (up to four) pairs of
segments the two portals end; from a goal to the portals of its block ``ρ_B · dist(X_g, I_P)``, ``I_P``
the two segments ``P`` ends.

*Corners.*  Two segments that meet at a block corner ``C`` are 0 apart, which would let the
coarse path hop around every corner for nothing (a bound 1 − 2p/k of the true cost along
block lines).  There ``φ(y') − φ(y) = u·a + β·b`` exactly, with ``a = Φ(C) − Φ(P)``,
``b = Φ(Q) − Φ(C)``, ``y = C + u(P − C)``, ``y' = C + β(Q − C)``; it is at most
``ρ|y − y'|`` for all ``u, β ∈ [0, 1]`` (and so is its negative) whenever ``|a| ≤ ρ|P − C|``,
``|b| ≤ ρ|Q − C|`` and ``|a + b| ≤ ρ·L`` with

    L = min(|P − C| − |Q − C| cos θ,  |Q − C| − |P − C| cos θ)

(``θ`` the corner's angle; checked at the two vertices of that polygon of ``(a, b)``, along
rays ``(u, β)``, where ``|uV₁ + βV₂| − u|V₁|`` decreases to ``−|V₂| cos θ``).  The corner
pair's arcs are therefore ``|P − C|``, ``|Q − C|`` and ``L`` (``min(|P − C|, |Q − C|)`` for square
pixels); a sharper corner (``L < 0``) keeps 0.  What the segments give away is then about
``2s·ρ_B`` per block a path *cuts* between adjacent sides (``s`` the ground length of ``p``
cells), second-order between opposite sides, and nothing along a block line.

Geometry: distances are measured in ground metres through the raster's Jacobian (one for
projected rasters); geographic rasters (one Jacobian per row) use pixel distances times the
smallest singular value over all rows, which no ground length falls below.

Block metrics
-------------
Nothing above needs the plane a block measures lengths in to be the ground's: map the ground
by any invertible linear ``A_B`` in block ``B``, take ``ρ_B`` the least reduced cost per unit of
*mapped* length of its arcs' directions (``(w − ⟨ℓ, g⟩) / |A_B g|``), and build the block's
arcs, its sources' seeds and ``h`` inside it with lengths ``|A_B (y' − y)|``: every argument
is made block by block (linear interpolation along a side does not depend on the plane), so
``h`` stays consistent.  A block of cells of one weak unit (a field of projected pixels, no
per-cell coefficients) is measured in that unit's ellipse, ``A = M^{1/2}`` scaled to a least
stretch of 1, ``M`` its tensor: its rate then prices every direction at (nearly) what it costs,
not at the unit's cheapest direction; other blocks keep the ground's plane (class 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import _engine
from ..costs.arcs import ORIGIN, cell_coefficients
from ..refine.segments import coefficient_divisor

#: Rates are shrunk by this factor so that rounding never makes a bound exceed a true cost.
SAFETY = 1.0 - 1e-9
#: Maps with this many cells on a side or more get the smaller blocks (:func:`choose_block`).
LONG_SIDE = 3000


@dataclass(frozen=True, eq=False)
class CoarseGrid:
    """Blocks of ``k × k`` cells, their least reduced rates and the portals between them.

    Attributes
    ----------
    k, p : int
        Block size and portal spacing (in the middle of a side), in cells.
    along : (slots + 1,) float64
        Positions of the portals along a side (:func:`portal_positions`).
    shape : (int, int)
        Cells (rows, cols) of the grid (the field or window it was built on).
    rho : (block rows, block cols) float64
        Least reduced cost per metre of the cells that cost arcs inside each block (+inf: none).
    metric : (2, 2) float64
        Pixel (col, row) → ground metres used for distances.
    points : (N, 2) float64
        Ground position of every portal (see :func:`block_portals` for their numbering).
    delta : float
        Ground length of the portal spacing ``p``, metres (for reports).
    block_class : (block rows, block cols) int32, or (0, 0)
        The plane each block measures lengths in (module docstring, "Block metrics"): an
        index into ``transforms``, 0 the ground's; empty when every block is of class 0.
    transforms : (classes, 2, 2) float64
        Ground → plane map of each class (the identity first).
    """

    k: int
    p: int
    along: np.ndarray
    shape: tuple
    rho: np.ndarray
    metric: np.ndarray
    points: np.ndarray
    delta: float
    block_class: np.ndarray
    transforms: np.ndarray

    @property
    def blocks(self) -> tuple[int, int]:
        return self.rho.shape

    def portals(self) -> np.ndarray:
        """:func:`portal_table` of the grid (computed on each call; kernels keep their own)."""
        return portal_table(self.rho.shape[0], self.rho.shape[1], self.shape[0], self.shape[1],
                            self.k, self.along)

    @property
    def slots(self) -> int:
        """Portal intervals per block side."""
        return len(self.along) - 1


def choose_block(shape, radius: int) -> tuple[int, int]:
    """Block size ``k`` and portal spacing ``p`` for a grid: ``(16, 2)`` on maps of
    :data:`LONG_SIDE` cells a side or more, ``(32, 2)`` below, ``(16, 1)`` under 256; ``k``
    never below 2·radius+2.

    Larger blocks make the coarse search cheaper and the bound looser: block rates blur cheap
    roads to the block's width, and where a path turns from one road onto another the coarse
    path cuts the corner across the junction's blocks.  On short queries the blur dominates
    and k = 32 pays (the benchmark's road grid, corner to corner: 11.6 % of the 2,000² map
    closed against 12.3 % for k = 16); on long ones the corners add up, one per turn of the
    path, and k = 16 pays although its portal graph is twice as large (18.9 % against 22.6 %
    of the 4,000² grid, 9.8 % against 14.8 % of the 10,000² grid, in 0.78 of the time;
    bench/RESULTS.md).  The coarse graph has ≈ 2·cells/(k·p) portals.
    """
    rows, cols = shape
    side = max(rows, cols)
    if side < 256:
        k, p = 16, 1
    elif side < LONG_SIDE:
        k, p = 32, 2
    else:
        k, p = 16, 2
    return int(max(k, 2 * radius + 2)), int(p)


def cell_rates(field, tables, potential) -> np.ndarray | None:
    """Least reduced cost per metre of each unit, (U,) — or None for per-cell coefficient fields.

    ``F(u_k) − ⟨ℓ, u_k⟩`` minimised over the stencil directions (and row classes); with clamped
    gains ``F`` is first clipped at zero, as the arcs are.
    """
    if field.coefficients is not None:
        return None
    length = np.linalg.norm(tables.ground, axis=-1)  # (C, K)
    per_length = tables.cost / length[:, None, :]  # (C, U, K)
    if tables.clamp:
        per_length = np.maximum(per_length, 0.0)
    reduced = per_length - (tables.ground @ potential / length)[:, None, :]
    rates = reduced.min(axis=(0, 2))
    rates[~field.passable] = np.inf
    return rates


def _coefficient_rates(field, tables, potential) -> np.ndarray:
    """Per-cell least reduced rate of a per-cell coefficient field (+inf: impassable)."""
    out = np.empty(field.shape)
    _engine.astar_coefficient_rates(field.unit_index, field.passable, cell_coefficients(field),
                                    np.ascontiguousarray(tables.ground, dtype=float),
                                    np.ascontiguousarray(potential, dtype=float),
                                    bool(tables.clamp), out, field.coefficient_divisor,
                                    bool(tables.relax_cells))
    return out


def _block_count(shape, k: int) -> tuple[int, int]:
    return -(-shape[0] // k), -(-shape[1] // k)


def block_rates(field, tables, potential, k: int) -> np.ndarray:
    """``ρ_B`` of every block (see the module docstring), shrunk by :data:`SAFETY`."""
    radius = int(np.abs(tables.offsets).max())
    whole_arc = tables.rule == ORIGIN or tables.clamp
    grow = radius + 1 if whole_arc else 0
    rates = cell_rates(field, tables, potential)
    rho = np.empty(_block_count(field.shape, k))
    frictions = cell_coefficients(field) if rates is None else None
    if frictions is not None and frictions.shape[-1] == 1:  # no per-cell array of rates
        _engine.astar_friction_block_rates(
            field.unit_index, field.passable, frictions,
            coefficient_divisor(field), np.ascontiguousarray(tables.ground, dtype=float),
            np.ascontiguousarray(potential, dtype=float), bool(tables.clamp), int(k), int(grow),
            rho)
    elif rates is None:
        per_cell = _coefficient_rates(field, tables, potential)
        _engine.astar_block_min_cells(per_cell, int(k), int(grow), rho)
    else:
        _engine.astar_block_min_units(field.unit_index, np.ascontiguousarray(rates, dtype=float),
                                      int(k), int(grow), rho)
    # A negative rate can only come from rounding when the potential is exact (margin ≥ 0).
    return np.where(np.isfinite(rho), np.maximum(rho, 0.0) * SAFETY, np.inf)


def unit_plane(matrix) -> np.ndarray | None:
    """Ground → plane map of a weak unit's ellipse: ``M^{1/2}`` scaled to a least stretch of 1,
    so that the plane's length of a displacement ``d`` is ``√(dᵀ M d) / √λ_min(M)`` (None for
    a tensor that is not positive definite).

    Examples
    --------
    >>> unit_plane(np.diag([16.0, 9.0])).round(6).tolist()
    [[1.333333, 0.0], [0.0, 1.0]]
    """
    values, vectors = np.linalg.eigh(np.asarray(matrix, dtype=float))
    if not values.min() > 0.0:
        return None
    scale = np.sqrt(values / values.min())
    return (vectors * scale) @ vectors.T


def _plane_rate(tables, potential, unit, transform) -> float:
    """Least reduced cost per unit of mapped length of a unit's arcs (whole arcs in the unit)."""
    cost = tables.cost[:, unit, :]  # (C, K)
    if tables.clamp:
        cost = np.maximum(cost, 0.0)
    reduced = cost - tables.ground @ potential
    mapped = np.linalg.norm(tables.ground @ np.asarray(transform).T, axis=-1)
    return float(max((reduced / mapped).min(), 0.0))


def block_planes(field, tables, potential, k: int, rho: np.ndarray):
    """``(block_class, transforms, rho)``: the blocks whose (grown) cells hold one weak unit,
    measured in its ellipse (module docstring, "Block metrics"), with their rates in that
    plane; the other blocks keep class 0 and ``rho``.  No classes (an empty ``block_class``)
    for per-cell coefficient fields, geographic rasters and maps without such blocks."""
    none = (np.zeros((0, 0), dtype=np.int32), np.eye(2)[None], rho)
    weak = (field.anisotropy == 1) & field.passable & field.present
    if field.coefficients is not None or not field.uniform or not weak.any():
        return none
    radius = int(np.abs(tables.offsets).max())
    grow = radius + 1 if (tables.rule == ORIGIN or tables.clamp) else 0
    single = np.empty(rho.shape, dtype=np.int32)
    _engine.astar_block_single_units(field.unit_index,
                                     np.ascontiguousarray(field.passable, dtype=bool), int(k),
                                     int(grow), single)
    unit = np.maximum(single, 0)
    candidate = (single >= 0) & weak[unit]
    if not candidate.any():
        return none
    units = len(field.passable)
    transforms, klass, plane_rho = [np.eye(2)], np.zeros(units, dtype=np.int32), np.full(units, np.inf)
    for u in np.unique(unit[candidate]):
        transform = unit_plane(field.matrices[u])
        if transform is None:
            continue
        klass[u] = len(transforms)
        transforms.append(transform)
        plane_rho[u] = _plane_rate(tables, potential, u, transform) * SAFETY
    block_class = np.where(candidate, klass[unit], 0).astype(np.int32)
    if len(transforms) == 1:
        return none
    out = np.where(block_class > 0, plane_rho[unit], rho)
    return block_class, np.ascontiguousarray(transforms, dtype=float), out


def distance_metric(field) -> np.ndarray:
    """Pixel (col, row) → ground matrix for lower-bound distances (see the module docstring)."""
    if field.uniform:
        return np.array(field.jacobians[0], dtype=float)
    sigma = min(float(np.linalg.svd(j, compute_uv=False).min()) for j in field.jacobians)
    return np.eye(2) * sigma


# -- kernels on the portal graph ---------------------------------------------------------------

def build_grid(field, tables, potential, k: int | None = None, p: int | None = None) -> CoarseGrid:
    """The coarse grid of a field (or a window's field) for given arc tables and potential.

    Examples
    --------
    >>> from anisonav.model.legend import parse_legend
    >>> from anisonav.field import compile_field
    >>> from anisonav.search.costs.arcs import build_arc_tables
    >>> legend = parse_legend("units: [{value: 1, name: g, anisotropy: isotropic, eigenvalue: 4}]")
    >>> field = compile_field(np.ones((40, 40), int), legend)
    >>> grid = build_grid(field, build_arc_tables(field, 8), np.zeros(2), k=16)
    >>> grid.blocks, float(grid.rho[0, 0].round(6))
    ((3, 3), 2.0)
    """
    radius = int(np.abs(tables.offsets).max())
    if k is None:
        k, chosen = choose_block(field.shape, radius)
        p = int(p or chosen)
    k = int(k)
    p = int(p or max(k // 16, 1))
    if k <= radius:
        raise ValueError(f"block size {k} must exceed the stencil radius {radius}")
    metric = distance_metric(field)
    block_class, transforms, rho = block_planes(field, tables, potential, k,
                                                block_rates(field, tables, potential, k))
    delta = float(np.linalg.svd(metric, compute_uv=False).max()) * p
    along = portal_positions(k, p)
    points = portal_points(field.shape[0], field.shape[1], k, along)
    _engine.astar_to_ground(points, np.ascontiguousarray(metric))
    return CoarseGrid(k=k, p=p, along=along, shape=tuple(field.shape), rho=rho, metric=metric,
                      points=np.ascontiguousarray(points), delta=delta,
                      block_class=block_class, transforms=transforms)


# -- the portal graph ---------------------------------------------------------------------------
# Along every side of a block the portals sit at ``along[t]`` (t = 0 .. slots; 0 and k are the
# corners; see :func:`portal_positions`).  They are numbered on the vertical lines x = J·k (J = 1 .. nbc−1),
# index ``bi·slots + t`` down the line (clipped to the raster), then on the horizontal lines
# y = I·k (I = 1 .. nbr−1), index ``bj·slots + t`` along it, except the corners already numbered
# on a vertical line.

def portal_positions(k: int, p: int) -> np.ndarray:
    """Positions of the portals along a block side, in cells: every ``p`` (the last may be
    closer when ``p`` does not divide ``k``).

    Examples
    --------
    >>> portal_positions(16, 4).tolist()
    [0.0, 4.0, 8.0, 12.0, 16.0]
    """
    return np.unique(np.append(np.arange(0.0, k, p), float(k)))


def counts(rows, cols, k, along):
    """``(nbr, nbc, ny, nx, n_vertical)``: blocks down and across, portal slots along a vertical
    and a horizontal line, and the portals numbered on vertical lines."""
    nbr, nbc = -(-rows // k), -(-cols // k)
    slots = len(along) - 1
    ny, nx = nbr * slots, nbc * slots
    return nbr, nbc, ny, nx, max(nbc - 1, 0) * (ny + 1)


def _along(along) -> np.ndarray:
    return np.ascontiguousarray(along, dtype=np.float64)


def portal_points(rows, cols, k, along):
    """Pixel (x = col, y = row) positions of all portals, (N, 2); unused ids are NaN."""
    nbr, nbc, ny, nx, n_vertical = counts(rows, cols, k, along)
    out = np.full((n_vertical + max(nbr - 1, 0) * (nx + 1), 2), np.nan)
    _engine.astar_portal_points(int(rows), int(cols), int(k), _along(along), out)
    return out


def portal_table(nbr, nbc, rows, cols, k, along):
    """:func:`block_portals` of every block, (block rows, block cols, 4·(slots + 1)) int32."""
    out = np.empty((int(nbr), int(nbc), 4 * len(along)), dtype=np.int32)
    _engine.astar_portal_table(int(rows), int(cols), int(k), _along(along), out)
    return out


def block_portals(bi, bj, rows, cols, k, along, out):
    """Fill ``out`` (int64, length 4·(slots + 1)) with the portals on block (bi, bj)'s sides:
    entry ``4·t + side`` (sides left, right, top, bottom); -1 where the side is the raster's
    edge.  Corners appear on two sides (harmless: the searches take minima)."""
    _engine.astar_block_portals(int(bi), int(bj), int(rows), int(cols), int(k), _along(along),
                                out)
    return out


def portal_blocks(q, rows, cols, k, along):
    """``(bi0, bi1, bj0, bj1)``: the ranges of blocks portal q lies on (2 on a side, 4 at a corner)."""
    return _engine.astar_portal_blocks(int(q), int(rows), int(cols), int(k), _along(along))


def portal_entries(q, bi, bj, rows, cols, k, along):
    """The entries (``4·t + side``) of portal q on block (bi, bj), one of the blocks it lies on:
    its side's, and at a block corner the other side's (-1 where there is none), found from
    the numbering instead of a scan of the block."""
    return _engine.astar_portal_entries(int(q), int(bi), int(bj), int(rows), int(cols), int(k),
                                        _along(along))


def arc_length_tables(rows, cols, k, along, metric):
    """Lengths (metres) of the portal-graph arcs of a block between its E = 4·(slots + 1) entries
    ``4·t + side``, for full blocks and the partial ones of the last block row and column,
    (4, E, E): index ``2·(last partial row) + (last partial column)``.

    Same side: the distance between the two portals.  Different sides: the least, over the
    pairs of segments (between neighbouring portals) the two portals end, of the least
    distance between the segments — or, for the two segments meeting at a block corner, the
    corner rule of the module docstring — so that values interpolated linearly between
    portals stay ``ρ``-Lipschitz across the block.
    """
    n = 4 * len(along)
    out = np.empty((4, n, n))
    _engine.astar_arc_length_tables(int(rows), int(cols), int(k), _along(along),
                                    np.ascontiguousarray(metric, dtype=float), out)
    return out


def portal_ring(rho, lengths, k, metric):
    """``(width, ring)`` of a bucket queue for the portal graph, or ``(0, 0)`` for a heap.

    Every arc of a block costs ``ρ_B`` times a table entry, so none positive costs less than the
    least positive rate times the least positive entry: buckets narrower than that (shrunk by
    1e-9 against rounding) hold only final portals, Dinitz's condition.  Zero arcs (between
    portals the clipping of a partial block puts at one point, or a corner too sharp for the
    corner rule) stay within a bucket and are followed as a label-correcting search would.
    The ring spans the dearest arc and the farthest seed (a source to its block's sides).
    """
    return _engine.astar_portal_ring(rho, lengths, int(k), np.ascontiguousarray(metric))


def _planes(block_class, transforms):
    """The engine's block classes and transforms (none given: every block in the ground's)."""
    if block_class is None or np.size(block_class) == 0:
        return np.zeros((0, 0), dtype=np.int32), np.eye(2)[None]
    return (np.ascontiguousarray(block_class, dtype=np.int32),
            np.ascontiguousarray(transforms, dtype=float))


def portal_distances(rho, points, metric, delta, k, along, rows, cols, source_rows, source_cols,
                     buckets=True, block_class=None, transforms=None):
    """``Φ``: distances in the portal graph from the source cells to every portal (+inf: none).

    Dijkstra on Dinitz's bucket queue (:func:`portal_ring`; ``buckets=False`` or rates of 0:
    on a binary heap): the same values, bit for bit (tested), the buckets costing no
    logarithm per queue operation over the millions of portals of a large map.  ``delta``
    (the portal spacing's ground length) is not used.  ``block_class``, ``transforms``: the
    grid's block planes (none: every block in the ground's).
    """
    phi = np.full(points.shape[0], np.inf)
    _engine.astar_portal_distances(rho, points, np.ascontiguousarray(metric), int(k),
                                   _along(along), int(rows), int(cols),
                                   np.ascontiguousarray(source_rows, dtype=np.int64),
                                   np.ascontiguousarray(source_cols, dtype=np.int64),
                                   bool(buckets), phi, *_planes(block_class, transforms))
    return phi


def side_tables(rho, points, k, along, rows, cols, phi, block_class=None, transforms=None,
                metric=None):
    """What :func:`cell_bound` reads of each block side, gathered once per bound.

    Returns ``geom`` (block rows, block cols, 4, 6): the side's first portal (x, y), its unit
    direction (x, y), its length and its least ``Φ`` (+inf, length 0: no side there, the
    raster's edge); ``pos`` and ``val`` (block rows, block cols, 4, slots + 1): where each
    portal lies along its side and its ``Φ``.  Sides left, right, top, bottom.  A cell's
    bound then reads a few contiguous rows instead of portals scattered over the grid.
    With block planes (``block_class``, ``transforms`` and the grid's pixel → ground
    ``metric``), everything is in each block's plane and ``geom[..., 0, 6:10]`` holds the
    block's pixel → plane map.
    """
    nbr, nbc = rho.shape
    slots = len(along) - 1
    block_class, transforms = _planes(block_class, transforms)
    geom = np.zeros((nbr, nbc, 4, 6 if block_class.size == 0 else 10))
    pos = np.zeros((nbr, nbc, 4, slots + 1))
    val = np.full((nbr, nbc, 4, slots + 1), np.inf)
    metric = np.eye(2) if metric is None else np.ascontiguousarray(metric, dtype=float)
    _engine.astar_side_tables(points, int(k), _along(along), int(rows), int(cols), phi, geom,
                              pos, val, block_class, transforms, metric)
    return geom, pos, val


def cell_bound(rho, metric, k, geom, pos, val, source_rows, source_cols, row, col):
    """``h`` of cell (row, col) (module docstring) from the :func:`side_tables` of a bound.

    Sides in order of their least ``Φ``; a side is skipped when that plus the rate times the
    distance to its line cannot beat the best bound so far.  Along a side, segments outwards
    from the one nearest the foot of the perpendicular: the best value comes first, and each
    direction stops once the gap to the next segment alone, priced from the side's least
    ``Φ``, cannot beat it (gaps only grow outwards).
    """
    return _engine.astar_cell_bound((rho, metric, int(k), geom, pos, val, source_rows,
                                     source_cols), int(row), int(col))


def field_bound(rho, metric, k, geom, pos, val, source_rows, source_cols, rows, cols):
    """``h`` of every cell, (rows, cols) — for tests and small maps."""
    out = np.empty((int(rows), int(cols)))
    _engine.astar_field_bound((rho, metric, int(k), geom, pos, val, source_rows, source_cols),
                              out)
    return out


def block_through(rho, k, along, rows, cols, phi_a, phi_b):
    """Per block: a lower bound on ``h_a(x) + h_b(x)`` over its cells x (the corridor test).

    ``min_P (Φ_a(P) + Φ_b(P))`` over the block's portals: ``h_a(x) + h_b(x) ≥ φ_a(y) + ρ_B|y − y'| +
    φ_b(y') ≥ φ_a(y) + φ_b(y)`` (``φ_b`` is ``ρ_B``-Lipschitz on ``∂B``), and the sum of two
    functions linear between portals is least at a portal.  Blocks holding a source of either
    bound must not be judged by it.
    """
    out = np.empty(rho.shape)
    _engine.astar_block_through(rho, int(k), _along(along), int(rows), int(cols), phi_a, phi_b,
                                out)
    return out


@dataclass(frozen=True, eq=False)
class CoarseBound:
    """Coarse distances ``Φ`` from a set of source cells, and the per-cell bound ``h`` they give.

    Examples
    --------
    >>> from anisonav.model.legend import parse_legend
    >>> from anisonav.field import compile_field
    >>> from anisonav.search.costs.arcs import build_arc_tables
    >>> legend = parse_legend("units: [{value: 1, name: g, anisotropy: isotropic, eigenvalue: 4}]")
    >>> field = compile_field(np.ones((40, 40), int), legend)
    >>> grid = build_grid(field, build_arc_tables(field, 8), np.zeros(2), k=16)
    >>> bound = coarse_bound(grid, [(0, 0)])
    >>> 0.9 * 2.0 * 39 < bound.at(0, 39) <= 2.0 * 39
    True
    """

    grid: CoarseGrid
    sources: np.ndarray  # (S, 2) int64 rows, cols
    phi: np.ndarray
    geom: np.ndarray  # side_tables
    pos: np.ndarray
    val: np.ndarray

    def args(self) -> tuple:
        """The arguments :func:`cell_bound` takes before ``row, col`` (the engine's bound)."""
        g = self.grid
        return (g.rho, g.metric, int(g.k), self.geom, self.pos, self.val, self.source_rows,
                self.source_cols)

    @property
    def source_rows(self) -> np.ndarray:
        return np.ascontiguousarray(self.sources[:, 0])

    @property
    def source_cols(self) -> np.ndarray:
        return np.ascontiguousarray(self.sources[:, 1])

    def at(self, row: int, col: int) -> float:
        return float(_engine.astar_cell_bound(self.args(), int(row), int(col)))

    def field(self) -> np.ndarray:
        """``h`` of every cell of the grid (small maps: one bound per cell)."""
        out = np.empty(self.grid.shape)
        _engine.astar_field_bound(self.args(), out)
        return out

    def through(self, other: "CoarseBound") -> np.ndarray:
        """Per block, a lower bound of ``h_self + h_other`` over its cells (see :func:`block_through`)."""
        g = self.grid
        return block_through(g.rho, g.k, g.along, g.shape[0], g.shape[1], self.phi, other.phi)


def coarse_bound(grid: CoarseGrid, sources) -> CoarseBound:
    """Run the coarse search from ``sources`` (grid-local (row, col) cells)."""
    src = np.asarray(sources, dtype=np.int64).reshape(-1, 2)
    phi = portal_distances(grid.rho, grid.points, grid.metric, grid.delta, grid.k, grid.along,
                           grid.shape[0], grid.shape[1], src[:, 0].copy(), src[:, 1].copy(),
                           block_class=grid.block_class, transforms=grid.transforms)
    geom, pos, val = side_tables(grid.rho, grid.points, grid.k, grid.along, grid.shape[0],
                                 grid.shape[1], phi, grid.block_class, grid.transforms,
                                 grid.metric)
    return CoarseBound(grid=grid, sources=src, phi=phi, geom=geom, pos=pos, val=val)


def band_minimum(bound: CoarseBound, width: int, edges) -> float:
    """Least ``h`` over the cells within ``width`` of the grid's open edges.

    ``edges``: ``(top, bottom, left, right)`` flags, True where the world goes on beyond the
    grid (a window inside a larger raster).  +inf when no edge is open.
    """
    top, bottom, left, right = (bool(e) for e in edges)
    rows, cols = bound.grid.shape
    return float(_engine.astar_band_minimum(bound.args(), int(rows), int(cols), int(width), top,
                                            bottom, left, right))
