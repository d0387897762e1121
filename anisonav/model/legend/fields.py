"""Converters of single values: (value node, loader) → Python value, or :class:`Invalid`."""
from __future__ import annotations

import math
import re

import yaml

from ..tensors import eigenvalue_from_cost
from .keys import ANISOTROPIES
from .yamlnodes import Invalid, construct, describe, suggest

_HEX = re.compile(r"#(?:[0-9a-fA-F]{3}){1,2}")


def _to_int(node, loader) -> int:
    value = construct(node, loader)
    if type(value) is not int:
        raise Invalid(f"must be an integer, got {describe(value)}")
    return value


#: Label values are stored as 64-bit integers (any GDAL integer band fits).
INT64_RANGE = (-(2**63), 2**63 - 1)


def to_label_value(node, loader) -> int:
    value = _to_int(node, loader)
    if not INT64_RANGE[0] <= value <= INT64_RANGE[1]:
        raise Invalid(f"{value} is out of range: label values must fit in a 64-bit integer "
                       f"({INT64_RANGE[0]} … {INT64_RANGE[1]}), as raster bands hold them", node)
    return value


def to_text(node, loader) -> str:
    value = construct(node, loader)
    if not isinstance(value, str) or not value.strip():
        hint = " (quote it)" if isinstance(value, (bool, int, float)) else ""
        raise Invalid(f"must be a non-empty string, got {describe(value)}{hint}")
    return value


def to_bool(node, loader) -> bool:
    value = construct(node, loader)
    if not isinstance(value, bool):
        raise Invalid(f"must be true or false, got {describe(value)}")
    return value


def to_anisotropy(node, loader) -> str:
    value = construct(node, loader)
    if value not in ANISOTROPIES:
        raise Invalid(
            f"must be one of {', '.join(ANISOTROPIES)}, got {describe(value)}"
            + suggest(str(value).lower(), ANISOTROPIES)
        )
    return value


def to_number(node, loader) -> float:
    value = construct(node, loader)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise Invalid(f"must be a number, got {describe(value)}{number_hint(value)}", node)
    if not math.isfinite(value):
        raise Invalid(f"must be a finite number, got {value}", node)
    return float(value)


def number_hint(value) -> str:
    """Why YAML turned what looks like a number into text (quotes, or PyYAML's exponents)."""
    try:
        float(value)
    except (TypeError, ValueError):
        return ""
    return "; YAML reads it as text: do not quote numbers, and write exponents as 1.0e+3"


def to_non_negative(node, loader) -> float:
    value = to_number(node, loader)
    if value < 0:
        raise Invalid(f"must be ≥ 0, got {value:g} (gains need anisotropy: strong)")
    return value


def to_squared_cost(node, loader) -> float:
    return to_non_negative(node, loader) ** 2


def to_pair(node, loader) -> tuple[float, float]:
    if not isinstance(node, yaml.SequenceNode):
        raise Invalid(f"must be a list of 2 numbers, got {describe(construct(node, loader))}")
    if len(node.value) != 2:
        raise Invalid(f"must be a list of exactly 2 numbers, got {len(node.value)}")
    pair, wrong = [], []
    for position, item in enumerate(node.value, start=1):
        try:
            pair.append(to_number(item, loader))
        except Invalid as err:
            wrong.append((f"item {position} {err}", item))
    if wrong:  # both items, if both are wrong, located at the first
        raise Invalid("; ".join(text for text, _ in wrong), wrong[0][1])
    return tuple(pair)


def to_eigenvalues_from_costs(node, loader) -> tuple[float, float]:
    return tuple(eigenvalue_from_cost(cost) for cost in to_pair(node, loader))


def to_azimuth(node, loader) -> float:
    azimuth = to_number(node, loader) % 360.0
    return 0.0 if azimuth == 360.0 else azimuth  # a tiny negative azimuth rounds up to 360


def to_max_slope(node, loader) -> float:
    value = to_number(node, loader)
    if not 0 < value <= 90:
        raise Invalid(f"must be in (0, 90] degrees, got {value:g}", node)
    return value


def to_gain(node, loader) -> float:
    value = to_number(node, loader)
    if value < 0:
        raise Invalid(f"must be ≥ 0 (a gain of k per metre of descent), got {value:g}", node)
    if value > 1e6:
        raise Invalid(f"out of range: {value:g}; a gain must be at most 1e6 per metre of "
                       "descent (costs are bounded by 1e6 per metre)", node)
    return value


def to_colour(node, loader) -> str:
    value = construct(node, loader)
    if value is None:
        raise Invalid("is empty; quote hex colours, as '#' starts a YAML comment: "
                       "colour: \"#7f7f7f\"")
    if not isinstance(value, str):
        raise Invalid(f"must be '#rrggbb', '#rgb' or a colour name, got {describe(value)}")
    text = value.strip()
    if _HEX.fullmatch(text):  # '#rgb' → '#rrggbb', lower case (as matplotlib's to_hex)
        digits = text[1:].lower()
        return "#" + ("".join(ch * 2 for ch in digits) if len(digits) == 3 else digits)
    import matplotlib.colors as mcolors  # only for colour names: a slow import

    # Only names: matplotlib's other forms ('C0', '0.5', RGBA) depend on settings or lose alpha.
    names = mcolors.get_named_colors_mapping()
    key = text if text in names else text.lower()
    if key not in names:
        raise Invalid(f"must be '#rrggbb', '#rgb' or a colour name, got {value!r}"
                       + suggest(key, names))
    return mcolors.to_hex(names[key])
