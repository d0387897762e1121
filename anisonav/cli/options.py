"""Option definitions shared by the commands (the ``rio`` way: one definition, many commands)."""
from __future__ import annotations

import logging
import os
import sys

import click

log = logging.getLogger("anisonav")


def _exists_dir_of(ctx, param, value):
    """Fail fast (exit 2, before any work) when an output's directory does not exist; ``-``
    is standard output."""
    if value is None or value == "-":
        return value
    return _existing_dir(ctx, param, value)


def _file_output(ctx, param, value):
    """An output that is a file only: ``-`` refused (standard output carries the GeoJSON), and
    its directory must exist."""
    if value == "-":
        raise click.BadParameter("'-' (standard output) is for the GeoJSON (-o -) only; give "
                                 "a file name", ctx=ctx, param=param)
    return None if value is None else _existing_dir(ctx, param, value)


def _plot_output(ctx, param, value):
    """``--plot``: a file whose suffix says the format (``.png``, ``.pdf``, ``.svg``)."""
    value = _file_output(ctx, param, value)
    if value is not None:
        from ..errors import InputError
        from ..render import plot_format

        try:
            plot_format(value)
        except InputError as err:
            raise click.BadParameter(str(err).split(": ", 1)[1], ctx=ctx, param=param) from None
    return value


def _existing_dir(ctx, param, value):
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

optional_legend_opt = click.option(
    "--legend", "-l", "legend_path", metavar="LEGEND.yaml", type=click.Path(dir_okay=False),
    help="The legend: ground units of the raster's label values (YAML); not with "
         "--cost-surface.",
)


starts_opt = click.option(
    "--start", "-s", "start", metavar="X,Y|FILE", multiple=True,
    help="Start point (map coordinates unless --pixel/--lonlat), or a vector/CSV file of start "
         "points; repeat for several starts: the least cost from any of them (one search), "
         "each goal's path from its nearest.")
starts_file_opt = click.option(
    "--starts", "starts_file", metavar="FILE", type=click.Path(dir_okay=False),
    help="Start points from a file, after any --start: GeoJSON (WGS84 lon/lat unless it has a "
         "'crs' member), another vector file (GeoPackage, shapefile, …) or CSV (x,y columns "
         "read like --start; lon,lat columns as WGS84), read like --start FILE.")
start_raster_opt = click.option(
    "--start-raster", "start_raster", metavar="STARTS.tif", type=click.Path(dir_okay=False),
    help="Every cell of this raster (on RASTER's grid) that holds a value is a start, as "
         "r.cost start_raster=: nodata cells are not (0 is); after any --start/--starts.")
allocation_raster_opt = click.option(
    "--allocation-raster", metavar="NEAREST.tif", callback=_file_output,
    help="Write the index (0 = the first start) of the start each cell is nearest to, by "
         "cost (GeoTIFF, int32, -1 where unreached): r.cost's nearest=.")
goal_opt = click.option(
    "--goal", "-g", "goals", metavar="X,Y|FILE", multiple=True,
    help="Goal point, or a vector/CSV file of goal points; repeat for several goals.",
)
pixel_opt = click.option(
    "--pixel", is_flag=True, help="Points are COL,ROW: 0-based cell indices."
)
lonlat_opt = click.option(
    "--lonlat", is_flag=True, help="Points are WGS84 LON,LAT in degrees."
)


def _click_option(name, spec, default):
    """The click option of one declared option (:mod:`anisonav.query`)."""
    kwargs = dict(default=default, help=spec.help, metavar=spec.metavar)
    if spec.kind == "bool":
        kwargs.update(is_flag=True)
        kwargs.pop("metavar")
        if "/" in spec.flags[0]:  # --x/--no-x with no default: None unless given
            kwargs.update(default=None)
    elif spec.kind == "choice":
        kwargs.update(type=click.Choice([str(c) for c in spec.choices]), show_default=True)
        kwargs.pop("metavar")
        kwargs["default"] = str(default)
    elif spec.kind in ("size", "snap", "charge"):  # "1.5G", "50m", "80%": checked later
        kwargs.update(type=str)
    else:
        ranges = {"int": click.IntRange, "float": click.FloatRange}
        unbounded = spec.low is None and spec.high is None  # click would say "[x<=None]"
        kwargs.update(type={"int": int, "float": float}[spec.kind] if unbounded
                      else ranges[spec.kind](spec.low, spec.high))
        if default is not None:
            kwargs.update(show_default=True)
    return click.option(*spec.flags, name, **kwargs)


def options_of(cls, *names, columns_only=False):
    """A decorator adding the command-line options of a value class of :mod:`anisonav.query`
    (those named, or all; ``columns_only``: those batch job files have too).  The command
    receives them under their field names; ``cls.from_mapping(kwargs)`` builds the object."""
    from ..query import options

    declared = [(name, spec, default) for name, (spec, default) in options(cls).items()
                if spec.flags and (not names or name in names)
                and (spec.column or not columns_only)]

    def decorate(command):
        for name, spec, default in reversed(declared):
            command = _click_option(name, spec, default)(command)
        return command

    return decorate


def search_options(command):
    """``-n/--neighbourhood``, ``--edge-cost``, ``--gains``, ``--heuristic``: the options of
    :class:`~anisonav.query.SearchOptions` that job files have too."""
    from ..query import SearchOptions

    return options_of(SearchOptions, columns_only=True)(command)


def plan_search_options(command):
    """Every option of :class:`~anisonav.query.SearchOptions` (``anisonav plan``: with
    ``--max-memory``)."""
    from ..query import SearchOptions

    return options_of(SearchOptions)(command)


def points_options(*names):
    """Options of :class:`~anisonav.query.Points` (those named, or all): ``--snap``."""
    from ..query import Points

    return options_of(Points, *names)


def terrain_options(*names):
    """Options of :class:`~anisonav.query.TerrainInputs` (those named, or all)."""
    from ..query import TerrainInputs

    return options_of(TerrainInputs, *names)


def output_options(*names, columns_only=False):
    """Options of :class:`~anisonav.query.OutputOptions` (those named, or all)."""
    from ..query import OutputOptions

    return options_of(OutputOptions, *names, columns_only=columns_only)


output_opt = click.option(
    "--output", "-o", metavar="PATH", callback=_exists_dir_of,
    help="Write the GeoJSON here (atomically) instead of stdout; '-' is stdout.",
)
png_opt = click.option(
    "--png", metavar="OVERLAY.png", callback=_file_output,
    help="Write the overlay: terrain in legend colours, path(s), start and goal(s).",
)
overlay_tif_opt = click.option(
    "--overlay-tif", "overlay_tif", metavar="OUT.tif", callback=_exists_dir_of,
    help="Write the overlay (no text) as an RGBA GeoTIFF on the raster's grid and CRS.",
)
cost_raster_opt = click.option(
    "--cost-raster", metavar="COST.tif", callback=_file_output,
    help="Write the accumulated cost from the start to every cell (GeoTIFF, float64, NaN "
         "where unreachable).",
)
charge_raster_opt = click.option(
    "--charge-raster", metavar="CHARGE.tif", callback=_file_output,
    help="With --battery: write the most charge one can arrive with at every cell (GeoTIFF, "
         "float64, NaN where unreachable).",
)
direction_raster_opt = click.option(
    "--direction-raster", metavar="DIR.tif", callback=_file_output,
    help="Write the back-direction of every cell (GeoTIFF: back_azimuth, back_dcol, back_drow).",
)
profile_opt = click.option(
    "--profile", metavar="PROFILE.png", callback=_exists_dir_of,
    help="Write the elevation profile of the path(s): height and accumulated cost against "
         "distance (a legend with a DEM), drawn by anisonav itself (the same pixels everywhere).",
)

plot_opt = click.option(
    "--plot", metavar="PLOT.png|pdf|svg", callback=_plot_output,
    help="Write a figure of the cost-to-go field with contours and the path(s); the suffix "
         "chooses PNG, PDF or SVG.",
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


def check_legend_or_surface(legend_path, surface: bool) -> None:
    """A legend, unless ``--cost-surface`` (which takes none): a usage error (exit 2)."""
    if legend_path is None and not surface:
        raise click.UsageError("Missing option '--legend' / '-l' (or --cost-surface: the "
                               "raster holds costs per metre).")
    if legend_path is not None and surface:
        raise click.UsageError("--cost-surface reads the costs from the raster itself: give no "
                               "--legend.")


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


def notify(level: str, message: str) -> None:
    """What the application layer reports: ``'progress'`` notes and ``'info'`` details."""
    (progress if level == "progress" else info)(message)


def _stderr_is_tty() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False
