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

* ``F**`` commutes with rotation: it is computed once per eigenvalue pair in the unit's own
  frame (angle ``ψ`` from the ``along`` direction: ``F = s(c + r·cos ψ)``, ``r = |b|``) and
  rotated by the unit's azimuth.
* A linear function bounds ``F`` from below iff it bounds ``F**`` (``F**`` is the largest convex,
  positively homogeneous minorant of ``F``, and a linear function is one), so the potential LP
  and the negative-loop verdicts do not change.  A unit that admits gaining loops on its own has
  no finite envelope (``F** = −∞``); it keeps ``F``.
* Weak and isotropic units (norms) are convex: ``F** = F``, no gap.

Computation: ``N = 2^18`` sampled directions; with a strictly positive ``G = F − ⟨ℓ0, u⟩`` (the
unit's best linear potential ``ℓ0``, which lies on the unit's axis by symmetry) the envelope's
unit ball is the convex hull of the sampled points ``u/G(u)`` (a Graham scan in angular order);
hull vertices are contact directions.  Contact angles are exact to one sample (2.4e-5 rad), so
envelope values are exact to second order (about 1e-9 relative).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import _engine
from . import libm

#: Directions sampled on the circle for the envelope.
SAMPLES = 1 << 18
#: Directions of the envelope's first, coarse pass.
COARSE = 1 << 12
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


def _axis_potential(c: float, r: float, psi: np.ndarray, cost: np.ndarray) -> tuple[float, float]:
    """The best potential ``ℓ0 = (t, 0)`` on the unit's axis and its margin ``min F − t·cos ψ``.

    The margin is concave in ``t``: a golden-section search over ``|t| ≤ max |F|``.
    """
    cos = np.cos(psi)
    scale = float(np.abs(cost).max())
    lo, hi = -scale, scale
    ratio = (np.sqrt(5.0) - 1.0) / 2.0

    def margin(t):
        return float((cost - t * cos).min())

    a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    fa, fb = margin(a), margin(b)
    for _ in range(80):
        if fa < fb:
            lo, a, fa = a, b, fb
            b = lo + ratio * (hi - lo)
            fb = margin(b)
        else:
            hi, b, fb = b, a, fa
            a = hi - ratio * (hi - lo)
            fa = margin(a)
    t = 0.5 * (lo + hi)
    return t, margin(t)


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
def strong_gaps(c: float, r: float, samples: int = SAMPLES, coarse: int = COARSE) -> tuple | None:
    """The gaps of a strong unit's envelope in its own frame, or None if it admits gaining loops.

    Parameters
    ----------
    c, r : float
        ``F(ψ) = s(c + r·cos ψ)``: ``c = (λ_along + λ_opposite)/2``, ``r = (λ_along − λ_opposite)/2``
        (``r ≥ 0`` when ``λ_along ≥ λ_opposite``; a negative ``r`` is the same unit turned by π).
    samples : int
        Directions on the circle; the contact angles are exact to one of them.
    coarse : int
        Directions of the first, coarse pass (``coarse = samples`` scans every direction).

    Returns
    -------
    tuple of Gap or None
        Empty for convex costs.

    Notes
    -----
    The hull is taken over a subset of the ``samples`` directions: a coarse ring plus every
    direction near a coarse contact, a cusp (``c + r·cos ψ = 0``) or a coarse direction where
    ``F + F'' < 0`` (where the cost is locally non-convex; every gap contains such directions),
    widened until each contact found has its fine neighbours in the subset.  A hull edge of all
    the samples whose ends are in the subset is an edge of the subset's hull, so the gaps equal
    those of the full scan (``coarse = samples``) at a small fraction of its cost.

    Examples
    --------
    The hill side's meadow (eigenvalues 50 uphill, −1 downhill) zig-zags downhill:

    >>> gaps = strong_gaps(24.5, 25.5)
    >>> [(round(float(np.degrees(g.first)), 1), round(float(np.degrees(g.second)), 1)) for g in gaps]
    [(104.9, 166.8), (193.2, 255.1)]
    """
    step = 2.0 * np.pi / samples
    stride = max(1, samples // coarse)
    ring = np.arange(0, samples, stride)
    scale = max(float(np.abs(strong_cost(c, r, np.array([0.0, np.pi]))).max()), 1e-300)
    # The potential only has to make G > 0: found on a coarse ring, checked where it is used.
    potential_ring = np.arange(0, samples, max(1, samples // COARSE)) * step
    t, _ = _axis_potential(c, r, potential_ring, strong_cost(c, r, potential_ring))
    chosen = np.zeros(samples, dtype=np.bool_)
    chosen[ring] = True
    if stride > 1:
        chosen[_suspects(c, r, samples)] = True
        chosen |= _dilate(chosen & ~_ring_mask(samples, stride), 3 * stride)
    while True:
        index = np.flatnonzero(chosen)
        psi = index * step
        cost = strong_cost(c, r, psi)
        g = cost - t * np.cos(psi)
        if not float(g.min()) > 1e-9 * scale:
            t, margin = _axis_potential(c, r, psi, cost)
            if not margin > 1e-9 * scale:
                return None  # no potential on these directions, so none on all of them
            if stride > 1:
                return strong_gaps(c, r, samples, samples)
            g = cost - t * np.cos(psi)
        vertices = hull_vertices(np.cos(psi) / g, np.sin(psi) / g)
        following = np.roll(vertices, -1)
        skips = (following - vertices) % len(index) > 1
        first, second = index[vertices[skips]], index[following[skips]]
        if stride == 1:
            break
        before = int(np.count_nonzero(chosen))
        chosen |= _dilate(_ends(samples, first, second), 3 * stride)
        for i, j in zip(first.tolist(), second.tolist()):
            chosen |= _beyond_chord(c, r, i, j, samples)
        if int(np.count_nonzero(chosen)) == before:
            break
    order = np.argsort(first, kind="stable")
    pairs = zip(first[order].tolist(), second[order].tolist())
    gaps = [_gap(c, r, i, j, samples) for i, j in pairs]
    return tuple(gap for gap in gaps if gap.saving > GAP_TOLERANCE * scale)


def _ends(samples: int, first, second) -> np.ndarray:
    """A mask of the samples ``first`` and ``second``."""
    mask = np.zeros(samples, dtype=np.bool_)
    mask[first] = True
    mask[second] = True
    return mask


def _dilate(mask: np.ndarray, radius: int) -> np.ndarray:
    """``mask`` widened by ``radius`` samples on either side, on the circle."""
    padded = np.concatenate([mask[-radius:], mask, mask[:radius]]).astype(np.int32)
    window = np.cumsum(np.concatenate([[0], padded]))
    return (window[2 * radius + 1:] - window[:-2 * radius - 1]) > 0


def _ring_mask(samples: int, stride: int) -> np.ndarray:
    mask = np.zeros(samples, dtype=np.bool_)
    mask[::stride] = True
    return mask


def _beyond_chord(c: float, r: float, i: int, j: int, samples: int) -> np.ndarray:
    """A mask of the samples between ``i`` and ``j`` whose points lie beyond the chord ``i–j``.

    Such a sample is cheaper than the switchback between ``i`` and ``j``: the true hull has a
    vertex there, so it must be among the directions the hull is taken over.
    """
    step = 2.0 * np.pi / samples
    width = (j - i) % samples
    index = np.arange(i + 1, i + width) % samples
    mask = np.zeros(samples, dtype=np.bool_)
    if width > 1:
        ends = strong_cost(c, r, np.array([i * step, j * step]))
        chord = chord_cost(i * step, i * step + width * step, ends[0], ends[1], index * step)
        mask[index[strong_cost(c, r, index * step) < chord]] = True
    return mask


def _suspects(c: float, r: float, samples: int) -> np.ndarray:
    """Sample indices that bound the directions where ``F + F'' < 0`` (every gap holds some).

    With ``x = c + r·cos ψ``, ``y = cos ψ``: ``F + F'' = q(y)/(4·x^{3/2})`` where ``x > 0`` and
    ``−q(y)/(4·|x|^{3/2})`` where ``x < 0``, ``q(y) = 3r²y² + 6cry + 4c² − r²``.  So the cost is
    non-convex between a cusp (``x = 0``) and the upper root of ``q`` on the side where
    ``x > 0``, and beyond the lower root (around ``ψ = π``) on the side where ``x < 0``: these
    angles, and ``π``, are the suspects; none when both eigenvalues are positive.
    """
    if r == 0.0 or abs(c) >= abs(r):
        return np.empty(0, dtype=np.int64)
    ys = [-c / r, -1.0]
    disc = 36.0 * c * c * r * r - 12.0 * r * r * (4.0 * c * c - r * r)
    if disc >= 0.0:
        ys += [(-6.0 * c * r + sign * np.sqrt(disc)) / (6.0 * r * r) for sign in (-1.0, 1.0)]
    angles = [a for y in ys if -1.0 <= y <= 1.0 for a in (libm.arccos(y), 2.0 * np.pi - libm.arccos(y))]
    return np.unique(np.round(np.array(angles) * samples / (2.0 * np.pi)).astype(np.int64) % samples)


def _gap(c: float, r: float, i: int, j: int, samples: int) -> Gap:
    """The gap between contact samples ``i`` and ``j``, its saving taken over every sample."""
    step = 2.0 * np.pi / samples
    width = (j - i) % samples
    first = i * step
    inside = (np.arange(i + 1, i + width) % samples) * step
    cost_first, cost_second = strong_cost(c, r, np.array([i * step, j * step]))
    envelope = chord_cost(first, first + width * step, cost_first, cost_second, inside)
    saving = float((strong_cost(c, r, inside) - envelope).max()) if width > 1 else 0.0
    return Gap(first, first + width * step, (float(cost_first), float(cost_second)), saving)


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

    None: the unit admits gaining loops (no finite envelope; it keeps ``F``).  Empty: convex.
    """
    if anisotropy != "strong":
        return ()
    c, r, phi = strong_frame(np.asarray(matrix, dtype=float))
    gaps = strong_gaps(c, r)
    return None if gaps is None else tuple(g.rotated(phi) for g in gaps)


def envelope_cost(anisotropy: str, matrix, directions, gaps=None) -> np.ndarray:
    """``F**`` of a unit along unit vectors ``directions`` (shape (..., 2)).

    ``gaps`` defaults to :func:`unit_gaps`; a unit without a finite envelope returns ``F``.
    """
    from .tensors import cost_per_length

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
    from .tensors import ANISOTROPY_CODES

    kinds = {code: name for name, code in ANISOTROPY_CODES.items()}
    ptr, rows, unrelaxed = [0], [], []
    for u, name in enumerate(field.names):
        gaps = ()
        if field.passable[u]:
            gaps = unit_gaps(kinds[int(field.anisotropy[u])], field.matrices[u])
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
