"""A finite battery: its capacity, initial charge and reserve, and what a path does to it.

With a battery the arc costs are energies (per metre: e.g. Wh/m).  An arc of energy ``c`` may be
driven from charge ``b`` only if ``b − c ≥ reserve``; the charge on arrival is
``min(b − c, capacity)``: regeneration beyond a full battery is lost.  The best path arrives with
the most charge (docs/battery.md).  :mod:`~anisonav.search.exact.battery_plan` searches under these
rules.

Examples
--------
>>> Battery(100, "80%").charge
80.0
>>> Battery(100, reserve=10)
Battery(capacity=100.0, charge=100.0, reserve=10.0)
>>> Battery(100, 120)
Traceback (most recent call last):
...
anisonav.errors.InputError: --charge 120: above the battery's capacity 100
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...model.numbers import number_of

__all__ = ["Battery", "BatteryUse", "ChargingLoop", "parse_charge"]


def _number(flag, value) -> float:
    try:
        number = number_of(value)
    except ValueError:
        raise InputError(f"{flag} {value}: expected a number") from None
    if not math.isfinite(number):
        raise InputError(f"{flag} {value}: expected a finite number")
    return number


def parse_charge(value, capacity: float) -> float:
    """An initial charge: a number (energy) or a percentage of ``capacity`` (``"80%"``)."""
    if isinstance(value, str) and value.strip().endswith("%"):
        share = _number("--charge", value.strip()[:-1])
        if not 0 <= share <= 100:
            raise InputError(f"--charge {value}: expected a percentage in 0..100")
        return capacity * share / 100.0
    return _number("--charge", value)


@dataclass(frozen=True)
class Battery:
    """A battery of ``capacity`` (in the legend's cost units), starting with ``charge``
    (default: full; a number or a percentage such as ``"80%"``), never to go below
    ``reserve`` (default 0): ``0 ≤ reserve < charge ≤ capacity``."""

    capacity: float
    charge: float | str | None = None
    reserve: float = 0.0

    def __post_init__(self):
        capacity = _number("--battery", self.capacity)
        if not capacity > 0:
            raise InputError(f"--battery {self.capacity}: expected a capacity > 0")
        charge = capacity if self.charge is None else parse_charge(self.charge, capacity)
        reserve = _number("--reserve", self.reserve)
        if charge > capacity:
            raise InputError(f"--charge {self.charge}: above the battery's capacity "
                             f"{capacity:g}")
        if charge < 0:
            raise InputError(f"--charge {self.charge}: expected a charge ≥ 0")
        if reserve < 0:
            raise InputError(f"--reserve {self.reserve:g}: expected a reserve ≥ 0")
        if not reserve < charge:
            raise InputError(f"--reserve {self.reserve:g}: expected a reserve below the initial "
                             f"charge {charge:g}")
        object.__setattr__(self, "capacity", capacity)
        object.__setattr__(self, "charge", float(charge))
        object.__setattr__(self, "reserve", float(reserve))

    def describe(self) -> str:
        return (f"capacity {self.capacity:g}, initial charge {self.charge:g}, reserve "
                f"{self.reserve:g}")


@dataclass(frozen=True, eq=False)
class ChargingLoop:
    """A loop that gains, driven ``laps`` times to charge the battery.

    ``first_vertex``..``last_vertex`` of the path's vertices are its laps (the anchor cell, where
    they start and end, at both ends); ``cells`` one lap's cells ``(row, col)``, anchor first;
    ``gained`` the charge the laps added.
    """

    first_vertex: int
    last_vertex: int
    cells: np.ndarray
    laps: int
    gained: float


@dataclass(frozen=True, eq=False)
class BatteryUse:
    """The charge along one path.

    Attributes
    ----------
    charge_start, charge_end : float
    energy_used : float
        ``charge_start − charge_end``: the path's cost plus ``wasted_gain``.
    min_charge : float
        The least charge at a vertex, first reached at vertex ``min_vertex``, in cell
        ``min_cell`` (row, col).
    wasted_gain : float
        Regeneration lost because the battery was full (0: the battery was never too small to
        take a descent's gain).
    charge_profile : (N,) float64
        The charge at every vertex of the path.
    charging_loops : tuple of ChargingLoop
    min_cell : (row, col)
    capacity : float
        The battery's (the overlay's colours of the charge run from 0 to it).
    """

    charge_start: float
    charge_end: float
    energy_used: float
    min_charge: float
    min_vertex: int
    wasted_gain: float
    charge_profile: np.ndarray
    charging_loops: tuple = ()
    min_cell: tuple = ()
    capacity: float = 0.0
