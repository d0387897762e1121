"""What the map shows under the paths: a class per cell (unit, nodata, terrain pseudo-unit),
its colour, hatching of impassable classes, the hillshade of a DEM, the units' azimuths."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _engine

__all__ = ["UNIT_PALETTE", "IMPASSABLE_COLOUR", "NODATA_COLOURS", "UNKNOWN_COLOUR",
           "PSEUDO_COLOURS", "unit_colours", "Classes", "classes_of", "hillshade",
           "cheapest_directions"]

#: Colours of units whose legend gives none, in legend order (ColorBrewer Set3, light terrain tints).
UNIT_PALETTE = (
    "#8dd3c7", "#ffffb3", "#bebada", "#fb8072", "#80b1d3", "#fdb462",
    "#b3de69", "#fccde5", "#d9d9d9", "#bc80bd", "#ccebc5", "#ffed6f",
)
#: Colour of impassable units with no colour of their own.
IMPASSABLE_COLOUR = "#4d4d4d"
#: Nodata cells (when nodata is impassable): a grey checkerboard.
NODATA_COLOURS = ("#bdbdbd", "#f0f0f0")
#: Unknown label values (no unit): black.
UNKNOWN_COLOUR = "#000000"
#: Terrain pseudo-units (cells that a DEM makes impassable), hatched like impassable units.
PSEUDO_COLOURS = {"too steep": "#b2182b", "no elevation": "#969696"}
PSEUDO_DEFAULT = "#7f3b08"


def unit_colours(legend) -> dict:
    """``{unit name: '#rrggbb'}``: the legend's colours, else the fixed palette in legend order."""
    colours, k = {}, 0
    for unit in legend.units:
        if unit.colour:
            colours[unit.name] = unit.colour
        elif unit.impassable:
            colours[unit.name] = IMPASSABLE_COLOUR
        else:
            colours[unit.name] = UNIT_PALETTE[k % len(UNIT_PALETTE)]
            k += 1
    return colours


@dataclass(frozen=True)
class Class:
    """One kind of cell on the map, and its legend entry."""

    label: str
    colour: str
    hatched: bool = False
    nodata: bool = False      # drawn as the grey checkerboard
    unit: int | None = None   # index into the field's unit tables (None: no unit)


@dataclass(frozen=True, eq=False)
class Classes:
    index: np.ndarray   # (rows, cols) int32: the class of each cell
    classes: tuple      # Class per index
    present: np.ndarray  # (K,) bool: whether any cell has the class


def classes_of(labels, legend, nodata=None, field=None) -> Classes:
    """The class of every cell: from the compiled ``field`` when given (it knows the terrain
    pseudo-units such as "too steep"), else from the labels and the legend."""
    colours = unit_colours(legend)
    units = [Class(u.name + (" (impassable)" if u.impassable else ""), colours[u.name],
                   hatched=bool(u.impassable), unit=i) for i, u in enumerate(legend.units)]
    if field is not None:
        extra = []
        for i, name in enumerate(field.names[len(units):], start=len(units)):
            if name == "nodata" and legend.nodata == "impassable":
                extra.append(Class("nodata", NODATA_COLOURS[0], nodata=True, unit=i))
            else:
                extra.append(Class(f"{name} (impassable)", PSEUDO_COLOURS.get(
                    name.rstrip("*"), PSEUDO_DEFAULT), hatched=True, unit=i))
        index = np.asarray(field.unit_index)
        classes = tuple(units + extra)
    else:
        classes = tuple(units + [Class("nodata", NODATA_COLOURS[0], nodata=True),
                                 Class("no unit", UNKNOWN_COLOUR)])
        index = _label_classes(np.asarray(labels), legend, nodata)
    return Classes(index, classes, present_classes(index, len(classes)))


def _label_classes(labels, legend, nodata) -> np.ndarray:
    """The class of each label: the unit's index, nodata, or "no unit" (one pass when the
    labels are small integers)."""
    n = len(legend.units)
    values = {u.value: i for i, u in enumerate(legend.units)}
    if nodata is not None:
        values[nodata] = n if legend.nodata == "impassable" else next(
            i for i, u in enumerate(legend.units) if u.name == legend.nodata)
    dtype = np.uint8 if n + 2 <= 256 else np.uint16
    if labels.dtype.kind in "ui" and labels.size and 0 <= labels.min() and labels.max() < 65536:
        lut = np.full(int(labels.max()) + 1, n + 1, dtype=dtype)
        for value, k in values.items():
            if 0 <= value < len(lut):
                lut[value] = k
        return lut[labels]
    index = np.full(labels.shape, n + 1, dtype=dtype)
    for value, k in values.items():
        index[labels == value] = k
    return index


def present_classes(index, k) -> np.ndarray:
    """Which of the ``k`` classes occur (no copy of the raster)."""
    seen = np.zeros(k, dtype=np.bool_)
    _engine.render_present(np.asarray(index), seen)
    return seen


#: Light from the north-west (azimuth 315°), 45° above the horizon, as GIS hillshades do:
#: (east, north, up) components, written out so that no libm is involved.
_LIGHT = (-0.5, 0.5, 0.7071067811865476)


def hillshade(heights, jacobians, row_class) -> np.ndarray:
    """Relief factor per cell: 1 on flat ground, darker facing away from the light, lighter
    facing it (Horn's gradient in ground metres; NaN heights give 1)."""
    from ..terrain.dem import horn_derivatives

    dz_dcol, dz_drow = horn_derivatives(np.asarray(heights, dtype=float))
    # ∇z = J⁻ᵀ (∂z/∂col, ∂z/∂row), the 2 × 2 inverse written out (no LAPACK).
    jac = np.asarray(jacobians, dtype=float)[np.asarray(row_class)]
    a, b, c, d = jac[:, 0, 0, None], jac[:, 0, 1, None], jac[:, 1, 0, None], jac[:, 1, 1, None]
    det = a * d - b * c
    east = (d * dz_dcol - c * dz_drow) / det
    north = (-b * dz_dcol + a * dz_drow) / det
    norm = np.sqrt(1.0 + east * east + north * north)
    shade = (-east * _LIGHT[0] - north * _LIGHT[1] + _LIGHT[2]) / norm
    relief = np.clip(shade / _LIGHT[2], 0.0, 1.5)
    return np.where(np.isfinite(relief), relief, 1.0)


def _directions(n: int = 64) -> np.ndarray:
    """``n`` ground unit vectors ``(east, north)`` clockwise from north, rounded to 1e-12."""
    azimuth = np.arange(n) * (2.0 * np.pi / n)
    return np.round(np.stack([np.sin(azimuth), np.cos(azimuth)], axis=1), 12)


def cheapest_directions(field, rows, cols):
    """Per sampled cell: the ground direction ``(east, north)`` of least cost per metre, and
    whether the cost depends on the direction of travel's sign (strong anisotropy).

    Cells whose cost is the same in every direction (isotropic) get ``(0, 0)``.
    """
    from ..model.tensors import six_coefficients

    rows, cols = np.asarray(rows), np.asarray(cols)
    if field.coefficients is not None:
        coef = six_coefficients(field.per_metre_coefficients(rows, cols))
    else:
        coef = field.unit_coefficients()[np.asarray(field.unit_index)[rows, cols]]
    u = _directions()
    e, n = u[:, 0][None, :], u[:, 1][None, :]
    w11, w12, w22, c, b1, b2 = (coef[:, k, None] for k in range(6))
    weak = np.sqrt(np.maximum(w11 * e * e + 2.0 * w12 * e * n + w22 * n * n, 0.0))
    x = c + b1 * e + b2 * n
    cost = weak + np.sign(x) * np.sqrt(np.abs(x))
    best = np.argmin(cost, axis=1)
    strong = (c[:, 0] != 0) | (b1[:, 0] != 0) | (b2[:, 0] != 0)
    flat = (~strong & (w12[:, 0] == 0) & (w11[:, 0] == w22[:, 0])) | ~np.isfinite(cost).all(axis=1)
    passable = np.asarray(field.passable)[np.asarray(field.unit_index)[rows, cols]]
    vec = u[best] * (~flat & passable)[:, None]
    return vec, strong
