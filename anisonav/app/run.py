"""Running a query: its inputs prepared, its points checked, one search, an outcome."""
from __future__ import annotations

from dataclasses import dataclass

from ..errors import InputError, NegativeLoopError
from .inputs import (
    check_passable,  # noqa: F401 - re-exported
    compile_raster,
    load_inputs,
    locate_goals,
    locate_points,
    locate_starts,
    place_points,
)
from .messages import loop_message

__all__ = ["Prepared", "Outcome", "prepare", "locate", "locate_all", "search", "plan",
           "tensor_field"]


def _silent(level, message):
    return None


@dataclass(frozen=True, eq=False)
class Prepared:
    """A raster's legend, raster and field, and the ``Planner`` of one set of search options."""

    legend: object
    raster: object
    field: object
    planner: object


@dataclass(frozen=True, eq=False)
class Outcome:
    """What a query came to: paths, or the negative loop that prevents them.

    Attributes
    ----------
    query : anisonav.query.Query
    legend, raster, field :
        Its inputs.
    start, goals : anisonav.io.coords.Point
        Its points, located.
    result : anisonav.search.results.PlanResult or None
        The paths (None when the map holds a negative loop).
    loop : anisonav.search.results.NegativeLoop or None
    cost_to_go : anisonav.search.results.CostToGo or None
        When an output needs it.
    charge : anisonav.search.exact.battery_plan.ChargeSearch or None
        With a battery: the search's most charge at every cell (``--charge-raster``).
    starts : tuple of anisonav.io.coords.Point
        Every start of a search from several (``start`` is the first); empty for one.
    """

    query: object
    legend: object
    raster: object
    field: object
    start: object
    goals: list
    result: object = None
    loop: object = None
    cost_to_go: object = None
    starts: tuple = ()
    charge: object = None

    @property
    def all_starts(self) -> tuple:
        """The start Points: ``starts``, or ``(start,)``."""
        return tuple(self.starts) or ((self.start,) if self.start is not None else ())

    def start_of(self, path):
        """``(index, Point)`` of the start a path comes from (its nearest; a cell given twice:
        its first index)."""
        if getattr(self, "_first", None) is None:
            first = {}
            for i, point in enumerate(self.all_starts):
                first.setdefault(tuple(point.cell), (i, point))
            object.__setattr__(self, "_first", first)
        return self._first.get(tuple(path.start), (0, self.start))

    @property
    def error(self) -> NegativeLoopError | None:
        """The error a negative loop is reported as (exit 4), or None."""
        if self.loop is None:
            return None
        return NegativeLoopError(loop_message(self.raster, self.loop), self.loop)


def goal_method(planner) -> str:
    """The method a search towards goals runs: ``astar``, ``dijkstra`` or ``label-correcting``
    (the names of the GeoJSON's ``method``; ``Planner.method`` names the family)."""
    return "astar" if planner.uses_heuristic else planner.method


def prepare(query, notify=None, base=None) -> Prepared:
    """Read and compile a query's inputs and prepare its graph (``base``: the legend, raster
    and field, if already at hand)."""
    from ..search.api import Planner

    say = notify or _silent
    if base is None:
        legend, raster = load_inputs(query.raster, query.legend,
                                     cost_surface=query.terrain.cost_surface,
                                 per_cell=query.terrain.friction_per_cell,
                                 terrain=query.terrain)
        base = legend, raster, compile_raster(raster, legend, query.terrain)
    legend, raster, field = base
    planner = Planner(field, **query.search.planner_kwargs())
    say("info", f"method: {goal_method(planner)} (potential margin {planner.margin:.6g} per "
                "metre)")
    return Prepared(legend, raster, field, planner)


def locate(prepared, points):
    """A query's points on a prepared raster: inside it and in passable cells (one start)."""
    start, goals = locate_points(prepared.raster, points)
    start, *goals = place_points(prepared.field, (start, *goals), points.snap)
    return start, goals


def locate_all(prepared, points):
    """``([start Points], [goal Points])`` of a query on a prepared raster: every start (one
    or several), inside it and in passable cells."""
    starts = locate_starts(prepared.raster, points)
    if not starts:
        raise InputError("no start: give --start X,Y (repeatable), --starts FILE or "
                         "--start-raster FILE")
    goals = locate_goals(prepared.raster, points)
    placed = place_points(prepared.field, (*starts, *goals), points.snap)
    return placed[:len(starts)], placed[len(starts):]


def search(query, prepared, start, goals, starts=()) -> Outcome:
    """One search from ``start`` (or from each of several ``starts``: the least cost from any,
    each goal's path from its nearest) to ``goals`` (and the cost-to-go field if an output
    needs it: the same search when the method allows)."""
    planner = prepared.planner
    cells = [g.cell for g in goals]
    starts = tuple(starts) if len(starts) > 1 else ()
    where = dict(starts=[s.cell for s in starts]) if starts else dict(start=start.cell)
    ctg = None
    common = (query, prepared.legend, prepared.raster, prepared.field, start, goals)
    battery = query.search.battery_model
    if battery is not None:  # no negative loop: a loop that gains only charges the battery
        result, charge = planner.battery_plan(battery, goals=cells, whole_field=bool(
            query.output.charge_raster), **where)
        return Outcome(*common, result=result, starts=starts, charge=charge)
    try:
        if query.output.wants_cost_to_go:
            result, ctg = planner.plan_and_cost_to_go(goals=cells, **where)
        else:
            result = planner.plan(goals=cells, **where)
    except NegativeLoopError as err:
        return Outcome(*common, loop=err.loop, starts=starts)
    return Outcome(*common, result=result, cost_to_go=ctg, starts=starts)


def plan(query, notify=None) -> Outcome:
    """Run a query: read the legend and raster, locate the points, compile the field, prepare
    the graph and search.

    A raster larger than the query's ``max_memory`` allows is planned on a window of it
    (:mod:`.windowed`).  ``notify(level, message)``, if given, hears of the progress (``'progress'``) and of details
    (``'info'``).  Bad inputs raise :class:`~anisonav.errors.InputError`, an unreachable goal
    :class:`~anisonav.errors.UnreachableError`; a negative loop is an outcome (its ``error``).
    """
    from .guard import check_query

    say = notify or _silent
    check_query(query)  # before any work: outputs that would destroy an input, unwritable ones
    from .windowed import plan_windowed_query, too_large

    if too_large(query):
        if query.search.battery is not None:
            raise InputError("--battery is not available on a raster planned on a window "
                             "(--max-memory): give more memory")
        if query.points.snap is not None:
            raise InputError("--snap is not available on a raster planned on a window "
                             "(--max-memory): give more memory, or points on passable cells")
        return plan_windowed_query(query, say)
    say("progress", "reading the legend and the raster")
    legend, raster = load_inputs(query.raster, query.legend,
                                 check=lambda legend: check_query(query, legend),
                                 cost_surface=query.terrain.cost_surface,
                                 per_cell=query.terrain.friction_per_cell,
                                 terrain=query.terrain)
    say("info", f"{raster.path}: {raster.describe()}")
    starts = locate_starts(raster, query.points)  # before compiling: a typo fails fast
    goals = locate_goals(raster, query.points)
    if not starts:
        raise InputError("no start: give --start X,Y (repeatable), --starts FILE or "
                         "--start-raster FILE")
    field = compile_raster(raster, legend, query.terrain)
    placed = place_points(field, (*starts, *goals), query.points.snap)
    starts, goals = placed[:len(starts)], placed[len(starts):]
    say("progress", f"preparing the {query.search.neighbourhood}-neighbour graph")
    prepared = prepare(query, say, base=(legend, raster, field))
    what = ", with the cost-to-go field" if query.output.wants_cost_to_go else ""
    say("progress", f"searching {field.shape[1]}×{field.shape[0]} cells "
                    f"({goal_method(prepared.planner)}{what})")
    return search(query, prepared, starts[0], goals, starts)


def tensor_field(query, notify=None, output=None, labels_output=None):
    """``(raster, band names, arrays)``: the per-cell tensor field of a query's raster
    (``output``, ``labels_output``: where it and the label raster will be written, checked
    first, as :func:`plan` checks its outputs)."""
    from ..io.formats import check_output_name
    from .guard import check_query

    extra = [("-o", output)] if output else []
    if labels_output:
        extra.append(("--labels", labels_output))
    check_query(query, extra_outputs=extra)  # same files as inputs, unwritable places first
    check_output_name("compile -o", output)
    check_output_name("--labels", labels_output)
    legend, raster = load_inputs(query.raster, query.legend,
                                 check=lambda legend: check_query(query, legend,
                                                                  extra_outputs=extra),
                                 cost_surface=query.terrain.cost_surface,
                                 per_cell=query.terrain.friction_per_cell,
                                 terrain=query.terrain)
    (notify or _silent)("info", f"{raster.path}: {raster.describe()}")
    field = compile_raster(raster, legend, query.terrain)
    names, bands = field.tensor_bands()
    return raster, names, bands
