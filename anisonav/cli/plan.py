"""``anisonav plan``: least-cost paths from a start to one or more goals."""
from __future__ import annotations

import time

import click

from ..app.outputs import direction_bands  # noqa: F401 - the encoding plan writes
from . import options as opt
from .options import notify


@click.command("plan", short_help="Least-cost path(s): GeoJSON, PNG overlay, cost rasters.")
@opt.raster_arg
@opt.optional_legend_opt
@opt.terrain_options("cost_surface", "friction_per_cell")
@opt.starts_opt
@opt.starts_file_opt
@opt.start_raster_opt
@click.option("--goal", "-g", "goals", multiple=True, metavar="X,Y|FILE",
              help="Goal point, or a vector/CSV file of goal points; repeat for several goals "
                   "(one search, one Feature each). Optional with --cost-raster, "
                   "--direction-raster, --allocation-raster or --plot.")
@opt.pixel_opt
@opt.lonlat_opt
@opt.points_options("snap")
@opt.plan_search_options
@opt.output_opt
@opt.png_opt
@opt.output_options("png_size", "arrows", "hillshade")
@opt.overlay_tif_opt
@opt.output_options("projected", "precision", "indent")
@opt.cost_raster_opt
@opt.charge_raster_opt
@opt.direction_raster_opt
@opt.output_options("direction_format", "allocation_values")
@opt.allocation_raster_opt
@opt.plot_opt
@opt.profile_opt
@opt.output_options("z", "timings")
@opt.dem_opt
@opt.aux_raster_opt
def plan(raster, legend_path, start, starts_file, start_raster, goals, pixel, lonlat, output, png,
         overlay_tif, cost_raster, charge_raster, direction_raster, allocation_raster, plot,
         profile, dem, aux_rasters, **options):
    """Plan least-cost paths over RASTER from --start to each --goal.

    With several starts (--start repeated, --starts FILE, --start-raster) one search gives the
    least cost from any of them; each goal's path comes from its nearest start (its GeoJSON properties say
    which: start_index), and --allocation-raster writes which start each cell is nearest to.

    Writes a GeoJSON FeatureCollection (one LineString per goal: RFC 7946 in WGS84 lon/lat, or
    with --projected in the raster's CRS, named in a 'crs' member as GDAL reads it) to stdout or
    -o (a .gpkg, .fgb or .shp file instead, in the raster's CRS), and one summary line on
    stderr (not with -q). Outputs that are the same file as an input are refused; devices and
    FIFOs are written through. With --cost-surface, RASTER holds costs per metre and no
    legend is given.

    \b
    Example:
      anisonav plan hill.tif --legend hill.yaml --pixel --start 10,70 --goal 70,10 \\
          -o path.geojson --png path.png
    """
    from .. import app
    from ..query import OutputOptions, Points, Query, SearchOptions, TerrainInputs

    _check_plan_inputs(legend_path, options, goals, cost_raster, direction_raster, plot,
                       allocation_raster, charge_raster)
    if not start and starts_file is None and start_raster is None:
        raise click.UsageError("give a start: --start X,Y (repeatable), --starts FILE or "
                               "--start-raster FILE")
    query = Query(
        raster, legend_path,
        points=Points(start, goals, coords=opt.coord_mode(pixel, lonlat),
                      starts_file=starts_file, start_raster=start_raster,
                      snap=options.get("snap")),
        search=SearchOptions.from_mapping(options),
        terrain=TerrainInputs(dem, aux_rasters, cost_surface=bool(options.get("cost_surface")),
                              friction_per_cell=bool(options.get("friction_per_cell"))),
        output=OutputOptions.from_mapping(
            options, geojson=output if output != "-" else None, png=png, overlay_tif=overlay_tif,
            cost_raster=cost_raster, direction_raster=direction_raster,
            allocation_raster=allocation_raster, plot=plot, profile=profile,
            charge_raster=charge_raster))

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
    items = app.outputs(outcome, notify, direction_bands=direction_bands)
    app.write(items, outcome.raster)
    if not query.output.geojson and query.points.goals:
        from ..io.atomic import write_stdout

        write_stdout(app.geojson_text(outcome), written=[item.path for item in items])
    if opt.verbosity() >= 0:
        click.echo(f"anisonav: {app.summary(outcome, time.perf_counter() - started)}", err=True)


def _check_plan_inputs(legend_path, options, goals, cost_raster, direction_raster, plot,
                       allocation_raster=None, charge_raster=None):
    """A legend unless --cost-surface (and not with it); goals unless a field is written;
    --charge-raster only with --battery."""
    surface = bool(options.get("cost_surface"))
    opt.check_legend_or_surface(legend_path, surface)
    if charge_raster and options.get("battery") is None:
        raise click.UsageError("--charge-raster holds a battery's charge: give --battery too")
    if not goals and not (cost_raster or direction_raster or plot or allocation_raster
                          or charge_raster):
        raise click.UsageError("Missing option '--goal' / '-g' (it may be left out when "
                               "--cost-raster, --direction-raster, --allocation-raster, "
                               "--charge-raster or --plot is given).")


def _report_loop(outcome) -> None:
    """With -v, the loop as a GeoJSON Feature on stderr (for a GIS to show where it is)."""
    loop = outcome.loop
    if opt.verbosity() <= 0 or not len(loop.cells):
        return
    from ..io.geojson import dumps, loop_feature

    feature = loop_feature(outcome.raster, loop.cells, loop.cost, loop.units, xy=loop.xy)
    click.echo(dumps(feature), err=True)
