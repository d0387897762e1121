"""Plans with a finite battery: the most charge at every cell, and the paths that arrive with it.

The search (``engine/exact/battery.hpp``, ``battery_loops.hpp``, one template over the arc-cost
variants) keeps one label per cell, its best charge.  Where the planner's potential makes every
reduced arc ≥ 0 it is label-setting (Dijkstra / A* on the binary heap, keyed by the deficit
``B − b`` less the potential); otherwise label-correcting, where a loop that gains is a place to
charge: its anchor cell is charged to what driving it to exhaustion gives, and a path through
the anchor drives it as many laps as pay (:func:`drive`).

A goal no charge reaches raises :class:`~anisonav.errors.UnreachableError` with the least
initial charge that would reach it, found by bisection over the initial charge with the same
search (reachability only grows with the initial charge), or saying that none would.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from .. import _engine
from ..errors import InputError, UnreachableError
from .accounting import arc_indices, path_along, trace
from .battery import Battery, BatteryUse, ChargingLoop
from .polyline import graph_path
from .reduced import height_gain
from .results import PlanResult

__all__ = ["ChargeSearch", "charge_search", "battery_plan", "plan_with_battery",
           "least_initial_charge", "drive"]

#: Charges compare with this tolerance, relative to the capacity.
RELATIVE_TOLERANCE = 1e-10
#: A path drives one loop at most this many laps (a loop that gains almost nothing).
MAX_LAPS = 100_000
#: Arcs tried while working out a path's laps (nested loops each drive their own): beyond,
#: no more laps are tried, and the plan says the path arrives with less than the search found.
DRIVE_BUDGET = 200_000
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


def _heights(planner):
    gain = height_gain(planner.field, planner.slope)
    if not gain:
        return 0.0, np.zeros((0, 0))
    return gain, np.ascontiguousarray(planner.field.heights, dtype=np.float64)


def charge_search(planner, battery: Battery, start, goals=(), initial=None) -> ChargeSearch:
    """The battery search from ``start`` (row, col) towards ``goals`` (none: every cell);
    ``initial``: another initial charge than the battery's (the bisection's)."""
    field = planner.field
    rows, cols = field.shape
    charge = np.full(rows * cols, -np.inf)
    parent = np.full(rows * cols, -1, dtype=np.int8)
    gain, heights = _heights(planner)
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


def arc_energies(planner, cells) -> np.ndarray:
    """The energy of each arc ``cells[i] → cells[i + 1]``."""
    cells = np.ascontiguousarray(cells, dtype=np.int64).reshape(-1, 2)
    out = np.zeros(max(len(cells) - 1, 0))
    if len(out):
        gain, heights = _heights(planner)
        ks = arc_indices(planner.tables.offsets, cells)
        _engine.exact_arc_energies(planner.arrays, planner.variant, float(gain), heights,
                                   cells[:-1], ks, out)
    return out


class _Drive:
    """The charge along a path as it is driven, vertex by vertex, from ``charge``."""

    def __init__(self, battery: Battery, charge: float):
        self.battery = battery
        self.charge = charge
        self.profile = []   # the charge after each arc
        self.cells = []     # the cells each arc reaches
        self.wasted = 0.0
        self.loops = []     # ChargingLoop, vertices counted from this drive's first arc
        self.feasible = True
        self.pumped = False  # whether it drove a loop's laps

    def arc(self, cell, energy) -> None:
        left = self.charge - float(energy)
        full = self.battery.capacity
        self.feasible = self.feasible and left >= self.battery.reserve
        self.wasted += max(left - full, 0.0)
        self.charge = min(left, full)
        self.profile.append(self.charge)
        self.cells.append(cell)

    def extend(self, other) -> None:
        """Continue with what ``other`` drove from this drive's charge."""
        shift = len(self.profile)
        self.loops.extend(replace(loop, first_vertex=loop.first_vertex + shift,
                                  last_vertex=loop.last_vertex + shift) for loop in other.loops)
        self.profile.extend(other.profile)
        self.cells.extend(other.cells)
        self.wasted += other.wasted
        self.charge = other.charge


class _Transfer:
    """What driving a fixed sequence of arcs does to the charge: ``b ↦ min(b − cost, top)``
    from any ``b ≥ least`` (a composition of arcs ``b ↦ min(b − c, B)`` keeps this form)."""

    def __init__(self, battery):
        self.battery, self.cost, self.top, self.least = battery, 0.0, battery.capacity, -np.inf

    def arc(self, c) -> None:
        reserve = self.battery.reserve
        self.least = max(self.least, reserve + c + self.cost)
        if self.top - c < reserve:
            self.least = np.inf  # no charge drives it
        self.cost += c
        self.top = min(self.top - c, self.battery.capacity)

    def then(self, other, times=1) -> None:
        for _ in range(times):
            self.least = max(self.least, other.least + self.cost)
            if self.top < other.least:
                self.least = np.inf
            self.cost += other.cost
            self.top = min(self.top - other.cost, other.top)

    def __call__(self, b):
        """The charge after the arcs from ``b`` (None where the reserve forbids them)."""
        if not b >= self.least:
            return None
        return min(b - self.cost, self.top)


class _Loops:
    """The charging loops of a search, by anchor, and the transfer of each one's lap.

    A loop's lap may pass anchors of loops found before it (the search's tree reached them
    charged): its lap, driven from the charge it was found from, drives those loops at their
    anchors as many laps as pay.  Its transfer (:class:`_Transfer`) is worked out once, in the
    order found, and tells in constant time whether another lap pays.
    """

    def __init__(self, planner, battery, found: ChargeSearch, tolerance):
        self.planner, self.battery, self.tolerance = planner, battery, tolerance
        self.charge = found.charge  # the search's: no driving raises a cell's charge above it
        self.by_anchor = {}
        for anchor, loops in found.loops.items():
            for order, lap, top, entry in loops:
                closed = np.concatenate([lap, lap[:1]])
                self.by_anchor.setdefault(anchor, []).append(
                    (order, closed, top, entry, arc_energies(planner, closed)))
        self.transfers = {}
        self.budget = DRIVE_BUDGET

    def at(self, cell, before, charge):
        """The loops anchored at ``cell`` found before loop number ``before``, in order (none
        when ``charge`` is already the search's there)."""
        loops = self.by_anchor.get(cell)
        if not loops or charge >= self.charge[cell] - self.tolerance:
            return ()
        return [loop for loop in loops if loop[0] < before]

    def transfer(self, loop) -> _Transfer:
        order, closed, _, entry, energies = loop
        if order not in self.transfers:
            whole, b = _Transfer(self.battery), entry
            for i in range(1, len(closed)):
                whole.arc(energies[i - 1])
                b = min(b - energies[i - 1], self.battery.capacity)
                if i == len(closed) - 1:
                    break
                cell = tuple(int(v) for v in closed[i])
                for inner in self.at(cell, order, b):
                    step, laps = self.transfer(inner), 0
                    target = min(inner[2], self.charge[cell]) - self.tolerance
                    while laps < MAX_LAPS and b < target:
                        after = step(b)
                        if after is None or not after > b + self.tolerance:
                            break
                        b, laps = after, laps + 1
                    whole.then(step, laps)
            self.transfers[order] = whole
        return self.transfers[order]


def drive(planner, battery: Battery, cells, found: ChargeSearch) -> tuple[np.ndarray, BatteryUse]:
    """``(cells driven, BatteryUse)`` of the graph path ``cells`` from the start: at each anchor
    of the search's loops reached with less than the search's charge there, its loops driven
    in the order found, each as many laps as pay (until the charge reaches the loop's top or the
    search's, or a lap gains nothing); a lap drives, on its way, the loops of its cells found
    before it, so loops may nest."""
    tolerance = RELATIVE_TOLERANCE * max(battery.capacity, 1.0)
    table = _Loops(planner, battery, found, tolerance)
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    state = _Drive(battery, battery.charge)
    _along(table, state, cells, arc_energies(planner, cells), np.inf, lap=False)
    driven = np.concatenate([cells[:1], np.asarray(state.cells, dtype=np.int64).reshape(-1, 2)])
    profile = np.asarray([battery.charge, *state.profile])
    low = int(np.argmin(profile))
    use = BatteryUse(
        charge_start=battery.charge, charge_end=float(profile[-1]),
        energy_used=float(battery.charge - profile[-1]), min_charge=float(profile[low]),
        min_vertex=low, wasted_gain=float(state.wasted), charge_profile=profile,
        charging_loops=tuple(state.loops))
    return driven, use


def _along(table, state, cells, energies, before, lap):
    """Drive ``cells`` (the first is where ``state`` is), charging at the anchors of loops found
    before loop number ``before`` (a ``lap``: not at its ends, its own anchor)."""
    for i in range(len(cells)):
        if i:
            state.arc(cells[i], energies[i - 1])
        if lap and i in (0, len(cells) - 1):
            continue
        cell = tuple(int(v) for v in cells[i])
        for loop in table.at(cell, before, state.charge):
            _laps(table, state, loop, min(loop[2], table.charge[cell]), record=not lap)


def _laps(table, state, loop, top, record):
    """Drive ``loop`` from its anchor while a lap pays and the charge is below ``top``;
    ``record``: say so in ``state.loops`` (the path's own loops, not those its laps drive)."""
    order, closed, _, _, energies = loop
    step = table.transfer(loop)
    first = len(state.profile)  # the anchor's vertex, counting the drive's start as 0
    before = state.charge
    laps = 0
    tolerance = table.tolerance
    while laps < MAX_LAPS and state.charge < top - tolerance and table.budget > 0:
        table.budget -= len(closed)
        after = step(state.charge)
        if after is None or not after > state.charge + tolerance:
            break
        lap = _Drive(state.battery, state.charge)
        _along(table, lap, closed, energies, order, lap=True)
        if not (lap.feasible and lap.charge > state.charge + tolerance):
            break
        state.extend(lap)
        state.pumped = True
        laps += 1
        if not record and lap.pumped:
            break  # charged on the way to its loops' tops: another lap would end about the same
    if laps and record:
        state.loops.append(ChargingLoop(first_vertex=first, last_vertex=len(state.profile),
                                        cells=np.asarray(closed[:-1]), laps=laps,
                                        gained=state.charge - before))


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


def plan_with_battery(planner, battery, starts, goals, whole_field=False):
    """:func:`battery_plan` for :meth:`~anisonav.search.api.Planner.plan`'s checked points:
    one start, no ``max_cost`` (the battery bounds the energy)."""
    if len(starts) > 1:
        raise InputError("--battery plans from one start, not several")
    if planner.max_cost is not None:
        raise InputError("--battery takes no --max-cost: the battery's charge bounds the energy")
    result, found = battery_plan(planner, battery, starts[0], goals, whole_field)
    result.notes.extend(planner.notes)
    if planner.eikonal is not None:
        result.notes.append("eikonal solver not used: the battery's search is the graph's")
    elif planner.solver_note:
        result.notes.append(planner.solver_note)
    return result, found


def battery_plan(planner, battery: Battery, start, goals, whole_field=False):
    """``(PlanResult, ChargeSearch)``: the paths from ``start`` to ``goals`` that arrive with
    the most charge (graph paths, with their :class:`~anisonav.search.battery.BatteryUse`);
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
    if planner.refine:
        notes.append("paths not refined: under a battery the charge is checked along the "
                     "graph path")
    short = [p for p in paths if p.battery.charge_end < found.charge[p.goal] - 1e-9 * battery.capacity]
    for p in short:
        notes.append(f"the path to goal cell (col {p.goal[1]}, row {p.goal[0]}) arrives with "
                     f"{p.battery.charge_end:.6g}, below the {found.charge[p.goal]:.6g} the search "
                     "found: a charging loop nested in another one's lap was not driven in full")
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
