"""Driving a battery plan's path: its charge arc by arc, and the charging loops it drives.

A search (:func:`~anisonav.search.exact.battery_plan.charge_search`) gives each cell its best charge
and, where a loop gains, the loop and its anchor; :func:`drive` follows a traced graph path from
the start and, at an anchor reached with less than the search's charge there, drives its loops
as many laps as pay, which may drive other loops on the way (loops nest).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ... import _engine
from ..costs.reduced import height_gain
from .accounting import arc_indices
from .battery import Battery, BatteryUse, ChargingLoop

__all__ = ["drive", "arc_energies", "RELATIVE_TOLERANCE"]

#: Charges compare with this tolerance, relative to the capacity.
RELATIVE_TOLERANCE = 1e-10
#: A path drives one loop at most this many laps (a loop that gains almost nothing).
MAX_LAPS = 100_000
#: Arcs tried while working out a path's laps (nested loops each drive their own): beyond,
#: no more laps are tried, and the plan says the path arrives with less than the search found.
DRIVE_BUDGET = 200_000


def heights_of(planner):
    """``(height gain, heights)`` of every arc's energy (``engine/exact/battery.hpp``)."""
    gain = height_gain(planner.field, planner.slope)
    if not gain:
        return 0.0, np.zeros((0, 0))
    return gain, np.ascontiguousarray(planner.field.heights, dtype=np.float64)


def arc_energies(planner, cells) -> np.ndarray:
    """The energy of each arc ``cells[i] → cells[i + 1]``."""
    cells = np.ascontiguousarray(cells, dtype=np.int64).reshape(-1, 2)
    out = np.zeros(max(len(cells) - 1, 0))
    if len(out):
        gain, heights = heights_of(planner)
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


class _Loops:
    """The charging loops of a search, by anchor, each with its closed lap and its arcs'
    energies.

    A loop's lap may pass anchors of loops found before it (the search's tree reached them
    charged): its lap, driven, drives those loops at their anchors as many laps as pay.
    """

    def __init__(self, planner, battery, found, tolerance):
        self.planner, self.battery, self.tolerance = planner, battery, tolerance
        self.charge = found.charge  # the search's: no driving raises a cell's charge above it
        self.by_anchor = {}
        for anchor, loops in found.loops.items():
            for order, lap, top, entry in loops:
                closed = np.concatenate([lap, lap[:1]])
                self.by_anchor.setdefault(anchor, []).append(
                    (order, closed, top, entry, arc_energies(planner, closed)))
        self.budget = DRIVE_BUDGET

    def at(self, cell, before, charge):
        """The loops anchored at ``cell`` found before loop number ``before``, in order (none
        when ``charge`` is already the search's there)."""
        loops = self.by_anchor.get(cell)
        if not loops or charge >= self.charge[cell] - self.tolerance:
            return ()
        return [loop for loop in loops if loop[0] < before]


def drive(planner, battery: Battery, cells, found) -> tuple[np.ndarray, BatteryUse]:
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
        charging_loops=tuple(state.loops), min_cell=tuple(int(v) for v in driven[low]),
        capacity=battery.capacity)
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
    ``record``: say so in ``state.loops`` (the path's own loops, not those its laps drive).

    Each lap is driven in full (its own loops driven on the way) and kept only if it ends with
    more charge: a lap's gain depends on the charge it starts from (the loops it passes are
    driven only up to their tops), so no lap is predicted from another."""
    order, closed, _, _, energies = loop
    first = len(state.profile)  # the anchor's vertex, counting the drive's start as 0
    before = state.charge
    laps = 0
    tolerance = table.tolerance
    while laps < MAX_LAPS and state.charge < top - tolerance and table.budget > 0:
        table.budget -= len(closed)
        lap = _Drive(state.battery, state.charge)
        _along(table, lap, closed, energies, order, lap=True)
        if not (lap.feasible and lap.charge > state.charge + tolerance):
            break
        state.extend(lap)
        laps += 1
    if laps and record:
        state.loops.append(ChargingLoop(first_vertex=first, last_vertex=len(state.profile),
                                        cells=np.asarray(closed[:-1]), laps=laps,
                                        gained=state.charge - before))
