"""Slope cost functions and per-cell cost coefficients of terrain-derived units (issue 7).

Tobler's hiking function (Tobler 1993) gives a walking speed from the directional gradient
``g = dh/dx`` (``tan`` of the slope in the direction walked)::

    v(g) = 6 · exp(−3.5 · |g + 0.05|)  km/h

fastest (6 km/h) on a gentle descent ``g = −0.05``, ``v(0) = 6·e^{−0.175} ≈ 5.036`` km/h on flat
ground.  As a cost per ground metre relative to flat ground, up a slope ``s`` it is
``v(0)/v(+tan s)`` and down it ``v(0)/v(−tan s)``; a strong unit oriented uphill gets the
eigenvalues ``((v(0)/v(+tan s))², (v(0)/v(−tan s))²)`` (times ``flat_cost²``), so that its cost
per metre is exactly Tobler's straight up and straight down the fall line.

Per-cell coefficients ``[w11, w12, w22, c, b1, b2]`` (:func:`anisonav.search.costs.arcs.cell_cost_per_length`):
the cost per metre along the unit ground vector ``u`` is ``sqrt(uᵀWu) + s(c + ⟨b, u⟩)``,
``s(x) = sign(x)·sqrt|x|``.  A weak (or isotropic) component with eigenvalues ``(λ1, λ2)`` along
the paper angle ``φ`` contributes ``W = R(φ) diag(λ1, λ2) R(φ)ᵀ``; a strong one
``c = (λ1 + λ2)/2`` and ``b = (λ1 − λ2)/2 · (cos φ, sin φ)`` (the closed form of
``A = R(φ/2) diag(λ1, λ2) R(φ/2)ᵀ``: ``c = tr A / 2``, ``b = ((a11 − a22)/2, a12)``).
"""
from __future__ import annotations

import numpy as np

from ..model import libm
from ..model.legend import DOWNHILL, UPHILL, SlopeFunction, SlopeTable
from ..model.loops import STRONG_RATIO_LIMIT
from ..model.tensors import STRONG

#: Tobler's constants: peak speed (km/h), decay per unit of gradient, gradient of the peak (−).
TOBLER_PEAK_KMH, TOBLER_DECAY, TOBLER_OFFSET = 6.0, 3.5, 0.05


def tobler_speed(gradient):
    """Tobler's walking speed (km/h) on a directional gradient ``dh/dx`` (tan of the slope).

    Examples
    --------
    >>> round(float(tobler_speed(0.0)), 3), float(tobler_speed(-0.05))
    (5.037, 6.0)
    """
    g = np.asarray(gradient, dtype=float)
    return TOBLER_PEAK_KMH * libm.exp(-TOBLER_DECAY * np.abs(g + TOBLER_OFFSET))


def tobler_relative_cost(gradient):
    """Cost per ground metre relative to flat ground, ``v(0)/v(g)``, of Tobler's function."""
    g = np.asarray(gradient, dtype=float)
    return libm.exp(TOBLER_DECAY * (np.abs(g + TOBLER_OFFSET) - TOBLER_OFFSET))


def _table_eigenvalues(table: SlopeTable, slope_deg: np.ndarray) -> np.ndarray:
    slopes = np.asarray(table.slopes, dtype=float)
    values = np.asarray(table.values, dtype=float)  # (entries, 1 or 2)
    columns = [np.interp(slope_deg, slopes, values[:, j]) for j in range(values.shape[1])]
    lam = np.stack(columns, axis=-1)
    if table.of_costs:
        lam = np.sign(lam) * lam * lam
    return np.repeat(lam, 2, axis=-1) if lam.shape[-1] == 1 else lam


def _tobler_eigenvalues(function: SlopeFunction, slope_deg: np.ndarray, along_uphill: bool):
    t = libm.tan(np.radians(slope_deg))
    up = function.flat_cost * tobler_relative_cost(t)
    down = function.flat_cost * tobler_relative_cost(-t)
    first, second = (up, down) if along_uphill else (down, up)
    return np.stack([first * first, second * second], axis=-1)


def slope_eigenvalues(model, slope_deg, along_uphill: bool = True) -> np.ndarray:
    """Eigenvalues ``(…, 2)`` of a slope model at slopes in degrees.

    Parameters
    ----------
    model : SlopeTable or SlopeFunction
    slope_deg : array of float
    along_uphill : bool
        For Tobler's function: whether ``along`` points uphill (azimuth ``uphill``) or
        downhill (azimuth ``downhill``).  Tables do not depend on it.
    """
    slope_deg = np.asarray(slope_deg, dtype=float)
    if isinstance(model, SlopeTable):
        return _table_eigenvalues(model, slope_deg)
    if isinstance(model, SlopeFunction) and model.name == "tobler":
        return _tobler_eigenvalues(model, slope_deg, along_uphill)
    raise ValueError(f"unknown slope model {model!r}")


def part_eigenvalues(part, slope_deg) -> np.ndarray:
    """Eigenvalues ``(N, 2)`` of a unit component at ``N`` cells of the given slopes."""
    n = len(slope_deg)
    if part.slope_model is None:
        return np.broadcast_to(np.asarray(part.eigenvalues, dtype=float), (n, 2))
    return slope_eigenvalues(part.slope_model, slope_deg, part.azimuth_from != DOWNHILL)


def part_azimuths(part, uphill_deg, raster_values) -> np.ndarray:
    """Azimuths ``(N,)`` (degrees clockwise from grid north) of a component at ``N`` cells.

    ``uphill_deg`` and ``raster_values`` are the cells' uphill azimuths and the values of the
    component's raster (either may be None when the component does not use it).
    """
    if part.azimuth_from == UPHILL:
        return np.asarray(uphill_deg, dtype=float)
    if part.azimuth_from == DOWNHILL:
        return (np.asarray(uphill_deg, dtype=float) + 180.0) % 360.0
    if part.azimuth_from == "raster":
        return np.asarray(raster_values, dtype=float)
    n = len(uphill_deg) if uphill_deg is not None else len(raster_values)
    return np.full(n, float(part.azimuth))


def component_coefficients(kind: str, lam: np.ndarray, azimuth_deg: np.ndarray) -> np.ndarray:
    """The six coefficients ``(N, 6)`` of one component, per cell (see the module docstring)."""
    phi = np.radians(90.0 - np.asarray(azimuth_deg, dtype=float))
    cos, sin = np.cos(phi), np.sin(phi)
    l1, l2 = lam[:, 0], lam[:, 1]
    out = np.zeros((len(phi), 6))
    if kind == STRONG:
        half = 0.5 * (l1 - l2)
        out[:, 3] = 0.5 * (l1 + l2)
        out[:, 4] = half * cos
        out[:, 5] = half * sin
    else:  # weak or isotropic: the norm's matrix
        out[:, 0] = l1 * cos * cos + l2 * sin * sin
        out[:, 1] = (l1 - l2) * cos * sin
        out[:, 2] = l1 * sin * sin + l2 * cos * cos
    return out


#: The largest eigenvalue magnitude a cell may take (a cost of 10⁶ per metre), as in legends.
MAX_EIGENVALUE = 1e12


def raster_value_problems(kind: str, lam: np.ndarray) -> tuple[np.ndarray, str]:
    """``(bad rows, reason)`` of per-cell eigenvalue pairs ``(N, 2)`` of a component of ``kind``,
    checked as the legend checks fixed ones: isotropic ``λ ≥ 0``, weak both ``> 0``, strong
    without gaining loops; all at most :data:`MAX_EIGENVALUE` in magnitude."""
    big = np.abs(lam).max(axis=1) > MAX_EIGENVALUE
    if big.any():
        return big, (f"are out of range: eigenvalues must be at most {MAX_EIGENVALUE:g} in "
                     "magnitude (costs 1e6 per metre); use nodata for cells that cannot be "
                     "crossed")
    if kind == STRONG:
        return strong_loop_cells(lam), "let the unit alone run closed loops of negative cost"
    if kind == "weak":
        return (lam <= 0).any(axis=1), "are not both > 0: a weak unit must be positive definite"
    return (lam < 0).any(axis=1), "must be ≥ 0"


def strong_loop_cells(lam: np.ndarray) -> np.ndarray:
    """Which rows of strong eigenvalue pairs ``(N, 2)`` let a uniform unit alone gain on a loop.

    The vectorised form of :func:`anisonav.model.loops.unit_admits_negative_loop` for strong
    units: a negative eigenvalue with trace ≤ 0, or ``λ_min/λ_max < −(4√2 − 5)``.
    """
    lo, hi = lam.min(axis=1), lam.max(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(hi > 0, lo / np.where(hi > 0, hi, 1.0), -np.inf)
    return (lo < 0) & ((hi <= 0) | (lo + hi <= 0) | (ratio < STRONG_RATIO_LIMIT))
