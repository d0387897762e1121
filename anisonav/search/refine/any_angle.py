"""Refinement of graph paths into polylines of the continuous domain (any-angle paths).

The stencil graph's optimum carries the stencil's angular error and comes back as a staircase.
Refinement turns it into a polyline whose exact segment-rule cost (:mod:`.segments`) is never
higher, in two compiled steps:

1. **Shortcuts** (string pulling): from each kept vertex, the farthest later vertex (doubling,
   then bisecting) that a straight segment reaches at no more than the cost of the path between
   them, through no impassable cell.
2. **Relaxation**: every vertex in turn moves along the two cell-edge directions (x, then y) to
   the minimum of the cost of its two segments (a golden-section line search within a cell of
   where it is), the cells crossed re-derived at every trial; a vertex whose removal does not
   raise the cost goes.  Sweeps repeat over the vertices that or whose neighbours moved until a
   sweep lowers the cost by less than 1e-9 of it.  For convex unit costs and a fixed sequence of
   cells this is a convex problem, so it converges to the continuum optimum in the corridor the
   graph path found (refraction at unit boundaries obeys Snell's law; a path wraps around the
   corner of an impassable cell, never through it).

Memory is linear in the path (the vertices plus one segment's cells); time is linear in the
path's length times the (few) sweeps.
"""
from __future__ import annotations

import numpy as np

from ... import _engine

# The kernels and their tuning (the line searches' brackets and steps, the sweeps' stopping
# shares, the rounds of boundary crossings) are the engine's: engine/refine/refine.hpp.


def polyline_cost(model, scratch, px, py) -> float:
    """Total cost of a polyline (segment by segment, as the refinement sees it)."""
    return _engine.refine_polyline_cost(model, np.ascontiguousarray(px, dtype=np.float64),
                                        np.ascontiguousarray(py, dtype=np.float64))


def refine_polyline(model, scratch, px, py) -> tuple[np.ndarray, np.ndarray]:
    """Shortcut and relax a polyline (pixel coordinates, cell centres on integers).

    Parameters
    ----------
    model, scratch :
        As :func:`anisonav.search.refine.segments.model_arrays` and
        :func:`anisonav.search.refine.segments.scratch_for` return them.
    px, py : (N,) float64
        The graph path's vertices.

    Returns
    -------
    (M,) float64 arrays of the refined vertices, ``M ≤ N``; the first and last are unchanged.
    """
    px = np.ascontiguousarray(px, dtype=np.float64)
    py = np.ascontiguousarray(py, dtype=np.float64)
    if len(px) <= 2:
        return px.copy(), py.copy()
    return _engine.refine_polyline(model, px, py)


def account_polyline(model, scratch, px, py, n_units):
    """Exact accounting of a polyline, segment by segment.

    Returns
    -------
    lengths, costs : (U,) float64
        Ground metres and cost (``F**`` when relaxed, unclamped; times an arc-slope model's
        factor ``m``) spent in each unit.
    segment : (M − 1,) float64
        Each segment's cost (unclamped).
    saved : (M − 1,) float64
        What driving each segment straight would cost more (``Σ (F − F**)·length``).
    gap, leg1, leg2 : (M − 1,) int64, float64, float64
        The envelope gap saving most on each segment (−1: none) and the metres driven along its
        first and second leg there.
    slope : (M − 1,) float64
        What an arc-slope model adds of its own to each segment (its ``t``; 0 without one).
    """
    px = np.ascontiguousarray(px, dtype=np.float64)
    py = np.ascontiguousarray(py, dtype=np.float64)
    m = max(len(px) - 1, 0)
    lengths, costs = np.zeros(n_units), np.zeros(n_units)
    segment, saved = np.zeros(m), np.zeros(m)
    gap = np.full(m, -1, dtype=np.int64)
    leg1, leg2, slope = np.zeros(m), np.zeros(m), np.zeros(m)
    _engine.refine_account_polyline(model, px, py, lengths, costs, segment, saved, gap, leg1,
                                    leg2, slope)
    return lengths, costs, segment, saved, gap, leg1, leg2, slope
