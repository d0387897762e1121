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
from dataclasses import dataclass
from functools import cached_property, lru_cache
from importlib import resources

import numpy as np
import yaml

from ..errors import InputError, LegendError
from .tensors import ISOTROPIC, STRONG, WEAK, eigenvalue_from_cost, tensor

IMPASSABLE = "impassable"
ANISOTROPIES = (ISOTROPIC, WEAK, STRONG)

# One shared NaN object: tuples compare items by identity first, so two impassable units parsed
# from the same text compare (and hash) equal.
_NAN = float("nan")
_TOP_KEYS = ("units", "nodata", "$schema")
_UNIT_KEYS = (
    "value", "name", "colour", "anisotropy", "eigenvalues", "eigenvalue", "costs", "cost",
    "azimuth", "impassable", "description",
)
_ALIASES = {"color": "colour"}
# The keys that describe a cost model, which an impassable unit must not have.
_MODEL_KEYS = ("anisotropy", "eigenvalues", "eigenvalue", "costs", "cost", "azimuth")
_MERGE = "tag:yaml.org,2002:merge"
_HEX = re.compile(r"#(?:[0-9a-fA-F]{3}){1,2}")


@dataclass(frozen=True)
class Unit:
    """One ground unit of a legend.

    Attributes
    ----------
    value : int
        Label value of the unit's cells in the raster.
    name : str
    anisotropy : {'isotropic', 'weak', 'strong'}
        ``'isotropic'`` for impassable units.
    eigenvalues : (float, float)
        ``(along, across)`` for weak, ``(along, opposite)`` for strong, ``(λ, λ)`` for isotropic
        units; ``(nan, nan)`` for impassable ones.
    azimuth : float
        Direction of ``along``, degrees clockwise from grid north, in [0, 360); 0 when
        meaningless (isotropic, impassable).
    impassable : bool
    colour : str or None
        Overlay colour as lower-case ``'#rrggbb'``.
    line : int
        1-based line of the legend where the unit's mapping starts.
    """

    value: int
    name: str
    anisotropy: str
    eigenvalues: tuple[float, float]
    azimuth: float
    impassable: bool
    colour: str | None
    line: int

    @property
    def matrix(self) -> np.ndarray:
        """The unit's symmetric 2×2 tensor ``A`` (a fresh array on each call).

        Raises
        ------
        ValueError
            For an impassable unit, which has no tensor.
        """
        if self.impassable:
            raise ValueError(f"unit {self.name!r} is impassable and has no tensor")
        return tensor(self.anisotropy, self.eigenvalues, self.azimuth)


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
    """

    units: tuple[Unit, ...]
    nodata: str = IMPASSABLE
    source: str = "<string>"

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

    def __init__(self, node, index: int, problems: _Problems, loader):
        self.node = node
        self.problems = problems
        self.loader = loader
        self.start = len(problems.items)
        bad_merges = []
        pairs = _pairs(node, bad_merges)
        self.who = _unit_label(pairs, index, loader)
        self.fields = _fields(pairs, bad_merges, _UNIT_KEYS, self.who, problems, _ALIASES)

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


def _read_unit(node, index: int, problems: _Problems, loader, seen: dict) -> Unit | None:
    """One unit, or None if it has problems (all of them recorded).

    ``seen`` maps ``'value'`` and ``'name'`` to ``{key: (unit label, line)}`` of earlier units.
    """
    if not isinstance(node, yaml.MappingNode):
        problems.add(node, f"unit #{index}", "must be a mapping of fields (value, name, ...), "
                     f"got {_describe(_safe_construct(node, loader))}")
        return None
    reader = _UnitReader(node, index, problems, loader)
    name = reader.require("name", _to_text)
    value = reader.require("value", _to_int)
    for key, given in (("value", value), ("name", name)):
        _check_unique(reader, key, given, seen[key])
    colour = reader.get("colour", _to_colour)
    reader.get("description", _to_text)
    impassable = reader.get("impassable", _to_bool, default=False)
    if impassable:
        reader.refuse(_MODEL_KEYS, "makes no sense for an impassable unit: remove it")
        kind, eigenvalues, azimuth = ISOTROPIC, (_NAN, _NAN), 0.0
    elif impassable is False:
        kind, eigenvalues, azimuth = _read_model(reader)
    else:  # a refused 'impassable': whether a model is needed is unknown, so none is asked for
        return None
    if not reader.ok:
        return None
    return Unit(value, name, kind, eigenvalues, azimuth, impassable, colour, _line(node))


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


def _read_model(reader: _UnitReader):
    """``(anisotropy, eigenvalues, azimuth)`` of a passable unit."""
    kind = reader.require("anisotropy", _to_anisotropy,
                          " (isotropic, weak or strong; or impassable: true)")
    if kind is None:
        return None, None, None
    return _MODEL_READERS[kind](reader, kind)


def _read_isotropic(reader: _UnitReader, kind: str):
    reader.refuse(("eigenvalues", "costs"), "is for weak and strong units: an isotropic unit "
                  "takes 'eigenvalue: λ' or 'cost: c'")
    reader.refuse(("azimuth",), "makes no sense for an isotropic unit: remove it")
    _, lam = reader.one_of({"eigenvalue": _to_non_negative, "cost": _to_squared_cost},
                           " (an isotropic unit needs 'eigenvalue: λ' or 'cost: c')")
    return kind, (None if lam is None else (lam, lam)), 0.0


def _read_anisotropic(reader: _UnitReader, kind: str):
    reader.refuse(("eigenvalue", "cost"), f"is for isotropic units: a {kind} unit takes "
                  "'eigenvalues: [along, other]' or 'costs: [along, other]'")
    key, lam = reader.one_of({"eigenvalues": _to_pair, "costs": _to_eigenvalues_from_costs},
                             f" (a {kind} unit needs 'eigenvalues: [along, other]' or "
                             "'costs: [along, other]')")
    azimuth = reader.require("azimuth", _to_azimuth, " (degrees clockwise from grid north)")
    if lam is not None:
        reason = _SHAPE_CHECKS[kind](lam)
        if reason:
            origin = " (from costs)" if key == "costs" else ""
            reader.problem(key, f"eigenvalues{origin} ({lam[0]:g}, {lam[1]:g}) {reason}")
    return kind, lam, azimuth


def _not_positive_definite(lam) -> str | None:
    if min(lam) > 0:
        return None
    return "are not both > 0: a weak unit must be positive definite (gains need anisotropy: strong)"


def _negative_loop(lam) -> str | None:
    from .loops import unit_admits_negative_loop  # lazy: the loop analysis imports nothing of ours

    reason = unit_admits_negative_loop(STRONG, lam)
    return f"let this unit alone run closed loops of negative cost: {reason}" if reason else None


_MODEL_READERS = {ISOTROPIC: _read_isotropic, WEAK: _read_anisotropic, STRONG: _read_anisotropic}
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
    units = _read_units(fields, root, problems, loader, seen)
    nodata = _read_nodata(fields, units is not None, seen, problems, loader)
    if units is None or nodata is None:
        return None
    return Legend(tuple(units), nodata, problems.source)


def _read_units(fields, root, problems: _Problems, loader, seen: dict) -> list[Unit] | None:
    if "units" not in fields:
        problems.add(root, "legend", "missing 'units' (the list of ground units)")
        return None
    key_node, node = fields["units"]
    if not isinstance(node, yaml.SequenceNode) or not node.value:
        got = "an empty list" if isinstance(node, yaml.SequenceNode) else \
            _describe(_safe_construct(node, loader))
        problems.add(key_node, "legend", f"'units' must be a non-empty list of units, got {got}")
        return None
    units = [_read_unit(item, index, problems, loader, seen)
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
