"""A planning query as frozen value objects, validated and defaulted once.

A :class:`Query` is what one ``anisonav plan`` call asks: a raster, a legend, the terrain
inputs, the points and how to read them, the search options and the output options.  The
command line, the batch job rows and keyword arguments all build the same objects, and every
option is declared once, here, with its default, its choices and its help:

* the command line's options come from these declarations (:func:`anisonav.cli.options.options_of`);
* so do the batch job file's columns (:data:`anisonav.batch.jobs.COLUMNS`) and the keyword
  arguments of :func:`anisonav.batch`;
* the choices themselves come from the layers that own them (the search's rules and policies,
  :mod:`anisonav.search.choices`; the point modes, :mod:`anisonav.io.coords`).

Adding an option is one line: a field with :func:`option` in the right class, e.g. in
:class:`SearchOptions`::

    refine: bool = option(False, "bool", flags=("--refine",), help="...")

``anisonav plan``, ``check`` and ``batch`` then take ``--refine``, job files a ``refine``
column, :func:`anisonav.batch` a ``refine=`` keyword; the option is part of the batch group
key and of the resume fingerprint, and ``SearchOptions.planner_kwargs()`` passes it to
:class:`~anisonav.search.api.Planner` (which must take it).  ``column=False`` keeps an option
off job files (as ``--timings``).

Examples
--------
>>> SearchOptions(neighbourhood="8").neighbourhood
8
>>> SearchOptions(gains="maybe")
Traceback (most recent call last):
...
anisonav.errors.InputError: gains 'maybe': expected one of exact, clamp
>>> OutputOptions.from_mapping({"precision": "3"}).precision
3
"""
from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from typing import NamedTuple

from .errors import InputError
from .io.coords import MODES
from .io.directions import DIRECTION_FORMATS
from .search.choices import (
    AUTO_COARSE_CELLS,
    COARSE_GAIN,
    EDGE_COST_RULES,
    EIKONAL_ORDERS,
    GAINS_POLICIES,
    HEURISTICS,
    NEIGHBOURHOODS,
    SOLVERS,
)

__all__ = [
    "Option", "option", "options", "SearchOptions", "OutputOptions", "Points", "TerrainInputs",
    "Query", "GroupKey", "SHARE_MODES", "REPORT_FORMATS", "BATTERY_OPTIONS",
]

#: When batch jobs from one start share a search (docs/batch.md): when the paths are the same
#: bytes as separate searches ('auto'), always, or never.
SHARE_MODES = ("auto", "always", "never")
#: The batch report's formats.
REPORT_FORMATS = ("csv", "jsonl")

#: The options that describe a battery (docs/battery.md): not part of a prepared graph.
BATTERY_OPTIONS = ("battery", "charge", "reserve")

_TRUE = ("1", "true", "yes", "y", "on")
_FALSE = ("0", "false", "no", "n", "off")


@dataclass(frozen=True)
class Option:
    """How one option is read, checked and offered (command line, job column, keyword).

    Attributes
    ----------
    kind : {'choice', 'int', 'float', 'bool'}
    choices : tuple
        For ``'choice'``: the allowed values (after ``cast``).
    cast : type
        For ``'choice'``: how a text (a job column, a command-line choice) becomes a value.
    low, high : number or None
        For ``'int'`` and ``'float'``: the bounds, inclusive.
    flags : tuple of str
        The command-line spellings (``()``: no command-line option).
    help, metavar : str
        The command line's help text and metavar.
    column : bool
        Whether batch job files have a column (and :func:`anisonav.batch` a keyword) for it.
    """

    kind: str
    choices: tuple = ()
    cast: type = str
    low: int | None = None
    high: int | None = None
    flags: tuple = ()
    help: str = ""
    metavar: str | None = None
    column: bool = True

    def parse(self, name: str, value):
        """``value`` checked (and converted from text); :class:`InputError` naming ``name``."""
        if self.kind == "choice":
            return self._choice(name, value)
        if self.kind == "int":
            return self._integer(name, value)
        if self.kind == "float":
            return self._float(name, value)
        if self.kind == "size":
            return self._size(name, value)
        if self.kind == "charge":  # a number or a percentage: checked by Battery
            return value.strip() if isinstance(value, str) else self._float(name, value)
        if self.kind == "snap":
            from .io.snap import normalise_snap

            return normalise_snap(value)
        return self._boolean(name, value)

    def _size(self, name, value):
        """Bytes: a number, or one with a K, M, G or T suffix (powers of 1000): ``1.5G``."""
        text = str(value).strip().upper().removesuffix("B")
        scale = {"K": 1e3, "M": 1e6, "G": 1e9, "T": 1e12}.get(text[-1:], 1.0)
        try:
            number = float(text[:-1] if scale != 1.0 else text) * scale
        except ValueError:
            number = -1.0
        if isinstance(value, bool) or not 0 < number < float("inf"):  # no NaN, no infinity
            raise InputError(f"{name} {value!r}: expected a size in bytes such as 1.5G or 800M")
        return int(number)

    def _choice(self, name, value):
        try:
            parsed = self.cast(value.strip() if isinstance(value, str) else value)
        except (TypeError, ValueError):
            parsed = None
        if isinstance(value, bool) or parsed not in self.choices:
            raise InputError(f"{name} {value!r}: expected one of "
                             f"{', '.join(str(c) for c in self.choices)}")
        return parsed

    def _integer(self, name, value):
        try:
            if isinstance(value, bool) or (isinstance(value, float) and value != int(value)):
                raise ValueError
            number = int(str(value).strip()) if not isinstance(value, (int, float)) else int(value)
        except (TypeError, ValueError, OverflowError):
            raise InputError(f"{name} {value!r}: expected a whole number") from None
        return self._within(name, value, number)

    def _within(self, name, value, number):
        if (self.low is not None and number < self.low) or (
                self.high is not None and number > self.high):
            bounds = f"≥ {self.low}" if self.high is None else f"in {self.low}..{self.high}"
            raise InputError(f"{name} {value!r}: expected a number {bounds}")
        return number

    def _float(self, name, value):
        try:
            if isinstance(value, bool):
                raise ValueError
            number = float(value.strip() if isinstance(value, str) else value)
            if not math.isfinite(number):
                raise ValueError
        except (TypeError, ValueError):
            raise InputError(f"{name} {value!r}: expected a number") from None
        return self._within(name, value, number)

    def _boolean(self, name, value):
        if isinstance(value, bool):
            return value
        text = str(value).strip().lower()
        if text in _TRUE:
            return True
        if text in _FALSE:
            return False
        raise InputError(f"{name} {value!r}: expected true or false")


def option(default, kind: str, **spec):
    """A dataclass field with an :class:`Option` (its default ``default``)."""
    return field(default=default, metadata={"option": Option(kind, **spec)})


def options(cls) -> dict:
    """``{name: (Option, default)}`` of a value class's declared options, in field order."""
    return {f.name: (f.metadata["option"], f.default) for f in dataclasses.fields(cls)
            if "option" in f.metadata}


class _Validated:
    """Checks and converts every declared option once, when the object is made."""

    def __post_init__(self):
        for name, (spec, default) in options(type(self)).items():
            value = getattr(self, name)
            if value is None and default is None:
                continue
            object.__setattr__(self, name, spec.parse(name, value))

    @classmethod
    def from_mapping(cls, values, defaults=None, **fixed):
        """The object of the declared options found in ``values`` (a job row, keyword
        arguments, click's parameters; a None value counts as absent), the others taken from
        ``defaults`` (an object of the class) or the declared defaults; ``fixed``: the fields
        without an option."""
        given = {}
        for name in options(cls):
            value = values.get(name)
            if value is not None:
                given[name] = value
            elif defaults is not None:
                given[name] = getattr(defaults, name)
        return cls(**given, **fixed)

    def replace(self, **changes):
        """A copy with some fields changed (and checked)."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class Points(_Validated):
    """The start(s) and goals as given (``"X,Y"`` texts) and how to read them.

    ``start`` is one text or a tuple of several (a multi-source search: each goal is reached
    from its nearest start); ``starts_file`` a file of start points (vector or CSV,
    :mod:`anisonav.io.points`), read after them; ``start_raster`` a raster on the grid whose
    cells with a value are starts too (GRASS ``r.cost start_raster=``), read last.
    ``snap`` (``--snap``): how far a point on an impassable or nodata cell may move to a
    passable one (:mod:`anisonav.io.snap`; None: not at all).
    """

    start: str | tuple | None = None
    goals: tuple = ()
    coords: str = option("map", "choice", choices=MODES)
    snap: str | None = option(
        None, "snap", flags=("--snap",), metavar="DISTANCE",
        help="A start or goal on an impassable or nodata cell moves to the nearest passable "
             "cell within DISTANCE: metres on the ground (50, 50m) or cells (3cells); the "
             "GeoJSON says where from and how far. Without it such a point is an error.")
    starts_file: str | None = None
    start_raster: str | None = None

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "goals", tuple(self.goals))
        if isinstance(self.start, (list, tuple)):
            start = tuple(self.start)
            object.__setattr__(self, "start", start[0] if len(start) == 1 else (start or None))
        for name in ("starts_file", "start_raster"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, os.fspath(getattr(self, name)))

    @property
    def starts(self) -> tuple:
        """The start texts given (not those of ``starts_file``), in order."""
        if self.start is None:
            return ()
        return self.start if isinstance(self.start, tuple) else (self.start,)


@dataclass(frozen=True)
class SearchOptions(_Validated):
    """How to search: the neighbourhood, the arc-cost rule, the gains policy, the convex
    relaxation and the refinement of paths, and the solver.

    ``Planner(field, **options.planner_kwargs())`` prepares a field for them.
    """

    neighbourhood: int = option(
        32, "choice", choices=NEIGHBOURHOODS, cast=int,
        flags=("--neighbourhood", "--neighborhood", "-n"),
        help="Moves per cell: 4, 8, 16, 32 (the paper's) or 48.")
    edge_cost: str = option(
        "segment", "choice", choices=tuple(EDGE_COST_RULES), flags=("--edge-cost",),
        help="Arc cost: line integral along the segment, or the paper's tensor-at-origin rule.")
    gains: str = option(
        "exact", "choice", choices=GAINS_POLICIES, flags=("--gains",),
        help="Negative arc costs: 'exact' keeps them (and refuses maps with negative loops); "
             "'clamp' sets them to zero.")
    heuristic: str = option(
        "auto", "choice", choices=HEURISTICS, flags=("--heuristic",),
        help="A* heuristic towards the goals: 'coarse' lower bounds from a search on blocks, "
             f"or the potential 'margin' times the distance; both exact. 'auto': coarse on "
             f"maps of {AUTO_COARSE_CELLS:,} cells or more where its bound at the start is "
             f"at least {COARSE_GAIN:g} times the margin's, else margin.")
    max_memory: int | None = option(
        None, "size", flags=("--max-memory",), column=False, metavar="SIZE",
        help="Memory the search may hold, e.g. 1.5G or 800M (default: half the machine's). "
             "A larger raster is planned on a window of it, read from the file (tiled "
             "GeoTIFF, COG, VRT) and grown until it provably holds the optimum; then only "
             "the GeoJSON is written.")

    relax: bool = option(
        True, "bool", flags=("--relax/--no-relax",),
        help="Search with each unit's convex envelope F** (switchbacks where a zig-zag is "
             "cheaper than the straight line); --no-relax keeps F.")
    refine: bool = option(
        True, "bool", flags=("--refine/--no-refine",),
        help="Refine the graph path into a polyline of the continuous domain (never costlier); "
             "--no-refine gives the graph path.")
    solver: str = option(
        "graph", "choice", choices=SOLVERS, flags=("--solver",),
        help="Cost-to-go and paths: 'graph' searches the stencil graph exactly; 'eikonal' "
             "solves the continuum (converges as cells shrink; convex costs, else the graph).")
    eikonal_order: int = option(
        2, "choice", choices=EIKONAL_ORDERS, cast=int, flags=("--eikonal-order",),
        help="The eikonal solver's scheme: 2 (second order: quadratic interpolation along the "
             "stencil polygon's edges, the start's cone factored out) or 1 (linear).")
    max_cost: float | None = option(
        None, "float", low=0, flags=("--max-cost",), metavar="C",
        help="Search no further than cost C (as r.cost max_cost=): cells dearer than C are "
             "nodata in the cost and direction rasters, goals beyond it unreachable (exit 3).")

    battery: float | None = option(
        None, "float", flags=("--battery",), metavar="CAPACITY",
        help="Plan for a vehicle with a battery of CAPACITY (the legend's costs are energies "
             "per metre, e.g. Wh/m): the path arriving with the most charge, never below "
             "--reserve; regeneration beyond a full battery is lost (docs/battery.md).")
    charge: str | None = option(
        None, "charge", flags=("--charge",), metavar="INITIAL",
        help="With --battery: the initial charge, a number or a percentage of the capacity "
             "(80%); default full.")
    reserve: float | None = option(
        None, "float", flags=("--reserve",), metavar="R",
        help="With --battery: a charge never to go below (default 0).")

    def __post_init__(self):
        super().__post_init__()
        if self.battery is None and (self.charge is not None or self.reserve is not None):
            raise InputError("--charge and --reserve describe a battery: give --battery "
                             "CAPACITY too")
        object.__setattr__(self, "_battery", self._make_battery())

    def _make_battery(self):
        if self.battery is None:
            return None
        from .search.exact.battery import Battery

        return Battery(self.battery, self.charge, 0.0 if self.reserve is None else self.reserve)

    @property
    def battery_model(self):
        """The :class:`~anisonav.search.exact.battery.Battery` of ``--battery``, ``--charge`` and
        ``--reserve`` (None without ``--battery``)."""
        return self._battery

    def without_battery(self) -> "SearchOptions":
        """These options with no battery: what the prepared graph (a ``Planner``) depends on,
        so that batch jobs with different batteries share it."""
        if self.battery is None:
            return self
        return self.replace(**dict.fromkeys(BATTERY_OPTIONS))

    def planner_kwargs(self) -> dict:
        """The keyword arguments of :class:`~anisonav.search.api.Planner`."""
        return {name: getattr(self, name) for name in options(type(self))
                if name not in ("max_memory", *BATTERY_OPTIONS)}

    def describe(self) -> str:
        """``32 neighbours, segment, gains exact, relaxed, refined`` (``, eikonal solver`` when
        chosen)."""
        solver = ", eikonal solver" if self.solver == "eikonal" else ""
        cap = f", max cost {self.max_cost:g}" if self.max_cost is not None else ""
        return (f"{self.neighbourhood} neighbours, {self.edge_cost}, gains {self.gains}, "
                f"{'relaxed' if self.relax else 'not relaxed'}, "
                f"{'refined' if self.refine else 'not refined'}{solver}{cap}")


#: What ``--allocation-raster`` holds: the index of each cell's nearest start, or the start
#: raster's own value there (as GRASS ``r.cost nearest=`` and ArcGIS cost allocation write it).
ALLOCATION_VALUES = ("index", "start-raster")


@dataclass(frozen=True)
class OutputOptions(_Validated):
    """What to write and how: output paths (None: not written; for ``geojson``: stdout on the
    command line) and the GeoJSON and overlay options."""

    projected: bool = option(
        False, "bool", flags=("--projected",),
        help="GeoJSON positions in the raster's CRS instead of WGS84 lon/lat.")
    precision: int = option(
        -1, "int", low=-1, flags=("--precision",), metavar="N",
        help="Decimal places of GeoJSON coordinates; -1: full precision.")
    indent: int | None = option(
        None, "int", low=0, flags=("--indent",), metavar="N",
        help="Indent the GeoJSON by N spaces (default: compact, one line).")
    png_size: int = option(
        1600, "int", low=64, high=20000, flags=("--png-size",), metavar="PIXELS",
        help="Longest side of the overlay's map: larger rasters are shrunk, smaller ones "
             "enlarged (nearest cell).")
    arrows: bool = option(
        False, "bool", flags=("--arrows",),
        help="Overlays: draw each unit's cheapest direction of travel as arrows.")
    hillshade: bool | None = option(
        None, "bool", flags=("--hillshade/--no-hillshade",),
        help="Overlays: shade the DEM's relief under the unit colours (default: on when the "
             "legend uses a DEM).")
    z: bool = option(
        False, "bool", flags=("--z",),
        help="LineStrings with Z: the DEM's height at each vertex, interpolated bilinearly "
             "(a legend with a DEM).")
    timings: bool = option(
        False, "bool", flags=("--timings",), column=False,
        help="Add the search's running time ('elapsed', seconds) to the GeoJSON properties "
             "and report it on stderr; GeoJSON then differs between runs.")
    direction_format: str = option(
        "anisonav", "choice", choices=DIRECTION_FORMATS, flags=("--direction-format",),
        help="--direction-raster's encoding: 'anisonav' (back_azimuth, back_dcol, back_drow) or "
             "'grass' (one band as r.cost outdir= writes it, which r.path follows; 4, 8 or 16 "
             "neighbours).")
    allocation_values: str = option(
        "index", "choice", choices=ALLOCATION_VALUES, flags=("--allocation-values",),
        help="--allocation-raster's values: 'index' (int32, the 0-based index of the nearest "
             "start in the order given; -1 unreached) or 'start-raster' (the --start-raster's "
             "own value at the nearest start, in its data type and nodata, as r.cost "
             "nearest= writes them; every start must come from --start-raster).")
    geojson: str | None = None
    png: str | None = None
    overlay_tif: str | None = None
    cost_raster: str | None = None
    direction_raster: str | None = None
    plot: str | None = None
    allocation_raster: str | None = None
    profile: str | None = None
    charge_raster: str | None = None

    @property
    def wants_cost_to_go(self) -> bool:
        """Whether an output needs the cost-to-go field of the start(s)."""
        return bool(self.cost_raster or self.direction_raster or self.plot
                    or self.allocation_raster or self.profile)

    @property
    def paths(self) -> list:
        """The output files named, in the order they are written."""
        return [p for p in (self.cost_raster, self.direction_raster, self.allocation_raster,
                            self.charge_raster, self.plot, self.profile, self.png,
                            self.overlay_tif, self.geojson)
                if p]


@dataclass(frozen=True)
class TerrainInputs(_Validated):
    """A terrain legend's inputs given instead of the legend's paths: the DEM and auxiliary
    rasters (``((name, path), ...)``, sorted as given); or that the raster is a cost surface."""

    dem: str | None = None
    rasters: tuple = ()
    cost_surface: bool = option(
        False, "bool", flags=("--cost-surface",),
        help="The raster holds costs per metre (a friction map, as r.cost's input): every cell "
             "isotropic at its own cost, nodata impassable; no --legend.")

    friction_per_cell: bool = option(
        False, "bool", flags=("--friction-per-cell",),
        help="With --cost-surface: the raster holds GRASS r.cost's friction, the cost of "
             "crossing one cell (divided by the cell's east-west size in metres, so costs "
             "equal r.cost's); 0 is a free cell, as r.cost takes it.")

    def __post_init__(self):
        super().__post_init__()
        if self.friction_per_cell and not self.cost_surface:
            raise InputError("--friction-per-cell is the convention of a cost surface's "
                             "values: give --cost-surface too")
        rasters = self.rasters.items() if isinstance(self.rasters, dict) else self.rasters
        object.__setattr__(self, "rasters", tuple((str(k), os.fspath(v)) for k, v in rasters))
        if self.dem is not None:
            object.__setattr__(self, "dem", os.fspath(self.dem))
        if self.cost_surface and self.given:
            raise InputError("--cost-surface reads the costs from the raster itself: it takes no "
                             "--dem or --raster (a legend's terrain inputs)")

    @property
    def raster_paths(self) -> dict:
        return dict(self.rasters)

    @property
    def given(self) -> bool:
        """Whether a DEM or auxiliary raster is given (overriding the legend's)."""
        return self.dem is not None or bool(self.rasters)


@dataclass(frozen=True)
class Query:
    """One planning query: everything ``anisonav plan`` is told.

    Attributes
    ----------
    raster, legend : str
        Paths of the label raster and the legend.
    points : Points
    search : SearchOptions
    terrain : TerrainInputs
    output : OutputOptions
    """

    raster: str | None
    legend: str
    points: Points = Points()
    search: SearchOptions = SearchOptions()
    terrain: TerrainInputs = TerrainInputs()
    output: OutputOptions = OutputOptions()

    def __post_init__(self):
        points = self.points
        if self.output.allocation_values == "start-raster" and (
                points.start_raster is None or points.starts or points.starts_file is not None):
            raise InputError("--allocation-values start-raster writes the start raster's values: "
                             "give the starts with --start-raster only (not --start or --starts)")

    @property
    def group_key(self) -> "GroupKey":
        """Queries with the same key share one field and one prepared graph."""
        return GroupKey(self.raster, self.legend, self.search, self.terrain)


class GroupKey(NamedTuple):
    """What a field and its prepared graph (a ``Planner``) depend on.

    Raster and legend come first: workers are chosen by them.
    """

    raster: str
    legend: str
    search: SearchOptions = SearchOptions()
    terrain: TerrainInputs = TerrainInputs()

    @property
    def inputs(self) -> tuple:
        """What the field alone depends on: raster, legend and terrain inputs."""
        return (self.raster, self.legend, self.terrain)
