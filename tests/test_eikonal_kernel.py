"""The eikonal kernel's shortcuts on per-cell (terrain) fields, against plain re-computations.

The kernel skips the passability checks of cells far from any impassable cell and prices each
cell that two adjacent offsets' segments share once; these tests rebuild what it must compute
with none of that: the tables by brute force, the field with every check made, and the scheme's
update at every cell from an independent cost (the graph's per-metre function) and minimisation.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter
from scipy.optimize import minimize_scalar

from anisonav import Planner, parse_legend
from anisonav.model.stencils import segment_cells
from anisonav.search.costs.arcs import tensor_cost_per_length
from anisonav.search.eikonal.march import (
    FROM_START,
    HALF,
    HALF_RADIUS,
    build_eikonal_tables,
    clear_cells,
    edge_ends,
    fast_cells,
    half_polygon_cells,
    solve,
    triangle_cells,
)

#: Tobler on open ground, a mixed wooded unit with a weak part along the contours, and cells
#: too steep to cross: every kind of per-cell cost and impassable cells between them.
LEGEND = """
rasters: {contour: contour.tif}
terrain: {dem: dem.tif}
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


def terrain_field(size, seed, relief=0.7, smooth=2.0):
    """A random smooth DEM (1 m cells; ``smooth`` the filter's width), its slope classes and
    the legend above."""
    from anisonav.terrain import compile_terrain_field, slope_aspect

    rng = np.random.default_rng(seed)
    dem = gaussian_filter(rng.normal(size=(size, size)), smooth)
    dem *= relief / dem.std()
    slope, uphill = slope_aspect(dem, None, None)
    labels = np.full(dem.shape, 2, np.uint8)
    labels[slope < 6.0] = 1
    labels[slope >= 20.0] = 3
    return compile_terrain_field(labels, parse_legend(LEGEND.lstrip()), dem=dem,
                                 rasters={"contour": (uphill + 90.0) % 360.0})


@pytest.fixture(scope="module")
def field():
    f = terrain_field(28, seed=3)
    assert f.coefficients is not None
    blocked = ~f.passable[f.unit_index]
    assert 0 < blocked.sum() < 0.2 * blocked.size       # some impassable cells, not too many
    return f


@pytest.fixture(scope="module")
def wide_field():
    """Smoother and larger: units a few cells wide, so cells of both polygons (16 inside a
    unit, 32 next to its boundary) and impassable cells."""
    f = terrain_field(40, seed=1, relief=2.0, smooth=5.0)
    blocked = ~f.passable[f.unit_index]
    assert 0 < blocked.sum() < 0.2 * blocked.size
    return f


def test_half_polygon_cells_are_those_inside_one_unit_within_the_radius(wide_field):
    f = wide_field
    rows, cols = f.shape
    marks = np.zeros(f.shape, np.uint8)
    count = half_polygon_cells(f.unit_index, f.passable, marks, HALF_RADIUS)
    expected = np.zeros(f.shape, bool)
    w = HALF_RADIUS
    for r in range(rows):
        for c in range(cols):
            window = f.unit_index[max(0, r - w):r + w + 1, max(0, c - w):c + w + 1]
            expected[r, c] = f.passable[f.unit_index[r, c]] and (window == f.unit_index[r, c]).all()
    assert HALF_RADIUS >= 2  # the 16 polygon's reach: none of its moves mixes units
    assert np.array_equal(marks == HALF, expected) and count == expected.sum() > 50
    # the solver keeps the marks where the 16 polygon is causal (all here), beside the clear
    # cells' (a marked cell's moves meet only passable cells: its unit's)
    s = Planner(f, solver="eikonal").eikonal
    assert s.half_cells == count and np.array_equal((s._interior & HALF) != 0, expected)
    assert np.array_equal(s._interior & 1, clear_cells(f.unit_index, f.passable, 3))

def test_clear_cells_are_those_with_no_impassable_cell_within_the_radius(field):
    blocked = ~field.passable[field.unit_index]
    rows, cols = blocked.shape
    for radius in (2, 3):
        expected = np.ones_like(blocked)
        for r in range(rows):
            for c in range(cols):
                window = blocked[max(0, r - radius):r + radius + 1, max(0, c - radius):c + radius + 1]
                expected[r, c] = not window.any()
        assert np.array_equal(clear_cells(field.unit_index, field.passable, radius) == 1, expected)


@pytest.mark.parametrize("size", [16, 32])
def test_segment_links_point_at_the_same_cell_of_the_adjacent_offsets(size):
    t = build_eikonal_tables(terrain_field(12, seed=0), size)
    k_out = len(t.offsets)
    for j in range(k_out):
        for row, step in ((0, -1), (1, 1), (2, -2), (3, 2)):
            other = (j + step) % k_out
            theirs = {(int(dc), int(dr)) for dc, dr, _ in segment_cells(*map(int, t.offsets[other]))}
            for s in range(t.seg_ptr[j], t.seg_ptr[j + 1]):
                cell = (int(t.seg_dcol[s]), int(t.seg_drow[s]))
                i = t.seg_link[row, s]
                if cell in theirs:
                    assert i >= 0
                    o = t.seg_ptr[other] + i
                    assert (t.seg_dcol[o], t.seg_drow[o]) == cell
                else:
                    assert i == -1


@pytest.mark.parametrize("which", ["field", "wide_field"])
def test_skipping_the_passability_checks_changes_nothing(which, request):
    """The clear-cell shortcut against the kernel with every move's cells checked (but those
    of the 16-polygon cells, which are clear by construction)."""
    field = request.getfixturevalue(which)
    planner = Planner(field, solver="eikonal")
    s = planner.eikonal
    start = (14, 13)
    assert s._interior.shape == field.shape and (s._interior == 0).any()
    kwargs = dict(potential=s.potential, reopen=s.reopen, radius=s.source_radius,
                  vertex=s._vertex, weak=s._weak, guess=s._guess, width=s.width, ring=s.ring)
    if s.half_cells:
        fast = solve(field, s.tables, start, interior=s._interior, **kwargs)
        checked = solve(field, s.tables, start, interior=s._interior & HALF, **kwargs)
    else:
        fast = solve(field, s.tables, start, interior=fast_cells(field, s.tables), **kwargs)
        checked = solve(field, s.tables, start, interior=np.zeros((1, 1), np.uint8), **kwargs)
    for a, b in zip(fast[:3], checked[:3]):
        assert np.array_equal(a, b)
    assert np.isfinite(fast[0]).sum() > 0.8 * fast[0].size


def _move_cost(field, tables, ell, row, col, e, t):
    """``C(y + p_t → y) − ⟨ℓ, d⟩`` from the graph's cost per metre, the segments' cells one by
    one (``d`` the ground displacement, ``ℓ`` the solver's potential)."""
    offsets = tables.offsets
    kb, ka = edge_ends(e, len(offsets))
    b, a = offsets[kb].astype(float), offsets[ka].astype(float)
    p = b + t * (a - b)
    jac = field.jacobians[field.row_class[row]]
    d = -(jac @ p)
    length = float(np.hypot(*d))
    total = 0.0
    for k, weight in ((kb, 1.0 - t), (ka, t)):
        if weight == 0.0:
            continue  # a vertex move: the other segment may leave the raster
        for dc, dr, frac in segment_cells(int(offsets[k, 0]), int(offsets[k, 1])):
            co = field.coefficients[row + dr, col + dc]
            total += weight * frac * length * tensor_cost_per_length(
                *co, d[0] / length, d[1] / length)
    return total - float(ell @ d)


def _edge_ok(field, tables, dist, row, col, e):
    """Both ends inside and final, and every cell the move may cross passable."""
    rows, cols = dist.shape
    kb, ka = edge_ends(e, len(tables.offsets))
    for k in (kb, ka):
        r, c = row + tables.offsets[k, 1], col + tables.offsets[k, 0]
        if not (0 <= r < rows and 0 <= c < cols and np.isfinite(dist[r, c])):
            return False
    cells = [(dr, dc) for dc, dr in triangle_cells(tables.offsets[kb], tables.offsets[ka])]
    for k in (kb, ka):
        cells += [(tables.seg_drow[s], tables.seg_dcol[s])
                  for s in range(tables.seg_ptr[k], tables.seg_ptr[k + 1])]
    return all(field.passable[field.unit_index[row + dr, col + dc]] for dr, dc in cells)


@pytest.mark.parametrize("which, least_half", [("field", 0), ("wide_field", 50)])
def test_every_value_is_the_schemes_update_from_its_final_neighbours(which, least_half, request):
    """The scheme's equation, re-solved cell by cell: each value is its recorded edge point's
    update (to rounding), and no edge of the cell's polygon (the 16 one inside a unit, else
    the 32 one) between cells finalised before it (heap order: smaller values) offers a lower
    one beyond the kernel's stopping tolerance.  A cell priced wrong by the shared-cell
    bookkeeping fails the first check; an edge skipped wrongly, the second."""
    field = request.getfixturevalue(which)
    s = Planner(field, solver="eikonal").eikonal
    assert not s.reopen
    start = (14, 13)
    dist, edge, tpar, _, _ = solve(field, s.tables, start, potential=s.potential,
                                   radius=3.0, interior=s._interior, vertex=s._vertex,
                                   weak=s._weak, guess=s._guess)            # the heap: exact order
    offsets = s.tables.offsets
    k_out = len(offsets)
    checked = half_checked = 0
    rng = np.random.default_rng(1)
    cells = [tuple(x) for x in np.argwhere(np.isfinite(dist) & (edge >= 0))]
    for row, col in [cells[i] for i in rng.choice(len(cells), 120, replace=False)]:
        value = dist[row, col]
        half = bool(s._interior[row, col] & HALF)

        def update(e, t, row=row, col=col):
            value = _move_cost(field, s.tables, s.potential, row, col, e, t)
            for k, weight in zip(edge_ends(e, k_out), (1.0 - t, t)):
                if weight > 0.0:
                    value += weight * dist[row + offsets[k, 1], col + offsets[k, 0]]
            return value

        # the recorded upwind point gives the value (t is kept in float32), of the cell's polygon
        recorded = int(edge[row, col])
        assert (recorded >= k_out) == (half and tpar[row, col] > 0)  # vertex moves: t = 0
        assert abs(update(recorded, float(tpar[row, col])) - value) <= 1e-6 * value
        for e in (range(k_out + 1, 2 * k_out, 2) if half else range(k_out)):
            b, a = (offsets[k] for k in edge_ends(e, k_out))
            if not _edge_ok(field, s.tables, dist, row, col, e):
                continue
            ub, ua = dist[row + b[1], col + b[0]], dist[row + a[1], col + a[0]]
            if max(ub, ua) >= value:
                continue                      # not both final when this cell was
            grid = np.linspace(0.0, 1.0, 41)
            costs = [update(e, t) for t in grid]
            i = int(np.argmin(costs))
            lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, 40)]
            best = minimize_scalar(lambda t, e=e: update(e, t), bounds=(lo, hi), method="bounded",
                                   options={"xatol": 1e-10})
            least = min(costs[i], best.fun)
            # the kernel stops at |f'| ≤ 10⁻³ of the end slopes (MIXED_RTOL): up to ~10⁻⁵ above
            assert value <= least + 1e-4 * value, (row, col, e, value, least)
            checked += 1
            half_checked += half
    assert checked > 500
    assert half_checked >= least_half
    assert (edge == FROM_START).any()


def _split(field, f):
    """The same map with every cell split into ``f × f`` cells (the same continuum problem:
    per-cell costs are constant inside a cell)."""
    import dataclasses

    def rep(a):
        return np.ascontiguousarray(np.repeat(np.repeat(a, f, 0), f, 1))

    return dataclasses.replace(field, unit_index=rep(field.unit_index),
                               coefficients=rep(field.coefficients), jacobians=field.jacobians / f,
                               row_class=np.repeat(field.row_class, f), transform=None)


def test_the_per_cell_polygon_is_as_accurate_as_the_32_one_against_a_refined_map():
    """The 16/32 choice per cell against the 32 polygon on a map split into 3 × 3 finer cells
    (a third of the scheme's error), beyond the exact source patch: the 16 polygon everywhere
    is twice as far off, the per-cell choice as close as the 32 one, and all below the graph."""
    from anisonav.search.eikonal.solver import EikonalSolver

    field = terrain_field(60, seed=2, relief=1.5, smooth=6.0)
    start = (30, 20)
    fine = _split(field, 3)
    exact = EikonalSolver(fine, stencil_size=32).cost_to_go((91, 61)).cost[1::3, 1::3]
    r, c = np.mgrid[0:60, 0:60]
    far = np.isfinite(exact) & (np.hypot(r - start[0], c - start[1]) > 10)

    def rms(cost):
        return float(np.sqrt(np.mean(((cost[far] - exact[far]) / exact[far]) ** 2)))

    hybrid = EikonalSolver(field)
    assert 0.1 * field.unit_index.size < hybrid.half_cells < 0.5 * field.unit_index.size
    errors = {size: rms(EikonalSolver(field, stencil_size=size).cost_to_go(start).cost)
              for size in (16, 32)}
    mixed = rms(hybrid.cost_to_go(start).cost)
    graph = rms(Planner(field, neighbourhood=32).cost_to_go(start).cost)
    assert errors[16] > 1.5 * errors[32]
    assert mixed <= 1.1 * errors[32] and mixed < 0.7 * min(errors[16], graph)


def test_cells_where_the_16_polygon_is_not_causal_take_the_32_one():
    """A weak unit five times cheaper along the contours (eigenvalue ratio 25: beyond the 16
    polygon's causality, 17.9, for some orientations, within the 32 one's, 38) everywhere:
    every cell is inside one unit, and it keeps the 16 polygon exactly where that polygon is
    causal for its metric by the acute-triangle criterion (``aᵀMb ≥ 0`` for every edge)."""
    from anisonav.search.eikonal.march import polygon_offsets
    from anisonav.search.eikonal.solver import EikonalSolver
    from anisonav.terrain import compile_terrain_field, slope_aspect

    rng = np.random.default_rng(4)
    dem = gaussian_filter(rng.normal(size=(30, 30)), 3.0)
    dem *= 0.5 / dem.std()
    _, uphill = slope_aspect(dem, None, None)
    legend = parse_legend("rasters: {contour: contour.tif}\nterrain: {dem: dem.tif}\nunits:\n"
                          "  - {value: 1, name: tracks, anisotropy: weak, costs: [0.2, 1.0], "
                          "azimuth: {raster: contour}}\n")
    field = compile_terrain_field(np.ones(dem.shape, np.uint8), legend, dem=dem,
                                  rasters={"contour": (uphill + 90.0) % 360.0})
    marks = np.zeros(field.shape, np.uint8)
    assert half_polygon_cells(field.unit_index, field.passable, marks, HALF_RADIUS) == marks.size
    s = EikonalSolver(field)
    assert not s.reopen and np.abs(s.potential).max() < 1e-6  # (the LP's rounding)
    ground = polygon_offsets(16) @ field.jacobians[0].T           # (16, 2) east, north
    acute = np.empty(field.shape, bool)
    for r, c in np.ndindex(field.shape):
        w11, w12, w22 = field.coefficients[r, c, :3]
        m = np.array([[w11, w12], [w12, w22]])
        acute[r, c] = min(ground[e] @ m @ ground[(e + 1) % 16] for e in range(16)) >= 0
    assert 0.1 * acute.size < acute.sum() < 0.9 * acute.size
    assert np.array_equal((s._interior & HALF) != 0, acute) and s.half_cells == acute.sum()
