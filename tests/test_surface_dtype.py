"""Cost surfaces keep their frictions as the raster holds them: float32 (and small integers) as
float32, float64 as float64, and frictions per cell crossed undivided, each row divided where
the kernels read it.  The costs are those of the same values held as float64 costs per metre,
to the last bit, and still the scipy oracle's."""
from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rasterio
from conftest import write_raster
from rasterio.crs import CRS
from rasterio.transform import from_origin
from test_cost_inputs import frictions, isotropic, oracle_field, oracle_graph

from anisonav.app.inputs import compile_raster
from anisonav.search.api import Planner
from anisonav.terrain.surface import (
    cell_width,
    cost_surface_field,
    read_cost_surface,
    surface_field,
)

CLI = [str(Path(sys.executable).with_name("anisonav"))]
GEOGRAPHIC = CRS.from_epsg(4326)


def run(*args):
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True)


def single(costs):
    """Frictions that float32 holds exactly (NaN: nodata)."""
    return costs.astype(np.float32).astype(np.float64)


def write_pair(tmp_path, costs, **kwargs):
    """The same frictions as a float32 and a float64 raster (nodata −1)."""
    values = np.where(np.isnan(costs), -1.0, costs)
    return [write_raster(tmp_path / f"f{bits}.tif", values, nodata=-1.0, dtype=f"float{bits}",
                         **kwargs) for bits in (32, 64)]


def per_metre_field(raster):
    """The field of a surface's frictions divided ahead of time, in float64 (the field
    ``--friction-per-cell`` gave before frictions were kept as read)."""
    costs = np.asarray(raster.costs, dtype=np.float64)
    if raster.divisor is not None:
        costs = costs / raster.divisor[:, None]
    costs = np.where(raster.nodata_mask, np.nan, costs)
    return cost_surface_field(costs, transform=raster.transform, crs=raster.crs, nodata=np.nan)


@pytest.mark.parametrize("per_cell", [False, True])
def test_dtype_is_kept_and_float64_values_exactly(tmp_path, per_cell):
    costs = single(frictions(5))
    f32, f64 = write_pair(tmp_path, costs)
    a, b = read_cost_surface(f32, per_cell), read_cost_surface(f64, per_cell)
    assert a.costs.dtype == np.float32 and b.costs.dtype == np.float64
    data = ~np.isnan(costs)
    for raster in (a, b):
        np.testing.assert_array_equal(raster.costs[data], costs[data])  # as written, undivided
        field = surface_field(raster)
        assert field.coefficients.dtype == raster.costs.dtype
        assert np.shares_memory(field.coefficients, raster.costs)  # viewed, not copied
        # the labels are the unit index: the surface's unit at data cells, nodata's elsewhere
        assert np.shares_memory(field.unit_index, raster.labels)
        assert field.names[0] == "cost surface" and not field.passable[1]
        np.testing.assert_array_equal(field.unit_index, np.where(data, 0, 1))
        assert field.present.tolist() == [True, bool((~data).any())]
        if per_cell:
            np.testing.assert_array_equal(field.coefficient_divisor,
                                          cell_width(raster.transform, raster.crs, 14))
            np.testing.assert_array_equal(field.per_metre_coefficients()[..., 0][data],
                                          costs[data] / 10.0)
        else:
            assert field.coefficient_divisor is None
    # integers of up to 16 bits are exact in float32; wider ones stay exact in float64
    for dtype, kept in (("uint16", np.float32), ("int16", np.float32), ("int32", np.float64)):
        path = write_raster(tmp_path / f"{dtype}.tif", np.arange(12).reshape(3, 4) + 70000 * (
            dtype == "int32"), dtype=dtype)
        got = read_cost_surface(path, per_cell).costs
        assert got.dtype == kept
        assert got.astype(np.int64).tolist() == (np.arange(12).reshape(3, 4) + 70000 * (
            dtype == "int32")).tolist()


@pytest.mark.parametrize("size", [8, 16])
@pytest.mark.parametrize("per_cell", [False, True])
def test_float32_and_float64_surfaces_give_the_scipy_oracles_costs(tmp_path, per_cell, size):
    costs = single(frictions(7))
    out = {}
    for path in write_pair(tmp_path, costs):
        raster = Path(path).with_suffix(".cost.tif")
        flags = ["--friction-per-cell"] if per_cell else []
        done = run("plan", path, "--cost-surface", *flags, "--pixel", "--start", "3,2",
                   "--goal", "16,13", "-n", size, "--cost-raster", raster,
                   "-o", Path(path).with_suffix(".geojson"))
        assert done.returncode == 0, done.stderr
        with rasterio.open(raster) as src:
            out[path] = (src.read(1), json.loads(Path(path).with_suffix(".geojson").read_text()))
    (a, pa), (b, pb) = out.values()
    np.testing.assert_array_equal(a, b)  # the same bits
    assert pa["features"][0]["geometry"] == pb["features"][0]["geometry"]
    assert pa["features"][0]["properties"]["cost"] == pb["features"][0]["properties"]["cost"]
    per_metre = costs / 10.0 if per_cell else costs
    expected = oracle_field(oracle_graph(isotropic(per_metre), size), costs.shape, (2, 3))
    finite = np.isfinite(expected)
    assert np.array_equal(np.isfinite(a), finite)
    np.testing.assert_allclose(a[finite], expected[finite], rtol=1e-12)


@pytest.mark.parametrize("crs", ["utm", "geographic"])
def test_frictions_divided_where_read_equal_frictions_divided_ahead(tmp_path, crs):
    """Per cell crossed, kept as read and divided by each row's cell width in the kernels (the
    searches, the coarse bounds' rates, the fast path's uniform boxes, refinement, the eikonal
    solver): the same bits as the float64 costs per metre divided ahead of time."""
    costs = single(frictions(9, shape=(40, 44), holes=30))
    costs[10:30, 12:36] = costs[10, 12]  # a patch of one friction: the fast path
    kwargs = {} if crs == "utm" else dict(crs=GEOGRAPHIC,
                                          transform=from_origin(8.0, 47.5, 1e-4, 1e-4))
    path = write_pair(tmp_path, costs, **kwargs)[0]
    raster = read_cost_surface(path, per_cell=True)
    field, ahead = compile_raster(raster, None), per_metre_field(raster)
    assert field.coefficients.dtype == np.float32 and field.coefficient_divisor is not None
    if crs == "geographic":
        assert len(np.unique(field.coefficient_divisor)) > 1  # a width per row
    for options in (dict(neighbourhood=8, relax=False, refine=True),
                    dict(neighbourhood=16, relax=False, refine=True, heuristic="coarse"),
                    dict(neighbourhood=16, relax=False, refine=False, solver="eikonal")):
        ours, theirs = Planner(field, **options), Planner(ahead, **options)
        assert ours.arrays.coefficients.dtype == np.float32  # the searches read them as stored
        np.testing.assert_array_equal(ours.cost_to_go((2, 3)).cost,
                                      theirs.cost_to_go((2, 3)).cost)
        goals = [(38, 41), (20, 20), (0, 43)]
        a, b = ours.plan((2, 3), goals), theirs.plan((2, 3), goals)
        for p, q in zip(a.paths, b.paths):
            assert p.cost == q.cost
            np.testing.assert_array_equal(p.cells, q.cells)
    np.testing.assert_array_equal(np.nan_to_num(field.tensor_bands()[1][0]),
                                  np.nan_to_num(ahead.tensor_bands()[1][0]))


def test_float32_and_float64_fields_of_arrays_agree():
    costs = single(frictions(4))
    a = cost_surface_field(costs.astype(np.float32), nodata=np.nan)
    b = cost_surface_field(costs, nodata=np.nan)
    assert a.coefficients.dtype == np.float32 and b.coefficients.dtype == np.float64
    options = dict(neighbourhood=16, relax=False, refine=False)
    np.testing.assert_array_equal(Planner(a, **options).cost_to_go((2, 3)).cost,
                                  Planner(b, **options).cost_to_go((2, 3)).cost)
    six = dataclasses.replace(a, coefficients=a.per_metre_coefficients())
    assert six.coefficients.dtype == np.float64


@pytest.mark.parametrize("clamp", [False, True])
def test_friction_kernels_divide_float32_values_as_float64_costs_per_metre(clamp):
    """The per-cell rates, their block minima (made without the per-cell array), the cost ranges
    and the uniform boxes of float32 frictions per cell crossed with row divisors: the bits of
    float64 costs per metre divided ahead of time, and the block minima the brute force's."""
    from anisonav import _engine
    from anisonav.model.stencils import stencil
    from anisonav.search.astar.bounded import uniform_friction_cells

    rng = np.random.default_rng(8)
    rows, cols = 37, 29
    values = np.round(rng.uniform(-0.5, 9.0, (rows, cols, 1)), 1).astype(np.float32)
    values[5:20, 4:25] = values[5, 4]  # a patch: uniform boxes
    divisor = rng.uniform(7.0, 13.0, rows)
    divisor[3:22] = 10.0  # rows of one cell size about the patch
    ahead = values.astype(np.float64) / divisor[:, None, None]
    unit_index = (rng.random((rows, cols)) < 0.1).astype(np.uint8)  # unit 1 impassable
    unit_index[5:20, 4:25] = 0
    passable = np.array([True, False])
    offsets = np.asarray(stencil(16), dtype=float)
    ground = np.stack([offsets * [10.0, -10.0], offsets * [7.5, -10.0]])
    row_class = (np.arange(rows) % 2).astype(np.int32)
    potential = np.array([0.031, -0.017])
    rates = {}
    for name, friction, div in (("ours", values, divisor), ("ahead", ahead, None)):
        per_cell = np.empty((rows, cols))
        _engine.astar_coefficient_rates(unit_index, passable, friction, ground, potential, clamp,
                                        per_cell, div)
        blocks = np.empty((5, 4))
        _engine.astar_friction_block_rates(unit_index, passable, friction,
                                           np.zeros(0) if div is None else div, ground,
                                           potential, clamp, 8, 2, blocks)
        least, greatest = np.full(ground.shape[:2], np.inf), np.full(ground.shape[:2], -np.inf)
        _engine.costs_cell_cost_range(unit_index, passable, row_class, friction, ground, least,
                                      greatest, div)
        bits = uniform_friction_cells(unit_index, passable, friction, 2, div)
        rates[name] = per_cell, blocks, least, greatest, bits
    for ours, theirs in zip(rates["ours"], rates["ahead"]):
        np.testing.assert_array_equal(ours, theirs)
    per_cell, blocks = rates["ours"][:2]
    for bi in range(5):
        for bj in range(4):
            box = per_cell[max(bi * 8 - 2, 0):bi * 8 + 10, max(bj * 8 - 2, 0):bj * 8 + 10]
            assert blocks[bi, bj] == box.min()
    assert np.unpackbits(rates["ours"][4], bitorder="little").sum() > 100


def test_check_reports_costs_per_metre_of_frictions_per_cell(tmp_path):
    """`check --friction-per-cell` reports costs per metre (each friction ÷ its cell's size),
    the frictions being held undivided."""
    costs = single(frictions(2))
    path = write_pair(tmp_path, costs)[0]
    done = run("check", path, "--cost-surface", "--friction-per-cell")
    finite = costs[~np.isnan(costs)] / 10.0
    assert f"{finite.size} cells with a cost per metre: min {finite.min():.6g}" in done.stdout
    assert f"max {finite.max():.6g}" in done.stdout
