"""Negative loops: when a cost model lets a closed path gain, and the linear potential that rules it out.

A closed loop's cost is a sum of arc costs whose displacements add up to zero.  If a linear
function ``ℓ`` bounds every cost per unit length from below, ``F(u) ≥ ⟨ℓ, u⟩``, then every loop
costs at least ``⟨ℓ, Σ displacements⟩ = 0``; conversely (LP duality) if no such ``ℓ`` exists
some non-negative combination of directions sums to zero with negative cost: a gaining loop.
The same ``ℓ`` is the potential that makes reduced arc costs non-negative (docs/model.md §3).
"""
from __future__ import annotations

from itertools import combinations

import numpy as np

#: A uniform strong unit with ``λ_max > 0`` admits gaining loops iff ``λ_min/λ_max`` is below this.
STRONG_RATIO_LIMIT = -(4.0 * np.sqrt(2.0) - 5.0)


def unit_admits_negative_loop(anisotropy: str, eigenvalues) -> str | None:
    """Why a uniform unit, on its own and in the continuum, admits closed loops of negative cost.

    Parameters
    ----------
    anisotropy : {'isotropic', 'weak', 'strong'}
    eigenvalues : sequence of float
        ``(λ_along, λ_other)``; a single value for isotropic units.

    Returns
    -------
    str or None
        A one-line reason, or None when every closed loop costs at least zero.

    Examples
    --------
    >>> unit_admits_negative_loop('strong', (5, -3)) is None
    True
    >>> unit_admits_negative_loop('strong', (1, -0.9))
    'λ_min/λ_max = -0.9 < -(4√2-5) ≈ -0.657: a loop mixing along and opposite moves gains'
    """
    lam = np.atleast_1d(np.asarray(eigenvalues, dtype=float))
    lo, hi = float(lam.min()), float(lam.max())
    if anisotropy != "strong":
        # weak and isotropic costs are norms: loops cost ≥ 0 iff the eigenvalues are ≥ 0.
        return None if lo >= 0 else f"negative eigenvalue {lo:g}: every loop gains"
    if lo >= 0:
        return None
    if hi <= 0 or lo + hi <= 0:
        return f"trace {lo + hi:g} ≤ 0: going there and back costs nothing or gains"
    ratio = lo / hi
    if ratio < STRONG_RATIO_LIMIT:
        return (
            f"λ_min/λ_max = {ratio:.3g} < -(4√2-5) ≈ {STRONG_RATIO_LIMIT:.3f}: "
            "a loop mixing along and opposite moves gains"
        )
    return None


def max_margin_potential(directions, costs) -> tuple[np.ndarray, float]:
    """The linear potential ``ℓ`` maximising ``m = min_j (costs_j − ⟨ℓ, directions_j⟩)``.

    A 3-variable LP; its optimum lies where three constraints are tight, so the (at most 48·47·46/6)
    triples are enumerated exactly, without an LP library.

    Parameters
    ----------
    directions : (K, 2) array
        Unit ground directions (they must not all lie in one half-plane).
    costs : (K,) array
        Least cost per unit length along each direction, over the units concerned.

    Returns
    -------
    ell : (2,) ndarray
    margin : float
        ``m ≥ 0`` iff no loop of the given moves gains; ``costs − directions @ ell ≥ margin``.

    Examples
    --------
    >>> d = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], float)
    >>> ell, m = max_margin_potential(d, np.array([1.0, 2.0, 3.0, 2.0]))
    >>> ell.round(12).tolist(), round(m, 12)
    ([-1.0, 0.0], 2.0)
    """
    d = np.asarray(directions, dtype=float)
    g = np.asarray(costs, dtype=float)
    triples = np.array(list(combinations(range(len(d)), 3)))
    systems = np.concatenate([d[triples], np.ones(triples.shape + (1,))], axis=2)
    det = np.linalg.det(systems)
    ok = np.abs(det) > 1e-12
    solutions = np.linalg.solve(systems[ok], g[triples[ok]][..., None])[..., 0]
    ell = solutions[:, :2]
    # The true margin of each candidate ℓ (not the value it was solved for): the best is the optimum.
    margins = (g[None, :] - ell @ d.T).min(axis=1)
    best = int(np.argmax(margins))
    return ell[best], float(margins[best])


def stencil_loop_margin(anisotropy: str, matrix, directions) -> float:
    """The margin of :func:`max_margin_potential` for one uniform unit on a stencil's directions.

    Negative: that unit alone, on a graph with these moves, has loops of negative cost.
    """
    from .tensors import cost_per_length

    return max_margin_potential(directions, cost_per_length(anisotropy, matrix, directions))[1]
