"""Switchbacks that a polyline drives vertex by vertex, where the arc tables keep ``F``.

With relaxed tables a switchback is one straight segment costed by ``F**`` and found from the
envelope's gaps (:mod:`.polyline`).  Fields that keep ``F`` (per-cell coefficients: terrain
legends, and the mixed units on them; or ``--no-relax``) get their zig-zags from the refinement instead, as
explicit vertices.  Such a stretch is a run of vertices where the path turns left and right in
turn and where driving the chord between its ends would cost more:

* **by the model**: priced with the coefficients of one cell of the stretch (its middle vertex's
  cell) and, under an arc-slope model, on the DEM's tangent plane there, the legs cost less than
  the chord: the cost per metre is not convex there.  Checking it on one cell's ``F`` keeps out
  the detours that cheaper ground beside the chord pays for;
* **by the map**: the chord's exact segment-rule cost exceeds the stretch's (the ``saved`` that
  is reported), and the chord crosses no impassable cell.

The legs are the stretch's segments on either side of the chord; their azimuths are those of
each side's summed ground vectors, the shares each side's driven length.
"""
from __future__ import annotations

import math

import numpy as np

from ..results import Switchback
from .segments import ground_vector, local_cost, segment_cost

#: Switchbacks saving less than this per metre driven are not reported (as for relaxed ones).
NEGLIGIBLE = 1e-3


def _ground_vectors(model, x, y) -> np.ndarray:
    return np.array([ground_vector(model, x[i], y[i], x[i + 1], y[i + 1])
                     for i in range(len(x) - 1)], dtype=float).reshape(-1, 2)


def _alternating_runs(g: np.ndarray):
    """``(first_vertex, last_vertex)`` of each maximal run of turns alternating left and right."""
    turn = np.sign(g[:-1, 0] * g[1:, 1] - g[:-1, 1] * g[1:, 0])  # at vertices 1 … n − 2
    v = 0
    while v < len(turn):
        if turn[v] == 0:
            v += 1
            continue
        w = v
        while w + 1 < len(turn) and turn[w + 1] == -turn[w]:
            w += 1
        yield v, w + 2  # turns at vertices v + 1 … w + 1: segments v … w + 1
        v = w + 1


def _local_saving(model, x, y, first, last) -> float:
    """Chord minus legs, all priced by the model at the stretch's middle vertex (its cell's
    ``F``; under an arc-slope model, the DEM's tangent plane there)."""
    middle = (first + last) // 2
    xm, ym = float(x[middle]), float(y[middle])
    legs = sum(local_cost(model, xm, ym, float(x[i + 1] - x[i]), float(y[i + 1] - y[i]))
               for i in range(first, last))
    return local_cost(model, xm, ym, float(x[last] - x[first]), float(y[last] - y[first])) - legs


def _azimuth(vector) -> float:
    """Degrees clockwise from grid north of a ground (east, north) vector."""
    return float((90.0 - math.degrees(math.atan2(vector[1], vector[0]))) % 360.0)


def _stretch(g, first, last, saved) -> Switchback:
    legs = g[first:last]
    chord = legs.sum(axis=0)
    left = legs[:, 0] * chord[1] - legs[:, 1] * chord[0] < 0.0
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    a, b = float(lengths[left].sum()), float(lengths[~left].sum())
    return Switchback(first_vertex=first, last_vertex=last,
                      azimuths=(_azimuth(legs[left].sum(axis=0)), _azimuth(legs[~left].sum(axis=0))),
                      shares=(a / (a + b), b / (a + b)), saved=float(saved))


def driven_switchbacks(model, x, y, segment) -> tuple:
    """The switchbacks a polyline drives with explicit vertices (see the module docstring).

    ``model`` as :func:`anisonav.search.refine.segments.model_arrays` returns it, ``x, y`` the vertices
    (pixel coordinates), ``segment`` each segment's cost.
    """
    if len(x) < 3:
        return ()
    g = _ground_vectors(model, x, y)
    stretches = []
    for first, last in _alternating_runs(g):
        driven = float(np.hypot(g[first:last, 0], g[first:last, 1]).sum())
        floor = NEGLIGIBLE * driven
        saved = segment_cost(model, None, x[first], y[first], x[last], y[last]) - float(
            np.sum(segment[first:last]))
        if math.isfinite(saved) and saved > floor and (
                _local_saving(model, x, y, first, last) > floor):
            stretches.append(_stretch(g, first, last, saved))
    return tuple(stretches)
