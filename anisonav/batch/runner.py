"""Running batch jobs: grouping, the searches, outputs, and three ways to execute them.

**Grouping.** Jobs with the same raster, legend, neighbourhood, arc-cost rule and gains policy form
a *group*: the raster is read, the field compiled and the graph prepared (arc-cost tables and the
linear potential, a :class:`~anisonav.search.api.Planner`) once per group and reused by all its
jobs.  Within a group, the jobs with the same start form a *unit*, the piece of work given to a
worker; in a unit, queries from one start cell share one search:

* ``share='auto'`` (the default) merges the goals of several jobs into one search only when that
  gives every job the very paths (the same bytes) a search for its own goals would: when the
  search does not depend on the goals (Dijkstra without a heuristic settles cells in an order the
  goals do not change, ties going to the lower cell index; the label-correcting search always
  covers the whole map).  With A* (whose heuristic points at the goals) only jobs with the same
  goals share a search.
* ``share='always'`` merges the goals of all the jobs of a start cell in every case: one search
  for all of them, the fastest; costs are the same (optimal), but where several paths tie, an A*
  search may pick another one than ``anisonav plan`` with the job's own goals.
* ``share='never'``: one search per job.

**Execution.** In this process (``workers=1``); in ``workers`` processes of this machine (each
reads its rasters itself: the parent sends job descriptions, never arrays, and gives a worker the
units of the group it has prepared before any other); or on a Dask cluster (``scheduler``: an
address, ``'local'`` for a :class:`distributed.LocalCluster`, or a :class:`distributed.Client`),
where the preparation of a group is a task its units depend on, so that Dask runs them where the
group is prepared.

**Robustness.** A job's failure (bad raster, legend or point, unreachable goal, negative loop, an
unexpected error) is recorded with its exit code and message; the other jobs go on.  Each job's
outputs are written atomically (temporary names, renamed once all are written), then a small
*completion marker* (``.<first output's name>.anisonav-batch.json``, beside it) with the job's
fingerprint and the SHA-256 of every output, then its report line, as soon as the job finishes.
``resume=True`` skips a job whose marker matches its fingerprint (same inputs, sizes and
modification times, options, outputs and anisonav version) and whose outputs still have the
recorded contents.  On an interrupt (SIGINT, or SIGTERM under the command line) the workers finish
the job in hand, the report is completed and :class:`BatchInterrupted` is raised; a worker process
that dies (killed, out of memory) costs only the jobs it had in hand, which are tried once more in
a fresh process and then recorded as failed.
"""
from __future__ import annotations

import os
import signal
import sys
import time
from dataclasses import replace

from ..errors import InputError
from ..query import REPORT_FORMATS, OutputOptions, Points, SearchOptions, TerrainInputs
from ..query import options as declared
from .dask import run_dask
from .groups import SHARE_MODES, units
from .jobs import Job, JobDefaults, check_jobs, jobs_for_rasters, jobs_from_rows, load_jobs
from .local import UnitQueue, run_pool, run_serial
from .outputs import (  # noqa: F401 - completed_record, marker_path re-exported
    completed_record,
    describe,
    fingerprint,
    marker_path,
    record_failure,
)
from .prepare import PlannerCache  # noqa: F401 - re-exported
from .progress import Progress
from .report import JobRecord, ReportWriter, batch_exit_code, one_line
from .result import BatchInterrupted, BatchResult
from .unit import run_unit  # noqa: F401 - re-exported

__all__ = ["batch", "BatchResult", "BatchInterrupted", "run_unit", "PlannerCache", "fingerprint",
           "marker_path", "completed_record", "SHARE_MODES", "UnitQueue"]


def _make_jobs(jobs, queries, defaults) -> list:
    if queries is not None:
        patterns = [jobs] if isinstance(jobs, (str, os.PathLike)) else list(jobs)
        return jobs_for_rasters(patterns, queries, defaults)
    if isinstance(jobs, (str, os.PathLike)):
        return load_jobs(jobs, defaults)
    items = list(jobs)
    if all(isinstance(j, Job) for j in items):
        return items
    return jobs_from_rows(items, ".", defaults)


def _check_choice(name, value, choices):
    if value not in choices:
        raise InputError(f"{name} {value!r}: expected one of {', '.join(map(str, choices))}")


#: The names of earlier releases, for scripts and tests.
_UnitQueue, _units = UnitQueue, units


def _defaults(out_dir, legend, png, dem, rasters, starts, start_raster, given,
              allow_outside=False) -> JobDefaults:
    """The jobs' defaults from :func:`batch`'s keyword arguments: every declared option of
    :class:`~anisonav.query.Points`, :class:`~anisonav.query.SearchOptions`,
    :class:`~anisonav.query.TerrainInputs` and (the job columns of)
    :class:`~anisonav.query.OutputOptions`, checked once."""
    known = {name for cls in (Points, SearchOptions, OutputOptions, TerrainInputs)
             for name, (spec, _) in declared(cls).items() if spec.column}
    unknown = sorted(set(given) - known)
    if unknown:
        raise TypeError(f"batch() got an unexpected keyword argument {unknown[0]!r}")
    return JobDefaults(
        out_dir=out_dir, legend=legend, coords=Points.from_mapping(given).coords,
        snap=Points.from_mapping(given).snap,
        search=SearchOptions.from_mapping(given), output=OutputOptions.from_mapping(given),
        png=bool(png), terrain=TerrainInputs(
            _absolute(dem),
            tuple((str(k), os.path.abspath(os.fspath(v))) for k, v in (rasters or {}).items()),
            cost_surface=TerrainInputs.from_mapping(given).cost_surface,
            friction_per_cell=TerrainInputs.from_mapping(given).friction_per_cell),
        starts_file=_absolute(starts), start_raster=_absolute(start_raster),
        allow_outside=bool(allow_outside))


def _absolute(path):
    return os.path.abspath(os.fspath(path)) if path else None


def batch(jobs, *, queries=None, legend=None, out_dir=".", report=None, report_format=None,
          workers=1, scheduler=None, resume=False, retry_failed=False, png=False, share="auto",
          progress=None, on_record=None, dem=None, rasters=None, starts=None, start_raster=None,
          allow_outside_outputs=False, **options) -> BatchResult:
    """Plan many queries over many maps: ``anisonav batch`` as a function.

    Parameters
    ----------
    jobs : path, or list of dict or :class:`~anisonav.batch.jobs.Job`
        A job file (CSV, JSON Lines or YAML; see ``docs/batch.md`` for the columns), rows as
        dicts with the same keys (relative paths from the current directory), or jobs.  With
        ``queries``: the raster(s), paths or glob patterns.
    queries : path, optional
        A query file (the job file's columns but ``raster``), run on every raster of ``jobs``.
    legend : path, optional
        The legend of the jobs that name none.
    out_dir : path
        Where relative output names (and the default ``<job id>.geojson``) go; created if needed.
        A job whose output is outside it (an absolute path, ``..``, a link leading out) fails
        (exit 2) unless ``allow_outside_outputs``.
    allow_outside_outputs : bool
        Let the jobs write outside ``out_dir`` (``--allow-outside-outputs``).
    report : path, '-' or False
        The report (default ``<out_dir>/batch-report.csv``; ``.jsonl`` for JSON Lines; ``'-'``
        stdout; False: none).
    report_format : {'csv', 'jsonl'}, optional
        Overrides the report's extension.
    workers : int
        Processes on this machine (1: this process; 0: one per CPU); with ``scheduler='local'``,
        the LocalCluster's workers.
    scheduler : str or distributed.Client, optional
        Run on Dask: a scheduler address, ``'local'`` (a LocalCluster), or a client.
    resume : bool
        Skip the jobs whose outputs are complete from an earlier run, and those that failed
        with exit 2, 3 or 4 on the same inputs (their rows are the earlier run's, ``resumed``
        true; their exit codes count in the batch's).
    retry_failed : bool
        With ``resume``: run the jobs that failed again.
    **options
        ``coords``, ``neighbourhood``, ``edge_cost``, ``gains``, ``projected``, ``precision``,
        ``indent``, ``png_size``, ``cost_surface`` (every job column of
        :mod:`anisonav.query`'s options): defaults for the jobs that do not set them, as the
        options of ``anisonav plan``.
    png : bool
        Also write an overlay ``<job id>.png`` for the jobs without a ``png`` column.
    dem, rasters : path and dict of name to path, optional
        For the jobs with no ``dem`` / ``rasters`` column: a terrain legend's DEM and auxiliary
        rasters, instead of the legend's paths (``--dem``, ``--raster NAME=PATH``).
    starts, start_raster : path, optional
        For the jobs that give no start of their own (no ``start``, ``start_x``/``start_y``,
        ``starts`` or ``start_raster`` column): a file of start points and a raster of starts,
        as ``plan --starts`` and ``--start-raster`` (``--starts``, ``--start-raster``).
    share : {'auto', 'always', 'never'}
        When one search serves several jobs with the same start (module docstring).
    progress : bool, optional
        A progress bar on stderr; by default when stderr is a terminal.
    on_record : callable, optional
        Called with each :class:`~anisonav.batch.report.JobRecord` as it is recorded.

    Returns
    -------
    BatchResult

    Raises
    ------
    InputError
        A problem with the batch itself (job file, ids, outputs, options), before any work.
    BatchInterrupted
        On KeyboardInterrupt (or SIGTERM under the command line), once the workers have finished
        the jobs in hand and the report is written; ``.result`` holds what finished.

    Notes
    -----
    With ``workers > 1`` the worker processes are started with ``spawn``: a script that calls
    ``batch()`` at import time must guard it with ``if __name__ == "__main__":``.
    """
    _check_choice("share", share, SHARE_MODES)
    if report_format is not None:
        _check_choice("report_format", report_format, REPORT_FORMATS)
    workers = (os.cpu_count() or 1) if int(workers) == 0 else int(workers)
    if workers < 0:
        raise InputError(f"workers {workers}: expected a number ≥ 0")
    t_start = time.perf_counter()
    out_dir = os.fspath(out_dir)
    defaults = _defaults(out_dir, legend, png, dem, rasters, starts, start_raster, options,
                         allow_outside_outputs)
    job_list = _make_jobs(jobs, queries, defaults)
    if report is None:
        report = os.path.join(out_dir, "batch-report.csv")
    sources = []
    if queries is None and isinstance(jobs, (str, os.PathLike)):
        sources.append(("the job file", os.fspath(jobs)))
    if isinstance(queries, (str, os.PathLike)):
        sources.append(("the query file", os.fspath(queries)))
    check_jobs(job_list, report or None, sources)
    os.makedirs(out_dir, exist_ok=True)
    job_list = [replace(j, fingerprint=fingerprint(j)) if j.error is None else j for j in job_list]

    if scheduler is not None and isinstance(scheduler, str):
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise InputError("--scheduler needs Dask: pip install 'anisonav[dask]'") from None
    writer = ReportWriter(report, report_format) if report else None
    bar = Progress(len(job_list), sys.stderr.isatty() if progress is None else bool(progress))
    records = {}
    by_id = {job.id: job for job in job_list}

    def record(rec):
        if rec.job in records:
            return
        job = by_id.get(rec.job)
        if job is not None:
            describe(rec, job)
            record_failure(job, rec)
        records[rec.job] = rec
        if writer is not None:
            writer.write(rec)
        if on_record is not None:
            bar.clear()
            on_record(rec)
        bar.update(rec)

    interrupted = None
    bar.start()
    try:
        todo = []
        if resume:  # what a killed run (kill -9) of these jobs left behind
            from .outputs import remove_leftover_temporaries

            for job in job_list:
                if job.error is None:
                    remove_leftover_temporaries(job)
        for job in job_list:
            if job.error is not None:
                record(JobRecord(job=job.id, status="failed", exit_code=2, raster=job.raster,
                                 error=one_line(f"{job.source}: {job.error}")))
            elif resume and (done := completed_record(job, retry_failed)) is not None:
                record(done)
            else:
                todo.append(job)
        groups = units(todo)
        if not todo:
            pass
        elif scheduler is not None:
            run_dask(groups, scheduler, workers, share, record)
        elif workers > 1 and sum(len(u) for u in groups.values()) > 1:
            run_pool(groups, workers, share, record)
        else:
            run_serial(groups, share, record)
    except KeyboardInterrupt as err:
        interrupted = err
    except BaseException:
        bar.close()
        if writer is not None:
            writer.close()  # an unexpected error: the streamed lines stay as they are
        raise
    bar.close()
    ordered = [records[j.id] for j in job_list if j.id in records]
    if writer is not None:
        writer.finish(ordered)
    result = BatchResult(records=ordered, jobs=job_list, exit_code=batch_exit_code(ordered),
                         report=report or None, interrupted=interrupted is not None,
                         seconds=time.perf_counter() - t_start)
    if interrupted is not None:
        raise BatchInterrupted(result, getattr(interrupted, "signum", signal.SIGINT)) from None
    return result
