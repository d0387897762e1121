"""The convex relaxation of a unit's cost: the lower convex envelope F** over the directions.

A strong unit's cost per metre ``F(u) = s(c + ⟨b, u⟩)`` is not convex when an eigenvalue is
negative: in some directions a zig-zag between two other directions is cheaper than the straight
line.  The cheapest cost per metre of net displacement along ``u`` is the lower convex envelope
``F**`` of the positively homogeneous ``f(v) = |v|·F(v/|v|)``.  In the plane it is the cheapest
combination of two directions bracketing ``u``::

    F**(u) = min { a·F(u1) + b·F(u2) : a·u1 + b·u2 = u, a, b ≥ 0 }

so wherever ``F** < F`` the optimum drives a *switchback*: legs along ``u1`` and ``u2`` (the
*contact* directions where ``F** = F`` on either side), ``a`` and ``b`` metres of each per metre
of progress.  Between two consecutive contact directions (a *gap*) the legs are the same, only
their shares change.

Facts the rest of anisonav relies on:

* ``F**`` commutes with rotation: a strong unit's is computed once per eigenvalue pair in the
  unit's own frame (angle ``ψ`` from the ``along`` direction: ``F = s(c + r·cos ψ)``,
  ``r = |b|``) and rotated by the unit's azimuth.  A mixed unit (``F = sqrt(uᵀWu) +
  s(c + ⟨b, u⟩)``, two parts of their own azimuths) has no such frame: its envelope is computed
  in the ground frame from its six coefficients.
* A linear function bounds ``F`` from below iff it bounds ``F**`` (``F**`` is the largest convex,
  positively homogeneous minorant of ``F``, and a linear function is one), so the potential LP
  and the negative-loop verdicts do not change.  A unit that admits gaining loops on its own has
  no finite envelope (``F** = −∞``); it keeps ``F``.
* Weak and isotropic units (norms) are convex: ``F** = F``, no gap.  So is a mixed unit whose
  strong part has no negative eigenvalue (a sum of convex parts); with one, the strong part's
  square-root kink where ``c + ⟨b, u⟩`` changes sign makes the sum non-convex whatever the
  weak part.

Computation (in the engine): ``N = 2^18`` sampled directions; with a strictly positive
``G = F − ⟨ℓ0, u⟩`` (a linear potential ``ℓ0``: a strong unit's best one lies on its axis by
symmetry, a golden-section search; a mixed unit's is the best over the plane, nested golden
sections of the concave least margin) the envelope's unit ball is the convex hull of the
sampled points ``u/G(u)`` (a Graham scan in angular order); hull vertices are contact
directions.
Contact angles are exact to one sample (2.4e-5 rad), so envelope values are exact to second
order (about 1e-9 relative).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import _engine
from . import libm
from .tensors import MIXED, STRONG, cost_per_length

#: Directions sampled on the circle for the envelope.
SAMPLES = 1 << 18
#: Directions the unit's axis potential is first sought on.
POTENTIAL_RING = 1 << 12
#: A gap whose largest saving per metre is below this share of the unit's cost scale is noise.
GAP_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Gap:
    """A range of directions where the envelope lies below ``F``: the legs of a switchback.

    Angles are radians counter-clockwise (own frame: from the unit's ``along`` direction;
    ground frame: from east), ``first < second < first + π``; ``costs`` are ``F`` along each leg.
    """

    first: float
    second: float
    costs: tuple
    saving: float

    def rotated(self, angle: float) -> "Gap":
        return Gap(self.first + angle, self.second + angle, self.costs, self.saving)


def strong_cost(c: float, r: float, psi) -> np.ndarray:
    """``F(ψ) = s(c + r·cos ψ)`` of a strong unit in its own frame (``s`` the signed root)."""
    x = c + r * np.cos(psi)
    return np.sign(x) * np.sqrt(np.abs(x))


def hull_vertices(px, py) -> np.ndarray:
    """Indices of the convex hull's vertices of points sorted by angle around an interior origin.

    A Graham scan started at the farthest point (certainly a vertex); collinear points dropped
    (the engine's ``engine/model/hull.hpp``).
    """
    px = np.ascontiguousarray(px, dtype=np.float64)
    py = np.ascontiguousarray(py, dtype=np.float64)
    stack = np.empty(len(px) + 1, dtype=np.int64)
    return stack[:_engine.model_hull_vertices(px, py, stack)]


@lru_cache(maxsize=256)
def strong_gaps(c: float, r: float, samples: int = SAMPLES) -> tuple | None:
    """The gaps of a strong unit's envelope in its own frame, or None if it admits gaining loops.

    Parameters
    ----------
    c, r : float
        ``F(ψ) = s(c + r·cos ψ)``: ``c = (λ_along + λ_opposite)/2``, ``r = (λ_along − λ_opposite)/2``
        (``r ≥ 0`` when ``λ_along ≥ λ_opposite``; a negative ``r`` is the same unit turned by π).
    samples : int
        Directions on the circle; the contact angles are exact to one of them.

    Returns
    -------
    tuple of Gap or None
        Empty for convex costs.

    Notes
    -----
    The hull is taken over every sample, in the engine (``engine/model/envelope.hpp``); the
    potential is sought on ``POTENTIAL_RING`` directions first, on all of them only where that
    one fails to make ``G > 0`` somewhere.

    Examples
    --------
    The hill side's meadow (eigenvalues 50 uphill, −1 downhill) zig-zags downhill:

    >>> gaps = strong_gaps(24.5, 25.5)
    >>> [(round(float(np.degrees(g.first)), 1), round(float(np.degrees(g.second)), 1)) for g in gaps]
    [(104.9, 166.8), (193.2, 255.1)]
    """
    return _gaps_of(_engine.model_strong_gaps(float(c), float(r), int(samples),
                                              max(1, samples // POTENTIAL_RING), GAP_TOLERANCE))


def _gaps_of(rows) -> tuple | None:
    """The engine's gap rows ``[first, second, F(first), F(second), saving]`` as :class:`Gap`
    (None: the unit admits gaining loops)."""
    if rows is None:
        return None
    rows = np.asarray(rows, dtype=np.float64).reshape(-1, 5)
    return tuple(Gap(float(first), float(second), (float(f1), float(f2)), float(saving))
                 for first, second, f1, f2, saving in rows)


@lru_cache(maxsize=256)
def _coefficient_gaps(coefficients: tuple, samples: int) -> tuple | None:
    return _gaps_of(_engine.model_coefficient_gaps(list(coefficients), int(samples),
                                                   max(1, samples // POTENTIAL_RING),
                                                   GAP_TOLERANCE))


def coefficient_gaps(coefficients, samples: int = SAMPLES) -> tuple | None:
    """The gaps of the envelope of any unit given by its six coefficients ``[w11, w12, w22, c,
    b1, b2]`` (``F(u) = sqrt(uᵀWu) + s(c + ⟨b, u⟩)``), in the ground frame; None if it admits
    gaining loops (no linear potential makes ``F − ⟨ℓ, u⟩ > 0``).

    Examples
    --------
    A ploughed slope (weak part isotropic 1 per metre, strong part eigenvalues 5 north and −3
    south) zig-zags across the slope and down it:

    >>> gaps = coefficient_gaps([1, 0, 1, 1, 0, 4])
    >>> [(round(float(np.degrees(g.first)), 1), round(float(np.degrees(g.second)), 1)) for g in gaps]
    [(128.9, 200.1), (339.9, 411.1)]
    """
    key = tuple(float(x) for x in np.asarray(coefficients, dtype=float)[:6])
    return _coefficient_gaps(key, int(samples))


def leg_lengths(first: float, second: float, angle) -> tuple[np.ndarray, np.ndarray]:
    """Metres ``(a, b)`` along legs at ``first`` and ``second`` per metre of progress at ``angle``."""
    det = np.sin(second - first)
    return np.sin(second - angle) / det, np.sin(angle - first) / det


def chord_cost(first, second, cost_first, cost_second, angle) -> np.ndarray:
    """The envelope's value inside a gap: ``a·F(u1) + b·F(u2)``."""
    a, b = leg_lengths(first, second, angle)
    return a * cost_first + b * cost_second


def strong_frame(matrix) -> tuple[float, float, float]:
    """``(c, r, φ)`` of a strong unit's tensor: ``F(u) = s(c + r·cos(θ − φ))``, ``r ≥ 0``."""
    c = 0.5 * (matrix[0, 0] + matrix[1, 1])
    b1, b2 = 0.5 * (matrix[0, 0] - matrix[1, 1]), float(matrix[0, 1])
    return float(c), float(np.hypot(b1, b2)), float(libm.arctan2(b2, b1))


def unit_gaps(anisotropy: str, matrix) -> tuple | None:
    """Gaps of a unit's envelope in the ground frame (east = 0, counter-clockwise).

    ``matrix``: the unit's tensor ``A``, or a mixed unit's six coefficients
    (:func:`anisonav.model.tensors.unit_six_coefficients`).  None: the unit admits gaining loops
    (no finite envelope; it keeps ``F``).  Empty: convex.
    """
    if anisotropy == MIXED:
        return coefficient_gaps(matrix)
    if anisotropy != STRONG:
        return ()
    c, r, phi = strong_frame(np.asarray(matrix, dtype=float))
    gaps = strong_gaps(c, r)
    return None if gaps is None else tuple(g.rotated(phi) for g in gaps)


def envelope_cost(anisotropy: str, matrix, directions, gaps=None) -> np.ndarray:
    """``F**`` of a unit along unit vectors ``directions`` (shape (..., 2)).

    ``matrix`` as for :func:`unit_gaps`; ``gaps`` defaults to :func:`unit_gaps`; a unit without
    a finite envelope returns ``F``.
    """
    u = np.asarray(directions, dtype=float)
    cost = np.array(cost_per_length(anisotropy, matrix, u), dtype=float)
    gaps = unit_gaps(anisotropy, matrix) if gaps is None else gaps
    angle = libm.arctan2(u[..., 1], u[..., 0])
    for gap in gaps or ():
        rel = (angle - gap.first) % (2.0 * np.pi)
        inside = (rel > 0.0) & (rel < gap.second - gap.first)
        chord = chord_cost(gap.first, gap.second, gap.costs[0], gap.costs[1], gap.first + rel)
        cost = np.where(inside, np.minimum(cost, chord), cost)
    return cost


def gap_table(field) -> tuple[np.ndarray, np.ndarray, list]:
    """The envelope of every unit of a per-unit field, for the compiled kernels.

    Returns
    -------
    gap_ptr : (U + 1,) int64
        Unit ``u``'s gaps are rows ``gap_ptr[u]:gap_ptr[u + 1]`` of ``gaps``.
    gaps : (G, 6) float64
        ``[u1x, u1y, u2x, u2y, F(u1), F(u2)]``: the two leg directions (ground frame) and ``F``.
    unrelaxed : list of str
        Units present that admit gaining loops on their own and so keep ``F``.
    """
    ptr, rows, unrelaxed = [0], [], []
    for u, name in enumerate(field.names):
        gaps = ()
        if field.passable[u]:
            gaps = unit_gaps(*field.unit_tensor(u))
            if gaps is None:
                if field.present[u]:
                    unrelaxed.append(name)
                gaps = ()
        for g in gaps:
            rows.append([np.cos(g.first), np.sin(g.first), np.cos(g.second), np.sin(g.second),
                         g.costs[0], g.costs[1]])
        ptr.append(len(rows))
    return (np.array(ptr, dtype=np.int64), np.array(rows, dtype=np.float64).reshape(-1, 6),
            unrelaxed)


def relaxed_cells(coefficients) -> np.ndarray:
    """Per cell of ``(rows, cols, 6)`` coefficients, whether the engine prices it by its convex
    envelope ``F**`` (a strong cell with a negative eigenvalue and no gaining loop of its
    own), which is convex."""
    coefficients = np.ascontiguousarray(coefficients, dtype=np.float64)
    out = np.zeros(coefficients.shape[:2], dtype=bool)
    _engine.model_cell_envelopes(coefficients, out)
    return out


#: Rows of a per-cell field looked at in one go: no full-size temporaries.
ROW_BLOCK = 256


def cell_blocks(field):
    """``(unit index, coefficients, passable, relaxed)`` of a per-cell tensor field, block of
    :data:`ROW_BLOCK` rows after block (``relaxed``: :func:`relaxed_cells`)."""
    for r in range(0, field.shape[0], ROW_BLOCK):
        index = field.unit_index[r:r + ROW_BLOCK]
        block = field.coefficients[r:r + ROW_BLOCK]
        yield index, block, field.passable[index], relaxed_cells(block)


def any_relaxed_cell(field) -> bool:
    """Whether some passable cell of a per-cell tensor field is priced by its envelope: only
    then do the kernels need the relaxed cost policy (it costs every other cell a test)."""
    return any((relaxed & passable).any() for _, _, passable, relaxed in cell_blocks(field))
