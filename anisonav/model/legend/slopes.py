"""Eigenvalues (or costs) that depend on the DEM slope: ``slope_table`` and ``function: tobler``."""
from __future__ import annotations

import yaml

from .fields import (
    to_eigenvalues_from_costs,
    to_non_negative,
    to_number,
    to_pair,
    to_squared_cost,
)
from .keys import FUNCTION_KEYS, SLOPE_FUNCTIONS, TABLE_KEYS
from .types import RasterValues, SlopeFunction, SlopeTable
from .yamlnodes import (
    Invalid,
    construct,
    describe,
    line_of,
    mapping_keys,
    safe_construct,
    suggest,
    unknown_key,
)


def to_pair_or_model(node, loader):
    """``eigenvalues:``: a pair, a slope model (:class:`SlopeTable`, :class:`SlopeFunction`),
    or a pair with raster entries (:class:`RasterValues`)."""
    if isinstance(node, yaml.MappingNode):
        _refuse_single_raster(node)
        return _to_slope_model(node, loader, of_costs=False, size=2)
    if _has_raster_item(node):
        return _to_raster_pair(node, loader, of_costs=False)
    return to_pair(node, loader)


def to_costs_or_model(node, loader):
    """``costs:``: a pair of costs (→ eigenvalues), a slope model of costs, or a pair with
    raster entries."""
    if isinstance(node, yaml.MappingNode):
        _refuse_single_raster(node)
        return _to_slope_model(node, loader, of_costs=True, size=2)
    if _has_raster_item(node):
        return _to_raster_pair(node, loader, of_costs=True)
    return to_eigenvalues_from_costs(node, loader)


def to_eigenvalue_or_table(node, loader):
    """Isotropic ``eigenvalue:``: a number ≥ 0, ``{slope_table: [[s°, λ], ...]}`` or
    ``{raster: NAME}``."""
    if _is_raster_ref(node):
        return RasterValues((_to_raster_ref(node, loader),), False, line_of(node))
    if isinstance(node, yaml.MappingNode):
        return _to_slope_model(node, loader, of_costs=False, size=1)
    return to_non_negative(node, loader)


def to_cost_or_table(node, loader):
    """Isotropic ``cost:``: a number ≥ 0 (→ λ = c²), ``{slope_table: [[s°, c], ...]}`` or
    ``{raster: NAME}`` (costs per metre, per cell)."""
    if _is_raster_ref(node):
        return RasterValues((_to_raster_ref(node, loader),), True, line_of(node))
    if isinstance(node, yaml.MappingNode):
        return _to_slope_model(node, loader, of_costs=True, size=1)
    return to_squared_cost(node, loader)


# -- values per cell from rasters ------------------------------------------------------------

def _is_raster_ref(node) -> bool:
    return isinstance(node, yaml.MappingNode) and "raster" in mapping_keys(node)


def _has_raster_item(node) -> bool:
    return isinstance(node, yaml.SequenceNode) and any(_is_raster_ref(i) for i in node.value)


def _refuse_single_raster(node) -> None:
    if "raster" in mapping_keys(node):
        raise Invalid("must be two values for a weak or strong unit: [{raster: ALONG}, "
                       "{raster: OTHER}] (an entry may be a number)", node)


def _to_raster_ref(node, loader) -> str:
    """The NAME of ``{raster: NAME}``."""
    keys = mapping_keys(node)
    problem = unknown_key(keys, ("raster",))
    if problem:
        raise Invalid(f"must be {{raster: NAME}}; this mapping has {problem}", node)
    value = construct(keys["raster"][1], loader)
    if not isinstance(value, str) or not value.strip():
        raise Invalid(f"raster must be a non-empty string, got {describe(value)}",
                       keys["raster"][1])
    return value


def _to_raster_pair(node, loader, of_costs: bool) -> RasterValues:
    """``[{raster: A}, {raster: B}]``, an entry possibly a number (an eigenvalue, or a cost)."""
    if len(node.value) != 2:
        raise Invalid(f"must be a list of exactly 2 entries, got {len(node.value)}", node)
    items = []
    for position, item in enumerate(node.value, start=1):
        try:
            items.append(_to_raster_ref(item, loader) if isinstance(item, yaml.MappingNode)
                         else to_number(item, loader))
        except Invalid as err:
            raise Invalid(f"item {position} {err}", err.node or item) from None
    return RasterValues(tuple(items), of_costs, line_of(node))


def _model_forms(size: int) -> str:
    if size == 1:
        return "a number ≥ 0 or {slope_table: [[slope°, value], ...]}"
    return ("a list of 2 numbers, {slope_table: [[slope°, [along, other]], ...]} or "
            "{function: tobler}")


def _to_slope_model(node, loader, of_costs: bool, size: int):
    keys = mapping_keys(node)
    if "slope_table" in keys and "function" in keys:
        raise Invalid("give either 'slope_table' or 'function', not both", keys["function"][0])
    if "slope_table" in keys:
        problem = unknown_key(keys, TABLE_KEYS)
        if problem is None:
            return _to_slope_table(keys["slope_table"][1], loader, of_costs, size)
    elif "function" in keys:
        if size == 1:
            raise Invalid("{function: ...} is for strong units, whose costs differ uphill and "
                           "downhill; an isotropic unit takes a number or {slope_table: ...}", node)
        problem = unknown_key(keys, FUNCTION_KEYS)
        if problem is None:
            return _to_slope_function(keys, loader, node)
    else:
        problem = unknown_key(keys, ("slope_table", "function")) or "no key"
    raise Invalid(f"must be {_model_forms(size)}, got a mapping with {problem}", node)


def _to_slope_function(keys, loader, node) -> SlopeFunction:
    function_node = keys["function"][1]
    name = construct(function_node, loader)
    if name not in SLOPE_FUNCTIONS:
        raise Invalid(f"function must be one of {', '.join(SLOPE_FUNCTIONS)}, got "
                       f"{describe(name)}{suggest(str(name).lower(), SLOPE_FUNCTIONS)}",
                       function_node)
    flat_cost = 1.0
    if "flat_cost" in keys:
        cost_node = keys["flat_cost"][1]
        try:
            flat_cost = to_number(cost_node, loader)
        except Invalid as err:
            raise Invalid(f"flat_cost {err}", cost_node) from None
        if flat_cost <= 0:
            raise Invalid(f"flat_cost must be > 0 (the cost per metre on flat ground), got "
                           f"{flat_cost:g}", cost_node)
    return SlopeFunction(name, flat_cost, line_of(node))


def _to_slope_table(node, loader, of_costs: bool, size: int) -> SlopeTable:
    what = "λ" if size == 1 else "[along, other]"
    if not isinstance(node, yaml.SequenceNode) or not node.value:
        got = "an empty list" if isinstance(node, yaml.SequenceNode) else \
            describe(safe_construct(node, loader))
        raise Invalid(f"slope_table must be a non-empty list of [slope°, {what}] entries, "
                       f"got {got}", node)
    slopes, values, lines, wrong = [], [], [], []
    for position, item in enumerate(node.value, start=1):
        try:
            slope, value = _to_table_entry(item, loader, size, what)
        except Invalid as err:
            wrong.append((f"slope_table entry {position}: {err}", err.node or item))
            continue
        if slopes and slope <= slopes[-1]:
            wrong.append((f"slope_table entry {position}: slopes must increase strictly "
                           f"({slopes[-1]:g}° then {slope:g}°)", item))
        slopes.append(slope)
        values.append(value)
        lines.append(line_of(item))
    if wrong:
        raise Invalid("; ".join(text for text, _ in wrong), wrong[0][1])
    return SlopeTable(tuple(slopes), tuple(values), of_costs, tuple(lines))


def _to_table_entry(item, loader, size: int, what: str):
    if not isinstance(item, yaml.SequenceNode) or len(item.value) != 2:
        raise Invalid(f"must be [slope°, {what}], got "
                       f"{describe(safe_construct(item, loader))}", item)
    slope = to_number(item.value[0], loader)
    if not 0 <= slope < 90:
        raise Invalid(f"slope must be in [0, 90) degrees, got {slope:g}", item.value[0])
    if size == 1:
        return slope, (to_non_negative(item.value[1], loader),)
    return slope, to_pair(item.value[1], loader)
