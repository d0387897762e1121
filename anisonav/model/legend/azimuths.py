"""The ``azimuth`` of a unit: fixed degrees, ``uphill``/``downhill`` or ``{raster: NAME}``."""
from __future__ import annotations

from typing import NamedTuple

import yaml

from .fields import _number_hint, _to_azimuth, _to_text
from .keys import DOWNHILL, UPHILL
from .yamlnodes import _construct, _describe, _Invalid, _mapping_keys, _suggest, _unknown


class _AzimuthSpec(NamedTuple):
    """A converted ``azimuth``: fixed degrees, or where the per-cell azimuth comes from."""

    azimuth: float
    source: str | None  # None (fixed), 'raster', 'uphill', 'downhill'
    raster: str | None
    node: object


_AZIMUTH_FORMS = ("a number (degrees clockwise from grid north), 'uphill', 'downhill' or "
                  "{raster: NAME}")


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
