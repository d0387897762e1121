"""The one compiled walk of a straight segment through the cells of a raster.

Every use of the ``segment`` arc-cost rule walks segments through the engine's traversal
(``engine/model/traversal.hpp``): the stencil's tabulated arcs
(:func:`anisonav.model.stencils.segment_cells`) and the arbitrary segments of a refined path
(:mod:`anisonav.search.refine.segments`, :mod:`anisonav.search.refine.any_angle`).  :func:`segment_pieces` is its
Python face.
"""
from __future__ import annotations

from .. import _engine

__all__ = ["segment_pieces"]


def segment_pieces(x0, y0, x1, y1, cols, rows, fracs, edges) -> int:
    """Cells crossed by the segment (x0, y0) → (x1, y1), in order, with their length fractions.

    Fills ``cols``, ``rows``, ``fracs`` and ``edges`` (1: the piece runs along the vertical cell
    edge on the cell's west side, 2: along the horizontal edge on its north side, 0: inside)
    and returns how many pieces there are.  Consecutive pieces in one cell are merged.
    The buffers (int64, int64, float64, int64) need ``|Δx| + |Δy| + 3`` entries.
    """
    return _engine.model_segment_pieces(x0, y0, x1, y1, cols, rows, fracs, edges)
