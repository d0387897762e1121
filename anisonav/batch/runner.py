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

import contextlib
import hashlib
import json
import os
import signal
import sys
import threading
import time
import traceback
from collections import Counter, OrderedDict, deque
from dataclasses import dataclass, replace

from ..errors import AnisonavError, InputError, NegativeLoopError, UnreachableError
from .jobs import Job, JobDefaults, check_jobs, jobs_for_rasters, jobs_from_rows, load_jobs
from .report import JobRecord, ReportWriter, batch_exit_code, one_line

__all__ = ["batch", "BatchResult", "BatchInterrupted", "run_unit", "PlannerCache", "fingerprint",
           "marker_path", "completed_record", "SHARE_MODES"]

SHARE_MODES = ("auto", "always", "never")
MARKER_SUFFIX = ".anisonav-batch.json"

# Matplotlib is not thread-safe (Dask workers may run tasks in threads): one overlay at a time.
_RENDER_LOCK = threading.Lock()


# -- fingerprints and completion markers -----------------------------------------------------

def _stat(path):
    try:
        st = os.stat(path)
    except (OSError, TypeError, ValueError):
        return None
    return (st.st_size, st.st_mtime_ns)


def fingerprint(job: Job) -> str:
    """A digest of everything a job's outputs depend on: inputs (paths, sizes, modification
    times), points, options, output paths and the anisonav version."""
    from .. import __version__

    data = {k: getattr(job, k) for k in (
        "raster", "legend", "start", "coords", "neighbourhood", "edge_cost", "gains",
        "projected", "precision", "indent", "png_size", "geojson", "png")}
    data.update(goals=list(job.goals), raster_stat=_stat(job.raster),
                legend_stat=_stat(job.legend), version=__version__)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode("utf-8")).hexdigest()


def marker_path(job: Job) -> str:
    """Where the completion marker of ``job`` goes: beside its first output, hidden."""
    directory, name = os.path.split(job.outputs[0])
    return os.path.join(directory, f".{name}{MARKER_SUFFIX}")


def _sha256_file(path):
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def completed_record(job: Job):
    """The record of an earlier run of ``job`` if its outputs are complete, else None.

    Complete: the marker exists and parses, its fingerprint is the job's, and every output the
    job names exists with the SHA-256 the marker recorded.
    """
    if job.error is not None or not job.outputs:
        return None
    try:
        with open(marker_path(job), encoding="utf-8") as fh:
            marker = json.load(fh)
        if marker.get("fingerprint") != (job.fingerprint or fingerprint(job)):
            return None
        digests = marker.get("outputs", {})
        if sorted(digests) != sorted(job.outputs):
            return None
        for path in job.outputs:
            if _sha256_file(path) != digests[path]:
                return None
        record = JobRecord.from_dict(marker["record"])
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
    record.status = "skipped"
    return record


def _write_marker(job: Job, digests: dict, record: JobRecord) -> None:
    from ..io.atomic import write_text_atomic

    marker = {"job": job.id, "fingerprint": job.fingerprint or fingerprint(job),
              "outputs": digests, "record": record.to_dict()}
    write_text_atomic(marker_path(job), json.dumps(marker, indent=1, sort_keys=True) + "\n")


# -- failures --------------------------------------------------------------------------------

def _failure(err: BaseException) -> tuple:
    """``(exit code, one-line message, traceback)`` of an exception, as ``anisonav plan`` says it."""
    if isinstance(err, AnisonavError):
        message = "\n".join(err.problems) if getattr(err, "problems", None) else str(err)
        return err.exit_code, one_line(message or type(err).__name__), ""
    if isinstance(err, MemoryError):
        return 1, "out of memory (try a smaller raster or neighbourhood)", ""
    detail = str(err).splitlines()[0] if str(err) else ""
    message = f"unexpected {type(err).__name__}" + (f": {detail}" if detail else "")
    return 1, message, "".join(traceback.format_exception(type(err), err, err.__traceback__))


def _failed(job: Job, failure: tuple, seconds: float = 0.0) -> JobRecord:
    code, message, tb = failure
    return JobRecord(job=job.id, status="failed", exit_code=int(code), time=seconds,
                     raster=job.raster, error=one_line(message), traceback=tb)


@contextlib.contextmanager
def _signals_deferred():
    """Hold SIGINT and SIGTERM back (main thread, POSIX) while a finished job is recorded, so
    that an interrupt cannot fall between its outputs, its marker and its report line."""
    usable = (hasattr(signal, "pthread_sigmask")
              and threading.current_thread() is threading.main_thread())
    if not usable:
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def _sigint_ignored():
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


# -- preparing a group -----------------------------------------------------------------------

@dataclass
class Prepared:
    """A group's raster, legend, field and planner, or the failure that prevented them."""

    legend: object = None
    raster: object = None
    field: object = None
    planner: object = None
    failure: tuple | None = None
    seconds: float = 0.0
    _independent: bool | None = None

    @property
    def nbytes(self) -> int:
        if self.raster is None:
            return 1000
        return int(self.raster.labels.nbytes + self.field.unit_index.nbytes) + 1000

    def goal_independent(self, start) -> bool:
        """Whether a search's paths are independent of its goals (no A* heuristic): then one
        search may serve the goals of several jobs with the bytes each would get alone."""
        if self._independent is None:
            planner = self.planner
            # The label-correcting search covers the whole map whatever the goals; Dijkstra
            # reports itself as 'dijkstra' (not 'astar') exactly when it runs without a
            # heuristic. A search whose only goal is its start stops at once.
            self._independent = (not planner.exact_dijkstra
                                 or planner.plan(start, [start]).method == "dijkstra")
        return self._independent


def _prepare(key, fields: dict | None = None) -> Prepared:
    from ..io.planning import compile_raster, load_inputs
    from ..search.api import Planner

    raster_path, legend_path, neighbourhood, edge_cost, gains = key
    t0 = time.perf_counter()
    try:
        base = fields.get((raster_path, legend_path)) if fields is not None else None
        if base is None:
            legend, raster = load_inputs(raster_path, legend_path)
            base = (legend, raster, compile_raster(raster, legend))
            if fields is not None:
                fields[(raster_path, legend_path)] = base
        legend, raster, fld = base
        planner = Planner(fld, neighbourhood=neighbourhood, edge_cost=edge_cost, gains=gains)
    except Exception as err:  # noqa: BLE001 - recorded for every job of the group
        return Prepared(failure=_failure(err), seconds=time.perf_counter() - t0)
    return Prepared(legend=legend, raster=raster, field=fld, planner=planner,
                    seconds=time.perf_counter() - t0)


class PlannerCache:
    """Prepared groups of one process, least recently used first out (thread-safe).

    Keyed by the group and the size and modification time of its raster and legend, so that a
    long-lived worker does not reuse a field whose file has changed.  Fields are kept too
    (a raster planned with several option sets is read and compiled once).
    """

    def __init__(self, capacity: int = 2):
        self.capacity = max(1, int(capacity))
        self._planners = OrderedDict()
        self._fields = OrderedDict()
        self._lock = threading.Lock()
        self._key_locks = {}
        self.builds = 0

    def get(self, key) -> Prepared:
        ident = (tuple(key), _stat(key[0]), _stat(key[1]))
        with self._lock:
            key_lock = self._key_locks.setdefault(ident, threading.Lock())
        with key_lock:
            with self._lock:
                if ident in self._planners:
                    self._planners.move_to_end(ident)
                    return self._planners[ident]
            fields = _FieldView(self, ident)
            prepared = _prepare(key, fields)
            with self._lock:
                self.builds += 1
                self._planners[ident] = prepared
                while len(self._planners) > self.capacity:
                    old, _ = self._planners.popitem(last=False)
                    self._key_locks.pop(old, None)
            return prepared

    def clear(self) -> None:
        with self._lock:
            self._planners.clear()
            self._fields.clear()


class _FieldView:
    """The cache's compiled fields, keyed by (raster, legend) and the files' identities."""

    def __init__(self, cache, ident):
        self._cache = cache
        self._suffix = ident[1:]

    def get(self, key):
        with self._cache._lock:
            value = self._cache._fields.get((key, self._suffix))
            if value is not None:
                self._cache._fields.move_to_end((key, self._suffix))
            return value

    def __setitem__(self, key, value):
        with self._cache._lock:
            self._cache._fields[(key, self._suffix)] = value
            while len(self._cache._fields) > self._cache.capacity:
                self._cache._fields.popitem(last=False)


# -- running a unit --------------------------------------------------------------------------

@dataclass
class _Entry:
    job: Job
    start: object
    goals: list
    seconds: float


def run_unit(prepared: Prepared, jobs, share: str = "auto", emit=None, should_stop=None) -> list:
    """Run ``jobs`` (one group; usually one start) on a prepared group; each job's outputs are
    written, its marker, then ``emit(record)`` is called, as soon as it finishes.

    ``should_stop()``, checked between searches, ends the unit early; jobs not run are not
    reported.  Returns the records.
    """
    from ..io.planning import check_passable, resolve_points

    records = []

    def done(record):
        records.append(record)
        if emit is not None:
            emit(record)

    if prepared.failure is not None:
        for job in jobs:
            done(_failed(job, prepared.failure))
        return records
    entries = []
    for job in jobs:
        t0 = time.perf_counter()
        try:
            start, goals = resolve_points(prepared.raster, job.start, job.goals, job.coords)
            for point in (start, *goals):
                check_passable(prepared.field, point)
        except Exception as err:  # noqa: BLE001 - this job alone fails
            done(_failed(job, _failure(err), time.perf_counter() - t0))
            continue
        entries.append(_Entry(job, start, goals, time.perf_counter() - t0))
    for bundle in _bundles(prepared, entries, share):
        if should_stop is not None and should_stop():
            break
        _run_bundle(prepared, bundle, done)
    return records


def _bundles(prepared, entries, share):
    """Entries that share one search: same start cell (and, unless the search is independent
    of its goals or ``share='always'``, the same goals)."""
    if share == "never" or not entries:
        return [[e] for e in entries]
    merge = share == "always" or prepared.goal_independent(entries[0].start.cell)
    bundles = OrderedDict()
    for e in entries:
        key = e.start.cell if merge else (e.start.cell, tuple(g.cell for g in e.goals))
        bundles.setdefault(key, []).append(e)
    return list(bundles.values())


def _run_bundle(prepared, bundle, done):
    planner = prepared.planner
    start = bundle[0].start.cell
    if len(bundle) == 1:
        goals = [g.cell for g in bundle[0].goals]  # exactly what `anisonav plan` searches for
    else:
        goals = list(dict.fromkeys(g.cell for e in bundle for g in e.goals))
    t0 = time.perf_counter()
    try:
        result = planner.plan(start, goals)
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
            with _signals_deferred():
                record = _write_job(prepared, e, sub, e.seconds + searched, t1)
                done(record)
        except Exception as err:  # noqa: BLE001
            done(_failed(e.job, _failure(err), e.seconds + searched + time.perf_counter() - t1))


def _fail_all(prepared, bundle, err, searched, done):
    from ..io.planning import loop_message, loop_png

    failure = _failure(err)
    if isinstance(err, NegativeLoopError):
        failure = (err.exit_code, loop_message(prepared.raster, err), "")
    for e in bundle:
        t1 = time.perf_counter()
        if isinstance(err, NegativeLoopError) and e.job.png:
            # As `anisonav plan --png`: the overlay shows where the loop is.
            with contextlib.suppress(Exception):
                from ..io.atomic import write_bytes_atomic

                with _RENDER_LOCK:
                    data = loop_png(prepared.raster, prepared.legend, err, e.start, e.goals,
                                    e.job.png_size)
                os.makedirs(os.path.dirname(e.job.png), exist_ok=True)
                write_bytes_atomic(e.job.png, data)
        done(_failed(e.job, failure, e.seconds + searched + time.perf_counter() - t1))


def _write_job(prepared, entry, result, seconds, t1) -> JobRecord:
    """Write a job's outputs (all or none), then its marker; its record."""
    from ..io.planning import geojson_text, overlay_png, write_all

    job = entry.job
    outputs = []
    if job.png:
        with _RENDER_LOCK:
            outputs.append(("bytes", job.png, overlay_png(
                prepared.raster, prepared.legend, result, entry.start, entry.goals,
                job.png_size)))
    if job.geojson:
        text = geojson_text(result, prepared.raster, entry.start, entry.goals,
                            neighbourhood=job.neighbourhood, edge_cost=job.edge_cost,
                            gains=job.gains, projected=job.projected, precision=job.precision,
                            indent=job.indent)
        outputs.append(("bytes", job.geojson, text.encode("utf-8")))
    for _, path, _ in outputs:
        os.makedirs(os.path.dirname(path), exist_ok=True)
    write_all(outputs, prepared.raster)
    record = JobRecord(
        job=job.id, status="ok", exit_code=0, cost=[p.cost for p in result.paths],
        length=[p.length for p in result.paths], method=result.method, raster=job.raster,
        geojson=job.geojson or "", png=job.png or "",
        time=seconds + time.perf_counter() - t1)
    _write_marker(job, {path: hashlib.sha256(data).hexdigest() for _, path, data in outputs},
                  record)
    return record


# -- scheduling ------------------------------------------------------------------------------

@dataclass
class _Unit:
    key: tuple
    jobs: list
    attempt: int = 0


def _units(jobs) -> "OrderedDict[tuple, list]":
    """Groups (in order of first appearance) → units: jobs with the same start text and kind."""
    groups = OrderedDict()
    for job in jobs:
        groups.setdefault(job.group_key, OrderedDict()).setdefault(
            (job.start, job.coords), []).append(job)
    return OrderedDict((key, [_Unit(key, list(u)) for u in units.values()])
                       for key, units in groups.items())


class _UnitQueue:
    """Units waiting for a worker; a worker gets more of the group it has prepared first, then a
    group nobody works on (one on the same raster first), then a share of the biggest one."""

    def __init__(self, groups):
        self._groups = OrderedDict((key, deque(units)) for key, units in groups.items())
        self.active = Counter()

    def __len__(self):
        return sum(len(q) for q in self._groups.values())

    def push_front(self, unit):
        self._groups.setdefault(unit.key, deque()).appendleft(unit)

    def next_for(self, last_key):
        waiting = [(k, q) for k, q in self._groups.items() if q]
        if not waiting:
            return None
        pick = None
        if last_key is not None and self._groups.get(last_key):
            pick = last_key
        if pick is None:
            free = [k for k, _ in waiting if self.active[k] == 0]
            same = [k for k in free if last_key is not None and k[:2] == last_key[:2]]
            pick = (same or free or [None])[0]
        if pick is None:
            key, queue = max(waiting, key=lambda kq: len(kq[1]))
            if len(queue) >= 2:
                pick = key
        if pick is None:
            return None
        self.active[pick] += 1
        return self._groups[pick].popleft()

    def release(self, key):
        self.active[key] -= 1

    def drain(self):
        units = [u for q in self._groups.values() for u in q]
        for q in self._groups.values():
            q.clear()
        return units


def _guarded_unit(cache, key, jobs, share, emit, should_stop=None):
    """:func:`run_unit` on the cached group; a bug fails the unit's unreported jobs, not more."""
    reported = set()

    def report(record):
        reported.add(record.job)
        emit(record)

    try:
        run_unit(cache.get(key), jobs, share, emit=report, should_stop=should_stop)
    except Exception as err:  # noqa: BLE001
        failure = _failure(err)
        for job in jobs:
            if job.id not in reported:
                report(_failed(job, failure))


def _run_serial(groups, share, record):
    cache = PlannerCache(capacity=2)
    try:
        for key, units in groups.items():
            for unit in units:
                _guarded_unit(cache, key, unit.jobs, share, record)
    finally:
        cache.clear()


# -- a pool of worker processes ----------------------------------------------------------------

def _worker_sigterm(signum, frame):
    raise SystemExit(128 + signum)  # unwinds: temporary output files are removed


def _pool_worker(conn, share):
    """A worker process: prepare groups (cached), run the units it is sent, report each job."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides when to stop
    signal.signal(signal.SIGTERM, _worker_sigterm)
    cache = PlannerCache(capacity=2)
    try:
        conn.send(("ready", os.getpid()))
        while True:
            message = conn.recv()
            if message[0] != "unit":
                return
            _, key, jobs = message
            stopped = []

            def should_stop():
                if not stopped and conn.poll():
                    conn.recv()  # the only message a busy worker gets is "stop"
                    stopped.append(True)
                return bool(stopped)

            _guarded_unit(cache, key, jobs, share, lambda r: conn.send(("record", r)),
                          should_stop)
            conn.send(("done", bool(stopped)))
    except (EOFError, OSError, KeyboardInterrupt):
        return


class _Worker:
    def __init__(self, proc, conn):
        self.proc = proc
        self.conn = conn
        self.ready = False
        self.unit = None
        self.reported = set()
        self.group = None


def _describe_exit(code) -> str:
    if code is None:
        return "stopped answering"
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"was killed by {name}"
    return f"exited with code {code}"


def _run_pool(groups, workers, share, record):
    import multiprocessing as mp
    from multiprocessing.connection import wait

    ctx = mp.get_context("spawn")  # no fork of a process that may hold threads or GDAL state
    queue = _UnitQueue(groups)
    pool = []
    failed_starts = [0]

    def spawn():
        parent_conn, child_conn = ctx.Pipe(duplex=True)
        proc = ctx.Process(target=_pool_worker, args=(child_conn, share), daemon=True,
                           name="anisonav-batch-worker")
        with _sigint_ignored():  # inherited: a worker is never interrupted while it starts
            proc.start()
        child_conn.close()
        pool.append(_Worker(proc, parent_conn))

    def assign(worker):
        unit = queue.next_for(worker.group)
        if unit is None:
            return
        worker.unit, worker.reported, worker.group = unit, set(), unit.key
        try:
            worker.conn.send(("unit", unit.key, unit.jobs))
        except OSError:
            pass  # it died: its sentinel says so

    def finish_unit(worker):
        queue.release(worker.unit.key)
        worker.unit = None

    def lost(worker, stopping):
        """A worker died: keep what it reported, retry (once) or fail the jobs it had."""
        with contextlib.suppress(Exception):
            while worker.conn.poll():
                handle(worker, worker.conn.recv())
        worker.proc.join(1.0)
        pool.remove(worker)
        worker.conn.close()
        if not worker.ready:
            failed_starts[0] += 1
        unit = worker.unit
        if unit is None:
            return
        finish_unit(worker)
        rest = [j for j in unit.jobs if j.id not in worker.reported]
        if not rest or stopping is not None:
            return
        if unit.attempt == 0:
            queue.push_front(_Unit(unit.key, rest, attempt=1))
            return
        why = (f"the worker process {_describe_exit(worker.proc.exitcode)} while running this "
               "job, twice (out of memory?)")
        for job in rest:
            record(_failed(job, (1, why, "")))

    def handle(worker, message):
        kind = message[0]
        if kind == "ready":
            worker.ready = True
            failed_starts[0] = 0
        elif kind == "record":
            worker.reported.add(message[1].job)
            record(message[1])
        elif kind == "done":
            finish_unit(worker)

    for _ in range(min(workers, len(queue))):
        spawn()
    stopping = None
    try:
        while True:
            try:
                # Signals wait while messages go through the pipes: a message cut in half by
                # an interrupt would leave a pipe out of step, and the batch hanging.
                if stopping is None:
                    with _signals_deferred():
                        for worker in pool:
                            if worker.ready and worker.unit is None:
                                assign(worker)
                    missing = min(workers, len(queue) + sum(w.unit is not None for w in pool))
                    while len(pool) < missing and failed_starts[0] < 3:
                        spawn()
                    if failed_starts[0] >= 3:
                        why = "could not start a worker process"
                        with _signals_deferred():
                            for unit in queue.drain():
                                for job in unit.jobs:
                                    record(_failed(job, (1, why, "")))
                busy = [w for w in pool if w.unit is not None]
                if (not busy and (stopping is not None or not len(queue))
                        and all(w.ready for w in pool)):
                    break
                waitables = {}
                for worker in pool:
                    waitables[worker.conn] = worker
                    waitables[worker.proc.sentinel] = worker
                ready = wait(list(waitables), timeout=1.0)
                with _signals_deferred():
                    for obj in ready:
                        worker = waitables[obj]
                        if worker not in pool:
                            continue
                        if obj is worker.conn:
                            try:
                                message = worker.conn.recv()
                            except (EOFError, OSError):
                                lost(worker, stopping)
                                continue
                            handle(worker, message)
                        else:
                            lost(worker, stopping)
            except KeyboardInterrupt as err:
                if stopping is not None:  # a second interrupt: stop now
                    for worker in pool:
                        worker.proc.terminate()
                    raise
                stopping = err
                with _signals_deferred():
                    for worker in pool:
                        if worker.unit is not None:
                            with contextlib.suppress(OSError):
                                worker.conn.send(("stop",))
        if stopping is not None:
            raise stopping
    finally:
        for worker in pool:
            with contextlib.suppress(OSError):
                worker.conn.send(("exit",))
        deadline = time.monotonic() + 5.0
        for worker in pool:
            worker.proc.join(max(0.0, deadline - time.monotonic()))
            if worker.proc.is_alive():
                worker.proc.terminate()
                worker.proc.join(2.0)
            if worker.proc.is_alive():
                worker.proc.kill()
            worker.conn.close()


# -- Dask --------------------------------------------------------------------------------------

_WORKER_CACHE = PlannerCache(capacity=3)


@dataclass(frozen=True)
class _Handle:
    """The result of a group's preparation task: the group itself stays in the worker's cache
    (never pickled); a unit run on another worker prepares the group there."""

    key: tuple
    nbytes: int = 1000


_SIZEOF_REGISTERED = []


def _register_sizeof():
    """Tell Dask a handle weighs what its prepared group does, so that units run where the
    group was prepared unless moving them is worth preparing it again."""
    if _SIZEOF_REGISTERED:
        return
    from dask.sizeof import sizeof

    sizeof.register(_Handle)(lambda handle: handle.nbytes)
    _SIZEOF_REGISTERED.append(True)


def _dask_prepare(key):
    _register_sizeof()
    return _Handle(tuple(key), _WORKER_CACHE.get(key).nbytes)


def _dask_unit(handle, jobs, share):
    return run_unit(_WORKER_CACHE.get(handle.key), jobs, share)


def _run_dask(groups, scheduler, workers, share, record):
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise InputError("--scheduler needs Dask: pip install 'anisonav[dask]'") from None
    _register_sizeof()
    cluster = client = None
    if isinstance(scheduler, Client):
        active = scheduler
    else:
        import logging

        if scheduler == "local":
            cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1,
                                   processes=True, dashboard_address=None,
                                   silence_logs=logging.ERROR)
            client = active = Client(cluster)
        else:
            try:
                client = active = Client(scheduler, timeout=30)
            except (OSError, ValueError, TimeoutError) as err:
                raise InputError(f"--scheduler {scheduler}: cannot connect ({err})") from None
    futures = {}
    try:
        for key, units in groups.items():
            handle = active.submit(_dask_prepare, key, pure=False)
            for unit in units:
                futures[active.submit(_dask_unit, handle, unit.jobs, share, pure=False)] = unit
        for future in as_completed(list(futures)):
            unit = futures.pop(future)
            try:
                records = future.result()
            except Exception as err:  # noqa: BLE001 - e.g. KilledWorker: this unit fails alone
                detail = str(err).splitlines()[0] if str(err) else ""
                why = f"the Dask task failed: {type(err).__name__}" + (f": {detail}" if detail else "")
                records = [_failed(job, (1, why, "")) for job in unit.jobs]
            with _signals_deferred():
                for rec in records:
                    record(rec)
    except KeyboardInterrupt:
        with contextlib.suppress(Exception):
            active.cancel(list(futures))
        raise
    finally:
        if client is not None:
            with contextlib.suppress(Exception):
                client.close()
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()


# -- progress ----------------------------------------------------------------------------------

class _Progress:
    """``[#####.....] 37/100 jobs, 2 failed, 0:12`` on stderr, redrawn at most ten times a second."""

    def __init__(self, total, enabled, stream=None):
        self.total = total
        self.enabled = enabled and total > 0
        self.stream = stream or sys.stderr
        self.done = self.failed = 0
        self.t0 = time.monotonic()
        self._drawn = 0.0
        self._shown = False

    def start(self):
        if self.enabled:
            self._draw(time.monotonic())

    def update(self, record):
        self.done += 1
        self.failed += not record.ok
        now = time.monotonic()
        if self.enabled and (now - self._drawn >= 0.1 or self.done == self.total):
            self._draw(now)

    def _draw(self, now):
        width = 30
        filled = int(width * self.done / self.total)
        seconds = int(now - self.t0)
        failed = f", {self.failed} failed" if self.failed else ""
        self.stream.write(f"\ranisonav: [{'#' * filled}{'.' * (width - filled)}] {self.done}/"
                          f"{self.total} jobs{failed}, {seconds // 60}:{seconds % 60:02d}\x1b[K")
        self.stream.flush()
        self._drawn = now
        self._shown = True

    def clear(self):
        if self._shown:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
            self._drawn = 0.0

    def close(self):
        if self._shown:
            self._draw(time.monotonic())
            self.stream.write("\n")
            self.stream.flush()
            self._shown = False


# -- the API ---------------------------------------------------------------------------------

@dataclass
class BatchResult:
    """The outcome of :func:`batch`.

    Attributes
    ----------
    records : list of JobRecord
        One per job that ran, failed or was skipped, in job order.
    jobs : list of Job
    exit_code : int
        0 if every job succeeded (or was skipped), else the failing jobs' most important code
        (2, then 4, then 3, then 1; see :data:`anisonav.batch.report.EXIT_PRIORITY`).
    report : str or None
        The report's path.
    interrupted : bool
    """

    records: list
    jobs: list
    exit_code: int
    report: str | None = None
    interrupted: bool = False
    seconds: float = 0.0

    @property
    def ok(self) -> list:
        return [r for r in self.records if r.status == "ok"]

    @property
    def failed(self) -> list:
        return [r for r in self.records if r.status == "failed"]

    @property
    def skipped(self) -> list:
        return [r for r in self.records if r.status == "skipped"]

    def summary(self) -> str:
        parts = [f"{len(self.ok)} ok"]
        if self.skipped:
            parts.append(f"{len(self.skipped)} skipped (already complete)")
        if self.failed:
            codes = Counter(r.exit_code for r in self.failed)
            shown = ", ".join(f"exit {c}: {n}" for c, n in sorted(codes.items()))
            parts.append(f"{len(self.failed)} failed ({shown})")
        missing = len(self.jobs) - len(self.records)
        if missing:
            parts.append(f"{missing} not run")
        return f"{len(self.jobs)} jobs: " + ", ".join(parts) + f" in {self.seconds:.1f} s"


class BatchInterrupted(KeyboardInterrupt):
    """The batch was interrupted; ``result`` holds what finished (the report is complete for it)."""

    def __init__(self, result: BatchResult, signum: int = signal.SIGINT):
        super().__init__(result.summary())
        self.result = result
        self.signum = signum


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


def batch(jobs, *, queries=None, legend=None, out_dir=".", report=None, report_format=None,
          workers=1, scheduler=None, resume=False, coords="map", neighbourhood=32,
          edge_cost="segment", gains="exact", projected=False, precision=-1, indent=None,
          png=False, png_size=1600, share="auto", progress=None, on_record=None) -> BatchResult:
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
        Skip the jobs whose outputs are complete from an earlier run.
    coords, neighbourhood, edge_cost, gains, projected, precision, indent, png_size
        Defaults for the jobs that do not set them, as the options of ``anisonav plan``.
    png : bool
        Also write an overlay ``<job id>.png`` for the jobs without a ``png`` column.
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
    from ..model.stencils import NEIGHBOURHOODS
    from ..io.coords import MODES

    _check_choice("coords", coords, MODES)
    _check_choice("neighbourhood", int(neighbourhood), NEIGHBOURHOODS)
    _check_choice("edge_cost", edge_cost, ("segment", "origin"))
    _check_choice("gains", gains, ("exact", "clamp"))
    _check_choice("share", share, SHARE_MODES)
    if report_format is not None:
        _check_choice("report_format", report_format, ("csv", "jsonl"))
    workers = (os.cpu_count() or 1) if int(workers) == 0 else int(workers)
    if workers < 0:
        raise InputError(f"workers {workers}: expected a number ≥ 0")
    t_start = time.perf_counter()
    out_dir = os.fspath(out_dir)
    defaults = JobDefaults(out_dir=out_dir, legend=legend, coords=coords,
                           neighbourhood=int(neighbourhood), edge_cost=edge_cost, gains=gains,
                           projected=bool(projected), precision=int(precision), indent=indent,
                           png=bool(png), png_size=int(png_size))
    job_list = _make_jobs(jobs, queries, defaults)
    if report is None:
        report = os.path.join(out_dir, "batch-report.csv")
    check_jobs(job_list, report or None)
    os.makedirs(out_dir, exist_ok=True)
    job_list = [replace(j, fingerprint=fingerprint(j)) if j.error is None else j for j in job_list]

    if scheduler is not None and isinstance(scheduler, str):
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise InputError("--scheduler needs Dask: pip install 'anisonav[dask]'") from None
    writer = ReportWriter(report, report_format) if report else None
    bar = _Progress(len(job_list), sys.stderr.isatty() if progress is None else bool(progress))
    records = {}

    def record(rec):
        if rec.job in records:
            return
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
        for job in job_list:
            if job.error is not None:
                record(JobRecord(job=job.id, status="failed", exit_code=2, raster=job.raster,
                                 error=one_line(f"{job.source}: {job.error}")))
            elif resume and (done := completed_record(job)) is not None:
                record(done)
            else:
                todo.append(job)
        groups = _units(todo)
        if not todo:
            pass
        elif scheduler is not None:
            _run_dask(groups, scheduler, workers, share, record)
        elif workers > 1 and sum(len(u) for u in groups.values()) > 1:
            _run_pool(groups, workers, share, record)
        else:
            _run_serial(groups, share, record)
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
