"""``anisonav check``: legend and map diagnostics (units, label values, points, negative loops)."""
from __future__ import annotations

import click
import numpy as np

from ..app import check_passable, compile_raster, loop_message
from ..errors import AnisonavError, InputError, LegendError, UnreachableError
from . import options as opt

#: The eight compass directions as (east, north) ground unit vectors.
_H = 0.5 ** 0.5
COMPASS = (
    ("N", (0.0, 1.0)), ("NE", (_H, _H)), ("E", (1.0, 0.0)), ("SE", (_H, -_H)),
    ("S", (0.0, -1.0)), ("SW", (-_H, -_H)), ("W", (-1.0, 0.0)), ("NW", (-_H, _H)),
)


def compass_costs(unit) -> dict:
    """``{direction: cost per ground unit of length}`` of a passable unit in the 8 directions."""
    from ..model.tensors import cost_per_length

    dirs = np.array([v for _, v in COMPASS])
    costs = cost_per_length(unit.anisotropy, unit.matrix, dirs)
    return {name: float(c) for (name, _), c in zip(COMPASS, costs)}


def stencil_directions(neighbourhood: int, jacobian=None) -> np.ndarray:
    """Ground unit vectors of a stencil's offsets (north-up unit pixels by default)."""
    from ..model.stencils import stencil

    jac = np.array([[1.0, 0.0], [0.0, -1.0]]) if jacobian is None else np.asarray(jacobian)
    ground = stencil(neighbourhood).astype(float) @ jac.T
    return ground / np.hypot(ground[:, 0], ground[:, 1])[:, None]


def _fmt(v: float) -> str:
    """Six significant digits; a zero is ``0`` whatever its sign (a potential's ``-0.0``).

    >>> _fmt(-0.0), _fmt(-1.25e-3), _fmt(5332.6412)
    ('0', '-0.00125', '5332.64')
    """
    return f"{float(v) + 0.0:.6g}"


#: Which exit code wins when several problems are found: bad input, then a loop, then unreachable.
_PRIORITY = {0: 0, 1: 1, 3: 2, 4: 3, 2: 4}


class _Report:
    """The report on stdout; problems also decide the exit code and a summary line on stderr."""

    def __init__(self):
        self.exit_code = 0
        self.problems = []
        self._lines = []  # written in blocks: a 10,000-unit legend's report is 80,000 lines

    def line(self, text: str = "") -> None:
        self._lines.append(text)
        if len(self._lines) >= 1000:
            self.flush()

    def flush(self) -> None:
        if self._lines:
            click.echo("\n".join(self._lines))
            self._lines = []

    def problem(self, text: str, code: int) -> None:
        self.line(text)
        self.problems.append(text.strip())
        if _PRIORITY[code] > _PRIORITY[self.exit_code]:
            self.exit_code = code

    def finish(self):
        self.flush()
        if self.problems:
            more = f" (and {len(self.problems) - 1} more, see the report)" if len(self.problems) > 1 else ""
            click.echo(f"Error: {self.problems[0]}{more}", err=True)
        raise click.exceptions.Exit(self.exit_code)


@click.command("check", short_help="Legend and map diagnostics, negative loops included.")
@opt.optional_raster_arg
@opt.optional_legend_opt
@opt.terrain_options("cost_surface", "friction_per_cell")
@opt.starts_opt
@opt.starts_file_opt
@opt.start_raster_opt
@opt.goal_opt
@opt.pixel_opt
@opt.lonlat_opt
@opt.search_options
@opt.dem_opt
@opt.aux_raster_opt
def check(raster, legend_path, start, starts_file, start_raster, goals, pixel, lonlat, dem,
          aux_rasters, **options):
    """Check a legend and, with RASTER, the map it describes.

    \b
    Reports, per unit: its matrix A, its cost per metre towards N, NE, E, SE, S, SW, W, NW
    and its verdict; with RASTER: the label values present and their cell counts (a value with
    no unit is an error), and whether the map holds a loop of negative cost, and where; with
    --start/--goal: whether the points are usable and the goals reachable (from the nearest
    start, with several). With --cost-surface, RASTER holds costs per metre (no legend): the
    report gives their range and the points' checks.

    Exit codes as for `plan`: 2 a problem with the inputs, 4 a negative loop, 3 a goal that
    cannot be reached, 0 all well.
    """
    from ..model.legend import load_legend
    from ..query import Points, SearchOptions, TerrainInputs

    surface = bool(options.pop("cost_surface", False))
    per_cell = bool(options.pop("friction_per_cell", False))
    starts_given = bool(start) or starts_file is not None or start_raster is not None
    _check_check_inputs(raster, legend_path, surface, starts_given, goals)
    points = Points(start, goals, coords=opt.coord_mode(pixel, lonlat), starts_file=starts_file,
                    start_raster=start_raster)
    search = SearchOptions.from_mapping(options)
    terrain = TerrainInputs(dem, aux_rasters, cost_surface=surface, friction_per_cell=per_cell)
    report = _Report()
    try:  # what was found is printed even if an unexpected error ends the check
        if surface:
            labels, field = _report_surface(report, raster, per_cell)
        else:
            labels, field = _report_legend_and_raster(report, raster, legend_path, terrain,
                                                      search, load_legend)
        points_ok = field is not None
        starts = goal_pts = None
        if field is not None and (starts_given or goals):
            starts, goal_pts, points_ok = _report_points(report, labels, field, points)
        if field is not None:
            _report_loops(report, labels, field, search, starts if points_ok else None,
                          goal_pts if points_ok else None)
        report.line("verdict: " + ("ok" if report.exit_code == 0 else
                                   {2: "bad input", 3: "unreachable goal", 4: "negative loop"}
                                   .get(report.exit_code, "problem")))
        report.finish()

    finally:
        report.flush()


def _check_check_inputs(raster, legend_path, surface, starts_given, goals) -> None:
    """A legend unless --cost-surface (then a RASTER and no legend); points need a RASTER."""
    opt.check_legend_or_surface(legend_path, surface)
    if surface and raster is None:
        raise click.UsageError("--cost-surface needs a RASTER (the cost surface)")
    if (starts_given or goals) and raster is None:
        raise click.UsageError("--start/--goal need a RASTER")
    if goals and not starts_given:
        raise click.UsageError("--goal needs --start")


def _report_legend_and_raster(report, raster, legend_path, terrain, search, load_legend):
    """The legend's units, then the raster's labels: ``(labels, field)`` (None: not usable)."""
    try:
        legend = load_legend(legend_path)
    except LegendError as err:
        report.line(f"legend {legend_path}: rejected")
        for problem in err.problems:
            report.problem(f"  rejected: {problem}", 2)
        report.finish()
    labels = None
    jacobian = None
    if raster is not None:
        from ..app.inputs import read_raster
        from ..model.geometry import row_jacobians

        labels = read_raster(raster, legend, terrain)
        jacs, classes = row_jacobians(labels.transform, labels.crs, *labels.shape)
        jacobian = jacs[classes[len(classes) // 2]]
    _report_units(report, legend, search.neighbourhood, jacobian, labels is None)
    if labels is None:
        report.finish()
    return labels, _report_raster(report, labels, legend, terrain)


def _report_surface(report, raster, per_cell=False):
    """A cost surface: its costs per metre, read as ``plan --cost-surface`` reads them."""
    from ..app import load_inputs

    try:
        legend, surface = load_inputs(raster, None, cost_surface=True, per_cell=per_cell)
    except InputError as err:
        report.problem(f"cost surface: {err}", 2)
        report.finish()
    data = ~surface.nodata_mask
    costs = np.asarray(surface.costs[data], dtype=float)
    if surface.divisor is not None:  # costs per cell crossed: each row's divided, as plan does
        costs = costs / np.broadcast_to(surface.divisor[:, None], data.shape)[data]
    report.line(f"cost surface {surface.path}: {surface.describe()}")
    report.line(f"  {costs.size} cells with a cost per metre: min {_fmt(costs.min())}, median "
                f"{_fmt(float(np.median(costs)))}, max {_fmt(costs.max())}")
    report.line(f"  nodata: {int(surface.labels.size - costs.size)} cells → impassable")
    return surface, compile_raster(surface, legend)


def _report_points(report, labels, field, points):
    """Every start and goal located and checked: ``(starts, goals, all usable)``."""
    from ..app.inputs import locate_goals, locate_starts

    try:
        starts = locate_starts(labels, points)
        goals = locate_goals(labels, points)
        from_raster = [p for p in starts if p.option.startswith("--start-raster")]
        for point in (*starts, *goals):
            check_passable(field, point)
            if point.option.startswith("--start-raster"):
                continue  # said once below: a start raster may hold many cells
            unit = field.names[int(field.unit_index[point.cell])]
            report.line(f"{point.label}: ok, cell (col {point.cell[1]}, row {point.cell[0]}) "
                        f"in {unit!r}")
        if from_raster:
            report.line(f"--start-raster {points.start_raster}: ok, {len(from_raster)} start "
                        "cell(s), every one passable")
    except InputError as err:
        report.problem(f"point: {err}", 2)
        return None, None, False
    return starts, goals, True


def _report_units(report, legend, neighbourhood, jacobian, alone):
    from ..model.margins import unit_margins
    from ..model.tensors import cost_per_length

    nodata = legend.nodata
    report.line(f"legend {legend.source}: {len(legend.units)} unit(s), nodata → {nodata}")
    directions = stencil_directions(neighbourhood, jacobian)
    plain = [u for u in legend.units if not u.impassable and not u.per_cell]
    margins = dict(zip((id(u) for u in plain), unit_margins(directions, [
        cost_per_length(u.anisotropy, u.matrix, directions) for u in plain]))) if plain else {}
    for unit in legend.units:
        report.line(f"unit {unit.name!r} (value {unit.value}, line {unit.line}):")
        if unit.impassable:
            report.line("  impassable")
            report.line("  verdict: ok")
            continue
        if unit.per_cell:
            _report_per_cell_unit(report, unit)
            continue
        lam = ", ".join(_fmt(v) for v in unit.eigenvalues)
        az = f", azimuth {_fmt(unit.azimuth)}°" if unit.anisotropy != "isotropic" else ""
        report.line(f"  {unit.anisotropy}, eigenvalues {lam}{az}")
        a = unit.matrix
        report.line(f"  A = [[{_fmt(a[0, 0])}, {_fmt(a[0, 1])}], [{_fmt(a[1, 0])}, {_fmt(a[1, 1])}]]")
        costs = compass_costs(unit)
        report.line("  cost per metre: " + "  ".join(f"{k} {_fmt(v)}" for k, v in costs.items()))
        margin = float(margins[id(unit)])
        if margin < -1e-12:
            text = (f"  verdict: rejected on the {neighbourhood}-neighbour stencil: loops of this "
                    f"unit alone gain (margin {_fmt(margin)} per metre)")
            if alone:
                report.problem(text, 4)
            else:
                report.line(text.replace("rejected", "warning"))
        else:
            report.line(f"  verdict: ok (alone on the {neighbourhood}-neighbour stencil: "
                        f"no gaining loop, margin {_fmt(margin)} per metre)")


def _report_per_cell_unit(report, unit):
    """A unit whose tensors vary per cell or that is mixed (docs/legend.md): its parts; loops of
    varying ones are checked on the map."""
    for part in unit.parts:
        lam = ", ".join(_fmt(v) for v in part.eigenvalues)
        if part.slope_model is not None:
            kind = getattr(part.slope_model, "name", "slope table")
            lam = f"from the slope ({kind}; {lam} on flat ground)"
        if part.values is not None:  # per cell from rasters: name them, not the stand-ins
            what = "costs" if part.values.of_costs else "eigenvalues"
            lam = f"{what} " + ", ".join(f"from raster {v!r}" if isinstance(v, str) else _fmt(v)
                                         for v in part.values.items)
        else:
            lam = f"eigenvalues {lam}"
        source = {"raster": f"from raster {part.raster!r}", None: f"{_fmt(part.azimuth)}°"}
        az = "" if part.anisotropy == "isotropic" else \
            f", azimuth {source.get(part.azimuth_from, part.azimuth_from)}"
        report.line(f"  {part.anisotropy}{' part' if unit.anisotropy == 'mixed' else ''}, "
                    f"{lam}{az}")
    if unit.max_slope is not None:
        report.line(f"  impassable above {_fmt(unit.max_slope)}° of slope")
    if unit.varies:
        report.line("  verdict: ok (tensors vary per cell: negative loops are checked on the map)")
    else:  # a mixed unit of fixed parts, its strong part checked alone by the legend
        report.line("  verdict: ok (a weak part and a strong part without gaining loops alone)")


def _report_raster(report, labels, legend, terrain):
    report.line(f"raster {labels.path}: {labels.describe()}")
    nodata_mask = labels.nodata_mask
    values, counts = np.unique(labels.labels[~nodata_mask], return_counts=True)
    missing = []
    for value, count in zip(values.tolist(), counts.tolist()):
        unit = legend.unit_for_value(value)
        if unit is None:
            missing.append(value)
            report.problem(f"  value {value}: {count} cells, NO UNIT in the legend", 2)
        else:
            report.line(f"  value {value}: {count} cells, {unit.name!r}")
    if labels.nodata is not None:
        report.line(f"  nodata ({labels.nodata_description}): {int(nodata_mask.sum())} cells → {legend.nodata}")
    absent = [u.name for u in legend.units if u.value not in set(values.tolist())]
    if absent:
        report.line(f"  units with no cell: {', '.join(absent)}")
    if missing:
        return None
    try:
        return compile_raster(labels, legend, terrain)
    except InputError as err:
        report.problem(f"  {err}", 2)
        return None


def _report_loops(report, labels, field, search, starts, goal_pts):
    from ..search.api import Planner

    planner = Planner(field, **search.planner_kwargs())
    what = f"negative loops ({search.describe()})"
    ell = ", ".join(_fmt(v) for v in planner.potential)
    if planner.exact_dijkstra:
        report.line(f"{what}: none: the linear potential ℓ = ({ell}) leaves every arc cost ≥ 0 "
                    f"(margin {_fmt(planner.margin)} per metre)")
        loop = None
    else:
        scope = ("anywhere on the map" if not starts else "reachable from --start"
                 if len(starts) == 1 else f"reachable from any of the {len(starts)} starts")
        loop = planner.find_negative_loop(starts=[s.cell for s in starts] if starts else None)
        if loop is None:
            report.line(f"{what}: none {scope} (no linear potential: margin "
                        f"{_fmt(planner.margin)}; the label-correcting search is needed)")
        else:
            report.problem(f"{what}: FOUND {scope}: {loop_message(labels, loop)}", 4)
    if loop is None and starts and goal_pts:
        where = (dict(start=starts[0].cell) if len(starts) == 1
                 else dict(starts=[s.cell for s in starts]))
        _report_goals(report, planner, starts, goal_pts, where)


def _report_goals(report, planner, starts, goal_pts, where):
    """Each goal's cost and length from its nearest start.  Unreachable goals are a problem
    (exit 3), named one per line; the others are still given their costs (a second search,
    towards them alone)."""
    unreachable = set()
    try:
        result = planner.plan(goals=[g.cell for g in goal_pts], **where)
    except UnreachableError as err:
        report.problem(f"goals: {err}", 3)
        unreachable = {tuple(g) for g in err.goals}
        reachable = [p for p in goal_pts if tuple(p.cell) not in unreachable]
        result = planner.plan(goals=[g.cell for g in reachable], **where) if reachable else None
    except AnisonavError as err:
        report.problem(f"goals: {err}", getattr(err, "exit_code", 1))
        return
    paths = iter(result.paths if result is not None else ())
    cells = [tuple(s.cell) for s in starts]
    for point in goal_pts:
        if tuple(point.cell) in unreachable:
            report.line(f"{point.label}: unreachable")
            continue
        path = next(paths)
        nearest = f" from start {cells.index(tuple(path.start))}" if len(starts) > 1 else ""
        report.line(f"{point.label}: reachable{nearest}, cost {_fmt(path.cost)}, "
                    f"length {_fmt(path.length)} ({result.method})")
