"""The eikonal solver prepared for a field: potential, checks, tables; fields and paths.

:class:`EikonalSolver` is what ``Planner(..., solver='eikonal')`` uses.  Preparing it

1. checks that every unit present has a convex cost per metre (:mod:`.checks`), per-unit
   strong and mixed units with a negative eigenvalue through their convex envelope ``F**``,
   and so strong cells of per-cell fields; a non-convex one (a mixed per-cell cost with a
   negative eigenvalue, or a unit or cell without a finite envelope) makes the solver unusable
   for the field (``reason``), and the planner falls back to the graph;
2. finds a linear potential ``ℓ`` with ``F(u) ≥ ⟨ℓ, u⟩`` over 48 directions (the graph's LP;
   zero on geographic rasters, whose rows have different Jacobians): the solver runs on the
   reduced costs ``F − ⟨ℓ, ·⟩`` and adds ``⟨ℓ, X − X_start⟩`` back.  Without one (gains that
   loop) it is unusable too: the graph's label-correcting search decides;
3. decides whether Dijkstra order is exact (causality) or cells must be reopened;
4. tabulates the polygon, the interior cells and the weak closed forms.
"""
from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ... import _engine
from ...model.loops import max_margin_potential
from ...model.stencils import stencil
from ...model.tensors import six_coefficients
from ..choices import EIKONAL_ORDERS
from ..costs.arcs import cell_cost_range
from ..exact.buckets import MAX_RING
from ..results import CostToGo, Path, UnitShare
from .checks import causality_margin, half_causality_margin, unit_convexity
from .march import (
    DEFAULT_SOURCE_RADIUS,
    EIKONAL_STENCILS,
    HALF,
    HALF_RADIUS,
    build_eikonal_tables,
    clear_cells,
    fast_cells,
    half_polygon_cells,
    minimiser_table,
    solve,
    weak_tables,
)
from .paths import STEP, polyline_cost, simplify, trace


def arriving_directions(edge, tpar, offsets, start_r, start_c):
    """Per cell, the polygon vertex nearest to the move that reaches it (−1: none), in one pass.

    The move from the upwind point ``y + p`` arrives along ``−p``; the polygon is symmetric, so
    the vertex opposite the nearer end of the edge is the nearest to ``−p``.  Source-patch cells
    take the vertex nearest to their direction from the start.
    """
    out = np.full(edge.shape, -1, dtype=np.int8)
    _engine.eikonal_arriving_directions(edge, tpar, offsets, int(start_r), int(start_c), out)
    return out


#: Directions of the potential LP (the 48-neighbour stencil's).
_POTENTIAL_STENCIL = 48


class EikonalSolver:
    """A field prepared for eikonal cost-to-go fields and paths.

    Parameters
    ----------
    field : anisonav.field.Field
    stencil_size : {16, 32} or None
        The polygon's neighbourhood; 16 is causal up to an eigenvalue ratio of 17.9, 32 up to
        38 and more accurate, at twice the work.  None: 16 if it is causal for the field, else
        32; for per-cell (terrain) fields, per cell: 16 where every cell within 2 has the
        cell's unit and it is causal, else 32 (``half_cells`` counts the former).
    source_radius : float
        Cells within this radius of the start take the exact straight-segment cost.
    eikonal_order : {1, 2}
        2: the second-order update (quadratic interpolation along the polygon's edges, the
        start's cone factored out; docs/eikonal.md), the planner's default; 1 (default here):
        the first-order one.

    Attributes
    ----------
    reason : str or None
        Why the solver cannot serve this field (the planner then uses the graph), else None.
    potential : (2,) ndarray
    reopen : bool
        Whether the stencil is not causal somewhere, so that cells may be reopened.
    half_cells : int
        Per-cell fields with the polygon chosen per cell: how many cells take the 16-neighbour
        one (marked in the kernel's ``interior`` byte; ``stencil_size`` is then 32).
    negative : bool
        Whether some cost per metre is negative (gains).
    relaxed : list of str
        Units present whose cost is replaced by its convex envelope ``F**`` (strong units with
        a negative eigenvalue; of per-cell fields, the units with such cells): their optimum
        zig-zags finer than any cell, and the solver's costs are those of the limit.
    """

    def __init__(self, field, stencil_size=None, source_radius=DEFAULT_SOURCE_RADIUS,
                 eikonal_order=1):
        if eikonal_order not in EIKONAL_ORDERS:
            raise ValueError(f"eikonal_order must be one of {EIKONAL_ORDERS}, not {eikonal_order!r}")
        self.order = int(eikonal_order)
        if field.coefficients is not None and field.coefficients.shape[-1] != 6:
            field = replace(field, coefficients=six_coefficients(field.per_metre_coefficients()),
                            coefficient_divisor=None)  # the kernels read six, per metre
        self.field = field
        self.source_radius = float(source_radius)
        self.reason = None
        self.potential = np.zeros(2)
        self.margin = 0.0
        self.reopen = False
        self.width, self.ring = 0.0, 0
        sizes = EIKONAL_STENCILS if stencil_size is None else (int(stencil_size),)
        self.half_cells = 0
        hybrid = stencil_size is None and field.coefficients is not None
        if hybrid:
            # terrain fields: the 32-neighbour polygon next to unit boundaries, where the 16
            # one's error concentrates (on the bench's terrain map 4.5 times the 32 one's
            # against 2.5 inside one unit), the 16 one elsewhere (half the work)
            sizes = (32,)
        self._prepare(sizes[0])
        if self.reason is not None:
            return
        self.potential, self.margin, self.negative = self._solve_potential()
        if self.margin < -1e-12:
            self.reason = ("no linear potential makes the reduced costs non-negative (gains "
                           "may form loops)")
            return
        for size in sizes:  # the smallest causal stencil, else the largest with reopening
            if size != self.stencil_size:
                self._prepare(size)
            if hybrid:
                self.causality = self._choose_polygons()
            else:
                self.causality = causality_margin(field, self.tables, self.potential)
            scale = max(float(np.abs(self.tables.unit_coefficients).max()), 1e-300)
            self.reopen = self.causality < -1e-12 * scale
            if not self.reopen:
                break
        if not hybrid:
            self._interior = fast_cells(field, self.tables)
        self._vertex, self._weak = weak_tables(field, self.tables, self.potential)
        self._guess = minimiser_table(field, self.tables, self._vertex, self._weak,
                                      self.potential)
        self.width, self.ring = self._buckets()

    def _choose_polygons(self):
        """Per-cell fields: mark the cells that take the 16-neighbour polygon (in
        ``_interior``, beside the clear cells) and return the causality margin, each cell's
        of its own polygon (every update of a cell interpolates its own polygon's values)."""
        field = self.field
        self._interior = clear_cells(field.unit_index, field.passable,
                                     int(np.abs(self.tables.offsets).max()))
        half = np.inf
        if half_polygon_cells(field.unit_index, field.passable, self._interior, HALF_RADIUS):
            half = half_causality_margin(field, self._interior, self.potential,  # drops marks
                                         self.tables.relax_cells)
            self.half_cells = int(np.count_nonzero(self._interior & HALF))
        return min(half, causality_margin(field, self.tables, self.potential,
                                          skip=self._interior))

    def _prepare(self, size):
        self.stencil_size = size
        self.tables = build_eikonal_tables(self.field, size)
        bad, self.relaxed = unit_convexity(self.field, self.tables)
        if self.field.coefficients is not None:
            self.tables = replace(self.tables, relax_cells=bool(self.relaxed))
        if bad:
            self.reason = (f"unit(s) {', '.join(bad)} have a non-convex cost per metre (a "
                           "negative eigenvalue); the eikonal solver needs convex costs")

    def _buckets(self):
        """Bucket width and ring (0, 0: use the heap).

        The width is half the causality margin (sampled, hence the safety factor); the ring
        must hold the spread of queued values: the dearest move, or the source patch.
        """
        if self.reopen or not self.causality > 0:
            return 0.0, 0
        width = 0.5 * self.causality
        if self.field.coefficients is None:
            usable = self.field.present & self.field.passable
            dearest = float(self._vertex[:, usable, :].max())
        else:
            ground = np.einsum("cij,kj->cki", self.field.jacobians, self.tables.offsets.astype(float))
            _, greatest = cell_cost_range(self.field.unit_index, self.field.passable,
                                          self.field.row_class, self.field.coefficients, ground)
            lin = ground @ self.potential
            dearest = float((np.linalg.norm(ground, axis=-1) * greatest + lin).max())
        spread = dearest * (self.source_radius + 2.0)
        if not np.isfinite(spread) or spread / width + 2 > MAX_RING:
            return 0.0, 0
        return width, int(np.ceil(spread / width)) + 2

    @property
    def uses_buckets(self) -> bool:
        return self.width > 0

    @property
    def usable(self) -> bool:
        return self.reason is None

    def _solve_potential(self):
        field = self.field
        offsets = stencil(_POTENTIAL_STENCIL).astype(float)
        ground = np.einsum("cij,kj->cki", field.jacobians, offsets)
        if field.coefficients is not None:
            least, _ = cell_cost_range(field.unit_index, field.passable, field.row_class,
                                       field.coefficients, ground, relax=True)
        else:
            usable = np.nonzero(field.present & field.passable)[0]
            unit_cells = np.ascontiguousarray(  # (u, 1, 1, 6)
                self.tables.unit_coefficients[usable][:, None, None, :6])
            per_unit = [cell_cost_range(np.zeros((1, 1), np.uint8), np.ones(1, bool),
                                        np.zeros(1, np.int32), unit_cells[i], ground)[0]
                        for i in range(len(usable))]
            least = np.min(per_unit, axis=0)
        negative = bool(least.min() < 0)
        if not field.uniform:
            return np.zeros(2), float(least.min()), negative
        directions = ground[0] / np.linalg.norm(ground[0], axis=-1, keepdims=True)
        ell, margin = max_margin_potential(directions, least[0])
        return np.asarray(ell, dtype=float), float(margin), negative

    # -- fields ------------------------------------------------------------------------------
    def solve(self, start, goals=()):
        """Reduced field from ``start``: ``(dist, edge, t, popped, reopened)``."""
        return solve(self.field, self.tables, start, potential=self.potential,
                     reopen=self.reopen, radius=self.source_radius, goals=goals,
                     interior=self._interior, vertex=self._vertex, weak=self._weak,
                     guess=self._guess, width=self.width, ring=self.ring, order=self.order)

    def unreduce(self, dist, start):
        """``D = D_reduced + ⟨ℓ, X − X_start⟩ + k·(h − h_start)`` (in place)."""
        field = self.field
        if field.descent_gain:
            dist += field.descent_gain * (field.heights - field.heights[start])
        if self.potential.any():
            alpha, beta = self.potential @ field.jacobians[0]
            rows, cols = dist.shape
            dist += alpha * (np.arange(cols) - start[1])[None, :]
            dist += beta * (np.arange(rows) - start[0])[:, None]
        return dist

    def directions(self, edge, tpar, start):
        """Index into the polygon offsets of the vertex nearest to each cell's arriving move."""
        return arriving_directions(edge, tpar, self.tables.offsets, start[0], start[1])

    def cost_to_go(self, start) -> CostToGo:
        """Accumulated cost from ``start`` (row, col) to every cell."""
        t0 = time.perf_counter()
        dist, edge, tpar, _, _ = self.solve(start)
        cost = self.unreduce(dist, start)
        return CostToGo(start=start, cost=cost, direction=self.directions(edge, tpar, start),
                        offsets=self.tables.offsets, method="eikonal",
                        elapsed=time.perf_counter() - t0)

    # -- paths -------------------------------------------------------------------------------
    def trace(self, dist, edge, tpar, start, goal, nearest=False):
        """The back-tracked polyline ``(N, 2)`` (row, col) from start to goal, or None."""
        field = self.field
        rows, cols = field.shape
        max_steps = int(8 * (rows + cols) / STEP) + 64
        points, ok = trace(dist, edge, tpar, self.tables.offsets, field.unit_index,
                           field.passable, start[0], start[1], goal[0], goal[1], STEP, max_steps,
                           bool(nearest))
        if not ok:
            return None
        return simplify(points[::-1].copy(), field.unit_index, field.passable)

    def path(self, points, start, goal) -> Path:
        """A :class:`Path` along ``points``, costed by its exact line integral."""
        field = self.field
        per_cell = field.coefficients is not None
        cell_co = field.coefficients if per_cell else np.zeros((1, 1, 6))
        lengths, costs = polyline_cost(points, field.unit_index, self.tables.unit_coefficients,
                                       cell_co, per_cell, field.row_class, field.jacobians,
                                       len(field.names), self.tables.relax_cells)
        per_unit = {field.names[u]: UnitShare(float(lengths[u]), float(costs[u]))
                    for u in np.nonzero(lengths > 0)[0]}
        elevation = 0.0
        if field.descent_gain:
            elevation = float(field.descent_gain * (field.heights[goal] - field.heights[start]))
        cells = np.floor(points + 0.5).astype(np.int64)
        xy = field.cell_xy(points[:, 0], points[:, 1])
        return Path(start=start, goal=goal, cells=cells, xy=xy,
                    cost=float(costs.sum() + elevation), length=float(lengths.sum()),
                    per_unit=per_unit, elevation_cost=elevation, points=points,
                    pixels=points[:, ::-1] + 0.5)

    def plan(self, start, goals, whole_field=False):
        """Solve from ``start`` (to the goals only, unless ``whole_field``) and trace paths.

        The planner always asks for the whole field: back-tracking interpolates between cells
        around the path, some of which a search stopped at the goals would leave unfinished, so
        paths would depend on which goals were asked for.

        Returns ``(paths, dist, edge, t, popped)``: ``paths[i]`` is None where the goal is
        unreachable or its back-tracking failed; ``dist`` is reduced (see :meth:`unreduce`).
        """
        dist, edge, tpar, popped, _ = self.solve(start, () if whole_field else goals)
        paths = []
        for goal in goals:
            if not np.isfinite(dist[goal]):
                paths.append(None)
                continue
            if goal == start:
                points = np.array([start, start], dtype=float)
            else:
                points = self.trace(dist, edge, tpar, start, goal)
            paths.append(None if points is None else self.path(points, start, goal))
        return paths, dist, edge, tpar, popped
