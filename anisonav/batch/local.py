"""Running units on this machine: in this process (``workers=1``) or in worker processes.

The pool gives a worker more units of the group it has prepared first; a worker that dies costs
only the jobs it had in hand, tried once more in a fresh process.
"""
from __future__ import annotations

import contextlib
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


def _guarded_unit(cache, key, jobs, share, emit, should_stop=None):
    """:func:`run_unit` on the cached group; a bug fails the unit's unreported jobs, not more."""
    reported = set()

    def report(record):
        reported.add(record.job)
        emit(record)

    try:
        run_unit(cache.get(key), jobs, share, emit=report, should_stop=should_stop)
    except Exception as err:  # noqa: BLE001
        failure = failure_of(err)
        for job in jobs:
            if job.id not in reported:
                report(failed(job, failure))


def run_serial(groups, share, record):
    cache = PlannerCache(capacity=2)
    try:
        for key, units in groups.items():
            for unit in units:
                _guarded_unit(cache, key, unit.jobs, share, record)
    finally:
        cache.clear()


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


def run_pool(groups, workers, share, record):
    import multiprocessing as mp
    from multiprocessing.connection import wait

    ctx = mp.get_context("spawn")  # no fork of a process that may hold threads or GDAL state
    queue = UnitQueue(groups)
    pool = []
    failed_starts = [0]

    def spawn():
        parent_conn, child_conn = ctx.Pipe(duplex=True)
        proc = ctx.Process(target=_pool_worker, args=(child_conn, share), daemon=True,
                           name="anisonav-batch-worker")
        with sigint_ignored():  # inherited: a worker is never interrupted while it starts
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
            queue.push_front(Unit(unit.key, rest, attempt=1))
            return
        why = (f"the worker process {_describe_exit(worker.proc.exitcode)} while running this "
               "job, twice (out of memory?)")
        for job in rest:
            record(failed(job, (1, why, "")))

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
                    with signals_deferred():
                        for worker in pool:
                            if worker.ready and worker.unit is None:
                                assign(worker)
                    missing = min(workers, len(queue) + sum(w.unit is not None for w in pool))
                    while len(pool) < missing and failed_starts[0] < 3:
                        spawn()
                    if failed_starts[0] >= 3:
                        why = "could not start a worker process"
                        with signals_deferred():
                            for unit in queue.drain():
                                for job in unit.jobs:
                                    record(failed(job, (1, why, "")))
                busy = [w for w in pool if w.unit is not None]
                if (not busy and (stopping is not None or not len(queue))
                        and all(w.ready for w in pool)):
                    break
                waitables = {}
                for worker in pool:
                    waitables[worker.conn] = worker
                    waitables[worker.proc.sentinel] = worker
                ready = wait(list(waitables), timeout=1.0)
                with signals_deferred():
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
                with signals_deferred():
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
