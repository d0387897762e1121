"""The ``azimuth`` of a unit: fixed degrees, ``uphill``/``downhill`` or ``{raster: NAME}``."""
from __future__ import annotations

from typing import NamedTuple

import yaml

from .fields import number_hint, to_azimuth, to_text
from .keys import DOWNHILL, UPHILL
from .yamlnodes import Invalid, construct, describe, mapping_keys, suggest, unknown_key


class AzimuthSpec(NamedTuple):
    """A converted ``azimuth``: fixed degrees, or where the per-cell azimuth comes from."""

    azimuth: float
    source: str | None  # None (fixed), 'raster', 'uphill', 'downhill'
    raster: str | None
    node: object


_AZIMUTH_FORMS = ("a number (degrees clockwise from grid north), 'uphill', 'downhill' or "
                  "{raster: NAME}")


def to_azimuth_spec(node, loader) -> AzimuthSpec:
    if isinstance(node, yaml.MappingNode):
        return AzimuthSpec(0.0, "raster", _to_raster_name(node, loader), node)
    value = construct(node, loader)
    if isinstance(value, str) and value in (UPHILL, DOWNHILL):
        return AzimuthSpec(0.0, value, None, node)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = number_hint(value)
        if not hint and isinstance(value, str):
            hint = suggest(value.lower(), (UPHILL, DOWNHILL))
        raise Invalid(f"must be {_AZIMUTH_FORMS}, got {describe(value)}{hint}", node)
    return AzimuthSpec(to_azimuth(node, loader), None, None, node)


def _to_raster_name(node, loader) -> str:
    keys = mapping_keys(node)
    problem = unknown_key(keys, ("raster",)) or (None if "raster" in keys else "no 'raster' key")
    if problem:
        raise Invalid(f"must be {_AZIMUTH_FORMS}; this mapping has {problem}", node)
    value_node = keys["raster"][1]
    try:
        return to_text(value_node, loader)
    except Invalid as err:
        raise Invalid(f"raster {err}", value_node) from None
