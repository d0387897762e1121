"""One unit of the legend: its cost model read and validated (isotropic, weak, strong, mixed)."""
from __future__ import annotations

from typing import NamedTuple

import yaml

from ..tensors import ISOTROPIC, STRONG, WEAK
from .azimuths import AzimuthSpec, to_azimuth_spec
from .fields import (
    to_anisotropy,
    to_bool,
    to_colour,
    to_label_value,
    to_max_slope,
    to_text,
)
from .keys import COMPONENT_KEYS, DOWNHILL, MIXED, MODEL_KEYS, NAN, UPHILL
from .reader import Env, UnitReader
from .slopes import (
    to_cost_or_table,
    to_costs_or_model,
    to_eigenvalue_or_table,
    to_pair_or_model,
)
from .types import Component, RasterValues, SlopeFunction, SlopeTable, Unit, pair_of
from .yamlnodes import Problems, describe, line_of, safe_construct, suggest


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
    values: RasterValues | None = None


def read_unit(node, index: int, problems: Problems, loader, seen: dict,
               env: Env | None = None) -> Unit | None:
    """One unit, or None if it has problems (all of them recorded).

    ``seen`` maps ``'value'`` and ``'name'`` to ``{key: (unit label, line)}`` of earlier units;
    ``env`` tells which rasters and DEM the legend declares.
    """
    if not isinstance(node, yaml.MappingNode):
        problems.add(node, f"unit #{index}", "must be a mapping of fields (value, name, ...), "
                     f"got {describe(safe_construct(node, loader))}")
        return None
    reader = UnitReader(node, index, problems, loader, env)
    name = reader.require("name", to_text)
    value = reader.require("value", to_label_value)
    for key, given in (("value", value), ("name", name)):
        _check_unique(reader, key, given, seen[key])
    colour = reader.get("colour", to_colour)
    reader.get("description", to_text)
    impassable = reader.get("impassable", to_bool, default=False)
    if impassable:
        reader.refuse(MODEL_KEYS, "makes no sense for an impassable unit: remove it")
        model = _Model(ISOTROPIC, (NAN, NAN), 0.0)
    elif impassable is False:
        model = _read_model(reader)
    else:  # a refused 'impassable': whether a model is needed is unknown, so none is asked for
        return None
    if not reader.ok or model is None:
        return None
    return Unit(value, name, model.kind, model.eigenvalues, model.azimuth, impassable, colour,
                line_of(node), model.azimuth_from, model.raster, model.slope_model,
                model.max_slope, model.components, model.values)


def _check_unique(reader: UnitReader, key: str, given, seen: dict) -> None:
    """Report a value or name that an earlier unit already has, on the later unit."""
    if given is None:
        return
    if given in seen:
        who, line = seen[given]
        whose = "" if key == "name" else f" ({who})"
        reader.problem(key, f"{key} {given!r} is already used by the unit at line {line}{whose}")
    else:
        seen[given] = (reader.who, line_of(reader.node))


def _read_model(reader: UnitReader) -> _Model | None:
    """The cost model of a passable unit (None if it cannot be read)."""
    kind = reader.require("anisotropy", to_anisotropy,
                          " (isotropic, weak or strong; or impassable: true)")
    if kind is None:
        return None
    if kind != MIXED:
        reader.refuse(("weak", "strong"), "is for mixed units (anisotropy: mixed), which "
                      "combine a weak and a strong tensor")
    model = _MODEL_READERS[kind](reader, kind)
    max_slope = reader.get("max_slope", to_max_slope)
    if max_slope is not None:
        _need_dem(reader, reader.fields["max_slope"][0], "max_slope")
    return None if model is None else model._replace(max_slope=max_slope)


def _need_dem(reader: UnitReader, where, what: str) -> None:
    if reader.env.dem is False:
        reader.problems.add(where, reader.who, f"{what} needs a DEM: declare it with "
                            "'terrain: {dem: PATH}'")


def _read_isotropic(reader: UnitReader, kind: str) -> _Model:
    reader.refuse(("eigenvalues", "costs"), "is for weak and strong units: an isotropic unit "
                  "takes 'eigenvalue: λ' or 'cost: c'")
    reader.refuse(("azimuth",), "makes no sense for an isotropic unit: remove it")
    key, lam = reader.one_of({"eigenvalue": to_eigenvalue_or_table, "cost": to_cost_or_table},
                             " (an isotropic unit needs 'eigenvalue: λ' or 'cost: c')")
    _check_range(reader, key, lam)
    if isinstance(lam, RasterValues):
        _check_value_rasters(reader, key, lam)
        return _Model(kind, lam.flat_eigenvalues, 0.0, values=lam)
    if isinstance(lam, SlopeTable):
        _need_dem(reader, reader.fields[key][0], f"{key} {{slope_table: ...}}")
        return _Model(kind, lam.flat_eigenvalues, 0.0, slope_model=lam)
    return _Model(kind, None if lam is None else (lam, lam), 0.0)


def _read_anisotropic(reader: UnitReader, kind: str) -> _Model:
    reader.refuse(("eigenvalue", "cost"), f"is for isotropic units: a {kind} unit takes "
                  "'eigenvalues: [along, other]' or 'costs: [along, other]'")
    key, lam = reader.one_of({"eigenvalues": to_pair_or_model, "costs": to_costs_or_model},
                             f" (a {kind} unit needs 'eigenvalues: [along, other]' or "
                             "'costs: [along, other]')")
    _check_range(reader, key, lam)
    spec = reader.require("azimuth", to_azimuth_spec, " (degrees clockwise from grid north)")
    if spec is not None:
        _check_azimuth_source(reader, spec)
    slope_model = values = None
    if isinstance(lam, RasterValues):
        _check_value_rasters(reader, key, lam)
        values, lam = lam, lam.flat_eigenvalues
    elif isinstance(lam, (SlopeTable, SlopeFunction)):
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
    return _Model(kind, lam, spec.azimuth, spec.source, spec.raster, slope_model,
                  values=values)


def _check_value_rasters(reader: UnitReader, key: str, values: RasterValues) -> None:
    """Every raster of ``{raster: NAME}`` values must be declared under ``rasters:``."""
    declared = reader.env.rasters
    if declared is None:
        return
    for name in values.rasters:
        if name in declared:
            continue
        if declared:
            hint = suggest(name, declared) or f" (declared: {', '.join(declared)})"
        else:
            hint = " (the legend has no 'rasters:' block; add 'rasters: {NAME: PATH}')"
        reader.problem(key, f"{key} names raster {name!r}, which 'rasters:' does not "
                       f"declare{hint}")


def _check_azimuth_source(reader: UnitReader, spec: AzimuthSpec) -> None:
    """A DEM for uphill/downhill; a declared raster for ``{raster: NAME}``."""
    if spec.source in (UPHILL, DOWNHILL):
        _need_dem(reader, spec.node, f"azimuth {spec.source!r}")
    declared = reader.env.rasters
    if spec.source != "raster" or declared is None or spec.raster in declared:
        return
    if declared:
        hint = suggest(spec.raster, declared) or f" (declared: {', '.join(declared)})"
    else:
        hint = " (the legend has no 'rasters:' block; add 'rasters: {NAME: PATH}')"
    reader.problems.add(spec.node, reader.who, f"azimuth names raster {spec.raster!r}, which "
                        f"'rasters:' does not declare{hint}")


def _check_slope_model(reader: UnitReader, key: str, kind: str, model, spec) -> None:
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
        lam = pair_of(values, model.of_costs)
        reason = _SHAPE_CHECKS[kind](lam)
        if reason:
            reader.problems.add(line, reader.who, f"{key} slope_table entry at {slope:g}°: "
                                f"eigenvalues{origin} ({lam[0]:g}, {lam[1]:g}) {reason}")


def _read_mixed(reader: UnitReader, kind: str) -> _Model | None:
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
                           f"'azimuth', got {describe(safe_construct(node, reader.loader))}")
            continue
        sub = UnitReader(node, 0, reader.problems, reader.loader, reader.env,
                          allowed=COMPONENT_KEYS, who=f"{reader.who}: {block}")
        model = _read_anisotropic(sub, block)
        parts.append(Component(block, model.eigenvalues, model.azimuth, model.azimuth_from,
                               model.raster, model.slope_model, model.values))
    if len(parts) != 2:
        return None
    return _Model(kind, (NAN, NAN), 0.0, components=tuple(parts))


#: The largest eigenvalue magnitude (a cost of 10⁶ per metre).  Beyond it the arithmetic of the
#: tensors loses the other eigenvalue (a rotation's rounding, 1e-16 · λ, outweighs it) and sums
#: of costs lose the cheap units; ground that cannot be crossed is ``impassable: true``.
MAX_EIGENVALUE = 1e12


def _eigenvalues_given(lam) -> tuple:
    if lam is None:
        return ()
    if isinstance(lam, SlopeTable):
        return tuple(v for values in lam.values for v in pair_of(values, lam.of_costs))
    if isinstance(lam, SlopeFunction):
        return lam.flat_eigenvalues
    if isinstance(lam, RasterValues):
        return tuple(v for v in lam.flat_eigenvalues)
    return tuple(lam) if isinstance(lam, tuple) else (lam,)


def _check_range(reader: UnitReader, key, lam) -> None:
    """Eigenvalues (or costs) beyond :data:`MAX_EIGENVALUE` are legend errors at their line."""
    import math

    worst = max((abs(v) if math.isfinite(v) else math.inf for v in _eigenvalues_given(lam)),
                default=0.0)
    if worst <= MAX_EIGENVALUE:
        return
    if key in ("costs", "cost"):
        what = f"{key} out of range: a cost of {math.sqrt(worst):.3g} per metre; costs must be " \
               f"at most {math.sqrt(MAX_EIGENVALUE):g} per metre in magnitude"
    else:
        what = f"{key} out of range: {worst:.3g}; eigenvalues must be at most " \
               f"{MAX_EIGENVALUE:g} in magnitude (a cost of {math.sqrt(MAX_EIGENVALUE):g} per metre)"
    reader.problem(key, what + "; for ground that cannot be crossed, use 'impassable: true'")


def _not_positive_definite(lam) -> str | None:
    if min(lam) > 0:
        return None
    return "are not both > 0: a weak unit must be positive definite (gains need anisotropy: strong)"


def _negative_loop(lam) -> str | None:
    from ..loops import unit_admits_negative_loop  # lazy: the loop analysis imports nothing of ours

    reason = unit_admits_negative_loop(STRONG, lam)
    return f"let this unit alone run closed loops of negative cost: {reason}" if reason else None


_MODEL_READERS = {ISOTROPIC: _read_isotropic, WEAK: _read_anisotropic, STRONG: _read_anisotropic,
                  MIXED: _read_mixed}
_SHAPE_CHECKS = {WEAK: _not_positive_definite, STRONG: _negative_loop}
