"""Refined paths under a battery: the polyline's charge, segment by segment, and when the graph
path is kept instead.

A battery plan's graph path (:mod:`~anisonav.search.exact.battery_plan`) is refined as a plain plan's
(:mod:`~anisonav.search.refine.polyline`); each segment of the polyline is then driven as an arc is:
its energy ``c`` (its cost under the segment rule plus the descent gain ``k·Δh`` between its
ends, heights interpolated bilinearly) may be driven from charge ``b`` only if
``b − c ≥ reserve``, and arrives with ``min(b − c, capacity)``.  The refined path is kept when it
never goes below the reserve and arrives with at least the graph path's charge; otherwise the
graph path is returned and a note says why.  A path that drives charging loops is not refined
(the refinement would cut its laps short).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...model.geometry import heights_at
from ..choices import ORIGIN
from ..refine.polyline import refine_path_segments
from .battery import Battery, BatteryUse
from .battery_drive import RELATIVE_TOLERANCE

__all__ = ["refine_battery_paths", "charge_along"]


def charge_along(battery: Battery, energies) -> tuple[np.ndarray, np.ndarray, float]:
    """``(profile, left, wasted)`` of driving ``energies`` in turn from the battery's charge:
    the charge at every vertex (the start's first), the charge each step leaves before the cap
    (below the reserve: the step is not allowed) and the gain lost to a full battery.

    Unrolled, ``b_n = min(b_{n−1} − c_n, B)`` is ``min(b_0, B + min_{j≤n} S_j) − S_n`` for the
    running sums ``S`` of the energies: no loop over the vertices."""
    energies = np.asarray(energies, dtype=np.float64)
    sums = np.cumsum(energies)
    profile = np.concatenate([[battery.charge], np.minimum(
        battery.charge, battery.capacity + np.minimum.accumulate(sums)) - sums])
    left = profile[:-1] - energies
    return profile, left, float(np.maximum(left - battery.capacity, 0.0).sum())


def _unrefinable(planner) -> str | None:
    if planner.tables.rule == ORIGIN:
        return "refinement costs segments by the segment rule"
    return None


def refine_battery_paths(planner, battery: Battery, paths, notes) -> list:
    """``paths`` (graph paths with their charge) refined where the refined polyline keeps the
    battery's rules and arrives with no less charge; ``notes`` say where not, and why."""
    why = _unrefinable(planner)
    if why is not None:
        notes.append(f"paths not refined: {why}")
        return paths
    refiner = planner.polyline_refiner()
    return [_refined(planner, refiner, battery, path, notes) for path in paths]


def _refined(planner, refiner, battery, path, notes):
    where = f"the path to goal cell (col {path.goal[1]}, row {path.goal[0]})"
    if path.battery.charging_loops:
        notes.append(f"{where} is the graph path: it drives charging loops, which refinement "
                     "would cut short")
        return path
    refined, segment = refine_path_segments(refiner, path)
    if not refined.refined:
        return path
    energies = segment + _descent_gains(planner.field, refined.pixels)
    profile, left, wasted = charge_along(battery, energies)
    tolerance = RELATIVE_TOLERANCE * max(battery.capacity, 1.0)
    below = np.nonzero(left < battery.reserve - tolerance)[0]
    if len(below):
        notes.append(f"{where} is the graph path: the refined path would go below the reserve "
                     f"{battery.reserve:g} on its segment {int(below[0])} (charge "
                     f"{left[below[0]]:.6g})")
        return path
    if profile[-1] < path.battery.charge_end - tolerance:
        notes.append(f"{where} is the graph path: the refined path would arrive with "
                     f"{profile[-1]:.6g}, less than the graph path's {path.battery.charge_end:.6g}"
                     " (gain lost to a full battery)")
        return path
    low = int(np.argmin(profile))
    x, y = refined.pixels[low]
    use = BatteryUse(
        charge_start=battery.charge, charge_end=float(profile[-1]),
        energy_used=float(battery.charge - profile[-1]), min_charge=float(profile[low]),
        min_vertex=low, wasted_gain=wasted, charge_profile=profile,
        min_cell=(int(np.floor(y)), int(np.floor(x))), capacity=battery.capacity)
    return replace(refined, battery=use)


def _descent_gains(field, pixels) -> np.ndarray:
    """``k·Δh`` of each segment of a polyline (pixel coordinates, centres on +0.5)."""
    if not field.descent_gain:
        return np.zeros(max(len(pixels) - 1, 0))
    heights = heights_at(field.heights, None, None, pixels)
    return field.descent_gain * np.diff(heights)
