"""The maps and options of the goal-directed A* corpus (recorded by ``record_astar.py``).

The coarse grid (block rates, portals), the coarse bounds from the goals and from the start
(portal distances on the bucket ring and on the heap, side tables, every cell's bound, the
corridor sums, the open-edge minimum), the fast-path mask and costs, the bounds a helper
prices ahead, and the bounded A* itself: weighted A* on the heap, exact A* on the heap and on
the bucket ring, with and without the fast path and a corridor, and the whole corridor
search.  Maps: the exact searches' corpus maps the coarse heuristic takes (per-unit tables,
per-cell friction and tensors, gains exact and clamped, skewed and rotated pixels, the
samples) and random road grids.
"""
from __future__ import annotations

import numpy as np
from exact_cases import CASES as EXACT_CASES
from exact_cases import build_planner, case_inputs, passable_cells

from anisonav import Planner, compile_field, parse_legend
from anisonav.search.costs.arcs import variant

#: The exact corpus' cases that the coarse heuristic serves (a potential, no slope model).
EXACT_NAMES = ["pos-seg8", "pos-org16", "pos-seg32-rot", "gain-seg32", "gain-org48",
               "gain-seg16-clamp", "friction-seg16", "friction-org32", "terrain-seg16",
               "terrain-org32", "hillside-seg32", "zigzag-gain-org16"]

ROAD_LEGEND = """units:
  - {value: 1, name: road, anisotropy: strong, eigenvalues: [2.0, -0.5], azimuth: 30}
  - {value: 2, name: field, anisotropy: weak, eigenvalues: [16.0, 6.0], azimuth: 100}
  - {value: 3, name: scrub, anisotropy: isotropic, eigenvalue: 12.0}
  - {value: 4, name: rock, impassable: true}"""

ROAD_ISO_LEGEND = """units:
  - {value: 1, name: road, anisotropy: isotropic, eigenvalue: 1.0}
  - {value: 2, name: field, anisotropy: weak, eigenvalues: [16.0, 6.0], azimuth: 100}
  - {value: 3, name: scrub, anisotropy: isotropic, eigenvalue: 12.0}
  - {value: 4, name: rock, impassable: true}"""

# (name, legend, shape, neighbourhood, rule, gains, k, p)
ROAD_CASES = [
    ("road-iso-seg32", ROAD_ISO_LEGEND, (70, 83), 32, "segment", "exact", 16, 2),
    ("road-gain-seg16", ROAD_LEGEND, (64, 64), 16, "segment", "exact", 8, 2),
    ("road-gain-org32-clamp", ROAD_LEGEND, (57, 75), 32, "origin", "clamp", 16, 3),
    ("road-iso-org8", ROAD_ISO_LEGEND, (90, 41), 8, "origin", "exact", 8, 1),
]

CASES = [(name, "exact") for name in EXACT_NAMES] + [(c[0], "road") for c in ROAD_CASES]


def road_labels(seed, shape, spacing=9, rock=0.04):
    rng = np.random.default_rng(seed)
    blocks = rng.choice([2, 3], size=(shape[0] // 5 + 1, shape[1] // 5 + 1))
    labels = np.kron(blocks, np.ones((5, 5), np.uint8))[: shape[0], : shape[1]].astype(np.uint8)
    labels[seed % spacing::spacing, :] = 1
    labels[:, (seed * 3) % spacing::spacing] = 1
    labels[(rng.random(shape) < rock) & (labels != 1)] = 4
    return labels


def astar_inputs(index):
    name, kind = CASES[index]
    if kind == "exact":
        return case_inputs([c[0] for c in EXACT_CASES].index(name))
    shape = ROAD_CASES[index - len(EXACT_NAMES)][2]
    return {"labels": road_labels(300 + index, shape)}


def astar_planner(index, inputs):
    """``(planner, k, p)`` of case ``index`` (``k`` None: the default block)."""
    name, kind = CASES[index]
    if kind == "exact":
        planner = build_planner([c[0] for c in EXACT_CASES].index(name), inputs)
        return planner, (8 if index % 2 == 0 else None), (2 if index % 3 == 0 else None)
    _, legend, _, size, rule, gains, k, p = ROAD_CASES[index - len(EXACT_NAMES)]
    field = compile_field(inputs["labels"], parse_legend(legend))
    return Planner(field, neighbourhood=size, edge_cost=rule, gains=gains, refine=False), k, p


def run_astar_case(index, inputs):
    """Every kernel of the goal-directed A* on case ``index``, through the search modules'
    interface: ``{result name: array}``."""
    from anisonav.search.astar.bounded import bucket_queue, fast_arcs, run_bounded, uniform_cells
    from anisonav.search.astar.coarse import (
        band_minimum,
        build_grid,
        coarse_bound,
        portal_distances,
    )
    from anisonav.search.astar.corridor import bounded_search
    from anisonav.search.astar.prefetch import block_order, fill_bounds

    planner, k, p = astar_planner(index, inputs)
    field, tables, arrays = planner.field, planner.tables, planner.arrays
    rows, cols = field.shape
    out = {}
    start, *goals = passable_cells(planner, 4, 900 + index)
    grid = build_grid(field, tables, planner.potential, k=k, p=p)
    out["grid/rho"] = grid.rho
    out["grid/points"] = grid.points
    out["grid/kp"] = np.array([grid.k, grid.p])
    back = coarse_bound(grid, goals)
    forward = coarse_bound(grid, [start])
    for label, bound in (("back", back), ("forward", forward)):
        out[f"{label}/phi"] = bound.phi
        out[f"{label}/geom"] = bound.geom
        out[f"{label}/pos"] = bound.pos
        out[f"{label}/val"] = bound.val
        out[f"{label}/field"] = bound.field()
        out[f"{label}/band"] = np.array([band_minimum(bound, 2, (True, False, True, True)),
                                         band_minimum(bound, 1, (False, True, False, False))])
    src = np.asarray(goals, dtype=np.int64).reshape(-1, 2)
    out["back/phi_heap"] = portal_distances(grid.rho, grid.points, grid.metric, grid.delta,
                                            grid.k, grid.along, rows, cols, src[:, 0].copy(),
                                            src[:, 1].copy(), False)
    out["through"] = forward.through(back)
    allowed = np.isfinite(grid.rho)
    blocks, keys = block_order(forward, back, allowed)
    out["order/blocks"], out["order/keys"] = blocks, keys
    dh = np.zeros((rows * cols, 2))
    picked = blocks[::2].copy()
    out["fill/priced"] = np.array([fill_bounds(*back.args(), rows, cols, picked, 0,
                                               picked.size, dh)])
    out["fill/dh"] = dh[:, 1].copy()
    radius = int(np.abs(tables.offsets).max())
    out["uniform/bits"] = uniform_cells(field.unit_index, field.passable, radius)
    fast = fast_arcs(field, tables, arrays, planner.graph.reduction)
    out["fast/bits"], out["fast/costs"] = fast
    key = variant(field, tables)
    start_node = start[0] * cols + start[1]
    goal_nodes = np.array([g[0] * cols + g[1] for g in goals], dtype=np.int64)
    queue = bucket_queue(planner.graph.lower, planner.graph.greatest_arc)
    out["queue"] = np.array(queue if queue is not None else (0.0, 0.0, 0.0))
    cut = allowed.copy()
    if cut.size > 4:
        cut[cut.shape[0] // 2, :] = False
        cut[start[0] // grid.k, start[1] // grid.k] = True
        for g in goals:
            cut[g[0] // grid.k, g[1] // grid.k] = True
    runs = {"heap": dict(), "weighted": dict(weight=2.0), "heap-fast": dict(fast=fast),
            "buckets": dict(queue=queue), "buckets-fast": dict(queue=queue, fast=fast)}
    for label, options in runs.items():
        if "queue" in options and queue is None:
            continue
        for where, mask in (("open", allowed), ("cut", cut)):
            dist, parent, settled = run_bounded(key, arrays, planner.graph.reduction, planner.graph.lower,
                                                start_node, goal_nodes, back, mask, **options)
            out[f"run/{label}/{where}/dist"] = dist.copy()
            out[f"run/{label}/{where}/parent"] = parent.copy()
            out[f"run/{label}/{where}/settled"] = np.array([settled])
    for corridor in (False, True):
        dist, parent, stats = bounded_search(
            field, tables, arrays, planner.potential, planner.graph.reduction, planner.graph.lower, key,
            start, goals, corridor=corridor, k=k, greatest=planner.graph.greatest_arc)
        label = f"search/{'corridor' if corridor else 'open'}"
        out[f"{label}/dist"] = dist.copy()
        out[f"{label}/parent"] = parent.copy()
        out[f"{label}/stats"] = np.array([stats.settled, stats.upper_settled, stats.corridor,
                                          stats.block, stats.upper_bound])
    return out
