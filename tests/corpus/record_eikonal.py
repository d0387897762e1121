"""Record the eikonal solver's answers on small maps: the corpus the compiled engine must reproduce.

Run from the repository root (``.venv/bin/python tests/corpus/record_eikonal.py``); it writes
``tests/corpus/eikonal.npz`` next to itself.  Every case is built from a description (a sample
map's name, or a random map's seed and options) by :func:`cases`, which the test
(``tests/test_engine_eikonal.py``) imports to rebuild the same inputs, then computes the same
outputs through the public functions of ``anisonav.search.eikonal.march*`` with :func:`outputs`.
``--only NAME ...`` records again only the cases named, with the engine of today, keeping every
other entry; ``rerecorded`` lists such cases (where fixing the kernels changed their results).

Each case exercises one of the kernels' variants: per-unit weak units (closed form), strong and
mixed units (iterative solve, tabulated minimisers; mixed units on the terrain maps), relaxed strong units (``F**``), a
non-causal stencil (reopened cells), the bucket queue and the heap, impassable cells, goals
(the early stop), geographic rasters (a Jacobian per row), per-cell terrain fields (16/32
polygons per cell), a linear potential and a descent gain.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
CORPUS = HERE / "eikonal.npz"

#: Sample maps (cropped to keep the corpus small) and a start, goals in (row, col).
SAMPLES = {
    "hillside": ((96, 40), [(4, 62), (36, 92)]),
    "countryside": ((10, 10), [(60, 70), (5, 90)]),
    "zigzag": ((5, 5), [(70, 70)]),
    "hillside-gain": ((96, 40), [(4, 62)]),
    "jacksboro": ((30, 20), [(90, 110), (10, 100)]),
}
CROP = 100
#: Tables of minimisers larger than this (geographic rasters: one per row class) are not kept.
GUESS_KEPT = 200_000

WEAK = "anisotropy: weak, eigenvalues: [1, 9], azimuth: 60"
STRONG = "anisotropy: strong, eigenvalues: [4, 1], azimuth: 30"
GAIN = "anisotropy: strong, eigenvalues: [2, -1], azimuth: 100"   # relaxed to F**
STRONG2 = "anisotropy: strong, eigenvalues: [3, 2], azimuth: 250"
NONCAUSAL = "anisotropy: weak, eigenvalues: [1, 100], azimuth: 10"
ISO = "anisotropy: isotropic, eigenvalue: 2"

#: Random per-unit maps: (name, unit specs, size, seed, wall fraction, solver options, geographic).
RANDOM = [
    ("weak_iso_walls", [WEAK, ISO], 40, 1, 0.05, {}, False),
    ("strong_two", [STRONG, STRONG2, ISO], 36, 2, 0.03, {}, False),
    ("relaxed_gain", [GAIN, ISO], 32, 3, 0.0, {}, False),
    ("noncausal_reopen", [NONCAUSAL], 31, 4, 0.0, {}, False),
    ("noncausal_strong", [NONCAUSAL, STRONG], 30, 5, 0.04, {}, False),
    ("stencil16", [WEAK, STRONG], 34, 6, 0.02, {"stencil_size": 16}, False),
    ("stencil32_radius3", [WEAK, STRONG, STRONG2], 34, 7, 0.02,
     {"stencil_size": 32, "source_radius": 3.0}, False),
    ("geographic", [WEAK, STRONG, ISO], 36, 8, 0.03, {}, True),
]

#: Random terrain (per-cell) maps: (name, size, seed, relief, smooth, solver options).
TERRAIN = [
    ("terrain_hybrid", 40, 1, 2.0, 5.0, {}),
    ("terrain_rough", 30, 3, 0.7, 2.0, {}),
    ("terrain_16", 32, 5, 0.4, 3.0, {"stencil_size": 16}),
    ("terrain_32", 32, 6, 1.0, 3.0, {"stencil_size": 32}),
]

TERRAIN_LEGEND = """
rasters: {contour: contour.tif}
terrain: {dem: dem.tif, gain_per_metre_of_descent: 0.05}
units:
  - {value: 1, name: open, anisotropy: strong, eigenvalues: {function: tobler}, azimuth: uphill}
  - value: 2
    name: wooded
    anisotropy: mixed
    weak: {costs: [0.3, 1.0], azimuth: {raster: contour}}
    strong: {eigenvalues: {function: tobler}, azimuth: uphill}
  - value: 3
    name: steep
    anisotropy: strong
    costs: {slope_table: [[20, [3.6, 2.5]], [25, [5.5, 3.8]], [30, [7.5, 5.3]]]}
    azimuth: uphill
    max_slope: 30
"""


def _sample_field(name):
    from anisonav.app.inputs import compile_raster, load_inputs

    folder = ROOT / "sample_maps" / name
    cwd = os.getcwd()
    os.chdir(folder)  # the legend names its rasters relative to its folder
    try:
        legend, raster = load_inputs(str(folder / f"{name}.tif"), str(folder / "legend.yaml"))
        field = compile_raster(raster, legend)
    finally:
        os.chdir(cwd)
    return field


def _crop(field, size):
    """The field's top-left ``size``² corner (a smaller map of the same kinds of cells)."""
    import dataclasses

    rows, cols = min(size, field.shape[0]), min(size, field.shape[1])
    changes = {"unit_index": np.ascontiguousarray(field.unit_index[:rows, :cols]),
               "row_class": np.ascontiguousarray(field.row_class[:rows])}
    if field.coefficients is not None:
        changes["coefficients"] = np.ascontiguousarray(field.coefficients[:rows, :cols])
    if getattr(field, "heights", None) is not None:
        changes["heights"] = np.ascontiguousarray(field.heights[:rows, :cols])
    present = np.zeros_like(field.present)
    present[np.unique(changes["unit_index"])] = True
    changes["present"] = present
    return dataclasses.replace(field, **changes)


def _random_field(specs, size, seed, walls, geographic):
    from affine import Affine
    from rasterio.crs import CRS

    from anisonav import compile_field, parse_legend

    rng = np.random.default_rng(seed)
    units = [f"{{value: {i + 1}, name: u{i}, {s}}}" for i, s in enumerate(specs)]
    units.append(f"{{value: {len(specs) + 1}, name: wall, impassable: true}}")
    legend = parse_legend("units: [" + ", ".join(units) + "]")
    # blocks of a few cells, so that interior (one-unit) cells and boundaries both occur
    coarse = rng.integers(1, len(specs) + 1, size=(size // 6 + 2, size // 6 + 2))
    labels = np.kron(coarse, np.ones((6, 6), np.int64))[:size, :size].astype(np.uint8)
    labels[rng.random((size, size)) < walls] = len(specs) + 1
    labels[size // 2 - 2:size // 2 + 3, size // 2 - 2:size // 2 + 3] = 1   # a clear start
    kwargs = {}
    if geographic:
        kwargs = {"transform": Affine(0.01, 0, 10.0, 0, -0.01, 60.0), "crs": CRS.from_epsg(4326)}
    return compile_field(labels, legend, **kwargs)


def _terrain_field(size, seed, relief, smooth):
    from scipy.ndimage import gaussian_filter

    from anisonav import parse_legend
    from anisonav.terrain import compile_terrain_field, slope_aspect

    rng = np.random.default_rng(seed)
    dem = gaussian_filter(rng.normal(size=(size, size)), smooth)
    dem *= relief / dem.std()
    slope, uphill = slope_aspect(dem, None, None)
    labels = np.full(dem.shape, 2, np.uint8)
    labels[slope < 6.0] = 1
    labels[slope >= 20.0] = 3
    return compile_terrain_field(labels, parse_legend(TERRAIN_LEGEND.lstrip()), dem=dem,
                                 rasters={"contour": (uphill + 90.0) % 360.0})


def case_names():
    """The names :func:`cases` gives its cases, without building them."""
    return ([f"sample_{name}" for name in SAMPLES] + [case[0] for case in RANDOM]
            + [case[0] for case in TERRAIN])


def cases():
    """``[(name, field, solver options, start, goals)]``, the same on every call."""
    out = []
    for name, (start, goals) in SAMPLES.items():
        field = _crop(_sample_field(name), CROP)
        out.append((f"sample_{name}", field, {}, start, goals))
    for name, specs, size, seed, walls, options, geographic in RANDOM:
        field = _random_field(specs, size, seed, walls, geographic)
        c = size // 2
        out.append((name, field, options, (c, c), [(1, 2), (size - 2, size - 3), (3, size - 1)]))
    for name, size, seed, relief, smooth, options in TERRAIN:
        field = _terrain_field(size, seed, relief, smooth)
        c = size // 2
        out.append((name, field, options, (c, c), [(1, 1), (size - 2, size - 4)]))
    return out


def outputs(field, options, start, goals):
    """Everything the group's public functions compute on one case, by name."""
    from anisonav.search.eikonal import march as ek
    from anisonav.search.eikonal.paths import segment_passable
    from anisonav.search.eikonal.solver import EikonalSolver

    res = {}
    solver = EikonalSolver(field, **options)
    res["usable"] = np.array(solver.usable)
    if not solver.usable:
        return res
    res["stencil_size"] = np.array(solver.stencil_size)
    res["reopen"] = np.array(solver.reopen)
    res["causality"] = np.array(solver.causality)
    res["width"] = np.array(solver.width)
    res["ring"] = np.array(solver.ring)
    res["half_cells"] = np.array(solver.half_cells)
    res["interior"] = solver._interior
    if solver._guess.size <= GUESS_KEPT:
        res["guess"] = solver._guess
    dist, edge, tpar, popped, reopened = solver.solve(start)
    res.update(dist=dist, edge=edge, tpar=tpar, popped=np.array(popped),
               reopened=np.array(reopened))
    res["directions"] = solver.directions(edge, tpar, start)
    gdist, _, _, gpopped, _ = solver.solve(start, goals)
    res.update(goal_dist=gdist, goal_popped=np.array(gpopped))
    if solver.uses_buckets:  # the same field on the heap
        hdist, hedge, htpar, hpopped, _ = ek.solve(
            field, solver.tables, start, potential=solver.potential, reopen=False,
            radius=solver.source_radius, interior=solver._interior, vertex=solver._vertex,
            weak=solver._weak, guess=solver._guess)
        res.update(heap_dist=hdist, heap_edge=hedge, heap_tpar=htpar,
                   heap_popped=np.array(hpopped))
    for i, goal in enumerate(goals):
        for nearest in (False, True):
            points = solver.trace(dist, edge, tpar, start, goal, nearest=nearest)
            key = f"trace{i}_{int(nearest)}"
            res[key] = np.zeros((0, 2)) if points is None else points
            if points is not None and not nearest:
                path = solver.path(points, start, goal)
                res[f"path{i}_cost"] = np.array(path.cost)
                res[f"path{i}_length"] = np.array(path.length)
    # straight segments and the raw kernels' small entry points
    cell_co = field.coefficients if field.coefficients is not None else np.zeros((1, 1, 6))
    rows, cols = field.shape
    r0, c0 = start
    straight = []
    passes = []
    for r1, c1 in [(0, 0), (rows - 1, cols - 1), (r0 + 3, c0 - 7), (r0 - 5, c0 + 2)]:
        r1, c1 = min(max(r1, 0), rows - 1), min(max(c1, 0), cols - 1)
        straight.append(ek.straight_cost(
            field.unit_index, field.passable, solver.tables.unit_coefficients, cell_co,
            field.coefficients is not None, field.jacobians[field.row_class[r0]],
            np.asarray(solver.potential, float), r0, c0, r1, c1))
        passes.append(segment_passable(field.unit_index, field.passable, float(r0) + 0.3,
                                       float(c0) - 0.2, float(r1), float(c1)))
    res["straight"] = np.array(straight)
    res["segment_passable"] = np.array(passes)
    co = solver.tables.unit_coefficients
    units = [u for u in range(len(co))]
    res["unit_cost"] = np.array([ek.unit_cost(co, u, dx, dy) for u in units
                                 for dx, dy in ((1.0, 0.0), (-0.3, 2.0), (0.7, -0.7))])
    if field.coefficients is None:
        res["interior_cells"] = ek.interior_cells(field.unit_index, field.passable, 3)
    res["clear_cells"] = ek.clear_cells(field.unit_index, field.passable, 3)
    return res


def record():
    arrays = {}
    for name, field, options, start, goals in cases():
        for key, value in outputs(field, options, start, goals).items():
            arrays[f"{name}/{key}"] = np.asarray(value)
        print(name, "recorded", file=sys.stderr)
    np.savez_compressed(CORPUS, **arrays)
    print(f"{CORPUS}: {CORPUS.stat().st_size / 1e6:.2f} MB, {len(arrays)} arrays", file=sys.stderr)


def record_again(names):
    """The stored corpus with the cases ``names`` recorded again, listed under ``rerecorded``."""
    with np.load(CORPUS) as stored:
        arrays = {key: stored[key] for key in stored.files}
    again = set(arrays.pop("rerecorded", np.array([], dtype=str)).tolist())
    for name, field, options, start, goals in cases():
        if name not in names:
            continue
        for key in [key for key in arrays if key.startswith(f"{name}/")]:
            del arrays[key]
        for key, value in outputs(field, options, start, goals).items():
            arrays[f"{name}/{key}"] = np.asarray(value)
        again.add(name)
        print(name, "recorded again", file=sys.stderr)
    arrays["rerecorded"] = np.array(sorted(again))
    np.savez_compressed(CORPUS, **arrays)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--only"]:
        record_again(set(sys.argv[2:]))
    else:
        record()
