"""The maps and options of the exact searches' corpus (recorded by ``record_exact.py``).

Every arc-cost variant the searches take (segment / origin rule; per-unit tables, per-cell
tensors and per-cell friction; no slope model, r.walk, Tobler, the vertical-factor table),
every queue (binary heap, bucket ring, label-correcting FIFO), gains exact and clamped,
negative loops, several starts and cost caps.  Labels and DEMs are generated here from fixed
seeds and stored in the corpus with the results, so the check reads the very same inputs.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from affine import Affine

from anisonav import Planner, compile_field, parse_legend
from anisonav.terrain.compile import compile_terrain_field

SAMPLES = Path(__file__).resolve().parents[2] / "sample_maps"

TRANSFORMS = {
    "square": Affine(10, 0, 500000, 0, -10, 4000000),
    "non-square": Affine(2, 0, 0, 0, -3, 0),
    "rotated": Affine(2 * math.cos(0.3), -2 * math.sin(0.3), 0, -2 * math.sin(0.3),
                      -2 * math.cos(0.3), 0),
}

LEGENDS = {
    "positive": """units:
  - {value: 1, name: meadow, anisotropy: strong, eigenvalues: [9.0, 2.0], azimuth: 30}
  - {value: 2, name: field, anisotropy: weak, eigenvalues: [4.0, 1.0], azimuth: 100}
  - {value: 3, name: grass, anisotropy: isotropic, eigenvalue: 2.5}
  - {value: 4, name: rock, impassable: true}""",
    "one-gain": """units:
  - {value: 1, name: road, anisotropy: strong, eigenvalues: [20.0, -6.0], azimuth: 45}
  - {value: 2, name: field, anisotropy: weak, eigenvalues: [4.0, 1.0], azimuth: 100}
  - {value: 3, name: grass, anisotropy: isotropic, eigenvalue: 2.5}
  - {value: 4, name: rock, impassable: true}""",
    "gains": """units:
  - {value: 1, name: down, anisotropy: strong, eigenvalues: [20.0, -12.0], azimuth: 0}
  - {value: 2, name: up, anisotropy: strong, eigenvalues: [20.0, -12.0], azimuth: 180}
  - {value: 3, name: grass, anisotropy: isotropic, eigenvalue: 2.5}
  - {value: 4, name: rock, impassable: true}""",
}

FRICTION_UNITS = "\n".join(
    f" - {{value: {v}, name: f{v}, anisotropy: isotropic, cost: {c}}}"
    for v, c in {1: 0.5, 2: 1.25, 3: 3.0}.items()) + "\n - {value: 4, name: rock, impassable: true}"

SLOPE_MODELS = {
    "r.walk": "{model: r.walk, walk_coeff: [0.72, 6.0, 1.9998, -1.9998], slope_factor: -0.2125,"
              " lambda: 1.0}",
    "r.walk-lc": "{model: r.walk, walk_coeff: [1.0, 2.0, 0.5, 6.0], slope_factor: -0.1,"
                 " lambda: 0.4}",
    "tobler": "{model: tobler, lambda: 0.5}",
    "vertical_factor": "{model: vertical_factor, table: [[-70, 3.0], [-30, 1.2], [0, 1.0],"
                       " [30, 2.0], [70, 5.0]], surface_distance: true}",
}

# Two hill sides whose gains point opposite ways, walled apart: no potential serves both, so
# the label-correcting search runs, and finds no loop.
WALLED_LEGEND = """units:
  - {value: 1, name: north, anisotropy: strong, eigenvalues: [10.0, -6.0], azimuth: 0}
  - {value: 2, name: south, anisotropy: strong, eigenvalues: [10.0, -6.0], azimuth: 180}
  - {value: 4, name: rock, impassable: true}"""

# Per-cell friction, no slope model: the searches read one cost per cell.
FRICTION_LEGEND = """rasters: {friction: friction.tif}
units:
  - {value: 1, name: land, anisotropy: isotropic, cost: {raster: friction}}
  - {value: 2, name: land2, anisotropy: isotropic, cost: {raster: friction}}
  - {value: 3, name: land3, anisotropy: isotropic, cost: {raster: friction}}
  - {value: 4, name: rock, impassable: true}"""

TERRAIN_LEGEND = """terrain: {dem: dem.tif}
units:
  - {value: 1, name: open, anisotropy: strong, eigenvalues: {function: tobler}, azimuth: uphill}
  - {value: 2, name: wood, anisotropy: mixed, weak: {costs: [0.3, 1.0], azimuth: 60},
     strong: {eigenvalues: {function: tobler}, azimuth: uphill}}
  - {value: 3, name: grass, anisotropy: isotropic, cost: 1.5}
  - {value: 4, name: rock, impassable: true}"""


def labels_for(seed, rows, cols, p=(0.35, 0.3, 0.25, 0.1)):
    rng = np.random.default_rng(seed)
    return rng.choice([1, 2, 3, 4], size=(rows, cols), p=list(p)).astype(np.uint8)


def dem_for(seed, rows, cols, relief=3.0):
    rng = np.random.default_rng(seed + 7)
    return (rng.normal(0.0, relief, size=(rows, cols)).cumsum(axis=1)
            + rng.normal(0.0, relief, size=(rows, 1)))


# (name, map kind, legend key, transform, neighbourhood, rule, gains)
CASES = [
    ("pos-seg8", "labels", "positive", "square", 8, "segment", "exact"),
    ("pos-org16", "labels", "positive", "non-square", 16, "origin", "exact"),
    ("pos-seg32-rot", "labels", "positive", "rotated", 32, "segment", "exact"),
    ("gain-seg32", "labels", "one-gain", "square", 32, "segment", "exact"),
    ("gain-org48", "labels", "one-gain", "non-square", 48, "origin", "exact"),
    ("gain-seg16-clamp", "labels", "one-gain", "square", 16, "segment", "clamp"),
    ("loops-seg16", "labels", "gains", "square", 16, "segment", "exact"),
    ("loops-org8", "labels", "gains", "square", 8, "origin", "exact"),
    ("loops-seg32-clamp", "labels", "gains", "rotated", 32, "segment", "clamp"),
    ("walled-seg16", "walled", None, "square", 16, "segment", "exact"),
    ("walled-org8", "walled", None, "non-square", 8, "origin", "exact"),
    ("friction-seg16", "friction", None, "square", 16, "segment", "exact"),
    ("friction-org32", "friction", None, "rotated", 32, "origin", "exact"),
    ("terrain-seg16", "terrain", None, "square", 16, "segment", "exact"),
    ("terrain-org32", "terrain", None, "square", 32, "origin", "exact"),
    ("rwalk-seg16", "slope", "r.walk", "square", 16, "segment", "exact"),
    ("rwalk-org8", "slope", "r.walk", "square", 8, "origin", "exact"),
    ("rwalk-lc-seg8", "slope", "r.walk-lc", "square", 8, "segment", "exact"),
    ("tobler-seg32", "slope", "tobler", "square", 32, "segment", "exact"),
    ("tobler-org16", "slope", "tobler", "square", 16, "origin", "clamp"),
    ("vf-seg16", "slope", "vertical_factor", "square", 16, "segment", "exact"),
    ("vf-org8", "slope", "vertical_factor", "square", 8, "origin", "exact"),
    ("hillside-seg32", "sample", "hillside", None, 32, "segment", "exact"),
    ("zigzag-gain-org16", "sample", "zigzag-gain", None, 16, "origin", "exact"),
]

ROWS, COLS = 23, 27


def case_inputs(index):
    """The stored inputs of case ``index``: ``{"labels": …, "dem": …}`` (dem absent if unused)."""
    name, kind, key, _, _, _, _ = CASES[index]
    if kind == "sample":
        import rasterio

        with rasterio.open(SAMPLES / key / f"{key}.tif") as src:
            return {"labels": src.read(1)}
    labels = labels_for(100 + index, ROWS, COLS)
    if kind == "walled":
        labels[:, :] = 1
        labels[:, COLS // 2:] = 2
        labels[:, COLS // 2 - 1:COLS // 2 + 2] = 4
        return {"labels": labels}
    if kind == "labels":
        return {"labels": labels}
    if kind == "friction":
        rng = np.random.default_rng(200 + index)
        return {"labels": labels, "friction": rng.uniform(0.2, 5.0, size=(ROWS, COLS))}
    return {"labels": labels, "dem": dem_for(100 + index, ROWS, COLS)}


def build_planner(index, inputs):
    """The planner of case ``index`` on its stored inputs (refinement off: graph results)."""
    name, kind, key, tname, size, rule, gains = CASES[index]
    labels = inputs["labels"]
    if kind == "sample":
        import rasterio

        from anisonav.model.legend import load_legend

        with rasterio.open(SAMPLES / key / f"{key}.tif") as src:
            transform = src.transform
        field = compile_field(labels, load_legend(SAMPLES / key / "legend.yaml"),
                              transform=transform)
    elif kind in ("labels", "walled"):
        legend = LEGENDS[key] if kind == "labels" else WALLED_LEGEND
        field = compile_field(labels, parse_legend(legend), transform=TRANSFORMS[tname])
    elif kind == "friction":
        field = compile_terrain_field(labels, parse_legend(FRICTION_LEGEND),
                                      rasters={"friction": inputs["friction"]},
                                      transform=TRANSFORMS[tname])
    elif kind == "terrain":
        field = compile_terrain_field(labels, parse_legend(TERRAIN_LEGEND), dem=inputs["dem"],
                                      transform=TRANSFORMS[tname])
    else:
        legend = parse_legend(f"terrain: {{dem: dem.tif}}\nslope_model: {SLOPE_MODELS[key]}\n"
                              f"units:\n{FRICTION_UNITS}")
        field = compile_terrain_field(labels, legend, dem=inputs["dem"],
                                      transform=TRANSFORMS[tname])
    return Planner(field, neighbourhood=size, edge_cost=rule, gains=gains, refine=False)


def passable_cells(planner, count, seed):
    """``count`` distinct passable cells, drawn with a fixed seed."""
    field = planner.field
    cells = np.argwhere(field.passable[field.unit_index])
    rng = np.random.default_rng(seed)
    picked = rng.choice(len(cells), size=min(count, len(cells)), replace=False)
    return [tuple(int(v) for v in cells[i]) for i in picked]


def run_case(index, inputs):
    """Every exact search of case ``index`` through the search modules' interface:
    ``{result name: array}``."""
    from anisonav.search.exact.accounting import account, trace
    from anisonav.search.exact.allocation import allocate
    from anisonav.search.exact.bellman import NO_LOOP, label_correcting, simple_path_slack
    from anisonav.search.exact.buckets import bucket_search
    from anisonav.search.exact.dijkstra import dijkstra

    planner = build_planner(index, inputs)
    field, arrays, variant = planner.field, planner.arrays, planner.variant
    rows, cols = field.shape
    n = rows * cols
    points = passable_cells(planner, 4, index)
    nodes = np.array([r * cols + c for r, c in points], dtype=np.int64)
    one, goals = nodes[:1], nodes[1:]
    seeds, _ = planner.start_seeds(points[:3])
    jac = field.jacobians[0]
    reduction, lower = planner.graph.reduction, planner.graph.lower
    # The searches' fast path where the planner takes it (cells whose arcs lie in one unit),
    # checked against a corpus recorded without it: the same bits.
    fast = planner.fast_arcs() if hasattr(planner, "fast_arcs") else None
    fast = () if fast is None else (fast,)
    out = {}

    def fresh():
        return np.full(n, np.inf), np.full(n, -1, dtype=np.int8)

    if planner.exact_dijkstra:
        runs = {"whole": (one, np.zeros(1), goals[:0], 0.0, np.inf),
                "astar": (one, np.zeros(1), goals, planner.graph.hscale, np.inf),
                "multi": (nodes[:3], seeds, goals[:0], 0.0, np.inf)}
        whole, parent = fresh()
        dijkstra(arrays, variant, reduction, lower, one, np.zeros(1), goals[:0], 0.0, jac,
                 whole, parent)
        finite = whole[np.isfinite(whole)]
        runs["capped"] = (one, np.zeros(1), goals[:0], 0.0, float(np.median(finite)))
        for run, (starts, seed, aims, hscale, limit) in runs.items():
            dist, parent = fresh()
            settled = dijkstra(arrays, variant, reduction, lower, starts, seed, aims, hscale,
                               jac, dist, parent, limit, *fast)
            out[f"heap-{run}-dist"], out[f"heap-{run}-parent"] = dist, parent
            out[f"heap-{run}-settled"] = np.array(settled)
            width, ring = planner.graph.rings[hscale > 0]
            if ring:
                dist, parent = fresh()
                share = 0.9 * hscale
                settled = bucket_search(arrays, variant, reduction, lower, width, ring, starts,
                                        seed, aims, share, jac, dist, parent, limit, *fast)
                out[f"buckets-{run}-dist"], out[f"buckets-{run}-parent"] = dist, parent
                out[f"buckets-{run}-settled"] = np.array(settled)
        out["allocation"] = allocate(out["heap-multi-parent"].reshape(rows, cols),
                                     planner.tables.offsets, points[:3])
    dist, parent = fresh()
    u, k = label_correcting(arrays, variant, reduction, one, np.zeros(1),
                            planner.arc_tolerance(), dist, parent)
    out["lc-dist"], out["lc-parent"], out["lc-loop"] = dist, parent, np.array([u, k])
    dist, parent = fresh()
    u_all, k_all = label_correcting(arrays, variant, reduction, nodes[:0], np.zeros(0),
                                    planner.arc_tolerance(), dist, parent)
    out["lc-every-loop"] = np.array([u_all, k_all])
    out["slack"] = np.array(simple_path_slack(arrays, variant, reduction,
                                              np.ones((rows, cols), dtype=bool)))
    if u == NO_LOOP:
        reach = np.flatnonzero(np.isfinite(out["lc-dist"]))
        far = int(reach[np.argmax(out["lc-dist"][reach])])
        cells = trace(out["lc-parent"].reshape(rows, cols), planner.tables.offsets,
                      points[0], (far // cols, far % cols))
        if len(cells) > 1:
            shares, gain, arcs, total, slope = account(variant, arrays, field, cells)
            out["account-shares"] = shares
            out["account-sums"] = np.array([gain, arcs, total, slope])
    return out
