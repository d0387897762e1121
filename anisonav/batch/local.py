"""Running units on this machine: in this process (``workers=1``) or in worker processes.

The pool gives a worker more units of the group it has prepared first; a worker that dies costs
only the jobs it had in hand, tried once more in a fresh process.  With ``workers=N`` this
process is one of the N: it runs units itself from the start, whenever no worker is waiting
for one, and starts the N − 1 worker processes only once the units left would keep it busy for
more than :data:`SPAWN_AFTER` seconds (a worker takes seconds to start), at a lower priority;
so a pool is never slower than ``workers=1``, even on a batch of small jobs.

Why not :mod:`concurrent.futures`: its process pool cannot send a unit to the worker that has
its group prepared, and a worker that dies breaks the whole pool (every pending future fails),
where a batch must lose only that worker's jobs and retry them in a fresh process.  So the pool
is :class:`WorkerPool`: spawned processes, one duplex pipe each, and a loop on their pipes and
sentinels.
"""
from __future__ import annotations

import contextlib
import functools
import os
import signal
import time
from collections import Counter, OrderedDict, deque

from .failures import failed, failure_of
from .groups import Unit
from .prepare import PlannerCache
from .signals import sigint_ignored, signals_deferred
from .unit import run_unit


class UnitQueue:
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
            same = [k for k in free if last_key is not None and k[:2] == last_key[:2]]  # raster, legend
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


class _Reported:
    """An ``emit`` that remembers which jobs it has reported."""

    def __init__(self, emit):
        self.emit = emit
        self.jobs = set()

    def __call__(self, record):
        self.jobs.add(record.job)
        self.emit(record)


def guarded_unit(cache, key, jobs, share, emit, should_stop=None):
    """:func:`run_unit` on the cached group; a bug fails the unit's unreported jobs, not more."""
    report = _Reported(emit)
    try:
        run_unit(cache.get(key), jobs, share, emit=report, should_stop=should_stop)
    except Exception as err:  # noqa: BLE001
        failure = failure_of(err)
        for job in jobs:
            if job.id not in report.jobs:
                report(failed(job, failure))


def run_serial(groups, share, record):
    cache = PlannerCache(capacity=2)
    try:
        for key, units in groups.items():
            for unit in units:
                guarded_unit(cache, key, unit.jobs, share, record)
    finally:
        cache.clear()


# -- the worker process ------------------------------------------------------------------------

def _worker_sigterm(signum, frame):
    raise SystemExit(128 + signum)  # unwinds: temporary output files are removed


class _StopRequest:
    """``should_stop()`` of a busy worker: whether the parent has asked it to stop (the only
    message a busy worker gets is "stop")."""

    def __init__(self, conn):
        self.conn = conn
        self.stopped = False

    def __call__(self) -> bool:
        if not self.stopped and self.conn.poll():
            self.conn.recv()
            self.stopped = True
        return self.stopped


def _send_record(conn, record):
    conn.send(("record", record))


#: Worker processes are started once the units left would take this process longer than this
#: (seconds, at its pace so far): a worker takes seconds to start (Python, numpy, rasterio, the
#: kernels), which a short batch would only wait for.  ``ANISONAV_BATCH_SPAWN_AFTER`` sets it
#: (0: start them at once, as the tests of killed workers need).
SPAWN_AFTER = float(os.environ.get("ANISONAV_BATCH_SPAWN_AFTER", "8"))

#: How much lower the worker processes' priority is than the parent's (POSIX ``nice``): on a
#: machine with cores to spare it changes nothing; on a busy one, starting and running workers
#: never slows the units the parent runs itself.
WORKER_NICENESS = 10


def _warm_up() -> None:
    """Load the search's kernels (numba's cache) with a plan on a tiny map, before the worker
    says it is ready: the parent keeps the units until then, so a batch that this process can
    finish alone never waits for a worker's start-up."""
    try:
        import numpy as np

        from ..field import compile_field
        from ..model.legend import parse_legend
        from ..search.api import Planner

        legend = parse_legend("units:\n  - {value: 1, name: a, anisotropy: isotropic, "
                              "eigenvalue: 1}\n")
        field = compile_field(np.ones((4, 4), dtype=np.uint8), legend)
        Planner(field).plan((0, 0), [(3, 3)])
    except Exception:  # noqa: BLE001 - a warm-up only: the real units report their errors
        pass


def _pool_worker(conn, share):
    """A worker process: prepare groups (cached), run the units it is sent, report each job."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides when to stop
    signal.signal(signal.SIGTERM, _worker_sigterm)
    cache = PlannerCache(capacity=2)
    with contextlib.suppress(AttributeError, OSError):
        os.nice(WORKER_NICENESS)  # on a busy machine the parent's own units come first
    try:
        _warm_up()
        conn.send(("ready", os.getpid()))
        while True:
            message = conn.recv()
            if message[0] != "unit":
                return
            _, key, jobs = message
            stop = _StopRequest(conn)
            guarded_unit(cache, key, jobs, share, functools.partial(_send_record, conn), stop)
            conn.send(("done", stop.stopped))
    except (EOFError, OSError, KeyboardInterrupt):
        return


# -- the parent's side -------------------------------------------------------------------------

class _Worker:
    """A worker process, its pipe, and the unit it has in hand."""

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


class WorkerPool:
    """Worker processes running the units of ``groups``; ``record`` hears of every job.

    :meth:`run` returns when every unit is done, or raises the first KeyboardInterrupt once the
    workers have finished the jobs in hand (a second one stops them at once).
    """

    def __init__(self, groups, workers, share, record):
        import multiprocessing as mp

        self.ctx = mp.get_context("spawn")  # no fork of a process that may hold threads or GDAL state
        self.queue = UnitQueue(groups)
        self.workers = max(1, workers - 1)  # worker processes: this one is the N-th
        self.share = share
        self.record = record
        self.pool = []
        self.failed_starts = 0
        self.stopping = None
        self.parent_cache = None  # the groups this process prepared itself
        self.parent_key = None
        self.here_times = []      # seconds of each unit this process ran
        self.spawning = SPAWN_AFTER <= 0  # whether workers are worth starting (spawn_needed)

    # -- workers ------------------------------------------------------------------------------
    def spawn(self):
        parent_conn, child_conn = self.ctx.Pipe(duplex=True)
        proc = self.ctx.Process(target=_pool_worker, args=(child_conn, self.share), daemon=True,
                                name="anisonav-batch-worker")
        with sigint_ignored():  # inherited: a worker is never interrupted while it starts
            proc.start()
        child_conn.close()
        self.pool.append(_Worker(proc, parent_conn))

    def assign(self, worker):
        unit = self.queue.next_for(worker.group)
        if unit is None:
            return
        worker.unit, worker.reported, worker.group = unit, set(), unit.key
        try:
            worker.conn.send(("unit", unit.key, unit.jobs))
        except OSError:
            pass  # it died: its sentinel says so

    def finish_unit(self, worker):
        self.queue.release(worker.unit.key)
        worker.unit = None

    def lost(self, worker):
        """A worker died: keep what it reported, retry (once) or fail the jobs it had."""
        with contextlib.suppress(Exception):
            while worker.conn.poll():
                self.handle(worker, worker.conn.recv())
        worker.proc.join(1.0)
        self.pool.remove(worker)
        worker.conn.close()
        if not worker.ready:
            self.failed_starts += 1
        unit = worker.unit
        if unit is None:
            return
        self.finish_unit(worker)
        rest = [j for j in unit.jobs if j.id not in worker.reported]
        if not rest or self.stopping is not None:
            return
        if unit.attempt == 0:
            self.queue.push_front(Unit(unit.key, rest, attempt=1))
            return
        why = (f"the worker process {_describe_exit(worker.proc.exitcode)} while running this "
               "job, twice (out of memory?)")
        for job in rest:
            self.record(failed(job, (1, why, "")))

    def handle(self, worker, message):
        kind = message[0]
        if kind == "ready":
            worker.ready = True
            self.failed_starts = 0
        elif kind == "record":
            worker.reported.add(message[1].job)
            self.record(message[1])
        elif kind == "done":
            self.finish_unit(worker)

    # -- the loop -----------------------------------------------------------------------------
    def run(self):
        try:
            while True:
                try:
                    if not self.step():
                        break
                except KeyboardInterrupt as err:
                    self.interrupted(err)
            if self.stopping is not None:
                raise self.stopping
        finally:
            self.close()

    def step(self) -> bool:
        """Hand out units, start missing workers, handle what the workers say; False when done.

        Signals wait while messages go through the pipes: a message cut in half by an
        interrupt would leave a pipe out of step, and the batch hanging.
        """
        from multiprocessing.connection import wait

        if self.stopping is None:
            self.top_up()
        busy = [w for w in self.pool if w.unit is not None]
        if not busy and (self.stopping is not None or not len(self.queue)):
            return False  # (workers still starting are told to exit, or stopped)
        # This process is one of the N: it runs a unit whenever units wait and no worker has
        # anything to say (workers take seconds to start: Python, numpy, rasterio, the kernels;
        # meanwhile, and after, this process works as workers=1 would).
        here = self.stopping is None and len(self.queue) > 0
        waitables = {}
        for worker in self.pool:
            waitables[worker.conn] = worker
            waitables[worker.proc.sentinel] = worker
        ready = wait(list(waitables), timeout=0 if here else 1.0) if waitables else []
        if here and not ready:
            if self.run_here():
                return True
            ready = wait(list(waitables), timeout=1.0)  # nothing this process may take
        with signals_deferred():
            for obj in ready:
                worker = waitables[obj]
                if worker not in self.pool:
                    continue
                if obj is worker.conn:
                    try:
                        message = worker.conn.recv()
                    except (EOFError, OSError):
                        self.lost(worker)
                        continue
                    self.handle(worker, message)
                else:
                    self.lost(worker)
        return True

    def run_here(self):
        """Run one waiting unit in this process; False if none may be taken here."""
        unit = self.queue.next_for(self.parent_key)
        if unit is None:
            return False
        self.parent_key = unit.key
        if self.parent_cache is None:
            self.parent_cache = PlannerCache(capacity=2)
        t0 = time.perf_counter()
        try:
            guarded_unit(self.parent_cache, unit.key, unit.jobs, self.share, self.record)
        finally:
            self.queue.release(unit.key)
        self.here_times.append(time.perf_counter() - t0)
        self.spawning = self.spawning or self.spawn_needed()
        return True

    def spawn_needed(self) -> bool:
        """Whether the work left is worth starting workers for: more than
        :data:`SPAWN_AFTER` seconds at this process's pace (its first unit, which loads the
        kernels, is not counted in the pace unless it is the only one)."""
        times = self.here_times
        if times[0] > SPAWN_AFTER and len(self.queue):
            return True  # big units
        if len(times) < 3:
            return False  # the pace is not known yet (the first unit loads the kernels)
        pace = sum(times[1:]) / (len(times) - 1)
        return pace * len(self.queue) > SPAWN_AFTER

    def top_up(self):
        """Idle workers get units; workers are started while units wait (three failed starts
        in a row fail the waiting jobs)."""
        with signals_deferred():
            for worker in self.pool:
                if worker.ready and worker.unit is None:
                    self.assign(worker)
        missing = min(self.workers, len(self.queue) + sum(w.unit is not None for w in self.pool))
        if not self.spawning:
            missing = 0
        while len(self.pool) < missing and self.failed_starts < 3:
            self.spawn()
        if self.failed_starts >= 3:
            why = "could not start a worker process"
            with signals_deferred():
                for unit in self.queue.drain():
                    for job in unit.jobs:
                        self.record(failed(job, (1, why, "")))

    def interrupted(self, err):
        """The first interrupt asks busy workers to stop after the job in hand; a second one
        stops them now."""
        if self.stopping is not None:
            for worker in self.pool:
                worker.proc.terminate()
            raise err
        self.stopping = err
        with signals_deferred():
            for worker in self.pool:
                if worker.unit is not None:
                    with contextlib.suppress(OSError):
                        worker.conn.send(("stop",))

    def close(self):
        if self.parent_cache is not None:
            self.parent_cache.clear()
        for worker in self.pool:
            with contextlib.suppress(OSError):
                worker.conn.send(("exit",))
        deadline = time.monotonic() + 5.0
        for worker in self.pool:
            if not worker.ready and worker.unit is None:
                worker.proc.kill()  # still starting, nothing in hand, no file touched
            worker.proc.join(max(0.0, deadline - time.monotonic()))
            if worker.proc.is_alive():
                worker.proc.terminate()
                worker.proc.join(2.0)
            if worker.proc.is_alive():
                worker.proc.kill()
            worker.conn.close()


def run_pool(groups, workers, share, record):
    """Run the units of ``groups`` on ``workers`` worker processes (see :class:`WorkerPool`)."""
    WorkerPool(groups, workers, share, record).run()
