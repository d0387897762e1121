"""The top-level ``slope_model:`` key: an arc-slope cost model (r.walk, Tobler, vertical factor).

::

    terrain: {dem: dem.tif}
    slope_model:
      model: r.walk                               # r.walk | tobler | vertical_factor
      walk_coeff: [0.72, 6.0, 1.9998, -1.9998]    # a, b, c, d (r.walk's defaults)
      slope_factor: -0.2125                       # tan of the moderate/steep descent limit
      lambda: 1.0                                 # weight of the units' costs (the friction)

    slope_model:
      model: vertical_factor                      # ArcGIS's VfTable: the units' costs × VF
      table: [[-30, 2.0], [0, 1.0], [30, 2.0]]    # [angle °, factor]; none outside the table
      surface_distance: false
"""
from __future__ import annotations

import yaml

from .fields import to_bool, to_number, to_text
from .keys import ARC_SLOPE_MODELS, SLOPE_MODEL_KEYS
from .types import ArcSlopeModel
from .yamlnodes import (
    Invalid,
    Problems,
    construct,
    describe,
    line_of,
    node_fields,
    node_pairs,
    safe_construct,
    suggest,
)

#: Which keys each model takes (besides ``model``).
MODEL_KEYS = {
    "r.walk": ("walk_coeff", "slope_factor", "lambda"),
    "tobler": ("lambda",),
    "vertical_factor": ("table", "surface_distance"),
}


def _to_walk_coeff(node, loader) -> tuple[float, float, float, float]:
    if not isinstance(node, yaml.SequenceNode) or len(node.value) != 4:
        got = describe(construct(node, loader))
        raise Invalid(f"must be a list of 4 numbers [a, b, c, d], got {got}", node)
    return tuple(to_number(item, loader) for item in node.value)


def _to_lambda(node, loader) -> float:
    value = to_number(node, loader)
    if value < 0:
        raise Invalid(f"must be ≥ 0 (the weight of the units' costs), got {value:g}", node)
    return value


def _to_table(node, loader) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``[[angle, factor], ...]``: ≥ 2 entries, angles strictly increasing in [-90, 90]."""
    if not isinstance(node, yaml.SequenceNode) or len(node.value) < 2:
        raise Invalid("must be a list of at least 2 [angle, factor] pairs, got "
                       f"{describe(construct(node, loader))}", node)
    angles, factors = [], []
    for item in node.value:
        if not isinstance(item, yaml.SequenceNode) or len(item.value) != 2:
            raise Invalid("entries must be [angle in degrees, factor], got "
                           f"{describe(construct(item, loader))}", item)
        angle, factor = (to_number(v, loader) for v in item.value)
        if not -90.0 <= angle <= 90.0:
            raise Invalid(f"angle {angle:g} is outside [-90, 90] degrees", item)
        if angles and angle <= angles[-1]:
            raise Invalid(f"angles must increase strictly: {angle:g} after {angles[-1]:g}",
                           item)
        angles.append(angle)
        factors.append(factor)
    return tuple(angles), tuple(factors)


_CONVERTERS = {"walk_coeff": _to_walk_coeff, "slope_factor": to_number, "lambda": _to_lambda,
               "table": _to_table, "surface_distance": to_bool}
_NAMES = {"walk_coeff": "walk_coeff", "slope_factor": "slope_factor", "lambda": "lam",
          "surface_distance": "surface_distance"}


def read_slope_model(fields, problems: Problems, loader) -> tuple[ArcSlopeModel | None, bool]:
    """``slope_model: {model, ...}`` and whether it is valid (or absent)."""
    if "slope_model" not in fields:
        return None, True
    key_node, node = fields["slope_model"]
    if not isinstance(node, yaml.MappingNode):
        problems.add(key_node, "legend", "'slope_model' must be a mapping (slope_model: {model: "
                     f"r.walk}}), got {describe(safe_construct(node, loader))}")
        return None, False
    start = len(problems.items)
    bad_merges = []
    found = node_fields(node_pairs(node, bad_merges), bad_merges, SLOPE_MODEL_KEYS, "slope_model",
                    problems)
    kind = None
    if "model" not in found:
        problems.add(key_node, "slope_model", "missing 'model' (one of "
                     f"{', '.join(ARC_SLOPE_MODELS)})")
    else:
        try:
            kind = to_text(found["model"][1], loader)
            if kind not in ARC_SLOPE_MODELS:
                raise Invalid(f"must be one of {', '.join(ARC_SLOPE_MODELS)}, got {kind!r}"
                               + suggest(kind, ARC_SLOPE_MODELS))
        except Invalid as err:
            problems.add(err.node or found["model"][0], "slope_model", f"model {err}")
            kind = None
    values = {}
    for key, (k_node, v_node) in found.items():
        if key == "model" or kind is None:
            continue
        if key not in MODEL_KEYS[kind]:
            problems.add(k_node, "slope_model", f"{key!r} is not a parameter of model {kind} "
                         f"(it takes {', '.join(MODEL_KEYS[kind])})")
            continue
        try:
            values[key] = _CONVERTERS[key](v_node, loader)
        except Invalid as err:
            problems.add(err.node or k_node, "slope_model", f"{key} {err}")
    if kind == "vertical_factor" and "table" not in found:
        problems.add(key_node, "slope_model", "model vertical_factor needs a 'table' of "
                     "[angle, factor] pairs")
    if len(problems.items) != start:
        return None, False
    args = {_NAMES[k]: v for k, v in values.items() if k in _NAMES}
    if "table" in values:
        args["angles"], args["factors"] = values["table"]
    return ArcSlopeModel(kind, line=line_of(key_node), **args), True
