"""Compilation of a label raster and its legend into a compact per-cell field.

The field keeps one small integer per cell (the index of the cell's unit) plus per-unit tables:
tensors, anisotropy codes and passability.  Arc costs are derived from these on the fly by the
search kernels, so nothing of size cells × neighbours is ever stored.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .model.geometry import cell_centres, row_jacobians
from .model.tensors import ANISOTROPY_CODES, MIXED, six_coefficients, unit_six_coefficients

#: Anisotropy names by code.
ANISOTROPY_NAMES = {code: name for name, code in ANISOTROPY_CODES.items()}
#: Anisotropy code of impassable cells in compiled fields.
IMPASSABLE_CODE = 255
NODATA_NAME = "nodata"


@dataclass(frozen=True, eq=False)
class Field:
    """A label raster compiled against a legend.

    Attributes
    ----------
    unit_index : (rows, cols) uint8 or uint16
        Index of each cell's unit in ``names``; the last index is nodata when it is impassable.
    names : tuple of str
        Unit names, in legend order (plus ``'nodata'`` last when nodata is impassable).
    matrices : (U, 2, 2) float64
        Tensor ``A`` of each unit (zeros for impassable ones; a mixed unit's weak part).
    anisotropy : (U,) uint8
        0 isotropic, 1 weak, 2 strong, 3 mixed, 255 impassable.
    passable : (U,) bool
    present : (U,) bool
        Whether any cell of the raster belongs to the unit.
    jacobians : (C, 2, 2) float64
        Ground Jacobians: ``(east, north) = J @ (dcol, drow)``, in metres.
    row_class : (rows,) int32
        Which Jacobian each row uses (one for projected rasters, one per row for geographic ones).
    transform, crs :
        The raster's affine transform (None if ungeoreferenced) and CRS (None if absent).
    legend : anisonav.model.legend.Legend
    coefficients : (rows, cols, 6) or (rows, cols, 1) float64, or (rows, cols, 1) float32, or None
        Per-cell cost coefficients ``[w11, w12, w22, c, b1, b2]`` (weak part and strong closed
        form) for terrain-derived fields whose orientation or eigenvalues vary from cell to cell
        (see :mod:`anisonav.terrain`), or one value per cell, a friction: an isotropic cost per
        metre (cost surfaces: ``W = f²·I``, :func:`anisonav.model.tensors.six_coefficients`),
        float32 where the raster holds float32 (read as they are, widened exactly); None: every
        cell takes its unit's tensor.
    coefficient_divisor : (rows,) float64 or None
        Frictions given per cell crossed (GRASS ``r.cost``'s, ``--friction-per-cell``) and kept
        as the raster holds them: a cell's cost per metre is its value ÷ its row's divisor (the
        cells' east-west size in metres), divided where it is read, in float64, as a float64
        map is divided once (the same bits); None: the coefficients are costs per metre
        (:meth:`per_metre_coefficients`).
    heights : (rows, cols) float64 or None
        Elevations (metres) for a potential-based descent gain.
    descent_gain : float
        ``k`` of the elevation term ``k·Δh`` added to every arc (gain ``k`` per metre of descent).
    heights_known : (rows, cols) bool or None
        Where ``heights`` holds the DEM's value (elsewhere the DEM had none and ``heights`` 0):
        the elevation along paths (:mod:`anisonav.terrain.profile`) interpolates these only.
    strong_matrices : (U, 2, 2) float64 or None
        The strong part's tensor of each mixed unit (code 3; zeros for the others), whose weak
        part is in ``matrices``; None when there is no mixed unit in the per-unit tables (mixed
        units of a field with per-cell coefficients stand in there as their strong part).
    """

    unit_index: np.ndarray
    names: tuple
    matrices: np.ndarray
    anisotropy: np.ndarray
    passable: np.ndarray
    present: np.ndarray
    jacobians: np.ndarray
    row_class: np.ndarray
    transform: object
    crs: object
    legend: object
    coefficients: np.ndarray | None = None
    heights: np.ndarray | None = None
    descent_gain: float = 0.0
    heights_known: np.ndarray | None = None
    coefficient_divisor: np.ndarray | None = None
    strong_matrices: np.ndarray | None = None

    def unit_coefficients(self) -> np.ndarray:
        """Six coefficients ``[w11, w12, w22, c, b1, b2]`` of each unit's tensor(s), ``(U, 6)``
        (zeros if impassable; :func:`anisonav.model.tensors.unit_six_coefficients`)."""
        out = np.zeros((len(self.names), 6))
        for u, code in enumerate(self.anisotropy):
            if self.passable[u]:
                strong = None if self.strong_matrices is None else self.strong_matrices[u]
                out[u] = unit_six_coefficients(int(code), self.matrices[u], strong)
        return out

    def unit_tensor(self, u: int) -> tuple[str, np.ndarray]:
        """``(anisotropy, tensor)`` of passable unit ``u`` as
        :func:`~anisonav.model.tensors.cost_per_length` and
        :func:`~anisonav.model.envelope.unit_gaps` take them: its ``A``, or a mixed unit's six
        coefficients."""
        kind = ANISOTROPY_NAMES[int(self.anisotropy[u])]
        if kind != MIXED:
            return kind, self.matrices[u]
        return kind, unit_six_coefficients(int(self.anisotropy[u]), self.matrices[u],
                                           self.strong_matrices[u])

    def per_metre_coefficients(self, rows=slice(None), cols=slice(None)) -> np.ndarray | None:
        """The per-cell coefficients of ``[rows, cols]`` (slices, or index arrays of cells) as
        costs per metre in float64 (a copy where they are stored otherwise): for what reads six
        coefficients (:func:`anisonav.model.tensors.six_coefficients`), not the searches."""
        if self.coefficients is None:
            return None
        values = np.asarray(self.coefficients[rows, cols], dtype=np.float64)
        if self.coefficient_divisor is None:
            return values
        divisor = self.coefficient_divisor[rows]
        return values / np.reshape(divisor, np.shape(divisor) + (1,) * (values.ndim - np.ndim(divisor)))

    @property
    def shape(self) -> tuple[int, int]:
        return self.unit_index.shape

    @property
    def uniform(self) -> bool:
        """True when all rows share one ground Jacobian (projected or ungeoreferenced)."""
        return len(self.jacobians) == 1

    def cell_xy(self, rows, cols) -> np.ndarray:
        """Map coordinates of cell centres, (N, 2); pixel centres if ungeoreferenced."""
        return cell_centres(self.transform, rows, cols)

    def tensor_bands(self) -> tuple[list, list]:
        """Per-cell tensor bands ``(names, arrays)`` for ``anisonav compile`` (NaN: impassable).

        Per-unit fields: ``g11, g12, g22`` (the unit's ``A`` in the east/north ground frame) and
        ``anisotropy`` (0 isotropic, 1 weak, 2 strong, 255 impassable or nodata).  Fields with
        per-cell coefficients (terrain legends) or a mixed unit present give the weak part
        ``W`` as ``g11, g12, g22`` and the strong part as ``s11, s12, s22`` (NaN where a cell
        has none of that part), and code 3 for cells with both (mixed units).
        """
        passable = self.passable[self.unit_index]
        mixed = (self.anisotropy == ANISOTROPY_CODES["mixed"]) & self.present
        if self.coefficients is None and not mixed.any():
            g = np.where(self.passable[:, None, None], self.matrices, np.nan)
            arrays = [g[:, 0, 0][self.unit_index], g[:, 0, 1][self.unit_index],
                      g[:, 1, 1][self.unit_index]]
            code = self.anisotropy[self.unit_index].astype(float)
            return ["g11", "g12", "g22", "anisotropy"], arrays + [code]
        coefficients = (self.unit_coefficients()[self.unit_index] if self.coefficients is None
                        else six_coefficients(self.per_metre_coefficients()))
        w11, w12, w22, c, b1, b2 = np.moveaxis(coefficients, -1, 0)
        weak = passable & ((w11 != 0) | (w12 != 0) | (w22 != 0))
        strong = passable & ((c != 0) | (b1 != 0) | (b2 != 0))
        isotropic = weak & ~strong & (w12 == 0) & (w11 == w22)
        code = np.select([weak & strong, strong, isotropic, weak], [3, 2, 0, 1], 255).astype(float)
        arrays = [np.where(weak, v, np.nan) for v in (w11, w12, w22)]
        arrays += [np.where(strong, v, np.nan) for v in (c + b1, b2, c - b1)]
        return ["g11", "g12", "g22", "s11", "s12", "s22", "anisotropy"], arrays + [code]

    def check_cell(self, cell, what: str = "point") -> tuple[int, int]:
        """Validate a (row, col) cell: inside the raster and passable, else :class:`InputError`."""
        row, col = (int(v) for v in cell)
        rows, cols = self.shape
        if not (0 <= row < rows and 0 <= col < cols):
            raise InputError(
                f"{what} (col {col}, row {row}) is outside the raster ({cols} columns × {rows} rows)"
            )
        unit = int(self.unit_index[row, col])
        if not self.passable[unit]:
            raise InputError(f"{what} (col {col}, row {row}) lies in impassable {self.names[unit]!r}")
        return row, col


def _unit_tables(legend):
    names, matrices, codes, passable = [], [], [], []
    for unit in legend.units:
        names.append(unit.name)
        passable.append(not unit.impassable)
        if unit.impassable:
            matrices.append(np.zeros((2, 2)))
            codes.append(IMPASSABLE_CODE)
        else:
            matrices.append(unit.matrix)
            codes.append(ANISOTROPY_CODES[unit.anisotropy])
    return names, matrices, codes, passable


def _lookup_table(labels, values):
    """Unit index per label value for small integer rasters (a table, not a per-cell search)."""
    info = np.iinfo(labels.dtype)
    table = np.full(int(info.max) - int(info.min) + 1, -1, dtype=np.int32)
    inside = (values >= info.min) & (values <= info.max)
    table[values[inside] - int(info.min)] = np.nonzero(inside)[0]
    return table[labels.astype(np.int64, copy=False) - int(info.min)] if info.min < 0 else table[labels]


def _search_lookup(labels, values):
    order = np.argsort(values)
    pos = np.clip(np.searchsorted(values[order], labels), 0, len(values) - 1)
    index = order[pos].astype(np.int32)
    index[values[order][pos] != labels] = -1
    return index


def _label_lookup(labels, legend, nodata_index, nodata_mask, source):
    values = np.array([u.value for u in legend.units], dtype=np.int64)
    small = np.issubdtype(labels.dtype, np.integer) and labels.dtype.itemsize <= 2
    index = _lookup_table(labels, values) if small else _search_lookup(labels, values)
    index[nodata_mask] = nodata_index
    missing = index < 0
    if missing.any():
        absent = np.unique(labels[missing])
        shown = ", ".join(str(v) for v in absent[:10]) + (" ..." if len(absent) > 10 else "")
        raise InputError(
            f"{source}: label value(s) {shown} have no unit in legend {legend.source}"
        )
    return index


def compile_field(labels, legend, *, transform=None, crs=None, nodata=None, source="raster"):
    """Compile a label raster against a legend.

    Parameters
    ----------
    labels : (rows, cols) array of int (or float with NaN nodata)
        The label raster.
    legend : anisonav.model.legend.Legend
    transform : affine.Affine, optional
        Pixel → map transform; None means north-up unit pixels (an ungeoreferenced image).
    crs : rasterio.crs.CRS, optional
        The raster's CRS; a geographic CRS scales each row to metres.
    nodata : number, optional
        The raster's nodata value; such cells take the legend's ``nodata`` rule.
    source : str
        Name of the raster in error messages.

    Returns
    -------
    Field

    Raises
    ------
    InputError
        A label value with no unit, or a raster with no passable cell; a legend whose costs or
        azimuths come from rasters (``{raster: NAME}``) or from a DEM (slopes, ``uphill``),
        which this function cannot read: :func:`anisonav.terrain.compile_terrain_field` takes
        them (arrays), :func:`anisonav.terrain.load_terrain_field` reads them from files.

    Examples
    --------
    >>> from anisonav.model.legend import parse_legend
    >>> legend = parse_legend("units: [{value: 1, name: grass, anisotropy: isotropic, eigenvalue: 4}]")
    >>> field = compile_field(np.ones((3, 4), int), legend)
    >>> field.shape, field.names
    ((3, 4), ('grass', 'nodata'))
    """
    if legend.needs_terrain:
        raise InputError(f"{source}: {_terrain_inputs(legend)}: compile_field cannot read them "
                         "(it would take their costs as 1); use "
                         "anisonav.terrain.compile_terrain_field(labels, legend, rasters=…, "
                         "dem=…) with the arrays, or anisonav.terrain.load_terrain_field for files")
    return compile_unit_field(labels, legend, transform=transform, crs=crs, nodata=nodata,
                          source=source)


def _terrain_inputs(legend) -> str:
    """What a terrain legend needs besides the labels, for messages."""
    needs = []
    names = sorted({name for unit in legend.units if unit.per_cell
                    for name in getattr(unit, "rasters_used", ())})
    if names:
        needs.append("the raster(s) " + ", ".join(repr(n) for n in names))
    if legend.needs_dem:
        needs.append("a DEM (terrain: dem)")
    what = " and ".join(needs) or "terrain inputs"
    return f"legend {legend.source} needs {what}"


def compile_unit_field(labels, legend, *, transform=None, crs=None, nodata=None, source="raster"):
    """:func:`compile_field` without the terrain check (the per-unit tables of a terrain
    legend: :func:`anisonav.terrain.compile_terrain_field`)."""
    labels = np.asarray(labels)
    if labels.ndim != 2 or labels.size == 0:
        raise InputError(f"{source}: expected a non-empty 2-D label raster, got shape {labels.shape}")
    names, matrices, codes, passable = _unit_tables(legend)
    nodata_mask = np.zeros(labels.shape, dtype=bool)
    if nodata is not None:
        nodata_mask = np.isnan(labels) if np.isnan(nodata) else labels == nodata
    elif np.issubdtype(labels.dtype, np.floating):
        nodata_mask = np.isnan(labels)
    if nodata_mask.any() and np.issubdtype(labels.dtype, np.floating):
        labels = np.where(nodata_mask, 0, labels)
    if legend.nodata == "impassable":
        nodata_index = len(names)
        names.append(NODATA_NAME)
        matrices.append(np.zeros((2, 2)))
        codes.append(IMPASSABLE_CODE)
        passable.append(False)
    else:
        nodata_index = names.index(legend.nodata)
    index = _label_lookup(labels, legend, nodata_index, nodata_mask, source)
    dtype = np.uint8 if len(names) <= 256 else np.uint16
    unit_index = index.astype(dtype, order="C")  # the kernels walk it row by row
    present = np.bincount(unit_index.ravel(), minlength=len(names)) > 0
    passable = np.array(passable, dtype=bool)
    if not (present & passable).any():
        raise InputError(f"{source}: no passable cell (every cell is nodata or impassable)")
    jacobians, row_class = row_jacobians(transform, crs, *labels.shape)
    return Field(
        unit_index=unit_index,
        names=tuple(names),
        matrices=np.array(matrices, dtype=float),
        anisotropy=np.array(codes, dtype=np.uint8),
        passable=passable,
        present=present,
        jacobians=jacobians,
        row_class=row_class,
        transform=transform,
        crs=crs,
        legend=legend,
    )
