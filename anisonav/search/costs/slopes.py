"""Arc-slope cost models: the cost of an arc from the elevation difference of its two ends.

A legend's ``slope_model:`` (:class:`anisonav.model.legend.ArcSlopeModel`) turns the arc cost
``w`` of the units' tensors (the ``segment`` or ``origin`` rule) into ``m·w + t`` for the arc's
horizontal length ``L`` and height difference ``Δh = h_Q − h_P`` (cell centres, DEM):

* ``r.walk`` (GRASS's model, Aitken/Langmuir): ``t = a·L + b·Δh`` uphill (``Δh/L ≥ 0``),
  ``+ c·Δh`` on moderate descents (``slope_factor ≤ Δh/L < 0``), ``+ d·Δh`` on steep ones
  (``Δh/L < slope_factor``); ``m = λ`` (the units' costs are r.walk's friction: their segment
  rule averages the cells an arc crosses exactly as r.walk averages its friction map);
* ``tobler``: ``t = L / v`` seconds for Tobler's speed ``v = 6·exp(−3.5·|Δh/L + 0.05|)`` km/h,
  ``m = λ``;
* ``vertical_factor`` (ArcGIS's table): ``t = 0``, ``m = VF(θ)`` linearly interpolated in a table
  of the vertical relative moving angle ``θ = atan(Δh/L)`` (degrees), infinite (no arc) outside
  the table or where a factor is negative, times ``sqrt(1 + (Δh/L)²)`` with
  ``surface_distance``.

Searches run on reduced costs.  For the additive models a height potential ``α·h`` is taken
off every arc, ``α`` chosen so that ``t − α·Δh ≥ 0`` over every arc of the map (the least and
greatest ``Δh`` of each stencil offset are measured on the DEM); with the units' linear
potential scaled by ``λ`` every reduced arc is then ≥ 0 and Dijkstra is exact.  Where no such
``α`` exists (r.walk with ``b < d``, say, or gains in the units), the label-correcting search
runs and reports a negative loop if there is one.  ``vertical_factor`` is exact with Dijkstra
when every unit's cost is ≥ 0 (factors are ≥ 0), else label-correcting.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...model import libm

#: Model codes (``params[0]``, and the third item of a kernel variant; 0: no model).
NONE, RWALK, TOBLER, VERTICAL_FACTOR = 0, 1, 2, 3
_CODES = {"r.walk": RWALK, "tobler": TOBLER, "vertical_factor": VERTICAL_FACTOR}
MODELS = (RWALK, TOBLER, VERTICAL_FACTOR)
#: Seconds per metre at Tobler's peak speed (6 km/h), and its decay and offset.
TOBLER_SECONDS_PER_METRE, TOBLER_DECAY, TOBLER_OFFSET = 3.6 / 6.0, 3.5, 0.05
#: ``params`` layout: model, a, b, c, d, slope_factor, λ, α, surface, n, then angles[n],
#: factors[n], and each of the n − 1 segments' start factor and slope (:func:`_table_params`).
_HEAD = 10

#: Stand-ins for "no model": the kernels then never read them.
NO_HEIGHTS = np.zeros((1, 1))
NO_PARAMS = np.zeros(_HEAD)
NO_LENGTHS = np.ones((1, 1, 2))


# -- the model's parameters and bounds (the arc terms are engine/costs/slopes.hpp) --------------

@dataclass(frozen=True, eq=False)
class SlopeArcs:
    """A slope model prepared for one field and stencil.

    Attributes
    ----------
    params : (P,) float64
        What the kernels read (layout in ``_HEAD``'s comment).
    heights : (rows, cols) float64
    lengths : (C, K, 2) float64
        Each offset's horizontal length ``L`` and ``1/L`` per row class (no square root nor
        division per arc).
    scale : float or None
        ``λ`` of the additive models (the units' costs are scaled by it); None for
        ``vertical_factor``.
    alpha : float
        The height potential's ``α`` (0 if none is used).
    lower, greatest : (C, K) float64
        Bounds of the model's own part ``t − α·Δh`` of every arc of each offset (additive
        models), or of the factor ``m`` (``vertical_factor``), over the map.
    exact : bool
        Whether that part is ≥ 0 on every arc (additive) / every factor finite-or-inf ≥ 0.
    """

    params: np.ndarray
    heights: np.ndarray
    lengths: np.ndarray
    scale: float | None
    alpha: float
    lower: np.ndarray
    greatest: np.ndarray
    exact: bool
    kind: str

    @property
    def code(self) -> int:
        """The model's code (:data:`RWALK`, :data:`TOBLER`, :data:`VERTICAL_FACTOR`)."""
        return _CODES[self.kind]


def height_ranges(heights, passable_cells, offsets):
    """Least and greatest ``Δh`` of each offset's arcs between passable cells, (K,) each
    (0, 0 for an offset with no such arc)."""
    rows, cols = heights.shape
    low = np.zeros(len(offsets))
    high = np.zeros(len(offsets))
    for k, (dc, dr) in enumerate(np.asarray(offsets, dtype=np.int64)):
        r0, r1 = max(0, -dr), min(rows, rows - dr)
        c0, c1 = max(0, -dc), min(cols, cols - dc)
        if r0 >= r1 or c0 >= c1:
            continue
        tail = heights[r0:r1, c0:c1]
        head = heights[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
        ok = passable_cells[r0:r1, c0:c1] & passable_cells[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
        if ok.any():
            dh = (head - tail)[ok]
            low[k], high[k] = float(dh.min()), float(dh.max())
    return low, high


def _rwalk_per_metre(model, alpha, g):
    """r.walk's reduced time per metre ``(t − α·Δh)/L`` at gradients ``g`` (an array)."""
    a, b, c, d = model.walk_coeff
    s = model.slope_factor
    rate = np.where(g >= 0.0, b, np.where(g < s, d, c))
    return a + (rate - alpha) * g


def _rwalk_candidates(model, lo, hi):
    """Gradients where r.walk's reduced time per metre may be least or greatest on [lo, hi]:
    the ends, 0 and both sides of ``slope_factor``."""
    s = model.slope_factor
    points = [lo, hi, 0.0, s, np.nextafter(s, -np.inf)]
    return np.array([p for p in points if lo <= p <= hi] or [lo, hi])


def _additive_bounds(model, alpha, glow, ghigh):
    """Least and greatest reduced time per metre over each (class, offset)'s gradient range."""
    lower = np.empty(glow.shape)
    greatest = np.empty(glow.shape)
    for idx in np.ndindex(glow.shape):
        lo, hi = float(glow[idx]), float(ghigh[idx])
        if model.kind == "r.walk":
            values = _rwalk_per_metre(model, alpha, _rwalk_candidates(model, lo, hi))
        else:  # Tobler: convex, least at the peak's gradient (clamped into the range)
            g = np.array([lo, hi, min(max(-TOBLER_OFFSET, lo), hi)])
            values = (TOBLER_SECONDS_PER_METRE * libm.exp(TOBLER_DECAY * np.abs(g + TOBLER_OFFSET))
                      - alpha * g)
        lower[idx], greatest[idx] = values.min(), values.max()
    return lower, greatest


def _best_alpha(model, glow, ghigh, clamp: bool) -> float:
    """The height potential's ``α`` that keeps r.walk's reduced times ≥ 0 with the largest
    margin over the map's gradients (0 for Tobler, with ``clamp``, or when none does)."""
    if model.kind != "r.walk" or clamp:
        return 0.0
    a, b, c, d = model.walk_coeff
    if _additive_bounds(model, 0.0, glow, ghigh)[0].min() >= 0.0:
        return 0.0  # no potential needed: the search then settles cells in true cost order
    candidates = sorted({b, c, d, max(min(c, b), d)})
    best, best_margin = 0.0, -np.inf
    for alpha in candidates:
        margin = _additive_bounds(model, alpha, glow, ghigh)[0].min()
        if margin > best_margin + 1e-15:
            best, best_margin = alpha, margin
    return best


def _factor_bounds(model, glow, ghigh):
    """Least and greatest vertical factor (with the surface-distance factor) per range."""
    angles = np.asarray(model.angles, dtype=float)
    factors = np.asarray(model.factors, dtype=float)
    lower = np.empty(glow.shape)
    greatest = np.empty(glow.shape)
    for idx in np.ndindex(glow.shape):
        lo, hi = np.degrees(libm.arctan([glow[idx], ghigh[idx]]))
        inside = angles[(angles > lo) & (angles < hi)]
        theta = np.concatenate([[lo, hi], inside])
        f = np.interp(theta, angles, factors)
        f = np.where((theta < angles[0]) | (theta > angles[-1]), np.inf, f)
        finite = f[np.isfinite(f) & (f >= 0)]
        low = float(finite.min()) if finite.size else np.inf
        high = float(finite.max()) if finite.size else 0.0
        if model.surface_distance:
            high *= float(np.sqrt(1.0 + max(glow[idx] ** 2, ghigh[idx] ** 2)))
        lower[idx], greatest[idx] = max(low, 0.0), high
    return lower, greatest


def _table_params(angles, factors) -> np.ndarray:
    """The vertical factor table as the kernels read it: angles, factors, then each segment's
    start factor (inf where either end's factor is negative: no arc) and its slope per degree
    (0 on a segment of no width, whose start factor then applies, as the table's)."""
    angles, factors = np.asarray(angles, float), np.asarray(factors, float)
    span = np.diff(angles)
    rise = np.diff(factors)
    slope = np.divide(rise, span, out=np.zeros_like(rise), where=span > 0)
    start = np.where((factors[:-1] < 0) | (factors[1:] < 0), np.inf, factors[:-1])
    slope[~np.isfinite(start)] = 0.0
    return np.concatenate([angles, factors, start, slope])


def prepare_slope_arcs(model, field, tables) -> SlopeArcs:
    """The kernels' parameters and the bounds of a slope model on ``field``.

    Parameters
    ----------
    model : anisonav.model.legend.ArcSlopeModel
    field : anisonav.field.Field
        With ``heights`` (the DEM).
    tables : anisonav.search.costs.arcs.ArcTables
    """
    heights = np.ascontiguousarray(field.heights, dtype=np.float64)
    passable_cells = field.passable[field.unit_index]
    dh_low, dh_high = height_ranges(heights, passable_cells, tables.offsets)
    length = np.linalg.norm(tables.ground, axis=-1)  # (C, K)
    glow, ghigh = dh_low[None, :] / length, dh_high[None, :] / length
    code = _CODES[model.kind]
    head = np.zeros(_HEAD)
    head[0] = code
    lengths = np.ascontiguousarray(np.stack([length, 1.0 / length], axis=-1))
    if model.kind == "vertical_factor":
        lower, greatest = _factor_bounds(model, glow, ghigh)
        head[9] = len(model.angles)
        head[8] = 1.0 if model.surface_distance else 0.0
        params = np.concatenate([head, _table_params(model.angles, model.factors)])
        return SlopeArcs(params, heights, lengths, None, 0.0, lower, greatest, True, model.kind)
    if model.kind == "r.walk":
        head[1:5] = model.walk_coeff
        head[5] = model.slope_factor
    head[6] = model.lam
    alpha = _best_alpha(model, glow, ghigh, tables.clamp)
    head[7] = alpha
    per_metre_low, per_metre_high = _additive_bounds(model, alpha, glow, ghigh)
    lower, greatest = per_metre_low * length, per_metre_high * length
    exact = bool(lower.min() >= 0.0) or tables.clamp
    return SlopeArcs(head, heights, lengths, float(model.lam), alpha, lower, greatest, exact,
                     model.kind)
