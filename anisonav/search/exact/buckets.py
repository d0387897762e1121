"""Dinitz's bucket queue: exact Dijkstra without a heap when every arc costs at least Δ > 0.

Buckets of width ``Δ ≤ min arc cost`` partition the tentative distances.  A cell in the lowest
non-empty bucket is final, because any arc out of its bucket-mates adds at least Δ and so
lands in a later bucket (Dinitz 1978; Dial's algorithm for real weights).  Cells of one bucket
can therefore be settled in any fixed order: here first in, first out.  Inserting, moving and
removing a cell are O(1) on doubly linked lists, against O(log n) sifts in a binary heap.

The buckets live on a ring of ``B > max arc / Δ + 1`` slots, enough to hold every queued cell
at once.  Search state per cell: ``dist`` 8 bytes, ``parent`` 1, the links 8 and a state byte.
"""
from __future__ import annotations

import numpy as np

from ... import _engine
from .dijkstra import NO_FAST_ARCS

#: Largest ring of buckets worth using (max arc / Δ); beyond it the binary heap serves better.
MAX_RING = 1 << 16

#: Share of the A* heuristic used with buckets: a full one could leave arcs that do not raise
#: the key at all (Δ = 0); this share keeps Δ ≥ (1 − share) × the least reduced arc cost.
HEURISTIC_SHARE = 0.9


def bucket_search(arrays, variant, potential, lower, width, ring, starts, seeds, goals, hscale,
                  jac, dist, parent, limit=np.inf, fast=NO_FAST_ARCS) -> int:
    """Dijkstra / A* of a variant on Dinitz's bucket queue of ``ring`` buckets of ``width``:
    reduced distances into ``dist``, arriving offsets into ``parent``; the settled cells
    (``fast``: as for :func:`anisonav.search.exact.dijkstra.dijkstra`)."""
    return _engine.exact_buckets(arrays, variant, potential, lower, float(width), int(ring),
                                 starts, seeds, goals, float(hscale), jac, dist, parent,
                                 float(limit), *fast)
