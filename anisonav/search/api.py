"""The planning API: choose an exact method for the map, run it, account for the paths.

Method choice (docs/model.md §3–4):

1. Find the linear potential ``ℓ`` maximising the least reduced cost per metre ``m`` over the
   directions of the stencil and the units present (:func:`~anisonav.model.loops.max_margin_potential`).
2. ``m ≥ 0``: every reduced arc cost ``w − ⟨ℓ, g⟩`` is ≥ 0, exactly, under both arc-cost rules,
   so Dijkstra on reduced costs is exact; ``⟨ℓ, X_goal − X_start⟩`` is added back.  Towards
   goals it runs as A* on a binary heap; for whole fields, when every reduced arc costs at least
   some Δ > 0, on Dinitz's bucket queue (:mod:`~anisonav.search.buckets`), else on the heap.
3. ``m < 0``: no linear potential exists; a label-correcting search (Bellman–Ford with subtree
   disassembly) on the same reduced costs finds the optimum or a loop of negative cost, which
   is raised as :class:`~anisonav.errors.NegativeLoopError` carrying the
   :class:`~anisonav.search.results.NegativeLoop`.

Paths and loops are accounted for, unit by unit, in :mod:`~anisonav.search.accounting`.
"""
from __future__ import annotations

import time

import numpy as np

from ..errors import InputError, NegativeLoopError, UnreachableError
from ..model.loops import max_margin_potential
from .accounting import loop_of, path_of
from .accounting import trace as _trace
from .arcs import build_arc_tables, cell_cost_range, kernel_arrays, variant
from .bellman import NO_LOOP, label_correcting, simple_path_slack
from .buckets import HEURISTIC_SHARE, MAX_RING, bucket_search
from .choices import HEURISTICS, ORIGIN, resolve_heuristic
from .dijkstra import dijkstra
from .polyline import Refiner, graph_path, refine_path
from .results import CostToGo, NegativeLoop, PlanResult


class Planner:
    """A field prepared for searches with one neighbourhood, arc-cost rule and gains policy.

    Building it tabulates arc costs and solves the potential LP once; every query reuses them.

    Parameters
    ----------
    field : anisonav.field.Field
    neighbourhood : {4, 8, 16, 32, 48}
    edge_cost : {'segment', 'origin'}
    gains : {'exact', 'clamp'}
    relax : bool
        Search with each unit's convex envelope ``F**`` (switchbacks where it is below ``F``).
    refine : bool
        Refine planned paths into polylines of the continuous domain (the default of
        :meth:`plan`).
    solver : {'graph', 'eikonal'}
        ``'eikonal'``: cost-to-go fields and paths from the eikonal solver
        (:mod:`~anisonav.search.eikonal_solver`), which converge to the continuum optimum as
        cells shrink; where it cannot serve the field (non-convex costs, gains without a
        linear potential, ``gains='clamp'`` with negative costs) the graph's search runs and
        results say so in their ``notes``.  Loop detection is always the graph's.
    heuristic : {'auto', 'coarse', 'margin'}
        A* heuristic of point-to-point plans on reduced costs: ``'margin'`` the least reduced
        cost per metre times the distance, ``'coarse'`` the coarse lower bounds of
        :mod:`~anisonav.search.coarse` (far fewer cells closed on maps with cheap corridors,
        and faster there from about 1,500² cells: see bench/RESULTS.md); ``'auto'`` (default)
        the coarse bounds on maps of at least
        :data:`~anisonav.search.choices.AUTO_COARSE_CELLS` cells, else the margin.  The
        attribute ``heuristic`` holds the one chosen.  Both are exact; with several paths of
        the optimal cost they may return different ones.
    corridor : bool
        With the coarse heuristic, first find an upper bound and search only the blocks an
        optimal path can use (:mod:`~anisonav.search.corridor`); reported in ``PlanResult.stats``.
    max_cost : float, optional
        Costs beyond it are not searched (as GRASS ``r.cost max_cost=``): cost-to-go fields are
        ``inf`` (no direction) where the cost exceeds it, and a goal beyond it is unreachable.
        Dijkstra and the bucket queue stop there, which saves the rest of the search; the
        label-correcting search stops at the cap plus the largest gain a simple path can make
        (:mod:`~anisonav.search.bellman`).

    Examples
    --------
    >>> from anisonav.model.legend import parse_legend
    >>> from anisonav.field import compile_field
    >>> legend = parse_legend("units: [{value: 1, name: grass, anisotropy: isotropic, eigenvalue: 4}]")
    >>> planner = Planner(compile_field(np.ones((5, 5), int), legend), neighbourhood=8)
    >>> round(planner.plan((0, 0), [(0, 4)]).paths[0].cost, 9)
    8.0
    """

    def __init__(self, field, neighbourhood=32, edge_cost="segment", gains="exact", relax=True,
                 refine=True, solver="graph", heuristic="auto", corridor=False, max_cost=None):
        if max_cost is not None and not float(max_cost) >= 0:
            raise InputError(f"max_cost {max_cost!r}: expected a number ≥ 0")
        self.max_cost = None if max_cost is None else float(max_cost)
        if heuristic not in HEURISTICS:
            raise InputError(f"heuristic must be one of {list(HEURISTICS)}, not {heuristic!r}")
        self.heuristic = resolve_heuristic(heuristic, int(field.unit_index.size))
        self.corridor = bool(corridor)
        self.field = field
        self.neighbourhood = int(neighbourhood)
        self.edge_cost = edge_cost
        self.gains = gains
        self.relax = bool(relax)
        self.refine = bool(refine)
        self.slope_model = _slope_model(field)
        self.notes = []  # said with every result
        if self.slope_model is not None and self.relax:
            self.notes.append("costs not relaxed: the arc-slope model costs whole arcs between "
                              "cell centres")
        self.tables = build_arc_tables(field, self.neighbourhood, edge_cost, gains,
                                       relax and self.slope_model is None)
        self._refiner = None
        self.solver = solver
        self.slope = None
        if self.slope_model is not None:
            from .slopes import prepare_slope_arcs

            self.slope = prepare_slope_arcs(self.slope_model, field, self.tables)
            _eikonal_solver(field, solver, gains)  # the choice is checked all the same
            self.eikonal, self.solver_note = None, (
                "eikonal solver not used: the arc-slope model is the graph's; the graph's "
                "search ran instead" if solver == "eikonal" else None)
        else:
            self.eikonal, self.solver_note = _eikonal_solver(field, solver, gains)
        self.arrays = kernel_arrays(field, self.tables, self.slope)
        kind = variant(field, self.tables, self.slope)
        self.variant = kind
        self.potential, self.margin = self._solve_potential()
        length = np.linalg.norm(self.tables.ground, axis=-1)
        if self.slope is None:
            self.exact_dijkstra = self.margin >= -self._tolerance_per_metre()
            self._reduction = self.tables.ground @ self.potential  # (C, K): ⟨ℓ, g_k⟩
            # Least reduced cost of each offset's arcs, for pruning hopeless relaxations.
            self._lower = np.maximum(length * self._least - self._reduction, 0.0) * (1.0 - 1e-12)
            self._greatest_arc = length * self._greatest - self._reduction
        else:
            self._prepare_slope(length)
        self._hscale = self.margin * (1.0 - 1e-9) if self.field.uniform and self.margin > 0 else 0.0
        # (width, ring) of the bucket queue for plain Dijkstra and for A* with a heuristic share.
        self._rings = {False: self._bucket_ring(length, 0.0),
                       True: self._bucket_ring(length, HEURISTIC_SHARE * self._hscale)}

    # -- method choice -------------------------------------------------------------------
    def _cost_range_per_length(self):
        """Least and greatest cost per metre over the cells present, per (row class, offset)."""
        if self.field.coefficients is not None:
            least, greatest = cell_cost_range(self.field.unit_index, self.field.passable,
                                              self.field.row_class, self.field.coefficients,
                                              self.tables.ground)
        else:
            usable = self.field.present & self.field.passable
            per_length = self.tables.unit_costs_per_length()[:, usable, :]
            least, greatest = per_length.min(axis=1), per_length.max(axis=1)
        if self.tables.clamp:
            least, greatest = np.maximum(least, 0.0), np.maximum(greatest, 0.0)
        return least, greatest

    def _tolerance_per_metre(self) -> float:
        return 1e-12 * max(1.0, float(np.abs(self._least).max()))

    def _solve_potential(self):
        self._least, self._greatest = self._cost_range_per_length()
        if self.field.uniform:
            ell, margin = max_margin_potential(self.tables.directions[0], self._least[0])
            return np.asarray(ell, dtype=float), float(margin)
        # Per-row geometry (geographic rasters): no exact linear potential; plain costs.
        return np.zeros(2), float(self._least.min())

    def _prepare_slope(self, length):
        """Potential, bounds and method with an arc-slope model (:mod:`.slopes`): the units'
        reduced costs scaled by ``λ`` plus the model's reduced part (additive models), or the
        units' costs times the vertical factor (no potential)."""
        slope, tol = self.slope, self._tolerance_per_metre()
        least = self._least
        if slope.scale is None or self.tables.clamp or slope.scale == 0.0:
            self.potential = np.zeros(2)
        if slope.scale is None:  # vertical factor: m·w ≥ 0 iff every unit costs ≥ 0
            self.exact_dijkstra = bool(least.min() >= -tol) or self.tables.clamp
            tensor_low = np.maximum(length * least, 0.0)
            self._lower = slope.lower * tensor_low
            self._greatest_arc = slope.greatest * np.maximum(length * self._greatest, 0.0)
        else:
            lam = slope.scale
            self.potential = lam * self.potential
            self.exact_dijkstra = slope.exact and (
                lam == 0.0 or self.tables.clamp or self.margin >= -tol)
            self._reduction = self.tables.ground @ self.potential
            tensor_low = np.maximum(lam * length * least - self._reduction, 0.0)
            self._lower = tensor_low + np.maximum(slope.lower, 0.0)
            self._greatest_arc = (lam * length * self._greatest - self._reduction
                                  + slope.greatest)
        self._reduction = self.tables.ground @ self.potential
        if self.tables.clamp:
            self._lower = np.zeros_like(self._lower)  # a clamped arc may cost 0
        self._lower = self._lower * (1.0 - 1e-12)
        self.margin = float((self._lower / length).min()) if self.exact_dijkstra else -np.inf

    def _bucket_ring(self, length, hscale):
        """Width Δ and ring size of Dinitz's bucket queue (0, 0: unusable).

        Every arc raises a cell's key ``dist + hscale·|X_goal − X|`` by at least
        ``lower − hscale·|g|`` (the triangle inequality) and at most ``greatest + hscale·|g|``.
        """
        width = float((self._lower - hscale * length).min()) * (1.0 - 1e-9)
        greatest = float((self._greatest_arc + hscale * length).max())
        if not (width > 0.0 and np.isfinite(greatest)) or greatest / width + 2 > MAX_RING:
            return 0.0, 0
        return width, int(np.ceil(greatest / width)) + 2

    @property
    def uses_buckets(self) -> bool:
        """Whether whole-field searches run on Dinitz's bucket queue (else a binary heap)."""
        return self.exact_dijkstra and self._rings[False][1] > 0

    @property
    def method(self) -> str:
        if self.eikonal is not None:
            return "eikonal"
        return "dijkstra" if self.exact_dijkstra else "label-correcting"

    @property
    def uses_heuristic(self) -> bool:
        """Whether searches towards goals run as A* (aimed at the goals).  If not, a search's
        parents do not depend on its goals: one search may serve any goals, and the
        cost-to-go field of the same start (see :meth:`plan_and_cost_to_go`)."""
        if self.eikonal is not None:
            return False  # the eikonal solver always solves the whole field
        return self.exact_dijkstra and (self.heuristic == "coarse" or self._hscale > 0)

    # -- searches --------------------------------------------------------------------------
    def _node(self, cell) -> int:
        return cell[0] * self.field.shape[1] + cell[1]

    def _limit(self, starts, shift=0.0) -> float:
        """The bound on reduced keys beyond which no cell costs at most ``max_cost``:
        ``max_cost − shift − min_v φ(v)``, ``φ`` the potential added back by :meth:`_unreduce`
        (relative to the first start; ``shift`` that of the seeds of several starts)."""
        if self.max_cost is None:
            return np.inf
        start = starts[0]
        rows, cols = self.field.shape
        least = 0.0
        if self.potential.any():
            alpha, beta = self.potential @ self.field.jacobians[0]
            least += min(alpha * -start[1], alpha * (cols - 1 - start[1]))
            least += min(beta * -start[0], beta * (rows - 1 - start[0]))
        gain = self._height_gain()
        if gain:
            heights = self.field.heights
            least += min(gain * (float(heights.min()) - float(heights[start])),
                         gain * (float(heights.max()) - float(heights[start])))
        limit = self.max_cost - shift - least
        return limit + 1e-9 * max(abs(limit), abs(self.max_cost), 1.0)  # rounding: keep C itself

    def _label_bound(self, starts, shift=0.0) -> float:
        """The label-correcting search's cap on reduced labels: ``_limit − slack``, ``slack``
        the least reduced cost of a simple path (:mod:`~anisonav.search.bellman`; computed
        once per planner, and only with ``max_cost``)."""
        limit = self._limit(starts, shift)
        if limit == np.inf:
            return np.inf
        if getattr(self, "_slack", None) is None:
            candidates = self._gaining_cells()
            self._slack = -np.inf if candidates is None else float(
                simple_path_slack(self.arrays, self.variant, self._reduction, candidates))
        if self._slack == -np.inf:
            return np.inf  # no cheap bound: the search runs whole and its field is masked
        bound = limit - self._slack
        return bound + 1e-9 * max(abs(bound), abs(self._slack), 1.0)  # rounding: keep C's cells

    def _gaining_cells(self):
        """The cells whose arcs may have a negative reduced cost (those near a unit with one),
        or None when they are many (a quarter of the map: the bound would be loose and its pass
        as dear as a search) or not known from the tables (per-cell coefficients, arc-slope
        models)."""
        tables = self.tables
        if self.field.coefficients is not None or self.slope is not None:
            return None
        fractions = np.add.reduceat(tables.seg_frac, tables.seg_ptr[:-1]) \
            if tables.rule != ORIGIN else np.ones(len(tables.offsets))
        if not np.allclose(fractions, 1.0, rtol=0, atol=1e-12):
            return None  # an arc's cost is then not a mean of its units' (never expected)
        reduced = tables.cost - self._reduction[:, None, :]  # (C, U, K): whole arcs in a unit
        gaining = (reduced < 0).any(axis=(0, 2)) & self.field.passable
        mask = gaining[self.field.unit_index]
        radius = int(np.abs(tables.offsets).max())  # an arc crosses cells this close to its start
        for axis in (0, 1):
            grown = mask.copy()
            for step in range(1, radius + 1):
                lead = [slice(None)] * 2
                lag = [slice(None)] * 2
                lead[axis], lag[axis] = slice(step, None), slice(None, -step)
                grown[tuple(lag)] |= mask[tuple(lead)]
                grown[tuple(lead)] |= mask[tuple(lag)]
            mask = grown
        if mask.sum() > 0.25 * mask.size:
            return None
        return mask

    def _search(self, starts, goals):
        """One search from the ``starts`` (distinct cells; several: a multi-source search, every
        start at cost 0) towards ``goals`` (none: the whole field)."""
        seeds, shift = self._seeds(starts)
        if (goals and self.exact_dijkstra and self.heuristic == "coarse" and len(starts) == 1
                and self.slope is None):
            from .corridor import bounded_search  # loaded only by the coarse heuristic

            dist, parent, stats = bounded_search(
                self.field, self.tables, self.arrays, self.potential, self._reduction,
                self._lower, self.variant, starts[0], goals, corridor=self.corridor,
                greatest=self._greatest_arc)
            return dist, parent, "astar", stats.settled, stats, shift
        rows, cols = self.field.shape
        dist = np.full(rows * cols, np.inf)
        parent = np.full(rows * cols, -1, dtype=np.int8)
        goal_nodes = np.array([self._node(g) for g in goals], dtype=np.int64)
        start_nodes = np.array([self._node(c) for c in starts], dtype=np.int64)
        astar = len(goals) > 0 and self._hscale > 0
        width, ring = self._rings[astar]
        jac = self.field.jacobians[0]
        if self.exact_dijkstra and ring:
            hscale = HEURISTIC_SHARE * self._hscale if astar else 0.0
            settled = bucket_search(
                self.arrays, self.variant, self._reduction, self._lower, width, ring,
                start_nodes, seeds, goal_nodes, hscale, jac, dist, parent,
                self._limit(starts, shift))
            method = "astar" if astar else "dijkstra"
        elif self.exact_dijkstra:
            hscale = self._hscale if astar else 0.0
            settled = dijkstra(self.arrays, self.variant, self._reduction, self._lower,
                               start_nodes, seeds, goal_nodes, hscale, jac, dist, parent,
                               self._limit(starts, shift))
            method = "astar" if astar else "dijkstra"
        else:
            u, k = label_correcting(self.arrays, self.variant, self._reduction, start_nodes,
                                    seeds, self._arc_tolerance(), dist, parent,
                                    self._label_bound(starts, shift))
            if u != NO_LOOP:
                raise _loop_error(loop_of(self, u, k, parent))
            settled = int(np.isfinite(dist).sum())
            method = "label-correcting"
        return dist.reshape(rows, cols), parent.reshape(rows, cols), method, settled, None, shift

    def _height_gain(self) -> float:
        """``k + α``: the descent gain and the search's height potential, per metre of rise."""
        alpha = self.slope.alpha if self.slope is not None else 0.0
        return float(self.field.descent_gain) + alpha

    def _seeds(self, starts):
        """The starts' reduced costs (each start costs 0: less the potentials taken off the
        search, relative to the first start), shifted by their least, and that shift."""
        if len(starts) == 1:
            return np.zeros(1), 0.0
        cells = np.asarray(starts, dtype=np.int64)
        drow = (cells[:, 0] - cells[0, 0]).astype(float)
        dcol = (cells[:, 1] - cells[0, 1]).astype(float)
        value = np.zeros(len(cells))
        if self.potential.any():
            alpha, beta = self.potential @ self.field.jacobians[0]
            value += alpha * dcol + beta * drow
        gain = self._height_gain()
        if gain:
            heights = self.field.heights
            value += gain * (heights[cells[:, 0], cells[:, 1]] - heights[tuple(cells[0])])
        seeds = -value
        shift = float(seeds.min())
        return seeds - shift, shift

    def _arc_tolerance(self) -> float:
        scale = float(np.abs(self.tables.cost).max()) if self.tables.cost.size else 1.0
        return 1e-12 * max(scale, 1e-300)

    def _unreduce(self, dist, start, shift=0.0):
        """Add the potentials back: ``D = D_reduced + ⟨ℓ, X − X_start⟩ + k·(h − h_start)``
        (``+ α·(h − h_start)`` with an arc-slope model's height potential, ``+ shift`` of the
        seeds of several starts, ``start`` the first)."""
        if shift:
            dist += shift
        if self.field.descent_gain:
            heights = self.field.heights
            dist += self.field.descent_gain * (heights - heights[start])
        if self.slope is not None and self.slope.alpha:
            heights = self.field.heights
            dist += self.slope.alpha * (heights - heights[start])
        if not self.potential.any():
            return dist
        jac = self.field.jacobians[0]
        alpha, beta = self.potential @ jac  # per column step, per row step
        rows, cols = dist.shape
        dist += alpha * (np.arange(cols) - start[1])[None, :]
        dist += beta * (np.arange(rows) - start[0])[:, None]
        return dist

    def cost_to_go(self, start=None, *, starts=None) -> CostToGo:
        """Accumulated cost from ``start`` (row, col) to every cell, with back-directions.

        ``starts``: several start cells instead, the least cost from any of them (a
        multi-source search); ``CostToGo.allocation`` says which start each cell is nearest.
        """
        starts = self._check_starts(start, starts)
        if self.eikonal is not None and len(starts) == 1:
            return self._capped(self.eikonal.cost_to_go(starts[0]))
        t0 = time.perf_counter()
        dist, parent, method, _, _, shift = self._search(starts, [])
        return self._cost_to_go(starts, dist, parent, method, time.perf_counter() - t0, shift)

    def _cost_to_go(self, starts, dist, parent, method, elapsed, shift=0.0) -> CostToGo:
        cost = self._unreduce(dist, starts[0], shift)
        return self._capped(CostToGo(start=starts[0], cost=cost, direction=parent,
                                     offsets=self.tables.offsets, method=method, elapsed=elapsed,
                                     starts=tuple(starts)))

    def _capped(self, ctg: CostToGo) -> CostToGo:
        """``ctg`` with the cells dearer than ``max_cost`` unreached (cost ``inf``, no direction)."""
        if self.max_cost is None:
            return ctg
        beyond = ~(ctg.cost <= self.max_cost)
        for start in ctg.starts or (ctg.start,):
            beyond[start] = False
        if not beyond.any():
            return ctg
        from dataclasses import replace

        direction = np.where(beyond, -1, ctg.direction).astype(ctg.direction.dtype)
        return replace(ctg, cost=np.where(beyond, np.inf, ctg.cost), direction=direction)

    def plan(self, start=None, goals=(), refine=None, *, starts=None) -> PlanResult:
        """Least-cost paths from ``start`` to each of ``goals`` (cells as (row, col)), one search.

        ``starts``: several start cells instead of ``start``: each goal's path comes from its
        nearest start (``Path.start``), in one multi-source search.  ``refine`` (default: the
        planner's) turns each graph path into a polyline of the continuous domain
        (:mod:`anisonav.search.polyline`); it needs the ``segment`` rule.
        """
        starts, goals = self._check_points(start, goals, starts)
        if self.eikonal is not None and len(starts) == 1:
            return self._eikonal_plan(starts[0], goals, whole_field=True)[0]
        t0 = time.perf_counter()
        _, parent, method, settled, stats, _ = self._search(starts, goals)
        result = self._result(starts, goals, parent, method, settled, time.perf_counter() - t0,
                              refine, stats)
        self._add_notes(result, starts)
        return result

    def _add_notes(self, result, starts):
        result.notes.extend(self.notes)
        if self.eikonal is not None and len(starts) > 1:
            result.notes.append("eikonal solver not used: it takes one start; the graph's "
                                "search ran from the several starts instead")
        if self.solver_note:
            result.notes.append(self.solver_note)

    def plan_and_cost_to_go(self, start=None, goals=(), refine=None, *,
                            starts=None) -> tuple[PlanResult, CostToGo]:
        """:meth:`plan` and :meth:`cost_to_go` from one start (or several ``starts``): one
        whole-field search serves both unless the plan runs as A* (:attr:`uses_heuristic`),
        whose paths would then differ from :meth:`plan`'s among equal-cost alternatives."""
        starts, goals = self._check_points(start, goals, starts)
        if self.eikonal is not None and len(starts) == 1:
            return self._eikonal_plan(starts[0], goals, whole_field=True)
        if self.uses_heuristic and len(goals):
            return (self.plan(goals=goals, refine=refine, starts=starts),
                    self.cost_to_go(starts=starts))
        t0 = time.perf_counter()
        dist, parent, method, settled, _, shift = self._search(starts, [])
        elapsed = time.perf_counter() - t0
        result = self._result(starts, goals, parent, method, settled, elapsed, refine)
        self._add_notes(result, starts)
        return result, self._cost_to_go(starts, dist, parent, method, elapsed, shift)

    def _eikonal_plan(self, start, goals, whole_field=False):
        """Paths (and the field, if ``whole_field``) from the eikonal solver.

        A goal whose back-tracking fails gets the graph's path, with a note.
        """
        t0 = time.perf_counter()
        paths, dist, edge, tpar, popped = self.eikonal.plan(start, goals, whole_field)
        elapsed = time.perf_counter() - t0
        unreachable = [g for g, p in zip(goals, paths) if p is None and not np.isfinite(dist[g])]
        if unreachable:
            shown = ", ".join(f"(col {c}, row {r})" for r, c in unreachable)
            raise UnreachableError(f"no path from the start reaches goal cell(s) {shown}", unreachable)
        notes = []
        if self.eikonal.relaxed:
            notes.append(f"eikonal solver: unit(s) {', '.join(self.eikonal.relaxed)} cost their "
                         "convex envelope F** (the optimum zig-zags finer than a cell)")
        # A back-tracked path dearer than the field beyond the solver's accuracy (thin features
        # the bilinear interpolation of directions blurs: a road a few cells wide) is compared
        # with the graph's path, costed like it; the cheaper real path is given.
        reduced = [float(dist[g]) for g in goals]
        field_cost = self.eikonal.unreduce(dist, start) if whole_field else None  # in place
        if field_cost is not None and self.max_cost is not None:
            beyond = [g for g in goals if not field_cost[g] <= self.max_cost]
            if beyond:  # unreachable within the cap, before any back-tracking
                shown = ", ".join(f"(col {c}, row {r})" for r, c in beyond)
                raise UnreachableError(f"no path from the start reaches goal cell(s) {shown} "
                                       f"within max_cost {self.max_cost:g}", beyond)
        suspect = [i for i, (g, p) in enumerate(zip(goals, paths))
                   if p is None or (field_cost is not None and not self._agrees(
                       p.cost, field_cost[g], reduced[i]))]
        if suspect:
            _, parent, _, _, _, _ = self._search([start], [])
            for i in suspect:
                goal = goals[i]
                points = self.eikonal.trace(dist, edge, tpar, start, goal, nearest=True)
                nearest = None if points is None else self.eikonal.path(points, start, goal)
                graph = None
                if parent[goal] >= 0 or tuple(goal) == tuple(start):  # max_cost may stop it short
                    cells = _trace(parent, self.tables.offsets, start, goal).astype(float)
                    graph = self.eikonal.path(cells, start, goal)
                options = [(p, why) for p, why in (
                    (paths[i], None),
                    (nearest, "the back-tracking along each cell's own upwind direction"),
                    (graph, "the graph's path, costed alike")) if p is not None]
                best, why = min(options, key=lambda o: o[0].cost)
                paths[i] = best
                if why is not None:
                    notes.append(f"goal {i + 1}: the back-tracked path was dearer than the field "
                                 f"by more than its accuracy; {why} is given (cost "
                                 f"{best.cost:.6g}, field {field_cost[goal]:.6g})")
        self._check_max_cost(goals, paths)
        result = PlanResult(
            paths=paths, method="eikonal", neighbourhood=self.eikonal.stencil_size,
            edge_cost=self.edge_cost, gains=self.gains,
            potential=tuple(self.eikonal.potential.tolist()) if self.eikonal.potential.any() else None,
            elapsed=elapsed, settled=popped, notes=notes, heuristic=False,
        )
        ctg = None
        if whole_field:
            ctg = self._capped(CostToGo(start=start, cost=field_cost,
                                        direction=self.eikonal.directions(edge, tpar, start),
                                        offsets=self.eikonal.tables.offsets, method="eikonal",
                                        elapsed=elapsed))
        return result, ctg

    @staticmethod
    def _agrees(path_cost, field_cost, reduced):
        """Whether a path's cost is within the solver's accuracy (0.5 % of the reduced,
        non-negative, cost) of the field's value at its goal."""
        return path_cost <= field_cost + 5e-3 * abs(reduced) + 1e-9 * (abs(field_cost) + 1.0)

    def _check_starts(self, start, starts):
        """The start cells, checked, duplicates dropped (first kept): one of ``start`` and
        ``starts`` is given."""
        if (start is None) == (starts is None):
            raise InputError("give either one start or a list of starts, not both"
                             if start is not None else "no start given")
        if start is not None:
            return [self.field.check_cell(start, "start")]
        cells, seen = [], set()
        for i, cell in enumerate(starts):
            cell = self.field.check_cell(cell, f"start {i + 1}")
            if cell not in seen:  # a set: a start raster may hold many cells
                seen.add(cell)
                cells.append(cell)
        if not cells:
            raise InputError("no start given (an empty list of starts)")
        return cells

    def _check_points(self, start, goals, starts=None):
        starts = self._check_starts(start, starts)
        goals = [self.field.check_cell(g, f"goal {i + 1}") for i, g in enumerate(goals)]
        return starts, goals

    def _result(self, starts, goals, parent, method, settled, elapsed, refine=None,
                stats=None) -> PlanResult:
        refine = self.refine if refine is None else bool(refine)
        unreachable = [g for g in goals if g not in starts and parent[g] < 0]
        if unreachable:
            shown = ", ".join(f"(col {c}, row {r})" for r, c in unreachable)
            which = "the start" if len(starts) == 1 else "any start"
            within = "" if self.max_cost is None else f" within max_cost {self.max_cost:g}"
            raise UnreachableError(f"no path from {which} reaches goal cell(s) {shown}{within}",
                                   unreachable)
        origin = starts[0] if len(starts) == 1 else None  # None: each goal's nearest start
        paths = [path_of(self, origin, goal, parent) for goal in goals]
        self._check_max_cost(goals, paths)
        notes = []
        if self.tables.clamp and any(p.clamped_arcs for p in paths):
            notes.append("gains clamped: negative arc costs were set to zero")
        if refine and self.slope is not None:
            notes.append("paths not refined: the arc-slope model costs arcs between cell "
                         "centres")
            paths = [graph_path(p) for p in paths]
            refine = False
        elif refine and self.tables.rule == ORIGIN:
            notes.append("paths not refined: refinement costs segments by the segment rule")
        elif refine:
            t1 = time.perf_counter()
            paths = [refine_path(self._polyline_refiner(), p) for p in paths]
            elapsed += time.perf_counter() - t1
        else:
            paths = [graph_path(p) for p in paths]
        if self.tables.unrelaxed:
            notes.append("costs not relaxed (F kept) in " + ", ".join(self.tables.unrelaxed))
        return PlanResult(
            paths=paths, method=method, neighbourhood=self.neighbourhood,
            edge_cost=self.edge_cost, gains=self.gains,
            potential=tuple(self.potential.tolist()) if self.potential.any() else None,
            elapsed=elapsed, settled=settled, notes=notes, heuristic=method == "astar",
            stats=stats, starts=tuple(starts),
        )

    def _check_max_cost(self, goals, paths) -> None:
        """Goals whose least cost (the graph path's) exceeds ``max_cost`` are unreachable."""
        if self.max_cost is None:
            return
        beyond = [g for g, p in zip(goals, paths) if not p.cost <= self.max_cost]
        if beyond:
            shown = ", ".join(f"(col {c}, row {r})" for r, c in beyond)
            raise UnreachableError(f"no path from the start reaches goal cell(s) {shown} within "
                                   f"max_cost {self.max_cost:g}", beyond)

    def _polyline_refiner(self):
        if self._refiner is None:
            self._refiner = Refiner(self.field, self.tables)
        return self._refiner

    def find_negative_loop(self, start=None, *, starts=None):
        """A loop of negative cost reachable from ``start`` (or from any of ``starts``;
        anywhere if neither is given), or None."""
        if self.exact_dijkstra:
            return None  # the potential proves every loop costs ≥ 0
        rows, cols = self.field.shape
        dist = np.full(rows * cols, np.inf)
        parent = np.full(rows * cols, -1, dtype=np.int8)
        cells = () if start is None and starts is None else self._check_starts(start, starts)
        nodes = np.array([self._node(c) for c in cells], dtype=np.int64)
        u, k = label_correcting(self.arrays, self.variant, self._reduction, nodes,
                                np.zeros(len(nodes)), self._arc_tolerance(), dist, parent)
        return None if u == NO_LOOP else loop_of(self, u, k, parent)


def _eikonal_solver(field, solver, gains):
    """``(EikonalSolver or None, note or None)`` for a planner's ``solver`` option."""
    from ..errors import InputError
    from .choices import SOLVERS

    if solver not in SOLVERS:
        raise InputError(f"solver {solver!r}: expected one of {', '.join(SOLVERS)}")
    if solver != "eikonal":
        return None, None
    from .eikonal_solver import EikonalSolver

    eikonal = EikonalSolver(field)
    reason = eikonal.reason
    if reason is None and gains == "clamp" and eikonal.negative:
        reason = "gains='clamp' sets negative arc costs to zero, which only the graph does"
    if reason is None:
        return eikonal, None
    return None, f"eikonal solver not used: {reason}; the graph's search ran instead"


def _slope_model(field):
    """The legend's arc-slope model (:class:`~anisonav.model.legend.ArcSlopeModel`) or None;
    :class:`InputError` when it has no DEM to work on."""
    model = getattr(field.legend, "slope_model", None)
    if model is not None and field.heights is None:
        raise InputError(f"legend {field.legend.source}: the slope_model needs the DEM "
                         "(terrain: dem, or --dem)")
    return model


def _loop_error(loop: NegativeLoop) -> NegativeLoopError:
    return NegativeLoopError(
        f"the map holds {loop.describe()}: no least-cost path exists (gains='clamp' plans "
        "with negative arc costs set to zero)", loop)


def plan(field, start, goals, *, neighbourhood=32, edge_cost="segment", gains="exact",
         relax=True, refine=True, solver="graph"):
    """Least-cost paths from ``start`` to ``goals`` over a compiled field.

    Parameters
    ----------
    field : anisonav.field.Field
    start : (int, int)
        ``(row, col)`` of the start cell.
    goals : sequence of (int, int)
        ``(row, col)`` cells; one search serves them all.
    neighbourhood : {4, 8, 16, 32, 48}
    edge_cost : {'segment', 'origin'}
    gains : {'exact', 'clamp'}
    relax : bool
        Search with each unit's convex envelope ``F**``.
    refine : bool
        Refine the paths into polylines of the continuous domain.
    solver : {'graph', 'eikonal'}

    Returns
    -------
    PlanResult

    Raises
    ------
    InputError
        A start or goal outside the raster or in an impassable cell.
    UnreachableError
        A goal no path reaches.
    NegativeLoopError
        The start reaches a loop of negative cost (only with ``gains='exact'``).
    """
    return Planner(field, neighbourhood, edge_cost, gains, relax, refine, solver).plan(start, goals)


def cost_to_go(field, start, *, neighbourhood=32, edge_cost="segment", gains="exact", relax=True,
               solver="graph"):
    """Accumulated cost from ``start`` to every cell (see :class:`CostToGo`)."""
    return Planner(field, neighbourhood, edge_cost, gains, relax, solver=solver).cost_to_go(start)


def find_negative_loop(field, start=None, *, neighbourhood=32, edge_cost="segment", gains="exact",
                       relax=True):
    """A loop of negative total cost in the map (reachable from ``start`` if given), or None."""
    return Planner(field, neighbourhood, edge_cost, gains, relax).find_negative_loop(start)
