"""Terrain-derived anisotropy (issue 7): legend forms, DEM slope/aspect, Tobler, mixed units,
the descent gain, per-cell fields against scipy oracles, geographic against projected grids.

The oracles build explicit graphs from the definitions, with code of their own: per-cell tensors
from :func:`anisonav.model.tensors.tensor`, costs from
:func:`anisonav.model.tensors.cost_per_length`, Tobler's function written out here, the segment
rule by clipping the segment to each cell; never through the engine's per-cell coefficients.
"""
from __future__ import annotations

import dataclasses
import math
import re
import textwrap

import jsonschema
import numpy as np
import pytest
import yaml
from affine import Affine
from conftest import offset_cells, write_raster
from rasterio.crs import CRS
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import NegativeCycleError, bellman_ford

from anisonav import InputError, LegendError, NegativeLoopError, Planner, compile_field
from anisonav.io.ground import metres_per_degree
from anisonav.model.legend import (
    Component,
    SlopeFunction,
    SlopeTable,
    Unit,
    legend_schema,
    load_legend,
    parse_legend,
)
from anisonav.model.stencils import stencil
from anisonav.model.tensors import cost_per_length, tensor
from anisonav.search.costs.arcs import cell_cost_per_length
from anisonav.terrain import (
    NO_ELEVATION,
    TOO_STEEP,
    compile_terrain_field,
    horn_derivatives,
    load_terrain_field,
    slope_aspect,
    slope_eigenvalues,
    tobler_relative_cost,
    tobler_speed,
)

SOURCE = "legend.yaml"


def legend_of(text: str, source: str = SOURCE):
    return parse_legend(textwrap.dedent(text).lstrip("\n"), source)


def problems_of(text: str) -> list[str]:
    with pytest.raises(LegendError) as caught:
        legend_of(text)
    return caught.value.problems


def assert_problem(text: str, line: int, who: str, *words: str) -> str:
    prefix = f"{SOURCE}:{line}: {who}: "
    problems = problems_of(text)
    found = [p for p in problems if p.startswith(prefix) and all(w in p for w in words)]
    assert len(found) == 1, (prefix, words, problems)
    return found[0]


# -- the legend format ----------------------------------------------------------------------------

TERRAIN = """\
rasters: {furrows: aux/furrows.tif, currents: /data/currents.tif}
terrain:
  dem: dem.tif
  gain_per_metre_of_descent: 2.5
units:
  - {value: 1, name: hill, anisotropy: strong, azimuth: uphill,
     eigenvalues: {function: tobler}, max_slope: 35}
  - {value: 2, name: field, anisotropy: weak, eigenvalues: [4, 9],
     azimuth: {raster: furrows}}
  - value: 3
    name: ploughed hillside
    anisotropy: mixed
    weak: {costs: [2, 3], azimuth: {raster: furrows}}
    strong: {eigenvalues: {slope_table: [[0, [1, 1]], [20, [9, 0.5]]]}, azimuth: downhill}
  - {value: 4, name: scree, anisotropy: isotropic, cost: {slope_table: [[0, 1], [30, 3]]}}
  - {value: 5, name: sled, anisotropy: strong, costs: {function: tobler, flat_cost: 2},
     azimuth: downhill}
  - {value: 6, name: road, anisotropy: strong, eigenvalues: [5, -3], azimuth: 45}
  - {value: 7, name: lake, impassable: true}
"""


def test_terrain_legend_parses():
    legend = legend_of(TERRAIN, "maps/legend.yaml")
    hill, field, mixed, scree, sled, road, lake = legend.units
    assert hill == Unit(1, "hill", "strong", (1.0, 1.0), 0.0, False, None, 6, "uphill", None,
                        SlopeFunction("tobler", 1.0, 7), 35.0)
    assert (field.azimuth_from, field.raster, field.eigenvalues) == ("raster", "furrows", (4.0, 9.0))
    assert mixed.anisotropy == "mixed" and mixed.components == (
        Component("weak", (4.0, 9.0), 0.0, "raster", "furrows"),
        Component("strong", (1.0, 1.0), 0.0, "downhill", None,
                  SlopeTable((0.0, 20.0), ((1.0, 1.0), (9.0, 0.5)), False, (14, 14))),
    )
    assert scree.slope_model == SlopeTable((0.0, 30.0), ((1.0,), (3.0,)), True, (15, 15))
    assert scree.eigenvalues == (1.0, 1.0)
    assert sled.slope_model == SlopeFunction("tobler", 2.0, 16) and sled.eigenvalues == (4.0, 4.0)
    # a plain unit keeps every default: the dataclass is backward compatible
    assert road == Unit(6, "road", "strong", (5.0, -3.0), 45.0, False, None, 18)
    assert not road.per_cell and not road.uses_dem and road.parts[0].matrix.tolist() == road.matrix.tolist()
    assert lake.parts == () and not lake.per_cell
    assert [u.per_cell for u in legend.units] == [True, True, True, True, True, False, False]
    assert [u.uses_dem for u in legend.units] == [True, False, True, True, True, False, False]
    assert mixed.rasters_used == ("furrows",)
    assert legend.raster_paths == {"furrows": "maps/aux/furrows.tif",
                                   "currents": "/data/currents.tif"}
    assert legend.dem_path == "maps/dem.tif" and legend.descent_gain == 2.5
    assert legend.needs_dem and legend.needs_terrain


def test_mixed_units_have_no_single_matrix():
    mixed = legend_of(TERRAIN).unit_named("ploughed hillside")
    with pytest.raises(ValueError, match="mixed"):
        mixed.matrix
    np.testing.assert_allclose(mixed.parts[0].matrix, tensor("weak", (4, 9), 0))


def test_plain_legend_needs_no_terrain():
    legend = legend_of("""
        rasters: {unused: u.tif}
        terrain: {dem: dem.tif}
        units:
          - {value: 1, name: road, anisotropy: strong, eigenvalues: [5, -3], azimuth: 45}
        """)
    assert not legend.needs_terrain and not legend.needs_dem
    assert legend.descent_gain == 0.0 and legend.rasters[0].line == 1


def test_legend_paths_from_a_file_are_relative_to_it(tmp_path):
    (tmp_path / "legend.yaml").write_text(TERRAIN, encoding="utf-8")
    legend = load_legend(tmp_path / "legend.yaml")
    assert legend.dem_path == str(tmp_path / "dem.tif")
    assert legend.raster_paths["furrows"] == str(tmp_path / "aux" / "furrows.tif")
    assert legend_of(TERRAIN, "<string>").dem_path == "dem.tif"


ONE = "units:\n  - value: 1\n    name: u\n"
DEM = "terrain: {dem: dem.tif}\n"


def test_raster_names_must_be_declared():
    text = "rasters: {furrows: f.tif}\n" + ONE + (
        "    anisotropy: weak\n    eigenvalues: [4, 9]\n    azimuth: {raster: furows}\n")
    assert_problem(text, 7, "u", "azimuth names raster 'furows'", "does not declare",
                   "did you mean 'furrows'")
    text = ONE + "    anisotropy: weak\n    eigenvalues: [4, 9]\n    azimuth: {raster: f}\n"
    assert_problem(text, 6, "u", "raster 'f'", "no 'rasters:' block")


@pytest.mark.parametrize("body, line, words", [
    ("anisotropy: strong\neigenvalues: [5, -3]\nazimuth: uphill\n", 6, ("azimuth 'uphill'",)),
    ("anisotropy: weak\neigenvalues: [5, 3]\nazimuth: downhill\n", 6, ("azimuth 'downhill'",)),
    ("anisotropy: strong\neigenvalues: {function: tobler}\nazimuth: uphill\n", 5,
     ("eigenvalues {function: tobler}",)),
    ("anisotropy: isotropic\ncost: {slope_table: [[0, 1]]}\n", 5, ("cost {slope_table",)),
    ("anisotropy: isotropic\ncost: 1\nmax_slope: 30\n", 6, ("max_slope",)),
])
def test_dem_features_need_a_dem(body, line, words):
    assert_problem(ONE + textwrap.indent(body, "    "), line, "u", *words, "needs a DEM",
                   "terrain: {dem: PATH}")
    legend_of(DEM + ONE + textwrap.indent(body, "    "))  # fine with one


@pytest.mark.parametrize("body, line, words", [
    ("anisotropy: weak\neigenvalues: {function: tobler}\nazimuth: uphill\n", 5,
     ("is for strong units",)),
    ("anisotropy: strong\neigenvalues: {function: tobler}\nazimuth: 30\n", 5,
     ("needs 'azimuth: uphill'",)),
    ("anisotropy: strong\neigenvalues: {function: tobbler}\nazimuth: uphill\n", 5,
     ("function must be one of tobler", "did you mean 'tobler'")),
    ("anisotropy: strong\neigenvalues: {function: tobler, flat_cost: -1}\nazimuth: uphill\n", 5,
     ("flat_cost must be > 0",)),
    ("anisotropy: strong\neigenvalues: {function: tobler, speed: 3}\nazimuth: uphill\n", 5,
     ("unknown key 'speed'", "list of 2 numbers")),
    ("anisotropy: isotropic\neigenvalue: {function: tobler}\n", 5, ("is for strong units",)),
    ("anisotropy: strong\neigenvalues: {slope_table: [[0, [5, -3]], [20, [5, -4]]]}\n"
     "azimuth: uphill\n", 5, ("slope_table entry at 20°", "(5, -4)", "negative")),
    ("anisotropy: weak\ncosts: {slope_table: [[0, [1, 2]], [10, [0, 2]]]}\nazimuth: 0\n", 5,
     ("entry at 10°", "(from costs)", "positive definite")),
    ("anisotropy: strong\neigenvalues: {slope_table: [[10, [5, 3]], [5, [5, 3]]]}\n"
     "azimuth: uphill\n", 5, ("entry 2", "increase strictly", "10° then 5°")),
    ("anisotropy: strong\neigenvalues: {slope_table: [[95, [5, 3]]]}\nazimuth: uphill\n", 5,
     ("slope must be in [0, 90)", "95")),
    ("anisotropy: strong\neigenvalues: {slope_table: []}\nazimuth: uphill\n", 5,
     ("non-empty list", "an empty list")),
    ("anisotropy: strong\neigenvalues: {slope_table: [[0, [1, 1]]], function: tobler}\n"
     "azimuth: uphill\n", 5, ("either 'slope_table' or 'function'",)),
    ("anisotropy: isotropic\neigenvalue: {slope_table: [[0, -1]]}\n", 5, ("≥ 0",)),
    ("anisotropy: strong\neigenvalues: [5, -3]\nazimuth: uphil\n", 6,
     ("azimuth must be a number", "'uphill', 'downhill' or {raster: NAME}", "did you mean 'uphill'")),
    ("anisotropy: strong\neigenvalues: [5, -3]\nazimuth: {rastr: a}\n", 6,
     ("unknown key 'rastr'", "did you mean 'raster'")),
    ("anisotropy: strong\neigenvalues: [5, -3]\nazimuth: 0\nmax_slope: 0\n", 7,
     ("max_slope must be in (0, 90]",)),
    ("anisotropy: strong\neigenvalues: [5, -3]\nazimuth: 0\nweak: {}\n", 7,
     ("'weak' is for mixed units",)),
])
def test_invalid_terrain_units(body, line, words):
    """``line`` counts from the unit's ``value`` on line 2 (the DEM line comes before it)."""
    assert_problem(DEM + ONE + textwrap.indent(body, "    "), line + 1, "u", *words)


def test_mixed_unit_problems_name_the_block():
    text = DEM + ONE + textwrap.indent(textwrap.dedent("""\
        anisotropy: mixed
        eigenvalues: [1, 1]
        weak: {eigenvalues: [4, 0], azimuth: 0, cost: 1}
        strong: {costs: [1, -1]}
        """), "    ")
    assert_problem(text, 6, "u", "'eigenvalues' is for the 'weak:' and 'strong:' blocks")
    assert_problem(text, 7, "u: weak", "(4, 0)", "positive definite")
    assert_problem(text, 7, "u: weak", "unknown key 'cost'", "did you mean 'costs'")
    assert_problem(text, 8, "u: strong", "missing 'azimuth'")
    assert_problem(text, 8, "u: strong", "(from costs) (1, -1)", "negative cost")
    text = DEM + ONE + "    anisotropy: mixed\n    strong: 3\n"
    assert_problem(text, 3, "u", "missing 'weak'")
    assert_problem(text, 6, "u", "strong must be a mapping")


@pytest.mark.parametrize("top, line, who, words", [
    ("rasters: [a.tif]\n", 1, "legend", ("'rasters' must be a mapping",)),
    ("rasters: {a: 3}\n", 1, "rasters", ("'a' path must be a non-empty string",)),
    ("terrain: dem.tif\n", 1, "legend", ("'terrain' must be a mapping",)),
    ("terrain: {dme: d.tif}\n", 1, "terrain", ("unknown key 'dme'", "did you mean 'dem'")),
    ("terrain: {dem: d.tif, gain_per_metre_of_descent: -1}\n", 1, "terrain", ("≥ 0",)),
    ("terrain: {gain_per_metre_of_descent: 1}\n", 1, "terrain", ("needs the DEM",)),
    ("rastres: {a: a.tif}\n", 1, "legend", ("unknown key 'rastres'", "did you mean 'rasters'")),
])
def test_invalid_top_level_terrain_blocks(top, line, who, words):
    assert_problem(top + ONE + "    impassable: true\n", line, who, *words)


def test_impassable_units_refuse_terrain_keys():
    text = DEM + ONE + "    impassable: true\n    max_slope: 3\n    strong: {}\n"
    assert_problem(text, 6, "u", "'max_slope'", "impassable")
    assert_problem(text, 7, "u", "'strong'", "impassable")


def test_schema_knows_the_terrain_forms():
    validator = jsonschema.Draft202012Validator(legend_schema())
    assert validator.is_valid(yaml.safe_load(TERRAIN))
    for body in (
        "anisotropy: mixed\nweak: {eigenvalues: [1, 2], azimuth: 0}\n",               # no strong
        "anisotropy: mixed\nweak: {eigenvalues: [1, 0], azimuth: 0}\n"
        "strong: {eigenvalues: [1, 1], azimuth: 0}\n",                                # weak not PD
        "anisotropy: strong\neigenvalues: [5, -3]\nazimuth: 0\nweak: {}\n",           # weak on strong
        "anisotropy: strong\neigenvalues: {function: toblr}\nazimuth: uphill\n",      # function
        "anisotropy: strong\neigenvalues: [5, -3]\nazimuth: uphil\n",                 # azimuth
        "anisotropy: strong\neigenvalues: [5, -3]\nazimuth: 0\nmax_slope: 0\n",       # max_slope
        "anisotropy: strong\neigenvalues: [5, -3]\nazimuth: 0\nspeed: 0\n",           # unknown key
    ):
        text = DEM + ONE + textwrap.indent(body, "    ")
        assert not validator.is_valid(yaml.safe_load(text)), body
        problems_of(text)
    assert not validator.is_valid({"terrain": {"gain_per_metre_of_descent": 1},
                                   "units": [{"value": 1, "name": "a", "impassable": True}]})
    extension = legend_schema()["$defs"]["terrainUnitKeys"]["properties"]
    assert set(extension) == {"max_slope", "weak", "strong"}
    assert all(v.get("description") for v in extension.values())


def test_docs_describe_every_key():
    from pathlib import Path

    from anisonav.model import legend as module

    text = (Path(__file__).resolve().parents[1] / "docs" / "legend.md").read_text("utf-8")
    keys = {*module.TOP_KEYS, *module.UNIT_KEYS, *module.TERRAIN_KEYS, *module.TABLE_KEYS,
            *module.FUNCTION_KEYS, "uphill", "downhill", "raster", "mixed", "tobler"}
    prose = re.sub(r"```.*?```", "", text, flags=re.S)
    code = " ".join(re.findall(r"`[^`]+`", prose))  # the key in inline code somewhere
    missing = sorted(k for k in keys if not re.search(rf"(?<![\w$]){re.escape(k)}(?!\w)", code))
    assert not missing, missing


# -- slope and aspect ----------------------------------------------------------------------------

def plane(shape, transform, east_gradient, north_gradient):
    rows, cols = np.mgrid[0:shape[0], 0:shape[1]] + 0.5
    x, y = transform @ (cols, rows)
    return east_gradient * x + north_gradient * y


@pytest.mark.parametrize("transform", [
    Affine(1, 0, 0, 0, -1, 0),
    Affine(10, 0, 500, 0, -4, 900),                       # non-square pixels
    Affine(3, 1, 0, 0.5, -2, 0),                          # rotated and sheared
])
@pytest.mark.parametrize("azimuth", [0, 30, 90, 135, 200, 271.5, 333])
def test_aspect_of_planes_is_exact(transform, azimuth):
    tan_slope = 0.37
    az = math.radians(azimuth)
    z = plane((9, 11), transform, tan_slope * math.sin(az), tan_slope * math.cos(az))
    slope, uphill = slope_aspect(z, transform)
    error = (uphill - azimuth + 180.0) % 360.0 - 180.0
    assert np.abs(error).max() < 1e-9  # every cell, the borders included
    np.testing.assert_allclose(slope, math.degrees(math.atan(tan_slope)), rtol=0, atol=1e-9)


def test_horn_weights_and_nan_neighbours():
    z = np.zeros((3, 3))
    z[0, 2] = 8.0  # the north-east neighbour 'c' of the centre
    dcol, drow = horn_derivatives(z)
    assert (dcol[1, 1], drow[1, 1]) == (1.0, -1.0)
    z = plane((5, 5), Affine(1, 0, 0, 0, -1, 0), 1.0, 0.0)
    z[2, 3] = np.nan
    dcol, _ = horn_derivatives(z)
    assert np.isnan(dcol[2, 3]) and np.isfinite(dcol).sum() == 24


@pytest.mark.parametrize("pixel", [(1.0, 1.0), (10.0, 4.0)])
@pytest.mark.parametrize("sign", [1, -1])
def test_cone_directions_point_away_from_the_apex(pixel, sign):
    """A pit (h = r) climbs away from its apex; a peak (h = −r) descends away from it."""
    px, py = pixel
    transform = Affine(px, 0, 0, 0, -py, 0)
    rows, cols = np.mgrid[0:41, 0:61]
    x, y = transform @ (cols + 0.5, rows + 0.5)
    x0, y0 = transform @ (30.5, 20.5)
    z = sign * np.hypot(x - x0, y - y0)
    _, uphill = slope_aspect(z, transform)
    away = uphill if sign > 0 else (uphill + 180.0) % 360.0
    radial = np.degrees(np.arctan2(x - x0, y - y0)) % 360.0
    error = np.abs((away - radial + 180.0) % 360.0 - 180.0)
    apex = (rows == 20) & (cols == 30)
    on_axes = ((rows == 20) | (cols == 30)) & ~apex
    assert error[on_axes].max() < 1e-9                  # exact by symmetry
    far = np.hypot((cols - 30), (rows - 20)) >= 2
    assert error[far].max() < 5.0                       # Horn's smoothing, worst on 10×4 pixels
    assert error[~apex].max() < 46.0                    # never pointing back


def test_geographic_slope_uses_metres():
    """A DEM rising 1 m per 100 m eastwards on a 3″ geographic grid at 36.6° N."""
    step = 1 / 1200
    transform = Affine(step, 0, -84.4, 0, -step, 36.7)
    lat = 36.7 - (np.arange(50) + 0.5) * step
    per_lon, _ = metres_per_degree(lat)
    z = 0.01 * (np.arange(60) * step)[None, :] * per_lon[:, None]
    slope, uphill = slope_aspect(z, transform, CRS.from_epsg(4326))
    np.testing.assert_allclose(np.tan(np.radians(slope[1:-1])), 0.01, rtol=2e-3)
    # rows further north are narrower: the plane of constant metres bends a little
    np.testing.assert_allclose(uphill[1:-1], 90.0, atol=0.2)


# -- Tobler's hiking function --------------------------------------------------------------------

def test_tobler_published_values():
    assert tobler_speed(-0.05) == 6.0                                   # the peak: 6 km/h
    assert math.isclose(tobler_speed(0.0), 6 * math.exp(-0.175))         # flat: ≈ 5.036 km/h
    assert abs(tobler_speed(0.0) - 5.0367) < 1e-4
    assert math.isclose(tobler_speed(0.15), 6 * math.exp(-0.7))          # ≈ 2.98 km/h
    assert round(float(tobler_speed(0.15)), 1) == 3.0
    assert math.isclose(tobler_speed(0.3), 6 * math.exp(-1.225))         # ≈ 1.76 km/h
    assert math.isclose(tobler_speed(-0.3), 6 * math.exp(-0.875))        # ≈ 2.50 km/h
    assert math.isclose(tobler_speed(0.05), tobler_speed(-0.15))          # symmetric about −0.05
    g = np.linspace(-1, 1, 201)
    assert g[np.argmax(tobler_speed(g))] == pytest.approx(-0.05)
    np.testing.assert_allclose(tobler_relative_cost(g), tobler_speed(0) / tobler_speed(g))


@pytest.mark.parametrize("azimuth_from", ["uphill", "downhill"])
def test_tobler_eigenvalues(azimuth_from):
    slopes = np.array([0.0, 5.0, 16.7, 40.0])
    t = np.tan(np.radians(slopes))
    up = (6 * np.exp(-0.175)) / (6 * np.exp(-3.5 * np.abs(t + 0.05)))
    down = (6 * np.exp(-0.175)) / (6 * np.exp(-3.5 * np.abs(-t + 0.05)))
    lam = slope_eigenvalues(SlopeFunction("tobler", 1.5), slopes, azimuth_from == "uphill")
    expected = np.stack([up**2, down**2] if azimuth_from == "uphill" else [down**2, up**2], -1)
    np.testing.assert_allclose(lam, 2.25 * expected, rtol=1e-14)


def test_slope_table_interpolates_and_clamps():
    table = SlopeTable((10.0, 20.0, 40.0), ((1.0, 2.0), (3.0, -1.0), (5.0, 1.0)))
    lam = slope_eigenvalues(table, [0, 10, 15, 30, 45])
    np.testing.assert_allclose(lam, [[1, 2], [1, 2], [2, 0.5], [4, 0], [5, 1]])
    costs = SlopeTable((0.0, 10.0), ((1.0,), (3.0,)), of_costs=True)
    np.testing.assert_allclose(slope_eigenvalues(costs, [5, 20]), [[4, 4], [9, 9]])


def test_tobler_strong_unit_costs_tobler_along_the_fall_line():
    """On a plane, the compiled cell costs exactly v(0)/v(±tan s) straight up and down."""
    legend = legend_of("""
        terrain: {dem: dem.tif}
        units:
          - {value: 1, name: hill, anisotropy: strong, azimuth: uphill,
             eigenvalues: {function: tobler}}
        """)
    transform = Affine(10, 0, 0, 0, -6, 0)
    az = math.radians(62.0)
    tan_s = 0.21
    dem = plane((6, 7), transform, tan_s * math.sin(az), tan_s * math.cos(az))
    field = compile_terrain_field(np.ones((6, 7), int), legend, transform=transform, dem=dem)
    up = np.array([math.sin(az), math.cos(az)])
    for u, g in ((up, tan_s), (-up, -tan_s)):
        expected = math.exp(-0.175) / math.exp(-3.5 * abs(g + 0.05))
        got = cell_cost_per_length(field.coefficients, 3, 3, u[0], u[1])
        assert got == pytest.approx(expected, rel=1e-12)


# -- oracles ---------------------------------------------------------------------------------------

def oracle_graph(cost_per_metre, passable, jac, size, rule, heights=None, k=0.0):
    """Explicit CSR graph; ``cost_per_metre(row, col, u)`` from the definitions; + k·Δh."""
    rows, cols = passable.shape
    src, dst, wts = [], [], []
    for r in range(rows):
        for c in range(cols):
            if not passable[r, c]:
                continue
            for dc, dr in stencil(size).tolist():
                r2, c2 = r + dr, c + dc
                if not (0 <= r2 < rows and 0 <= c2 < cols) or not passable[r2, c2]:
                    continue
                g = jac @ np.array([dc, dr], float)
                length = math.hypot(*g)
                u = g / length
                if rule == "origin":
                    w = length * cost_per_metre(r, c, u)
                else:
                    w, blocked = 0.0, False
                    for drr, dcc, frac in offset_cells(dc, dr):
                        rr, cc = r + drr, c + dcc
                        if frac <= 1e-12:
                            continue
                        if not passable[rr, cc]:
                            blocked = True
                        else:
                            w += frac * length * cost_per_metre(rr, cc, u)
                    if blocked:
                        continue
                if heights is not None:
                    w += k * (heights[r2, c2] - heights[r, c])
                src.append(r * cols + c)
                dst.append(r2 * cols + c2)
                wts.append(w if w != 0 else 1e-300)  # scipy drops explicit zeros
    n = rows * cols
    return csr_matrix((wts, (src, dst)), shape=(n, n))


def oracle_distances(graph, start, shape):
    return bellman_ford(graph, indices=start[0] * shape[1] + start[1]).reshape(shape)


def assert_costs_match(engine, oracle, rtol=1e-9):
    assert np.array_equal(np.isfinite(engine), np.isfinite(oracle))
    finite = np.isfinite(oracle)
    scale = max(1.0, float(np.abs(oracle[finite]).max()))
    np.testing.assert_allclose(engine[finite], oracle[finite], rtol=rtol, atol=rtol * scale)


def part_tensors(kind, lam, az):
    """Per-cell tensors by the paper's construction, one call per cell."""
    return [tensor(kind, pair, a) for pair, a in zip(np.atleast_2d(lam), np.atleast_1d(az))]


# -- per-cell azimuth rasters ----------------------------------------------------------------------

FIXED = """
units:
  - {value: 1, name: road, anisotropy: strong, eigenvalues: [5, -0.5], azimuth: 37.3}
  - {value: 2, name: furrows, anisotropy: weak, eigenvalues: [4, 9.5], azimuth: 101.7}
  - {value: 3, name: current, anisotropy: strong, costs: [3.1, 1.4], azimuth: 250.9}
  - {value: 4, name: rock, impassable: true}
"""
PER_CELL = """
rasters: {az: az.tif}
units:
  - {value: 1, name: road, anisotropy: strong, eigenvalues: [5, -0.5], azimuth: {raster: az}}
  - {value: 2, name: furrows, anisotropy: weak, eigenvalues: [4, 9.5], azimuth: {raster: az}}
  - {value: 3, name: current, anisotropy: strong, costs: [3.1, 1.4], azimuth: {raster: az}}
  - {value: 4, name: rock, impassable: true}
"""


def blocky_labels(rng, shape, block=4, values=(1, 2, 3), rock=0.08):
    coarse = rng.choice(values, size=(shape[0] // block + 1, shape[1] // block + 1))
    labels = np.kron(coarse, np.ones((block, block), int))[:shape[0], :shape[1]]
    labels[rng.random(shape) < rock] = 4
    labels[0, 0] = labels[-1, -1] = labels[0, -1] = 1
    return labels


def many_units(rng, n=12):
    """``n`` units of random kinds, eigenvalues and azimuths (no unit gains on its own)."""
    specs = []
    for value in range(1, n + 1):
        kind = ("weak", "strong")[value % 2]
        big = float(rng.uniform(2, 30))
        other = float(rng.uniform(0.5, 30) if kind == "weak" else rng.uniform(-0.3, 1) * big)
        specs.append((value, kind, (big, other), float(rng.uniform(0, 360))))
    return specs


def many_units_legend(specs, per_cell: bool) -> str:
    lines = ["rasters: {az: az.tif}", "units:"] if per_cell else ["units:"]
    for value, kind, (a, b), az in specs:
        azimuth = "{raster: az}" if per_cell else repr(az)
        lines.append(f"  - {{value: {value}, name: u{value}, anisotropy: {kind}, "
                     f"eigenvalues: [{a!r}, {b!r}], azimuth: {azimuth}}}")
    lines.append(f"  - {{value: {len(specs) + 1}, name: rock, impassable: true}}")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("neighbourhood, edge_cost", [(8, "segment"), (32, "segment"),
                                                      (16, "origin")])
@pytest.mark.slow
def test_orientation_raster_equals_fixed_azimuths(neighbourhood, edge_cost):
    """Every cell a random one of 12 units (no exact ties between different paths)."""
    rng = np.random.default_rng(7)
    specs = many_units(rng)
    shape = (30, 37)
    labels = rng.integers(1, len(specs) + 1, shape)
    labels[rng.random(shape) < 0.08] = len(specs) + 1
    labels[0, 0] = labels[-1, -1] = labels[0, -1] = labels[17, 4] = 1
    azimuths = np.array([np.nan] + [az for *_, az in specs] + [np.nan])
    transform = Affine(10, 0, 0, 0, -7, 0)
    fixed = compile_field(labels, parse_legend(many_units_legend(specs, False)),
                          transform=transform)
    per_cell = compile_terrain_field(labels, parse_legend(many_units_legend(specs, True)),
                                     transform=transform, rasters={"az": azimuths[labels]})
    assert fixed.coefficients is None and per_cell.coefficients is not None
    goals = [(29, 36), (0, 36), (17, 4)]
    results = []
    for field in (fixed, per_cell):
        # the graph engines agree (terrain fields keep F: compared without relaxation)
        planner = Planner(field, neighbourhood=neighbourhood, edge_cost=edge_cost,
                          relax=False, refine=False)
        results.append((planner.method, planner.cost_to_go((0, 0)).cost,
                        planner.plan((0, 0), goals).paths))
    (m1, c1, p1), (m2, c2, p2) = results
    assert m1 == m2
    assert_costs_match(c2, c1, rtol=1e-12)
    for a, b in zip(p1, p2):
        assert a.cost == pytest.approx(b.cost, rel=1e-12)
        assert np.array_equal(a.cells, b.cells)
        assert a.per_unit.keys() == b.per_unit.keys()


def test_per_cell_azimuth_raster_against_scipy():
    rng = np.random.default_rng(11)
    shape = (11, 13)
    labels = blocky_labels(rng, shape, block=3)
    az = rng.uniform(0, 360, shape)
    jac = np.array([[8.0, 0.0], [0.0, -5.0]])
    field = compile_terrain_field(labels, legend_of(PER_CELL.replace("[5, -0.5]", "[9, 1]")),
                                  transform=Affine(8, 0, 0, 0, -5, 0), rasters={"az": az})
    kinds = {1: ("strong", (9, 1)), 2: ("weak", (4, 9.5)), 3: ("strong", (3.1**2, 1.4**2))}
    matrices = {(r, c): tensor(*kinds[labels[r, c]], az[r, c])
                for r in range(shape[0]) for c in range(shape[1]) if labels[r, c] != 4}

    def cost(r, c, u):
        return float(cost_per_length(kinds[labels[r, c]][0], matrices[r, c], u))

    for size, rule in ((8, "segment"), (16, "segment"), (16, "origin")):
        graph = oracle_graph(cost, labels != 4, jac, size, rule)
        expected = oracle_distances(graph, (0, 0), shape)
        got = Planner(field, neighbourhood=size, edge_cost=rule).cost_to_go((0, 0)).cost
        assert_costs_match(got, expected)


@pytest.mark.slow
def test_per_cell_gains_against_scipy_loops_included():
    """Strong units with gains on random orientations: the same optimum, or both find a loop."""
    outcomes = set()
    for labels, az, field in gains_maps(100, (5, -1.6)):
        kinds = {1: ("strong", (5, -1.6)), 2: ("weak", (4, 9.5))}
        shape = labels.shape

        def cost(r, c, u):
            kind, lam = kinds[labels[r, c]]
            return float(cost_per_length(kind, tensor(kind, lam, az[r, c]), u))

        graph = oracle_graph(cost, labels != 4, np.array([[1.0, 0], [0, -1.0]]), 16, "segment")
        planner = Planner(field, neighbourhood=16, relax=False)  # F (F**: test_cell_envelope)
        outcomes.add(match_or_loop(planner, graph, shape))
    assert outcomes == {"loop", "optimum"}  # both cases were exercised


def gains_maps(seed, lam, count=6, shape=(9, 10)):
    """``(labels, azimuths, field)`` of ``count`` maps of 2 × 2 blocks of PER_CELL's strong unit
    (eigenvalues ``lam``, gains) and its weak one, on random azimuths per cell."""
    for i in range(count):
        rng = np.random.default_rng(seed + i)
        labels = blocky_labels(rng, shape, block=2, values=(1, 2))
        az = rng.uniform(0, 360, shape)
        legend = legend_of(PER_CELL.replace("[5, -0.5]", f"[{lam[0]!r}, {lam[1]!r}]"))
        yield labels, az, compile_terrain_field(labels, legend, rasters={"az": az})


def match_or_loop(planner, graph, shape, rtol=1e-9) -> str:
    """The planner's costs from (0, 0) equal the oracle graph's (``"optimum"``), or both find a
    negative loop (``"loop"``)."""
    try:
        expected = oracle_distances(graph, (0, 0), shape)
    except NegativeCycleError:
        with pytest.raises(NegativeLoopError):
            planner.cost_to_go((0, 0))
        return "loop"
    assert_costs_match(planner.cost_to_go((0, 0)).cost, expected, rtol=rtol)
    return "optimum"


# -- mixed units -----------------------------------------------------------------------------------

MIXED = DEM + """
units:
  - value: 1
    name: ploughed hillside
    anisotropy: mixed
    weak: {eigenvalues: [1.5, 6], azimuth: 20}
    strong: {eigenvalues: [9, -3], azimuth: uphill}
  - {value: 2, name: meadow, anisotropy: strong, eigenvalues: {function: tobler},
     azimuth: uphill}
  - {value: 3, name: rock, impassable: true}
"""


def smooth_dem(rng, shape, relief=40.0, bumps=5):
    rows, cols = np.mgrid[0:shape[0], 0:shape[1]].astype(float)
    z = np.zeros(shape)
    for _ in range(bumps):
        r0, c0 = rng.uniform(0, shape[0]), rng.uniform(0, shape[1])
        width = rng.uniform(2, 5)
        z += rng.uniform(-1, 1) * relief * np.exp(-((rows - r0) ** 2 + (cols - c0) ** 2)
                                                  / (2 * width * width))
    return z + 0.8 * cols  # a regional tilt


def test_mixed_cost_is_the_sum_of_its_two_parts():
    """Per direction: weak norm + strong skew-norm, from the tensors, independently."""
    rng = np.random.default_rng(3)
    shape = (7, 8)
    dem = smooth_dem(rng, shape)
    transform = Affine(5, 0, 0, 0, -5, 0)
    field = compile_terrain_field(np.ones(shape, int), legend_of(MIXED), transform=transform,
                                  dem=dem)
    _, uphill = slope_aspect(dem, transform)
    weak = tensor("weak", (1.5, 6), 20)
    for r, c in [(0, 0), (3, 4), (6, 7), (2, 5)]:
        strong = tensor("strong", (9, -3), uphill[r, c])
        for angle in np.linspace(0, 2 * np.pi, 37):
            u = np.array([math.cos(angle), math.sin(angle)])
            expected = cost_per_length("weak", weak, u) + cost_per_length("strong", strong, u)
            got = cell_cost_per_length(field.coefficients, r, c, u[0], u[1])
            assert got == pytest.approx(float(expected), rel=1e-12, abs=1e-12)


@pytest.mark.slow
def test_mixed_units_against_scipy():
    rng = np.random.default_rng(5)
    shape = (10, 12)
    dem = smooth_dem(rng, shape)
    labels = blocky_labels(rng, shape, block=3, values=(1, 2), rock=0.05)
    labels[labels == 4] = 3
    jac = np.array([[6.0, 0.0], [0.0, -9.0]])
    field = compile_terrain_field(labels, legend_of(MIXED), transform=Affine(6, 0, 0, 0, -9, 0),
                                  dem=dem)
    slope, uphill = slope_aspect(dem, Affine(6, 0, 0, 0, -9, 0))
    weak = tensor("weak", (1.5, 6), 20)

    def cost(r, c, u):
        if labels[r, c] == 1:
            return float(cost_per_length("weak", weak, u)
                         + cost_per_length("strong", tensor("strong", (9, -3), uphill[r, c]), u))
        return float(cost_per_length("strong", tobler_tensor(slope[r, c], uphill[r, c]), u))

    for size, rule in ((8, "segment"), (16, "origin")):
        expected = oracle_distances(oracle_graph(cost, labels != 3, jac, size, rule), (0, 0), shape)
        got = Planner(field, neighbourhood=size, edge_cost=rule).cost_to_go((0, 0)).cost
        assert_costs_match(got, expected)


def tobler_tensor(slope_deg, uphill_deg, flat_cost=1.0):
    """A strong tensor oriented uphill with Tobler's squared relative costs, from the formula."""
    t = math.tan(math.radians(slope_deg))
    v0 = 6 * math.exp(-3.5 * 0.05)
    up, down = v0 / (6 * math.exp(-3.5 * abs(t + 0.05))), v0 / (6 * math.exp(-3.5 * abs(-t + 0.05)))
    return tensor("strong", ((flat_cost * up) ** 2, (flat_cost * down) ** 2), uphill_deg)


# -- the descent gain ------------------------------------------------------------------------------

GAIN = """
terrain: {dem: dem.tif, gain_per_metre_of_descent: 12}
units:
  - {value: 1, name: hill, anisotropy: strong, eigenvalues: {function: tobler},
     azimuth: uphill, max_slope: 80}
  - {value: 2, name: grass, anisotropy: isotropic, cost: 1.3}
  - value: 3
    name: ploughed hillside
    anisotropy: mixed
    weak: {costs: [0.5, 1.5], azimuth: 75}
    strong: {eigenvalues: {function: tobler}, azimuth: uphill}
  - {value: 4, name: rock, impassable: true}
"""


def gain_map(seed, shape=(12, 14)):
    rng = np.random.default_rng(seed)
    dem = smooth_dem(rng, shape, relief=60.0)
    labels = blocky_labels(rng, shape, block=3, values=(1, 2, 3), rock=0.06)
    return labels, dem


@pytest.mark.parametrize("seed, size, rule", [(21, 8, "segment"), (22, 16, "segment"),
                                              (23, 16, "origin")])
@pytest.mark.slow
def test_descent_gain_against_scipy_never_a_loop(seed, size, rule):
    labels, dem = gain_map(seed)
    transform = Affine(10, 0, 0, 0, -7, 0)
    jac = np.array([[10.0, 0.0], [0.0, -7.0]])
    legend = legend_of(GAIN)
    field = compile_terrain_field(labels, legend, transform=transform, dem=dem)
    assert field.descent_gain == 12.0 and np.array_equal(field.heights, dem)
    slope, uphill = slope_aspect(dem, transform)
    weak = tensor("weak", (0.25, 2.25), 75)

    def cost(r, c, u):
        value = labels[r, c]
        if value == 2:
            return 1.3
        strong = float(cost_per_length("strong", tobler_tensor(slope[r, c], uphill[r, c]), u))
        return strong + (float(cost_per_length("weak", weak, u)) if value == 3 else 0.0)

    graph = oracle_graph(cost, labels != 4, jac, size, rule, heights=dem, k=12.0)
    assert (graph.data < 0).sum() > 0.1 * graph.nnz          # plenty of negative arcs
    planner = Planner(field, neighbourhood=size, edge_cost=rule)
    assert planner.find_negative_loop() is None
    for start in [(0, 0), (11, 13), (5, 6)]:
        if labels[start] == 4:
            continue
        expected = oracle_distances(graph, start, labels.shape)   # no NegativeCycleError
        assert_costs_match(planner.cost_to_go(start).cost, expected)


def test_descent_gain_changes_costs_not_paths():
    labels, dem = gain_map(31)
    with_gain = compile_terrain_field(labels, legend_of(GAIN), dem=dem)
    without = compile_terrain_field(labels, legend_of(GAIN.replace(
        "gain_per_metre_of_descent: 12", "gain_per_metre_of_descent: 0")), dem=dem)
    assert without.descent_gain == 0.0
    start, goal = (0, 0), (11, 13)
    a = Planner(with_gain).plan(start, [goal]).paths[0]
    b = Planner(without).plan(start, [goal]).paths[0]
    assert np.array_equal(a.cells, b.cells)
    assert a.elevation_cost == pytest.approx(12.0 * (dem[goal] - dem[start]))
    assert a.cost == pytest.approx(b.cost + a.elevation_cost, rel=1e-12)


# -- the geographic DEM ----------------------------------------------------------------------------

def test_geographic_dem_matches_its_projected_equivalent():
    step = 1 / 1200  # 3″
    rows, cols = 48, 60
    lat0 = 36.7
    geographic = Affine(step, 0, -84.4, 0, -step, lat0)
    lat_c = lat0 - rows / 2 * step
    per_lon, per_lat = metres_per_degree(lat_c)
    projected = Affine(per_lon * step, 0, 700000, 0, -per_lat * step, 4060000)
    rng = np.random.default_rng(41)
    dem = 4.0 * smooth_dem(rng, (rows, cols), relief=30.0, bumps=8)
    labels = blocky_labels(rng, (rows, cols), block=6, values=(1, 2, 3), rock=0.0)
    legend = legend_of(GAIN.replace("gain_per_metre_of_descent: 12", "gain_per_metre_of_descent: 3"))
    fields = [compile_terrain_field(labels, legend, transform=geographic, crs=CRS.from_epsg(4326),
                                    dem=dem),
              compile_terrain_field(labels, legend, transform=projected, crs=CRS.from_epsg(32616),
                                    dem=dem)]
    assert len(fields[0].jacobians) == rows and fields[1].uniform
    slopes = [slope_aspect(dem, t, CRS.from_epsg(e)) for t, e in ((geographic, 4326),
                                                                   (projected, 32616))]
    np.testing.assert_allclose(slopes[0][0], slopes[1][0], rtol=5e-3, atol=1e-3)
    goals = [(rows - 1, cols - 1), (0, cols - 1), (rows - 1, 0)]
    paths = [Planner(f, neighbourhood=16).plan((0, 0), goals).paths for f in fields]
    for geo, proj in zip(*paths):
        assert geo.cost == pytest.approx(proj.cost, rel=0.01)
        assert geo.length == pytest.approx(proj.length, rel=0.01)


# -- compilation ---------------------------------------------------------------------------------

def test_legend_without_terrain_features_compiles_exactly_as_compile_field():
    labels = np.array([[1, 1, 2], [2, 1, 1]])
    legend = legend_of("""
        terrain: {dem: dem.tif}
        units:
          - {value: 1, name: a, anisotropy: strong, eigenvalues: [5, -3], azimuth: 45}
          - {value: 2, name: b, anisotropy: isotropic, eigenvalue: 2}
        """)
    a = compile_field(labels, legend)
    b = compile_terrain_field(labels, legend, dem=np.zeros((2, 3)))
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        assert (np.array_equal(x, y) if isinstance(x, np.ndarray) else x == y), f.name
    assert b.coefficients is None and b.heights is None


def test_fixed_units_get_coefficients_when_another_unit_varies():
    legend = legend_of("""
        terrain: {dem: dem.tif}
        units:
          - {value: 1, name: road, anisotropy: strong, eigenvalues: [5, -3], azimuth: 45}
          - {value: 2, name: field, anisotropy: weak, eigenvalues: [4, 9], azimuth: 30}
          - {value: 3, name: grass, anisotropy: isotropic, eigenvalue: 2}
          - {value: 4, name: hill, anisotropy: strong, eigenvalues: {function: tobler},
             azimuth: uphill}
        """)
    field = compile_terrain_field(np.array([[1, 2, 3, 4]]), legend, dem=np.zeros((1, 4)))
    road = tensor("strong", (5, -3), 45)
    np.testing.assert_allclose(field.coefficients[0, 0], [0, 0, 0, (road[0, 0] + road[1, 1]) / 2,
                                                          (road[0, 0] - road[1, 1]) / 2, road[0, 1]],
                               atol=1e-12)
    w = tensor("weak", (4, 9), 30)
    np.testing.assert_allclose(field.coefficients[0, 1], [w[0, 0], w[0, 1], w[1, 1], 0, 0, 0],
                               atol=1e-12)
    np.testing.assert_allclose(field.coefficients[0, 2], [2, 0, 2, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(field.coefficients[0, 3], [0, 0, 0, 1, 0, 0], atol=1e-12)  # flat


def test_max_slope_and_missing_elevations_become_impassable():
    legend = legend_of("""
        terrain: {dem: dem.tif}
        units:
          - {value: 1, name: hill, anisotropy: strong, eigenvalues: {function: tobler},
             azimuth: uphill, max_slope: 30}
          - {value: 2, name: grass, anisotropy: isotropic, eigenvalue: 1}
          - {value: 3, name: lake, impassable: true}
        """)
    dem = np.zeros((4, 6))
    dem[:, 3:] = 100.0 * np.arange(3)[None, :]  # a cliff in the east
    dem[0, 0] = np.nan
    labels = np.array([[1, 1, 2, 1, 1, 1], [1, 1, 2, 1, 3, 1], [2, 2, 2, 1, 1, 1],
                       [1, 1, 1, 1, 1, 2]])
    field = compile_terrain_field(labels, legend, dem=dem)
    assert field.names[-2:] == (TOO_STEEP, NO_ELEVATION)
    names = np.array(field.names)[field.unit_index]
    assert names[0, 0] == NO_ELEVATION                      # the hill needs the DEM there
    assert names[1, 4] == "lake" and names[3, 5] == "grass"  # grass has no max_slope
    slope, _ = slope_aspect(dem)
    steep = (labels == 1) & (slope > 30)
    assert (names[steep] == TOO_STEEP).all() and steep.sum() >= 6
    assert not field.passable[-2:].any() and field.present[-2:].all()
    assert (field.coefficients[names == TOO_STEEP] == 0).all()
    with pytest.raises(InputError, match="impassable 'too steep'"):
        field.check_cell((0, 4))


def test_a_descent_gain_needs_elevation_everywhere():
    legend = legend_of(GAIN)
    dem = np.ones((3, 3))
    dem[1, 1] = np.nan
    field = compile_terrain_field(np.full((3, 3), 2), legend, dem=dem)
    assert field.names[field.unit_index[1, 1]] == NO_ELEVATION
    assert field.heights[1, 1] == 0.0
    cost = Planner(field, neighbourhood=8).cost_to_go((0, 0)).cost
    assert np.isinf(cost[1, 1]) and np.isfinite(np.delete(cost.ravel(), 4)).all()


def test_per_cell_loop_check_reports_the_first_offending_cell():
    legend = legend_of("""
        terrain: {dem: dem.tif}
        units:
          - {value: 1, name: hill, anisotropy: strong, azimuth: uphill,
             eigenvalues: {slope_table: [[0, [1, 1]], [40, [4, -2]]]}}
        """)
    # parsing checks the entries; a table built by hand can still hold a gaining entry
    bad = SlopeTable((0.0, 40.0), ((1.0, 1.0), (4.0, -3.0)))
    legend = dataclasses.replace(legend, units=(dataclasses.replace(legend.units[0],
                                                                    slope_model=bad),))
    dem = np.zeros((3, 4))
    dem[:, 2:] = [[0, 10], [0, 10], [0, 10]]
    with pytest.raises(InputError, match=r"unit 'hill' at cell \(col 2, row 0\).*-0\.75") as err:
        compile_terrain_field(np.ones((3, 4), int), legend, dem=dem)
    assert "negative cost" in str(err.value)


def test_rasters_must_be_given_and_on_the_grid():
    legend = legend_of(PER_CELL)
    labels = np.ones((3, 4), int)
    with pytest.raises(InputError, match="raster 'az', which was not given"):
        compile_terrain_field(labels, legend)
    with pytest.raises(InputError, match=r"raster 'az' has shape \(4, 3\)"):
        compile_terrain_field(labels, legend, rasters={"az": np.zeros((4, 3))})
    az = np.zeros((3, 4))
    az[2, 1] = np.nan
    with pytest.raises(InputError, match=r"no value at cell \(col 1, row 2\) of unit 'road'"):
        compile_terrain_field(labels, legend, rasters={"az": az})
    # a raster only units absent from the map use is not needed
    compile_terrain_field(np.full((3, 4), 4).astype(int) - np.eye(3, 4, dtype=int) * 2,
                          legend_of(PER_CELL.replace("{raster: az}}\n  - {value: 2", "0}\n  - {value: 2")
                                    ), rasters={"az": az})
    with pytest.raises(InputError, match="needs a DEM"):
        compile_terrain_field(labels, legend_of(GAIN))


# -- files ---------------------------------------------------------------------------------------

def write_tif(path, array, transform, crs="EPSG:32632", nodata=None):
    write_raster(path, array, crs=crs, transform=transform, nodata=nodata)


def test_load_terrain_field_reads_the_legends_rasters(tmp_path):
    transform = Affine(10, 0, 640000, 0, -10, 4930000)
    labels = np.ones((6, 8), np.uint8)
    labels[:, 4:] = 2
    write_tif(tmp_path / "map.tif", labels, transform)
    rng = np.random.default_rng(0)
    dem = smooth_dem(rng, (6, 8)).astype(np.float32)
    dem[5, 7] = -9999
    write_tif(tmp_path / "dem.tif", dem, transform, nodata=-9999)
    az = np.full((6, 8), 33.0, np.float32)
    write_tif(tmp_path / "furrows.tif", az, transform)
    (tmp_path / "legend.yaml").write_text(textwrap.dedent("""\
        rasters: {furrows: furrows.tif}
        terrain: {dem: dem.tif, gain_per_metre_of_descent: 1}
        units:
          - {value: 1, name: field, anisotropy: weak, eigenvalues: [4, 9],
             azimuth: {raster: furrows}}
          - {value: 2, name: hill, anisotropy: strong, eigenvalues: {function: tobler},
             azimuth: uphill}
        """), encoding="utf-8")
    legend = load_legend(tmp_path / "legend.yaml")
    field = load_terrain_field(tmp_path / "map.tif", legend)
    assert field.names[field.unit_index[5, 7]] == NO_ELEVATION
    np.testing.assert_allclose(field.heights[0, :4], dem[0, :4].astype(float))
    w = tensor("weak", (4, 9), 33)
    np.testing.assert_allclose(field.coefficients[2, 1, :3], [w[0, 0], w[0, 1], w[1, 1]],
                               rtol=1e-6)
    # overrides: another azimuth raster, another DEM
    write_tif(tmp_path / "other.tif", np.full((6, 8), 120.0, np.float32), transform)
    write_tif(tmp_path / "flat.tif", np.zeros((6, 8), np.float32), transform)
    other = load_terrain_field(tmp_path / "map.tif", legend,
                               rasters={"furrows": tmp_path / "other.tif"},
                               dem=str(tmp_path / "flat.tif"))
    w = tensor("weak", (4, 9), 120)
    np.testing.assert_allclose(other.coefficients[2, 1, :3], [w[0, 0], w[0, 1], w[1, 1]], rtol=1e-6)
    assert NO_ELEVATION not in other.names
    with pytest.raises(InputError, match="declares no raster 'nope'"):
        load_terrain_field(tmp_path / "map.tif", legend, rasters={"nope": "x.tif"})


@pytest.mark.parametrize("problem, words", [
    ("shape", "is 7×6 cells, the label raster"),
    ("transform", "transform (10, 0, 640010"),
    ("crs", "CRS EPSG:32633 differs"),
    ("missing", "no such file (the DEM)"),
])
def test_auxiliary_rasters_on_another_grid_are_refused(tmp_path, problem, words):
    transform = Affine(10, 0, 640000, 0, -10, 4930000)
    write_tif(tmp_path / "map.tif", np.ones((6, 8), np.uint8), transform)
    dem, dem_transform, crs = np.zeros((6, 8), np.float32), transform, "EPSG:32632"
    if problem == "shape":
        dem = np.zeros((6, 7), np.float32)
    elif problem == "transform":
        dem_transform = Affine(10, 0, 640010, 0, -10, 4930000)
    elif problem == "crs":
        crs = "EPSG:32633"
    if problem != "missing":
        write_tif(tmp_path / "dem.tif", dem, dem_transform, crs=crs)
    legend = legend_of("""
        terrain: {dem: dem.tif}
        units:
          - {value: 1, name: hill, anisotropy: strong, eigenvalues: {function: tobler},
             azimuth: uphill}
        """, str(tmp_path / "legend.yaml"))
    with pytest.raises(InputError) as caught:
        load_terrain_field(tmp_path / "map.tif", legend)
    assert str(tmp_path / "dem.tif") in str(caught.value) and words in str(caught.value)


def test_dem_override_for_a_legend_without_dem_is_refused(tmp_path):
    write_tif(tmp_path / "map.tif", np.ones((3, 3), np.uint8), Affine(10, 0, 0, 0, -10, 0))
    legend = legend_of("units: [{value: 1, name: a, anisotropy: isotropic, eigenvalue: 1}]")
    with pytest.raises(InputError, match="uses no DEM"):
        load_terrain_field(tmp_path / "map.tif", legend, dem="dem.tif")
    field = load_terrain_field(tmp_path / "map.tif", legend)
    assert field.coefficients is None


# -- the command line and the sample map ---------------------------------------------------------

SAMPLE = __import__("pathlib").Path(__file__).resolve().parents[1] / "sample_maps" / "jacksboro"


def cli_run(*args):
    from click.testing import CliRunner

    from anisonav.cli.main import cli

    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


@pytest.mark.skipif(not (SAMPLE / "jacksboro.tif").exists(), reason="sample map not generated")
@pytest.mark.slow
def test_sample_map_plans_across_the_fault_with_and_without_the_cli(tmp_path):
    legend = load_legend(SAMPLE / "legend.yaml")
    field = load_terrain_field(SAMPLE / "jacksboro.tif", legend)
    assert field.coefficients is not None and field.descent_gain == 8.0
    assert len(field.jacobians) == field.shape[0]                     # geographic: per row
    assert TOO_STEEP in field.names
    queries = yaml.safe_load((SAMPLE / "queries.yaml").read_text("utf-8"))["queries"]
    planner = Planner(field)
    for query in queries:
        (c0, r0), (c1, r1) = query["start"], query["goal"]
        path = planner.plan((r0, c0), [(r1, c1)]).paths[0]
        assert path.elevation_cost == pytest.approx(8.0 * (field.heights[r1, c1]
                                                           - field.heights[r0, c0]))
        if query["name"] == "plateau-valley":
            expected = path.cost
    out = tmp_path / "p.geojson"
    result = cli_run("plan", SAMPLE / "jacksboro.tif", "--legend", SAMPLE / "legend.yaml",
                     "--pixel", "--start", "60,120", "--goal", "360,250", "-o", out)
    assert result.exit_code == 0, result.output
    feature = __import__("json").loads(out.read_text())["features"][0]
    assert feature["properties"]["cost"] == pytest.approx(expected, rel=1e-12)


def test_cli_dem_and_raster_options(tmp_path):
    transform = Affine(10, 0, 640000, 0, -10, 4930000)
    labels = np.ones((8, 10), np.uint8)
    labels[:, 5:] = 2
    write_tif(tmp_path / "map.tif", labels, transform, nodata=255)
    cols = np.arange(10, dtype=np.float32)[None, :] + np.zeros((8, 1), np.float32)
    write_tif(tmp_path / "dem.tif", 3.0 * cols, transform)
    write_tif(tmp_path / "steep.tif", 30.0 * cols, transform)
    write_tif(tmp_path / "az.tif", np.full((8, 10), 90.0, np.float32), transform)
    write_tif(tmp_path / "small.tif", np.zeros((4, 4), np.float32), transform)
    (tmp_path / "legend.yaml").write_text(textwrap.dedent("""\
        rasters: {furrows: az.tif}
        terrain: {dem: dem.tif, gain_per_metre_of_descent: 1}
        units:
          - {value: 1, name: field, anisotropy: weak, eigenvalues: [1, 4],
             azimuth: {raster: furrows}}
          - {value: 2, name: hill, anisotropy: strong, eigenvalues: {function: tobler},
             azimuth: uphill, max_slope: 45}
        """), encoding="utf-8")
    base = ["plan", tmp_path / "map.tif", "--legend", tmp_path / "legend.yaml", "--pixel",
            "--start", "0,0", "--goal", "9,7", "-o"]

    def cost(*extra):
        out = tmp_path / "out.geojson"
        result = cli_run(*base, out, *extra)
        assert result.exit_code == 0, result.output
        return __import__("json").loads(out.read_text())["features"][0]["properties"]["cost"]

    plain = cost()
    assert plain == pytest.approx(Planner(load_terrain_field(
        tmp_path / "map.tif", load_legend(tmp_path / "legend.yaml"))).plan(
        (0, 0), [(7, 9)]).paths[0].cost, rel=1e-12)
    assert cost("--raster", f"furrows={tmp_path / 'az.tif'}") == plain
    assert cost("--raster", f"furrows={tmp_path / 'dem.tif'}") != plain  # azimuths 0..27°
    assert cost("--dem", tmp_path / "dem.tif") == plain
    result = cli_run(*base, tmp_path / "x.geojson", "--dem", tmp_path / "steep.tif")  # 71.6°
    assert result.exit_code == 2 and "in impassable unit 'too steep'" in result.output
    for extra, words in (
        (("--raster", "nope=a.tif"), "declares no raster 'nope'"),
        (("--raster", "furrows"), "expected NAME=PATH"),
        (("--raster", f"furrows={tmp_path / 'small.tif'}"), "must be on the same grid"),
        (("--dem", tmp_path / "absent.tif"), "no such file (the DEM)"),
    ):
        result = cli_run(*base, tmp_path / "x.geojson", *extra)
        assert result.exit_code == 2 and words in result.output, result.output
    assert not (tmp_path / "x.geojson").exists()
