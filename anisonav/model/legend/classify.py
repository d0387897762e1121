"""The ``classify:`` block: the unit of each cell derived from the DEM and declared rasters.

::

    classify:
      input: dem                 # RASTER is the DEM (default); or a name under rasters:
      rules:                     # in order: the first rule whose conditions all hold wins
        - {unit: water, elevation: {max: 0}}
        - {unit: cliff, slope: {min: 35}}
        - {unit: forest, raster: landcover, codes: [41, 42, 43]}
        - {unit: south face, slope: {min: 10}, aspect: {min: 135, max: 225}}
      default: meadow            # the cells no rule takes

Conditions: ``elevation`` (metres) and ``slope`` (degrees) take ``{min, max}`` (either
inclusive bound may be left out); ``aspect`` (degrees clockwise from grid north of the downhill
direction, GIS's aspect) the same, a ``min`` above ``max`` wrapping through north
(``{min: 315, max: 45}``), and never holds on a flat cell; ``raster: NAME`` with ``codes:
[...]`` (its value is one of them) or ``range: {min, max}``.  A cell where a condition's raster
has no value fails that condition.  See docs/legend.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import yaml

from .yamlnodes import describe, line_of, safe_construct, suggest

__all__ = ["Classify", "Rule", "Bounds"]

_RULE_KEYS = ("unit", "elevation", "slope", "aspect", "raster", "codes", "range")
_CLASSIFY_KEYS = ("input", "rules", "default")


@dataclass(frozen=True)
class Bounds:
    low: float | None = None
    high: float | None = None


@dataclass(frozen=True)
class Rule:
    """One rule: its unit's name and value, and its conditions (None: not tested)."""

    unit: str
    value: int
    line: int
    elevation: Bounds | None = None
    slope: Bounds | None = None
    aspect: Bounds | None = None
    raster: str | None = None
    codes: tuple | None = None
    range: Bounds | None = None

    @property
    def uses_dem(self) -> bool:
        return any(b is not None for b in (self.elevation, self.slope, self.aspect))


@dataclass(frozen=True)
class Classify:
    """A validated ``classify:`` block."""

    input: str
    rules: tuple
    default: str
    default_value: int
    line: int

    @property
    def needs_dem(self) -> bool:
        return self.input == "dem" or any(rule.uses_dem for rule in self.rules)

    @property
    def rasters_used(self) -> set:
        used = {rule.raster for rule in self.rules if rule.raster}
        return used | ({self.input} if self.input != "dem" else set())


def _bounds(value, what, where, problems, low=None, high=None):
    if not isinstance(value, dict) or not value or set(value) - {"min", "max"}:
        problems.add(where, "classify", f"{what} must be a mapping {{min: A, max: B}} (either "
                     f"may be left out), got {describe(value)}")
        return None
    out = []
    for key in ("min", "max"):
        v = value.get(key)
        if v is None:
            out.append(None)
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                or (low is not None and v < low) or (high is not None and v > high):
            span = f" in [{low}, {high}]" if low is not None else ""
            problems.add(where, "classify", f"{what} {key} must be a number{span}, got "
                         f"{describe(v)}")
            return None
        out.append(float(v))
    if what != "aspect" and None not in out and out[0] > out[1]:
        problems.add(where, "classify", f"{what}: min {out[0]:g} is above max {out[1]:g}")
        return None
    return Bounds(*out)


def read_classify(fields, problems, loader, units, raster_names, names=()) -> tuple:
    """``(Classify or None, ok)`` of a legend's ``classify:`` block (every problem recorded);
    ``units``: the legend's valid units (names to values), ``raster_names``: its ``rasters:``,
    ``names``: the names of every unit given (valid or not)."""
    if "classify" not in fields:
        return None, True
    key_node, node = fields["classify"]
    start = len(problems.items)
    data = safe_construct(node, loader)
    if not isinstance(data, dict):
        problems.add(key_node, "classify", "must be a mapping {input, rules, default}, got "
                     f"{describe(data)}")
        return None, False
    for key in data:
        if key not in _CLASSIFY_KEYS:
            problems.add(key_node, "classify", f"unknown key {key!r}{suggest(key, _CLASSIFY_KEYS)}"
                         f"; known keys: {', '.join(_CLASSIFY_KEYS)}")
    by_name = {u.name: u.value for u in units} if units is not None else None
    known_rasters = set(raster_names or ())

    def unit_value(name, where):
        if not isinstance(name, str) or not name:
            problems.add(where, "classify", f"unit must be a unit's name, got {describe(name)}")
            return None
        if by_name is not None and name not in by_name:
            if name not in names:  # (a unit with problems of its own is reported as such)
                problems.add(where, "classify", f"unit {name!r} is not a unit of the legend"
                             f"{suggest(name, by_name)}")
            return None
        return by_name.get(name, 0) if by_name is not None else 0

    source = data.get("input", "dem")
    if not isinstance(source, str) or (source != "dem" and source not in known_rasters):
        problems.add(key_node, "classify", f"input must be 'dem' (RASTER is the DEM) or a raster "
                     f"declared under rasters:, got {describe(source)}"
                     f"{suggest(source, ['dem', *known_rasters])}")
    rule_nodes = []
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            if getattr(k, "value", None) == "rules" and isinstance(v, yaml.SequenceNode):
                rule_nodes = v.value
    rules_data = data.get("rules")
    if not isinstance(rules_data, list) or not rules_data:
        problems.add(key_node, "classify", "rules must be a non-empty list of rules "
                     "({unit: NAME, slope: {min: 10}, ...})")
        rules_data = []
    rules = []
    for i, rule in enumerate(rules_data):
        where = rule_nodes[i] if i < len(rule_nodes) else key_node
        if not isinstance(rule, dict):
            problems.add(where, "classify", f"rule {i + 1} must be a mapping, got "
                         f"{describe(rule)}")
            continue
        bad = [k for k in rule if k not in _RULE_KEYS]
        for k in bad:
            problems.add(where, "classify", f"rule {i + 1}: unknown key {k!r}"
                         f"{suggest(k, _RULE_KEYS)}; known keys: {', '.join(_RULE_KEYS)}")
        value = unit_value(rule.get("unit"), where)
        conditions = {}
        for what, low, high in (("elevation", None, None), ("slope", 0, 90),
                                ("aspect", 0, 360)):
            if what in rule:
                conditions[what] = _bounds(rule[what], what, where, problems, low, high)
        name = rule.get("raster")
        if name is not None:
            if not isinstance(name, str) or name not in known_rasters:
                problems.add(where, "classify", f"rule {i + 1}: raster {name!r} is not declared "
                             f"under rasters:{suggest(name, known_rasters)}")
            if ("codes" in rule) == ("range" in rule):
                problems.add(where, "classify", f"rule {i + 1}: raster {name!r} takes codes: "
                             "[...] or range: {min, max} (one of them)")
            conditions["raster"] = name
            if "codes" in rule:
                codes = rule["codes"]
                if not isinstance(codes, list) or not codes or not all(
                        isinstance(c, (int, float)) and not isinstance(c, bool) for c in codes):
                    problems.add(where, "classify", f"rule {i + 1}: codes must be a list of "
                                 f"numbers, got {describe(codes)}")
                else:
                    conditions["codes"] = tuple(float(c) for c in codes)
            if "range" in rule:
                conditions["range"] = _bounds(rule["range"], "range", where, problems)
        elif "codes" in rule or "range" in rule:
            problems.add(where, "classify", f"rule {i + 1}: codes and range need raster: NAME")
        if not conditions:
            problems.add(where, "classify", f"rule {i + 1} has no condition (elevation, slope, "
                         "aspect or raster): use default: for the cells no rule takes")
        rules.append(Rule(str(rule.get("unit")), value or 0, line_of(where), **conditions))
    default = data.get("default")
    default_value = unit_value(default, key_node) if "default" in data else None
    if "default" not in data:
        problems.add(key_node, "classify", "default must name the unit of the cells no rule "
                     "takes")
    if len(problems.items) != start:
        return None, False
    return Classify(source, tuple(rules), default, default_value, line_of(key_node)), True
