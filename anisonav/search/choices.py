"""The names of the search's options and their choices, defined once (no numba: cheap to import).

The command line, the job files, the query objects and :func:`~anisonav.search.arcs.build_arc_tables`
all take their choices from here.
"""
from __future__ import annotations

from ..model.stencils import NEIGHBOURHOODS

__all__ = ["NEIGHBOURHOODS", "SEGMENT", "ORIGIN", "EDGE_COST_RULES", "GAINS_POLICIES",
           "HEURISTICS", "SOLVERS"]

#: Arc-cost rules: the line integral along the segment (default), or the paper's tensor at the
#: arc's origin; the values are the codes the compiled kernels take.
SEGMENT, ORIGIN = 0, 1
EDGE_COST_RULES = {"segment": SEGMENT, "origin": ORIGIN}

#: Negative arc costs: kept ('exact', maps with negative loops are refused) or set to zero.
GAINS_POLICIES = ("exact", "clamp")

#: How cost-to-go fields and paths are computed: the stencil graph's exact search (default), or
#: the eikonal solver whose fields converge to the continuum (:mod:`anisonav.search.eikonal`).
SOLVERS = ("graph", "eikonal")

#: A* heuristics of point-to-point plans: coarse lower bounds (default) or the potential margin.
HEURISTICS = ("coarse", "margin")
