"""Before any work: a query's outputs checked against its inputs and each other, and for writing.

``anisonav plan``, ``compile`` and every ``batch`` job call :func:`check_query` before they read
a raster: an output that is the same file as the raster, the legend, the DEM, an auxiliary
raster (given as an option or declared by the legend) or the job/query file, or as another
output, is refused (exit 2, naming both paths); so is an output whose directory cannot be
written.  See :mod:`anisonav.io.paths`.
"""
from __future__ import annotations

import os

from ..errors import InputError
from ..io.paths import STDOUT, check_outputs

__all__ = ["query_inputs", "query_outputs", "check_query", "legend_inputs"]


def query_inputs(query, legend=None) -> list:
    """``[(label, path)]`` of what a query reads (``legend``: its loaded legend, for the DEM and
    auxiliary rasters it declares)."""
    items = [("RASTER", query.raster), ("--legend", query.legend)]
    terrain = query.terrain
    if terrain.dem:
        items.append(("--dem", terrain.dem))
    items += [(f"--raster {name}", path) for name, path in terrain.rasters]
    items += point_files(query.points)
    items.append(("--starts", query.points.starts_file))
    items.append(("--start-raster", query.points.start_raster))
    if legend is not None:
        items += legend_inputs(legend)
    return [(label, path) for label, path in items if path]


def point_files(points) -> list:
    """The files of points a query reads (``--start FILE``, ``--goal FILE``)."""
    from ..io.points import is_point_file

    named = [("--start", s) for s in points.starts] + [("--goal", g) for g in points.goals]
    return [(label, text) for label, text in named if text and is_point_file(text)]


def legend_inputs(legend) -> list:
    """The DEM and auxiliary rasters a legend declares, labelled as the legend names them."""
    items = []
    if legend.dem_path:
        items.append((f"the DEM of {legend.source}", legend.dem_path))
    items += [(f"raster {name!r} of {legend.source}", path)
              for name, path in legend.raster_paths.items()]
    return items


def query_outputs(query, geojson_label: str = "-o") -> list:
    """``[(label, path)]`` of the files a query writes, labelled by their options."""
    out = query.output
    items = [(geojson_label, out.geojson), ("--png", out.png), ("--overlay-tif", out.overlay_tif),
             ("--cost-raster", out.cost_raster), ("--charge-raster", out.charge_raster),
             ("--direction-raster", out.direction_raster),
             ("--allocation-raster", out.allocation_raster), ("--plot", out.plot),
             ("--profile", out.profile)]
    return [(label, path) for label, path in items if path and path != STDOUT]


def check_query(query, legend=None, *, extra_inputs=(), extra_outputs=(),
                create_dirs: bool = False, geojson_label: str = "-o") -> None:
    """Refuse (``InputError``, exit 2) a query whose outputs would overwrite one of its inputs or
    each other, whose names say another format than is written to them
    (:mod:`anisonav.io.formats`), or cannot be written (``create_dirs``: missing directories will be made).

    Examples
    --------
    >>> import os, tempfile
    >>> from anisonav.query import OutputOptions, Query
    >>> d = tempfile.mkdtemp()
    >>> raster = os.path.join(d, "map.tif"); _ = open(raster, "wb").write(b"x")
    >>> check_query(Query(raster, os.path.join(d, "l.yaml"),
    ...                   output=OutputOptions(png=raster)))
    Traceback (most recent call last):
    ...
    anisonav.errors.InputError: --png .../map.tif is the same file as RASTER .../map.tif: refusing to overwrite an input
    """
    from ..io.directions import check_direction_format
    from ..io.formats import check_output_names
    from ..io.paths import check_writable

    if query.search.battery is not None:
        check_battery_query(query)
    if query.output.direction_raster:
        check_direction_format(query.output.direction_format, query.search.neighbourhood,
                               query.search.solver)
    inputs = query_inputs(query, legend) + list(extra_inputs)
    named = query_outputs(query, geojson_label)
    outputs = named + list(extra_outputs)
    check_outputs(inputs, outputs, writable=False)
    # --png x.jpg: exit 2, before any work.  An existing file is checked once the legend is
    # read (the next call): it may be a DEM or raster the legend names, which that says first.
    later = legend is None and query.legend is not None
    check_output_names([("-o" if label == geojson_label else label, path)
                        for label, path in named
                        if not (later and os.path.exists(path))])
    for label, path in outputs:
        check_writable(path, label, create_dirs=create_dirs)


def check_battery_query(query) -> None:
    """What a battery's plan cannot do (``InputError``, exit 2): cost-to-go outputs (the
    charge raster is its field), several starts, a cost cap."""
    out = query.output
    field_outputs = [("--cost-raster", out.cost_raster),
                     ("--direction-raster", out.direction_raster),
                     ("--allocation-raster", out.allocation_raster), ("--plot", out.plot),
                     ("--profile", out.profile)]
    given = [label for label, path in field_outputs if path]
    if given:
        raise InputError(f"{given[0]} is not written with --battery: --charge-raster writes the "
                         "battery's field (the most charge at every cell)")
    points = query.points
    if len(points.starts) > 1 or points.starts_file or points.start_raster:
        raise InputError("--battery plans from one start: give one --start")
    if query.search.max_cost is not None:
        raise InputError("--battery takes no --max-cost: the battery's charge bounds the energy")


def check_paths(inputs, outputs, *, create_dirs: bool = False) -> None:
    """:func:`anisonav.io.paths.check_outputs` and writability, for labelled paths."""
    from ..io.paths import check_writable

    check_outputs(inputs, outputs, writable=False)
    for label, path in outputs:
        if path and os.fspath(path) != STDOUT:
            check_writable(path, label, create_dirs=create_dirs)
