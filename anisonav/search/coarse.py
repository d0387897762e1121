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
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._jit import njit
from .arcs import ORIGIN, cell_cost_per_length
from .dijkstra import _sift_down, _sift_up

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
    """

    k: int
    p: int
    along: np.ndarray
    shape: tuple
    rho: np.ndarray
    metric: np.ndarray
    points: np.ndarray
    delta: float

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


@njit(cache=True, nogil=True)
def _coefficient_rates(unit_index, passable, coefficients, row_class, ground, potential, clamp):
    """Per-cell least reduced rate of a per-cell coefficient field (+inf: impassable)."""
    rows, cols = unit_index.shape
    out = np.full((rows, cols), np.inf)
    n_class, n_offsets = ground.shape[0], ground.shape[1]
    for row in range(rows):
        for col in range(cols):
            if not passable[unit_index[row, col]]:
                continue
            best = np.inf
            for c in range(n_class):
                for k in range(n_offsets):
                    gx, gy = ground[c, k, 0], ground[c, k, 1]
                    length = np.sqrt(gx * gx + gy * gy)
                    f = cell_cost_per_length(coefficients, row, col, gx / length, gy / length)
                    if clamp and f < 0.0:
                        f = 0.0
                    f -= (potential[0] * gx + potential[1] * gy) / length
                    if f < best:
                        best = f
            out[row, col] = best
    return out


@njit(cache=True, nogil=True)
def _block_min_units(unit_index, rates, k, grow):
    """Least unit rate over each block grown by ``grow`` cells on every side."""
    rows, cols = unit_index.shape
    nbr, nbc = -(-rows // k), -(-cols // k)
    out = np.full((nbr, nbc), np.inf)
    for bi in range(nbr):
        r0, r1 = max(bi * k - grow, 0), min((bi + 1) * k + grow, rows)
        for bj in range(nbc):
            c0, c1 = max(bj * k - grow, 0), min((bj + 1) * k + grow, cols)
            best = np.inf
            for r in range(r0, r1):
                for c in range(c0, c1):
                    v = rates[unit_index[r, c]]
                    if v < best:
                        best = v
            out[bi, bj] = best
    return out


@njit(cache=True, nogil=True)
def _block_min_cells(values, k, grow):
    rows, cols = values.shape
    nbr, nbc = -(-rows // k), -(-cols // k)
    out = np.full((nbr, nbc), np.inf)
    for bi in range(nbr):
        r0, r1 = max(bi * k - grow, 0), min((bi + 1) * k + grow, rows)
        for bj in range(nbc):
            c0, c1 = max(bj * k - grow, 0), min((bj + 1) * k + grow, cols)
            out[bi, bj] = values[r0:r1, c0:c1].min() if r1 > r0 and c1 > c0 else np.inf
    return out


def block_rates(field, tables, potential, k: int) -> np.ndarray:
    """``ρ_B`` of every block (see the module docstring), shrunk by :data:`SAFETY`."""
    radius = int(np.abs(tables.offsets).max())
    whole_arc = tables.rule == ORIGIN or tables.clamp
    grow = radius + 1 if whole_arc else 0
    rates = cell_rates(field, tables, potential)
    if rates is None:
        per_cell = _coefficient_rates(field.unit_index, field.passable, field.coefficients,
                                      field.row_class, tables.ground, np.asarray(potential, float),
                                      bool(tables.clamp))
        rho = _block_min_cells(per_cell, k, grow)
    else:
        rho = _block_min_units(field.unit_index, rates, k, grow)
    # A negative rate can only come from rounding when the potential is exact (margin ≥ 0).
    return np.where(np.isfinite(rho), np.maximum(rho, 0.0) * SAFETY, np.inf)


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
    >>> from anisonav.search.arcs import build_arc_tables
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
    rho = block_rates(field, tables, potential, k)
    delta = float(np.linalg.svd(metric, compute_uv=False).max()) * p
    along = portal_positions(k, p)
    points = _to_ground(portal_points(field.shape[0], field.shape[1], k, along), metric)
    return CoarseGrid(k=k, p=p, along=along, shape=tuple(field.shape), rho=rho, metric=metric,
                      points=np.ascontiguousarray(points), delta=delta)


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


@njit(cache=True, nogil=True, inline="always")
def _counts(rows, cols, k, along):
    nbr, nbc = -(-rows // k), -(-cols // k)
    slots = along.shape[0] - 1
    ny, nx = nbr * slots, nbc * slots
    return nbr, nbc, ny, nx, max(nbc - 1, 0) * (ny + 1)


@njit(cache=True, nogil=True, inline="always")
def _vertical_id(line, t, ny):
    return (line - 1) * (ny + 1) + t


@njit(cache=True, nogil=True, inline="always")
def _horizontal_id(line, t, rows, cols, k, along):
    nbr, nbc, ny, nx, n_vertical = _counts(rows, cols, k, along)
    slots = along.shape[0] - 1
    if t % slots == 0 and 1 <= t // slots <= nbc - 1:
        return _vertical_id(t // slots, line * slots, ny)
    return n_vertical + (line - 1) * (nx + 1) + t


@njit(cache=True, nogil=True, inline="always")
def _position(t, k, along, limit):
    slots = along.shape[0] - 1
    return min((t // slots) * k + along[t % slots], float(limit))


@njit(cache=True, nogil=True)
def portal_points(rows, cols, k, along):
    """Pixel (x = col, y = row) positions of all portals, (N, 2); unused ids are NaN."""
    nbr, nbc, ny, nx, n_vertical = _counts(rows, cols, k, along)
    n = n_vertical + max(nbr - 1, 0) * (nx + 1)
    out = np.full((n, 2), np.nan)
    for line in range(1, nbc):
        for t in range(ny + 1):
            q = _vertical_id(line, t, ny)
            out[q, 0] = line * k
            out[q, 1] = _position(t, k, along, rows)
    for line in range(1, nbr):
        for t in range(nx + 1):
            q = _horizontal_id(line, t, rows, cols, k, along)
            out[q, 0] = _position(t, k, along, cols)
            out[q, 1] = line * k
    return out


@njit(cache=True, nogil=True)
def block_portals(bi, bj, rows, cols, k, along, out):
    """Fill ``out`` (length 4·(slots + 1)) with the portals on block (bi, bj)'s sides: entry
    ``4·t + side`` (sides left, right, top, bottom); -1 where the side is the raster's edge.

    Corners appear on two sides (harmless: the searches take minima).
    """
    nbr, nbc, ny, nx, n_vertical = _counts(rows, cols, k, along)
    slots = along.shape[0] - 1
    i = 0
    for t in range(slots + 1):
        ty = bi * slots + t
        tx = bj * slots + t
        out[i] = _vertical_id(bj, ty, ny) if bj >= 1 else -1
        out[i + 1] = _vertical_id(bj + 1, ty, ny) if bj + 1 <= nbc - 1 else -1
        out[i + 2] = _horizontal_id(bi, tx, rows, cols, k, along) if bi >= 1 else -1
        out[i + 3] = _horizontal_id(bi + 1, tx, rows, cols, k, along) if bi + 1 <= nbr - 1 else -1
        i += 4
    return out


@njit(cache=True, nogil=True)
def _to_ground(points, metric):
    """``points @ metric.T`` in place (the portals of a 10,000² map take 50 MB)."""
    for q in range(points.shape[0]):
        x, y = points[q, 0], points[q, 1]
        points[q, 0] = metric[0, 0] * x + metric[0, 1] * y
        points[q, 1] = metric[1, 0] * x + metric[1, 1] * y
    return points


@njit(cache=True, nogil=True)
def portal_table(nbr, nbc, rows, cols, k, along):
    """:func:`block_portals` of every block, (block rows, block cols, 4·(slots + 1)) int32."""
    out = np.empty((nbr, nbc, 4 * along.shape[0]), dtype=np.int32)
    for bi in range(nbr):
        for bj in range(nbc):
            block_portals(bi, bj, rows, cols, k, along, out[bi, bj])
    return out


@njit(cache=True, nogil=True, inline="always")
def _portal_blocks(q, rows, cols, k, along):
    """``(bi0, bi1, bj0, bj1)``: the ranges of blocks portal q lies on (2 on a side, 4 at a corner)."""
    nbr, nbc, ny, nx, n_vertical = _counts(rows, cols, k, along)
    slots = along.shape[0] - 1
    if q < n_vertical:
        line, t = q // (ny + 1) + 1, q % (ny + 1)
        bi = min(t // slots, nbr - 1)
        bi0 = bi - 1 if t % slots == 0 and bi >= 1 and t // slots <= nbr - 1 else bi
        return bi0, bi, line - 1, line
    r = q - n_vertical
    line, t = r // (nx + 1) + 1, r % (nx + 1)
    bj = min(t // slots, nbc - 1)
    bj0 = bj - 1 if t % slots == 0 and bj >= 1 and t // slots <= nbc - 1 else bj
    return line - 1, line, bj0, bj


@njit(cache=True, nogil=True, inline="always")
def _portal_entries(q, bi, bj, rows, cols, k, along):
    """The entries (``4·t + side``, :func:`block_portals`) of portal q on block (bi, bj), one of
    the blocks it lies on (:func:`_portal_blocks`): its side's, and at a block corner the other
    side's (-1 where there is none), found from the numbering instead of a scan of the block.

    A vertical line's portal lies on the right side of the block to its left and the left side
    of the block to its right; at a corner also on their top or bottom side, unless that is the
    raster's edge.  A horizontal line's portal lies on the bottom and top sides; the only
    corners numbered on horizontal lines are on the raster's left and right edges, whose sides
    hold no portal.
    """
    nbr, nbc, ny, nx, n_vertical = _counts(rows, cols, k, along)
    slots = along.shape[0] - 1
    if q < n_vertical:
        line, t = q // (ny + 1) + 1, q % (ny + 1) - bi * slots
        left = bj == line - 1  # the line is the block's right side
        first = 4 * t + (1 if left else 0)
        corner = slots if left else 0  # the corner's position on the top and bottom sides
        if t == 0 and bi >= 1:
            return first, 4 * corner + 2
        if t == slots and bi + 1 <= nbr - 1:
            return first, 4 * corner + 3
        return first, -1
    line, t = (q - n_vertical) // (nx + 1) + 1, (q - n_vertical) % (nx + 1) - bj * slots
    return 4 * t + (3 if bi == line - 1 else 2), -1


@njit(cache=True, nogil=True, inline="always")
def cell_point(metric, row, col):
    """Ground position of a cell centre under ``metric``."""
    x, y = col + 0.5, row + 0.5
    return metric[0, 0] * x + metric[0, 1] * y, metric[1, 0] * x + metric[1, 1] * y


@njit(cache=True, nogil=True, inline="always")
def _push(key, node, pos, size, d, q):
    if pos[q] == -1:
        _sift_up(key, node, pos, size, d, q)
        return size + 1
    _sift_up(key, node, pos, pos[q], d, q)
    return size


@njit(cache=True, nogil=True, inline="always")
def _point_segment(px, py, ax, ay, bx, by):
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    t = ((px - ax) * dx + (py - ay) * dy) / den if den > 0.0 else 0.0
    t = min(max(t, 0.0), 1.0)
    ex, ey = ax + t * dx - px, ay + t * dy - py
    return np.sqrt(ex * ex + ey * ey)


@njit(cache=True, nogil=True, inline="always")
def _nearest_on_segment(px, py, ax, ay, bx, by):
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    t = ((px - ax) * dx + (py - ay) * dy) / den if den > 0.0 else 0.0
    t = min(max(t, 0.0), 1.0)
    return ax + t * dx, ay + t * dy


@njit(cache=True, nogil=True, inline="always")
def _separating_direction(g, a1, b1, a2, b2):
    """Unit vector from the nearest point of segment [g[a1], g[b1]] to the nearest point of
    [g[a2], g[b2]] (segments of different sides meet at most at an end point), and their
    distance (0: touching; the direction is then meaningless)."""
    best, nx, ny = np.inf, 0.0, 0.0
    for which in range(4):
        if which < 2:
            px, py = (g[a1, 0], g[a1, 1]) if which == 0 else (g[b1, 0], g[b1, 1])
            qx, qy = _nearest_on_segment(px, py, g[a2, 0], g[a2, 1], g[b2, 0], g[b2, 1])
        else:
            qx, qy = (g[a2, 0], g[a2, 1]) if which == 2 else (g[b2, 0], g[b2, 1])
            px, py = _nearest_on_segment(qx, qy, g[a1, 0], g[a1, 1], g[b1, 0], g[b1, 1])
        d = np.sqrt((qx - px) ** 2 + (qy - py) ** 2)
        if d < best:
            best = d
            if d > 0.0:
                nx, ny = (qx - px) / d, (qy - py) / d
    return nx, ny, best


@njit(cache=True, nogil=True, inline="always")
def _corner_of(side, t, slots):
    """The block corner entry ``4·t + side`` lies on (0 top-left, 1 top-right, 2 bottom-left,
    3 bottom-right), or -1 when it is no corner."""
    if t != 0 and t != slots:
        return -1
    end = int(t == slots)
    if side == 0:
        return 2 * end
    if side == 1:
        return 1 + 2 * end
    if side == 2:
        return end
    return 2 + end


@njit(cache=True, nogil=True, inline="always")
def _pair_bound(g, e1, t1, s1, n1, e2, t2, s2, n2, slots):
    """Largest arc length between entries e1 and e2 (sides s1 ≠ s2) that keeps ``φ``
    ``ρ``-Lipschitz on the segment pair [t1, n1] × [t2, n2] (module docstring, *corners*)."""
    a1, b1 = 4 * min(t1, n1) + s1, 4 * max(t1, n1) + s1
    a2, b2 = 4 * min(t2, n2) + s2, 4 * max(t2, n2) + s2
    c1 = _corner_of(s1, n1, slots) if _corner_of(s1, n1, slots) >= 0 else _corner_of(s1, t1, slots)
    c2 = _corner_of(s2, n2, slots) if _corner_of(s2, n2, slots) >= 0 else _corner_of(s2, t2, slots)
    if c1 < 0 or c1 != c2:
        # |y' − y| ≥ n·(y' − y) for the unit n separating the segments: an affine function of
        # the interpolation weights, which the mix of n·(Q∘ − P∘) equals.
        nx, ny, d = _separating_direction(g, a1, b1, a2, b2)
        if not d > 0.0:
            return 0.0
        return max(nx * (g[e2, 0] - g[e1, 0]) + ny * (g[e2, 1] - g[e1, 1]), 0.0)
    # The two segments share the corner C: each one's other end is P (side s1) and Q (s2).
    corner1 = n1 if _corner_of(s1, n1, slots) == c1 else t1
    corner2 = n2 if _corner_of(s2, n2, slots) == c2 else t2
    cx, cy = g[4 * corner1 + s1, 0], g[4 * corner1 + s1, 1]
    other1 = t1 + n1 - corner1
    other2 = t2 + n2 - corner2
    px, py = g[4 * other1 + s1, 0] - cx, g[4 * other1 + s1, 1] - cy
    qx, qy = g[4 * other2 + s2, 0] - cx, g[4 * other2 + s2, 1] - cy
    lp, lq = np.sqrt(px * px + py * py), np.sqrt(qx * qx + qy * qy)
    if lp == 0.0 or lq == 0.0:
        return 0.0
    cos = (px * qx + py * qy) / (lp * lq)
    through = min(lp - lq * cos, lq - lp * cos)  # P to Q: the corner analysis
    if through < 0.0:
        return 0.0  # too sharp a corner for it: the plain segment distance (0)
    at_corner1, at_corner2 = t1 == corner1, t2 == corner2
    if at_corner1 and at_corner2:
        return 0.0
    if at_corner2:
        return lp
    if at_corner1:
        return lq
    return through


@njit(cache=True, nogil=True)
def block_arc_lengths(height, width, along, metric):
    """Lengths (metres) of the portal-graph arcs of a block, (E, E) for its E = 4·(slots + 1)
    entries ``4·t + side`` (sides left, right, top, bottom; ``t`` along the side).

    Same side: the distance between the two portals.  Different sides: the least, over the
    pairs of segments (between neighbouring portals) the two portals end, of the least
    distance between the segments — or, for the two segments meeting at a block corner, the
    corner rule of the module docstring — so that values interpolated linearly between
    portals stay ``ρ``-Lipschitz across the block.
    """
    slots = along.shape[0] - 1
    n = 4 * (slots + 1)
    g = np.empty((n, 2))
    for t in range(slots + 1):
        along_y, along_x = min(along[t], float(height)), min(along[t], float(width))
        for side in range(4):
            x = 0.0 if side == 0 else float(width) if side == 1 else along_x
            y = along_y if side < 2 else 0.0 if side == 2 else float(height)
            g[4 * t + side, 0] = metric[0, 0] * x + metric[0, 1] * y
            g[4 * t + side, 1] = metric[1, 0] * x + metric[1, 1] * y
    out = np.empty((n, n))
    for e1 in range(n):
        t1, s1 = e1 // 4, e1 % 4
        for e2 in range(n):
            t2, s2 = e2 // 4, e2 % 4
            if s1 == s2:
                out[e1, e2] = np.sqrt((g[e1, 0] - g[e2, 0]) ** 2 + (g[e1, 1] - g[e2, 1]) ** 2)
                continue
            best = np.inf
            for n1 in (t1 - 1, t1 + 1):
                if n1 < 0 or n1 > slots:
                    continue
                for n2 in (t2 - 1, t2 + 1):
                    if n2 < 0 or n2 > slots:
                        continue
                    best = min(best, _pair_bound(g, e1, t1, s1, n1, e2, t2, s2, n2, slots))
            out[e1, e2] = best
    return out


@njit(cache=True, nogil=True)
def arc_length_tables(rows, cols, k, along, metric):
    """:func:`block_arc_lengths` for full blocks and the partial ones of the last block row and
    column, (4, E, E): index ``2·(last partial row) + (last partial column)``."""
    h_last = rows - (-(-rows // k) - 1) * k
    w_last = cols - (-(-cols // k) - 1) * k
    n = 4 * along.shape[0]
    out = np.empty((4, n, n))
    out[0] = block_arc_lengths(k, k, along, metric)
    out[1] = block_arc_lengths(k, w_last, along, metric)
    out[2] = block_arc_lengths(h_last, k, along, metric)
    out[3] = block_arc_lengths(h_last, w_last, along, metric)
    return out


#: The portal graph's Dijkstra runs on a ring of at most this many buckets, else on a heap.
MAX_PORTAL_RING = 1 << 22


@njit(cache=True, nogil=True)
def portal_ring(rho, lengths, k, metric):
    """``(width, ring)`` of a bucket queue for the portal graph, or ``(0, 0)`` for a heap.

    Every arc of a block costs ``ρ_B`` times a table entry, so none positive costs less than the
    least positive rate times the least positive entry: buckets narrower than that (shrunk by
    1e-9 against rounding) hold only final portals, Dinitz's condition.  Zero arcs (between
    portals the clipping of a partial block puts at one point, or a corner too sharp for the
    corner rule) stay within a bucket and are followed as a label-correcting search would.
    The ring spans the dearest arc and the farthest seed (a source to its block's sides).
    """
    low, high = np.inf, 0.0
    for bi in range(rho.shape[0]):
        for bj in range(rho.shape[1]):
            r = rho[bi, bj]
            if r < np.inf:
                low, high = min(low, r), max(high, r)
    shortest, longest = np.inf, 0.0
    for t in range(lengths.shape[0]):
        for a in range(lengths.shape[1]):
            for b in range(lengths.shape[2]):
                x = lengths[t, a, b]
                if x > 0.0:
                    shortest, longest = min(shortest, x), max(longest, x)
    if not (low > 0.0 and low < np.inf and shortest < np.inf):
        return 0.0, 0
    diagonal = np.sqrt((metric[0, 0] + metric[0, 1]) ** 2 + (metric[1, 0] + metric[1, 1]) ** 2)
    diagonal = max(diagonal, np.sqrt((metric[0, 0] - metric[0, 1]) ** 2
                                     + (metric[1, 0] - metric[1, 1]) ** 2)) * k
    width = low * shortest * (1.0 - 1e-9)
    slots = np.ceil(high * max(longest, diagonal) / width) + 3
    if slots > MAX_PORTAL_RING:
        return 0.0, 0
    ring = 1
    while ring < slots:
        ring *= 2
    return width, ring


@njit(cache=True, nogil=True)
def portal_distances(rho, points, metric, delta, k, along, rows, cols, source_rows, source_cols,
                     buckets=True):
    """``Φ``: distances in the portal graph from the source cells to every portal (+inf: none).

    Dijkstra on Dinitz's bucket queue (:func:`portal_ring`; ``buckets=False`` or rates of 0:
    on a binary heap): the same values, bit for bit (tested), the buckets costing no
    logarithm per queue operation over the millions of portals of a large map.
    """
    nbr, nbc = rho.shape
    n = points.shape[0]
    phi = np.full(n, np.inf)
    pos = np.full(n, -1, dtype=np.int32)  # -1 unseen, -2 closed; heap index, or 0: in a bucket
    ids = portal_table(nbr, nbc, rows, cols, k, along)
    lengths = arc_length_tables(rows, cols, k, along, metric)
    width, ring = portal_ring(rho, lengths, k, metric) if buckets else (0.0, 0)
    use_buckets = ring > 0
    mask = ring - 1
    head = np.full(max(ring, 1), -1, dtype=np.int32)
    nxt = np.empty(n if use_buckets else 1, dtype=np.int32)  # the bucket lists, both ways
    prv = np.empty(n if use_buckets else 1, dtype=np.int32)
    key = np.empty(1 if use_buckets else max(n, 1), dtype=np.float64)  # the heap
    node = np.empty(1 if use_buckets else max(n, 1), dtype=np.int32)
    slots = along.shape[0] - 1
    for s in range(source_rows.shape[0]):
        bi, bj = source_rows[s] // k, source_cols[s] // k
        rate = rho[bi, bj]
        if not rate < np.inf:
            continue
        px, py = cell_point(metric, source_rows[s], source_cols[s])
        for e in range(ids.shape[2]):
            q = ids[bi, bj, e]
            if q < 0:
                continue
            t, side = e // 4, e % 4
            a, b = ids[bi, bj, 4 * max(t - 1, 0) + side], ids[bi, bj, 4 * min(t + 1, slots) + side]
            d = rate * _point_segment(px, py, points[a, 0], points[a, 1], points[b, 0], points[b, 1])
            phi[q] = min(phi[q], d)
    size = 0  # portals queued
    current = np.int64(0)
    lowest = np.inf
    for q in range(n):
        if phi[q] < np.inf:
            lowest = min(lowest, phi[q])
    if use_buckets and lowest < np.inf:
        current = np.int64(lowest / width)
    for q in range(n):  # the seeds, in index order
        if phi[q] < np.inf:
            if use_buckets:
                slot = np.int64(phi[q] / width) & mask
                nxt[q], prv[q] = head[slot], -1
                if head[slot] >= 0:
                    prv[head[slot]] = q
                head[slot] = q
                pos[q] = 0
                size += 1
            else:
                size = _push(key, node, pos, size, phi[q], q)
    while size > 0:
        if use_buckets:
            slot = current & mask
            while head[slot] < 0:
                current += 1
                slot = current & mask
            u = np.int64(head[slot])
            head[slot] = nxt[u]
            if nxt[u] >= 0:
                prv[nxt[u]] = -1
            size -= 1
        else:
            u = np.int64(node[0])
            size -= 1
            if size > 0:
                _sift_down(key, node, pos, 0, size, key[size], node[size])
        pos[u] = -2
        du = phi[u]
        bi0, bi1, bj0, bj1 = _portal_blocks(u, rows, cols, k, along)
        for bi in range(bi0, bi1 + 1):
            for bj in range(bj0, bj1 + 1):
                rate = rho[bi, bj]
                if not rate < np.inf:
                    continue
                table = lengths[2 * int(bi == nbr - 1) + int(bj == nbc - 1)]
                first, second = _portal_entries(u, bi, bj, rows, cols, k, along)
                for eu in (first, second):
                    if eu < 0:
                        continue
                    for ev in range(ids.shape[2]):
                        v = ids[bi, bj, ev]
                        if v < 0 or (pos[v] == -2 and not use_buckets):
                            continue
                        nd = du + rate * table[eu, ev]
                        if not nd < phi[v]:
                            continue  # (a closed portal only ever improves by a zero arc)
                        if not use_buckets:
                            phi[v] = nd
                            size = _push(key, node, pos, size, nd, v)
                            continue
                        if pos[v] == 0:  # unlink v from its bucket
                            old = np.int64(phi[v] / width) & mask
                            if prv[v] >= 0:
                                nxt[prv[v]] = nxt[v]
                            else:
                                head[old] = nxt[v]
                            if nxt[v] >= 0:
                                prv[nxt[v]] = prv[v]
                        else:
                            size += 1
                        phi[v] = nd
                        slot = np.int64(nd / width) & mask
                        nxt[v], prv[v] = head[slot], -1
                        if head[slot] >= 0:
                            prv[head[slot]] = v
                        head[slot] = v
                        pos[v] = 0
    return phi


@njit(cache=True, nogil=True, inline="always")
def _segment_minimum(fa, fb, length, along, across, rate):
    """``min over t ∈ [0, 1] of fa + t·(fb − fa) + rate·|(along − t·length, across)|``.

    Convex in ``t``.  With ``s = (fb − fa)/length`` (``|s| < rate``) the least value over the
    whole line is ``fa + s·along + across·√(rate² − s²)``, at ``along − s·across/√(rate² − s²)``
    from the first end: that value when the point lies on the segment, else the value at the
    nearer end (the only end a convex function can be least at); for ``|s| ≥ rate`` the
    function is monotone.  One root where the ends and the clipped stationary point took four.
    """
    if length > 0.0 and rate > 0.0:
        s = (fb - fa) / length
        r2 = rate * rate - s * s
        if r2 > 0.0:
            root = np.sqrt(r2)
            x = along - s * across / root
            if x > 0.0 and x < length:
                return fa + s * along + across * root
            first = x <= 0.0
        else:
            first = s > 0.0
        if first:
            return fa + rate * np.sqrt(along * along + across * across)
        return fb + rate * np.sqrt((along - length) ** 2 + across * across)
    return min(fa + rate * np.sqrt(along * along + across * across),
               fb + rate * np.sqrt((along - length) ** 2 + across * across))


@njit(cache=True, nogil=True)
def side_tables(rho, points, k, along, rows, cols, phi):
    """What :func:`cell_bound` reads of each block side, gathered once per bound.

    Returns ``geom`` (block rows, block cols, 4, 6): the side's first portal (x, y), its unit
    direction (x, y), its length and its least ``Φ`` (+inf, length 0: no side there, the
    raster's edge); ``pos`` and ``val`` (block rows, block cols, 4, slots + 1): where each
    portal lies along its side and its ``Φ``.  Sides left, right, top, bottom.  A cell's
    bound then reads a few contiguous rows instead of portals scattered over the grid.
    """
    nbr, nbc = rho.shape
    slots = along.shape[0] - 1
    geom = np.zeros((nbr, nbc, 4, 6))
    pos = np.zeros((nbr, nbc, 4, slots + 1))
    val = np.full((nbr, nbc, 4, slots + 1), np.inf)
    ids = np.empty(4 * (slots + 1), dtype=np.int64)
    for bi in range(nbr):
        for bj in range(nbc):
            block_portals(bi, bj, rows, cols, k, along, ids)
            for side in range(4):
                geom[bi, bj, side, 5] = np.inf
                first, last = ids[side], ids[4 * slots + side]
                if first < 0:
                    continue
                ex, ey = points[last, 0] - points[first, 0], points[last, 1] - points[first, 1]
                span = np.sqrt(ex * ex + ey * ey)
                if span == 0.0:
                    continue
                ux, uy = ex / span, ey / span
                low = np.inf
                for t in range(slots + 1):
                    q = ids[4 * t + side]
                    pos[bi, bj, side, t] = ((points[q, 0] - points[first, 0]) * ux
                                            + (points[q, 1] - points[first, 1]) * uy)
                    val[bi, bj, side, t] = phi[q]
                    low = min(low, phi[q])
                geom[bi, bj, side, 0] = points[first, 0]
                geom[bi, bj, side, 1] = points[first, 1]
                geom[bi, bj, side, 2] = ux
                geom[bi, bj, side, 3] = uy
                geom[bi, bj, side, 4] = span
                geom[bi, bj, side, 5] = low
    return geom, pos, val


@njit(cache=True, nogil=True, inline="always")
def _beats(low, rate, squared, best):
    """``low + rate·√squared < best``, without the root (``rate`` ≥ 0): a pruning test, so
    rounding at a tie only decides whether a value no better than ``best`` is computed."""
    room = best - low
    return room > 0.0 and rate * rate * squared < room * room


@njit(cache=True, nogil=True, inline="always")
def _segment_bound(pos, val, bi, bj, side, t, along, across, rate, best):
    """``min(best, least of φ(y) + rate·|v − y| over y on segment t of a side)``, ``v`` at
    ``along``/``across`` of the side's line."""
    fa, fb = val[bi, bj, side, t], val[bi, bj, side, t + 1]
    lo = min(fa, fb)
    if not lo + rate * across < best:
        return best
    a0, a1 = pos[bi, bj, side, t], pos[bi, bj, side, t + 1]
    gap = max(a0 - along, along - a1, 0.0)
    if not _beats(lo, rate, gap * gap + across * across, best):
        return best
    return min(best, _segment_minimum(fa, fb, a1 - a0, along - a0, across, rate))


@njit(cache=True, nogil=True, refcounts=False)
def cell_bound(rho, metric, k, geom, pos, val, source_rows, source_cols, row, col):
    """``h`` of cell (row, col) (module docstring) from the :func:`side_tables` of a bound.

    Sides in order of their least ``Φ``; a side is skipped when that plus the rate times the
    distance to its line cannot beat the best bound so far.  Along a side, segments outwards
    from the one nearest the foot of the perpendicular: the best value comes first, and each
    direction stops once the gap to the next segment alone, priced from the side's least
    ``Φ``, cannot beat it (gaps only grow outwards).
    """
    bi, bj = row // k, col // k
    rate = rho[bi, bj]
    if not rate < np.inf:
        return np.inf
    px, py = cell_point(metric, row, col)
    best = np.inf
    for s in range(source_rows.shape[0]):
        if source_rows[s] // k == bi and source_cols[s] // k == bj:
            sx, sy = cell_point(metric, source_rows[s], source_cols[s])
            best = min(best, rate * np.sqrt((sx - px) ** 2 + (sy - py) ** 2))
    slots = pos.shape[3] - 1
    m0, m1, m2, m3 = geom[bi, bj, 0, 5], geom[bi, bj, 1, 5], geom[bi, bj, 2, 5], geom[bi, bj, 3, 5]
    for o in range(4):
        side, low = 0, m0
        if m1 < low:
            side, low = 1, m1
        if m2 < low:
            side, low = 2, m2
        if m3 < low:
            side, low = 3, m3
        if not low < best:
            break
        if side == 0:
            m0 = np.inf
        elif side == 1:
            m1 = np.inf
        elif side == 2:
            m2 = np.inf
        else:
            m3 = np.inf
        ux, uy, span = geom[bi, bj, side, 2], geom[bi, bj, side, 3], geom[bi, bj, side, 4]
        rx, ry = px - geom[bi, bj, side, 0], py - geom[bi, bj, side, 1]
        along = rx * ux + ry * uy
        across = abs(rx * uy - ry * ux)
        if not low + rate * across < best:
            continue
        foot = min(max(int(along / span * slots), 0), slots - 1)
        for t in range(foot, slots):
            gap = max(pos[bi, bj, side, t] - along, 0.0)
            if not _beats(low, rate, gap * gap + across * across, best):
                break
            best = _segment_bound(pos, val, bi, bj, side, t, along, across, rate, best)
        for t in range(foot - 1, -1, -1):
            gap = max(along - pos[bi, bj, side, t + 1], 0.0)
            if not _beats(low, rate, gap * gap + across * across, best):
                break
            best = _segment_bound(pos, val, bi, bj, side, t, along, across, rate, best)
    return best


@njit(cache=True, nogil=True)
def field_bound(rho, metric, k, geom, pos, val, source_rows, source_cols, rows, cols):
    """``h`` of every cell, (rows, cols) — for tests and small maps."""
    out = np.empty((rows, cols))
    for r in range(rows):
        for c in range(cols):
            out[r, c] = cell_bound(rho, metric, k, geom, pos, val, source_rows, source_cols, r, c)
    return out


@njit(cache=True, nogil=True)
def block_through(rho, k, along, rows, cols, phi_a, phi_b):
    """Per block: a lower bound on ``h_a(x) + h_b(x)`` over its cells x (the corridor test).

    ``min_P (Φ_a(P) + Φ_b(P))`` over the block's portals: ``h_a(x) + h_b(x) ≥ φ_a(y) + ρ_B|y − y'| +
    φ_b(y') ≥ φ_a(y) + φ_b(y)`` (``φ_b`` is ``ρ_B``-Lipschitz on ``∂B``), and the sum of two
    functions linear between portals is least at a portal.  Blocks holding a source of either
    bound must not be judged by it.
    """
    nbr, nbc = rho.shape
    out = np.full((nbr, nbc), np.inf)
    ids = np.empty(4 * along.shape[0], dtype=np.int64)
    for bi in range(nbr):
        for bj in range(nbc):
            if not rho[bi, bj] < np.inf:
                continue
            block_portals(bi, bj, rows, cols, k, along, ids)
            best = np.inf
            for i in range(ids.shape[0]):
                q = ids[i]
                if q >= 0:
                    best = min(best, phi_a[q] + phi_b[q])
            out[bi, bj] = best
    return out


@dataclass(frozen=True, eq=False)
class CoarseBound:
    """Coarse distances ``Φ`` from a set of source cells, and the per-cell bound ``h`` they give.

    Examples
    --------
    >>> from anisonav.model.legend import parse_legend
    >>> from anisonav.field import compile_field
    >>> from anisonav.search.arcs import build_arc_tables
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
        """The arguments :func:`cell_bound` takes before ``row, col`` (for kernels)."""
        g = self.grid
        return (g.rho, g.metric, int(g.k), self.geom, self.pos, self.val,
                self.sources[:, 0].copy(), self.sources[:, 1].copy())

    def at(self, row: int, col: int) -> float:
        return float(cell_bound(*self.args(), int(row), int(col)))

    def field(self) -> np.ndarray:
        """``h`` of every cell of the grid (small maps: one bound per cell)."""
        return field_bound(*self.args(), *self.grid.shape)

    def through(self, other: "CoarseBound") -> np.ndarray:
        """Per block, a lower bound of ``h_self + h_other`` over its cells (see :func:`block_through`)."""
        g = self.grid
        return block_through(g.rho, g.k, g.along, g.shape[0], g.shape[1], self.phi, other.phi)


def coarse_bound(grid: CoarseGrid, sources) -> CoarseBound:
    """Run the coarse search from ``sources`` (grid-local (row, col) cells)."""
    src = np.asarray(sources, dtype=np.int64).reshape(-1, 2)
    phi = portal_distances(grid.rho, grid.points, grid.metric, grid.delta, grid.k, grid.along,
                           grid.shape[0], grid.shape[1], src[:, 0].copy(), src[:, 1].copy())
    geom, pos, val = side_tables(grid.rho, grid.points, grid.k, grid.along, grid.shape[0],
                                 grid.shape[1], phi)
    return CoarseBound(grid=grid, sources=src, phi=phi, geom=geom, pos=pos, val=val)


@njit(cache=True, nogil=True)
def _band_minimum(rho, metric, k, geom, pos, val, source_rows, source_cols, rows, cols, width,
                  top, bottom, left, right):
    best = np.inf
    for r in range(rows):
        near_row = (top and r < width) or (bottom and r >= rows - width)
        for c in range(cols):
            if near_row or (left and c < width) or (right and c >= cols - width):
                h = cell_bound(rho, metric, k, geom, pos, val, source_rows, source_cols, r, c)
                if h < best:
                    best = h
    return best


def band_minimum(bound: CoarseBound, width: int, edges) -> float:
    """Least ``h`` over the cells within ``width`` of the grid's open edges.

    ``edges``: ``(top, bottom, left, right)`` flags, True where the world goes on beyond the
    grid (a window inside a larger raster).  +inf when no edge is open.
    """
    top, bottom, left, right = (bool(e) for e in edges)
    return float(_band_minimum(*bound.args(), *bound.grid.shape, int(width), top, bottom,
                               left, right))
