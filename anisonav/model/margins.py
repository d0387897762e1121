"""The loop margins of many units at once, by LP duality: :func:`unit_margins`.

``anisonav check`` reports, for each unit of a legend, the margin ``m`` of the linear potential
that best bounds its costs, ``m = max_ℓ min_j (g_j − ⟨ℓ, d_j⟩)``
(:func:`anisonav.model.loops.max_margin_potential` solves that LP for one unit).  Its dual is
``min Σ λ_j g_j`` over ``λ ≥ 0``, ``Σ λ_j = 1``, ``Σ λ_j d_j = 0``: the cheapest *balanced*
mix of moves, i.e. the cost per unit length of the best closed loop.  A basic solution uses two
opposite directions or three whose triangle holds the origin, with weights that depend on the
directions only.  So the weights are found once per stencil, and every unit's margin is a
minimum of a few hundred dot products — a 10,000-unit legend in a fraction of a second instead
of minutes.
"""
from __future__ import annotations

from functools import lru_cache
from itertools import combinations

import numpy as np

__all__ = ["unit_margins", "balanced_mixes"]


@lru_cache(maxsize=8)
def _mixes(key: bytes, k: int):
    d = np.frombuffer(key, dtype=np.float64).reshape(k, 2)
    index, weight = [], []
    for i, j in combinations(range(k), 2):  # two opposite moves: half of each
        if abs(d[i, 0] + d[j, 0]) < 1e-12 and abs(d[i, 1] + d[j, 1]) < 1e-12:
            index.append((i, j, j))
            weight.append((0.5, 0.5, 0.0))
    triples = np.array(list(combinations(range(k), 3)), dtype=np.int64).reshape(-1, 3)
    p, q, r = d[triples[:, 0]], d[triples[:, 1]], d[triples[:, 2]]
    cross = lambda a, b: a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]  # noqa: E731
    area = cross(q - p, r - p)
    ok = np.abs(area) > 1e-12
    # Barycentric coordinates of the origin in the triangle p, q, r.
    wp = cross(q[ok], r[ok]) / area[ok]
    wq = cross(r[ok], p[ok]) / area[ok]
    wr = cross(p[ok], q[ok]) / area[ok]
    w = np.column_stack([wp, wq, wr])
    inside = (w >= -1e-12).all(axis=1)
    index = np.vstack([np.array(index, dtype=np.int64).reshape(-1, 3), triples[ok][inside]])
    weight = np.vstack([np.array(weight).reshape(-1, 3), np.clip(w[inside], 0.0, None)])
    return index, weight


def balanced_mixes(directions):
    """``(index, weight)``: the (M, 3) direction indices and non-negative weights (summing to 1)
    of every basic balanced mix of ``directions`` (weights · directions = 0)."""
    d = np.ascontiguousarray(directions, dtype=np.float64).reshape(-1, 2)
    return _mixes(d.tobytes(), len(d))


def unit_margins(directions, costs, chunk: int = 2048) -> np.ndarray:
    """The margin ``max_ℓ min_j (costs[u, j] − ⟨ℓ, directions[j]⟩)`` of every unit ``u``.

    Parameters
    ----------
    directions : (K, 2) array
        Unit ground directions, not all in one half-plane.
    costs : (U, K) array
        Each unit's cost per unit length along each direction.
    chunk : int
        Units per block (bounds the memory: ``chunk × mixes`` floats).

    Returns
    -------
    (U,) ndarray
        Negative where a unit alone, with these moves, runs loops of negative cost.

    Examples
    --------
    >>> d = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], float)
    >>> unit_margins(d, np.array([[1.0, 2.0, 3.0, 2.0], [1.0, 1.0, -2.0, 1.0]])).tolist()
    [2.0, -0.5]
    """
    index, weight = balanced_mixes(directions)
    g = np.asarray(costs, dtype=np.float64).reshape(-1, np.shape(directions)[0])
    if not len(index):
        raise ValueError("the directions lie in one half-plane: no closed loop exists")
    out = np.empty(len(g))
    for lo in range(0, len(g), chunk):
        block = g[lo:lo + chunk]
        out[lo:lo + chunk] = np.einsum("umk,mk->um", block[:, index], weight).min(axis=1)
    return out
