"""``anisonav plan``: least-cost paths from a start to one or more goals."""
from __future__ import annotations

import click
import numpy as np

from ..errors import NegativeLoopError
# The steps of a query live in the library (anisonav.io.planning), shared with anisonav.batch;
# check and compile import them from here.
from ..io.planning import (  # noqa: F401
    check_passable, compile_raster, geojson_text, loop_message, loop_png, overlay_png,
    overlay_tif, resolve_points, write_all as _write_all,
)
from . import options as opt


# -- shared by the commands ------------------------------------------------------------------


def load_inputs(raster_path, legend_path, need_raster=True):
    """The legend, then the raster (each error names its file)."""
    from ..io import planning

    legend, raster = planning.load_inputs(raster_path, legend_path)
    if raster is not None:
        opt.info(f"{raster.path}: {raster.describe()}")
    return legend, raster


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
@opt.arrows_opt
@opt.hillshade_opt
@opt.overlay_tif_opt
@opt.projected_opt
@opt.precision_opt
@opt.indent_opt
@opt.cost_raster_opt
@opt.direction_raster_opt
@opt.plot_opt
@opt.timings_opt
@opt.dem_opt
@opt.aux_raster_opt
def plan(raster, legend_path, start, goals, pixel, lonlat, neighbourhood, edge_cost, gains,
         output, png, png_size, arrows, hillshade, overlay_tif_path, projected, precision, indent,
         cost_raster, direction_raster, plot, timings, dem, aux_rasters):
    """Plan least-cost paths over RASTER from --start to each --goal.

    Writes a GeoJSON FeatureCollection (RFC 7946, one LineString per goal, WGS84 lon/lat unless
    --projected) to stdout or -o.

    \b
    Example:
      anisonav plan hill.tif --legend hill.yaml --pixel --start 10,70 --goal 70,10 \\
          -o path.geojson --png path.png
    """
    from ..search.api import Planner

    mode = opt.coord_mode(pixel, lonlat)
    neighbourhood = int(neighbourhood)
    written = [p for p in (output if output != "-" else None, png, cost_raster, direction_raster,
                           plot, overlay_tif_path) if p]
    if len(set(map(_norm, written))) != len(written):
        raise click.UsageError("two outputs name the same file")

    opt.progress("reading the legend and the raster")
    legend, labels = load_inputs(raster, legend_path)
    start_pt, goal_pts = resolve_points(labels, start, goals, mode)
    field = compile_raster(labels, legend, dem=dem, rasters=aux_rasters)
    for point in (start_pt, *goal_pts):
        check_passable(field, point)

    opt.progress(f"preparing the {neighbourhood}-neighbour graph")
    planner = Planner(field, neighbourhood=neighbourhood, edge_cost=edge_cost, gains=gains)
    opt.info(f"method: {planner.method} (potential margin {planner.margin:.6g} per metre)")
    opt.progress(f"searching {field.shape[1]}×{field.shape[0]} cells ({planner.method})")
    try:
        result = planner.plan(start_pt.cell, [g.cell for g in goal_pts])
    except NegativeLoopError as err:
        style = dict(field=field, arrows=arrows, hillshade=hillshade)
        pictures = []
        if png:
            pictures.append(("bytes", png, loop_png(labels, legend, err, start_pt, goal_pts,
                                                    png_size, **style)))
        if overlay_tif_path:
            pictures.append(("bytes", overlay_tif_path, overlay_tif(
                labels, legend, (), start_pt, goal_pts, png_size, loop=err, **style)))
        _write_all(pictures, labels)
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
        opt.progress("rendering the overlay")
        outputs.append(("bytes", png, overlay_png(labels, legend, result, start_pt, goal_pts,
                                                  png_size, field=field, arrows=arrows,
                                                  hillshade=hillshade)))
    if overlay_tif_path:
        outputs.append(("bytes", overlay_tif_path, overlay_tif(
            labels, legend, result.paths, start_pt, goal_pts, png_size, field=field,
            arrows=arrows, hillshade=hillshade)))
    text = geojson_text(result, labels, start_pt, goal_pts, neighbourhood=neighbourhood,
                        edge_cost=edge_cost, gains=gains, projected=projected,
                        precision=precision, indent=indent, timings=timings)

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


def _report_loop(raster, err) -> None:
    """With -v, the loop as a GeoJSON Feature on stderr (for a GIS to show where it is)."""
    if opt.verbosity() <= 0 or not err.cells:
        return
    from ..io.geojson import dumps, loop_feature

    feature = loop_feature(raster, err.cells, err.cost, err.units, xy=err.xy)
    click.echo(dumps(feature), err=True)
