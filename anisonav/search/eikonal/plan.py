"""Plans from the eikonal solver, checked against the field they come from.

The solver (:mod:`~anisonav.search.eikonal.solver`) gives the cost-to-go field and back-tracked
paths.  A back-tracked path dearer than the field beyond the solver's accuracy (thin features
the bilinear interpolation of directions blurs: a road a few cells wide) is compared with the
path along each cell's own upwind direction and with the graph's path, costed alike; the
cheapest real path is given, with a note.
"""
from __future__ import annotations

import time

import numpy as np

from ...errors import UnreachableError
from ..exact.accounting import trace
from ..results import CostToGo, PlanResult

#: A path agrees with the field when within this share of the reduced (non-negative) cost.
ACCURACY = 5e-3


def _agrees(path_cost, field_cost, reduced):
    """Whether a path's cost is within the solver's accuracy of the field's value at its goal."""
    return path_cost <= field_cost + ACCURACY * abs(reduced) + 1e-9 * (abs(field_cost) + 1.0)


def eikonal_plan(planner, start, goals, whole_field=False):
    """``(PlanResult, CostToGo or None)``: paths from ``start`` to ``goals`` (and the whole
    field, if ``whole_field``) from ``planner``'s eikonal solver.

    A goal whose back-tracking fails, or gives a path dearer than the field beyond the solver's
    accuracy, gets the cheapest of the alternatives below, with a note.
    """
    t0 = time.perf_counter()
    paths, dist, edge, tpar, popped = planner.eikonal.plan(start, goals, whole_field)
    elapsed = time.perf_counter() - t0
    unreachable = [g for g, p in zip(goals, paths) if p is None and not np.isfinite(dist[g])]
    if unreachable:
        raise UnreachableError.for_goals(unreachable)
    notes = []
    if planner.eikonal.relaxed:
        notes.append(f"eikonal solver: unit(s) {', '.join(planner.eikonal.relaxed)} cost their "
                     "convex envelope F** (the optimum zig-zags finer than a cell)")
    # A back-tracked path dearer than the field beyond the solver's accuracy (thin features
    # the bilinear interpolation of directions blurs: a road a few cells wide) is compared
    # with the graph's path, costed like it; the cheaper real path is given.
    reduced = [float(dist[g]) for g in goals]
    field_cost = planner.eikonal.unreduce(dist, start) if whole_field else None  # in place
    if field_cost is not None and planner.max_cost is not None:
        beyond = [g for g in goals if not field_cost[g] <= planner.max_cost]
        if beyond:  # unreachable within the cap, before any back-tracking
            raise UnreachableError.for_goals(beyond, max_cost=planner.max_cost)
    suspect = [i for i, (g, p) in enumerate(zip(goals, paths))
               if p is None or (field_cost is not None and not _agrees(
                   p.cost, field_cost[g], reduced[i]))]
    if suspect:
        _, parent, _, _, _, _ = planner.search([start], [])
        for i in suspect:
            goal = goals[i]
            points = planner.eikonal.trace(dist, edge, tpar, start, goal, nearest=True)
            nearest = None if points is None else planner.eikonal.path(points, start, goal)
            graph = None
            if parent[goal] >= 0 or tuple(goal) == tuple(start):  # max_cost may stop it short
                cells = trace(parent, planner.tables.offsets, start, goal).astype(float)
                graph = planner.eikonal.path(cells, start, goal)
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
    planner.check_max_cost(goals, paths)
    result = PlanResult(
        paths=paths, method="eikonal", neighbourhood=planner.eikonal.stencil_size,
        edge_cost=planner.edge_cost, gains=planner.gains,
        potential=tuple(planner.eikonal.potential.tolist()) if planner.eikonal.potential.any() else None,
        elapsed=elapsed, settled=popped, notes=notes, heuristic=False,
    )
    ctg = None
    if whole_field:
        ctg = planner.cap_cost_to_go(CostToGo(start=start, cost=field_cost,
                                    direction=planner.eikonal.directions(edge, tpar, start),
                                    offsets=planner.eikonal.tables.offsets, method="eikonal",
                                    elapsed=elapsed))
    return result, ctg
