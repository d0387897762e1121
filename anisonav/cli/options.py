"""Option definitions shared by the commands (the ``rio`` way: one definition, many commands)."""
from __future__ import annotations

import logging
import os
import sys

import click

from ..model.stencils import NEIGHBOURHOODS

log = logging.getLogger("anisonav")


def _exists_dir_of(ctx, param, value):
    """Fail fast (exit 2, before any work) when an output's directory does not exist."""
    if value is None or value == "-":
        return value
    directory = os.path.dirname(os.path.abspath(value))
    if not os.path.isdir(directory):
        raise click.BadParameter(f"{value!r}: directory {directory} does not exist",
                                 ctx=ctx, param=param)
    if os.path.isdir(value):
        raise click.BadParameter(f"{value!r} is a directory", ctx=ctx, param=param)
    return value


raster_arg = click.argument(
    "raster", metavar="RASTER", type=click.Path(dir_okay=False, allow_dash=False)
)
optional_raster_arg = click.argument(
    "raster", metavar="[RASTER]", required=False, type=click.Path(dir_okay=False)
)

legend_opt = click.option(
    "--legend", "-l", "legend_path", required=True, metavar="LEGEND.yaml",
    type=click.Path(dir_okay=False),
    help="The legend: ground units of the raster's label values (YAML).",
)

start_opt = click.option(
    "--start", "-s", metavar="X,Y", help="Start point (map coordinates unless --pixel/--lonlat)."
)
goal_opt = click.option(
    "--goal", "-g", "goals", metavar="X,Y", multiple=True,
    help="Goal point; repeat for several goals (one search, one Feature each).",
)
pixel_opt = click.option(
    "--pixel", is_flag=True, help="Points are COL,ROW: 0-based cell indices."
)
lonlat_opt = click.option(
    "--lonlat", is_flag=True, help="Points are WGS84 LON,LAT in degrees."
)
neighbourhood_opt = click.option(
    "--neighbourhood", "--neighborhood", "-n", "neighbourhood", default="32", show_default=True,
    type=click.Choice([str(n) for n in NEIGHBOURHOODS]),
    help="Moves per cell: 4, 8, 16, 32 (the paper's) or 48.",
)
edge_cost_opt = click.option(
    "--edge-cost", default="segment", show_default=True,
    type=click.Choice(["segment", "origin"]),
    help="Arc cost: line integral along the segment, or the paper's tensor-at-origin rule.",
)
gains_opt = click.option(
    "--gains", default="exact", show_default=True, type=click.Choice(["exact", "clamp"]),
    help="Negative arc costs: 'exact' keeps them (and refuses maps with negative loops); "
         "'clamp' sets them to zero.",
)
output_opt = click.option(
    "--output", "-o", metavar="PATH", callback=_exists_dir_of,
    help="Write the GeoJSON here (atomically) instead of stdout; '-' is stdout.",
)
png_opt = click.option(
    "--png", metavar="OVERLAY.png", callback=_exists_dir_of,
    help="Write the overlay: terrain in legend colours, path(s), start and goal(s).",
)
png_size_opt = click.option(
    "--png-size", default=1600, show_default=True, type=click.IntRange(64, 20000),
    metavar="PIXELS", help="Longest side of the overlay's map: larger rasters are shrunk, "
                           "smaller ones enlarged (nearest cell).",
)
arrows_opt = click.option(
    "--arrows", is_flag=True,
    help="Overlays: draw each unit's cheapest direction of travel as arrows (anisotropy).",
)
hillshade_opt = click.option(
    "--hillshade/--no-hillshade", default=None,
    help="Overlays: shade the DEM's relief under the unit colours [default: on with a DEM].",
)
overlay_tif_opt = click.option(
    "--overlay-tif", "overlay_tif_path", metavar="OUT.tif", callback=_exists_dir_of,
    help="Write the overlay (no text) as an RGBA GeoTIFF on the raster's grid and CRS.",
)
projected_opt = click.option(
    "--projected", is_flag=True,
    help="GeoJSON positions in the raster's CRS instead of WGS84 lon/lat.",
)
precision_opt = click.option(
    "--precision", default=-1, show_default=True, type=click.IntRange(min=-1), metavar="N",
    help="Decimal places of GeoJSON coordinates; -1: full precision.",
)
cost_raster_opt = click.option(
    "--cost-raster", metavar="COST.tif", callback=_exists_dir_of,
    help="Write the accumulated cost from the start to every cell (GeoTIFF, float64, NaN "
         "where unreachable).",
)
direction_raster_opt = click.option(
    "--direction-raster", metavar="DIR.tif", callback=_exists_dir_of,
    help="Write the back-direction of every cell (GeoTIFF: back_azimuth, back_dcol, back_drow).",
)
plot_opt = click.option(
    "--plot", metavar="PLOT.png", callback=_exists_dir_of,
    help="Write a matplotlib figure of the cost-to-go field with contours and the path(s).",
)
timings_opt = click.option(
    "--timings", is_flag=True,
    help="Add the search's running time ('elapsed', seconds) to the GeoJSON properties and "
         "report it on stderr; GeoJSON then differs between runs.",
)
indent_opt = click.option(
    "--indent", default=None, type=click.IntRange(min=0), metavar="N",
    help="Indent the GeoJSON by N spaces (default: compact, one line).",
)


def _name_equals_path(ctx, param, values):
    """``--raster NAME=PATH`` (repeatable) → ``{name: path}``; a name given twice is refused."""
    rasters = {}
    for value in values or ():
        name, sep, path = value.partition("=")
        name, path = name.strip(), path.strip()
        if not sep or not name or not path:
            raise click.BadParameter(f"{value!r}: expected NAME=PATH (a raster named under the "
                                     "legend's 'rasters:')", ctx=ctx, param=param)
        if name in rasters:
            raise click.BadParameter(f"raster {name!r} is given twice", ctx=ctx, param=param)
        rasters[name] = path
    return rasters


dem_opt = click.option(
    "--dem", metavar="DEM.tif", type=click.Path(dir_okay=False),
    help="The DEM (metres, the raster's grid) instead of the legend's 'terrain: dem'.",
)
aux_raster_opt = click.option(
    "--raster", "aux_rasters", metavar="NAME=PATH", multiple=True, callback=_name_equals_path,
    help="An auxiliary raster of the legend's 'rasters:' read from PATH instead; repeatable.",
)


def coord_mode(pixel: bool, lonlat: bool) -> str:
    """'map', 'pixel' or 'lonlat' from the two flags (which exclude each other)."""
    if pixel and lonlat:
        raise click.UsageError("--pixel and --lonlat exclude each other")
    return "pixel" if pixel else "lonlat" if lonlat else "map"


def verbosity(ctx: click.Context | None = None) -> int:
    """The -v/-q level: 0 normal, > 0 verbose, < 0 quiet (also under ``rio``)."""
    ctx = ctx or click.get_current_context(silent=True)
    while ctx is not None:
        obj = ctx.obj if isinstance(ctx.obj, dict) else None
        if obj is not None and "verbosity" in obj:
            return int(obj["verbosity"])
        ctx = ctx.parent
    return 0


def progress(message: str) -> None:
    """A progress note on stderr: only on a terminal (and not with -q), or always with -v."""
    level = verbosity()
    if level > 0 or (level == 0 and _stderr_is_tty()):
        click.echo(f"anisonav: {message}", err=True)


def info(message: str) -> None:
    """A note on stderr with -v only."""
    if verbosity() > 0:
        click.echo(f"anisonav: {message}", err=True)


def _stderr_is_tty() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False
