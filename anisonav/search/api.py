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
from .accounting import loop_of, path_of
from .arcs import build_arc_tables, kernel_arrays, variant
from .bellman import NO_LOOP, gaining_cells, label_correcting, simple_path_slack
from .buckets import HEURISTIC_SHARE, bucket_search
from .choices import HEURISTICS, ORIGIN, resolve_heuristic
from .dijkstra import NO_FAST_ARCS, dijkstra
from .polyline import Refiner, graph_path, refine_path
from .reduced import key_limit, reduce_graph, start_seeds, unreduce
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
        self.graph = reduce_graph(field, self.tables, self.slope)
        self._fast = None  # the searches' fast path, made on first use

    def fast_arcs(self):
        """The cells whose arcs all lie in one unit, and those arcs' reduced costs, for the
        searches' fast path (:func:`~anisonav.search.bounded.fast_arcs`; none with per-cell
        coefficients or an arc-slope model, whose arcs differ cell by cell)."""
        if self._fast is None:
            from .bounded import fast_arcs

            self._fast = NO_FAST_ARCS if self.slope is not None else fast_arcs(
                self.field, self.tables, self.arrays, self.graph.reduction)
        return self._fast

    # -- method choice -------------------------------------------------------------------
    @property
    def potential(self) -> np.ndarray:
        """The linear potential ``ℓ`` the searches reduce arcs by."""
        return self.graph.potential

    @property
    def margin(self) -> float:
        """The least reduced cost per metre (``-inf``: Dijkstra is not exact)."""
        return self.graph.margin

    @property
    def exact_dijkstra(self) -> bool:
        """Whether every reduced arc is ≥ 0 (Dijkstra / A*), else label-correcting."""
        return self.graph.exact_dijkstra

    @property
    def uses_buckets(self) -> bool:
        """Whether whole-field searches run on Dinitz's bucket queue (else a binary heap)."""
        return self.graph.uses_buckets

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
        return self.exact_dijkstra and (self.heuristic == "coarse" or self.graph.hscale > 0)

    # -- searches --------------------------------------------------------------------------
    def _node(self, cell) -> int:
        return cell[0] * self.field.shape[1] + cell[1]

    def _limit(self, starts, shift=0.0) -> float:
        return key_limit(self.graph, self.field, self.slope, self.max_cost, starts, shift)

    def _label_bound(self, starts, shift=0.0) -> float:
        """The label-correcting search's cap on reduced labels: ``_limit − slack``, ``slack``
        the least reduced cost of a simple path (:mod:`~anisonav.search.bellman`; computed
        once per planner, and only with ``max_cost``)."""
        limit = self._limit(starts, shift)
        if limit == np.inf:
            return np.inf
        if getattr(self, "_slack", None) is None:
            candidates = gaining_cells(self.field, self.tables, self.slope, self.graph.reduction)
            self._slack = -np.inf if candidates is None else float(
                simple_path_slack(self.arrays, self.variant, self.graph.reduction, candidates))
        if self._slack == -np.inf:
            return np.inf  # no cheap bound: the search runs whole and its field is masked
        bound = limit - self._slack
        return bound + 1e-9 * max(abs(bound), abs(self._slack), 1.0)  # rounding: keep C's cells

    def search(self, starts, goals):
        """One search from the ``starts`` (distinct cells; several: a multi-source search, every
        start at cost 0) towards ``goals`` (none: the whole field)."""
        seeds, shift = self.start_seeds(starts)
        if (goals and self.exact_dijkstra and self.heuristic == "coarse" and len(starts) == 1
                and self.slope is None):
            from .corridor import bounded_search  # loaded only by the coarse heuristic

            dist, parent, stats = bounded_search(
                self.field, self.tables, self.arrays, self.potential, self.graph.reduction,
                self.graph.lower, self.variant, starts[0], goals, corridor=self.corridor,
                greatest=self.graph.greatest_arc)
            return dist, parent, "astar", stats.settled, stats, shift
        rows, cols = self.field.shape
        dist = np.full(rows * cols, np.inf)
        parent = np.full(rows * cols, -1, dtype=np.int8)
        goal_nodes = np.array([self._node(g) for g in goals], dtype=np.int64)
        start_nodes = np.array([self._node(c) for c in starts], dtype=np.int64)
        astar = len(goals) > 0 and self.graph.hscale > 0
        width, ring = self.graph.rings[astar]
        jac = self.field.jacobians[0]
        if self.exact_dijkstra and ring:
            hscale = HEURISTIC_SHARE * self.graph.hscale if astar else 0.0
            settled = bucket_search(
                self.arrays, self.variant, self.graph.reduction, self.graph.lower, width, ring,
                start_nodes, seeds, goal_nodes, hscale, jac, dist, parent,
                self._limit(starts, shift), self.fast_arcs())
            method = "astar" if astar else "dijkstra"
        elif self.exact_dijkstra:
            hscale = self.graph.hscale if astar else 0.0
            settled = dijkstra(self.arrays, self.variant, self.graph.reduction, self.graph.lower,
                               start_nodes, seeds, goal_nodes, hscale, jac, dist, parent,
                               self._limit(starts, shift), self.fast_arcs())
            method = "astar" if astar else "dijkstra"
        else:
            u, k = label_correcting(self.arrays, self.variant, self.graph.reduction, start_nodes,
                                    seeds, self._arc_tolerance(), dist, parent,
                                    self._label_bound(starts, shift))
            if u != NO_LOOP:
                raise _loop_error(loop_of(self, u, k, parent))
            settled = int(np.isfinite(dist).sum())
            method = "label-correcting"
        return dist.reshape(rows, cols), parent.reshape(rows, cols), method, settled, None, shift

    def start_seeds(self, starts):
        """The starts' reduced costs, shifted by their least, and that shift
        (:func:`~anisonav.search.reduced.start_seeds`)."""
        return start_seeds(self.graph, self.field, self.slope, starts)

    def _arc_tolerance(self) -> float:
        scale = float(np.abs(self.tables.cost).max()) if self.tables.cost.size else 1.0
        return 1e-12 * max(scale, 1e-300)

    def _unreduce(self, dist, start, shift=0.0):
        return unreduce(self.graph, self.field, self.slope, dist, start, shift)

    def cost_to_go(self, start=None, *, starts=None) -> CostToGo:
        """Accumulated cost from ``start`` (row, col) to every cell, with back-directions.

        ``starts``: several start cells instead, the least cost from any of them (a
        multi-source search); ``CostToGo.allocation`` says which start each cell is nearest.
        """
        starts = self._check_starts(start, starts)
        if self.eikonal is not None and len(starts) == 1:
            return self.cap_cost_to_go(self.eikonal.cost_to_go(starts[0]))
        t0 = time.perf_counter()
        dist, parent, method, _, _, shift = self.search(starts, [])
        return self._cost_to_go(starts, dist, parent, method, time.perf_counter() - t0, shift)

    def _cost_to_go(self, starts, dist, parent, method, elapsed, shift=0.0) -> CostToGo:
        cost = self._unreduce(dist, starts[0], shift)
        return self.cap_cost_to_go(CostToGo(start=starts[0], cost=cost, direction=parent,
                                     offsets=self.tables.offsets, method=method, elapsed=elapsed,
                                     starts=tuple(starts)))

    def cap_cost_to_go(self, ctg: CostToGo) -> CostToGo:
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

    def plan(self, start=None, goals=(), refine=None, *, starts=None, battery=None) -> PlanResult:
        """Least-cost paths from ``start`` to each of ``goals`` (cells as (row, col)), one search.

        ``starts``: several start cells instead of ``start``: each goal's path comes from its
        nearest start (``Path.start``), in one multi-source search.  ``refine`` (default: the
        planner's) turns each graph path into a polyline of the continuous domain
        (:mod:`anisonav.search.polyline`); it needs the ``segment`` rule.  ``battery``
        (:class:`~anisonav.search.battery.Battery`): the paths that arrive with the most charge
        instead, graph paths with their ``Path.battery``
        (:mod:`~anisonav.search.battery_plan`).
        """
        starts, goals = self._check_points(start, goals, starts)
        if battery is not None:
            return self.battery_plan(battery, goals=goals, starts=starts)[0]
        if self.eikonal is not None and len(starts) == 1:
            return self._eikonal_plan(starts[0], goals, whole_field=True)[0]
        t0 = time.perf_counter()
        _, parent, method, settled, stats, _ = self.search(starts, goals)
        result = self.result_from_parents(starts, goals, parent, method, settled, time.perf_counter() - t0,
                              refine, stats)
        self._add_notes(result, starts)
        return result

    def battery_plan(self, battery, start=None, goals=(), *, starts=None, whole_field=False):
        """``(PlanResult, ChargeSearch)`` of :meth:`plan` with a ``battery``; ``whole_field``:
        the search covers every cell (``ChargeSearch.charge_raster``)."""
        from .battery_plan import plan_with_battery

        starts, goals = self._check_points(start, goals, starts)
        return plan_with_battery(self, battery, starts, goals, whole_field)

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
        dist, parent, method, settled, _, shift = self.search(starts, [])
        elapsed = time.perf_counter() - t0
        result = self.result_from_parents(starts, goals, parent, method, settled, elapsed, refine)
        self._add_notes(result, starts)
        return result, self._cost_to_go(starts, dist, parent, method, elapsed, shift)

    def _eikonal_plan(self, start, goals, whole_field=False):
        from .eikonal_plan import eikonal_plan

        return eikonal_plan(self, start, goals, whole_field)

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

    def result_from_parents(self, starts, goals, parent, method, settled, elapsed, refine=None,
                stats=None) -> PlanResult:
        refine = self.refine if refine is None else bool(refine)
        unreachable = [g for g in goals if g not in starts and parent[g] < 0]
        if unreachable:
            raise UnreachableError.for_goals(unreachable, several_starts=len(starts) > 1,
                                             max_cost=self.max_cost)
        origin = starts[0] if len(starts) == 1 else None  # None: each goal's nearest start
        paths = [path_of(self, origin, goal, parent) for goal in goals]
        self.check_max_cost(goals, paths)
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

    def check_max_cost(self, goals, paths) -> None:
        """Goals whose least cost (the graph path's) exceeds ``max_cost`` are unreachable."""
        if self.max_cost is None:
            return
        beyond = [g for g, p in zip(goals, paths) if not p.cost <= self.max_cost]
        if beyond:
            raise UnreachableError.for_goals(beyond, max_cost=self.max_cost)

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
        u, k = label_correcting(self.arrays, self.variant, self.graph.reduction, nodes,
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
