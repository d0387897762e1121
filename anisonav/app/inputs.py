"""A query's inputs: its legend, raster and field; its points located and checked once."""
from __future__ import annotations

from ..errors import InputError

__all__ = ["load_inputs", "compile_raster", "locate_points", "locate_starts", "check_passable"]


def load_inputs(raster_path, legend_path, check=None):
    """The legend, then the raster (each error names its file); no raster if its path is None.

    ``check(legend)``, if given, runs between the two (the outputs checked against the files the
    legend names, before the raster is read).
    """
    from ..io.raster import read_labels
    from ..model.legend import load_legend

    legend = load_legend(legend_path)
    if check is not None:
        check(legend)
    raster = read_labels(raster_path) if raster_path is not None else None
    return legend, raster


def compile_raster(raster, legend, terrain=None):
    """The field of ``raster`` under ``legend``; an all-nodata raster is bad input.

    A legend with terrain features reads its DEM and auxiliary rasters (``terrain``, a
    :class:`~anisonav.query.TerrainInputs`, overrides the legend's paths): see
    :mod:`anisonav.terrain`.
    """
    from ..field import compile_field

    if raster.nodata is not None and raster.nodata_mask.all():
        raise InputError(f"{raster.path}: every cell is nodata ({raster.nodata}); nothing to plan on")
    if legend.needs_terrain or (terrain is not None and terrain.given):
        from ..terrain.load import field_of_raster

        return field_of_raster(raster, legend, rasters=terrain.raster_paths if terrain else None,
                               dem=terrain.dem if terrain else None)
    return compile_field(raster.labels, legend, transform=raster.transform, crs=raster.crs,
                         nodata=raster.nodata, source=raster.path)


def locate_points(raster, points):
    """``(start Point or None, [goal Points])`` of a :class:`~anisonav.query.Points` on
    ``raster``: parsed and checked to lie inside it (messages name the option and the value).
    With several starts, the first (:func:`locate_starts` gives them all)."""
    from ..io.coords import resolve_point

    starts = locate_starts(raster, points)
    goals = [resolve_point(raster, g, points.coords, "--goal") for g in points.goals]
    return (starts[0] if starts else None), goals


def locate_starts(raster, points) -> list:
    """Every start Point: the ``--start`` ones, then those of ``--starts FILE``
    (:mod:`anisonav.io.points`; a file's lon/lat points are read as such)."""
    from ..io.coords import resolve_point

    starts = [resolve_point(raster, s, points.coords, "--start") for s in points.starts]
    if points.starts_file is not None:
        from ..io.points import read_points

        for p in read_points(points.starts_file):
            mode = "lonlat" if p.lonlat else points.coords
            starts.append(resolve_point(raster, f"{p.x!r},{p.y!r}", mode, f"--starts {p.where}"))
    return starts


def check_passable(field, point) -> None:
    """A start or goal in an impassable or nodata cell is bad input, named as the user gave it."""
    from ..field import NODATA_NAME

    row, col = point.cell
    unit = int(field.unit_index[row, col])
    if field.passable[unit]:
        return
    name = field.names[unit]
    where = f"cell (col {col}, row {row})"
    if name == NODATA_NAME and field.legend.unit_named(NODATA_NAME) is None:
        raise InputError(f"{point.label} is in a nodata {where}, which the legend makes impassable")
    raise InputError(f"{point.label} is in impassable unit {name!r}, {where}")
