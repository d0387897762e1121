"""The immutable values of a validated legend: :class:`Legend`, :class:`Unit` and their parts."""
from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..tensors import eigenvalue_from_cost, tensor
from .keys import DOWNHILL, IMPASSABLE, MIXED, UPHILL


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
        return pair_of(self.values[0], self.of_costs)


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
class RasterValues:
    """Eigenvalues (or costs) read per cell from auxiliary rasters: ``cost: {raster: NAME}``,
    ``costs: [{raster: A}, {raster: B}]`` (an entry may also be a number).

    Attributes
    ----------
    items : tuple
        One entry per value (one for isotropic units, ``(along, other)`` for weak and strong
        ones): a raster name (str) or a fixed number (float, already an eigenvalue when
        ``of_costs`` is False, a cost per metre otherwise).
    of_costs : bool
        The rasters hold costs per metre (``cost:``/``costs:``), turned into eigenvalues
        ``sign(c)·c²``; else eigenvalues.
    line : int
    """

    items: tuple
    of_costs: bool = False
    line: int = 0

    @property
    def rasters(self) -> tuple[str, ...]:
        """The raster names, in order, each once."""
        return tuple(dict.fromkeys(item for item in self.items if isinstance(item, str)))

    @property
    def flat_eigenvalues(self) -> tuple[float, float]:
        """Stand-in eigenvalues for the per-unit tables (1 for each raster entry)."""
        lam = tuple(1.0 if isinstance(v, str) else (eigenvalue_from_cost(v) if self.of_costs
                                                     else float(v)) for v in self.items)
        return lam * 2 if len(lam) == 1 else lam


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
    values : RasterValues or None
        Eigenvalues (or costs) read per cell from rasters; None: fixed or slope-dependent.
    """

    anisotropy: str
    eigenvalues: tuple[float, float]
    azimuth: float = 0.0
    azimuth_from: str | None = None
    raster: str | None = None
    slope_model: SlopeTable | SlopeFunction | None = None
    values: RasterValues | None = None

    @property
    def varies(self) -> bool:
        """Whether the tensor may differ from cell to cell."""
        return (self.azimuth_from is not None or self.slope_model is not None
                or self.values is not None)

    @property
    def rasters_used(self) -> tuple[str, ...]:
        """The auxiliary rasters the component reads (azimuth, then values)."""
        names = (self.raster,) if self.raster is not None else ()
        names += self.values.rasters if self.values is not None else ()
        return tuple(dict.fromkeys(names))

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
    values : RasterValues or None
        Eigenvalues (or costs) per cell from rasters (``cost: {raster: NAME}``).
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
    values: RasterValues | None = None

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
                          self.raster, self.slope_model, self.values),)

    @property
    def per_cell(self) -> bool:
        """Whether the unit's cells need per-cell cost coefficients (mixed, or varying tensor)."""
        return bool(self.components) or self.varies

    @property
    def varies(self) -> bool:
        """Whether the unit's tensor (either part's, if mixed) may differ from cell to cell."""
        return any(part.varies for part in self.parts)

    @property
    def uses_dem(self) -> bool:
        """Whether the unit needs the DEM (uphill/downhill azimuth, slope model, max_slope)."""
        return self.max_slope is not None or any(part.uses_dem for part in self.parts)

    @property
    def rasters_used(self) -> tuple[str, ...]:
        """Names of the auxiliary rasters the unit reads."""
        return tuple(dict.fromkeys(name for part in self.parts for name in part.rasters_used))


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
class ArcSlopeModel:
    """The ``slope_model:`` block: an arc's cost from the height difference of its ends.

    An arc of horizontal length ``L`` climbing ``Δh`` (``g = Δh/L``) over units costing ``w``
    (their tensors, by the segment or origin rule) costs (:mod:`anisonav.search.costs.slopes`):

    * ``'r.walk'``: ``a·L + b·Δh`` (``g ≥ 0``), ``+ c·Δh`` (``slope_factor ≤ g < 0``),
      ``+ d·Δh`` (``g < slope_factor``), ``+ λ·w`` — GRASS r.walk, seconds;
    * ``'tobler'``: ``L / v(g)`` seconds, ``v = 6·exp(−3.5·|g + 0.05|)`` km/h, ``+ λ·w``;
    * ``'vertical_factor'``: ``VF(atan g)·w`` (ArcGIS's table: linear interpolation in degrees;
      no arc outside the table or where a factor is negative), times ``sqrt(1 + g²)`` with
      ``surface_distance``.

    Attributes
    ----------
    kind : {'r.walk', 'tobler', 'vertical_factor'}
    walk_coeff : (a, b, c, d)
    slope_factor : float
    lam : float
        ``λ``, the weight of the units' costs.
    angles, factors : tuple of float
        The vertical-factor table.
    surface_distance : bool
    line : int
    """

    kind: str
    walk_coeff: tuple = (0.72, 6.0, 1.9998, -1.9998)
    slope_factor: float = -0.2125
    lam: float = 1.0
    angles: tuple = ()
    factors: tuple = ()
    surface_distance: bool = False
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
    slope_model : ArcSlopeModel or None
        The ``slope_model:`` block (arc costs from the DEM's height differences).
    classify : anisonav.model.legend.classify.Classify or None
        The ``classify:`` block: RASTER is the DEM or a declared raster, and each cell's unit
        comes from rules (:mod:`anisonav.terrain.classify`).
    """

    units: tuple[Unit, ...]
    nodata: str = IMPASSABLE
    source: str = "<string>"
    rasters: tuple[RasterRef, ...] = ()
    terrain: Terrain | None = None
    slope_model: ArcSlopeModel | None = None
    classify: object | None = None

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
        return (self.descent_gain > 0 or self.slope_model is not None
                or any(unit.uses_dem for unit in self.units)
                or (self.classify is not None and self.classify.needs_dem))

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


def pair_of(values, of_costs: bool) -> tuple[float, float]:
    """Eigenvalues of a table entry: ``(a, b)`` or ``(λ,)`` (→ ``(λ, λ)``), costs converted."""
    lam = tuple(eigenvalue_from_cost(v) if of_costs else float(v) for v in values)
    return lam * 2 if len(lam) == 1 else lam
