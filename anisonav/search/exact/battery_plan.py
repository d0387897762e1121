"""Plans with a finite battery: the most charge at every cell, and the paths that arrive with it.

The search (``engine/exact/battery.hpp``, ``battery_loops.hpp``, one template over the arc-cost
variants) keeps one label per cell, its best charge.  Where the planner's potential makes every
reduced arc ≥ 0 it is label-setting (Dijkstra / A* on the binary heap, keyed by the deficit
``B − b`` less the potential); otherwise label-correcting, where a loop that gains is a place to
charge: its anchor cell is charged to what driving it to exhaustion gives, and a path through
the anchor drives it as many laps as pay (:func:`~anisonav.search.exact.battery_drive.drive`).

A goal no charge reaches raises :class:`~anisonav.errors.UnreachableError` with the least
initial charge that would reach it, found by bisection over the initial charge with the same
search (reachability only grows with the initial charge), or saying that none would.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ... import _engine
from ...errors import InputError, UnreachableError
from ..refine.polyline import graph_path
from ..results import PlanResult
from .accounting import path_along, trace
from .battery import Battery
from .battery_drive import RELATIVE_TOLERANCE, drive, heights_of
from .battery_refine import refine_battery_paths

__all__ = ["ChargeSearch", "charge_search", "battery_plan", "plan_with_battery",
           "least_initial_charge"]

#: The least initial charge is reported to this share of the capacity (rounded up).
CHARGE_RESOLUTION = 1e-6


@dataclass(frozen=True, eq=False)
class ChargeSearch:
    """One battery search from ``start``.

    Attributes
    ----------
    charge : (rows, cols) float64
        The most charge one can arrive with (``-inf`` where unreached).
    parent : (rows, cols) int8
        The arc each cell is reached by (-1: the start and unreached cells).
    loops : dict
        ``{anchor cell: [(order, cells (N, 2), top, entry), ...]}``: the charging loops found
        (``order`` their rank in the order found), each one lap's cells from its anchor, the
        charge driving it gives the anchor and the anchor's charge it was found from.
    method : str
        ``'astar'``, ``'dijkstra'`` or ``'label-correcting'``.
    scanned : int
        Cells scanned.
    """

    start: tuple
    battery: Battery
    charge: np.ndarray
    parent: np.ndarray
    loops: dict
    method: str
    scanned: int

    @property
    def charge_raster(self) -> np.ndarray:
        """``charge`` with NaN where unreached (``--charge-raster``)."""
        return np.where(np.isfinite(self.charge), self.charge, np.nan)


def charge_search(planner, battery: Battery, start, goals=(), initial=None) -> ChargeSearch:
    """The battery search from ``start`` (row, col) towards ``goals`` (none: every cell);
    ``initial``: another initial charge than the battery's (the bisection's)."""
    field = planner.field
    rows, cols = field.shape
    charge = np.full(rows * cols, -np.inf)
    parent = np.full(rows * cols, -1, dtype=np.int8)
    gain, heights = heights_of(planner)
    ordered = planner.exact_dijkstra
    per_col = per_row = 0.0
    if ordered and planner.potential.any():
        per_col, per_row = (float(v) for v in planner.potential @ field.jacobians[0])
    b0 = battery.charge if initial is None else float(initial)
    tolerance = RELATIVE_TOLERANCE * max(battery.capacity, 1.0)
    request = (int(start[0] * cols + start[1]), battery.capacity, b0, battery.reserve,
               float(gain), per_col, per_row, tolerance)
    goal_nodes = np.array([g[0] * cols + g[1] for g in goals], dtype=np.int64)
    hscale = planner.graph.hscale if len(goals) and ordered else 0.0
    scanned, anchors, first, cells, tops, entries = _engine.exact_battery(
        planner.arrays, planner.variant, request, heights, planner.graph.reduction, ordered,
        goal_nodes, float(hscale),
        np.ascontiguousarray(field.jacobians[0], dtype=np.float64), charge, parent)
    loops = {}
    for i, anchor in enumerate(anchors):
        nodes = np.asarray(cells[first[i]:first[i + 1]], dtype=np.int64)
        lap = np.stack([nodes // cols, nodes % cols], axis=1)
        loops.setdefault((anchor // cols, anchor % cols), []).append(
            (i, lap, float(tops[i]), float(entries[i])))
    method = "label-correcting" if not ordered else ("astar" if hscale > 0 else "dijkstra")
    return ChargeSearch(start=tuple(start), battery=battery, charge=charge.reshape(rows, cols),
                        parent=parent.reshape(rows, cols), loops=loops, method=method,
                        scanned=int(scanned))


def _reaches(planner, battery, start, goal, initial) -> bool:
    found = charge_search(planner, battery, start, [goal], initial=initial)
    return bool(np.isfinite(found.charge[goal]))


def least_initial_charge(planner, battery: Battery, start, goal) -> float | None:
    """The least initial charge from which ``goal`` is reached with this battery's capacity and
    reserve (rounded up to :data:`CHARGE_RESOLUTION` of the capacity), or None if even a full
    battery does not reach it.  Bisection: reachability only grows with the initial charge."""
    full = battery.capacity
    if not _reaches(planner, battery, start, goal, full):
        return None
    step = CHARGE_RESOLUTION * full
    low, high = battery.reserve, full  # the reserve itself allows no arc that costs energy
    while high - low > step:
        middle = 0.5 * (low + high)
        if _reaches(planner, battery, start, goal, middle):
            high = middle
        else:
            low = middle
    return min(math.ceil(high / step) * step, full)


def _unreachable(planner, battery, start, goals):
    parts = []
    for goal in goals:
        least = least_initial_charge(planner, battery, start, goal)
        why = (f"the least initial charge that would is {least:.6g}" if least is not None else
               f"no initial charge would, not even a full battery of {battery.capacity:g}")
        parts.append(f"goal cell (col {goal[1]}, row {goal[0]}) with this battery "
                     f"({battery.describe()}): {why}")
    return UnreachableError("no path from the start reaches " + "; ".join(parts), goals)


def plan_with_battery(planner, battery, starts, goals, whole_field=False, refine=None):
    """:func:`battery_plan` for :meth:`~anisonav.search.api.Planner.plan`'s checked points:
    one start, no ``max_cost`` (the battery bounds the energy); ``refine`` None: the
    planner's."""
    if len(starts) > 1:
        raise InputError("--battery plans from one start, not several")
    if planner.max_cost is not None:
        raise InputError("--battery takes no --max-cost: the battery's charge bounds the energy")
    refine = planner.refine if refine is None else bool(refine)
    result, found = battery_plan(planner, battery, starts[0], goals, whole_field, refine)
    result.notes.extend(planner.notes)
    if planner.eikonal is not None:
        result.notes.append("eikonal solver not used: the battery's search is the graph's")
    elif planner.solver_note:
        result.notes.append(planner.solver_note)
    return result, found


def battery_plan(planner, battery: Battery, start, goals, whole_field=False, refine=False):
    """``(PlanResult, ChargeSearch)``: the paths from ``start`` to ``goals`` that arrive with
    the most charge, with their :class:`~anisonav.search.exact.battery.BatteryUse` (refined where
    ``refine`` and the polyline keeps the battery's rules: :mod:`.battery_refine`);
    ``whole_field``: the search covers every cell (for the charge raster)."""
    if not isinstance(battery, Battery):
        raise InputError(f"battery {battery!r}: expected a Battery(capacity, charge, reserve)")
    t0 = time.perf_counter()
    found = charge_search(planner, battery, start, () if whole_field else goals)
    unreached = [g for g in goals if not np.isfinite(found.charge[g])]
    if unreached:
        raise _unreachable(planner, battery, start, unreached)
    paths = []
    for goal in goals:
        cells = trace(found.parent, planner.tables.offsets, start, goal)
        driven, use = drive(planner, battery, cells, found)
        paths.append(replace(graph_path(path_along(planner, driven)), battery=use))
    notes = [f"battery: {battery.describe()}; the most charge on arrival ({found.method})"]
    short = [p for p in paths if p.battery.charge_end < found.charge[p.goal] - 1e-9 * battery.capacity]
    for p in short:
        notes.append(f"the path to goal cell (col {p.goal[1]}, row {p.goal[0]}) arrives with "
                     f"{p.battery.charge_end:.6g}, below the {found.charge[p.goal]:.6g} the search "
                     "found: a charging loop nested in another one's lap was not driven in full")
    if refine:
        paths = refine_battery_paths(planner, battery, paths, notes)
    if any(p.battery.charging_loops for p in paths):
        notes.append("a path drives a loop that gains to charge the battery "
                     "(charging_loops)")
    result = PlanResult(
        paths=paths, method=found.method, neighbourhood=planner.neighbourhood,
        edge_cost=planner.edge_cost, gains=planner.gains,
        potential=tuple(planner.potential.tolist()) if planner.potential.any() else None,
        elapsed=time.perf_counter() - t0, settled=found.scanned, notes=notes,
        heuristic=found.method == "astar", starts=(tuple(start),))
    return result, found
