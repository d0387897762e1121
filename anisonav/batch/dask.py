"""Running units on a Dask cluster: a group's preparation is a task its units depend on."""
from __future__ import annotations

import contextlib
from dataclasses import dataclass

from ..errors import InputError
from .failures import failed
from .prepare import PlannerCache
from .signals import signals_deferred
from .unit import run_unit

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
    return _Handle(key, _WORKER_CACHE.get(key).nbytes)


def _dask_unit(handle, jobs, share):
    return run_unit(_WORKER_CACHE.get(handle.key), jobs, share)


def run_dask(groups, scheduler, workers, share, record):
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
                records = [failed(job, (1, why, "")) for job in unit.jobs]
            with signals_deferred():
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
