"""The legend: YAML ground units → an immutable, validated :class:`Legend` (DESIGN §2).

A legend maps the label values of a raster to ground units::

    units:
      - value: 1              # label value in the raster
        name: road
        colour: "#7f7f7f"     # overlay colour (quote it: '#' starts a YAML comment)
        anisotropy: strong    # isotropic | weak | strong
        eigenvalues: [5, -3]  # [along, across (weak) / opposite (strong)]; or costs: [c1, c2]
        azimuth: 45           # degrees clockwise from grid north, of `along`
      - value: 2
        name: orchard
        anisotropy: isotropic
        eigenvalue: 50        # or cost: c (eigenvalue = c²)
      - value: 3
        name: lake
        impassable: true
    nodata: impassable        # or the name of a unit

Terrain-derived units (issue 7, ``docs/legend.md``) add two top-level keys and per-unit forms::

    rasters: {furrows: furrows.tif}      # auxiliary rasters on the label grid, paths relative
    terrain:                             # to the legend file
      dem: dem.tif                       # elevations in metres
      gain_per_metre_of_descent: 2       # every arc costs + k·Δh (a potential: no loop gains)
    units:
      - {value: 1, name: hill, anisotropy: strong, azimuth: uphill,
         eigenvalues: {function: tobler}, max_slope: 35}
      - {value: 2, name: field, anisotropy: weak, eigenvalues: [4, 9],
         azimuth: {raster: furrows}}
      - value: 3
        name: ploughed hillside
        anisotropy: mixed                # cost = weak part + strong part
        weak: {eigenvalues: [4, 9], azimuth: {raster: furrows}}
        strong: {eigenvalues: {slope_table: [[0, [1, 1]], [20, [9, 0.5]]]}, azimuth: uphill}

Every problem is collected (not just the first) and raised at once as a
:class:`~anisonav.errors.LegendError` whose lines read ``file:line: unit: what is wrong``.  Line
numbers come from the composed YAML node tree, so each key and value knows where it is.
"""
from __future__ import annotations

import difflib
import json
import math
import os
import re
from dataclasses import dataclass, replace
from functools import cached_property, lru_cache
from importlib import resources
from typing import NamedTuple

import numpy as np
import yaml

from ..errors import InputError, LegendError
from .tensors import ISOTROPIC, STRONG, WEAK, eigenvalue_from_cost, tensor

IMPASSABLE = "impassable"
MIXED = "mixed"
ANISOTROPIES = (ISOTROPIC, WEAK, STRONG, MIXED)
#: Azimuths derived from the DEM: the gradient's direction and its opposite.
UPHILL, DOWNHILL = "uphill", "downhill"
#: Slope functions known to ``eigenvalues: {function: NAME}``.
SLOPE_FUNCTIONS = ("tobler",)

# One shared NaN object: tuples compare items by identity first, so two impassable units parsed
# from the same text compare (and hash) equal.
_NAN = float("nan")
_TOP_KEYS = ("units", "nodata", "rasters", "terrain", "$schema")
_UNIT_KEYS = (
    "value", "name", "colour", "anisotropy", "eigenvalues", "eigenvalue", "costs", "cost",
    "azimuth", "impassable", "description", "max_slope", "weak", "strong",
)
_ALIASES = {"color": "colour"}
# The keys that describe a cost model, which an impassable unit must not have.
_MODEL_KEYS = ("anisotropy", "eigenvalues", "eigenvalue", "costs", "cost", "azimuth",
               "max_slope", "weak", "strong")
_COMPONENT_KEYS = ("eigenvalues", "costs", "azimuth")  # of a mixed unit's weak:/strong: blocks
_TERRAIN_KEYS = ("dem", "gain_per_metre_of_descent")
_TABLE_KEYS = ("slope_table",)
_FUNCTION_KEYS = ("function", "flat_cost")
_MERGE = "tag:yaml.org,2002:merge"
_HEX = re.compile(r"#(?:[0-9a-fA-F]{3}){1,2}")


@dataclass(frozen=True)
class SlopeTable:
    """Eigenvalues (or costs) tabulated against the DEM slope: ``{slope_table: [[s°, v], ...]}``.

    Linear interpolation in slope degrees of the quantity given (eigenvalues, or costs per
    metre turned into eigenvalues ``sign(c)·c²`` afterwards), clamped to the first and last
    entries outside the table.

    Attributes
    ----------
    slopes : tuple of float
        Slopes in degrees, strictly increasing, in [0, 90).
    values : tuple of tuple of float
        One entry per slope: ``(along, other)`` for weak/strong units, ``(λ,)`` for isotropic ones.
    of_costs : bool
        The values are costs per metre (given under ``costs:``/``cost:``), not eigenvalues.
    lines : tuple of int
        Line of each entry in the legend.
    """

    slopes: tuple[float, ...]
    values: tuple[tuple[float, ...], ...]
    of_costs: bool = False
    lines: tuple[int, ...] = ()

    @property
    def flat_eigenvalues(self) -> tuple[float, float]:
        """The eigenvalues on flat ground (slope 0: the first entry, as slopes are ≥ 0)."""
        return _pair_of(self.values[0], self.of_costs)


@dataclass(frozen=True)
class SlopeFunction:
    """Eigenvalues from a named function of the slope: ``{function: tobler, flat_cost: c}``.

    Attributes
    ----------
    name : {'tobler'}
    flat_cost : float
        Cost per metre on flat ground (the function's costs are relative to it).
    line : int
    """

    name: str
    flat_cost: float = 1.0
    line: int = 0

    @property
    def flat_eigenvalues(self) -> tuple[float, float]:
        lam = self.flat_cost * self.flat_cost
        return (lam, lam)


@dataclass(frozen=True)
class Component:
    """One tensor of a unit: its anisotropy, eigenvalues and orientation, fixed or per cell.

    A plain unit has one component (:attr:`Unit.parts`); a mixed unit a weak and a strong one,
    the cost of a displacement being the sum of their costs.

    Attributes
    ----------
    anisotropy : {'isotropic', 'weak', 'strong'}
    eigenvalues : (float, float)
        Fixed eigenvalues, or those on flat ground when ``slope_model`` is set.
    azimuth : float
        Fixed azimuth (degrees clockwise from grid north); 0 when it comes from a raster/DEM.
    azimuth_from : {None, 'raster', 'uphill', 'downhill'}
        Where a per-cell azimuth comes from; None: the fixed ``azimuth``.
    raster : str or None
        Name of the azimuth raster (``azimuth_from == 'raster'``).
    slope_model : SlopeTable, SlopeFunction or None
        Slope-dependent eigenvalues; None: the fixed ``eigenvalues``.
    """

    anisotropy: str
    eigenvalues: tuple[float, float]
    azimuth: float = 0.0
    azimuth_from: str | None = None
    raster: str | None = None
    slope_model: SlopeTable | SlopeFunction | None = None

    @property
    def varies(self) -> bool:
        """Whether the tensor may differ from cell to cell."""
        return self.azimuth_from is not None or self.slope_model is not None

    @property
    def uses_dem(self) -> bool:
        return self.azimuth_from in (UPHILL, DOWNHILL) or self.slope_model is not None

    @property
    def matrix(self) -> np.ndarray:
        """The tensor ``A`` with the fixed (or flat-ground) eigenvalues and the fixed azimuth."""
        return tensor(self.anisotropy, self.eigenvalues, self.azimuth)


@dataclass(frozen=True)
class Unit:
    """One ground unit of a legend.

    Attributes
    ----------
    value : int
        Label value of the unit's cells in the raster.
    name : str
    anisotropy : {'isotropic', 'weak', 'strong', 'mixed'}
        ``'isotropic'`` for impassable units; ``'mixed'``: see ``components``.
    eigenvalues : (float, float)
        ``(along, across)`` for weak, ``(along, opposite)`` for strong, ``(λ, λ)`` for isotropic
        units; ``(nan, nan)`` for impassable and mixed ones.  With ``slope_model``, the values on
        flat ground.
    azimuth : float
        Direction of ``along``, degrees clockwise from grid north, in [0, 360); 0 when
        meaningless (isotropic, impassable, mixed) or per cell (``azimuth_from``).
    impassable : bool
    colour : str or None
        Overlay colour as lower-case ``'#rrggbb'``.
    line : int
        1-based line of the legend where the unit's mapping starts.
    azimuth_from : {None, 'raster', 'uphill', 'downhill'}
        Per-cell azimuth source; None: the fixed ``azimuth``.
    raster : str or None
        Name (in :attr:`Legend.rasters`) of the azimuth raster.
    slope_model : SlopeTable, SlopeFunction or None
        Slope-dependent eigenvalues.
    max_slope : float or None
        Cells of the unit steeper than this (degrees) are impassable.
    components : tuple of Component
        ``(weak, strong)`` of a mixed unit; empty otherwise (see :attr:`parts`).
    """

    value: int
    name: str
    anisotropy: str
    eigenvalues: tuple[float, float]
    azimuth: float
    impassable: bool
    colour: str | None
    line: int
    azimuth_from: str | None = None
    raster: str | None = None
    slope_model: SlopeTable | SlopeFunction | None = None
    max_slope: float | None = None
    components: tuple[Component, ...] = ()

    @property
    def matrix(self) -> np.ndarray:
        """The unit's symmetric 2×2 tensor ``A`` (a fresh array on each call).

        For a unit whose tensor varies per cell, the one with the fixed (or flat-ground)
        eigenvalues and the fixed azimuth (0 when per cell).

        Raises
        ------
        ValueError
            For an impassable unit, which has no tensor, and a mixed one, which has two
            (see :attr:`parts`).
        """
        if self.impassable:
            raise ValueError(f"unit {self.name!r} is impassable and has no tensor")
        if self.anisotropy == MIXED:
            raise ValueError(f"unit {self.name!r} is mixed: it has a weak and a strong tensor "
                             "(see Unit.parts)")
        return tensor(self.anisotropy, self.eigenvalues, self.azimuth)

    @property
    def parts(self) -> tuple[Component, ...]:
        """The unit's tensors: ``(weak, strong)`` if mixed, else one; empty if impassable."""
        if self.impassable:
            return ()
        if self.components:
            return self.components
        return (Component(self.anisotropy, self.eigenvalues, self.azimuth, self.azimuth_from,
                          self.raster, self.slope_model),)

    @property
    def per_cell(self) -> bool:
        """Whether the unit's cells need per-cell cost coefficients (mixed, or varying tensor)."""
        return bool(self.components) or any(part.varies for part in self.parts)

    @property
    def uses_dem(self) -> bool:
        """Whether the unit needs the DEM (uphill/downhill azimuth, slope model, max_slope)."""
        return self.max_slope is not None or any(part.uses_dem for part in self.parts)

    @property
    def rasters_used(self) -> tuple[str, ...]:
        """Names of the auxiliary rasters the unit reads."""
        return tuple(part.raster for part in self.parts if part.raster is not None)


@dataclass(frozen=True)
class RasterRef:
    """An auxiliary raster declared under ``rasters:`` (``name: path``)."""

    name: str
    path: str
    line: int


@dataclass(frozen=True)
class Terrain:
    """The ``terrain:`` block: the DEM and the descent gain ``k``.

    Attributes
    ----------
    dem : str or None
        Path of the DEM (elevations in metres) as written, relative to the legend file.
    gain_per_metre_of_descent : float
        ``k ≥ 0``: every arc P→Q costs ``+ k·(h_Q − h_P)`` more.
    line : int
        Line of the ``terrain:`` key.
    """

    dem: str | None = None
    gain_per_metre_of_descent: float = 0.0
    line: int = 0


@dataclass(frozen=True)
class Legend:
    """A validated legend: the ground units of a label raster.

    Attributes
    ----------
    units : tuple of Unit
        In file order.
    nodata : str
        ``'impassable'``, or the name of the unit that the raster's nodata cells belong to.
    source : str
        The file the legend was read from, or ``'<string>'``.
    rasters : tuple of RasterRef
        Auxiliary rasters (``rasters:``), in file order.
    terrain : Terrain or None
        The ``terrain:`` block.
    """

    units: tuple[Unit, ...]
    nodata: str = IMPASSABLE
    source: str = "<string>"
    rasters: tuple[RasterRef, ...] = ()
    terrain: Terrain | None = None

    def resolve(self, path: str) -> str:
        """A path of the legend, relative to the legend file's folder (the current one for text)."""
        if os.path.isabs(path) or self.source == "<string>" or "://" in path:
            return path
        return os.path.join(os.path.dirname(self.source), path)

    @property
    def raster_paths(self) -> dict:
        """``{name: resolved path}`` of the auxiliary rasters."""
        return {ref.name: self.resolve(ref.path) for ref in self.rasters}

    @property
    def dem_path(self) -> str | None:
        """The DEM's resolved path, or None."""
        if self.terrain is None or self.terrain.dem is None:
            return None
        return self.resolve(self.terrain.dem)

    @property
    def descent_gain(self) -> float:
        """``k`` of ``terrain: gain_per_metre_of_descent`` (0 without it)."""
        return 0.0 if self.terrain is None else self.terrain.gain_per_metre_of_descent

    @property
    def needs_dem(self) -> bool:
        """Whether compiling a map needs the DEM."""
        return self.descent_gain > 0 or any(unit.uses_dem for unit in self.units)

    @property
    def needs_terrain(self) -> bool:
        """Whether any terrain feature is used (else ``compile_field`` alone compiles the map)."""
        return self.needs_dem or any(unit.per_cell for unit in self.units)

    @cached_property
    def _by_value(self) -> dict:
        return {unit.value: unit for unit in self.units}

    @cached_property
    def _by_name(self) -> dict:
        return {unit.name: unit for unit in self.units}

    def unit_for_value(self, value) -> Unit | None:
        """The unit of a raster label value (an integral float or numpy scalar matches), or None."""
        if isinstance(value, np.ndarray) and value.ndim == 0:
            value = value.item()
        try:
            return self._by_value.get(value)
        except TypeError:  # unhashable: not a label value
            return None

    def unit_named(self, name) -> Unit | None:
        """The unit called ``name``, or None."""
        return self._by_name.get(name) if isinstance(name, str) else None

    @property
    def values(self) -> tuple[int, ...]:
        """The label values of the units, in file order."""
        return tuple(unit.value for unit in self.units)


def load_legend(path) -> Legend:
    """Read and validate a legend file.

    Parameters
    ----------
    path : str or os.PathLike

    Raises
    ------
    InputError
        The file cannot be read.
    LegendError
        The file is not a valid legend; every problem is listed.
    """
    source = os.fspath(path)
    try:
        with open(source, "rb") as handle:
            data = handle.read()
    except OSError as err:
        raise InputError(f"{source}: cannot read the legend: {err.strerror or err}") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        raise LegendError([
            f"{source}:{line}: legend: not a UTF-8 text file (byte 0x{data[err.start]:02x} at "
            f"offset {err.start}); a legend is a YAML text file"
        ]) from None
    return parse_legend(text, source)


def parse_legend(text: str, source: str = "<string>") -> Legend:
    """Validate legend YAML text.

    Parameters
    ----------
    text : str
        The YAML document.
    source : str
        Name used in the messages (a file path).

    Raises
    ------
    LegendError
        Every problem found, each ``source:line: unit: what is wrong``.
    """
    problems = _Problems(source)
    root = _compose(text, problems)
    legend = None if problems.items else _read_legend(root, problems)
    problems.raise_if_any()
    return legend


@lru_cache(maxsize=None)
def _schema_text() -> str:
    return resources.files(__package__).joinpath("legend.schema.json").read_text("utf-8")


def legend_schema() -> dict:
    """The JSON Schema (draft 2020-12) of the legend format, for editors and other tools.

    The schema checks the shape of a legend; :func:`parse_legend` is the authority (it also checks
    colour names, duplicates, ``nodata`` and negative loops).
    """
    return json.loads(_schema_text())


# -- problems ---------------------------------------------------------------------------------

class _Problems:
    """The problems found so far, kept with their line so that they are reported in file order."""

    def __init__(self, source: str):
        self.source = source
        self.items: list[tuple[int, str]] = []

    def add(self, where, who: str, what: str) -> None:
        line = where if isinstance(where, int) else _line(where)
        self.items.append((line, f"{self.source}:{line}: {who}: {what}"))

    def raise_if_any(self) -> None:
        if self.items:
            raise LegendError([text for _, text in sorted(self.items, key=lambda item: item[0])])


class _Invalid(Exception):
    """A value that a converter refuses; ``node`` (if any) locates it better than its key."""

    def __init__(self, message: str, node=None):
        super().__init__(message)
        self.node = node


def _line(node) -> int:
    return node.start_mark.line + 1


def _suggest(word, candidates) -> str:
    close = difflib.get_close_matches(str(word), list(candidates), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _describe(value) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    if isinstance(value, str):
        return f"the text {value!r}"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return repr(value)


# -- YAML -------------------------------------------------------------------------------------

def _compose(text, problems: _Problems):
    """The YAML node tree of ``text``, or None with the reason recorded."""
    if not isinstance(text, str) or "\x00" in text:
        problems.add(1, "legend", "not a text file (it holds binary data); a legend is YAML text")
        return None
    try:
        return yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as err:
        problems.add(*_yaml_problem(err, text))
        return None


def _yaml_problem(err: yaml.YAMLError, text: str) -> tuple[int, str, str]:
    mark = getattr(err, "problem_mark", None)
    if mark is None:  # a ReaderError: a character that YAML refuses
        line = text.count("\n", 0, getattr(err, "position", 0)) + 1
        return line, "legend", f"not a YAML text file: {getattr(err, 'reason', err)}"
    what = f"invalid YAML: {err.problem}"
    context_mark = getattr(err, "context_mark", None)
    if err.context and context_mark is not None:
        what += f" ({err.context} at line {context_mark.line + 1})"
    if "'\\t'" in str(err.problem):  # PyYAML's "found character '\t' that cannot start any token"
        what += "; indent with spaces, not tabs"
    return mark.line + 1, "legend", what


def _construct(node, loader):
    """The Python value of a node; a value that YAML cannot build is refused."""
    try:
        return loader.construct_object(node, deep=True)
    except (yaml.YAMLError, TypeError) as err:
        raise _Invalid(f"cannot be read: {getattr(err, 'problem', None) or err}") from None


def _pairs(node, bad: list, _inside=()) -> list:
    """The (key node, value node) pairs of a mapping, with ``<<: *anchor`` merges resolved.

    As in YAML, the mapping's own keys win over merged ones, and earlier merged mappings over
    later ones.  The tree is not modified: anchors are shared between the mappings using them.
    The ``<<`` key nodes of merges that are not of mappings are appended to ``bad``.
    """
    own, merged = [], []
    for key_node, value_node in node.value:
        if key_node.tag != _MERGE:
            own.append((key_node, value_node))
            continue
        sources = value_node.value if isinstance(value_node, yaml.SequenceNode) else [value_node]
        for source in sources:
            if not isinstance(source, yaml.MappingNode) or source in _inside:
                bad.append(key_node)
            else:
                merged += _pairs(source, bad, (*_inside, node))
    taken = {key.value for key, _ in own}
    for key_node, value_node in merged:
        if key_node.value not in taken:
            taken.add(key_node.value)
            own.append((key_node, value_node))
    return own


def _fields(pairs, bad_merges, allowed, who, problems, aliases=None) -> dict:
    """``{key: (key_node, value_node)}`` of mapping pairs; unknown and repeated keys reported.

    ``aliases`` maps other spellings to their key (``color`` → ``colour``).
    """
    for key_node in bad_merges:
        problems.add(key_node, who, "'<<' must merge mappings ('*anchor's of mappings)")
    aliases = aliases or {}
    fields = {}
    for key_node, value_node in pairs:
        key = key_node.value if isinstance(key_node, yaml.ScalarNode) else "<non-text key>"
        canonical = aliases.get(key, key)
        if canonical not in allowed:
            problems.add(key_node, who, f"unknown key {key!r}{_suggest(key, [*allowed, *aliases])}")
        elif canonical in fields:
            first = fields[canonical][0]
            same = "given twice" if first.value == key else f"the same field as {first.value!r}"
            problems.add(key_node, who, f"{key!r} is {same} (line {_line(first)}); give it once")
        else:
            fields[canonical] = (key_node, value_node)
    return fields


# -- converters: (value node, loader) -> Python value, or _Invalid ----------------------------

def _to_int(node, loader) -> int:
    value = _construct(node, loader)
    if type(value) is not int:
        raise _Invalid(f"must be an integer, got {_describe(value)}")
    return value


def _to_text(node, loader) -> str:
    value = _construct(node, loader)
    if not isinstance(value, str) or not value.strip():
        hint = " (quote it)" if isinstance(value, (bool, int, float)) else ""
        raise _Invalid(f"must be a non-empty string, got {_describe(value)}{hint}")
    return value


def _to_bool(node, loader) -> bool:
    value = _construct(node, loader)
    if not isinstance(value, bool):
        raise _Invalid(f"must be true or false, got {_describe(value)}")
    return value


def _to_anisotropy(node, loader) -> str:
    value = _construct(node, loader)
    if value not in ANISOTROPIES:
        raise _Invalid(
            f"must be one of {', '.join(ANISOTROPIES)}, got {_describe(value)}"
            + _suggest(str(value).lower(), ANISOTROPIES)
        )
    return value


def _to_number(node, loader) -> float:
    value = _construct(node, loader)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _Invalid(f"must be a number, got {_describe(value)}{_number_hint(value)}", node)
    if not math.isfinite(value):
        raise _Invalid(f"must be a finite number, got {value}", node)
    return float(value)


def _number_hint(value) -> str:
    """Why YAML turned what looks like a number into text (quotes, or PyYAML's exponents)."""
    try:
        float(value)
    except (TypeError, ValueError):
        return ""
    return "; YAML reads it as text: do not quote numbers, and write exponents as 1.0e+3"


def _to_non_negative(node, loader) -> float:
    value = _to_number(node, loader)
    if value < 0:
        raise _Invalid(f"must be ≥ 0, got {value:g} (gains need anisotropy: strong)")
    return value


def _to_squared_cost(node, loader) -> float:
    return _to_non_negative(node, loader) ** 2


def _to_pair(node, loader) -> tuple[float, float]:
    if not isinstance(node, yaml.SequenceNode):
        raise _Invalid(f"must be a list of 2 numbers, got {_describe(_construct(node, loader))}")
    if len(node.value) != 2:
        raise _Invalid(f"must be a list of exactly 2 numbers, got {len(node.value)}")
    pair, wrong = [], []
    for position, item in enumerate(node.value, start=1):
        try:
            pair.append(_to_number(item, loader))
        except _Invalid as err:
            wrong.append((f"item {position} {err}", item))
    if wrong:  # both items, if both are wrong, located at the first
        raise _Invalid("; ".join(text for text, _ in wrong), wrong[0][1])
    return tuple(pair)


def _to_eigenvalues_from_costs(node, loader) -> tuple[float, float]:
    return tuple(eigenvalue_from_cost(cost) for cost in _to_pair(node, loader))


def _to_azimuth(node, loader) -> float:
    azimuth = _to_number(node, loader) % 360.0
    return 0.0 if azimuth == 360.0 else azimuth  # a tiny negative azimuth rounds up to 360


# -- converters of the terrain forms (issue 7) -------------------------------------------------

class _AzimuthSpec(NamedTuple):
    """A converted ``azimuth``: fixed degrees, or where the per-cell azimuth comes from."""

    azimuth: float
    source: str | None  # None (fixed), 'raster', 'uphill', 'downhill'
    raster: str | None
    node: object


_AZIMUTH_FORMS = ("a number (degrees clockwise from grid north), 'uphill', 'downhill' or "
                  "{raster: NAME}")


def _key_text(key_node) -> str:
    return key_node.value if isinstance(key_node, yaml.ScalarNode) else "<non-text key>"


def _mapping_keys(node) -> dict:
    """``{key: (key node, value node)}`` of a small mapping (the first of repeated keys wins)."""
    keys = {}
    for key_node, value_node in _pairs(node, []):
        keys.setdefault(_key_text(key_node), (key_node, value_node))
    return keys


def _unknown(keys, allowed) -> str | None:
    extra = [key for key in keys if key not in allowed]
    return f"unknown key {extra[0]!r}{_suggest(extra[0], allowed)}" if extra else None


def _to_azimuth_spec(node, loader) -> _AzimuthSpec:
    if isinstance(node, yaml.MappingNode):
        return _AzimuthSpec(0.0, "raster", _to_raster_name(node, loader), node)
    value = _construct(node, loader)
    if isinstance(value, str) and value in (UPHILL, DOWNHILL):
        return _AzimuthSpec(0.0, value, None, node)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = _number_hint(value)
        if not hint and isinstance(value, str):
            hint = _suggest(value.lower(), (UPHILL, DOWNHILL))
        raise _Invalid(f"must be {_AZIMUTH_FORMS}, got {_describe(value)}{hint}", node)
    return _AzimuthSpec(_to_azimuth(node, loader), None, None, node)


def _to_raster_name(node, loader) -> str:
    keys = _mapping_keys(node)
    problem = _unknown(keys, ("raster",)) or (None if "raster" in keys else "no 'raster' key")
    if problem:
        raise _Invalid(f"must be {_AZIMUTH_FORMS}; this mapping has {problem}", node)
    value_node = keys["raster"][1]
    try:
        return _to_text(value_node, loader)
    except _Invalid as err:
        raise _Invalid(f"raster {err}", value_node) from None


def _to_pair_or_model(node, loader):
    """``eigenvalues:``: a pair, or a slope model (:class:`SlopeTable`, :class:`SlopeFunction`)."""
    if isinstance(node, yaml.MappingNode):
        return _to_slope_model(node, loader, of_costs=False, size=2)
    return _to_pair(node, loader)


def _to_costs_or_model(node, loader):
    """``costs:``: a pair of costs (→ eigenvalues), or a slope model of costs."""
    if isinstance(node, yaml.MappingNode):
        return _to_slope_model(node, loader, of_costs=True, size=2)
    return _to_eigenvalues_from_costs(node, loader)


def _to_eigenvalue_or_table(node, loader):
    """Isotropic ``eigenvalue:``: a number ≥ 0, or ``{slope_table: [[s°, λ], ...]}``."""
    if isinstance(node, yaml.MappingNode):
        return _to_slope_model(node, loader, of_costs=False, size=1)
    return _to_non_negative(node, loader)


def _to_cost_or_table(node, loader):
    """Isotropic ``cost:``: a number ≥ 0 (→ λ = c²), or ``{slope_table: [[s°, c], ...]}``."""
    if isinstance(node, yaml.MappingNode):
        return _to_slope_model(node, loader, of_costs=True, size=1)
    return _to_squared_cost(node, loader)


def _model_forms(size: int) -> str:
    if size == 1:
        return "a number ≥ 0 or {slope_table: [[slope°, value], ...]}"
    return ("a list of 2 numbers, {slope_table: [[slope°, [along, other]], ...]} or "
            "{function: tobler}")


def _to_slope_model(node, loader, of_costs: bool, size: int):
    keys = _mapping_keys(node)
    if "slope_table" in keys and "function" in keys:
        raise _Invalid("give either 'slope_table' or 'function', not both", keys["function"][0])
    if "slope_table" in keys:
        problem = _unknown(keys, _TABLE_KEYS)
        if problem is None:
            return _to_slope_table(keys["slope_table"][1], loader, of_costs, size)
    elif "function" in keys:
        if size == 1:
            raise _Invalid("{function: ...} is for strong units, whose costs differ uphill and "
                           "downhill; an isotropic unit takes a number or {slope_table: ...}", node)
        problem = _unknown(keys, _FUNCTION_KEYS)
        if problem is None:
            return _to_slope_function(keys, loader, node)
    else:
        problem = _unknown(keys, ("slope_table", "function")) or "no key"
    raise _Invalid(f"must be {_model_forms(size)}, got a mapping with {problem}", node)


def _to_slope_function(keys, loader, node) -> SlopeFunction:
    function_node = keys["function"][1]
    name = _construct(function_node, loader)
    if name not in SLOPE_FUNCTIONS:
        raise _Invalid(f"function must be one of {', '.join(SLOPE_FUNCTIONS)}, got "
                       f"{_describe(name)}{_suggest(str(name).lower(), SLOPE_FUNCTIONS)}",
                       function_node)
    flat_cost = 1.0
    if "flat_cost" in keys:
        cost_node = keys["flat_cost"][1]
        try:
            flat_cost = _to_number(cost_node, loader)
        except _Invalid as err:
            raise _Invalid(f"flat_cost {err}", cost_node) from None
        if flat_cost <= 0:
            raise _Invalid(f"flat_cost must be > 0 (the cost per metre on flat ground), got "
                           f"{flat_cost:g}", cost_node)
    return SlopeFunction(name, flat_cost, _line(node))


def _to_slope_table(node, loader, of_costs: bool, size: int) -> SlopeTable:
    what = "λ" if size == 1 else "[along, other]"
    if not isinstance(node, yaml.SequenceNode) or not node.value:
        got = "an empty list" if isinstance(node, yaml.SequenceNode) else \
            _describe(_safe_construct(node, loader))
        raise _Invalid(f"slope_table must be a non-empty list of [slope°, {what}] entries, "
                       f"got {got}", node)
    slopes, values, lines, wrong = [], [], [], []
    for position, item in enumerate(node.value, start=1):
        try:
            slope, value = _to_table_entry(item, loader, size, what)
        except _Invalid as err:
            wrong.append((f"slope_table entry {position}: {err}", err.node or item))
            continue
        if slopes and slope <= slopes[-1]:
            wrong.append((f"slope_table entry {position}: slopes must increase strictly "
                           f"({slopes[-1]:g}° then {slope:g}°)", item))
        slopes.append(slope)
        values.append(value)
        lines.append(_line(item))
    if wrong:
        raise _Invalid("; ".join(text for text, _ in wrong), wrong[0][1])
    return SlopeTable(tuple(slopes), tuple(values), of_costs, tuple(lines))


def _to_table_entry(item, loader, size: int, what: str):
    if not isinstance(item, yaml.SequenceNode) or len(item.value) != 2:
        raise _Invalid(f"must be [slope°, {what}], got "
                       f"{_describe(_safe_construct(item, loader))}", item)
    slope = _to_number(item.value[0], loader)
    if not 0 <= slope < 90:
        raise _Invalid(f"slope must be in [0, 90) degrees, got {slope:g}", item.value[0])
    if size == 1:
        return slope, (_to_non_negative(item.value[1], loader),)
    return slope, _to_pair(item.value[1], loader)


def _to_max_slope(node, loader) -> float:
    value = _to_number(node, loader)
    if not 0 < value <= 90:
        raise _Invalid(f"must be in (0, 90] degrees, got {value:g}", node)
    return value


def _to_gain(node, loader) -> float:
    value = _to_number(node, loader)
    if value < 0:
        raise _Invalid(f"must be ≥ 0 (a gain of k per metre of descent), got {value:g}", node)
    return value


def _pair_of(values, of_costs: bool) -> tuple[float, float]:
    """Eigenvalues of a table entry: ``(a, b)`` or ``(λ,)`` (→ ``(λ, λ)``), costs converted."""
    lam = tuple(eigenvalue_from_cost(v) if of_costs else float(v) for v in values)
    return lam * 2 if len(lam) == 1 else lam


def _to_colour(node, loader) -> str:
    import matplotlib.colors as mcolors

    value = _construct(node, loader)
    if value is None:
        raise _Invalid("is empty; quote hex colours, as '#' starts a YAML comment: "
                       "colour: \"#7f7f7f\"")
    if not isinstance(value, str):
        raise _Invalid(f"must be '#rrggbb', '#rgb' or a colour name, got {_describe(value)}")
    text = value.strip()
    if _HEX.fullmatch(text):
        return mcolors.to_hex(text)
    # Only names: matplotlib's other forms ('C0', '0.5', RGBA) depend on settings or lose alpha.
    names = mcolors.get_named_colors_mapping()
    key = text if text in names else text.lower()
    if key not in names:
        raise _Invalid(f"must be '#rrggbb', '#rgb' or a colour name, got {value!r}"
                       + _suggest(key, names))
    return mcolors.to_hex(names[key])


# -- units ------------------------------------------------------------------------------------

def _unit_label(pairs, index: int, loader) -> str:
    """The unit's name if it has a usable one (so that every message names it), else 'unit #i'."""
    for key_node, value_node in pairs:
        if key_node.value == "name" and isinstance(value_node, yaml.ScalarNode):
            try:
                return _to_text(value_node, loader)
            except _Invalid:
                break
    return f"unit #{index}"


class _UnitReader:
    """Reads the fields of one unit mapping, recording each problem under the unit's label."""

    def __init__(self, node, index: int, problems: _Problems, loader, env=None, *,
                 allowed=_UNIT_KEYS, who: str | None = None):
        self.node = node
        self.problems = problems
        self.loader = loader
        self.env = env if env is not None else _Env()
        self.start = len(problems.items)
        bad_merges = []
        pairs = _pairs(node, bad_merges)
        self.who = who or _unit_label(pairs, index, loader)
        aliases = _ALIASES if allowed is _UNIT_KEYS else None
        self.fields = _fields(pairs, bad_merges, allowed, self.who, problems, aliases)

    def __contains__(self, key) -> bool:
        return key in self.fields

    @property
    def ok(self) -> bool:
        return len(self.problems.items) == self.start

    def problem(self, key, what: str) -> None:
        """Record a problem at ``key``'s line (the unit's line if the key is absent)."""
        where = self.fields[key][0] if key in self.fields else self.node
        self.problems.add(where, self.who, what)

    def get(self, key, convert, default=None):
        """The converted value of ``key``, ``default`` if absent, None if refused."""
        if key not in self.fields:
            return default
        key_node, value_node = self.fields[key]
        try:
            return convert(value_node, self.loader)
        except _Invalid as err:
            label = self.fields[key][0].value
            self.problems.add(err.node or key_node, self.who, f"{label} {err}")
            return None

    def require(self, key, convert, hint: str = ""):
        if key not in self.fields:
            self.problem(key, f"missing {key!r}{hint}")
            return None
        return self.get(key, convert)

    def one_of(self, options: dict, hint: str):
        """``(key, value)`` of the one key of ``options`` given; neither or both is a problem."""
        given = [key for key in options if key in self.fields]
        choices = " or ".join(map(repr, options))
        if not given:
            self.problem(None, f"missing {choices}{hint}")
        elif len(given) > 1:
            self.problem(given[-1], f"give either {choices}, not both")
        else:
            return given[0], self.get(given[0], options[given[0]])
        return None, None

    def refuse(self, keys, why: str) -> None:
        for key in keys:
            if key in self.fields:
                self.problem(key, f"{self.fields[key][0].value!r} {why}")


class _Env(NamedTuple):
    """What units may refer to: declared raster names (``{name: line}``) and whether a DEM is.

    None means unknown (that block of the legend has problems): nothing is checked against it.
    """

    rasters: dict | None = None
    dem: bool | None = None


class _Model(NamedTuple):
    """The cost model of a passable unit, as read."""

    kind: str
    eigenvalues: tuple
    azimuth: float
    azimuth_from: str | None = None
    raster: str | None = None
    slope_model: object = None
    max_slope: float | None = None
    components: tuple = ()


def _read_unit(node, index: int, problems: _Problems, loader, seen: dict,
               env: _Env | None = None) -> Unit | None:
    """One unit, or None if it has problems (all of them recorded).

    ``seen`` maps ``'value'`` and ``'name'`` to ``{key: (unit label, line)}`` of earlier units;
    ``env`` tells which rasters and DEM the legend declares.
    """
    if not isinstance(node, yaml.MappingNode):
        problems.add(node, f"unit #{index}", "must be a mapping of fields (value, name, ...), "
                     f"got {_describe(_safe_construct(node, loader))}")
        return None
    reader = _UnitReader(node, index, problems, loader, env)
    name = reader.require("name", _to_text)
    value = reader.require("value", _to_int)
    for key, given in (("value", value), ("name", name)):
        _check_unique(reader, key, given, seen[key])
    colour = reader.get("colour", _to_colour)
    reader.get("description", _to_text)
    impassable = reader.get("impassable", _to_bool, default=False)
    if impassable:
        reader.refuse(_MODEL_KEYS, "makes no sense for an impassable unit: remove it")
        model = _Model(ISOTROPIC, (_NAN, _NAN), 0.0)
    elif impassable is False:
        model = _read_model(reader)
    else:  # a refused 'impassable': whether a model is needed is unknown, so none is asked for
        return None
    if not reader.ok or model is None:
        return None
    return Unit(value, name, model.kind, model.eigenvalues, model.azimuth, impassable, colour,
                _line(node), model.azimuth_from, model.raster, model.slope_model,
                model.max_slope, model.components)


def _check_unique(reader: _UnitReader, key: str, given, seen: dict) -> None:
    """Report a value or name that an earlier unit already has, on the later unit."""
    if given is None:
        return
    if given in seen:
        who, line = seen[given]
        whose = "" if key == "name" else f" ({who})"
        reader.problem(key, f"{key} {given!r} is already used by the unit at line {line}{whose}")
    else:
        seen[given] = (reader.who, _line(reader.node))


def _read_model(reader: _UnitReader) -> _Model | None:
    """The cost model of a passable unit (None if it cannot be read)."""
    kind = reader.require("anisotropy", _to_anisotropy,
                          " (isotropic, weak or strong; or impassable: true)")
    if kind is None:
        return None
    if kind != MIXED:
        reader.refuse(("weak", "strong"), "is for mixed units (anisotropy: mixed), which "
                      "combine a weak and a strong tensor")
    model = _MODEL_READERS[kind](reader, kind)
    max_slope = reader.get("max_slope", _to_max_slope)
    if max_slope is not None:
        _need_dem(reader, reader.fields["max_slope"][0], "max_slope")
    return None if model is None else model._replace(max_slope=max_slope)


def _need_dem(reader: _UnitReader, where, what: str) -> None:
    if reader.env.dem is False:
        reader.problems.add(where, reader.who, f"{what} needs a DEM: declare it with "
                            "'terrain: {dem: PATH}'")


def _read_isotropic(reader: _UnitReader, kind: str) -> _Model:
    reader.refuse(("eigenvalues", "costs"), "is for weak and strong units: an isotropic unit "
                  "takes 'eigenvalue: λ' or 'cost: c'")
    reader.refuse(("azimuth",), "makes no sense for an isotropic unit: remove it")
    key, lam = reader.one_of({"eigenvalue": _to_eigenvalue_or_table, "cost": _to_cost_or_table},
                             " (an isotropic unit needs 'eigenvalue: λ' or 'cost: c')")
    if isinstance(lam, SlopeTable):
        _need_dem(reader, reader.fields[key][0], f"{key} {{slope_table: ...}}")
        return _Model(kind, lam.flat_eigenvalues, 0.0, slope_model=lam)
    return _Model(kind, None if lam is None else (lam, lam), 0.0)


def _read_anisotropic(reader: _UnitReader, kind: str) -> _Model:
    reader.refuse(("eigenvalue", "cost"), f"is for isotropic units: a {kind} unit takes "
                  "'eigenvalues: [along, other]' or 'costs: [along, other]'")
    key, lam = reader.one_of({"eigenvalues": _to_pair_or_model, "costs": _to_costs_or_model},
                             f" (a {kind} unit needs 'eigenvalues: [along, other]' or "
                             "'costs: [along, other]')")
    spec = reader.require("azimuth", _to_azimuth_spec, " (degrees clockwise from grid north)")
    if spec is not None:
        _check_azimuth_source(reader, spec)
    slope_model = None
    if isinstance(lam, (SlopeTable, SlopeFunction)):
        slope_model = lam
        _check_slope_model(reader, key, kind, lam, spec)
        lam = lam.flat_eigenvalues
    elif lam is not None:
        reason = _SHAPE_CHECKS[kind](lam)
        if reason:
            origin = " (from costs)" if key == "costs" else ""
            reader.problem(key, f"eigenvalues{origin} ({lam[0]:g}, {lam[1]:g}) {reason}")
    if spec is None:
        return _Model(kind, lam, None)
    return _Model(kind, lam, spec.azimuth, spec.source, spec.raster, slope_model)


def _check_azimuth_source(reader: _UnitReader, spec: _AzimuthSpec) -> None:
    """A DEM for uphill/downhill; a declared raster for ``{raster: NAME}``."""
    if spec.source in (UPHILL, DOWNHILL):
        _need_dem(reader, spec.node, f"azimuth {spec.source!r}")
    declared = reader.env.rasters
    if spec.source != "raster" or declared is None or spec.raster in declared:
        return
    if declared:
        hint = _suggest(spec.raster, declared) or f" (declared: {', '.join(declared)})"
    else:
        hint = " (the legend has no 'rasters:' block; add 'rasters: {NAME: PATH}')"
    reader.problems.add(spec.node, reader.who, f"azimuth names raster {spec.raster!r}, which "
                        f"'rasters:' does not declare{hint}")


def _check_slope_model(reader: _UnitReader, key: str, kind: str, model, spec) -> None:
    """Tobler needs a strong unit oriented by the DEM; every table entry must be a valid unit."""
    where = reader.fields[key][0]
    if isinstance(model, SlopeFunction):
        _need_dem(reader, where, f"{key} {{function: {model.name}}}")
        if kind != STRONG:
            reader.problem(key, f"{key} {{function: {model.name}}} is for strong units: its "
                           f"costs differ uphill and downhill, and a {kind} unit costs the same "
                           "both ways")
        elif spec is not None and spec.source not in (UPHILL, DOWNHILL):
            reader.problem(key, f"{key} {{function: {model.name}}} gives the costs up and down "
                           "the slope: it needs 'azimuth: uphill' (or downhill)")
        return
    _need_dem(reader, where, f"{key} {{slope_table: ...}}")
    origin = " (from costs)" if model.of_costs else ""
    for slope, values, line in zip(model.slopes, model.values, model.lines):
        lam = _pair_of(values, model.of_costs)
        reason = _SHAPE_CHECKS[kind](lam)
        if reason:
            reader.problems.add(line, reader.who, f"{key} slope_table entry at {slope:g}°: "
                                f"eigenvalues{origin} ({lam[0]:g}, {lam[1]:g}) {reason}")


def _read_mixed(reader: _UnitReader, kind: str) -> _Model | None:
    """A weak and a strong component, each in its own block; the costs add up."""
    reader.refuse(("eigenvalues", "costs", "eigenvalue", "cost", "azimuth"),
                  "is for the 'weak:' and 'strong:' blocks of a mixed unit: move it there")
    parts = []
    for block in (WEAK, STRONG):
        if block not in reader:
            reader.problem(None, f"missing {block!r} (a mixed unit needs 'weak: {{eigenvalues: "
                           "[along, across], azimuth: A}' and 'strong: {eigenvalues: [along, "
                           "opposite], azimuth: A}')")
            continue
        key_node, node = reader.fields[block]
        if not isinstance(node, yaml.MappingNode):
            reader.problem(block, f"{block} must be a mapping of 'eigenvalues' (or 'costs') and "
                           f"'azimuth', got {_describe(_safe_construct(node, reader.loader))}")
            continue
        sub = _UnitReader(node, 0, reader.problems, reader.loader, reader.env,
                          allowed=_COMPONENT_KEYS, who=f"{reader.who}: {block}")
        model = _read_anisotropic(sub, block)
        parts.append(Component(block, model.eigenvalues, model.azimuth, model.azimuth_from,
                               model.raster, model.slope_model))
    if len(parts) != 2:
        return None
    return _Model(kind, (_NAN, _NAN), 0.0, components=tuple(parts))


def _not_positive_definite(lam) -> str | None:
    if min(lam) > 0:
        return None
    return "are not both > 0: a weak unit must be positive definite (gains need anisotropy: strong)"


def _negative_loop(lam) -> str | None:
    from .loops import unit_admits_negative_loop  # lazy: the loop analysis imports nothing of ours

    reason = unit_admits_negative_loop(STRONG, lam)
    return f"let this unit alone run closed loops of negative cost: {reason}" if reason else None


_MODEL_READERS = {ISOTROPIC: _read_isotropic, WEAK: _read_anisotropic, STRONG: _read_anisotropic,
                  MIXED: _read_mixed}
_SHAPE_CHECKS = {WEAK: _not_positive_definite, STRONG: _negative_loop}


def _safe_construct(node, loader):
    try:
        return _construct(node, loader)
    except _Invalid:
        return "<unreadable>"


# -- the whole legend -------------------------------------------------------------------------

def _read_legend(root, problems: _Problems) -> Legend | None:
    loader = yaml.SafeLoader("")  # only its constructor is used: nodes → safe Python values
    if root is None:
        problems.add(1, "legend", "the legend is empty; it needs a 'units:' list")
        return None
    if not isinstance(root, yaml.MappingNode):
        problems.add(root, "legend", "must be a mapping with a 'units:' list, got "
                     f"{_describe(_safe_construct(root, loader))}")
        return None
    bad_merges = []
    fields = _fields(_pairs(root, bad_merges), bad_merges, _TOP_KEYS, "legend", problems)
    seen = {"value": {}, "name": {}}  # of every unit with a usable value / name, valid or not
    rasters = _read_rasters(fields, problems, loader)
    terrain, terrain_ok = _read_terrain(fields, problems, loader)
    env = _Env(None if rasters is None else {ref.name: ref.line for ref in rasters},
               (terrain is not None and terrain.dem is not None) if terrain_ok else None)
    units = _read_units(fields, root, problems, loader, seen, env)
    nodata = _read_nodata(fields, units is not None, seen, problems, loader)
    if units is None or nodata is None or rasters is None or not terrain_ok:
        return None
    return Legend(tuple(units), nodata, problems.source, rasters, terrain)


def _read_rasters(fields, problems: _Problems, loader) -> tuple[RasterRef, ...] | None:
    """``rasters: {name: path}``; None if the block has problems (all recorded)."""
    if "rasters" not in fields:
        return ()
    key_node, node = fields["rasters"]
    if not isinstance(node, yaml.MappingNode):
        problems.add(key_node, "legend", "'rasters' must be a mapping of raster names to paths "
                     f"(rasters: {{furrows: furrows.tif}}), got "
                     f"{_describe(_safe_construct(node, loader))}")
        return None
    start = len(problems.items)
    bad_merges = []
    pairs = _pairs(node, bad_merges)
    for merge in bad_merges:
        problems.add(merge, "rasters", "'<<' must merge mappings ('*anchor's of mappings)")
    refs, lines = [], {}
    for name_node, path_node in pairs:
        name = _key_text(name_node)
        if not isinstance(name_node, yaml.ScalarNode) or not name.strip():
            problems.add(name_node, "rasters", "a raster name must be a non-empty string")
        elif name in lines:
            problems.add(name_node, "rasters", f"{name!r} is given twice (line {lines[name]}); "
                         "give it once")
        else:
            lines[name] = _line(name_node)
            try:
                refs.append(RasterRef(name, _to_text(path_node, loader), _line(name_node)))
            except _Invalid as err:
                problems.add(err.node or path_node, "rasters", f"{name!r} path {err}")
    return tuple(refs) if len(problems.items) == start else None


def _read_terrain(fields, problems: _Problems, loader) -> tuple[Terrain | None, bool]:
    """``terrain: {dem, gain_per_metre_of_descent}`` and whether it is valid (or absent)."""
    if "terrain" not in fields:
        return None, True
    key_node, node = fields["terrain"]
    if not isinstance(node, yaml.MappingNode):
        problems.add(key_node, "legend", "'terrain' must be a mapping (terrain: {dem: PATH, "
                     "gain_per_metre_of_descent: k}), got "
                     f"{_describe(_safe_construct(node, loader))}")
        return None, False
    start = len(problems.items)
    bad_merges = []
    found = _fields(_pairs(node, bad_merges), bad_merges, _TERRAIN_KEYS, "terrain", problems)
    values = {}
    for key, convert in (("dem", _to_text), ("gain_per_metre_of_descent", _to_gain)):
        if key in found:
            try:
                values[key] = convert(found[key][1], loader)
            except _Invalid as err:
                problems.add(err.node or found[key][0], "terrain", f"{key} {err}")
    gain = values.get("gain_per_metre_of_descent", 0.0)
    if gain > 0 and "dem" not in found:
        problems.add(found["gain_per_metre_of_descent"][0], "terrain",
                     "gain_per_metre_of_descent needs the DEM: add 'dem: PATH' to 'terrain:'")
    if len(problems.items) != start:
        return None, False
    return Terrain(values.get("dem"), gain, _line(key_node)), True


def _read_units(fields, root, problems: _Problems, loader, seen: dict,
                env: _Env | None = None) -> list[Unit] | None:
    if "units" not in fields:
        problems.add(root, "legend", "missing 'units' (the list of ground units)")
        return None
    key_node, node = fields["units"]
    if not isinstance(node, yaml.SequenceNode) or not node.value:
        got = "an empty list" if isinstance(node, yaml.SequenceNode) else \
            _describe(_safe_construct(node, loader))
        problems.add(key_node, "legend", f"'units' must be a non-empty list of units, got {got}")
        return None
    units = [_read_unit(item, index, problems, loader, seen, env)
             for index, item in enumerate(node.value, start=1)]
    return [unit for unit in units if unit is not None]


def _read_nodata(fields, have_units: bool, seen: dict, problems: _Problems, loader) -> str | None:
    """The ``nodata`` unit name; checked against the names of ``seen`` units (valid or not)."""
    if "nodata" not in fields:
        return IMPASSABLE
    key_node, node = fields["nodata"]
    try:
        value = _construct(node, loader)
    except _Invalid as err:
        problems.add(key_node, "legend", f"nodata {err}")
        return None
    names = seen["name"]
    if value == IMPASSABLE or (isinstance(value, str) and value in names) or not have_units:
        return value  # without units there is nothing to check the name against
    if type(value) is int and value in seen["value"]:
        hint = f" (did you mean {seen['value'][value][0]!r}, the unit with value {value}?)"
    else:
        hint = _suggest(value, list(names) + [IMPASSABLE])
    problems.add(key_node, "legend",
                 f"nodata must be 'impassable' or the name of a unit, got {_describe(value)}{hint}")
    return None
