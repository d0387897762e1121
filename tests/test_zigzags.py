"""Switchbacks of a mixed unit (one segment of its F**), of per-cell strong cells (each cell's
own F**) and driven vertex by vertex where the tables keep F (--no-relax, mixed per-cell units).

The oracle for a uniform mixed unit is its lower convex envelope F** computed here by brute
force over pairs of directions (a·F(u1) + b·F(u2) with a·u1 + b·u2 the net direction), from the
unit's closed form; the chord's cost is F along the chord times its length.
"""
from __future__ import annotations

import json
import math

import affine
import numpy as np
import pytest
from click.testing import CliRunner
from conftest import write_raster
from test_terrain import legend_of

from anisonav import Planner
from anisonav.cli.main import cli
from anisonav.field import compile_field
from anisonav.terrain import compile_terrain_field

CELL = 10.0
TRANSFORM = affine.Affine(CELL, 0, 0, 0, -CELL, 0)
# weak part: isotropic 1 per metre; strong part along north: F = s(1 + 4·u_north)
MIXED = """
units:
  - value: 1
    name: ploughed slope
    anisotropy: mixed
    weak: {eigenvalues: [1, 1], azimuth: 0}
    strong: {eigenvalues: [5, -3], azimuth: 0}
  - {value: 2, name: rock, impassable: true}
"""
WEAK = """
units:
  - {value: 1, name: field, anisotropy: weak, eigenvalues: [1, 4], azimuth: 30}
  - {value: 2, name: rock, impassable: true}
"""
STRONG = "units: [{value: 1, name: road, anisotropy: strong, eigenvalues: [5, -3], azimuth: 0}]"


def mixed_cost(theta):
    """F of the mixed unit along the ground angle theta (radians counter-clockwise from east)."""
    f = 1.0 + 4.0 * np.sin(theta)
    return 1.0 + np.sign(f) * np.sqrt(np.abs(f))


def envelope_east():
    """``(F**, azimuth of each leg)`` of the mixed unit towards the east, by brute force."""
    theta = np.radians(np.arange(0.0, 360.0, 0.04))
    up, down = theta[np.sin(theta) > 0], theta[np.sin(theta) < 0]
    t1, t2 = np.meshgrid(up, down, indexing="ij")
    det = np.cos(t1) * np.sin(t2) - np.sin(t1) * np.cos(t2)
    with np.errstate(divide="ignore", invalid="ignore"):  # parallel pairs: no combination
        a, b = np.sin(t2) / det, -np.sin(t1) / det  # a·u1 + b·u2 = east
        cost = np.where((a >= 0) & (b >= 0), a * mixed_cost(t1) + b * mixed_cost(t2), np.inf)
    i, j = np.unravel_index(np.argmin(cost), cost.shape)
    return float(cost[i, j]), sorted((90.0 - np.degrees([t1[i, j], t2[i, j]])) % 360.0)


def plan(legend_text, labels, start, goal, **options):
    legend = legend_of(legend_text)
    if legend.needs_terrain:
        field = compile_terrain_field(labels, legend, transform=TRANSFORM)
    else:
        field = compile_field(labels, legend, transform=TRANSFORM)
    return Planner(field, 32, **options).plan(start, [goal]).paths[0]


def test_mixed_unit_zigzag_is_reported_at_its_envelope():
    path = plan(MIXED, np.ones((30, 60), int), (15, 5), (15, 50))
    envelope, legs = envelope_east()
    progress = 45 * CELL
    assert envelope < mixed_cost(0.0) - 0.5  # the zig-zag pays: F** 1.418 where F is 2
    assert path.cost == pytest.approx(envelope * progress, rel=1e-4)
    [switchback] = path.switchbacks
    assert (switchback.first_vertex, switchback.last_vertex) == (0, len(path.xy) - 1)
    np.testing.assert_allclose(sorted(switchback.azimuths), legs, atol=0.2)
    assert switchback.saved == pytest.approx(mixed_cost(0.0) * progress - path.cost, rel=1e-9)
    assert sum(switchback.shares) == pytest.approx(1.0)


def test_a_convex_direction_of_the_mixed_unit_has_none():
    """North is F's minimum direction up to the envelope: the path runs straight, no report."""
    path = plan(MIXED, np.ones((60, 30), int), (50, 15), (5, 15))
    assert len(path.xy) == 2 and path.switchbacks == ()


def test_unrelaxed_strong_unit_reports_the_relaxed_switchback():
    """The same stretch two ways: driven explicitly with F, and one relaxed segment of F**."""
    labels = np.ones((30, 60), int)
    driven = plan(STRONG, labels, (15, 5), (15, 50), relax=False)
    relaxed = plan(STRONG, labels, (15, 5), (15, 50), relax=True)
    [explicit], [envelope] = driven.switchbacks, relaxed.switchbacks
    assert len(driven.xy) > 3 and len(relaxed.xy) == 2
    np.testing.assert_allclose(sorted(explicit.azimuths), sorted(envelope.azimuths), atol=0.01)
    np.testing.assert_allclose(sorted(explicit.shares), sorted(envelope.shares), atol=1e-4)
    assert explicit.saved == pytest.approx(envelope.saved, rel=1e-6)


def test_a_detour_around_rock_is_no_switchback():
    """Left and right turns around an obstacle (a convex unit, F kept): not a zig-zag."""
    labels = np.ones((60, 40), int)
    labels[20:24, 5:35] = 2
    path = plan(WEAK, labels, (55, 20), (5, 20), relax=False)
    assert len(path.xy) > 3
    assert path.switchbacks == ()


def test_a_detour_through_cheaper_ground_is_no_switchback():
    """Per-cell friction, a cheap lane beside the chord: the path bends out to it and back (a
    saving against the chord), but each cell's cost is isotropic, so there is no switchback."""
    legend = """
        rasters: {speed: speed.tif}
        units:
          - {value: 1, name: meadow, anisotropy: isotropic, cost: {raster: speed}}
        """
    friction = np.full((40, 60), 5.0)
    friction[30:34, :] = 1.0
    field = compile_terrain_field(np.ones((40, 60), int), legend_of(legend),
                                  rasters={"speed": friction}, transform=TRANSFORM)
    path = Planner(field, 32).plan((20, 2), [(20, 57)]).paths[0]
    assert len(path.xy) >= 4 and path.cost < 5.0 * 55 * CELL
    assert path.switchbacks == ()


def test_cli_reports_mixed_switchbacks(tmp_path):
    raster = write_raster(tmp_path / "m.tif", np.ones((30, 60), np.uint8))
    (tmp_path / "legend.yaml").write_text(MIXED)
    out = tmp_path / "p.geojson"
    result = CliRunner().invoke(cli, ["plan", str(raster), "-l", str(tmp_path / "legend.yaml"),
                                       "--pixel", "--start", "5,15", "--goal", "50,15",
                                       "-o", str(out)])
    assert result.exit_code == 0, result.output
    [feature] = json.loads(out.read_text())["features"]
    [switchback] = feature["properties"]["switchbacks"]
    assert switchback["vertices"] == [0, len(feature["geometry"]["coordinates"]) - 1]
    assert math.isclose(switchback["saved"], 2.0 * 450 - feature["properties"]["cost"],
                        rel_tol=1e-9)


# -- per-cell coefficients (terrain): the zig-zag the local model calls for ----------------------

def envelope_along(cost, heading, step=0.05):
    """``F**`` along the ground angle ``heading`` of ``cost(theta)`` (angles counter-clockwise
    from east), by brute force over pairs of legs on either side of it."""
    theta = np.radians(np.arange(0.0, 360.0, step))
    side = (theta - heading) % (2 * np.pi)
    t1, t2 = np.meshgrid(theta[(side > 0) & (side < np.pi)], theta[side > np.pi], indexing="ij")
    det = np.cos(t1) * np.sin(t2) - np.sin(t1) * np.cos(t2)
    with np.errstate(divide="ignore", invalid="ignore"):  # opposite legs: no combination
        a = (math.cos(heading) * np.sin(t2) - math.sin(heading) * np.cos(t2)) / det
        b = (np.cos(t1) * math.sin(heading) - np.sin(t1) * math.cos(heading)) / det
    value = np.where((a >= 0) & (b >= 0), a * cost(t1) + b * cost(t2), np.inf)
    return min(float(value.min()), float(cost(np.array(heading))))


def strong_cost(theta, c=24.5, r=25.5):
    """F of the strong unit (50, −1) oriented north: s(c + r·u_north)."""
    f = c + r * np.sin(theta)
    return np.sign(f) * np.sqrt(np.abs(f))


SLOPE_TABLE_PLANE = """
terrain: {dem: dem.tif}
units:
  - value: 1
    name: meadow
    anisotropy: strong
    eigenvalues: {slope_table: [[0, [50, -1]], [60, [50, -1]]]}
    azimuth: uphill
"""


def test_slope_table_with_gains_switchbacks_at_its_envelope():
    """A per-cell strong unit (a slope table, oriented uphill on a plane rising northwards): each
    cell costs its own F**, so the plan is that of the same unit with fixed coefficients, one
    switchback reported."""
    n = 41
    dem = 0.3 * CELL * np.arange(n, dtype=float)[::-1, None] * np.ones((1, n))
    field = compile_terrain_field(np.ones((n, n), int), legend_of(SLOPE_TABLE_PLANE), dem=dem,
                                  transform=TRANSFORM)
    start, goal = (0, 10), (n - 1, 21)
    path = Planner(field, 32).plan(start, [goal]).paths[0]
    ground = np.array([goal[1] - start[1], start[0] - goal[0]], float) * CELL  # east, north
    best = envelope_along(strong_cost, math.atan2(ground[1], ground[0]))
    straight = float(strong_cost(np.array(math.atan2(ground[1], ground[0]))))
    distance = float(np.hypot(*ground))
    assert best < straight - 0.05  # the zig-zag pays here
    assert path.cost == pytest.approx(best * distance, rel=1e-4)
    assert path.cost < path.graph_cost and len(path.switchbacks) == 1
    fixed = plan(STRONG.replace("[5, -3]", "[50, -1]"), np.ones((n, n), int), start, goal)
    assert path.cost == pytest.approx(fixed.cost, rel=1e-6)  # the per-unit relaxed plan
    assert path.graph_cost == pytest.approx(fixed.graph_cost, rel=1e-9)
    (ours,), (theirs,) = path.switchbacks, fixed.switchbacks
    assert ours.azimuths == pytest.approx(theirs.azimuths, abs=1e-3)
    assert ours.shares == pytest.approx(theirs.shares, abs=1e-6)
    unrelaxed = Planner(field, 32, relax=False).plan(start, [goal]).paths[0]
    assert unrelaxed.cost > path.cost + 0.05 * distance  # --no-relax: F, driven straight
