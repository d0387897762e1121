"""The refinement's correctness corpus: what the segment, refinement, traversal and envelope
kernels give on small maps, recorded once with the kernels of the branch's start (numba).

Run from the repository's root: ``python tests/corpus/record_refine.py`` writes
``tests/corpus/refine.npz``; ``tests/test_engine_refine.py`` recomputes every entry with the
C++ engine.  ``--only PREFIX ...`` records again only the cases whose names start so, with the
engine of today, keeping every other entry; the description lists such cases under
``rerecorded`` (where a deliberate change of the kernels changed their results).  The maps are rebuilt from their description (:func:`cases`), the inputs the kernels
were given (polylines, segments, points) are stored beside the outputs.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import affine
import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(__file__).with_name("refine.npz")
sys.path.insert(0, str(ROOT / "tests"))

#: Four units, one non-convex (switchbacks), one weak, and a wall (as tests/test_refine.py).
RANDOM = """
units:
  - {value: 1, name: a, anisotropy: isotropic, eigenvalue: 1}
  - {value: 2, name: b, anisotropy: weak, eigenvalues: [1, 9], azimuth: 30}
  - {value: 3, name: c, anisotropy: strong, eigenvalues: [5, -1], azimuth: 60}
  - {value: 4, name: wall, impassable: true}
"""
SAMPLES = ["hillside", "hillside-gain", "zigzag", "zigzag-gain", "countryside", "jacksboro"]
#: Envelopes of strong units in their own frame: (c, r).
STRONG = [(24.5, 25.5), (1.0, 4.0), (2.0, 3.0), (0.5, 0.4), (-1.0, 3.0), (3.0, -5.0)]
SEGMENTS = 150


def cases() -> list[dict]:
    """Every map of the corpus, as a description :func:`build` turns into (field, planner)."""
    # (queries meeting a negative loop under exact gains have no path: the clamped ones do)
    out = [{"name": f"sample-{s}-{relax}-{gains}", "kind": "sample", "sample": s,
            "relax": relax, "gains": gains}
           for s in SAMPLES for relax in (True, False) for gains in ("exact", "clamp")]
    out += [{"name": f"random-{seed}-{relax}-{gains}", "kind": "random", "seed": seed,
             "relax": relax, "gains": gains}
            for seed in (3, 11) for relax in (True, False) for gains in ("exact", "clamp")]
    out += [{"name": f"geographic-{relax}", "kind": "geographic", "seed": 5, "relax": relax,
             "gains": "exact"} for relax in (True, False)]
    out += [{"name": f"terrain-{gains}", "kind": "terrain", "seed": 31, "relax": True,
             "gains": gains} for gains in ("exact", "clamp")]
    return out


def _random_labels(seed: int, n: int = 40) -> np.ndarray:
    rng = np.random.default_rng(seed)
    labels = np.kron(rng.integers(1, 4, size=(8, 8)), np.ones((n // 8, n // 8), int))
    labels[rng.random((n, n)) < 0.08] = 4
    labels[0, 0] = labels[-1, -1] = 1
    return labels


def build(case: dict):
    """``(field, planner, queries)`` of a case; queries are ((row, col), (row, col)) pairs."""
    from anisonav.field import compile_field
    from anisonav.io.raster import read_labels
    from anisonav.model.legend import load_legend, parse_legend
    from anisonav.search.api import Planner

    kind = case["kind"]
    if kind == "sample":
        root = ROOT / "sample_maps" / case["sample"]
        from anisonav.terrain.load import field_of_raster

        legend = load_legend(str(root / "legend.yaml"))
        tif = [p for p in root.glob("*.tif") if p.stem == case["sample"]][0]
        field = field_of_raster(read_labels(str(tif)), legend)
        spec = yaml.safe_load((root / "queries.yaml").read_text())["queries"]
        queries = [((q["start"][1], q["start"][0]), (q["goal"][1], q["goal"][0]))
                   for q in spec[:2]]
    elif kind == "random":
        labels = _random_labels(case["seed"])
        field = compile_field(labels, parse_legend(RANDOM))
        queries = [((0, 0), (39, 39)), ((39, 0), (0, 39))]
    elif kind == "geographic":
        from rasterio.crs import CRS

        labels = _random_labels(case["seed"])
        field = compile_field(labels, parse_legend(RANDOM), crs=CRS.from_epsg(4326),
                              transform=affine.Affine(0.001, 0, 10.0, 0, -0.0015, 60.0))
        queries = [((0, 0), (39, 39)), ((39, 0), (0, 39))]
    else:
        from test_terrain import GAIN, gain_map, legend_of

        from anisonav.terrain import compile_terrain_field

        labels, dem = gain_map(case["seed"], shape=(30, 34))
        field = compile_terrain_field(labels, legend_of(GAIN), dem=dem,
                                      transform=affine.Affine(10, 0, 0, 0, -7, 0))
        queries = [((0, 0), (29, 33)), ((29, 0), (0, 33))]
    planner = Planner(field, 32, gains=case["gains"], relax=case["relax"])
    return field, planner, queries


def model_of(field, planner):
    from anisonav.search.refine.segments import model_arrays, scratch_for

    tables = planner.tables
    return (model_arrays(field, tables.relax, tables.clamp, tables.gap_ptr, tables.gaps),
            scratch_for(field.shape))


def segment_ends(field, seed: int, count: int = SEGMENTS) -> np.ndarray:
    """Random segments (x0, y0, x1, y1) inside the raster's extent: some vertical, some along
    horizontal cell edges, some between cell corners, some from cell centres."""
    rows, cols = field.shape
    rng = np.random.default_rng(seed)
    ends = np.column_stack([rng.uniform(-0.5, cols - 0.5, count),
                            rng.uniform(-0.5, rows - 0.5, count),
                            rng.uniform(-0.5, cols - 0.5, count),
                            rng.uniform(-0.5, rows - 0.5, count)])
    ends[::5, 2] = ends[::5, 0]
    ends[1::5, 3] = np.floor(ends[1::5, 1]) + 0.5
    ends[1::5, 1] = ends[1::5, 3]
    ends[2::5] = np.floor(ends[2::5]) + 0.5
    ends[3::5] = np.round(ends[3::5])
    ends[4, 2:] = ends[4, :2]
    return np.clip(ends, -0.5, [cols - 0.5, rows - 0.5, cols - 0.5, rows - 0.5])


def graph_paths(planner, queries) -> list[np.ndarray]:
    """The graph paths' cells (the refinement's input), unreachable queries (and those that meet
    a negative loop) left out."""
    out = []
    for start, goal in queries:
        try:
            out.append(planner.plan(start, [goal], refine=False).paths[0].cells)
        except Exception as exc:  # noqa: BLE001 - an unreachable corner of a random map
            assert type(exc).__name__ in ("UnreachableError", "NegativeLoopError"), exc
    return out


# -- the entries ---------------------------------------------------------------------------
def model_entries(model, scratch, field, seed: int) -> dict:
    """Per-segment costs, ground vectors and per-piece costs of random segments."""
    ends = segment_ends(field, seed)
    rng = np.random.default_rng(seed + 1)
    rows, cols = field.shape
    cells = np.column_stack([rng.integers(-1, rows + 1, len(ends)),
                             rng.integers(-1, cols + 1, len(ends)),
                             rng.integers(0, 3, len(ends))])
    return {"ends": ends, "cells": cells, **segment_entries(model, scratch, ends, cells)}


def segment_entries(model, scratch, ends, cells) -> dict:
    """The segment rule's cost and ground vector of each segment ``ends[i]``, and the piece and
    cell costs of cell ``cells[i]`` (row, col, edge) along its direction."""
    from anisonav.search.refine.segments import cell_cost, ground_vector, piece_cost, segment_cost

    cost, ground, piece, cell = [], [], [], []
    for (x0, y0, x1, y1), (r, c, e) in zip(ends, cells):
        cost.append(segment_cost(model, scratch, x0, y0, x1, y1))
        gx, gy = ground_vector(model, x0, y0, x1, y1)
        ground.append((gx, gy))
        n = np.hypot(gx, gy)
        ux, uy = (gx / n, gy / n) if n > 0 else (1.0, 0.0)
        piece.append(piece_cost(model, int(r), int(c), int(e), ux, uy))
        cell.append(cell_cost(model, int(r), int(c), ux, uy))
    return {"segment_cost": np.array(cost), "ground": np.array(ground),
            "piece": np.array(piece, float), "cell": np.array(cell, float)}


def refine_entries(model, scratch, paths, n_units: int) -> dict:
    """Refined polylines of the graph paths and the accounting of both."""
    from anisonav.search.refine.any_angle import account_polyline, polyline_cost, refine_polyline

    out = {}
    for q, cells in enumerate(paths):
        px, py = cells[:, 1].astype(float), cells[:, 0].astype(float)
        rx, ry = refine_polyline(model, scratch, px, py)
        out[f"q{q}_in"] = np.stack([px, py])
        out[f"q{q}_refined"] = np.stack([rx, ry])
        out[f"q{q}_cost"] = np.array([polyline_cost(model, scratch, px, py),
                                      polyline_cost(model, scratch, rx, ry)])
        for which, (x, y) in (("graph", (px, py)), ("refined", (rx, ry))):
            lengths, costs, segment, saved, gap, leg1, leg2, _ = account_polyline(
                model, scratch, np.ascontiguousarray(x), np.ascontiguousarray(y), n_units)
            out[f"q{q}_account_{which}_units"] = np.stack([lengths, costs])
            out[f"q{q}_account_{which}_segments"] = np.stack([segment, saved, leg1, leg2])
            out[f"q{q}_account_{which}_gap"] = gap
    return out


def relaxed_entries(field, planner, seed: int) -> dict:
    """``relaxed_unit_costs`` of random ground vectors under the field's envelopes."""
    from anisonav.model.envelope import gap_table
    from anisonav.search.refine.segments import model_arrays, relaxed_unit_costs

    if field.coefficients is not None:
        return {}
    gap_ptr, gaps, _ = gap_table(field)
    ground = np.random.default_rng(seed).normal(size=(2, 40, 2)) * 3.0
    cost = relaxed_unit_costs(model_arrays(field, True, False, gap_ptr, gaps), ground)
    return {"relaxed_ground": ground, "relaxed_cost": cost}


def traversal_entries(seed: int = 1) -> dict:
    """``segment_pieces`` of random segments (edges, corners, verticals) and the stencil's
    tabulated arcs (``segment_cells``)."""
    from anisonav.model.stencils import segment_cells, stencil
    from anisonav.model.traversal import segment_pieces

    rng = np.random.default_rng(seed)
    ends = rng.uniform(-3.0, 30.0, (400, 4))
    ends[::6, 2] = ends[::6, 0]
    ends[1::6, 3] = ends[1::6, 1]
    ends[2::6] = np.floor(ends[2::6]) + 0.5
    ends[3::6] = np.round(ends[3::6])
    ends[4::6, 1] = ends[4::6, 3] = np.floor(ends[4::6, 1]) + 0.5
    ends[5::6, 0] = ends[5::6, 2] = np.round(ends[5::6, 0]) - 0.5
    counts, pieces = [], []
    for x0, y0, x1, y1 in ends:
        size = int(abs(x1 - x0) + abs(y1 - y0)) + 3
        cols, rows = np.empty(size, np.int64), np.empty(size, np.int64)
        fracs, edges = np.empty(size), np.empty(size, np.int64)
        n = segment_pieces(x0, y0, x1, y1, cols, rows, fracs, edges)
        counts.append(n)
        pieces.append(np.column_stack([cols[:n], rows[:n], fracs[:n], edges[:n]]))
    tabulated = [np.array(segment_cells(int(dc), int(dr)), float).reshape(-1, 3)
                 for dc, dr in stencil(48)]
    return {"pieces_ends": ends, "pieces_count": np.array(counts),
            "pieces": np.concatenate(pieces), "cells_count": np.array([len(t) for t in tabulated]),
            "cells": np.concatenate(tabulated)}


def envelope_entries(seed: int = 2) -> dict:
    """Strong units' gaps (through the Graham scan) and the scan on random star-shaped points."""
    from anisonav.model.envelope import hull_vertices, strong_gaps

    rows = []
    for c, r in STRONG:
        gaps = strong_gaps(c, r)
        if gaps is None:
            rows.append([c, r, np.nan, np.nan, np.nan, np.nan, np.nan])
        for g in gaps or ():
            rows.append([c, r, g.first, g.second, g.costs[0], g.costs[1], g.saving])
        if gaps == ():
            rows.append([c, r, -1.0, -1.0, -1.0, -1.0, -1.0])
    rng = np.random.default_rng(seed)
    counts, hulls, points = [], [], []
    for n in (3, 10, 200, 2000):
        angle = np.sort(rng.uniform(0, 2 * np.pi, n))
        radius = rng.uniform(0.5, 2.0, n)
        px, py = radius * np.cos(angle), radius * np.sin(angle)
        hull = hull_vertices(px, py)
        points.append(np.stack([px, py], axis=1))
        counts.append(len(hull))
        hulls.append(hull)
    return {"gaps": np.array(rows), "hull_points": np.concatenate(points),
            "hull_count": np.array(counts), "hull": np.concatenate(hulls)}


def record() -> dict:
    entries = {}
    for k, case in enumerate(cases()):
        field, planner, queries = build(case)
        model, scratch = model_of(field, planner)
        name = case["name"]
        parts = {**model_entries(model, scratch, field, 100 + k),
                 **refine_entries(model, scratch, graph_paths(planner, queries),
                                  len(field.names)),
                 **relaxed_entries(field, planner, 200 + k)}
        entries.update({f"{name}__{key}": value for key, value in parts.items()})
    entries.update({f"traversal__{k}": v for k, v in traversal_entries().items()})
    entries.update({f"envelope__{k}": v for k, v in envelope_entries().items()})
    entries["description"] = np.array(json.dumps({"cases": cases(), "strong": STRONG,
                                                   "segments": SEGMENTS}))
    return entries


def record_again(prefixes) -> dict:
    """The stored corpus with the cases whose names start with one of ``prefixes`` recorded
    again (their refinement entries: the other kernels' do not change)."""
    with np.load(OUT) as stored:
        entries = {key: stored[key] for key in stored.files}
    description = json.loads(str(entries["description"]))
    again = set(description.get("rerecorded", []))
    for case in cases():
        if not case["name"].startswith(tuple(prefixes)):
            continue
        field, planner, queries = build(case)
        model, scratch = model_of(field, planner)
        parts = refine_entries(model, scratch, graph_paths(planner, queries), len(field.names))
        entries.update({f"{case['name']}__{key}": value for key, value in parts.items()})
        again.add(case["name"])
    description["rerecorded"] = sorted(again)
    entries["description"] = np.array(json.dumps(description))
    return entries


if __name__ == "__main__":
    if sys.argv[1:2] == ["--only"]:
        np.savez_compressed(OUT, **record_again(sys.argv[2:]))
    else:
        np.savez_compressed(OUT, **record())
    print(f"{OUT}: {OUT.stat().st_size} bytes")
