"""The planning API: choose an exact method for the map, run it, account for the paths.

Method choice (docs/model.md §3–4):

1. Find the linear potential ``ℓ`` maximising the least reduced cost per metre ``m`` over the
   directions of the stencil and the units present (:func:`~anisonav.model.loops.max_margin_potential`).
2. ``m ≥ 0``: every reduced arc cost ``w − ⟨ℓ, g⟩`` is ≥ 0, exactly, under both arc-cost rules,
   so Dijkstra on reduced costs is exact; ``⟨ℓ, X_goal − X_start⟩`` is added back.  Towards
   goals it runs as A* on a binary heap; for whole fields, when every reduced arc costs at least
   some Δ > 0, on Dinitz's bucket queue (:mod:`~anisonav.search.exact.buckets`), else on the heap.
3. ``m < 0``: no linear potential exists; a label-correcting search (Bellman–Ford with subtree
   disassembly) on the same reduced costs finds the optimum or a loop of negative cost, which
   is raised as :class:`~anisonav.errors.NegativeLoopError` carrying the
   :class:`~anisonav.search.results.NegativeLoop`.

Paths and loops are accounted for, unit by unit, in :mod:`~anisonav.search.exact.accounting`.
"""
from __future__ import annotations

import time

import numpy as np

from ..errors import InputError, NegativeLoopError
from .assembly import add_notes, capped_cost_to_go, check_max_cost, plan_result
from .choices import EIKONAL_ORDERS, HEURISTICS, resolve_heuristic
from .costs.arcs import build_arc_tables, kernel_arrays, variant
from .costs.reduced import key_limit, reduce_graph, start_seeds, unreduce
from .exact.accounting import loop_of
from .exact.bellman import (
    NO_LOOP,
    label_cap,
    label_correcting,
    least_simple_path_cost,
    negative_loop,
)
from .exact.buckets import HEURISTIC_SHARE, bucket_search
from .exact.dijkstra import NO_FAST_ARCS, dijkstra
from .points import checked_points, checked_starts
from .refine.polyline import Refiner
from .results import CostToGo, NegativeLoop, PlanResult


class Planner:
    """A field prepared for searches with one neighbourhood, arc-cost rule and gains policy.

    Building it tabulates arc costs and solves the potential LP once; every query reuses them.

    Parameters
    ----------
    field : anisonav.field.Field
    neighbourhood : {4, 8, 16, 32, 48}, optional
        The graph's stencil (default 32).
    edge_cost : {'segment', 'origin'}
    gains : {'exact', 'clamp'}
    relax : bool
        Search with each unit's convex envelope ``F**`` (switchbacks where it is below ``F``).
    refine : bool
        Refine planned paths into polylines of the continuous domain (the default of
        :meth:`plan`).
    solver : {'graph', 'eikonal'}
        ``'eikonal'``: cost-to-go fields and paths from the eikonal solver
        (:mod:`~anisonav.search.eikonal.solver`), which converge to the continuum optimum as
        cells shrink; where it cannot serve the field (non-convex costs, gains without a
        linear potential, ``gains='clamp'`` with negative costs) the graph's search runs and
        results say so in their ``notes``.  Loop detection is always the graph's.  The
        ``neighbourhood`` chooses its stencil polygon: 32 or 48 the 32-neighbour one everywhere,
        up to 16 (or none given) the 16-neighbour one wherever it is causal, else the 32 one
        (chosen per cell on terrain fields); ``PlanResult.neighbourhood`` says which was used.
    eikonal_order : {1, 2}
        The eikonal solver's scheme (:class:`~anisonav.search.eikonal.solver.EikonalSolver`):
        2 (default) second order, 1 the first-order one.
    heuristic : {'auto', 'coarse', 'margin'}
        A* heuristic of point-to-point plans on reduced costs: ``'margin'`` the least reduced
        cost per metre times the distance, ``'coarse'`` the coarse lower bounds of
        :mod:`~anisonav.search.astar.coarse` (far fewer cells closed on maps with cheap corridors,
        and faster there from about 1,500² cells: see bench/RESULTS.md); ``'auto'`` (default)
        the coarse bounds on maps of at least
        :data:`~anisonav.search.choices.AUTO_COARSE_CELLS` cells, else the margin.  The
        attribute ``heuristic`` holds the one chosen.  Where ``'auto'`` chose the coarse
        bounds, a plan runs with them only if their bound at the start is at least
        :data:`~anisonav.search.choices.COARSE_GAIN` times the margin's, else with the margin
        (``PlanResult.stats`` is then None).  Both are exact; with several paths of the optimal
        cost they may return different ones.
    corridor : bool
        With the coarse heuristic, first find an upper bound and search only the blocks an
        optimal path can use (:mod:`~anisonav.search.astar.corridor`); reported in ``PlanResult.stats``.
    max_cost : float, optional
        Costs beyond it are not searched (as GRASS ``r.cost max_cost=``): cost-to-go fields are
        ``inf`` (no direction) where the cost exceeds it, and a goal beyond it is unreachable.
        Dijkstra and the bucket queue stop there, which saves the rest of the search; the
        label-correcting search stops at the cap plus the largest gain a simple path can make
        (:mod:`~anisonav.search.exact.bellman`).

    Examples
    --------
    >>> from anisonav.model.legend import parse_legend
    >>> from anisonav.field import compile_field
    >>> legend = parse_legend("units: [{value: 1, name: grass, anisotropy: isotropic, eigenvalue: 4}]")
    >>> planner = Planner(compile_field(np.ones((5, 5), int), legend), neighbourhood=8)
    >>> round(planner.plan((0, 0), [(0, 4)]).paths[0].cost, 9)
    8.0
    """

    def __init__(self, field, neighbourhood=None, edge_cost="segment", gains="exact", relax=True,
                 refine=True, solver="graph", heuristic="auto", corridor=False, max_cost=None,
                 eikonal_order=2):
        _check_options(max_cost, heuristic, eikonal_order)
        self.max_cost = None if max_cost is None else float(max_cost)
        self.heuristic = resolve_heuristic(heuristic, int(field.unit_index.size))
        self.heuristic_auto = heuristic == "auto"  # the coarse bounds then only where they gain
        self.corridor = bool(corridor)
        self.field = field
        self.neighbourhood = 32 if neighbourhood is None else int(neighbourhood)
        self.edge_cost = edge_cost
        self.gains = gains
        self.relax = bool(relax)
        self.refine = bool(refine)
        self.slope_model = _slope_model(field)
        self.notes = []  # said with every result
        if self.slope_model is not None and self.relax and not self.refine:
            self.notes.append("costs not relaxed: an arc-slope model's switchbacks are driven "
                              "by the refinement, which is off")
        self.tables = build_arc_tables(field, self.neighbourhood, edge_cost, gains,
                                       relax and self.slope_model is None)
        self._refiner = None
        self.solver = solver
        self.slope, self.eikonal, self.solver_note = _solvers(
            field, self.tables, self.slope_model, solver, gains, neighbourhood, eikonal_order)
        self.arrays = kernel_arrays(field, self.tables, self.slope)
        kind = variant(field, self.tables, self.slope)
        self.variant = kind
        self.graph = reduce_graph(field, self.tables, self.slope)
        self._fast = None  # the searches' fast path, made on first use
        self._slack = None  # the simple paths' least reduced cost, made on first use

    def fast_arcs(self):
        """The searches' fast path (:func:`_fast_path`), made on first use."""
        if self._fast is None:
            self._fast = _fast_path(self)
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
        """The label-correcting search's cap on reduced labels (``bellman.label_cap``; the
        simple paths' slack computed once, and only with ``max_cost``)."""
        limit = self._limit(starts, shift)
        if limit != np.inf and self._slack is None:
            self._slack = least_simple_path_cost(self)
        return label_cap(limit, self._slack)

    def search(self, starts, goals):
        """One search from the ``starts`` (distinct cells; several: a multi-source search, every
        start at cost 0) towards ``goals`` (none: the whole field)."""
        seeds, shift = self.start_seeds(starts)
        if (goals and self.exact_dijkstra and self.heuristic == "coarse" and len(starts) == 1
                and self.slope is None):
            from .astar.corridor import bounded_search  # loaded only by the coarse heuristic

            found = bounded_search(
                self.field, self.tables, self.arrays, self.potential, self.graph.reduction,
                self.graph.lower, self.variant, starts[0], goals, corridor=self.corridor,
                greatest=self.graph.greatest_arc,
                margin=self.graph.hscale if self.heuristic_auto else None)
            if found is not None:
                dist, parent, stats = found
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
                                    seeds, self.arc_tolerance(), dist, parent,
                                    self._label_bound(starts, shift))
            if u != NO_LOOP:
                raise _loop_error(loop_of(self, u, k, parent))
            settled = int(np.isfinite(dist).sum())
            method = "label-correcting"
        return dist.reshape(rows, cols), parent.reshape(rows, cols), method, settled, None, shift

    def start_seeds(self, starts):
        """The starts' reduced costs, shifted by their least, and that shift
        (:func:`~anisonav.search.costs.reduced.start_seeds`)."""
        return start_seeds(self.graph, self.field, self.slope, starts)

    def arc_tolerance(self) -> float:
        """The least improvement the label-correcting search takes (rounding of the costs)."""
        scale = float(np.abs(self.tables.cost).max()) if self.tables.cost.size else 1.0
        return 1e-12 * max(scale, 1e-300)

    def _unreduce(self, dist, start, shift=0.0):
        return unreduce(self.graph, self.field, self.slope, dist, start, shift)

    def cost_to_go(self, start=None, *, starts=None) -> CostToGo:
        """Accumulated cost from ``start`` (row, col) to every cell, with back-directions.

        ``starts``: several start cells instead, the least cost from any of them (a
        multi-source search); ``CostToGo.allocation`` says which start each cell is nearest.
        """
        starts = checked_starts(self.field, start, starts)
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
        return capped_cost_to_go(ctg, self.max_cost)

    def plan(self, start=None, goals=(), refine=None, *, starts=None, battery=None) -> PlanResult:
        """Least-cost paths from ``start`` to each of ``goals`` (cells as (row, col)), one search.

        ``starts``: several start cells instead of ``start``: each goal's path comes from its
        nearest start (``Path.start``), in one multi-source search.  ``refine`` (default: the
        planner's) turns each graph path into a polyline of the continuous domain
        (:mod:`anisonav.search.refine.polyline`); it needs the ``segment`` rule.  ``battery``: the
        paths that arrive with the most charge (:mod:`~anisonav.search.exact.battery_plan`).
        """
        starts, goals = checked_points(self.field, start, goals, starts)
        if battery is not None:
            return self.battery_plan(battery, goals=goals, starts=starts, refine=refine)[0]
        if self.eikonal is not None and len(starts) == 1:
            return _eikonal_plan(self, starts[0], goals)[0]
        t0 = time.perf_counter()
        _, parent, method, settled, stats, _ = self.search(starts, goals)
        result = plan_result(self, starts, goals, parent, method, settled,
                             time.perf_counter() - t0, refine, stats)
        add_notes(self, result, starts)
        return result

    def battery_plan(self, battery, start=None, goals=(), *, starts=None, whole_field=False,
                     refine=None):
        """``(PlanResult, ChargeSearch)`` of :meth:`plan` with a ``battery``; ``whole_field``:
        the search covers every cell (``ChargeSearch.charge_raster``)."""
        from .exact.battery_plan import plan_with_battery

        starts, goals = checked_points(self.field, start, goals, starts)
        return plan_with_battery(self, battery, starts, goals, whole_field, refine)

    def plan_and_cost_to_go(self, start=None, goals=(), refine=None, *,
                            starts=None) -> tuple[PlanResult, CostToGo]:
        """:meth:`plan` and :meth:`cost_to_go` from one start (or several ``starts``): one
        whole-field search serves both unless the plan runs as A* (:attr:`uses_heuristic`),
        whose paths would then differ from :meth:`plan`'s among equal-cost alternatives."""
        starts, goals = checked_points(self.field, start, goals, starts)
        if self.eikonal is not None and len(starts) == 1:
            return _eikonal_plan(self, starts[0], goals)
        if self.uses_heuristic and len(goals):
            return (self.plan(goals=goals, refine=refine, starts=starts),
                    self.cost_to_go(starts=starts))
        t0 = time.perf_counter()
        dist, parent, method, settled, _, shift = self.search(starts, [])
        elapsed = time.perf_counter() - t0
        result = plan_result(self, starts, goals, parent, method, settled, elapsed, refine)
        add_notes(self, result, starts)
        return result, self._cost_to_go(starts, dist, parent, method, elapsed, shift)

    def check_max_cost(self, goals, paths) -> None:
        """Goals whose least cost (the graph path's) exceeds ``max_cost`` are unreachable."""
        check_max_cost(self.max_cost, goals, paths)
    def polyline_refiner(self) -> Refiner:
        """The refiner of this planner's field and tables, made on first use."""
        if self._refiner is None:
            self._refiner = Refiner(self.field, self.tables, self.slope, self.relax)
        return self._refiner

    def find_negative_loop(self, start=None, *, starts=None):
        """A loop of negative cost reachable from ``start`` (or from any of ``starts``;
        anywhere if neither is given), or None."""
        if self.exact_dijkstra:
            return None  # the potential proves every loop costs ≥ 0
        return negative_loop(self, () if start is None and starts is None
                             else checked_starts(self.field, start, starts))


def _eikonal_plan(planner, start, goals):
    """``(PlanResult, CostToGo)`` from the eikonal solver (its whole field)."""
    from .eikonal.plan import eikonal_plan

    return eikonal_plan(planner, start, goals, True)


def _fast_path(planner):
    """The cells whose arcs all lie in one unit, and those arcs' reduced costs
    (:func:`~anisonav.search.astar.bounded.fast_arcs`; none with per-cell coefficients or an
    arc-slope model, whose arcs differ cell by cell)."""
    if planner.slope is not None:
        return NO_FAST_ARCS
    from .astar.bounded import fast_arcs

    return fast_arcs(planner.field, planner.tables, planner.arrays, planner.graph.reduction)


def _check_options(max_cost, heuristic, eikonal_order) -> None:
    """Refuse option values no planner takes (InputError, exit 2)."""
    if max_cost is not None and not float(max_cost) >= 0:
        raise InputError(f"max_cost {max_cost!r}: expected a number ≥ 0")
    if heuristic not in HEURISTICS:
        raise InputError(f"heuristic must be one of {list(HEURISTICS)}, not {heuristic!r}")
    if eikonal_order not in EIKONAL_ORDERS:
        raise InputError(f"eikonal_order {eikonal_order!r}: expected one of "
                         f"{', '.join(map(str, EIKONAL_ORDERS))}")


def _solvers(field, tables, slope_model, solver, gains, neighbourhood, order):
    """``(slope arcs or None, EikonalSolver or None, note or None)`` of a planner: an arc-slope
    model's arcs are the graph's, so it takes no eikonal solver (the choice checked all the same)."""
    if slope_model is None:
        return (None, *_eikonal_solver(field, solver, gains, neighbourhood, order))
    from .costs.slopes import prepare_slope_arcs

    _eikonal_solver(field, solver, gains, neighbourhood, order)
    note = ("eikonal solver not used: the arc-slope model is the graph's; the graph's search "
            "ran instead" if solver == "eikonal" else None)
    return prepare_slope_arcs(slope_model, field, tables), None, note


def _eikonal_solver(field, solver, gains, neighbourhood=None, order=2):
    """``(EikonalSolver or None, note or None)`` for a planner's ``solver`` option; its polygon
    from the ``neighbourhood`` (see :class:`Planner`)."""
    from ..errors import InputError
    from .choices import SOLVERS

    if solver not in SOLVERS:
        raise InputError(f"solver {solver!r}: expected one of {', '.join(SOLVERS)}")
    if solver != "eikonal":
        return None, None
    from .eikonal.solver import EikonalSolver

    wide = neighbourhood is not None and neighbourhood > 16
    eikonal = EikonalSolver(field, stencil_size=32 if wide else None, eikonal_order=order)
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
