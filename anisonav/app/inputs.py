"""A query's inputs: its legend, raster and field; its points located and checked once."""
from __future__ import annotations

from ..errors import InputError

__all__ = ["load_inputs", "compile_raster", "locate_points", "locate_starts", "check_passable"]


def load_inputs(raster_path, legend_path, check=None, cost_surface=False):
    """The legend, then the raster (each error names its file); no raster if its path is None.

    ``check(legend)``, if given, runs between the two (the outputs checked against the files the
    legend names, before the raster is read).  ``cost_surface``: the raster holds costs per
    metre and there is no legend file (:mod:`anisonav.terrain.surface`).
    """
    from ..io.raster import read_labels
    from ..model.legend import load_legend

    if cost_surface:
        from ..terrain.surface import cost_surface_legend, read_cost_surface

        if legend_path is not None:
            raise InputError("--cost-surface reads the costs from the raster itself: give no "
                             "--legend")
        legend = cost_surface_legend(raster_path or "<cost surface>")
        if check is not None:
            check(legend)
        return legend, (read_cost_surface(raster_path) if raster_path is not None else None)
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
    from ..terrain.surface import CostSurface, surface_field

    if isinstance(raster, CostSurface):
        return surface_field(raster)
    if raster.nodata is not None and raster.nodata_mask.all():
        raise InputError(f"{raster.path}: every cell is nodata ({raster.nodata}); nothing to plan on")
    if legend.needs_terrain or (terrain is not None and terrain.given):
        from ..terrain.load import field_of_raster

        return field_of_raster(raster, legend, rasters=terrain.raster_paths if terrain else None,
                               dem=terrain.dem if terrain else None)
    return compile_field(raster.labels, legend, transform=raster.transform, crs=raster.crs,
                         nodata=raster.nodata, source=raster.path)


def locate_points(raster, points, one_start=True):
    """``(start Point or None, [goal Points])`` of a :class:`~anisonav.query.Points` on
    ``raster``: parsed and checked to lie inside it (messages name the option and the value).

    A point that names a file of points (vector or CSV, :func:`anisonav.io.vector.read_points`)
    stands for the points it holds: every one a goal, or a start.  Several starts are refused
    if ``one_start`` (batch jobs, windowed plans); otherwise the first is returned
    (:func:`locate_starts` gives them all)."""
    from ..io.coords import resolve_point

    starts = locate_starts(raster, points)
    if one_start and len(starts) > 1:
        given = " ".join(f"--start {s}" for s in points.starts)
        if points.starts_file is not None:
            given += f" --starts {points.starts_file}"
        raise InputError(f"{given.strip()}: holds {len(starts)} points; a search here has one "
                         "start (keep one, or plan from each with `anisonav batch`)")
    goals = [resolve_point(raster, *item) for g in points.goals
             for item in point_texts(raster, g, points.coords, "--goal")]
    return (starts[0] if starts else None), goals


def locate_starts(raster, points) -> list:
    """Every start Point: the ``--start`` ones (a file of points: each of its points, see
    :func:`point_texts`), then those of ``--starts FILE`` (:mod:`anisonav.io.points`; a file's
    lon/lat points are read as such)."""
    from ..io.coords import resolve_point

    starts = [resolve_point(raster, *item) for s in points.starts
              for item in point_texts(raster, s, points.coords, "--start")]
    if points.starts_file is not None:
        from ..io.points import read_points

        for p in read_points(points.starts_file):
            mode = "lonlat" if p.lonlat else points.coords
            starts.append(resolve_point(raster, f"{p.x!r},{p.y!r}", mode, f"--starts {p.where}"))
    return starts


def point_texts(raster, text, mode, option) -> list:
    """``[(text, mode, option)]`` of a point option's value: itself (``X,Y``), or one per point
    of the file it names.  A vector file's points are reprojected to the raster's CRS and read
    as map coordinates; a CSV file's are read in ``mode``, as the command line's."""
    import os

    from ..io.vector import POINT_FILE_SUFFIXES, is_point_file, read_points

    if not is_point_file(text):
        if os.path.splitext(str(text))[1].lower() in POINT_FILE_SUFFIXES:
            raise InputError(f"{option} {text}: no such file (a file of points)")
        return [(text, mode, option)]
    tabular = os.path.splitext(text)[1].lower() in (".csv", ".txt")
    found = read_points(text, crs=None if tabular else raster.crs)
    mode = mode if tabular else "map"
    return [(f"{x!r},{y!r}", mode, f"{option} {text} point {i}")
            for i, (x, y) in enumerate(found, start=1)]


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
