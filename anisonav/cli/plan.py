"""``anisonav plan``: least-cost paths from a start to one or more goals."""
from __future__ import annotations

import math

import click
import numpy as np

from ..errors import InputError, NegativeLoopError
from . import options as opt


# -- shared by the commands ------------------------------------------------------------------

def load_inputs(raster_path, legend_path, need_raster=True):
    """The legend, then the raster (each error names its file)."""
    from ..io.raster import read_labels
    from ..model.legend import load_legend

    legend = load_legend(legend_path)
    raster = read_labels(raster_path) if raster_path is not None else None
    if raster is not None:
        opt.info(f"{raster.path}: {raster.describe()}")
    return legend, raster


def compile_raster(raster, legend):
    from ..field import compile_field

    if raster.nodata is not None and raster.nodata_mask.all():
        raise InputError(f"{raster.path}: every cell is nodata ({raster.nodata}); nothing to plan on")
    return compile_field(raster.labels, legend, transform=raster.transform, crs=raster.crs,
                         nodata=raster.nodata, source=raster.path)


def resolve_points(raster, start, goals, mode):
    from ..io.coords import resolve_point

    start_pt = resolve_point(raster, start, mode, "--start") if start is not None else None
    goal_pts = [resolve_point(raster, g, mode, "--goal") for g in goals]
    return start_pt, goal_pts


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


def loop_message(raster, err: NegativeLoopError) -> str:
    """Where a negative loop is: cost, units, cells, map (and lon/lat) coordinates, the way out."""
    cells = [tuple(int(v) for v in c) for c in err.cells]
    parts = [f"the map holds a closed loop of negative cost {err.cost:.6g}"]
    if err.units:
        parts.append(f"through {', '.join(err.units)}")
    if cells:
        rows = [r for r, _ in cells]
        cols = [c for _, c in cells]
        shown = " → ".join(f"{c},{r}" for r, c in cells[:6]) + (" → …" if len(cells) > 6 else "")
        parts.append(f"over {len(cells)} cells (COL,ROW {shown}; cols {min(cols)}–{max(cols)}, "
                     f"rows {min(rows)}–{max(rows)})")
        if err.xy:
            x, y = err.xy[0]
            where = f"at x={x:.10g} y={y:.10g}"
            if raster is not None and raster.crs is not None:
                from ..io.coords import map_to_lonlat

                lon, lat = map_to_lonlat(raster.crs, [x], [y])
                where += f" (lon {lon[0]:.6f}, lat {lat[0]:.6f})"
            parts.append(f"starting {where}")
    return (" ".join(parts) + ": gains there are unbounded, so no least-cost path exists; "
            "use --gains clamp to plan with negative arc costs set to zero")


def direction_bands(field, ctg):
    """Back-direction bands: azimuth (° clockwise from grid north) and the pixel step back."""
    d = np.asarray(ctg.direction)
    valid = d >= 0
    offsets = np.asarray(ctg.offsets, dtype=float)
    k = np.where(valid, d, 0).astype(np.int64)
    back_dcol = np.where(valid, -offsets[k, 0], np.nan) + 0.0  # no -0.0
    back_drow = np.where(valid, -offsets[k, 1], np.nan) + 0.0
    jac = np.asarray(field.jacobians)[np.asarray(field.row_class)]  # (rows, 2, 2)
    east = jac[:, None, 0, 0] * back_dcol + jac[:, None, 0, 1] * back_drow
    north = jac[:, None, 1, 0] * back_dcol + jac[:, None, 1, 1] * back_drow
    azimuth = np.where(valid, np.degrees(np.arctan2(east, north)) % 360.0, np.nan)
    return [azimuth, back_dcol, back_drow], ["back_azimuth", "back_dcol", "back_drow"]


# -- the command ------------------------------------------------------------------------------

@click.command("plan", short_help="Least-cost path(s): GeoJSON, PNG overlay, cost rasters.")
@opt.raster_arg
@opt.legend_opt
@click.option("--start", "-s", required=True, metavar="X,Y",
              help="Start point (map coordinates unless --pixel/--lonlat).")
@click.option("--goal", "-g", "goals", required=True, multiple=True, metavar="X,Y",
              help="Goal point; repeat for several goals (one search, one Feature each).")
@opt.pixel_opt
@opt.lonlat_opt
@opt.neighbourhood_opt
@opt.edge_cost_opt
@opt.gains_opt
@opt.output_opt
@opt.png_opt
@opt.png_size_opt
@opt.projected_opt
@opt.precision_opt
@opt.indent_opt
@opt.cost_raster_opt
@opt.direction_raster_opt
@opt.plot_opt
@opt.timings_opt
def plan(raster, legend_path, start, goals, pixel, lonlat, neighbourhood, edge_cost, gains,
         output, png, png_size, projected, precision, indent, cost_raster, direction_raster, plot,
         timings):
    """Plan least-cost paths over RASTER from --start to each --goal.

    Writes a GeoJSON FeatureCollection (RFC 7946, one LineString per goal, WGS84 lon/lat unless
    --projected) to stdout or -o.

    \b
    Example:
      anisonav plan hill.tif --legend hill.yaml --pixel --start 10,70 --goal 70,10 \\
          -o path.geojson --png path.png
    """
    from ..io.geojson import dumps, paths_collection
    from ..search.api import Planner

    mode = opt.coord_mode(pixel, lonlat)
    neighbourhood = int(neighbourhood)
    written = [p for p in (output if output != "-" else None, png, cost_raster, direction_raster,
                           plot) if p]
    if len(set(map(_norm, written))) != len(written):
        raise click.UsageError("two outputs name the same file")

    opt.progress("reading the legend and the raster")
    legend, labels = load_inputs(raster, legend_path)
    start_pt, goal_pts = resolve_points(labels, start, goals, mode)
    field = compile_raster(labels, legend)
    for point in (start_pt, *goal_pts):
        check_passable(field, point)

    opt.progress(f"preparing the {neighbourhood}-neighbour graph")
    planner = Planner(field, neighbourhood=neighbourhood, edge_cost=edge_cost, gains=gains)
    opt.info(f"method: {planner.method} (potential margin {planner.margin:.6g} per metre)")
    opt.progress(f"searching {field.shape[1]}×{field.shape[0]} cells ({planner.method})")
    try:
        result = planner.plan(start_pt.cell, [g.cell for g in goal_pts])
    except NegativeLoopError as err:
        if png:
            from ..render import render_overlay, write_png

            write_png(png, render_overlay(
                labels.labels, legend, (), [start_pt.cell], [g.cell for g in goal_pts],
                loop=_loop_of(err), nodata=labels.nodata,
                max_size=png_size, title="negative-cost loop: no least-cost path"))
        _report_loop(labels, err)
        raise NegativeLoopError(loop_message(labels, err), cells=err.cells, xy=err.xy,
                                units=err.units, cost=err.cost) from None
    for note in getattr(result, "notes", ()):
        opt.info(note)
    if timings:
        click.echo(f"anisonav: search {result.method}: {result.elapsed:.6f} s", err=True)

    # Everything is computed before anything is written: a failure leaves no partial output.
    outputs = []
    if cost_raster or direction_raster or plot:
        opt.progress("computing the cost-to-go field")
        ctg = planner.cost_to_go(start_pt.cell)
        if cost_raster:
            cost = np.where(np.isfinite(ctg.cost), ctg.cost, np.nan)
            outputs.append(("geotiff", cost_raster, ([cost], ["cost"], "float64")))
        if direction_raster:
            bands, names = direction_bands(field, ctg)
            outputs.append(("geotiff", direction_raster, (bands, names, "float32")))
        if plot:
            from ..render import render_cost_plot

            outputs.append(("bytes", plot, render_cost_plot(
                ctg.cost, result.paths, [start_pt.cell], [g.cell for g in goal_pts],
                transform=labels.transform, units_label="cost from the start")))
    if png:
        from ..render import render_overlay

        opt.progress("rendering the overlay")
        outputs.append(("bytes", png, render_overlay(
            labels.labels, legend, result.paths, [start_pt.cell], [g.cell for g in goal_pts],
            nodata=labels.nodata, max_size=png_size)))
    collection = paths_collection(
        result, labels, start_pt, goal_pts, neighbourhood=neighbourhood, edge_cost=edge_cost,
        gains=gains, projected=projected, precision=precision, timings=timings)
    text = dumps(collection, indent=indent) + "\n"

    if output and output != "-":
        outputs.append(("bytes", output, text.encode("utf-8")))
    _write_all(outputs, labels)
    if not output or output == "-":
        click.echo(text, nl=False)
    for i, path in enumerate(result.paths):
        opt.info(f"goal {i}: cost {path.cost:.6g}, length {path.length:.6g}")


def _norm(path):
    import os

    return os.path.normcase(os.path.abspath(path))


def _write_all(outputs, like):
    """All outputs or none: each goes to a temporary name; all are renamed once all are written."""
    import contextlib

    from ..io.atomic import atomic_output
    from ..io.raster import write_geotiff

    with contextlib.ExitStack() as stack:
        for kind, path, payload in outputs:
            tmp = stack.enter_context(atomic_output(path))
            if kind == "geotiff":
                arrays, names, dtype = payload
                write_geotiff(tmp, arrays, names, like=like, dtype=dtype, nodata=math.nan,
                              atomic=False)
            else:
                tmp.write_bytes(payload)


def _loop_of(err):
    from ..search.results import NegativeLoop

    cells = np.asarray(err.cells, dtype=np.int64).reshape(-1, 2)
    xy = np.asarray(err.xy, dtype=float).reshape(-1, 2)
    return NegativeLoop(cells=cells, xy=xy, units=list(err.units), cost=float(err.cost))


def _report_loop(raster, err) -> None:
    """With -v, the loop as a GeoJSON Feature on stderr (for a GIS to show where it is)."""
    if opt.verbosity() <= 0 or not err.cells:
        return
    from ..io.geojson import dumps, loop_feature

    feature = loop_feature(raster, err.cells, err.cost, err.units, xy=err.xy)
    click.echo(dumps(feature), err=True)
