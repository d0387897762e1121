"""What the eikonal solver must know about a field before it runs: convexity and causality.

* **Convexity.** The scheme minimises over the stencil polygon's edges; it converges to the
  continuum optimum when the cost per metre ``F`` is convex (its unit ball is convex).  A weak
  part ``sqrt(uᵀWu)`` is convex iff ``W`` is positive semi-definite; a strong part
  ``s(c + ⟨b, u⟩)`` is convex iff ``c ≥ |b|`` (both eigenvalues ≥ 0); with a negative
  eigenvalue the skew-norm has a square-root kink where it changes sign and is not convex.
  Sums of convex parts (mixed units) are convex; a strong part with a negative eigenvalue
  makes the sum non-convex whatever the weak part (its root's kink of infinite slope).  A
  per-unit strong or mixed unit with a negative eigenvalue is replaced by its convex envelope
  ``F**`` (:func:`anisonav.search.eikonal.march.unit_coefficients`) unless it admits gaining
  loops on its own; so is every strong cell of a per-cell (terrain) field, from the engine's
  table of strong envelopes (:func:`~anisonav.model.envelope.relaxed_cells`).  Mixed cells
  of per-cell fields keep ``F``.
* **Causality.** Dijkstra order is exact for a cell when every update it can receive is at
  least the values it interpolates: ``⟨∇G(p), a⟩ ≥ 0`` and ``⟨∇G(p), b⟩ ≥ 0`` for all ``p`` in
  each edge's cone, ``G(p) = F(−Jp) + ⟨ℓ, Jp⟩`` the reduced cost of the move from ``y + p``
  (Sethian & Vladimirsky 2003; Mirebeau 2014).  Costs mixed along a move are convex
  combinations, so checking every unit (or cell) alone suffices.
"""
from __future__ import annotations

import numpy as np

from ... import _engine
from ...model.envelope import cell_blocks
from .march import polygon_offsets

#: Points per edge at which causality is checked (ends included).
CAUSALITY_SAMPLES = 5


def half_causality_margin(field, interior, potential, relax_cells=False) -> float:
    """Keep the 16-neighbour polygon (the :data:`~anisonav.search.eikonal.march.HALF` mark of
    ``interior``, in place) only on cells where it is causal; the least margin over those
    (inf if none).  Every update of such a cell interpolates values of its own polygon's
    offsets, so the margin of each cell's own polygon bounds its rise (Dijkstra order and
    the bucket width hold cell by cell)."""
    offsets = polygon_offsets(16)
    return float(_engine.eikonal_half_causal(interior, field.coefficients, field.row_class,
                                             field.jacobians, np.asarray(potential, dtype=float),
                                             offsets, CAUSALITY_SAMPLES, bool(relax_cells)))


def causality_margin(field, tables, potential, skip=None) -> float:
    """The least rise of an update over the values it interpolates (< 0: not causal).

    Over every unit present (or cell, for per-cell fields, but those ``skip`` marks
    :data:`~anisonav.search.eikonal.march.HALF`: they take the 16-neighbour polygon, checked by
    :func:`half_causality_margin`), edge and sample point.
    """
    ell = np.asarray(potential, dtype=float)
    if field.coefficients is not None:
        skip = np.zeros((1, 1), np.uint8) if skip is None else skip
        return float(_engine.eikonal_cells_causal(field.unit_index, field.passable,
                                                  field.coefficients, field.row_class,
                                                  field.jacobians, ell, tables.offsets,
                                                  CAUSALITY_SAMPLES, skip,
                                                  bool(tables.relax_cells)))
    usable = np.nonzero(field.present & field.passable)[0]
    least = np.inf
    for jac in np.unique(field.jacobians, axis=0):
        for u in usable:
            least = min(least, _engine.eikonal_causal(tables.unit_coefficients[u], jac, ell,
                                                      tables.offsets, CAUSALITY_SAMPLES))
    return float(least)


def _nonconvex(co) -> np.ndarray:
    """Rows of coefficients ``(..., 6)`` (or unit rows with envelope gaps, which are convex)
    whose cost per metre is not convex (as priced: per-cell strong cells by their envelope are
    excluded by the caller)."""
    co = np.asarray(co, dtype=float)
    w11, w12, w22, c, b1, b2 = np.moveaxis(co[..., :6], -1, 0)
    weak_bad = (w11 < 0) | (w22 < 0) | (w11 * w22 - w12 * w12 < -1e-12 * (w11 * w11 + w22 * w22))
    strong_bad = np.hypot(b1, b2) > c * (1 + 1e-12) + 1e-300
    if co.shape[-1] > 6:
        strong_bad &= co[..., 6] == 0  # relaxed to its convex envelope
    return weak_bad | strong_bad


def unit_convexity(field, tables) -> tuple[list[str], list[str]]:
    """Names of the units present whose cost per metre is not convex somewhere, and of those
    priced by their convex envelope ``F**`` somewhere (per-unit rows with gaps, or a per-cell
    field's strong cells with a negative eigenvalue), in one pass over a per-cell field."""
    if field.coefficients is None:
        usable = field.present & field.passable
        bad = _nonconvex(tables.unit_coefficients) & usable
        relaxed = (tables.unit_coefficients[:, 6] > 0) & field.present
        return ([field.names[u] for u in np.nonzero(bad)[0]],
                [field.names[u] for u in np.nonzero(relaxed)[0]])
    bad, relaxed = set(), set()
    for index, block, passable, enveloped in cell_blocks(field):
        bad.update(np.unique(index[_nonconvex(block) & ~enveloped & passable]).tolist())
        relaxed.update(np.unique(index[enveloped & passable]).tolist())
    return [field.names[u] for u in sorted(bad)], [field.names[u] for u in sorted(relaxed)]
