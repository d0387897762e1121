"""Running a unit on a prepared group: its searches, then each job's outputs or failure."""
from __future__ import annotations

import contextlib
import os
import time
from dataclasses import dataclass, replace

from ..errors import NegativeLoopError, UnreachableError
from .failures import failed, failure_of
from .groups import bundles
from .jobs import Job
from .outputs import write_job
from .prepare import Prepared
from .signals import signals_deferred


@dataclass
class _Entry:
    job: Job
    starts: list
    goals: list
    seconds: float

    @property
    def start(self):
        return self.starts[0]


def run_unit(prepared: Prepared, jobs, share: str = "auto", emit=None, should_stop=None) -> list:
    """Run ``jobs`` (one group; usually one start) on a prepared group; each job's outputs are
    written, its marker, then ``emit(record)`` is called, as soon as it finishes.

    ``should_stop()``, checked between searches, ends the unit early; jobs not run are not
    reported.  Returns the records.
    """
    from .. import app

    records = []

    def done(record):
        records.append(record)
        if emit is not None:
            emit(record)

    if prepared.failure is not None:
        for job in jobs:
            done(failed(job, prepared.failure))
        return records
    entries = []
    for job in jobs:
        t0 = time.perf_counter()
        try:
            starts, goals = app.locate_all(prepared, job.points)
        except Exception as err:  # noqa: BLE001 - this job alone fails
            done(failed(job, failure_of(err), time.perf_counter() - t0))
            continue
        entries.append(_Entry(job, starts, goals, time.perf_counter() - t0))
    for bundle in bundles(prepared, entries, share):
        if should_stop is not None and should_stop():
            break
        _run_bundle(prepared, bundle, done)
    return records


def _outcome(prepared, entry, **found):
    from ..app import Outcome

    starts = tuple(entry.starts) if len(entry.starts) > 1 else ()
    return Outcome(entry.job.query, prepared.legend, prepared.raster, prepared.field,
                   entry.start, entry.goals, starts=starts, **found)


def _run_bundle(prepared, bundle, done):
    planner = prepared.planner
    cells = [s.cell for s in bundle[0].starts]
    # As `anisonav plan` (app.search): one start, or a multi-source search from several.
    where = dict(starts=cells) if len(cells) > 1 else dict(start=cells[0])
    if len(bundle) == 1:
        goals = [g.cell for g in bundle[0].goals]  # exactly what `anisonav plan` searches for
    else:
        goals = list(dict.fromkeys(g.cell for e in bundle for g in e.goals))
    t0 = time.perf_counter()
    wants_field = any(e.job.output.wants_cost_to_go for e in bundle)
    battery = bundle[0].job.search.battery_model  # one per bundle (groups.bundles)
    ctg = None
    try:
        if battery is not None:  # as `anisonav plan --battery`: one start, no cost-to-go
            result = planner.battery_plan(battery, goals=goals, **where)[0]
        elif wants_field:  # as `anisonav plan --cost-raster`: the same search when it can be
            result, ctg = planner.plan_and_cost_to_go(goals=goals, **where)
        else:
            result = planner.plan(goals=goals, **where)
    except UnreachableError as err:
        if len(bundle) > 1:  # some jobs may reach all their goals: each as plan would run it
            for e in bundle:
                _run_bundle(prepared, [e], done)
            return
        _fail_all(prepared, bundle, err, time.perf_counter() - t0, done)
        return
    except Exception as err:  # noqa: BLE001 - a negative loop, or unexpected
        _fail_all(prepared, bundle, err, time.perf_counter() - t0, done)
        return
    searched = time.perf_counter() - t0
    by_goal = dict(zip(goals, result.paths))
    for e in bundle:
        t1 = time.perf_counter()
        sub = result if len(bundle) == 1 else replace(
            result, paths=[by_goal[g.cell] for g in e.goals])
        try:
            with signals_deferred():
                field = ctg if e.job.output.wants_cost_to_go else None
                record = write_job(_outcome(prepared, e, result=sub, cost_to_go=field), e.job,
                                   e.seconds + searched, t1)
                done(record)
        except Exception as err:  # noqa: BLE001
            done(failed(e.job, failure_of(err), e.seconds + searched + time.perf_counter() - t1))


def _fail_all(prepared, bundle, err, searched, done):
    from .. import app

    failure = failure_of(err)
    loop = err.loop if isinstance(err, NegativeLoopError) else None
    if loop is not None:
        failure = (err.exit_code, app.loop_message(prepared.raster, loop), "")
    for e in bundle:
        t1 = time.perf_counter()
        if loop is not None and e.job.png:
            # As `anisonav plan --png`: the overlay shows where the loop is.
            with contextlib.suppress(Exception):
                items = app.outputs(_outcome(prepared, e, loop=loop))
                os.makedirs(os.path.dirname(e.job.png), exist_ok=True)
                app.write(items, prepared.raster)
        done(failed(e.job, failure, e.seconds + searched + time.perf_counter() - t1))
