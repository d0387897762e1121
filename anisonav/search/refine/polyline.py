"""Refined paths: the graph path turned into a polyline, accounted for exactly, switchbacks found.

:func:`refine_path` takes a graph :class:`~anisonav.search.results.Path` (cells, graph cost) and
returns the refined one: ``xy`` and ``pixels`` hold only the polyline's vertices; ``cost``,
``length`` and ``per_unit`` are the polyline's under the segment rule (the code that costs the
search's arcs), with ``F**`` when the tables are relaxed; ``graph_cost`` keeps the graph's cost;
``switchbacks`` lists the stretches driven as zig-zags.  A descent gain ``k·Δh`` telescopes, so
``elevation_cost`` is unchanged; with ``gains='clamp'`` each segment's negative cost is set to 0.
Under an arc-slope model each segment costs ``m·w + t`` from the DEM interpolated at its ends
(:mod:`.segments`): ``per_unit`` holds the ``m·w`` parts and ``slope_cost`` the ``t``.
"""
from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np

from ... import _engine
from ..results import Switchback, UnitShare
from .any_angle import account_polyline, refine_polyline
from .segments import ground_vector, model_arrays, scratch_for
from .zigzags import driven_switchbacks

#: A refined path may cost more than the graph path by rounding only (relative).
ROUNDING = 1e-12
#: Switchbacks saving less than this per metre driven are not reported.
NEGLIGIBLE = 1e-3


class Refiner:
    """The segment kernels' arrays for one field, arc tables and arc-slope model (a
    :class:`~anisonav.search.costs.slopes.SlopeArcs` or None), reused for every path;
    ``relax``: the planner's option (where the tables keep ``F``, the refinement then drives the
    zig-zags the local model calls for)."""

    def __init__(self, field, tables, slope=None, relax=False):
        self.field = field
        self.tables = tables
        self.model = model_arrays(field, tables.relax, tables.clamp, tables.gap_ptr, tables.gaps,
                                  slope, tables.offsets, relax, tables.relax_cells)
        self.scratch = scratch_for(field.shape)

    def polyline(self, cells) -> tuple[np.ndarray, np.ndarray]:
        """Refined vertices ``(x, y)`` (pixel coordinates, cell centres on integers)."""
        cells = np.asarray(cells, dtype=float).reshape(-1, 2)
        return refine_polyline(self.model, self.scratch, cells[:, 1], cells[:, 0])

    def account(self, x, y):
        """``(lengths, costs, segment costs, slope terms, switchbacks)`` of a polyline."""
        lengths, costs, segment, saved, gap, leg1, leg2, slope = account_polyline(
            self.model, self.scratch, np.ascontiguousarray(x), np.ascontiguousarray(y),
            len(self.field.names))
        if self.tables.relax_cells:
            legs = functools.partial(self._cell_legs, x, y)
            both = (self._switchbacks(saved, gap, leg1, leg2, legs)
                    + driven_switchbacks(self.model, x, y, segment))  # mixed units drive theirs
            return lengths, costs, segment, slope, tuple(sorted(both, key=lambda s: s.first_vertex))
        if not self.tables.relax:
            return lengths, costs, segment, slope, driven_switchbacks(self.model, x, y, segment)
        return lengths, costs, segment, slope, self._switchbacks(saved, gap, leg1, leg2,
                                                                 self._unit_legs)

    def _unit_legs(self, gap, first, last) -> tuple:
        """The ground directions of a unit's gap's legs (the stretch does not matter)."""
        g = self.tables.gaps[gap]
        return (g[0], g[1]), (g[2], g[3])

    def _cell_legs(self, x, y, gap, first, last) -> tuple:
        """The legs of a per-cell gap where the stretch's middle segment's midpoint lies, along
        that segment (the cell's own envelope)."""
        s = (first + last) // 2
        xm, ym = 0.5 * (x[s] + x[s + 1]), 0.5 * (y[s] + y[s + 1])
        gx, gy = ground_vector(self.model, x[s], y[s], x[s + 1], y[s + 1])
        row = min(max(int(math.floor(ym + 0.5)), 0), self.field.shape[0] - 1)
        col = min(max(int(math.floor(xm + 0.5)), 0), self.field.shape[1] - 1)
        norm = math.hypot(gx, gy)
        out = np.zeros((1, 8))
        _engine.model_cell_envelope(np.asarray(self.field.coefficients[row, col], float),
                                    np.array([gx / norm]), np.array([gy / norm]), out)
        if out[0, 1] < 0:  # that cell is convex there: the segment's own direction
            return (gx / norm, gy / norm), (gx / norm, gy / norm)
        return (out[0, 4], out[0, 5]), (out[0, 6], out[0, 7])

    def _switchbacks(self, saved, gap, leg1, leg2, legs) -> tuple:
        stretches = []
        s = 0
        while s < len(gap):
            if gap[s] < 0:
                s += 1
                continue
            e = s
            while e + 1 < len(gap) and gap[e + 1] == gap[s]:
                e += 1
            a, b = float(leg1[s:e + 1].sum()), float(leg2[s:e + 1].sum())
            first_leg, second_leg = legs(gap[s], s, e)
            saving = float(saved[s:e + 1].sum())
            if saving <= NEGLIGIBLE * (a + b):  # a zig-zag that saves nothing worth driving
                s = e + 1
                continue
            stretches.append(Switchback(
                first_vertex=s, last_vertex=e + 1,
                azimuths=(_azimuth(*first_leg), _azimuth(*second_leg)),
                shares=(a / (a + b), b / (a + b)), saved=saving))
            s = e + 1
        return tuple(stretches)


def _azimuth(ux, uy) -> float:
    """Degrees clockwise from grid north of a ground (east, north) direction."""
    return float((90.0 - math.degrees(math.atan2(uy, ux))) % 360.0)


def refine_path(refiner: Refiner, path):
    """The refined version of a graph path (see the module docstring).

    Never costlier than the graph path: should rounding make it so, the graph path is kept.
    """
    return refine_path_segments(refiner, path)[0]


def refine_path_segments(refiner: Refiner, path):
    """``(path, segment costs)``: :func:`refine_path` and the cost of each segment of its
    polyline (clamped as the path's cost; ``(0,)`` when not refined), which the descent gain
    ``k·Δh`` of the segment's ends completes."""
    field = refiner.field
    if len(path.cells) < 2:
        return (replace(path, graph_cost=path.cost, refined=True, pixels=_pixels(path.cells)),
                np.zeros(0))
    x, y = refiner.polyline(path.cells)
    lengths, costs, segment, slope, switchbacks = refiner.account(x, y)
    clamped = np.minimum(segment, 0.0) if refiner.tables.clamp else np.zeros_like(segment)
    cost = float(costs.sum() + slope.sum() - clamped.sum() + path.elevation_cost)
    if not cost <= path.cost + ROUNDING * max(abs(path.cost), 1.0):
        return replace(path, graph_cost=path.cost, pixels=_pixels(path.cells)), np.zeros(0)
    per_unit = {field.names[u]: UnitShare(float(lengths[u]), float(costs[u]))
                for u in np.nonzero(lengths > 0)[0]}
    return replace(
        path, xy=field.cell_xy(y, x), pixels=np.stack([x + 0.5, y + 0.5], axis=-1), cost=cost,
        length=float(lengths.sum()), per_unit=per_unit, clamped_gain=float(-clamped.sum()),
        clamped_arcs=int((clamped < 0).sum()), graph_cost=path.cost, switchbacks=switchbacks,
        slope_cost=float(slope.sum()), refined=True,
    ), segment - clamped


def _pixels(cells) -> np.ndarray:
    cells = np.asarray(cells, dtype=float).reshape(-1, 2)
    return np.stack([cells[:, 1] + 0.5, cells[:, 0] + 0.5], axis=-1)


def graph_path(path):
    """A graph path with the fields refinement adds filled in (``--no-refine``)."""
    return replace(path, graph_cost=path.cost, pixels=_pixels(path.cells))
