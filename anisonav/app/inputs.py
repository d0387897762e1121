"""A query's inputs: its legend, raster and field; its points located and checked once."""
from __future__ import annotations

from ..errors import InputError

__all__ = ["load_inputs", "compile_raster", "locate_points", "locate_starts", "locate_goals",
           "check_passable", "place_points"]


def load_inputs(raster_path, legend_path, check=None, cost_surface=False, per_cell=False,
                terrain=None):
    """The legend, then the raster (each error names its file); no raster if its path is None.

    ``check(legend)``, if given, runs between the two (the outputs checked against the files the
    legend names, before the raster is read).  ``cost_surface``: the raster holds costs per
    metre and there is no legend file (:mod:`anisonav.terrain.surface`); ``per_cell``: its
    values are costs per cell crossed, as GRASS ``r.cost`` reads them (``--friction-per-cell``).
    A legend with a ``classify:`` block reads the raster as the DEM or the raster it names and
    derives the labels (:func:`read_raster`; ``terrain``: the query's ``--dem``/``--raster``).
    """
    from ..model.legend import load_legend

    if cost_surface:
        from ..terrain.surface import cost_surface_legend, read_cost_surface

        if legend_path is not None:
            raise InputError("--cost-surface reads the costs from the raster itself: give no "
                             "--legend")
        legend = cost_surface_legend(raster_path or "<cost surface>")
        if check is not None:
            check(legend)
        return legend, (read_cost_surface(raster_path, per_cell=per_cell)
                        if raster_path is not None else None)
    legend = load_legend(legend_path)
    if check is not None:
        check(legend)
    raster = read_raster(raster_path, legend, terrain) if raster_path is not None else None
    return legend, raster


def read_raster(raster_path, legend, terrain=None):
    """The label raster of a query: the file itself, or, for a legend that classifies, the
    labels derived from it (:mod:`anisonav.terrain.classify`; its ``classified_dem`` is the
    DEM's path when RASTER is the DEM)."""
    from ..io.raster import read_labels

    if getattr(legend, "classify", None) is None:
        return read_labels(raster_path)
    from ..terrain.classify import classify_raster

    raster, dem_path = classify_raster(legend, raster_path, terrain)
    object.__setattr__(raster, "classified_dem", dem_path)
    return raster


def compile_raster(raster, legend, terrain=None):
    """The field of ``raster`` under ``legend``; an all-nodata raster is bad input.

    A legend with terrain features reads its DEM and auxiliary rasters (``terrain``, a
    :class:`~anisonav.query.TerrainInputs`, overrides the legend's paths): see
    :mod:`anisonav.terrain`.
    """
    from ..field import compile_field
    from ..terrain.surface import CostSurface, surface_field

    if isinstance(raster, CostSurface):
        return surface_field(raster)
    if raster.nodata is not None and raster.nodata_mask.all():
        raise InputError(f"{raster.path}: every cell is nodata ({raster.nodata}); nothing to plan on")
    if legend.needs_terrain or (terrain is not None and terrain.given):
        from ..terrain.load import field_of_raster

        dem = terrain.dem if terrain is not None else None
        if dem is None and legend.needs_dem:  # a classified DEM: it is also the terrain's
            dem = getattr(raster, "classified_dem", None)
        return field_of_raster(raster, legend, rasters=terrain.raster_paths if terrain else None,
                               dem=dem)
    return compile_field(raster.labels, legend, transform=raster.transform, crs=raster.crs,
                         nodata=raster.nodata, source=raster.path)


def locate_points(raster, points, one_start=True):
    """``(start Point or None, [goal Points])`` of a :class:`~anisonav.query.Points` on
    ``raster``: parsed and checked to lie inside it (messages name the option and the value).

    A point that names a file of points (:mod:`anisonav.io.points`) stands for the points it
    holds: every one a goal, or a start.  Several starts are refused if ``one_start`` (where a
    search takes one start: a windowed plan); otherwise the first is returned
    (:func:`locate_starts` gives them all)."""
    starts = locate_starts(raster, points)
    if one_start and len(starts) > 1:
        raise InputError(f"{_given_starts(points)}: {len(starts)} starts; a search here (a "
                         "raster planned on a window, --max-memory) takes one start: keep one, "
                         "or plan from each in turn")
    return (starts[0] if starts else None), locate_goals(raster, points)


def locate_goals(raster, points) -> list:
    """Every goal Point (a file of points: each of its points)."""
    return [point for g in points.goals
            for point in _points_of(raster, g, points.coords, "--goal")]


def _given_starts(points) -> str:
    given = [f"--start {s}" for s in points.starts]
    if points.starts_file is not None:
        given.append(f"--starts {points.starts_file}")
    if points.start_raster is not None:
        given.append(f"--start-raster {points.start_raster}")
    return " ".join(given)


def locate_starts(raster, points) -> list:
    """Every start Point: the ``--start`` ones (a file of points: each of its points), then
    those of ``--starts FILE``, read by :func:`anisonav.io.points.read_points`, then the cells
    of ``--start-raster`` (:func:`raster_starts`)."""
    starts = [point for s in points.starts
              for point in _points_of(raster, s, points.coords, "--start")]
    if points.starts_file is not None:
        starts += file_points(raster, points.starts_file, points.coords, "--starts")
    if points.start_raster is not None:
        starts += raster_starts(raster, points.start_raster)
    return starts


def raster_starts(raster, path) -> list:
    """The start Points of a start raster (GRASS ``r.cost start_raster=``, ArcGIS's source
    raster): its cells that hold a value (not nodata, not NaN; 0 included), in row-major
    order, each with its value (``--allocation-values start-raster`` writes them).  It must be
    on ``raster``'s grid; one in which every cell holds a value is refused (it has no nodata:
    every cell would be a start)."""
    import numpy as np

    from ..io.coords import Point, cell_centre
    from ..terrain.load import read_on_grid

    option = f"--start-raster {path}"
    values = read_on_grid(path, _Grid(raster), "start raster")
    rows, cols = np.nonzero(np.isfinite(values))
    if len(rows) == 0:
        raise InputError(f"{option}: no cell holds a value (starts are the cells with one)")
    if len(rows) == values.size:
        raise InputError(f"{option}: every cell holds a value, so every cell would be a start: "
                         "starts are the cells that are not nodata (as r.cost start_raster=); "
                         "give the raster a nodata value (gdal_edit.py -a_nodata 0 FILE)")
    return [Point(option=option, text=f"{c},{r}", mode="pixel", given=(float(c), float(r)),
                  cell=(int(r), int(c)), xy=cell_centre(raster.transform, int(r), int(c)),
                  value=float(values[r, c]))
            for r, c in zip(rows.tolist(), cols.tolist())]


def _points_of(raster, text, mode, option) -> list:
    """The Points of a point option's value: itself (``X,Y``), or those of the file it names."""
    import os

    from ..io.coords import resolve_point
    from ..io.points import POINT_FILE_SUFFIXES, is_point_file

    if is_point_file(text):
        return file_points(raster, text, mode, option)
    if os.path.splitext(str(text))[1].lower() in POINT_FILE_SUFFIXES:
        raise InputError(f"{option} {text}: no such file (a file of points)")
    return [resolve_point(raster, text, mode, option)]


def file_points(raster, path, mode, option) -> list:
    """The Points of a file of points (:mod:`anisonav.io.points`): vector points reprojected
    to the raster's CRS (map coordinates), CSV points read in their columns' mode or, for
    ``x``/``y`` columns, in ``mode`` (the command line's); every message names ``option``."""
    from ..io.coords import resolve_point
    from ..io.points import read_points

    try:
        found = read_points(path, crs=raster.crs)
    except InputError as err:
        raise InputError(f"{option} {err}") from None
    return [resolve_point(raster, f"{_number(p.x)},{_number(p.y)}", p.mode or mode,
                          f"{option} {p.where}") for p in found]


def _number(value: float) -> str:
    """A file's number as text, exactly (``3``, not ``3.0``; ``500010.25``)."""
    return str(int(value)) if value.is_integer() and abs(value) < 2 ** 53 else repr(value)


class _Grid:
    """What :func:`~anisonav.terrain.load.read_on_grid` needs of a raster (its shape, grid and
    name), for any raster this layer holds (labels, a cost surface, a windowed raster)."""

    def __init__(self, raster):
        self.shape = tuple(raster.shape)
        self.height, self.width = self.shape
        self.transform, self.crs = raster.transform, raster.crs
        self.georeferenced, self.path = raster.georeferenced, raster.path


def check_passable(field, point) -> None:
    """A start or goal in an impassable or nodata cell is bad input, named as the user gave it."""
    from ..field import NODATA_NAME

    row, col = point.cell
    unit = int(field.unit_index[row, col])
    if field.passable[unit]:
        return
    name = field.names[unit]
    where = f"cell (col {col}, row {row})"
    if name == NODATA_NAME and _is_cost_surface(field):
        raise InputError(f"{point.label} is in a nodata {where} of the cost surface (a cell "
                         "without a cost cannot be crossed)")
    if name == NODATA_NAME and field.legend.unit_named(NODATA_NAME) is None:
        raise InputError(f"{point.label} is in a nodata {where}, which the legend makes impassable")
    raise InputError(f"{point.label} is in impassable unit {name!r}, {where}")


def _is_cost_surface(field) -> bool:
    from ..terrain.surface import COST_SURFACE

    units = getattr(field.legend, "units", ())
    return len(units) == 1 and units[0].name == COST_SURFACE


def place_points(field, points, snap=None) -> list:
    """``points`` checked to lie on passable cells (:func:`check_passable`); with ``snap`` (a
    ``--snap`` value) one on an impassable or nodata cell is moved to the nearest passable cell
    within that distance (:mod:`anisonav.io.snap`), and the error stays if there is none."""
    if snap is None:
        for point in points:
            check_passable(field, point)
        return list(points)
    import numpy as np

    from ..io.snap import snap_point

    passable = (field.unit_index, np.asarray(field.passable, dtype=bool))
    placed = []
    for point in points:
        try:
            check_passable(field, point)
        except InputError as err:
            moved = snap_point(field, point, snap, passable)
            if moved is None:
                raise InputError(f"{err}; no passable cell within --snap {snap}") from None
            point = moved
        placed.append(point)
    return placed
