"""``anisonav batch``: many queries over many maps (a thin layer over :func:`anisonav.batch`)."""
from __future__ import annotations

import signal
import threading

import click

from ..query import REPORT_FORMATS, SHARE_MODES
from . import options as opt


class _Terminated(KeyboardInterrupt):
    """SIGTERM, handled as an interrupt: the jobs in hand finish and the report is written."""

    signum = signal.SIGTERM


def _on_sigterm(signum, frame):
    raise _Terminated()


@click.command("batch", short_help="Many queries over many maps: a job file, or rasters + queries.")
@click.argument("jobs", nargs=-1, required=True, metavar="JOBS | RASTER...")
@click.option("--queries", "-Q", metavar="QUERIES", type=click.Path(dir_okay=False),
              help="Run every query of this file (CSV, JSON Lines or YAML: the job file's columns "
                   "but raster) on every RASTER; RASTER may be a glob pattern ('maps/*.tif').")
@click.option("--legend", "-l", "legend_path", metavar="LEGEND.yaml",
              type=click.Path(dir_okay=False),
              help="The legend of the jobs that name none.")
@click.option("--starts", "starts_file", metavar="FILE", type=click.Path(dir_okay=False),
              help="Start points from a file (as plan --starts) for the jobs that give no start "
                   "(no start, start_x/start_y, starts or start_raster column).")
@click.option("--start-raster", "start_raster", metavar="STARTS.tif",
              type=click.Path(dir_okay=False),
              help="A raster of starts on the rasters' grid (as plan --start-raster) for the jobs "
                   "that give no start; with --starts, both.")
@click.option("--out-dir", "-o", default=".", show_default=True, metavar="DIR",
              type=click.Path(file_okay=False),
              help="Where output names (default <job id>.geojson) are relative to; created if "
                   "needed. A job's output outside it fails that job (exit 2).")
@click.option("--allow-outside-outputs", "allow_outside", is_flag=True,
              help="Let jobs write outside DIR (absolute paths, '..'): only for job files you "
                   "trust.")
@click.option("--report", metavar="REPORT", default=None,
              help="The report, one line per job (default DIR/batch-report.csv; .jsonl for JSON "
                   "Lines; '-' for stdout).")
@click.option("--report-format", type=click.Choice(REPORT_FORMATS), default=None,
              help="The report's format, if not its extension's.")
@click.option("--jobs", "-j", "workers", type=click.IntRange(min=0), default=None, metavar="N",
              help="Worker processes (0: one per CPU). Default 1 (this process); with "
                   "--scheduler local, one per CPU.")
@click.option("--scheduler", metavar="ADDRESS|local", default=None,
              help="Run on Dask: a scheduler address (tcp://host:8786) or 'local' for a "
                   "LocalCluster of -j workers (needs anisonav[dask]).")
@click.option("--resume", is_flag=True,
              help="Skip the jobs whose outputs are complete from an earlier run, and those "
                   "that failed with exit 2, 3 or 4 on the same inputs (their rows are kept).")
@click.option("--retry-failed", "retry_failed", is_flag=True,
              help="With --resume: run the jobs that failed again.")
@click.option("--share-searches", "share", type=click.Choice(SHARE_MODES), default="auto",
              show_default=True,
              help="When jobs from one start share a search: 'auto' when the paths are the "
                   "same bytes as separate searches, 'always', or 'never'.")
@opt.pixel_opt
@opt.lonlat_opt
@opt.search_options
@opt.points_options("snap")
@click.option("--png", "png", is_flag=True,
              help="Also write an overlay <job id>.png for the jobs without a png column.")
@opt.output_options(columns_only=True)
@opt.terrain_options("cost_surface", "friction_per_cell")
@opt.dem_opt
@opt.aux_raster_opt
def batch(jobs, queries, legend_path, starts_file, start_raster, out_dir, report, report_format,
          workers, scheduler, resume, retry_failed, share, pixel, lonlat, png, dem, aux_rasters,
          allow_outside, **options):
    """Plan many queries over many maps: one line per `anisonav plan` call in the job file
    JOBS (CSV, JSON Lines or YAML), or every query of --queries on every RASTER.

    Each raster's field and graph are prepared once for all its queries; queries from one start
    share a search. One job's failure is recorded in the report and the others go on; the
    batch then exits with the failing jobs' code (2, 4, 3, 1 in that order of priority).
    The options are the defaults of the jobs that do not set them.

    \b
    Examples:
      anisonav batch jobs.csv -o out -j 4
      anisonav batch 'maps/*.tif' --queries queries.csv --legend legend.yaml --pixel -o out
      anisonav batch jobs.jsonl -o out --resume --scheduler tcp://10.0.0.5:8786
    """
    from ..batch import BatchInterrupted
    from ..batch.runner import batch as run_batch
    from .main import CommandError

    mode = opt.coord_mode(pixel, lonlat)
    if options.get("cost_surface") and legend_path is not None:
        raise click.UsageError("--cost-surface: the rasters hold their costs themselves; give "
                               "no --legend (jobs that need one name it in a legend column, "
                               "with cost_surface false)")
    if queries is None and len(jobs) != 1:
        raise click.UsageError("give one job file, or rasters with --queries")
    if workers is None:
        workers = 0 if scheduler == "local" else 1
    level = opt.verbosity()

    def on_record(record):
        if record.ok or level < 0:
            return
        click.echo(f"anisonav: job {record.job} failed (exit {record.exit_code}): "
                   f"{record.error}", err=True)
        if level > 0 and record.traceback:
            click.echo(record.traceback.rstrip("\n"), err=True)

    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if in_main else None
    try:
        result = run_batch(
            list(jobs) if queries is not None else jobs[0], queries=queries,
            legend=legend_path, out_dir=out_dir, report=report, report_format=report_format,
            workers=workers, scheduler=scheduler, resume=resume, retry_failed=retry_failed,
            coords=mode, png=png,
            share=share, dem=dem, rasters=aux_rasters, starts=starts_file,
            start_raster=start_raster, allow_outside_outputs=allow_outside,
            progress=level >= 0 and opt._stderr_is_tty(), on_record=on_record, **options)
    except BatchInterrupted as err:
        name = signal.Signals(err.signum).name
        raise CommandError(f"interrupted ({name}): {err.result.summary()}; the finished jobs are "
                           "kept: run again with --resume to do the rest",
                           128 + int(err.signum)) from None
    finally:
        if in_main:
            signal.signal(signal.SIGTERM, previous)
    where = f"; report: {result.report}" if result.report and result.report != "-" else ""
    if result.exit_code:
        raise CommandError(f"{len(result.failed)} of {len(result.jobs)} jobs failed: "
                           f"{result.summary()}{where}", result.exit_code)
    if level >= 0:  # the one summary line, as plan's (not with -q)
        click.echo(f"anisonav: {result.summary()}{where}", err=True)
