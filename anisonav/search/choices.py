"""The names of the search's options and their choices, defined once (cheap to import).

The command line, the job files, the query objects and :func:`~anisonav.search.costs.arcs.build_arc_tables`
all take their choices from here.
"""
from __future__ import annotations

from ..model.stencils import NEIGHBOURHOODS

__all__ = ["NEIGHBOURHOODS", "SEGMENT", "ORIGIN", "EDGE_COST_RULES", "GAINS_POLICIES",
           "HEURISTICS", "AUTO_COARSE_CELLS", "resolve_heuristic", "SOLVERS",
           "EIKONAL_ORDERS"]

#: Arc-cost rules: the line integral along the segment (default), or the paper's tensor at the
#: arc's origin; the values are the codes the compiled kernels take.
SEGMENT, ORIGIN = 0, 1
EDGE_COST_RULES = {"segment": SEGMENT, "origin": ORIGIN}

#: Negative arc costs: kept ('exact', maps with negative loops are refused) or set to zero.
GAINS_POLICIES = ("exact", "clamp")

#: How cost-to-go fields and paths are computed: the stencil graph's exact search (default), or
#: the eikonal solver whose fields converge to the continuum (:mod:`anisonav.search.eikonal.march`).
SOLVERS = ("graph", "eikonal")

#: Orders of the eikonal solver's scheme: 2 (default) interpolates along the stencil polygon's
#: edges quadratically and factors out the start's cone; 1 is the linear interpolation.
EIKONAL_ORDERS = (1, 2)

#: A* heuristics of point-to-point plans: coarse lower bounds or the potential margin; 'auto'
#: (default) takes the coarse bounds on maps of at least :data:`AUTO_COARSE_CELLS` cells.
HEURISTICS = ("auto", "coarse", "margin")

#: From this many cells on, 'auto' takes the coarse bounds.  Corner to corner on the bench's
#: maps they took 1.2–2.0 times the margin A*'s time at 300²–1,000² cells (their coarse stage
#: does not pay there), 0.55 at 1,500², 0.21–0.23 at 2,000², and 0.9–1.0 (parcels and one
#: road) to 0.14 (a road grid) from 3,000² to 10,000².
AUTO_COARSE_CELLS = 2_000_000

#: Where 'auto' has taken the coarse bounds, the fine search runs with them only when their
#: bound at the start is at least this many times the margin heuristic's (the least reduced
#: cost per metre times the distance); below it they prune few more cells than the margin
#: (smooth maps without cheap corridors) and, dearer to evaluate per cell, the search takes
#: longer: the margin A* runs instead.
COARSE_GAIN = 1.5


def resolve_heuristic(heuristic: str, cells: int) -> str:
    """'coarse' or 'margin': the heuristic ``'auto'`` stands for on a map of ``cells`` cells.

    Examples
    --------
    >>> resolve_heuristic("auto", 1000 * 1000), resolve_heuristic("auto", 4000 * 4000)
    ('margin', 'coarse')
    >>> resolve_heuristic("margin", 4000 * 4000)
    'margin'
    """
    if heuristic != "auto":
        return heuristic
    return "coarse" if cells >= AUTO_COARSE_CELLS else "margin"
