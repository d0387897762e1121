"""``anisonav plan``: least-cost paths from a start to one or more goals."""
from __future__ import annotations

import time

import click

from ..app.outputs import direction_bands  # noqa: F401 - the encoding plan writes
from . import options as opt
from .options import notify


@click.command("plan", short_help="Least-cost path(s): GeoJSON, PNG overlay, cost rasters.")
@opt.raster_arg
@opt.legend_opt
@opt.starts_opt
@opt.starts_file_opt
@click.option("--goal", "-g", "goals", required=True, multiple=True, metavar="X,Y",
              help="Goal point; repeat for several goals (one search, one Feature each).")
@opt.pixel_opt
@opt.lonlat_opt
@opt.plan_search_options
@opt.output_opt
@opt.png_opt
@opt.output_options("png_size", "arrows", "hillshade")
@opt.overlay_tif_opt
@opt.output_options("projected", "precision", "indent")
@opt.cost_raster_opt
@opt.direction_raster_opt
@opt.allocation_raster_opt
@opt.plot_opt
@opt.output_options("timings")
@opt.dem_opt
@opt.aux_raster_opt
def plan(raster, legend_path, start, starts_file, goals, pixel, lonlat, output, png, overlay_tif,
         cost_raster, direction_raster, allocation_raster, plot, dem, aux_rasters, **options):
    """Plan least-cost paths over RASTER from --start to each --goal.

    With several starts (--start repeated, --starts FILE) one search gives the least cost from
    any of them; each goal's path comes from its nearest start (its GeoJSON properties say
    which: start_index), and --allocation-raster writes which start each cell is nearest to.

    Writes a GeoJSON FeatureCollection (one LineString per goal: RFC 7946 in WGS84 lon/lat, or
    with --projected in the raster's CRS, named in a 'crs' member as GDAL reads it) to stdout or
    -o, and one summary line on stderr (not with -q). Outputs that are the same file as an
    input are refused; devices and FIFOs are written through.

    \b
    Example:
      anisonav plan hill.tif --legend hill.yaml --pixel --start 10,70 --goal 70,10 \\
          -o path.geojson --png path.png
    """
    from .. import app
    from ..query import OutputOptions, Points, Query, SearchOptions, TerrainInputs

    if not start and starts_file is None:
        raise click.UsageError("give a start: --start X,Y (repeatable) or --starts FILE")
    query = Query(
        raster, legend_path,
        points=Points(start, goals, coords=opt.coord_mode(pixel, lonlat),
                      starts_file=starts_file),
        search=SearchOptions.from_mapping(options),
        terrain=TerrainInputs(dem, aux_rasters),
        output=OutputOptions.from_mapping(
            options, geojson=output if output != "-" else None, png=png, overlay_tif=overlay_tif,
            cost_raster=cost_raster, direction_raster=direction_raster,
            allocation_raster=allocation_raster, plot=plot))

    started = time.perf_counter()
    outcome = app.plan(query, notify)
    if outcome.loop is not None:
        app.write(app.outputs(outcome), outcome.raster)  # the overlay shows where the loop is
        _report_loop(outcome)
        raise outcome.error
    result = outcome.result
    for note in result.notes:
        opt.info(note)
    if query.output.timings:
        click.echo(f"anisonav: search time ({result.method}): {result.elapsed:.6f} s", err=True)
    app.write(app.outputs(outcome, notify, direction_bands=direction_bands), outcome.raster)
    if not query.output.geojson:
        click.echo(app.geojson_text(outcome), nl=False)
    if opt.verbosity() >= 0:
        click.echo(f"anisonav: {app.summary(outcome, time.perf_counter() - started)}", err=True)


def _report_loop(outcome) -> None:
    """With -v, the loop as a GeoJSON Feature on stderr (for a GIS to show where it is)."""
    loop = outcome.loop
    if opt.verbosity() <= 0 or not len(loop.cells):
        return
    from ..io.geojson import dumps, loop_feature

    feature = loop_feature(outcome.raster, loop.cells, loop.cost, loop.units, xy=loop.xy)
    click.echo(dumps(feature), err=True)
