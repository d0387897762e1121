"""A search's parents → its :class:`~anisonav.search.results.PlanResult`: each goal's path
traced and accounted for, refined where the planner refines, checked against ``max_cost``,
with the notes a result carries; a cost-to-go field capped at ``max_cost``."""
from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ..errors import UnreachableError
from .choices import ORIGIN
from .exact.accounting import path_of
from .refine.polyline import graph_path, refine_path
from .results import CostToGo, PlanResult


def check_max_cost(max_cost, goals, paths) -> None:
    """Goals (cells) whose least cost, the graph path's, exceeds ``max_cost`` are unreachable."""
    if max_cost is None:
        return
    beyond = [g for g, p in zip(goals, paths)
              if not (p.graph_cost if p.graph_cost is not None else p.cost) <= max_cost]
    if beyond:
        raise UnreachableError.for_goals(beyond, max_cost=max_cost)


def _finished_paths(planner, paths, refine, notes):
    """The graph paths refined (or not) as the planner's options allow; the time refining took."""
    if refine and planner.tables.rule == ORIGIN:
        notes.append("paths not refined: refinement costs segments by the segment rule")
        return paths, 0.0
    if not refine:
        return [graph_path(p) for p in paths], 0.0
    t0 = time.perf_counter()
    refiner = planner.polyline_refiner()
    return [refine_path(refiner, p) for p in paths], time.perf_counter() - t0


def plan_result(planner, starts, goals, parent, method, settled, elapsed, refine=None,
                stats=None) -> PlanResult:
    """The result of a search from ``starts`` whose arriving offsets are ``parent``."""
    refine = planner.refine if refine is None else bool(refine)
    unreachable = [g for g in goals if g not in starts and parent[g] < 0]
    if unreachable:
        raise UnreachableError.for_goals(unreachable, several_starts=len(starts) > 1,
                                         max_cost=planner.max_cost)
    origin = starts[0] if len(starts) == 1 else None  # None: each goal's nearest start
    paths = [path_of(planner, origin, goal, parent) for goal in goals]
    check_max_cost(planner.max_cost, goals, paths)
    notes = []
    if planner.tables.clamp and any(p.clamped_arcs for p in paths):
        notes.append("gains clamped: negative arc costs were set to zero")
    paths, refining = _finished_paths(planner, paths, refine, notes)
    if planner.tables.unrelaxed:
        notes.append("costs not relaxed (F kept) in " + ", ".join(planner.tables.unrelaxed))
    return PlanResult(
        paths=paths, method=method, neighbourhood=planner.neighbourhood,
        edge_cost=planner.edge_cost, gains=planner.gains,
        potential=tuple(planner.potential.tolist()) if planner.potential.any() else None,
        elapsed=elapsed + refining, settled=settled, notes=notes, heuristic=method == "astar",
        stats=stats, starts=tuple(starts),
    )


def add_notes(planner, result, starts) -> None:
    """The planner's own notes (the options it could not honour) added to a result."""
    result.notes.extend(planner.notes)
    if planner.eikonal is not None and len(starts) > 1:
        result.notes.append("eikonal solver not used: it takes one start; the graph's "
                            "search ran from the several starts instead")
    if planner.solver_note:
        result.notes.append(planner.solver_note)


def capped_cost_to_go(ctg: CostToGo, max_cost) -> CostToGo:
    """``ctg`` with the cells dearer than ``max_cost`` unreached (cost ``inf``, no direction)."""
    if max_cost is None:
        return ctg
    beyond = ~(ctg.cost <= max_cost)
    for start in ctg.starts or (ctg.start,):
        beyond[start] = False
    if not beyond.any():
        return ctg
    direction = np.where(beyond, -1, ctg.direction).astype(ctg.direction.dtype)
    return replace(ctg, cost=np.where(beyond, np.inf, ctg.cost), direction=direction)
