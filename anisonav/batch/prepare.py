"""Preparing a group once per process: its raster, legend, field and planner, cached."""
from __future__ import annotations

import threading
import time
from collections import OrderedDict
from dataclasses import dataclass

from .failures import failure_of
from .outputs import file_identity


@dataclass
class Prepared:
    """A group's raster, legend, field and planner, or the failure that prevented them."""

    legend: object = None
    raster: object = None
    field: object = None
    planner: object = None
    failure: tuple | None = None
    seconds: float = 0.0

    @property
    def nbytes(self) -> int:
        if self.raster is None:
            return 1000
        return int(self.raster.labels.nbytes + self.field.unit_index.nbytes) + 1000

    @property
    def goal_independent(self) -> bool:
        """Whether a search's paths are independent of its goals (no A* heuristic): then one
        search may serve the goals of several jobs with the bytes each would get alone."""
        return not self.planner.uses_heuristic


def prepare_group(key, fields=None) -> Prepared:
    """A group's inputs read and compiled (or taken from ``fields``) and its graph prepared;
    a failure is kept, for every job of the group."""
    from .. import app

    t0 = time.perf_counter()
    try:
        base = fields.get(key.inputs) if fields is not None else None
        if base is None:
            legend, raster = app.load_inputs(key.raster, key.legend,
                                               cost_surface=key.terrain.cost_surface,
                                               per_cell=key.terrain.friction_per_cell,
                                               terrain=key.terrain)
            base = (legend, raster, app.compile_raster(raster, legend, key.terrain))
            if fields is not None:
                fields[key.inputs] = base
        prepared = app.prepare(key, base=base)
    except Exception as err:  # noqa: BLE001 - recorded for every job of the group
        return Prepared(failure=failure_of(err), seconds=time.perf_counter() - t0)
    return Prepared(legend=prepared.legend, raster=prepared.raster, field=prepared.field,
                    planner=prepared.planner, seconds=time.perf_counter() - t0)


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
        dem = key.terrain.dem
        ident = (key, file_identity(key.raster), file_identity(key.legend),
                 dem and file_identity(dem))
        with self._lock:
            key_lock = self._key_locks.setdefault(ident, threading.Lock())
        with key_lock:
            with self._lock:
                if ident in self._planners:
                    self._planners.move_to_end(ident)
                    return self._planners[ident]
            fields = _FieldView(self, ident)
            prepared = prepare_group(key, fields)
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
