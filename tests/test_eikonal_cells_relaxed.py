"""The eikonal solver on per-cell (terrain) fields whose strong cells have a negative eigenvalue:
each such cell costs its convex envelope F** (the engine's table of strong envelopes), so the
solver runs where it used to hand the field to the graph.  Oracles: a brute force over pairs of
legs (:func:`test_mixed_envelope.oracle_envelope`) and the same unit given once for the whole
map, which takes the hull of :mod:`anisonav.model.envelope`."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from affine import Affine
from test_mixed_envelope import oracle_envelope
from test_terrain import legend_of

from anisonav import Planner, compile_field, parse_legend
from anisonav.model.envelope import relaxed_cells
from anisonav.search.eikonal.solver import EikonalSolver
from anisonav.terrain import compile_terrain_field

SIZE = 121


def strong_unit(eigenvalues, azimuth):
    first, second = eigenvalues
    return (f"units:\n  - {{value: 1, name: meadow, anisotropy: strong, "
            f"eigenvalues: [{first}, {second}], azimuth: {azimuth}}}\n")


def fixed_and_per_cell(eigenvalues, azimuth, extra=0.0, size=SIZE):
    """The unit over the whole map, and the same unit given per cell (an azimuth raster of one
    value, ``extra`` added to it)."""
    labels = np.ones((size, size), np.uint8)
    text = strong_unit(eigenvalues, azimuth)
    transform = Affine(1, 0, 0, 0, -1, size)
    fixed = compile_field(labels, parse_legend(text), transform=transform)
    per_cell = compile_terrain_field(
        labels, legend_of(text.replace(f"azimuth: {azimuth}", "azimuth: {raster: az}")
                          .replace("units:", "rasters: {az: az.tif}\nunits:")),
        transform=transform, rasters={"az": np.full((size, size), float(azimuth)) + extra})
    assert per_cell.coefficients is not None
    return fixed, per_cell


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("eigenvalues, azimuth", [((50, -1), 200), ((9, -4), 120)])
def test_relaxed_strong_cells_never_undercut_their_envelope(eigenvalues, azimuth, order):
    """The per-cell twin of the fixed unit's test: never below F**·|d| by more than 1e-8
    (order 1, monotone) or 5e-6 (order 2: per-cell moves take the general edge searches, not
    the fixed unit's closed forms; 3.0e-6 measured) of the dearest cost at that distance,
    within 1 % or 2e-5 RMS; and the solver runs (no fallback), naming the unit as relaxed."""
    _, field = fixed_and_per_cell(eigenvalues, azimuth)
    planner = Planner(field, solver="eikonal", eikonal_order=order)
    assert planner.eikonal is not None and planner.eikonal.relaxed == ["meadow"]
    start = (60, 60)
    cost = planner.cost_to_go(start).cost
    r, c = np.mgrid[0:SIZE, 0:SIZE]
    east, north = (c - start[1]).astype(float), -(r - start[0]).astype(float)
    distance = np.hypot(east, north)
    far = distance > 10
    per_metre = oracle_envelope(((0.0, 0.0), 0.0, eigenvalues, azimuth),
                                np.arctan2(north[far], east[far]))
    scale = distance[far] * np.abs(per_metre).max()
    err = (cost[far] - distance[far] * per_metre) / scale
    assert err.min() >= (-1e-8 if order == 1 else -5e-6), err.min()
    assert np.sqrt(np.mean(err ** 2)) <= (1e-2 if order == 1 else 2e-5), np.sqrt(np.mean(err ** 2))


def test_per_cell_field_agrees_with_the_fixed_unit():
    """One unit given both ways: the two fields (other potentials, other polygons near nothing)
    agree to the scheme's error, and the back-tracked paths' costs to 1e-4."""
    fixed, per_cell = fixed_and_per_cell((50, -1), 200, size=61)
    start, goal = (30, 30), (5, 52)
    fields, paths = [], []
    for field in (fixed, per_cell):
        result, ctg = Planner(field, solver="eikonal").plan_and_cost_to_go(start, [goal])
        fields.append(ctg.cost)
        paths.append(result.paths[0].cost)
    scale = np.abs(fields[0]).max()
    assert np.sqrt(np.mean((fields[1] - fields[0]) ** 2)) <= 2e-5 * scale
    assert paths[1] == pytest.approx(paths[0], rel=1e-4)


def test_cells_that_loop_or_mix_keep_the_graph():
    """A strong cell beyond the loop limit (t = c/|b| below (√2 − 1)/2: it gains on a loop by
    itself, which legends refuse but coefficients can hold) has no envelope, nor has a mixed
    cell: the solver declines, naming the unit, and the planner falls back to the graph."""
    _, relaxed = fixed_and_per_cell((4, -1), 30, size=21)
    assert relaxed_cells(relaxed.coefficients).all()
    for change in ("loop", "mixed"):
        coefficients = relaxed.coefficients.copy()
        if change == "loop":
            coefficients[..., 3] = 0.15 * np.hypot(coefficients[..., 4], coefficients[..., 5])
        else:
            coefficients[..., 0] = coefficients[..., 2] = 1.0  # a weak part beside the strong
        assert not relaxed_cells(coefficients).any()
        field = dataclasses.replace(relaxed, coefficients=coefficients)
        solver = EikonalSolver(field)
        assert solver.reason is not None and "meadow" in solver.reason, solver.reason
        assert Planner(field, solver="eikonal").eikonal is None


def test_varying_cells_against_the_graph():
    """Azimuths turning across the map (gains everywhere downhill-ish, so a linear potential
    exists): the eikonal field is at most the relaxed 32-neighbour graph's (which prices only
    the stencil's directions; equal to rounding measured) and within 2 % of it (1.4 % measured)."""
    _, field = fixed_and_per_cell((30, -2), 200, extra=np.linspace(-20, 20, 41)[None, :],
                                  size=41)
    planner = Planner(field, solver="eikonal")
    assert planner.eikonal is not None and planner.eikonal.relaxed == ["meadow"]
    start = (20, 20)
    eikonal = planner.cost_to_go(start).cost
    graph = Planner(field, neighbourhood=32, refine=False).cost_to_go(start).cost
    scale = np.abs(graph).max()
    assert np.all(eikonal <= graph + 1e-9 * scale)
    assert np.abs(eikonal - graph).max() <= 2e-2 * scale
